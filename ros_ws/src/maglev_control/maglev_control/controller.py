"""The linear controller every law produces, in continuous and discrete form.

Deviation coordinates around the operating point: error input ``e = y - y_ref`` (p,) with the
measured outputs ``y`` = gaps (m) then coil currents (A); command deviation ``du`` (m,) so the
command is ``u = u_ref + du``; ``du_applied`` is the deviation actually applied after the
command limits. Continuous form (for analysis)::

    xc' = Ac xc + By e + Bu du_applied,     du = Cc xc + Dc e

Discrete form at ``dt_s`` (what runs)::

    du_k = Cd xc_k + Dd e_k,    xc_{k+1} = Ad xc_k + Byd e_k + Bud sat(du_k)

Feeding the applied command back through ``Bu``/``Bud`` is what gives observer-based laws
anti-windup: the estimator sees the command the plant really got.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from maglev_control.errors import ControllerDimensionError

FloatArray = NDArray[np.float64]
StateKind = Literal["plant_estimate", "internal"]
STATE_KINDS: tuple[str, ...] = ("plant_estimate", "internal")


def as_matrix(value: object, name: str, shape: tuple[int, int]) -> FloatArray:
    """Read-only float copy of ``value`` with exactly ``shape`` and finite entries."""
    arr = np.array(value, dtype=float, copy=True)
    if arr.ndim < 2 and arr.size == shape[0] * shape[1]:
        arr = arr.reshape(shape)
    if arr.shape != shape:
        raise ControllerDimensionError(name, f"has shape {arr.shape}, expected {shape}")
    if not np.all(np.isfinite(arr)):
        raise ControllerDimensionError(name, "has non-finite entries")
    arr.setflags(write=False)
    return arr


def as_vector(value: object, name: str, length: int, *, finite: bool = True) -> FloatArray:
    """Read-only float copy of ``value`` flattened to ``(length,)``; finite unless told."""
    arr = np.array(value, dtype=float, copy=True).reshape(-1)
    if arr.shape != (length,):
        raise ControllerDimensionError(name, f"has length {arr.shape[0]}, expected {length}")
    bad = np.isnan(arr) if not finite else ~np.isfinite(arr)
    if np.any(bad):
        raise ControllerDimensionError(name, "has non-finite entries" if finite else "has NaN entries")
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class LinearController:
    """A designed control law, ready to run (discrete form) and to analyse (continuous form).

    Shapes, with ``p`` = number of measured outputs, ``m`` = number of commands, ``nc`` /
    ``nd`` = continuous / discrete controller order (they may differ, e.g. a PD whose sampled
    derivative needs two states): ``Ac`` (nc, nc), ``By`` (nc, p), ``Bu`` (nc, m), ``Cc`` (m, nc),
    ``Dc`` (m, p); ``Ad`` (nd, nd), ``Byd`` (nd, p), ``Bud`` (nd, m), ``Cd`` (m, nd), ``Dd`` (m, p).
    ``y_ref`` (p,) in m then A, ``u_ref`` (m,) and ``command_min``/``command_max`` (m,) in the
    command unit (A or V; limits may be infinite, ``command_min <= u_ref <= command_max``).
    ``state_kind`` is ``"plant_estimate"`` when ``xc`` (discrete form) estimates the plant state
    deviation ``x - x_ref``; then ``x_ref`` (nd,) is the plant state at the operating point, so an
    estimate can be carried over to a law designed at another operating point.
    ``metadata`` holds gains, weights and design notes (JSON-able values preferred).
    """

    name: str
    dt_s: float
    Ac: FloatArray
    By: FloatArray
    Bu: FloatArray
    Cc: FloatArray
    Dc: FloatArray
    Ad: FloatArray
    Byd: FloatArray
    Bud: FloatArray
    Cd: FloatArray
    Dd: FloatArray
    y_ref: FloatArray
    u_ref: FloatArray
    command_min: FloatArray
    command_max: FloatArray
    state_kind: StateKind = "internal"
    x_ref: FloatArray | None = None
    metadata: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise ControllerDimensionError("name", "must be a non-empty string")
        if not (isinstance(self.dt_s, (int, float)) and np.isfinite(self.dt_s) and self.dt_s > 0):
            raise ControllerDimensionError("dt_s", f"must be a positive finite period (s), not {self.dt_s!r}")
        if self.state_kind not in STATE_KINDS:
            raise ControllerDimensionError(
                "state_kind", f"must be one of {STATE_KINDS}, not {self.state_kind!r}"
            )
        set_ = object.__setattr__
        set_(self, "dt_s", float(self.dt_s))
        p = np.asarray(self.y_ref).size
        m = np.asarray(self.u_ref).size
        nc = np.atleast_2d(np.asarray(self.Ac, dtype=float)).shape[0] if np.size(self.Ac) else 0
        nd = np.atleast_2d(np.asarray(self.Ad, dtype=float)).shape[0] if np.size(self.Ad) else 0
        for name, shape in (
            ("Ac", (nc, nc)), ("By", (nc, p)), ("Bu", (nc, m)), ("Cc", (m, nc)), ("Dc", (m, p)),
            ("Ad", (nd, nd)), ("Byd", (nd, p)), ("Bud", (nd, m)), ("Cd", (m, nd)), ("Dd", (m, p)),
        ):
            set_(self, name, as_matrix(getattr(self, name), name, shape))
        set_(self, "y_ref", as_vector(self.y_ref, "y_ref", p))
        set_(self, "u_ref", as_vector(self.u_ref, "u_ref", m))
        lo = as_vector(self.command_min, "command_min", m, finite=False)
        hi = as_vector(self.command_max, "command_max", m, finite=False)
        if np.any(lo > self.u_ref) or np.any(hi < self.u_ref):
            raise ControllerDimensionError(
                "command_min/command_max", f"limits [{lo}, {hi}] do not contain u_ref {self.u_ref}"
            )
        set_(self, "command_min", lo)
        set_(self, "command_max", hi)
        if self.state_kind == "plant_estimate":
            if self.x_ref is None:
                raise ControllerDimensionError("x_ref", "is required when state_kind is 'plant_estimate'")
            set_(self, "x_ref", as_vector(self.x_ref, "x_ref", nd))
        elif self.x_ref is not None:
            raise ControllerDimensionError("x_ref", "is only meaningful when state_kind is 'plant_estimate'")
        set_(self, "metadata", dict(self.metadata))

    @property
    def n_outputs(self) -> int:
        """Number of measured outputs ``p`` the law reads."""
        return self.y_ref.shape[0]

    @property
    def n_inputs(self) -> int:
        """Number of commands ``m`` the law writes."""
        return self.u_ref.shape[0]

    @property
    def n_states(self) -> int:
        """Order of the discrete form (the state the runtime holds)."""
        return self.Ad.shape[0]

    @property
    def n_states_continuous(self) -> int:
        """Order of the continuous form."""
        return self.Ac.shape[0]

    def continuous_matrices(self) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
        """``(Ac, By, Bu, Cc, Dc)``."""
        return self.Ac, self.By, self.Bu, self.Cc, self.Dc

    def discrete_matrices(self) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
        """``(Ad, Byd, Bud, Cd, Dd)``."""
        return self.Ad, self.Byd, self.Bud, self.Cd, self.Dd


def unclipped(controller: LinearController) -> LinearController:
    """``controller`` without command limits: its output goes to the plant as computed.

    For a disturbance injected between the controller and the DAC (Hata 8.1.1), the plant's DAC and
    amplifier clip the sum, so the law must be free to command beyond the limits to cancel it. The
    metadata records ``clipped_by: "plant"``.
    """
    from dataclasses import replace

    infinite = np.full(controller.n_inputs, np.inf)
    return replace(controller, command_min=-infinite, command_max=infinite,
                   metadata={**controller.metadata, "clipped_by": "plant"})


def recentred(controller: LinearController, plant: Any) -> LinearController:
    """``controller`` with the operating point (``y_ref``, ``u_ref``, ``x_ref``) of ``plant`` (a
    ``LinearModel``), its feedback matrices untouched: a law designed on one plant run at the
    equilibrium of another (e.g. Hasegawa's 0.3 mm design levitating the 0.18 mm plate with that
    plate's bias voltages, as an integrator or the operator would set them).

    A plant with another state space than the law's estimator (a rig model with modes the design
    leaves out) keeps the law's ``x_ref``: that reference only names the estimator's own operating
    point (what a bumpless switch between estimating laws shifts by), while the operating point
    reaches the loop through ``y_ref`` and ``u_ref``."""
    from dataclasses import replace

    x_ref = controller.x_ref
    if x_ref is not None and np.asarray(plant.x_eq).shape == x_ref.shape:
        x_ref = np.asarray(plant.x_eq, dtype=float)
    return replace(controller, y_ref=np.asarray(plant.y_eq, dtype=float), u_ref=np.asarray(plant.u_eq, dtype=float),
                   x_ref=x_ref)

