"""Finiteness of one sample's few numbers, checked every sample on the hot paths.

For the handful of values a sample carries, a Python loop over floats is several times faster
than numpy's reduction (``np.isfinite(a).all()``: about 1.5 us a call, whatever the size); give
a tuple or a list (``array.tolist()``), not numpy scalars.
"""

from __future__ import annotations

import math
from collections.abc import Iterable


def all_finite(values: Iterable[float]) -> bool:
    """True if no entry of ``values`` is NaN or infinite (True for no entries)."""
    return all(map(math.isfinite, values))
