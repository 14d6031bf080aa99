"""Reproductions of the three source papers: each module has ``run(out_dir) -> dict`` writing a report."""

PAPERS = {
    "inoue2004": "maglev_experiments.repro.inoue2004",
    "hata1998": "maglev_experiments.repro.hata1998",
    "hasegawa2006": "maglev_experiments.repro.hasegawa2006",
}
