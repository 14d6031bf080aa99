"""Shared, expensive fixtures of the robust-control tests (built once per session)."""

from __future__ import annotations

import numpy as np
import pytest

from maglev_control.robust import DKOptions, dk_iteration, get_problem


@pytest.fixture(scope="session")
def additive_problem():
    return get_problem("hata1998-additive")


@pytest.fixture(scope="session")
def structured_problem():
    return get_problem("hata1998-structured")


@pytest.fixture(scope="session")
def additive_dk_calls():
    """What ``additive_dk``'s callback saw: ``(record, max_iter)`` per iteration."""
    return []


@pytest.fixture(scope="session")
def additive_dk(additive_problem, additive_dk_calls):
    return dk_iteration(additive_problem,
                        callback=lambda record, max_iter: additive_dk_calls.append((record, max_iter)))


@pytest.fixture(scope="session")
def structured_dk(structured_problem):
    return dk_iteration(structured_problem, DKOptions(max_iter=10))


@pytest.fixture
def rng():
    return np.random.default_rng(12345)
