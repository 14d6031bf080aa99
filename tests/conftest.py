"""Shared fixtures. ROS tests get a private rclpy context on a domain of their own."""

from __future__ import annotations

import os
import random

import pytest

# One DDS domain per test session (several sessions may run on one machine); localhost only.
os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
TEST_DOMAIN_ID = int(os.environ.get("MAGLEV_TEST_DOMAIN_ID", random.Random(os.getpid()).randint(1, 100)))
os.environ["ROS_DOMAIN_ID"] = str(TEST_DOMAIN_ID)
os.environ.setdefault("MPLBACKEND", "Agg")


@pytest.fixture
def ros_context():
    """A private, initialised rclpy context, shut down after the test."""
    import rclpy
    from rclpy.context import Context

    context = Context()
    rclpy.init(context=context, domain_id=TEST_DOMAIN_ID)
    yield context
    context.try_shutdown()
