"""Fixtures of the process tests: started node processes (killed by pid at teardown) and a probe."""

from __future__ import annotations

import pytest
from node_processes import Probe, Processes


@pytest.fixture
def procs(tmp_path):
    """Node executables started by the test; every one still running is killed at teardown."""
    running = Processes(tmp_path)
    yield running
    running.kill_all()


@pytest.fixture
def probe(ros_context):
    """A node in the test process hearing gap, plant_events, controller_status and /diagnostics."""
    p = Probe(ros_context)
    yield p
    p.close()
