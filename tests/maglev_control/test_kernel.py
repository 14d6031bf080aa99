"""The njit controller step against the same loops in Python and against the matrix equations."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from maglev_control import ControllerRuntime, LinearController, controller_step, pack_controller
from maglev_control.errors import ControllerDimensionError
from maglev_control.kernel import controller_output, controller_update


def _random_controller(rng: np.random.Generator, nd: int, p: int, m: int, limit: float) -> LinearController:
    u_ref = rng.normal(size=m)
    ad = rng.normal(size=(nd, nd))
    if nd:
        ad *= 0.8 / np.abs(np.linalg.eigvals(ad)).max()
    return LinearController(
        name="random", dt_s=1e-3,
        Ac=np.zeros((0, 0)), By=np.zeros((0, p)), Bu=np.zeros((0, m)), Cc=np.zeros((m, 0)),
        Dc=rng.normal(size=(m, p)),
        Ad=ad, Byd=rng.normal(size=(nd, p)), Bud=rng.normal(size=(nd, m)),
        Cd=rng.normal(size=(m, nd)), Dd=rng.normal(size=(m, p)),
        y_ref=rng.normal(size=p), u_ref=u_ref, command_min=u_ref - limit, command_max=u_ref + limit,
    )


def _buffers(data):
    return (np.zeros(data.n_states), np.empty(data.work_size), np.empty(data.n_inputs),
            np.empty(data.n_inputs, dtype=np.bool_))


@pytest.mark.parametrize(("nd", "p", "m"), [(3, 2, 1), (4, 4, 2), (0, 2, 1)])
def test_njit_step_equals_python_loops_bitwise_and_matrix_form(nd: int, p: int, m: int) -> None:
    rng = np.random.default_rng(7 + nd)
    ctrl = _random_controller(rng, nd, p, m, limit=1.5)
    data = pack_controller(ctrl)
    xc_j, work_j, cmd_j, sat_j = _buffers(data)
    xc_p, work_p, cmd_p, sat_p = _buffers(data)
    xc_ref = np.zeros(nd)
    n_sat = 0
    for _ in range(300):
        y = ctrl.y_ref + rng.normal(size=p)
        controller_step(data.params, nd, p, m, xc_j, y, work_j, cmd_j, sat_j)
        controller_step.py_func(data.params, nd, p, m, xc_p, y, work_p, cmd_p, sat_p)
        assert np.array_equal(cmd_j, cmd_p) and np.array_equal(xc_j, xc_p) and np.array_equal(sat_j, sat_p)
        # the documented equations, in matrix form
        e = y - ctrl.y_ref
        du = ctrl.Cd @ xc_ref + ctrl.Dd @ e
        du_applied = np.clip(du, ctrl.command_min - ctrl.u_ref, ctrl.command_max - ctrl.u_ref)
        xc_ref = ctrl.Ad @ xc_ref + ctrl.Byd @ e + ctrl.Bud @ du_applied
        np.testing.assert_allclose(cmd_j, ctrl.u_ref + du_applied, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(xc_j, xc_ref, rtol=1e-10, atol=1e-10)
        np.testing.assert_array_equal(sat_j, du != du_applied)
        assert np.all(cmd_j >= ctrl.command_min) and np.all(cmd_j <= ctrl.command_max)
        n_sat += int(sat_j.sum())
    assert n_sat > 0  # the limits were exercised


def test_runtime_step_is_the_kernel() -> None:
    rng = np.random.default_rng(3)
    ctrl = _random_controller(rng, 3, 2, 1, limit=0.5)
    runtime = ControllerRuntime(ctrl)
    data = pack_controller(ctrl)
    xc, work, cmd, sat = _buffers(data)
    for _ in range(50):
        y = ctrl.y_ref + rng.normal(size=2)
        command, saturated = runtime.step(y)
        controller_step(data.params, 3, 2, 1, xc, y, work, cmd, sat)
        assert np.array_equal(command, cmd) and np.array_equal(saturated, sat)
    assert np.array_equal(runtime.state, xc)


def test_saturated_command_is_exactly_the_limit() -> None:
    rng = np.random.default_rng(5)
    ctrl = _random_controller(rng, 2, 2, 1, limit=1e-3)
    command, saturated = ControllerRuntime(ctrl).step(ctrl.y_ref + 100.0)
    assert saturated[0]
    assert command[0] in (ctrl.command_min[0], ctrl.command_max[0])


@pytest.mark.parametrize("limits", [True, False])
def test_continuous_form_is_the_continuous_equations(limits: bool) -> None:
    # the same two kernels evaluate the continuous form: du = Cc xc + Dc e, xc' = Ac xc + By e + Bu du
    rng = np.random.default_rng(11)
    nc = 4  # a continuous order other than the discrete one (3)
    ctrl = dataclasses.replace(
        _random_controller(rng, 3, 2, 1, limit=0.5),
        Ac=rng.normal(size=(nc, nc)), By=rng.normal(size=(nc, 2)), Bu=rng.normal(size=(nc, 1)),
        Cc=rng.normal(size=(1, nc)),
    )
    data = pack_controller(ctrl, "continuous", limits=limits)
    assert (data.form, data.n_states) == ("continuous", ctrl.n_states_continuous)
    n_sat = 0
    for _ in range(100):
        xc, y = rng.normal(size=data.n_states), ctrl.y_ref + rng.normal(size=2)
        du, cmd, sat, rate = np.empty(1), np.empty(1), np.empty(1, dtype=np.bool_), np.empty(data.n_states)
        controller_output(data.params, data.n_states, 2, 1, xc, y, du, cmd, sat)
        controller_update(data.params, data.n_states, 2, 1, xc, y, du, rate)
        e = y - ctrl.y_ref
        du_free = ctrl.Cc @ xc + ctrl.Dc @ e
        du_ref = np.clip(du_free, ctrl.command_min - ctrl.u_ref, ctrl.command_max - ctrl.u_ref) if limits else du_free
        np.testing.assert_allclose(du, du_ref, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(cmd, ctrl.u_ref + du_ref, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(rate, ctrl.Ac @ xc + ctrl.By @ e + ctrl.Bu @ du_ref, rtol=1e-10, atol=1e-10)
        n_sat += int(sat.sum())
    assert (n_sat > 0) == limits  # clipped only with the limits packed


def test_unknown_form_is_refused_by_name() -> None:
    ctrl = _random_controller(np.random.default_rng(1), 2, 2, 1, limit=1.0)
    with pytest.raises(ControllerDimensionError) as info:
        pack_controller(ctrl, "sampled")  # type: ignore[arg-type]
    assert info.value.name == "form"
