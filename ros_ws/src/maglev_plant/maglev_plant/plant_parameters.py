"""The plant node's ROS parameters: names, defaults (their types are the parameters'), descriptions,
which are read-only, and the checks a start-up value must pass. One table, so the node, the launch
files' test and a reader all see the same list.

Identification (Hata 1998 ch. 5; ``PlantSimulator.set_fixture``, ``set_series_resistance`` and
``MeasurementNoise``): ``fixture_gap_m`` (0 = none) engages a fixture, seating the body on its shim
(each time it is set, also to the same value), and ``fixture_travel_m`` is the fall to its floor (set
while a fixture is engaged, it re-engages it, seating the body again); ``series_resistor_ohm`` puts
a resistor in series with a voltage-driven coil; ``gap_noise_m``, ``current_noise_a`` and
``noise_seed`` (read-only) add seeded sensor noise. The node validates a change in its on-set
callback (a rejected one changes nothing and its reason names the parameter) and applies it there,
between two samples (:mod:`maglev_plant.rig_options`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from rcl_interfaces.msg import ParameterDescriptor

from maglev_plant.errors import MaglevPlantError
from maglev_plant.simulator import DEFAULT_FIXTURE_TRAVEL_M

__all__ = ["PLANT_PARAMETERS", "PlantParameter", "declare_plant_parameters"]


@dataclass(frozen=True)
class PlantParameter:
    """One parameter of the plant node; ``default`` gives its type."""

    name: str
    default: float | int | str | bool
    description: str
    read_only: bool = False


_P = PlantParameter
PLANT_PARAMETERS: tuple[PlantParameter, ...] = (
    _P("model", "ball_inoue", "Plant model: ball_inoue | ball_hata", True),
    _P("params", "", "Parameter set name or YAML path ('' = the model's default set)", True),
    _P("rate_hz", 1000.0, "Sample rate in Hz (held-input period 1/rate_hz)", True),
    _P("mode", "lockstep", "lockstep | realtime", True),
    _P("initial_gap_offset_m", 0.0, "Initial gap minus the equilibrium gap, m", True),
    _P("wait_for_force", False, "Lock-step also waits for the force of each sample"),
    _P("duration_s", 0.0, "Stop advancing after this simulated time, s (0 = never)"),
    _P("publish_state", True, "Publish the truth state on plant_state every sample"),
    _P("publish_clock", True, "Publish /clock every sample"),
    _P("state_decimation", 1, "Publish plant_state and /clock on every N-th sample only (1 = every sample); "
       "gap and coil_current always go out every sample", True),
    _P("peer_timeout_s", 3.0, "Lock-step: a peer silent this long is a PEER_TIMEOUT, s"),
    _P("fixture_gap_m", 0.0, "Gap of a fixture's shim the body is held against, m (0 = no fixture; ball "
       "models): each set seats the body there at rest (also to the same value); the body leaves it "
       "(FIXTURE_RELEASED) when the magnetic force falls below its weight"),
    _P("fixture_travel_m", DEFAULT_FIXTURE_TRAVEL_M, "Fall from a fixture's shim to its floor, m (0 = the body "
       "clamped at fixture_gap_m); set while a fixture is engaged, it re-engages it, seating the body on the "
       "shim again"),
    _P("series_resistor_ohm", 0.0, "Resistor in series with the coil, ohm (0 = none; voltage-driven models): "
       "e = (R + r) i + L di/dt (Hata eq. 5.3, r = 1.30 ohm)"),
    _P("gap_noise_m", 0.0, "Rms of Gaussian noise added to each gap ahead of the ADC, m (0 = none; "
       "plant_state stays the truth)", True),
    _P("current_noise_a", 0.0, "Rms of Gaussian noise added to each published coil current, A (0 = none)", True),
    _P("noise_seed", 0, "Seed of the measurement noise (integer >= 0): the same seed gives the same noise at "
       "each sample index", True),
)


def declare_plant_parameters(node: Any) -> dict[str, Any]:
    """Declare :data:`PLANT_PARAMETERS` on ``node``; their start-up values by name, checked.

    Raises
    ------
    MaglevPlantError
        A mode, decimation, rate, duration or peer timeout out of range (named).
    """
    values = {p.name: node.declare_parameter(p.name, p.default, ParameterDescriptor(
        description=p.description, read_only=p.read_only)).value for p in PLANT_PARAMETERS}
    if values["mode"] not in ("lockstep", "realtime"):
        raise MaglevPlantError(f"mode must be 'lockstep' or 'realtime', not {values['mode']!r}")
    if values["state_decimation"] < 1:
        raise MaglevPlantError(f"state_decimation must be an integer >= 1, not {values['state_decimation']}")
    for name in ("rate_hz", "peer_timeout_s", "duration_s"):
        value, may_be_zero = values[name], name == "duration_s"
        if not (math.isfinite(value) and value >= 0.0) or (not may_be_zero and value == 0.0):
            allowed = ">= 0 (0 = never stop)" if may_be_zero else "> 0"
            raise MaglevPlantError(f"{name} must be a finite number {allowed}, not {value!r}")
    return values
