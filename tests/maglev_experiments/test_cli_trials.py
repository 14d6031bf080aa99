"""``maglev trials run`` and the hasegawa2006 options of ``maglev repro``."""

from __future__ import annotations

import json

import pytest

from maglev_experiments.cli.main import main
from maglev_experiments.cli.trials import option_of

BALL = ["trials", "run", "--model", "ball_hata", "--law", "lqr", "--impulse", "0.5", "--pulse-s", "0.002",
        "--at-s", "0.1", "--band-m", "50e-6", "--hold-s", "0.1", "--duration-s", "0.6", "--rate-hz", "1000",
        "--n", "3", "--scheduler", "serial"]


def test_trials_run_json_prints_summary(capsys, tmp_path):
    csv = tmp_path / "t.csv"
    code = main([*BALL, "--noise-m", "1e-6", "--offset-m", "50e-6", "--jitter", "--resistance-drift", "0.05",
                 "--resistance-field", "resistance_ohm", "--seed", "7", "--csv", str(csv), "--json"])
    assert code == 0
    out = json.loads(capsys.readouterr().out)
    s = out["summary"]
    assert s["n_trials"] == 3 and 0.0 <= s["success_rate"] <= 1.0
    assert s["success_rate"] == s["n_success"] / 3
    assert out["spec"]["randomisation"]["resistance_drift"] == 0.05
    assert len(csv.read_text().splitlines()) == 4  # header + 3 trials


@pytest.mark.parametrize(("extra", "option"), [
    (["--band-m=-1"], "--band-m"),
    (["--noise-m=-1e-6"], "--noise-m"),
    (["--set", "no_such_field=1"], "--set no_such_field"),
    (["--scheduler", "nowhere"], "--scheduler"),
    (["--n", "0"], "--n"),
    (["--resistance-drift", "0.2", "--resistance-field", "resistance_ohm"], "--resistance-drift"),
    (["--resistance-drift", "0.02"], "--resistance-field"),
    (["--start", "rest", "--offset-m", "1e-4"], "--offset-m"),  # a lift-off starts on the supports
    (["--rest-jitter-m", "1e-4"], "--rest-jitter-m"),  # supports jitter without --start rest
])
def test_bad_values_name_the_option(capsys, extra, option):
    assert main([*BALL, *extra]) == 2
    assert f"maglev trials: {option}" in capsys.readouterr().err


def test_lift_off_trials_from_the_cli(capsys):
    code = main([*BALL, "--start", "rest", "--set", "drop_gap_m=7e-3", "--rest-jitter-m", "1e-4", "--at-s", "0.4",
                 "--json"])
    assert code == 0
    out = json.loads(capsys.readouterr().out)
    assert out["spec"]["start"] == "rest" and out["spec"]["randomisation"]["rest_gap_jitter_m"] == 1e-4
    assert out["summary"]["n_levitated"] == 3 and out["summary"]["success_rate"] == 1.0


def test_option_of_maps_spec_fields():
    assert option_of("randomisation.initial_gap_offset_m") == "--offset-m"
    assert option_of("impulse.pulse_s") == "--pulse-s"
    assert option_of("duration_s") == "--duration-s"


def test_repro_refuses_trial_options_for_other_papers(capsys):
    assert main(["repro", "inoue2004", "--trials", "3"]) == 2
    assert "--trials" in capsys.readouterr().err


def test_repro_rejects_bad_counts(capsys):
    assert main(["repro", "hasegawa2006", "--trials", "0"]) == 2
    assert "--trials" in capsys.readouterr().err


def test_help_lists_units(capsys):
    with pytest.raises(SystemExit):
        main(["trials", "run", "--help"])
    text = capsys.readouterr().out
    for unit in ("V s", "m (default 0)", "Hz", ", s"):
        assert unit in text


@pytest.mark.parametrize(("success", "expected_rate"), [("setpoint", 0.0), ("steady", 1.0)])
def test_design_flown_on_another_plant_from_the_cli(capsys, success, expected_rate):
    # lqr designed for the 1.04 kg ball and kept at its bias, flown on a 0.90 kg ball: steady, but above 5 mm
    code = main([*BALL, "--set", "mass_kg=0.90", "--design-set", "mass_kg=1.04", "--bias", "design",
                 "--success", success, "--duration-s", "1.0", "--json"])
    assert code == 0
    out = json.loads(capsys.readouterr().out)
    s = out["summary"]
    assert s["success_rate"] == expected_rate and s["n_steady"] == 3
    assert s["final_offset_median_m"] > 50e-6
    assert out["spec"]["design_overrides"] == {"mass_kg": 1.04} and out["spec"]["bias"] == "design"


PLATE = ["trials", "run", "--model", "plate_hasegawa", "--law", "lqr", "--impulse", "0.0", "--at-s", "0.5",
         "--band-m", "1e-4", "--hold-s", "0.1", "--duration-s", "2.0", "--rate-hz", "1000", "--n", "1",
         "--scheduler", "serial"]


def test_the_papers_model_designed_and_the_rigs_flown_from_the_cli(capsys):
    # the 5-mode LQR on the 21-mode rig plate: the unmodelled (2,0) mode takes the plate to a magnet
    # (rig_modes: a closed-loop pole at +10.6 rad/s, at the 40 mm pitch); on its own model the same law holds it
    assert main([*PLATE, "--params", "hasegawa2006_rig", "--design-params", "hasegawa2006", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["spec"]["design_parameter_set"] == "hasegawa2006" and out["spec"]["parameter_set"] == "hasegawa2006_rig"
    assert out["summary"]["success_rate"] == 0.0
    assert main([*PLATE, "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["summary"]["success_rate"] == 1.0


def test_an_unknown_design_parameter_set_names_its_option(capsys):
    assert main([*PLATE, "--design-params", "no_such_set"]) == 2
    assert "maglev trials: --design-params" in capsys.readouterr().err
