"""Hasegawa et al. (2006) reproduction: impulse sizing (sec. 6.3), re-centring, and the report on a tiny run."""

from __future__ import annotations

import numpy as np
import pytest

from maglev_experiments.repro.hasegawa2006 import cases as hc
from maglev_experiments.repro.hasegawa2006.report import PAPER, run
from maglev_experiments.simulation.runner import design


@pytest.fixture(scope="module")
def lqr_03():
    return design(hc.plate(hc.DESIGN_THICKNESS_M), "lqr", 1000.0, hc.LQR_SETTINGS)


def test_impulse_sizing_hits_1mm_within_2_percent(lqr_03):
    # sec. 6.3: "the impulse was sized so the plate's half amplitude is 1 mm"; short run (0.1 s + 0.4 s)
    model = hc.plate(hc.DESIGN_THICKNESS_M)
    res = hc.size_impulse(model, lqr_03, at_s=0.1, window_s=0.4, pulse_s=0.005)
    assert res.success, res.message
    assert res.impulse_v_s < 0  # default sign: lower every pair voltage
    assert res.peak_m == pytest.approx(1.0e-3, rel=0.02)
    again = hc.transient(model, lqr_03, impulse_v_s=res.impulse_v_s, pulse_s=0.005, at_s=0.1, duration_s=0.5,
                         rate_hz=1000.0, band_m=np.inf, hold_s=0.01)
    assert again.peak_centre_m == pytest.approx(res.peak_m, rel=1e-12)  # deterministic


def test_impulse_sizing_rejects_bad_target(lqr_03):
    with pytest.raises(ValueError, match="target_m"):
        hc.size_impulse(hc.plate(hc.DESIGN_THICKNESS_M), lqr_03, target_m=-1e-3)


def test_centre_gap_is_the_centre_sensor_gap():
    # sensor 5 (channel 4) sits at the plate centre (params/hasegawa2006.yaml), so both must agree
    model = hc.plate(hc.DESIGN_THICKNESS_M)
    x = model.displaced_state(model.equilibrium()[0], [1e-4, -2e-4, 3e-4, 0.0, 5e-5])
    assert hc.centre_gap_m(model, x[None, :])[0] == pytest.approx(model.gaps_m(x)[4], abs=1e-12)


def test_recentre_moves_only_the_operating_point(lqr_03):
    thin = hc.plate(hc.TEST_THICKNESS_M)
    moved = hc.recentre(lqr_03, thin)
    assert np.allclose(moved.Dd, lqr_03.Dd) and np.allclose(moved.Ad, lqr_03.Ad)
    # the 0.18 mm plate weighs 60 % of the 0.3 mm plate: lower bias voltages, same 5 mm gaps
    assert np.all(moved.u_ref < lqr_03.u_ref)
    assert np.allclose(moved.y_ref[:5], 5e-3)
    assert hc.recentre(lqr_03, thin, "design") is lqr_03
    with pytest.raises(ValueError, match="bias"):
        hc.recentre(lqr_03, thin, "both")  # type: ignore[arg-type]


def test_report_on_a_tiny_configuration(tmp_path):
    s = run(tmp_path, trials=2, effect_trials=2, scheduler="serial", dk_iterations=1, duration_s=1.0, at_s=0.2,
            hold_s=0.2, progress=False, record=False)
    assert s["message"] == "ok"
    text = (tmp_path / "report.md").read_text()
    for number in ("1.4 s", "1.6 s", "4.7 s", "30 %", "100 %"):  # sec. 6.3
        assert number in text
    assert "Where and why they differ" in text
    assert set(PAPER["settling_s"]) <= set(s["cases"])  # plus the std-matched LQR (sec. 6.2) when it converges
    matching = s["mu_design"]["lqr_std_matching"]
    if matching["success"]:
        assert abs(matching["std_lqr_m"] - matching["std_mu_m"]) <= 2e-3 * matching["std_mu_m"]
        assert {"lqr-matched 0.30 mm", "lqr-matched 0.18 mm"} <= set(s["cases"])
    assert s["options"]["start"] == "rest" and "each a levitation" in text  # sec. 6.3: trials are lift-offs
    for name, case in s["cases"].items():
        assert case["trials"]["n_trials"] == 2
        assert case["trials"]["n_levitated"] is not None
        assert f"| {name} |" in text
        assert (tmp_path / case["trials"]["csv"].split("/")[-1]).is_file()
    assert abs(s["impulse"]["peak_m"] - 1e-3) < 0.02e-3
    # the effects table: every case on every row; its first row is the paper's plate, so the same trials
    effects = s["effects"]
    assert effects["trials"] == 2 and len(effects["rows"]) == 8 * len(s["cases"])
    first = {r["case"]: r for r in effects["rows"][: len(s["cases"])]}
    for name, case in s["cases"].items():
        assert first[name]["success_rate"] == case["trials"]["success_rate"]
        assert first[name]["settling_median_s"] == case["trials"]["settling_median_s"]
    assert "Which of the rig's physics matter" in text and s["figures"]["effects"].endswith("effects.png")
    assert s["lqr_gain"] and all(set(r["stable"]) == {"0.30 mm", "0.18 mm"} for r in s["lqr_gain"])
    # each left-out mode alone: the cover ratio and the loops, on both plates
    assert set(s["single_modes"]) == {"0.30 mm", "0.18 mm"}
    assert all(len(rows) == 16 and set(rows[0]["stable"]) == set(s["cases"][n]["law"] for n in s["cases"])
               for rows in s["single_modes"].values())
    for key in ("fig7", "fig8", "fig9", "fig10"):
        assert s["figures"][key].endswith(".png") and (tmp_path / s["figures"][key].split("/")[-1]).is_file()
    assert (tmp_path / "controllers" / "plate_mu.npz").is_file()
    assert s["mu_design"]["cover_check"] and all(c["holds"] for c in s["mu_design"]["cover_check"])
    # the pair-pitch study: the shipped 40 mm leaves the rig plate minimum phase, the earlier 100 mm not
    pitch = {(r["pitch_m"], r["thickness_m"]): r for r in s["pair_pitch"]}
    assert not pitch[(0.1, 0.18e-3)]["minimum_phase"] and pitch[(0.04, 0.18e-3)]["minimum_phase"]
    assert "## The pair pitch" in text and (tmp_path / "pair_pitch.png").is_file()


def test_run_rejects_bad_options(tmp_path):
    with pytest.raises(ValueError, match="trials"):
        run(tmp_path, trials=0)
    with pytest.raises(ValueError, match="start"):
        run(tmp_path, start="floor")
    with pytest.raises(ValueError, match="offset_m"):
        run(tmp_path, offset_m=1e-4)  # the default start is a lift-off
    with pytest.raises(ValueError, match="band_m"):
        run(tmp_path, band_m=0.0)
