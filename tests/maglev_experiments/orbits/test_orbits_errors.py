"""Bad input raises naming the field; non-convergence is a result with success False."""

from __future__ import annotations

import numpy as np
import pytest
from orbit_fixtures import duffing

from maglev_experiments.simulation.orbits import (
    ContinuationOptions,
    DiagramOptions,
    LoopSpec,
    OptionError,
    ShootingOptions,
    UnknownNameError,
    diagram,
    response_curve,
    solve_orbit,
    stability_limit,
)
from maglev_experiments.simulation.orbits.bifurcations import switch_period_doubling


@pytest.mark.parametrize(
    ("make", "match"),
    [
        (lambda: ShootingOptions(segments_per_period=3), "segments_per_period"),
        (lambda: ShootingOptions(tol=1e-6, noise_tol=1e-8), "noise_tol"),
        (lambda: ContinuationOptions(ds=1.0, ds_max=0.5), "ds"),
        (lambda: ContinuationOptions(min_cos_angle=1.5), "min_cos_angle"),
        (lambda: DiagramOptions(direction="sideways"), "direction"),
        (lambda: DiagramOptions(record_periods=0), "record_periods"),
        (lambda: LoopSpec("ball_inoue", form="hybrid"), "form"),
        (lambda: LoopSpec("ball_inoue", dt_s=0.0), "dt_s"),
    ],
)
def test_options_validate(make, match: str) -> None:
    with pytest.raises(OptionError, match=match):
        make()


def test_bad_arguments_name_the_field() -> None:
    system = duffing()
    with pytest.raises(OptionError, match="freq_hz"):
        solve_orbit(system, -1.0)
    with pytest.raises(OptionError, match="guess"):
        solve_orbit(system, 1.0, guess=np.zeros(5))
    with pytest.raises(OptionError, match="freq_hz"):
        response_curve(system, 2.0, 2.0)
    with pytest.raises(OptionError, match="step_hz"):
        diagram(system, 0.5, 1.5, step_hz=5.0)
    with pytest.raises(UnknownNameError, match="unknown parameter 'mass'"):
        system.with_value("mass", 1.0)
    with pytest.raises(OptionError, match="parameter"):
        stability_limit(system, "f0_n", 0.1, 1.0)


def test_non_convergence_is_a_result() -> None:
    system = duffing(k3=-10.0, zeta=0.01, f0_n=0.5)
    orbit = solve_orbit(system, 0.97, guess=np.array([3.0, -40.0]), options=ShootingOptions(max_iter=1))
    assert not orbit.success
    assert any(w in orbit.message for w in ("iterations", "stalled", "diverged"))


def test_branch_switching_needs_a_period_doubling() -> None:
    system = duffing(k3=-10.0, zeta=0.01, f0_n=0.5)
    curve = response_curve(system, 0.8, 1.2, max_period=1, continuation=ContinuationOptions(param_scale=0.1))
    fold = next(b for b in curve.bifurcations if b.kind == "fold")
    with pytest.raises(ValueError, match="period doubling"):
        switch_period_doubling(curve.branches[0].problem, fold, ContinuationOptions())
