"""Hata (1998) uncertainty models of the steel-ball maglev, built from the plant's linearisation.

Problems (registered in ``maglev_control.robust.problems``):

* ``hata1998-additive``: ``G = Gnom + Wadd Dadd`` (eq. 4.31), ``Wadd`` (7.6), ``Wperf`` (7.7);
* ``hata1998-structured``: Fig. 4.7 / 6.1, real deltas on ``Kx``, ``Ki`` and ``M`` with the
  Table 7.5.1 sizes (gap +-0.9 mm), a complex ``Delta_i`` on the coil ``1/(Ls + R)``
  (7.9)-(7.10) and ``Wperf`` (7.11);
* ``hata1998-structured-1.2mm``: Table 7.6.1 sizes, coil weight (7.13), ``Wperf`` (7.14).

Block structure ``diag[dx, di, dM, Delta_i, Delta_perf]`` = ``"r1 r1 r1 c1 f1"`` (eq. 2.11).
The performance channel is an output disturbance ``d`` on the gap with error
``e = Wperf (x + d)``, so ``e / d = Wperf S`` as in eq. (4.33). Units: SI (gap m, current A,
coil voltage V); the controller sees the gap deviation and commands the voltage
deviation with ``u = K y`` (positive-feedback LFT convention).

The nominal numbers come from ``maglev_plant.models.load_model("ball_hata", "hata1998")
.linearize()`` (``hata_nominal(source="plant")``); ``source="thesis"`` builds model A,
eq. (4.8), from Table 5.1.1 / 5.1.5 instead (also the fallback when ``maglev_plant`` is
not importable).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import control as ct
import numpy as np

from maglev_control.robust.blocks import Block
from maglev_control.robust.errors import DimensionError
from maglev_control.robust.problems import MuProblem, register_problem
from maglev_control.robust.systems import freq_grid
from maglev_control.robust.uncertain import (
    UncertainSystem,
    additive_uncertainty,
    inverse_real_parameter,
    real_parameter,
)

# Table 5.1.1 / 5.1.5 (SI)
THESIS_MASS_KG = 1.04
THESIS_KX_N_PER_M = 6.27e3
THESIS_KI_N_PER_A = 25.7
THESIS_INDUCTANCE_H = 0.859
THESIS_RESISTANCE_OHM = 24.8
THESIS_GAP_M = 5.00e-3
THESIS_CURRENT_A = 0.789

#: Table 7.5.1 (+-0.9 mm) and Table 7.6.1 (+-1.2 mm): spreads of Kx (N/m), Ki (N/A), M (kg)
SPREADS = {"0.9mm": (60.8, 8.70, 0.190), "1.2mm": (796.0, 12.5, 0.201)}

#: published results (sections 7.5, 9.2; Table 7.5.2), for the report table
THESIS_REFERENCE = {
    "K_mu.rs_complex_peak": 0.680,
    "K_mu.rs_mixed_peak": 0.192,
    "K_mu.rp_complex_peak": 0.820,
    "K_mu.rp_mixed_peak": 0.762,
    "K_mu_mix.rs_complex_peak": 0.603,
    "K_mu_mix.rs_mixed_peak": 0.518,
    "K_mu_mix.rp_complex_peak": 0.810,
    "K_mu_mix.rp_mixed_peak": 0.731,
    "K_add.crossover_rad_s": 140.0,
    "K_mu1.crossover_rad_s": 319.0,
    "K_mu.crossover_rad_s": 243.0,
    "K_mu_mix.crossover_rad_s": 265.0,
    "K_mu.order_full": 34,
    "K_mu.order_reduced": 18,
    "K_mu_1.2mm.order_full": 24,
    "K_mu_1.2mm.order_reduced": 11,
}


@dataclass(frozen=True)
class HataNominal:
    """Linearised ball + coil: states [gap_m, velocity_m_s, current_a], input coil voltage V.

    ``a`` (3, 3), ``b`` (3,); ``mass_kg`` converts the acceleration rows to forces.
    """

    a: np.ndarray
    b: np.ndarray
    mass_kg: float
    gap_m: float
    current_a: float
    voltage_v: float
    source: str

    @property
    def kx_n_per_m(self) -> float:
        return float(self.a[1, 0] * self.mass_kg)

    @property
    def ki_n_per_a(self) -> float:
        return float(-self.a[1, 2] * self.mass_kg)

    def plant(self) -> ct.StateSpace:
        """``Gnom``: coil voltage deviation (V) -> gap deviation (m)."""
        return ct.ss(self.a, self.b.reshape(3, 1), np.array([[1.0, 0.0, 0.0]]), np.zeros((1, 1)))

    def operating_point(self) -> dict[str, float]:
        return {"gap_m": self.gap_m, "current_a": self.current_a, "voltage_v": self.voltage_v}


def thesis_nominal() -> HataNominal:
    """Model A, eq. (4.8), from Tables 5.1.1 / 5.1.5 (``Gnom`` of eq. (5.6))."""
    m, kx, ki, ll, r = (
        THESIS_MASS_KG,
        THESIS_KX_N_PER_M,
        THESIS_KI_N_PER_A,
        THESIS_INDUCTANCE_H,
        THESIS_RESISTANCE_OHM,
    )
    a = np.array([[0.0, 1.0, 0.0], [kx / m, 0.0, -ki / m], [0.0, 0.0, -r / ll]])
    b = np.array([0.0, 0.0, 1.0 / ll])
    return HataNominal(a, b, m, THESIS_GAP_M, THESIS_CURRENT_A, r * THESIS_CURRENT_A, "thesis eq. (4.8)")


def hata_nominal(source: Literal["plant", "thesis"] = "plant") -> HataNominal:
    """The nominal linearisation: from the ``ball_hata`` plant model, or typed-in thesis values."""
    if source == "thesis":
        return thesis_nominal()
    if source != "plant":
        raise DimensionError("source", f"must be 'plant' or 'thesis', not {source!r}")
    try:
        from maglev_plant.models import load_model
    except ImportError:  # pragma: no cover - maglev_plant is part of the workspace
        return thesis_nominal()
    model = load_model("ball_hata", "hata1998")
    lin = model.linearize()
    if lin.A.shape != (3, 3) or lin.B.shape != (3, 1):
        raise DimensionError("ball_hata.linearize", f"expected 3 states and 1 input, got A {lin.A.shape}")
    gap_idx = list(lin.output_names).index("gap_m") if "gap_m" in lin.output_names else 0
    if not np.allclose(lin.C[gap_idx], [1.0, 0.0, 0.0]):
        raise DimensionError("ball_hata.linearize", "the gap output must be the first state")
    return HataNominal(
        lin.A.copy(),
        lin.B[:, 0].copy(),
        float(model.params.mass_kg),
        float(lin.x_eq[0]),
        float(lin.x_eq[2]),
        float(lin.u_eq[0]),
        "ball_hata/hata1998 linearize()",
    )


def _zpk(gain: float, zeros: list[float], poles: list[float]) -> ct.TransferFunction:
    num = gain * np.poly(np.asarray(zeros, dtype=float)) if zeros else np.array([gain])
    return ct.tf(num, np.poly(np.asarray(poles, dtype=float)))


def w_add() -> ct.TransferFunction:
    """Additive uncertainty weight, eq. (7.6) (m/V)."""
    return _zpk(2.78e-7, [-5.66, -126.0, -1.13e3], [-18.9, -31.4, -37.7])


def w_perf(variant: Literal["additive", "0.9mm", "1.2mm"]) -> ct.TransferFunction:
    """Performance weight: eq. (7.7) additive, (7.11) structured, (7.14) +-1.2 mm."""
    gain, pole = {
        "additive": (1.00e-5 * 2.81e6, -0.101),
        "0.9mm": (1.0e-5 * 1.74e6, -0.101),
        "1.2mm": (1.00e-3 * 1.34e4, -0.0999),
    }[variant]
    return _zpk(gain, [], [pole])


def w_coil(variant: Literal["0.9mm", "1.2mm"]) -> ct.TransferFunction:
    """Coil (``1/(Ls+R)``) uncertainty weight (A/V): eq. (7.10), or (7.13) as printed."""
    if variant == "0.9mm":
        return _zpk(5.20e-4 / (0.782 * 0.859), [-0.320, -90.0], [-24.7 / 0.782, -24.8 / 0.859])
    return _zpk(1.13e-8, [-0.321, -900.0], [-31.4, -28.9])


def _integrator(inp: str, out: str) -> ct.StateSpace:
    return ct.ss([[0.0]], [[1.0]], [[1.0]], [[0.0]], inputs=[inp], outputs=[out])


def _performance(wp: ct.TransferFunction) -> list[ct.InputOutputSystem]:
    """``y = x + d`` and ``e = Wperf y``."""
    meas = ct.summing_junction(inputs=["x", "d"], output="y", name="meas")
    wps = ct.ss(wp)
    weight = ct.ss(wps.A, wps.B, wps.C, wps.D, inputs=["y"], outputs=["e"], name="wperf")
    return [meas, weight]


def _grid() -> np.ndarray:
    return freq_grid(1e-2, 1e5, 200)


def additive_problem(source: Literal["plant", "thesis"] = "plant") -> MuProblem:
    """``hata1998-additive``: structure ``c1 f1`` (Delta_add, Delta_perf)."""
    nom = hata_nominal(source)
    add = additive_uncertainty("add", nom.plant(), w_add(), inputs=("u",), outputs=("x",))
    unc = UncertainSystem((add,), tuple(_performance(w_perf("additive"))), ("d", "u"), ("e", "y"))
    p, s = unc.pull_out()
    return MuProblem(
        "hata1998-additive",
        p,
        s.appended(Block("full", 1, 1)),
        1,
        1,
        _grid(),
        nom.plant(),
        nom.operating_point(),
        "ball_hata",
        "hata1998",
        "Hata (1998) eq. (4.31), Wadd (7.6), Wperf (7.7)",
        THESIS_REFERENCE,
    )


def structured_problem(
    variant: Literal["0.9mm", "1.2mm"] = "0.9mm", source: Literal["plant", "thesis"] = "plant"
) -> MuProblem:
    """``hata1998-structured`` (+-0.9 mm) or ``-1.2mm``: structure ``r1 r1 r1 c1 f1``."""
    if variant not in SPREADS:
        raise DimensionError("variant", f"must be one of {sorted(SPREADS)}, not {variant!r}")
    nom = hata_nominal(source)
    kx, ki, km = SPREADS[variant]
    # coil nominal from the current row of the linearisation (keeps a velocity-EMF term if any)
    coil = ct.ss([[nom.a[2, 2]]], [[nom.b[2], nom.a[2, 1]]], [[1.0]], [[0.0, 0.0]])
    wc = ct.ss(w_coil(variant))
    weight = ct.ss(wc.A, np.hstack([wc.B, np.zeros((wc.nstates, 1))]), wc.C, np.hstack([wc.D, [[0.0]]]))
    elements = (
        real_parameter("kx", nom.kx_n_per_m, kx, input="x", output="fx"),
        real_parameter("ki", nom.ki_n_per_a, ki, input="i", output="fi"),
        inverse_real_parameter("mass", nom.mass_kg, km, input="f", output="acc"),
        additive_uncertainty("coil", coil, weight, inputs=("u", "v"), outputs=("i",)),
    )
    known = (
        ct.summing_junction(inputs=["fx", "-fi"], output="f", name="force"),
        _integrator("acc", "v"),
        _integrator("v", "x"),
        *_performance(w_perf(variant)),
    )
    p, s = UncertainSystem(elements, known, ("d", "u"), ("e", "y")).pull_out()
    name = "hata1998-structured" if variant == "0.9mm" else "hata1998-structured-1.2mm"
    desc = (
        "Hata (1998) Fig. 4.7/6.1, Table 7.5.1, (7.9)-(7.11)"
        if variant == "0.9mm"
        else "Hata (1998) Table 7.6.1, (7.13), (7.14)"
    )
    return MuProblem(
        name,
        p,
        s.appended(Block("full", 1, 1)),
        1,
        1,
        _grid(),
        nom.plant(),
        nom.operating_point(),
        "ball_hata",
        "hata1998",
        desc,
        THESIS_REFERENCE,
    )


register_problem("hata1998-additive", additive_problem)
register_problem("hata1998-structured", lambda: structured_problem("0.9mm"))
register_problem("hata1998-structured-1.2mm", lambda: structured_problem("1.2mm"))
