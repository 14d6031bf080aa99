"""Analytic Jacobians against central finite differences of the vector field."""

from __future__ import annotations

import numpy as np
import pytest

from maglev_plant import ModelDimensionError, load_model

VARIANTS = [
    ("ball_inoue", "inoue2004_theory", {}),
    ("ball_inoue", "inoue2004_experiment", {}),
    ("ball_hata", "hata1998", {"coil_model": "A"}),
    ("ball_hata", "hata1998", {"coil_model": "B"}),
    ("ball_hata", "hata1998", {"coil_model": "eddy"}),
    ("ball_hata", "hata1998", {"coil_model": "eddy", "eddy_force_current": "magnetising"}),
]


def _fd_jacobian(model, x, u, f, rel=1e-6):
    def column(fun, v, j):
        h = rel * max(abs(v[j]), 1e-3 if j == 0 else 1e-1)
        vp, vm = v.copy(), v.copy()
        vp[j] += h
        vm[j] -= h
        return (fun(vp) - fun(vm)) / (2 * h)

    a = np.column_stack([column(lambda z: model.rhs(0.0, z, u, f), x, j) for j in range(x.size)])
    b = np.column_stack([column(lambda z: model.rhs(0.0, x, z, f), u, j) for j in range(u.size)])
    e = column(lambda z: model.rhs(0.0, x, u, z[0]), np.array([f]), 0).reshape(-1, 1)
    return a, b, e


@pytest.mark.parametrize(("name", "set_name", "overrides"), VARIANTS)
def test_jacobian_matches_finite_differences(name, set_name, overrides):
    model = load_model(name, set_name, overrides)
    x_eq, u_eq = model.equilibrium()
    rng = np.random.default_rng(7)
    for _ in range(5):
        x = x_eq.copy()
        x[0] += rng.uniform(-1.5e-3, 1.5e-3)
        x[1] = rng.uniform(-0.3, 0.3)  # exercises the velocity EMF of model B
        x[2] += rng.uniform(-0.3, 0.3)  # inside the current limits
        x[3:] = rng.uniform(-0.05, 0.05, x.size - 3)
        u = u_eq + rng.uniform(-0.5, 0.5)
        f = rng.uniform(-2.0, 2.0)
        a, b, e = model.jacobian(0.0, x, u, f)
        a_fd, b_fd, e_fd = _fd_jacobian(model, x, u, f)
        assert a.shape == (model.n_states, model.n_states) and b.shape == (model.n_states, 1)
        for analytic, numeric in ((a, a_fd), (b, b_fd), (e, e_fd)):
            scale = np.max(np.abs(numeric), axis=1, keepdims=True) + 1e-12
            np.testing.assert_allclose(analytic / scale, numeric / scale, atol=1e-7)


def test_rhs_argument_checks():
    model = load_model("ball_inoue")
    x_eq, u_eq = model.equilibrium()
    with pytest.raises(ModelDimensionError, match=r"x has shape \(2,\), expected \(3,\)"):
        model.rhs(0.0, x_eq[:2], u_eq, 0.0)
    with pytest.raises(ModelDimensionError, match="command has shape"):
        model.rhs(0.0, x_eq, [1.0, 2.0], 0.0)
    with pytest.raises(ModelDimensionError, match="x has non-finite entries"):
        model.jacobian(0.0, [np.nan, 0.0, 1.0], u_eq, 0.0)
