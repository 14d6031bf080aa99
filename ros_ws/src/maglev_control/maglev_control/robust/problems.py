"""Robust-control problems: a generalized plant with its block structure, by name.

A ``MuProblem`` holds ``P`` with inputs ``[w (uncertainty), d (performance), u]`` and
outputs ``[z (uncertainty), e (performance), y]``, the structure of ``diag(Delta, Delta_perf)``
(the performance block is the last block), the nominal loop ``u -> y`` and the operating
point the linearisation belongs to. Problems are registered by name (``register_problem``)
and built on demand (``get_problem``), so the plant model is loaded only when needed. Packages
register theirs through the ``maglev.mu_problems`` entry-point group (:data:`ENTRY_POINT_GROUP`),
loaded on the first lookup.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import control as ct
import numpy as np

from maglev_control.robust.blocks import BlockStructure
from maglev_control.robust.errors import DimensionError, UnknownNameError
from maglev_control.robust.systems import as_ss, lft_lower


@dataclass(frozen=True)
class MuProblem:
    """A mu analysis / synthesis problem (see the module docstring for the channel order).

    ``freq_rad_s`` (F,) is the default analysis grid; ``nominal`` is the plant from the
    control input (V) to the measurement (m); ``operating_point`` maps names with units
    (``gap_m``, ``current_a``, ``voltage_v``) to values; ``reference`` holds published
    numbers to compare with (name -> value).
    """

    name: str
    plant: ct.StateSpace
    structure: BlockStructure
    nmeas: int
    ncon: int
    freq_rad_s: np.ndarray
    nominal: ct.StateSpace
    operating_point: dict[str, float]
    plant_model: str = ""
    parameter_set: str = ""
    description: str = ""
    reference: dict[str, float] = field(default_factory=dict)
    export: Callable[[Any, ct.StateSpace, dict[str, Any]], Any] | None = None
    """``export(path, k, design)`` writes a designed ``k`` as the controller file the node runs
    (``None``: the single-channel form, gap error (m) -> coil voltage deviation (V))."""

    def __post_init__(self) -> None:
        p = as_ss(self.plant, "plant")
        nz, nw = self.structure.n_z, self.structure.n_w
        if p.noutputs != nz + self.nmeas or p.ninputs != nw + self.ncon:
            raise DimensionError(
                "plant",
                f"is {p.noutputs}x{p.ninputs}; the structure {self.structure.spec!r} "
                f"with nmeas={self.nmeas}, ncon={self.ncon} needs {nz + self.nmeas}x"
                f"{nw + self.ncon}",
            )
        object.__setattr__(self, "plant", p)
        object.__setattr__(self, "freq_rad_s", np.asarray(self.freq_rad_s, dtype=float))

    @property
    def rs_structure(self) -> BlockStructure:
        """The uncertainty blocks only (robust stability)."""
        return self.structure.without_last()

    @property
    def n_perf(self) -> tuple[int, int]:
        """(rows, cols) of the performance block: (disturbances d, errors e)."""
        b = self.structure.blocks[-1]
        return b.rows, b.cols

    def closed_loop(self, k: ct.StateSpace) -> ct.StateSpace:
        """``F_l(P, K)``: [w, d] -> [z, e] with ``u = K y``."""
        return lft_lower(self.plant, k, self.nmeas, self.ncon)

    def nominal_loop_stable(self, k: ct.StateSpace) -> bool:
        """True if ``K`` stabilises ``P`` (all closed-loop poles in the open left half plane)."""
        a = self.closed_loop(k).A
        return bool(a.shape[0] == 0 or np.max(np.linalg.eigvals(a).real) < 0)


_REGISTRY: dict[str, Callable[[], MuProblem]] = {}


def register_problem(name: str, builder: Callable[[], MuProblem]) -> None:
    """Register ``builder`` (no arguments, returns a ``MuProblem``) under ``name``."""
    _REGISTRY[name] = builder


def list_problems() -> list[str]:
    _load_builtin()
    return sorted(_REGISTRY)


def get_problem(name: str) -> MuProblem:
    """Build the problem registered under ``name`` (e.g. ``"hata1998-structured"``)."""
    _load_builtin()
    try:
        builder = _REGISTRY[name]
    except KeyError:
        raise UnknownNameError(
            f"no mu problem named {name!r}; known: {', '.join(sorted(_REGISTRY))}"
        ) from None
    return builder()


#: Entry-point group through which packages register problems: each entry names a module whose
#: import calls :func:`register_problem` (``maglev_experiments`` registers the papers' problems).
ENTRY_POINT_GROUP = "maglev.mu_problems"
_loaded_entry_points = False


def _load_builtin() -> None:
    """Import every module of the ``maglev.mu_problems`` entry-point group once (plugins in the
    Python sense: this package names none of them, and depends on none)."""
    global _loaded_entry_points
    if _loaded_entry_points:
        return
    _loaded_entry_points = True
    from importlib.metadata import entry_points

    for entry in entry_points(group=ENTRY_POINT_GROUP):
        entry.load()
