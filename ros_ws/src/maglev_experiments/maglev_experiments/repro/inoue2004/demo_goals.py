"""Inoue et al.'s main experiment as goals of the experiment node: what ``maglev demo`` runs.

The ball of Inoue et al. (2004), theory parameters (eq. 10), PD control (eq. 8), forced by the
voice coil with f0 = 0.98 N (Fig. 3): a stepped sweep down through the main resonance, then up
again, the state carried over from step to step.

Choices, checked first with the compiled ROS-free loop (``simulation.compiled``, same kernels):

- 5 kHz. At 1 kHz the sampled-data loop shows no period doubling at all on the branch from high
  frequency (it stays period 1 down to 11.6 Hz); at 2 kHz it doubles at 11.9 Hz, at 5 kHz at
  12.05-12.10 Hz, at 10 kHz at 12.10-12.125 Hz. The paper's point C is between 12.3 and 12.2 Hz
  (Fig. 6), so 5 kHz is within 0.05 Hz of this model's fast-sampling limit.
- The current command is not clipped (``command_min_a = -10 A``, as the paper's model (5), (9)
  has no limit): with the shipped 0 A floor the high-amplitude branch (which needs commands down
  to -1.8 A) is cut off and falls to the low branch at 13.6 Hz, without period doubling.
- Steps: down 15.0 -> 12.4 Hz by 0.2 Hz (the first with 30 settle periods, from rest),
  12.3 -> 12.0 by 0.05, 11.99 -> 11.90 by 0.01 Hz; up 11.9 -> 14.3 by 0.3 Hz and 14.4 -> 14.8
  by 0.1 Hz, one goal per segment (the held lock-step plant carries the state over exactly).
  12 settle + 8 measured forcing periods per step, 12 + 12 in the 0.01 Hz segment. Coarser
  steps near the end of the high branch knock the response off it early (0.3 Hz steps: at
  12.25 Hz). In the period-doubling cascade, steps of 0.025-0.05 Hz or dwells under 20 periods
  let the escape from the cascade hit the magnet (a CONTACT, which ends the run) in about half
  the variants tried; with the 0.01 Hz segment it jumps down to the low branch at 11.95-11.94 Hz
  in every variant tried. The up sweep jumps up at 14.5-14.6 Hz (point B).
- Jumps are adjacent steps whose amplitudes differ by 1.3x (the fold at B is a 1.2 -> 2.0 mm jump).
"""

from __future__ import annotations

from typing import Any

from maglev_experiments.repro.inoue2004.paper import F0_MAIN_N

DEMO_RATE_HZ = 5000.0
UNCLIPPED = {"command_min_a": -10.0}
JUMP_RATIO = 1.3
# (from_hz, to_hz, step_hz, settle_periods, measure_periods): the segments of the sweep, in order.
SEGMENTS = (
    (15.0, 15.0, -0.2, 30, 8),  # the first step also absorbs the onset from rest
    (14.8, 12.4, -0.2, 12, 8),
    (12.3, 12.0, -0.05, 12, 8),
    (11.99, 11.9, -0.01, 12, 12),
    (11.9, 14.3, 0.3, 12, 8),
    (14.4, 14.8, 0.1, 12, 8),
)


def sweep_goals(
    segments: tuple = SEGMENTS, initial_settle_s: float = 0.5
) -> list[tuple[str, dict[str, Any]]]:
    """The demo's goals: one ``sweep`` per segment (the first starts after ``initial_settle_s``)."""
    goals = []
    for i, (lo_or_hi, to_hz, step_hz, settle, measure) in enumerate(segments):
        goals.append(
            (
                "sweep",
                {
                    "from_hz": lo_or_hi,
                    "to_hz": to_hz,
                    "step_hz": step_hz,
                    "direction": "up" if step_hz > 0 else "down",
                    "amplitude_n": F0_MAIN_N,
                    "settle_periods": settle,
                    "measure_periods": measure,
                    "initial_settle_s": initial_settle_s if i == 0 else 0.0,
                },
            )
        )
    return goals
