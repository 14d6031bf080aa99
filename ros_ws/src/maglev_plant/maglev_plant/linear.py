"""Linearised plant description shared by the controller designs and the analyses.

``LinearModel`` is what ``PlantModel.linearize`` returns and what every control-law
design consumes; it carries the operating point so that deviation coordinates
(``x - x_eq``, ``u - u_eq``, ``y - y_eq``) are never guessed.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from maglev_plant.errors import ModelDimensionError

FloatArray = NDArray[np.float64]


def _matrix(value: object, name: str, shape: tuple[int, int]) -> FloatArray:
    arr = np.atleast_2d(np.asarray(value, dtype=float))
    if arr.shape != shape:
        raise ModelDimensionError(f"{name} has shape {arr.shape}, expected {shape}")
    if not np.all(np.isfinite(arr)):
        raise ModelDimensionError(f"{name} has non-finite entries")
    return arr


def _vector(value: object, name: str, length: int) -> FloatArray:
    arr = np.asarray(value, dtype=float).reshape(-1)
    if arr.shape != (length,):
        raise ModelDimensionError(f"{name} has length {arr.shape[0]}, expected {length}")
    if not np.all(np.isfinite(arr)):
        raise ModelDimensionError(f"{name} has non-finite entries")
    return arr


#: The kinds a state or an output can be (:attr:`LinearModel.state_kinds`); "voltage" is an
#: amplifier's output (a lag between the command and the coil).
KINDS = ("position", "velocity", "current", "voltage")


@dataclass(frozen=True)
class LinearModel:
    """Continuous-time linearisation ``dx = A dx + B du``, ``dy = C dx + D du``.

    Shapes: ``A`` (n, n), ``B`` (n, m), ``C`` (p, n), ``D`` (p, m), where ``n`` is the
    number of states, ``m`` the number of actuator commands (coil current in A or coil
    voltage in V, see ``command_mode``) and ``p`` the number of measured outputs
    (gaps in m, then coil currents in A). ``E`` (n, q) maps the external force inputs
    (N) that are not commands. ``x_eq``, ``u_eq``, ``y_eq`` is the operating point.
    """

    A: FloatArray
    B: FloatArray
    C: FloatArray
    D: FloatArray
    E: FloatArray
    x_eq: FloatArray
    u_eq: FloatArray
    y_eq: FloatArray
    state_names: tuple[str, ...]
    input_names: tuple[str, ...]
    output_names: tuple[str, ...]
    disturbance_names: tuple[str, ...] = ()
    command_mode: str = "current"
    command_min: FloatArray = field(default_factory=lambda: np.empty(0))
    command_max: FloatArray = field(default_factory=lambda: np.empty(0))
    #: What each state and each output is (``"position"``, ``"velocity"`` or ``"current"``),
    #: declared by the model: the laws choose their weights and noise by kind.
    state_kinds: tuple[str, ...] = ()
    output_kinds: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        n = np.atleast_2d(np.asarray(self.A)).shape[0]
        m = len(self.input_names)
        p = len(self.output_names)
        q = len(self.disturbance_names)
        if len(self.state_names) != n:
            raise ModelDimensionError(f"state_names has {len(self.state_names)} names for {n} states")
        set_ = object.__setattr__
        set_(self, "A", _matrix(self.A, "A", (n, n)))
        set_(self, "B", _matrix(self.B, "B", (n, m)))
        set_(self, "C", _matrix(self.C, "C", (p, n)))
        set_(self, "D", _matrix(self.D, "D", (p, m)))
        set_(self, "E", np.asarray(self.E, dtype=float).reshape(n, q))
        set_(self, "x_eq", _vector(self.x_eq, "x_eq", n))
        set_(self, "u_eq", _vector(self.u_eq, "u_eq", m))
        set_(self, "y_eq", _vector(self.y_eq, "y_eq", p))
        lo = np.full(m, -np.inf) if np.size(self.command_min) == 0 else self.command_min
        hi = np.full(m, np.inf) if np.size(self.command_max) == 0 else self.command_max
        set_(self, "command_min", np.asarray(lo, dtype=float).reshape(m))
        set_(self, "command_max", np.asarray(hi, dtype=float).reshape(m))
        for name, kinds, count in (("state_kinds", self.state_kinds, n), ("output_kinds", self.output_kinds, p)):
            if len(kinds) != count or not set(kinds) <= set(KINDS):
                raise ModelDimensionError(f"{name} must give one of {KINDS} for each of the {count} entries, "
                                          f"got {kinds!r}")
        if self.command_mode not in ("current", "voltage"):
            raise ModelDimensionError(f"command_mode must be 'current' or 'voltage', not {self.command_mode!r}")

    @property
    def n_states(self) -> int:
        return self.A.shape[0]

    @property
    def n_inputs(self) -> int:
        return self.B.shape[1]

    @property
    def n_outputs(self) -> int:
        return self.C.shape[0]

    def poles(self) -> np.ndarray:
        """Open-loop poles (eigenvalues of ``A``), rad/s."""
        return np.linalg.eigvals(self.A)
