"""Shared fixtures of the periodic-orbit tests: the Inoue closed loop is built (and compiled) once."""

from __future__ import annotations

import pytest

from maglev_experiments.simulation.orbits import LoopSpec, build_loop

INOUE = LoopSpec("ball_inoue", "inoue2004_theory", "pd", f0_n=0.98)


@pytest.fixture(scope="session")
def inoue_loop():
    """Continuous-form closed loop of Inoue eq. (5), (6), (8) with the eq. (10) parameters, f0 = 0.98 N."""
    return build_loop(INOUE)
