"""Where the five magnet pairs of ``plate_hasegawa`` sit: the construction behind the shipped positions.

Hasegawa et al. (2006) hang the plate under 5 pairs of electromagnets on 3 frames with a gap sensor
between the two magnets of each pair; the figure with the positions did not survive. The shipped
layout is built here from the printed loads, so a user can rebuild it at another pair pitch:

- three frames along x at ``y = -b, 0, +b``; pairs 1..4 at ``(+a, +b), (-a, +b), (-a, -b), (+a, -b)``,
  pair 5 at the centre; the two magnets of a pair at ``x_c -+ pitch / 2``, the sensor at ``(x_c, y_c)``;
- ``b`` solves ``4 F1 Y2(b / L_y) + F5 Y2(0) = 0`` (no static load on the (0,2) mode), ``a`` solves
  ``2 F1 (X2((a - d) / L_x) + X2((a + d) / L_x)) + F5 X2(d / L_x) = 0`` with ``d = pitch / 2`` (none on
  (2,0)), ``X2 = Y2`` the first elastic free-free beam function and ``F1, F5`` Table 1's pair loads;
  pitch, roll and twist loads vanish by symmetry, so the 5-mode plate hangs flat at 5 mm.

``pair_pitch_m`` is the one free choice; ``maglev_experiments.repro.hasegawa2006.holding`` shows what
it decides (whether any law can hold the rig's many-mode plate).
"""

from __future__ import annotations

from collections.abc import Callable

from scipy.optimize import brentq

from maglev_plant.errors import ModelArgumentError
from maglev_plant.models.plate_modes import beam_function

__all__ = ["SHIPPED_PAIR_PITCH_M", "frame_layout"]

#: Pair pitch of the shipped parameter sets (m): 5 mm inside the widest (45 mm) at which the 21-mode
#: rig plate has no right-half-plane transmission zero from 0.15 to 0.3 mm (see the holding study).
SHIPPED_PAIR_PITCH_M = 0.04
#: Table 1: load of pairs 1..4 and of pair 5 at the 5 mm equilibrium (N).
TABLE1_SIDE_FORCE_N = 1.85
TABLE1_CENTRE_FORCE_N = 3.21


def _root(f: Callable[[float], float], lo: float, hi: float, name: str) -> float:
    if f(lo) * f(hi) > 0:
        raise ModelArgumentError(name, "no frame position zeroes the bending load for this pitch and plate")
    return float(brentq(f, lo, hi, xtol=1e-16, rtol=1e-15, maxiter=200))


def frame_layout(pair_pitch_m: float = SHIPPED_PAIR_PITCH_M, *, length_x_m: float = 0.8, length_y_m: float = 0.6,
                 side_force_n: float = TABLE1_SIDE_FORCE_N,
                 centre_force_n: float = TABLE1_CENTRE_FORCE_N) -> dict[str, tuple[float, ...]]:
    """Magnet and sensor positions (m, from the plate centre) of the three-frame layout at
    ``pair_pitch_m`` (centre-to-centre distance of a pair's two magnets): the keys
    ``magnet_x_m``, ``magnet_y_m`` (10 each, pair c: magnets 2c, 2c + 1), ``sensor_x_m``,
    ``sensor_y_m`` (5 each) of :class:`~maglev_plant.models.plate_hasegawa.PlateParameters`."""
    if not 0 < pair_pitch_m < 0.3 * length_x_m:
        raise ModelArgumentError("pair_pitch_m", f"must lie in (0, {0.3 * length_x_m:g}) m, not {pair_pitch_m!r}")
    for name, value in (("length_x_m", length_x_m), ("length_y_m", length_y_m), ("side_force_n", side_force_n),
                        ("centre_force_n", centre_force_n)):
        if not value > 0:
            raise ModelArgumentError(name, f"must be positive, not {value!r}")
    d = 0.5 * pair_pitch_m

    def x2(s: float) -> float:
        return float(beam_function(2, s))

    b = _root(lambda y: 4 * side_force_n * x2(y / length_y_m) + centre_force_n * x2(0.0),
              1e-3, 0.5 * length_y_m, "length_y_m")
    a = _root(lambda x: 2 * side_force_n * (x2((x - d) / length_x_m) + x2((x + d) / length_x_m))
              + centre_force_n * x2(d / length_x_m), d, 0.5 * length_x_m - d, "pair_pitch_m")
    signs = ((1, 1), (-1, 1), (-1, -1), (1, -1))
    magnet_x = [s * a + o for s, _ in signs for o in (-d, d)] + [-d, d]
    magnet_y = [t * b for _, t in signs for _ in range(2)] + [0.0, 0.0]
    return {"magnet_x_m": tuple(magnet_x), "magnet_y_m": tuple(magnet_y),
            "sensor_x_m": (*(s * a for s, _ in signs), 0.0),
            "sensor_y_m": (*(t * b for _, t in signs), 0.0)}
