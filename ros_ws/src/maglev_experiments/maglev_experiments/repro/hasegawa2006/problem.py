"""Hasegawa et al. (2006) thin steel plate: the mu problem (eqs. 10-14) and its controller file.

Problem ``hasegawa2006`` (registered in ``maglev_control.robust.problems``):

* plant: ``maglev_plant`` model ``plate_hasegawa`` at h = 0.3 mm (15 states ``[xi, xi', i]``,
  eq. 7), with the independent current loop of section 5 closed, ``v = v_mu - k_i i`` per pair
  (``k_i`` = ``current_gain_v_per_a``, default 4 R = 82.4 V/A: the coil pole moves from
  ``-R / L_pair`` ~ -46 rad/s to ~ -230 rad/s, beyond the unstable plate poles at 37..67 rad/s,
  while a 0.2 A current error still needs only 16 V of the +-30 V amplifier's ~16 V headroom);
* measurement: the modal coordinates ``y = Phi_s^-1 gaps`` (eq. 8, m sqrt(kg)), scaled by
  ``output_scale`` (default 1e3: mm sqrt(kg)) so the H-infinity step is well conditioned;
  inputs stay in V; the saved file undoes the scaling;
* generalized plant, eq. (10): ``z = Wza (d + v)``, ``e = Wzm (w + P (d + v))``,
  ``y = w + P (d + v)`` -- eq. (10) prints ``Wzm`` in the (1, 3) entry; with ``z`` the input of
  the additive uncertainty ``P_f - P = Delta Wza`` (13) it must be ``Wza``, as the (1, 2) entry;
* weights exactly as printed (section 6): ``Wzm`` (11) on the modal errors, ``Wza`` (12) on the
  pair-voltage channels; structure ``diag(Delta 5x5, Delta_perf 5x5)`` = ``"f5x5 f5x5"``.

``uncertainty_check`` verifies (14) ``|P_h - P_0.3| <= |Wza|`` over a thickness sweep
0.3 -> 0.15 mm, where ``P_h`` is the thinner plate seen through the 0.3 mm sensor matrix and the
same current loop. ``export_controller`` folds ``Phi_s^-1``, the scaling and the current loop
into one controller ``[gaps (m), currents (A)] -> pair voltages (V)`` for the ``mu`` law.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import control as ct
import numpy as np

from maglev_control.robust.blocks import BlockStructure
from maglev_control.robust.errors import OptionError
from maglev_control.robust.problems import MuProblem, register_problem
from maglev_control.robust.systems import freq_grid, freqresp

if TYPE_CHECKING:
    from maglev_control.robust.dk import IterationCallback, SynthesisResult

N_PAIRS = 5
DESIGN_THICKNESS_M = 0.3e-3
#: section 6: h varied from 0.3 mm to 0.15 mm for the additive uncertainty
SWEEP_THICKNESS_M = (0.3e-3, 0.27e-3, 0.24e-3, 0.21e-3, 0.18e-3, 0.165e-3, 0.15e-3)
#: published results (section 6.2, Figs. 9-10): settling after the impulse
PAPER_REFERENCE = {
    "mu.settling_0.3mm_s": 1.4,
    "lqr.settling_0.3mm_s": 1.6,
    "mu.settling_0.18mm_s": 1.6,
    "lqr.settling_0.18mm_s": 4.7,
    "dk_iterations": 4,
}


def _tf(num: list[float], den: list[float]) -> ct.TransferFunction:
    return ct.tf(num, den)


def wzm() -> list[ct.TransferFunction]:
    """Eq. (11) / section 6: ``Wzm1..4 = (7500 s + 100)/(500 s + 1)``, ``Wzm5 = (56400 s + 384)/(380 s + 1)``."""
    return [_tf([7500.0, 100.0], [500.0, 1.0])] * 4 + [_tf([56400.0, 384.0], [380.0, 1.0])]


def wza() -> list[ct.TransferFunction]:
    """Eq. (12) / section 6: ``Wza1..4 = (2e-4 s + 1)/(2e-4 s + 1e4)``, ``Wza5 = (5e-4 s + 3)/(0.025 s + 4400)``."""
    return [_tf([2e-4, 1.0], [2e-4, 1e4])] * 4 + [_tf([5e-4, 3.0], [0.025, 4400.0])]


def _diag(tfs: list[ct.TransferFunction]) -> ct.StateSpace:
    parts = [ct.ss(t) for t in tfs]
    return ct.append(*parts)


@dataclass(frozen=True)
class PlateMuOptions:
    """Options of the ``hasegawa2006`` problem (SI; see the module docstring).

    ``sweep_thickness_m`` (>= 6 values, the first the design thickness) builds the (14) check;
    ``freq_rad_s`` is the analysis / D-K grid.
    """

    thickness_m: float = DESIGN_THICKNESS_M
    current_gain_v_per_a: float = 4 * 20.6
    output_scale: float = 1e3
    sweep_thickness_m: tuple[float, ...] = SWEEP_THICKNESS_M
    freq_rad_s: np.ndarray = field(default_factory=lambda: freq_grid(1e-1, 1e5, 100))

    def __post_init__(self) -> None:
        if not 0.1e-3 <= self.thickness_m <= 0.5e-3:
            raise OptionError("thickness_m", f"must lie in [0.1, 0.5] mm, got {self.thickness_m} m")
        if not (np.isfinite(self.current_gain_v_per_a) and self.current_gain_v_per_a >= 0):
            raise OptionError("current_gain_v_per_a", f"must be >= 0, got {self.current_gain_v_per_a}")
        if not (np.isfinite(self.output_scale) and self.output_scale > 0):
            raise OptionError("output_scale", f"must be positive, got {self.output_scale}")
        if len(self.sweep_thickness_m) < 6:
            raise OptionError("sweep_thickness_m", f"needs >= 6 thicknesses, got {len(self.sweep_thickness_m)}")


def _model(thickness_m: float) -> Any:
    from maglev_plant.models import load_model

    return load_model("plate_hasegawa", overrides={"thickness_m": thickness_m})


def full_plant(thickness_m: float) -> tuple[ct.StateSpace, Any]:
    """``(G, LinearModel)``: pair voltages (V) -> [5 gaps (m), 5 currents (A)] at ``thickness_m``."""
    lin = _model(thickness_m).linearize()
    return ct.ss(lin.A, lin.B, lin.C, lin.D), lin


def sensor_inverse(thickness_m: float = DESIGN_THICKNESS_M) -> np.ndarray:
    """``Phi_s^-1`` (5, 5): gaps (m) -> modal coordinates (m sqrt(kg)) of the ``thickness_m`` plate."""
    return np.linalg.inv(_model(thickness_m).sensor_shapes[:, :N_PAIRS])


def current_loop_plant(thickness_m: float, options: PlateMuOptions, lin: Any = None) -> ct.StateSpace:
    """``P``: ``v_mu`` (V) -> scaled modal estimate ``output_scale Phi_s(0.3)^-1 gaps`` with the
    current loop ``v = v_mu - k_i i`` closed, for a plate of ``thickness_m`` (or the linearisation
    ``lin`` of any plate model: a rig with more modes, read through the design's sensor inverse)."""
    g = full_plant(thickness_m)[0] if lin is None else ct.ss(lin.A, lin.B, lin.C, lin.D)
    ki = options.current_gain_v_per_a
    a = g.A - ki * g.B @ g.C[N_PAIRS:]
    out = options.output_scale * sensor_inverse(options.thickness_m) @ g.C[:N_PAIRS]
    return ct.ss(a, g.B, out, np.zeros((N_PAIRS, N_PAIRS)))


def generalized_plant(p: ct.StateSpace, options: PlateMuOptions) -> ct.StateSpace:
    """Eq. (10) on the scaled plant: inputs ``[w (5), d (5), v (5)]``, outputs ``[z, e, y]`` (5 each).

    States ``[x_P, x_Wza, x_Wzm]``; ``u = d + v``, ``y = w + P u``, ``z = Wza u``, ``e = Wzm y``.
    ``y`` is in scaled units, so ``Wzm`` is divided by ``output_scale`` to weigh the SI modes.
    """
    wa = _diag(wza())
    wm = _diag(wzm()) * (1.0 / options.output_scale)
    n, na, nm = p.nstates, wa.nstates, wm.nstates
    i5, o5 = np.eye(N_PAIRS), np.zeros((N_PAIRS, N_PAIRS))
    a = np.block([
        [p.A, np.zeros((n, na)), np.zeros((n, nm))],
        [np.zeros((na, n)), wa.A, np.zeros((na, nm))],
        [wm.B @ p.C, np.zeros((nm, na)), wm.A],
    ])
    b = np.block([
        [np.zeros((n, N_PAIRS)), p.B, p.B],
        [np.zeros((na, N_PAIRS)), wa.B, wa.B],
        [wm.B, np.zeros((nm, N_PAIRS)), np.zeros((nm, N_PAIRS))],
    ])
    c = np.block([
        [np.zeros((N_PAIRS, n)), wa.C, np.zeros((N_PAIRS, nm))],
        [wm.D @ p.C, np.zeros((N_PAIRS, na)), wm.C],
        [p.C, np.zeros((N_PAIRS, na)), np.zeros((N_PAIRS, nm))],
    ])
    d = np.block([[o5, wa.D, wa.D], [wm.D, o5, o5], [i5, o5, o5]])
    return ct.ss(a, b, c, d)


@dataclass(frozen=True)
class CoverCheck:
    """Eq. (14) at one thickness: ``entry_ratio`` = max over frequency and (i, j) of
    ``|P_h - P_0.3|_ij / |Wza_j|``, ``sigma_ratio`` = max of ``sigma_max((P_h - P_0.3) Wza^-1)``
    (the condition for a full ``Delta``); it holds if both are <= 1."""

    thickness_m: float
    entry_ratio: float
    sigma_ratio: float
    worst_freq_rad_s: float

    @property
    def holds(self) -> bool:
        return self.entry_ratio <= 1.0 and self.sigma_ratio <= 1.0


def uncertainty_check(options: PlateMuOptions | None = None) -> list[CoverCheck]:
    """Eq. (14) for every thickness of ``sweep_thickness_m`` after the first, on ``freq_rad_s``."""
    opts = options or PlateMuOptions()
    reference = cover_reference(current_loop_plant(opts.thickness_m, opts), opts)
    return [cover_check(current_loop_plant(h, opts), reference, opts, h) for h in opts.sweep_thickness_m[1:]]


def cover_reference(p0: ct.StateSpace, options: PlateMuOptions) -> tuple[np.ndarray, np.ndarray]:
    """``(P0(jw) (F, 5, 5), Wza(jw) (F, 5))`` on ``options.freq_rad_s``: what every :func:`cover_check`
    against the design plant ``p0`` compares with (computed once for a sweep)."""
    w = options.freq_rad_s
    return freqresp(p0, w), np.stack([freqresp(ct.ss(t), w)[:, 0, 0] for t in wza()], axis=1)


def cover_check(p: ct.StateSpace, reference: tuple[np.ndarray, np.ndarray], options: PlateMuOptions,
                thickness_m: float) -> CoverCheck:
    """Eq. (14) for the current-loop plant ``p`` against the design's (``reference``: :func:`cover_reference`)
    on ``options.freq_rad_s``.

    The additive cover certifies robust stability only for a stable ``P - P0``: a plant whose unstable
    poles differ from the design's (a thinner plate, a rig with more modes) is not covered by it,
    whatever the ratio (the report shows the poles beside it)."""
    w = options.freq_rad_s
    p0_response, wa = reference
    scaled = (freqresp(p, w) - p0_response) / options.output_scale / wa[:, None, :]
    sig = np.linalg.svd(scaled, compute_uv=False)[:, 0]
    return CoverCheck(thickness_m, float(np.abs(scaled).max()), float(sig.max()), float(w[np.argmax(sig)]))


def hasegawa_operating_point(options: PlateMuOptions, lin: Any) -> dict[str, float]:
    """Operating point (SI, names with units) of the linearisation ``lin`` of the design plate."""
    op = {"gap_m": float(lin.y_eq[0]), "thickness_m": options.thickness_m,
          "current_gain_v_per_a": options.current_gain_v_per_a, "output_scale": options.output_scale}
    op.update({f"current_{c}_a": float(lin.y_eq[N_PAIRS + c]) for c in range(N_PAIRS)})
    op.update({f"voltage_{c}_v": float(lin.u_eq[c]) for c in range(N_PAIRS)})
    return op


def hasegawa_problem(options: PlateMuOptions | None = None) -> MuProblem:
    """``hasegawa2006``: eq. (10) with Wzm (11), Wza (12); structure ``f5x5 f5x5``."""
    opts = options or PlateMuOptions()
    p = current_loop_plant(opts.thickness_m, opts)
    gen = generalized_plant(p, opts)
    op = hasegawa_operating_point(opts, full_plant(opts.thickness_m)[1])
    return MuProblem(
        "hasegawa2006", gen, BlockStructure.from_spec("f5x5 f5x5"), N_PAIRS, N_PAIRS, opts.freq_rad_s, p, op,
        "plate_hasegawa", "hasegawa2006",
        "Hasegawa et al. (2006) eq. (10), Wzm (11), Wza (12), additive uncertainty h 0.3..0.15 mm (13)-(14)",
        dict(PAPER_REFERENCE),
        export=lambda path, k, design: save_plate_controller(path, k, opts, design),
    )


register_problem("hasegawa2006", hasegawa_problem)


def export_controller(k: ct.StateSpace, options: PlateMuOptions | None = None) -> ct.StateSpace:
    """The node's controller ``[gaps (5, m), currents (5, A)] -> pair voltages (5, V)``:
    ``v = K(s) (output_scale Phi_s^-1 gaps) - k_i i`` (``k``: scaled modes -> V, ``u = K y``)."""
    opts = options or PlateMuOptions()
    to_y = opts.output_scale * sensor_inverse(opts.thickness_m)
    b = np.hstack([k.B @ to_y, np.zeros((k.nstates, N_PAIRS))])
    d = np.hstack([k.D @ to_y, -opts.current_gain_v_per_a * np.eye(N_PAIRS)])
    return ct.ss(k.A, b, k.C, d)


def loop_poles(k_file: ct.StateSpace, thickness_m: float, dt_s: float | None = None) -> np.ndarray:
    """Closed-loop poles of the exported controller on the linear plate of ``thickness_m``:
    continuous (rad/s), or with ``dt_s`` the sampled loop (ZOH plate, bilinear controller; z)."""
    g, _ = full_plant(thickness_m)
    if dt_s is None:
        return ct.poles(ct.feedback(g, k_file, sign=1))
    return ct.poles(ct.feedback(ct.c2d(g, dt_s, "zoh"), ct.c2d(k_file, dt_s, "bilinear"), sign=1))


def _loops_stable(k_file: ct.StateSpace, thickness_m: tuple[float, ...], dt_s: float) -> bool:
    return all(np.max(loop_poles(k_file, h).real) < 0 and np.max(np.abs(loop_poles(k_file, h, dt_s))) < 1
               for h in thickness_m)


def save_plate_controller(
    path: str | Path, k: ct.StateSpace, options: PlateMuOptions | None = None, design: dict[str, Any] | None = None
) -> Path:
    """Write ``export_controller(k)`` as a ``mu`` controller file for ``controller: mu`` on the plate."""
    from maglev_control.robust.controller_file import save_controller_file

    opts = options or PlateMuOptions()
    g, lin = full_plant(opts.thickness_m)
    op = hasegawa_operating_point(opts, lin)
    return save_controller_file(
        path, export_controller(k, opts), g, kind="mu", input_names=tuple(lin.output_names),
        output_names=tuple(lin.input_names), operating_point=op,
        plant_info={"model": "plate_hasegawa", "parameter_set": "hasegawa2006"}, design=design or {},
    )


@dataclass(frozen=True)
class PlateMuDesign:
    """Outcome of ``design_plate_mu``: the scaled mu controller (full and reduced), its checks."""

    success: bool
    message: str
    controller: ct.StateSpace | None
    full_order: int
    order: int
    history: tuple[Any, ...]
    rs_peak: float
    rp_peak: float
    path: Path | None


def design_plate_mu(
    path: str | Path | None = None,
    *,
    options: PlateMuOptions | None = None,
    max_iter: int = 4,
    check_thickness_m: tuple[float, ...] = (0.3e-3, 0.18e-3),
    rate_hz: float = 1000.0,
    dk_result: SynthesisResult | None = None,
    callback: IterationCallback | None = None,
) -> PlateMuDesign:
    """D-K (``max_iter`` iterations, the paper's 4), then the lowest balanced-truncation order that
    keeps the nominal loop stable, RS and RP mu peaks below 1 and the linear loops at
    ``check_thickness_m`` stable, continuous and sampled at ``rate_hz``; writes the controller
    file to ``path`` if given. ``dk_result``: a D-K result already run on this ``options``' problem
    (``maglev_control.robust.dk.dk_iteration``), reduced instead of running D-K again; ``callback``:
    D-K's, after each iteration."""
    from maglev_control.robust.analysis import analyze
    from maglev_control.robust.dk import DKOptions, dk_iteration
    from maglev_control.robust.reduce import reduce_controller

    opts = options or PlateMuOptions()
    prob = hasegawa_problem(opts)
    res = dk_result
    if res is None:
        res = dk_iteration(prob, DKOptions(max_iter=max_iter, patience=max_iter), callback=callback)
    if not res.success or res.controller is None:
        return PlateMuDesign(False, res.message, None, 0, 0, res.history, np.inf, np.inf, None)
    k = res.controller
    chosen, full = None, analyze(prob, k)
    for order in range(1, k.nstates):
        red = reduce_controller(prob, k, order)
        if not (red.nominal_stable and red.analysis is not None):
            continue
        if red.analysis.rs.upper_peak < 1 and red.analysis.rp.upper_peak < 1 and _loops_stable(
            export_controller(red.controller, opts), check_thickness_m, 1.0 / rate_hz
        ):
            chosen = red
            break
    if chosen is None:
        kr, rs, rp = k, full.rs.upper_peak, full.rp.upper_peak
    else:
        assert chosen.analysis is not None  # the loop only chooses a reduction it has analysed
        kr, rs, rp = chosen.controller, chosen.analysis.rs.upper_peak, chosen.analysis.rp.upper_peak
    message = f"{res.message}; order {k.nstates} -> {kr.nstates}, RS peak {rs:.4g}, RP peak {rp:.4g}"
    out = None
    if path is not None:
        design = {"problem": prob.name, "method": "dk", "message": message, "order": int(kr.nstates),
                  "full_order": int(k.nstates), "peak_mu_design": res.peak_mu, "rs_peak": rs, "rp_peak": rp,
                  "history": [vars(h) for h in res.history], "reference": prob.description}
        out = save_plate_controller(path, kr, opts, design)
    return PlateMuDesign(True, message, kr, int(k.nstates), int(kr.nstates), res.history, rs, rp, out)
