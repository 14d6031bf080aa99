"""Reproductions of the three source papers: each module has ``run(out_dir) -> dict`` writing a report."""

PAPERS = {
    "inoue2004": "maglev_experiments.repro.inoue2004.report",
    "hata1998": "maglev_experiments.repro.hata1998.report",
    "hasegawa2006": "maglev_experiments.repro.hasegawa2006.report",
}
