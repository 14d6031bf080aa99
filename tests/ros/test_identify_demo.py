"""Closing the loop on the simulated rig (issue 15): ``ball_hata`` with known parameters, both of
Hata's chapter-5 experiments recorded through the graph with quantised, noisy sensors, then
``maglev identify``: k and x0 within 1 %, L0 and R0 within 2 %, and the nominal model of the
identified parameter set within 1 % of Gnom (5.6) in poles and gain."""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

import pytest

from maglev_experiments.rig.identification import IdentificationDemoOptions, run_identification_demo
from maglev_plant.models import load_model

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "maglev_experiments" / "cli"))
from cli_error_helpers import run_cli

#: A short run: 5 shims (21.8 s of plant time at 1 kHz), 5 frequencies at 2 kHz (11 s): ~20 s here.
QUICK = {"gaps_m": (3.0e-3, 4.5e-3, 6.0e-3, 7.5e-3, 8.8e-3), "frequencies_hz": (1.0, 2.0, 5.0, 20.0, 50.0),
         "coil_rate_hz": 2000.0}
#: The stated sensors: 1 um rms on the gap (plus the 16-bit ADC's 0.305 um steps), 1 mA rms on the current.
NOISE = {"gap_noise_m": 1.0e-6, "current_noise_a": 1.0e-3, "noise_seed": 3}


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    out = tmp_path_factory.mktemp("identify")
    options = IdentificationDemoOptions(domain_id=int(os.environ["ROS_DOMAIN_ID"]), **NOISE, **QUICK)
    return out, run_identification_demo(out, options, figures_dir=out / "figures")


def test_the_simulated_rig_is_identified_within_the_issues_bounds(demo):
    _, r = demo
    truth, err = r["truth"], r["errors"]
    assert abs(err["k_n_m2_a2"]) < 0.01 and abs(err["x0_m"]) < 0.01, err
    assert abs(err["inductance_h"]) < 0.02 and abs(err["resistance_ohm"]) < 0.02, err
    for section, key in (("force_law", "k_n_m2_a2"), ("force_law", "x0_m"), ("coil", "inductance_h"),
                         ("coil", "resistance_ohm")):
        lo, hi = r[section][f"{key}_ci"]
        assert lo < r[section][key] < hi, (key, lo, hi)
        assert hi - lo < 0.02 * abs(truth[key]), (key, lo, hi)  # an interval that says something
    assert all(p["success"] for p in r["force_law"]["points"])
    # the simulated magnet follows the ideal law: the data must not be read as appendix B's
    assert r["force_law"]["selection"]["preferred"] == "ideal"


def test_the_identified_nominal_model_matches_gnom_5_6(demo):
    _, r = demo
    n = r["nominal"]
    assert n["against_thesis"]["max_pole_relative_error"] < 0.01
    assert abs(n["against_thesis"]["gain_relative_error"]) < 0.01
    assert n["against_truth"]["max_pole_relative_error"] < 0.002  # the identification, not the rounding
    unstable = [p for p in n["identified"]["poles_rad_s"] if p > 0]
    assert len(unstable) == 1 and unstable[0] == pytest.approx(77.8, rel=0.01)


def test_the_identified_parameter_set_works_as_params(demo):
    _, r = demo
    path = Path(r["params_file"])
    model = load_model("ball_hata", str(path))
    assert model.params.force_constant_n_m2_a2 == pytest.approx(r["force_law"]["k_n_m2_a2"])
    assert model.params.gap_offset_m == pytest.approx(r["force_law"]["x0_m"])
    assert model.params.inductance_h == pytest.approx(r["coil"]["inductance_h"])
    assert model.params.coil_model == "A"
    notes = model.params.__class__ and path.read_text()
    assert "force_law" in notes and "coil_sine" in notes and "95 % CI" in notes  # where each value came from
    for figure in r["figures"].values():
        assert Path(figure).stat().st_size > 10_000


def test_identify_commands_read_the_bags(demo, capsys, tmp_path):
    out, r = demo
    force = run_cli(["identify", "force-law", str(out / "force_law"), "--json", "--gap-noise-um", "1"], capsys)
    assert force.code == 0, force.err
    assert json.loads(force.out)["k_n_m2_a2"] == pytest.approx(r["force_law"]["k_n_m2_a2"])
    coil = run_cli(["identify", "coil", str(out / "coil_sine"), "--json", "--plots", str(tmp_path / "fig")], capsys)
    assert coil.code == 0, coil.err
    assert json.loads(coil.out)["resistance_ohm"] == pytest.approx(r["coil"]["resistance_ohm"])
    assert (tmp_path / "fig" / "coil.png").is_file()
    model = run_cli(["identify", "model", str(out / "force_law"), str(out / "coil_sine"),
                     "--out", str(tmp_path / "rig.yaml"), "--json"], capsys)
    assert model.code == 0, model.err
    written = json.loads(model.out)
    assert set(written["changed"]) == {"force_constant_n_m2_a2", "gap_offset_m", "resistance_ohm", "inductance_h"}
    assert load_model("ball_hata", str(tmp_path / "rig.yaml")).params.resistance_ohm == pytest.approx(
        r["coil"]["resistance_ohm"])


def test_a_bag_of_the_wrong_experiment_is_refused_by_name(demo, capsys):
    out, _ = demo
    wrong = run_cli(["identify", "force-law", str(out / "coil_sine")], capsys)
    assert wrong.code == 2 and "coil_sine" in wrong.err and "force_law" in wrong.err
    mixed = run_cli(["identify", "model", str(out / "figures"), "--out", str(out / "x.yaml")], capsys)
    assert mixed.code == 2
    twice = run_cli(["identify", "coil", str(out / "coil_sine"), str(out / "coil_sine")], capsys)
    assert twice.code == 2 and "given twice" in twice.err  # (its points would count twice)
