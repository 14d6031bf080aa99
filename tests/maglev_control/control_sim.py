"""Exact sampled simulation of a linearised plant, for the controller tests."""

from __future__ import annotations

import numpy as np
import scipy.linalg

from maglev_plant.linear import LinearModel


class LinearSim:
    """Exact sampled simulation of a LinearModel in absolute coordinates (ZOH command and force).

    The command is clipped to the plant's limits, as an amplifier would.
    """

    def __init__(self, plant: LinearModel, dt_s: float, dx0: object | None = None) -> None:
        n, m, q = plant.n_states, plant.n_inputs, plant.E.shape[1]
        big = np.zeros((n + m + q, n + m + q))
        big[:n, :n], big[:n, n : n + m], big[:n, n + m :] = plant.A, plant.B, plant.E
        ex = scipy.linalg.expm(big * dt_s)
        self.phi, self.gamma, self.gamma_e = ex[:n, :n], ex[:n, n : n + m], ex[:n, n + m :]
        self.plant = plant
        self.dx = np.zeros(n) if dx0 is None else np.asarray(dx0, dtype=float).copy()

    def measure(self) -> np.ndarray:
        """Absolute measured outputs (gap m, current A)."""
        return self.plant.y_eq + self.plant.C @ self.dx

    def apply(self, command: np.ndarray, force_n: float = 0.0) -> None:
        """Hold ``command`` (absolute) and ``force_n`` for one sample."""
        u = np.clip(command, self.plant.command_min, self.plant.command_max)
        du = u - self.plant.u_eq
        self.dx = self.phi @ self.dx + self.gamma @ du + self.gamma_e @ np.atleast_1d(force_n)
