"""Laws that run a designed controller file: ``hinf`` and ``mu`` (designs of maglev_control.robust).

The file (``maglev_control.robust.controller_file``) holds the continuous controller
``u_dev = K(s) y_dev`` and the plant it was designed for; loading it rejects a malformed file,
wrong dimensions, non-finite entries and a controller that does not stabilise its own nominal
plant, naming the field. Here its inputs are mapped onto the node's measured outputs by name
(``gap_error_m`` -> the gap, ``current_error_a`` -> the coil current, or, without names, the
first outputs in order), the discrete form is the file's discretisation at the node's period,
and the operating point is the node's linearisation (so a set-point change re-uses the design
around the new equilibrium). Bumpless switching is the runtime's generic rule.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from maglev_control.controller import LinearController
from maglev_control.errors import LawDesignError
from maglev_control.plant_info import operating_point
from maglev_control.registry import ControlLaw, register_law
from maglev_control.settings import LawSettings, setting
from maglev_plant.linear import LinearModel

# File input names -> the plant output they measure (deviation from the operating point).
_INPUT_OUTPUT = {"gap_error_m": "gap", "gap_dev_m": "gap", "current_error_a": "coil_current",
                 "current_dev_a": "coil_current"}


@dataclass(frozen=True)
class FileLawSettings(LawSettings):
    """Which controller file to run and how to sample it."""

    controller_file: str = setting("", "Controller file (.npz, maglev-controller format) to run")
    discretization: str = setting(
        "bilinear", "Sampling of the file's continuous controller at the node's period",
        choices=("bilinear", "zoh"))


def _input_columns(names: tuple[str, ...], plant: LinearModel) -> list[int]:
    """Plant output index for each controller input."""
    columns = []
    for i, name in enumerate(names):
        if name in plant.output_names:  # a plant output by its own name (gap_0_m, coil_current_3_a, ...)
            columns.append(plant.output_names.index(name))
            continue
        kind = _INPUT_OUTPUT.get(name)
        if kind is None:
            columns.append(i)
            continue
        matches = [j for j, out in enumerate(plant.output_names) if out.startswith(kind)]
        if not matches:
            raise LawDesignError(f"controller input {name!r} has no matching plant output in {plant.output_names}")
        columns.append(matches[0])
    if len(set(columns)) != len(columns) or max(columns, default=-1) >= plant.n_outputs:
        raise LawDesignError(f"controller inputs {names} do not map onto the plant outputs {plant.output_names}")
    return columns


class _FileLaw(ControlLaw):
    kind: ClassVar[str]
    settings_type = FileLawSettings

    def _design(self, plant: LinearModel, dt_s: float, settings: LawSettings) -> LinearController:
        from maglev_control.robust import ControllerFileError, discretize, load_controller_file

        assert isinstance(settings, FileLawSettings)
        field = f"{self.name}.controller_file"
        if not settings.controller_file:
            raise LawDesignError(f"{field} is empty: give the {self.name} design to run")
        try:
            cf = load_controller_file(settings.controller_file)
        except (ControllerFileError, OSError, ValueError) as exc:
            raise LawDesignError(f"{field} {settings.controller_file!r}: {exc}") from None
        where = f"{field} {settings.controller_file!r}"
        if cf.kind != self.kind:
            raise LawDesignError(f"{where}: the file holds a {cf.kind!r} design, this law runs {self.kind!r}")
        n, n_y, n_u = cf.a.shape[0], cf.b.shape[1], cf.c.shape[0]
        if n_u != plant.n_inputs:
            raise LawDesignError(f"{where}: the controller has {n_u} commands, the plant takes {plant.n_inputs}")
        try:
            columns = _input_columns(tuple(cf.input_names) or tuple(f"y{i}" for i in range(n_y)), plant)
        except LawDesignError as exc:
            raise LawDesignError(f"{where}: {exc}") from None
        ad, bd, cd, dd = discretize(cf.a, cf.b, cf.c, cf.d, dt_s, settings.discretization)

        def spread(block: np.ndarray) -> np.ndarray:  # controller inputs -> all plant outputs
            out = np.zeros((block.shape[0], plant.n_outputs))
            out[:, columns] = block
            return out

        return LinearController(
            name=self.name, dt_s=dt_s,
            Ac=cf.a, By=spread(cf.b), Bu=np.zeros((n, n_u)), Cc=cf.c, Dc=spread(cf.d),
            Ad=ad, Byd=spread(bd), Bud=np.zeros((ad.shape[0], n_u)), Cd=cd, Dd=spread(dd),
            **operating_point(plant),
            state_kind="internal",
            metadata={"law": self.name, **settings.as_dict(), "kind": cf.kind, "order": n,
                      "input_names": list(cf.input_names), "design_operating_point": cf.operating_point,
                      "design": cf.design},
        )


@register_law
class HinfLaw(_FileLaw):
    """An H-infinity design loaded from a controller file."""

    name = "hinf"
    kind = "hinf"
    description = "H-infinity controller from a file (maglev mu design ... / maglev_control.robust.hinf)"


@register_law
class MuLaw(_FileLaw):
    """A mu (D-K or D,G-K) design loaded from a controller file."""

    name = "mu"
    kind = "mu"
    description = "mu controller from a file (maglev mu design PROBLEM --method dk|dgk --out FILE)"
