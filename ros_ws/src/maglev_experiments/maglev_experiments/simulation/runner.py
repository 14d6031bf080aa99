"""The ROS-free closed-loop runner: the plant and controller cores in a plain loop.

It makes, per sample, exactly the calls the nodes make (``PlantSimulator.sample``,
``ControllerRuntime.step``, ``Protocol.excitation``, ``PlantSimulator.advance``), so a
lock-step ROS graph reproduces its gap samples; it is the reference the graph is
tested against and the fast path for studies that need no ROS.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from maglev_control import ControllerRuntime, design_controller
from maglev_control.controller import LinearController
from maglev_experiments.protocols import Protocol
from maglev_plant.models import PlantModel
from maglev_plant.models.base import PlantEvent
from maglev_plant.simulator import PlantSimulator


@dataclass(frozen=True)
class LoopRun:
    """Per-sample record: ``gap_m`` (N+1, channels) measured, ``command`` (N, m), ``state`` (N+1, n)."""

    time_s: np.ndarray
    gap_m: np.ndarray
    current_a: np.ndarray
    command: np.ndarray
    state: np.ndarray
    events: list[tuple[int, str]]
    switches: list[tuple[int, str]]

    @property
    def faulted(self) -> bool:
        return any(kind in ("CONTACT", "DROP") for _, kind in self.events)


def design(model: PlantModel, law: str, rate_hz: float, settings: dict[str, object] | None = None,
           setpoint_gap_m: float | None = None) -> LinearController:
    """Design and validate ``law`` for ``model`` at ``rate_hz`` (what the controller node does:
    :func:`maglev_control.design_controller` on the model linearised at ``setpoint_gap_m``)."""
    controller, _ = design_controller(model.linearize(setpoint_gap_m), law, 1.0 / rate_hz, settings or {},
                                  reject=False)
    return controller


def run_loop(
    model: PlantModel,
    controller: LinearController,
    *,
    rate_hz: float,
    duration_s: float,
    protocol: Protocol | None = None,
    initial_gap_offset_m: float = 0.0,
    switches: Sequence[tuple[float, LinearController]] = (),
    start: str = "setpoint",
) -> LoopRun:
    """Simulate ``duration_s`` of plant time; ``switches`` = (time_s, controller) switched in bumplessly;
    ``start``: ``"setpoint"`` or ``"rest"`` (on the catcher, coils off: a lift-off), as :class:`PlantSimulator`."""
    sim = PlantSimulator(model, rate_hz, initial_gap_offset_m, start)
    runtime = ControllerRuntime(controller)
    n = round(duration_s * rate_hz)
    nc = model.n_channels
    gaps = np.empty((n + 1, nc))
    currents = np.empty((n + 1, nc))
    commands = np.empty((n, sim.n_commands))
    states = np.empty((n + 1, sim.x.shape[0]))
    events: list[tuple[int, str]] = []
    applied_switches: list[tuple[int, str]] = []
    pending = sorted(switches, key=lambda s: s[0])
    for k in range(n + 1):
        s = sim.sample()
        gaps[k], currents[k], states[k] = s.gap_measured_m, s.current_a, s.state
        if k == n:
            break
        y = np.concatenate([s.gap_measured_m, s.current_a])
        while pending and k * sim.dt_s >= pending[0][0]:
            _, new = pending.pop(0)
            if k == 0:  # as the node does before its first sample: start the law at rest
                runtime = ControllerRuntime(new)
            else:
                runtime.switch_to(new, y, commands[k - 1])
            applied_switches.append((k, new.name))
        command, _ = runtime.step(y)
        commands[k] = command
        exc = protocol.excitation(k * sim.dt_s, sim.dt_s) if protocol is not None else None
        force = exc.force_n if exc is not None else 0.0
        offset = np.full(sim.n_commands, exc.actuator_offset) if exc is not None and exc.actuator_offset else None
        result = sim.advance(command, force, offset)
        if result.event != PlantEvent.NONE:
            events.append((k + 1, result.event.name))
    time_s = np.arange(n + 1) * sim.dt_s
    return LoopRun(time_s, gaps, currents, commands, states, events, applied_switches)
