"""The modes Hasegawa's 5-mode design leaves out: their net stiffness against a closed form, and what
they do to a 5-mode law's loop (a finding at the shipped magnet positions, issue 13)."""

from __future__ import annotations

import numpy as np
import pytest

from maglev_experiments.repro.hasegawa2006 import cases as hc
from maglev_experiments.repro.hasegawa2006.rig_modes import mode_study, net_modal_stiffness
from maglev_experiments.simulation.runner import design
from maglev_plant.models import load_model


@pytest.fixture(scope="module")
def lqr_03():
    return design(hc.plate(hc.DESIGN_THICKNESS_M), "lqr", 1000.0, hc.LQR_SETTINGS)


def test_net_stiffness_is_bending_minus_the_magnets_two_f_over_g() -> None:
    rig = load_model("plate_hasegawa", "hasegawa2006_rig")
    p = rig.params
    x, _ = rig.equilibrium()
    gaps = rig.magnet_gaps_m(x)
    currents = x[2 * rig.n_modes:][np.repeat(np.arange(5), 2)]
    forces = 0.5 * p.effective_inductance_h_m * (currents / gaps) ** 2  # (10,), N
    phi = rig.magnet_shapes  # (10, n), 1/sqrt(kg)
    expected = np.diag(p.modes().stiffness) - ((2 * forces / gaps)[:, None] * phi ** 2).sum(axis=0)
    assert np.allclose(net_modal_stiffness(rig), expected, rtol=1e-9, atol=1e-6)


def test_a_five_mode_lqr_holds_the_five_mode_plate_and_loses_it_to_the_first_mode_it_leaves_out(lqr_03) -> None:
    rows = mode_study({"lqr": lqr_03}, counts=[5, 6])
    assert [r.n_modes for r in rows] == [5, 6] and rows[1].mode == (2, 0)
    assert rows[0].stable["lqr"] and rows[0].worst_pole_rad_s["lqr"].real < 0
    # (2, 0): the magnets' 2F/g outweighs its bending stiffness, and the law does not see it as such
    assert rows[1].net_stiffness_s2 < 0 < rows[1].plate_stiffness_s2
    assert not rows[1].stable["lqr"] and rows[1].worst_pole_rad_s["lqr"].real > 0


def test_the_thinner_plate_has_more_modes_the_magnets_pull_out(lqr_03) -> None:
    def negative(h: float) -> int:
        return sum(r.net_stiffness_s2 < 0 for r in mode_study({"lqr": lqr_03}, thickness_m=h)[1:])

    assert negative(0.18e-3) > negative(0.3e-3) >= 1  # bending stiffness goes as h^3, mass as h


def test_a_mode_count_outside_the_set_is_refused(lqr_03) -> None:
    with pytest.raises(ValueError, match="counts"):
        mode_study({"lqr": lqr_03}, counts=[22])


def test_a_law_recentred_on_a_richer_plant_keeps_its_estimators_reference() -> None:
    kalman = design(hc.plate(hc.DESIGN_THICKNESS_M), "lqr", 1000.0, {**hc.LQR_SETTINGS, "estimator": "kalman"})
    rig = load_model("plate_hasegawa", "hasegawa2006_rig")
    moved = hc.recentre(kalman, rig)
    assert kalman.x_ref is not None and moved.x_ref is not None
    assert np.array_equal(moved.x_ref, kalman.x_ref)  # (15,): the design's coordinates, not the rig's (57,)
    lin = rig.linearize()
    assert np.allclose(moved.u_ref, lin.u_eq) and np.allclose(moved.y_ref, lin.y_eq)
    assert rig.n_states == 57 and kalman.x_ref.shape == (15,)


def test_the_dk_peak_follows_the_unit_the_weights_act_in(tmp_path) -> None:
    """Eq. (10)'s measurement input is unweighted: a unit ten times larger is an input ten times
    larger, and the peak grows about as much; in mm (a 1 V/mm sensor) the printed weights are far from
    active, in cm the peak is near 1 (issue 13, item 3)."""
    from maglev_experiments.repro.hasegawa2006.units import units_study

    rows = units_study(tmp_path, scales=(100.0, 1000.0), duration_s=1.5, at_s=0.5)
    cm, mm = rows
    assert (cm.unit, mm.unit) == ("cm", "mm")
    assert 5.0 < cm.peak_mu / mm.peak_mu < 12.0
    assert 0.7 < cm.peak_mu < 1.3 and mm.peak_mu < 0.2
    # the chosen unit (peak nearest 1) was designed, reduced and flown on both plates
    assert cm.success and cm.rp_peak is not None and cm.rp_peak < 1.0 and set(cm.settling_s) == {"0.30 mm", "0.18 mm"}
    assert mm.settling_s == {} and mm.rp_peak is None


def test_gamma_stays_above_mu_because_wza_reaches_one_far_above_the_analysis_grid() -> None:
    """The printed Wza1..4 rise to 1 at 5e7 rad/s: the closed loop is small on the grid and near 1
    far above it, where the H-infinity step (every frequency) sees it and the mu bound (the grid) does not."""
    from maglev_control.robust.dk import DKOptions, dk_iteration
    from maglev_control.robust.systems import freqresp
    from maglev_experiments.repro.hasegawa2006 import problem as hz

    prob = hz.hasegawa_problem(hz.PlateMuOptions())
    res = dk_iteration(prob, DKOptions(max_iter=1, patience=1))
    assert res.controller is not None and res.history[0].gamma >= 1.0 - 1e-6  # D = I: the floor
    closed = prob.closed_loop(res.controller)

    def sigma(w_rad_s: float) -> float:
        m = np.asarray(freqresp(closed, np.array([w_rad_s]))).reshape(closed.noutputs, closed.ninputs)
        return float(np.linalg.svd(m, compute_uv=False)[0])

    assert max(sigma(w) for w in prob.freq_rad_s[::10]) < 0.5 * res.history[0].gamma
    assert sigma(1e9) == pytest.approx(1.0, abs=0.01)
    wza = hz.wza()[0]
    assert abs(wza(1e5j)) < 0.01 and abs(wza(1e9j)) > 0.99


def test_the_mu_law_holds_the_modes_the_magnets_pull_out_and_loses_the_rig_to_spill_over(tmp_path) -> None:
    # at the 40 mm pitch the sensors see the rotations the magnets pull on (no RHP zero), and the
    # 5-mode mu law holds the first 10 rig modes, (2,0), (2,1) and (1,2) with negative net stiffness
    # among them on the 0.18 mm plate; (2,2) above the design's band takes the loop
    from maglev_experiments.repro.hasegawa2006.problem import design_plate_mu

    made = design_plate_mu(tmp_path / "plate_mu.npz")
    assert made.success and made.path is not None
    mu = design(hc.plate(hc.DESIGN_THICKNESS_M), "mu", 1000.0, {"controller_file": str(made.path)})
    rows = mode_study({"mu": mu}, thickness_m=0.18e-3, counts=[8, 10, 11])
    assert sum(r.net_stiffness_s2 < 0 for r in mode_study({"mu": mu}, thickness_m=0.18e-3, counts=[6, 7, 8])) == 3
    assert rows[0].stable["mu"] and rows[1].stable["mu"]
    assert rows[2].mode == (2, 2) and not rows[2].stable["mu"] and rows[2].worst_pole_rad_s["mu"].real > 1.0


def test_more_gain_lets_the_papers_lqr_hold_every_mode_of_the_rig() -> None:
    """Q = I, R = I in the paper's form loses the 21-mode rig plate; with r = 1e-4 the same structure,
    still designed on the 5-mode plate, holds it at both thicknesses (issue 13: what would hold the rig)."""
    from maglev_experiments.repro.hasegawa2006.rig_modes import lqr_gain_study

    rows = {row.r: row for row in lqr_gain_study(hc.LQR_SETTINGS, r_values=(1.0, 1e-4))}
    assert not any(rows[1.0].stable.values()) and all(v > 0 for v in rows[1.0].worst_pole_rad_s.values())
    assert all(rows[1e-4].stable.values()) and all(v < 0 for v in rows[1e-4].worst_pole_rad_s.values())


def test_each_left_out_mode_alone_moves_the_unstable_poles_the_cover_assumes_fixed(lqr_03) -> None:
    from maglev_experiments.repro.hasegawa2006.rig_modes import single_mode_study

    rows = single_mode_study({"lqr": lqr_03})
    assert len(rows) == 16 and rows[0].mode == (2, 0)
    # every one moves the design plant's unstable poles, so eq. (14)'s small-gain cover certifies none
    assert all(r.pole_shift_rad_s > 0 for r in rows)
    assert all(len(r.rhp_poles_rad_s) == 5 for r in rows)
    assert not rows[0].stable["lqr"] and all(r.stable["lqr"] for r in rows[1:])  # LQR loses (2,0) only
