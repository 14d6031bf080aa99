"""Adapter: a toolkit plant model + a toolkit control law -> :class:`~.system.ForcedSystem`.

``build_loop(LoopSpec(...))`` loads the plant with :func:`maglev_plant.models.load_model`, designs the
controller with :func:`maglev_control.get_law` on the plant's linearisation, and composes their
compiled kernels (:mod:`.closed_loop`: the continuous form there, the sampled-data form in :mod:`.sampled`).
The equations are those of the nodes; nothing is re-typed here.

Continuable parameters: ``f0_n``; every numeric field of the plant's parameter set (the controller
is kept as designed for the nominal plant: the node's gains do not follow the plant); every numeric
setting of the law (the controller is re-designed). Aliases: :data:`ALIASES`.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from maglev_control.kernel import Form as KernelForm
from maglev_control.kernel import pack_controller
from maglev_experiments.simulation.orbits.closed_loop import closed_loop_kernels, dims_of, pack
from maglev_experiments.simulation.orbits.errors import OptionError, SystemDefinitionError
from maglev_experiments.simulation.orbits.sampled import sampled_system
from maglev_experiments.simulation.orbits.system import ForcedSystem, forced_response_scale, stable_step_s

FloatArray = NDArray[np.float64]
Form = Literal["continuous", "sampled"]
ALIASES = {"alpha": "current_lag_s", "f0": "f0_n", "kP": "kp", "kD": "kd"}
STIFF_STEPS = 4.0  # use the L-stable SDIRK3 when RK4 would need this many times the requested steps


@dataclass(frozen=True)
class LoopSpec:
    """What closed loop to build.

    Attributes
    ----------
    model : str
        Registered plant model (``"ball_inoue"``).
    params : str or None
        Parameter set name or YAML path (None: the model's default set).
    controller : str
        Registered control law (``"pd"``).
    overrides : mapping
        Plant parameter overrides ``{field: value}`` (SI; aliases allowed).
    settings : mapping
        Control-law settings ``{name: value}``.
    f0_n : float
        Forcing amplitude (N), force on the body, positive opens the gap.
    form : {"continuous", "sampled"}
        Continuous controller form or the node's discrete law with a held command.
    dt_s : float
        Controller sample period (s): the discrete form's period (also passed to the design).
    steps_per_period : int
        Minimum integration steps per forcing period (continuous form).
    substep_s : float
        Longest RK4 substep of the plant inside a sample (sampled form), s. 250 us (4 substeps at
        1 kHz) by default; the plant node's own integrator uses the parameter set's
        ``max_substep_s`` and holds the force over the sample, where this form follows the cosine.
    """

    model: str
    params: str | None = None
    controller: str = "pd"
    overrides: Mapping[str, float] = field(default_factory=dict)
    settings: Mapping[str, Any] = field(default_factory=dict)
    f0_n: float = 0.98
    form: Form = "continuous"
    dt_s: float = 1e-3
    steps_per_period: int = 128
    substep_s: float = 2.5e-4

    def __post_init__(self) -> None:
        if self.form not in ("continuous", "sampled"):
            raise OptionError("form", f"must be 'continuous' or 'sampled', not {self.form!r}")
        if not (math.isfinite(self.dt_s) and self.dt_s > 0.0):
            raise OptionError("dt_s", f"must be finite and > 0, not {self.dt_s}")
        if not (math.isfinite(self.substep_s) and self.substep_s > 0.0):
            raise OptionError("substep_s", f"must be finite and > 0, not {self.substep_s}")
        if not (math.isfinite(self.f0_n) and self.f0_n >= 0.0):
            raise OptionError("f0_n", f"must be finite and >= 0, not {self.f0_n}")
        object.__setattr__(
            self, "overrides", {ALIASES.get(k, k): float(v) for k, v in self.overrides.items()}
        )
        object.__setattr__(self, "settings", {ALIASES.get(k, k): v for k, v in self.settings.items()})


def _numeric_fields(obj: Any) -> list[str]:
    return [
        f.name
        for f in dataclasses.fields(obj)
        if isinstance(getattr(obj, f.name), float) and not f.name.startswith("_")
    ]


def _design(spec: LoopSpec, plant: Any, settings: Mapping[str, Any]) -> Any:
    from maglev_control import design_controller

    lin = plant.linearize()
    controller, _ = design_controller(lin, spec.controller, spec.dt_s, dict(settings), validate=False, reject=False)
    return controller, lin


def build_loop(spec: LoopSpec) -> ForcedSystem:
    """The forced closed loop of ``spec`` as a :class:`ForcedSystem` (state: plant states, then the
    controller states; amplitude: ``max |gap - gap_eq|``)."""
    from maglev_plant.models import load_model

    plant = load_model(spec.model, spec.params, dict(spec.overrides))
    ctrl, lin = _design(spec, plant, spec.settings)
    if np.any(lin.D != 0.0):
        raise SystemDefinitionError("D", "the plant output must not feed through the command (D = 0)")
    kern = plant.kernels()
    form: KernelForm = "continuous" if spec.form == "continuous" else "discrete"
    nc = pack_controller(ctrl, form, limits=False).n_states
    dims = dims_of(lin.n_states, lin.n_inputs, lin.n_outputs, nc, kern.params.size)

    def packer(plant_params: FloatArray, controller: Any) -> FloatArray:
        return pack(plant_params, lin.C, pack_controller(controller, form, limits=False))

    p0 = packer(kern.params, ctrl)
    setters: dict[str, Callable[[float], FloatArray]] = {}
    values: dict[str, float] = {}
    for name in _numeric_fields(plant.params):

        def plant_setter(value: float, name: str = name) -> FloatArray:
            moved = load_model(spec.model, plant.params, {name: value})
            return packer(moved.kernels().params, ctrl)

        setters[name], values[name] = plant_setter, float(getattr(plant.params, name))
    for name, value in dataclasses.asdict(ctrl_settings(spec, lin)).items():
        if isinstance(value, float) and name not in setters:

            def law_setter(v: float, name: str = name) -> FloatArray:
                redesigned, _ = _design(spec, plant, {**spec.settings, name: v})
                return packer(kern.params, redesigned)

            setters[name], values[name] = law_setter, value
    z_eq = np.concatenate([lin.x_eq, np.zeros(nc)])
    gap_ref = float(ctrl.y_ref[0])
    if spec.form == "continuous":
        field_k, jac_k = closed_loop_kernels(kern.rhs, kern.jac, dims)
        a_cl = np.asarray(jac_k(0.0, z_eq, 0.0, p0)[0])
        scale = forced_response_scale(a_cl, np.asarray(jac_k(0.0, z_eq, 0.0, p0)[1]), max(spec.f0_n, 1e-3))
        h_rk4 = stable_step_s(a_cl)
        stiff = 1.0 / (h_rk4 * 20.0) > STIFF_STEPS * spec.steps_per_period  # at a 20 Hz forcing
        return ForcedSystem.continuous(
            f"{spec.model}+{spec.controller}",
            field_k,
            jac_k,
            p0,
            method="sdirk3" if stiff else "rk4",
            state_names=(*lin.state_names, *(f"controller_{i}" for i in range(nc))),
            z_eq=z_eq,
            obs_index=0,
            obs_ref=gap_ref,
            state_scale=scale,
            f0_n=spec.f0_n,
            steps_per_period=spec.steps_per_period,
            max_step_s=math.inf if stiff else h_rk4,
            param_setters=setters,
            param_values=values,
        )
    return sampled_system(spec, kern, lin, ctrl, dims, p0, z_eq, setters, values)


def ctrl_settings(spec: LoopSpec, lin: Any) -> Any:
    """The law's settings object for ``spec`` (defaults for the plant, then ``spec.settings``)."""
    from maglev_control import get_law

    return get_law(spec.controller).make_settings(lin, dict(spec.settings))
