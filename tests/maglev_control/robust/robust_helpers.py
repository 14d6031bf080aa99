"""Small helpers shared by the robust-control tests."""

from __future__ import annotations

import numpy as np


def random_complex(rng: np.random.Generator, *shape: int) -> np.ndarray:
    """Standard complex normal array of ``shape``."""
    return rng.normal(size=shape) + 1j * rng.normal(size=shape)
