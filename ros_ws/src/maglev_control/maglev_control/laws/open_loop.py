"""``open_loop``: a fixed command on every channel, no feedback.

What an identification experiment runs (Hata 1998 ch. 5: the drop-off current of a body held on a
shim, the coil's sine test through a series resistor): the controller sends ``command`` (A or V, the
plant's command unit; default 0: the coil off) on every channel at every sample, whatever it
measures, and the experiment node drives the coil through the plant's ``actuator_offset``, which the
plant adds ahead of its DAC.

It does not levitate anything: the maglev plants are open-loop unstable, so the acceptance check of
the other laws (a stable nominal loop at the node's rate) does not apply to it
(``ControlLaw.stabilising`` is False); the command must lie within the amplifier's limits.

Switching: to ``open_loop`` the first command is ``command`` itself (there is no state to match the
last command with: the switch report's ``command_jump`` says by how much it jumped); from
``open_loop`` to a feedback law the new law's state is matched to the last (fixed) command, as for
any switch (:mod:`maglev_control.bumpless`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from maglev_control.controller import LinearController
from maglev_control.errors import SettingsError
from maglev_control.plant_info import command_unit
from maglev_control.registry import ControlLaw, register_law
from maglev_control.settings import LawSettings, setting
from maglev_plant.linear import LinearModel


@dataclass(frozen=True)
class OpenLoopSettings(LawSettings):
    """The fixed command of the open-loop law."""

    command: float = setting(0.0, "fixed command sent on every channel, no feedback (0: coil off)", unit="{u}")


@register_law
class OpenLoopLaw(ControlLaw):
    """A constant command ``u = command`` on every channel: no state, no feedback (``Dd = 0``)."""

    name = "open_loop"
    settings_type = OpenLoopSettings
    description = "fixed command, no feedback (identification experiments drive the coil on top of it)"
    stabilising: ClassVar[bool] = False

    def _design(self, plant: LinearModel, dt_s: float, settings: LawSettings) -> LinearController:
        assert isinstance(settings, OpenLoopSettings)
        m, p = plant.n_inputs, plant.n_outputs
        command = np.full(m, settings.command)
        lo, hi = np.asarray(plant.command_min, dtype=float), np.asarray(plant.command_max, dtype=float)
        outside = np.flatnonzero((command < lo) | (command > hi))
        if outside.size:
            j, unit = int(outside[0]), command_unit(plant)
            raise SettingsError("command", f"{settings.command!r} {unit} lies outside the amplifier's limits "
                                           f"[{float(lo[j])!r}, {float(hi[j])!r}] {unit}")
        return LinearController(
            name=self.name, dt_s=dt_s,
            Ac=np.zeros((0, 0)), By=np.zeros((0, p)), Bu=np.zeros((0, m)), Cc=np.zeros((m, 0)), Dc=np.zeros((m, p)),
            Ad=np.zeros((0, 0)), Byd=np.zeros((0, p)), Bud=np.zeros((0, m)), Cd=np.zeros((m, 0)), Dd=np.zeros((m, p)),
            y_ref=plant.y_eq, u_ref=command, command_min=plant.command_min, command_max=plant.command_max,
            metadata={"law": self.name, **settings.as_dict(), "command_mode": plant.command_mode, "feedback": False},
        )
