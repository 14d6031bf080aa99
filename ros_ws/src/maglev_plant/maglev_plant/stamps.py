"""Plant time as ROS stamps: a sample's time in integer ns, and ``builtin_interfaces/Time`` of it."""

from __future__ import annotations

from builtin_interfaces.msg import Time


def sample_stamp_ns(index: int, rate_hz: float) -> int:
    """Simulation time of sample ``index`` in integer ns (exact for rates dividing 1e9)."""
    return round(index * 1e9 / rate_hz)


def time_of_ns(stamp_ns: int) -> Time:
    """builtin_interfaces/Time of an integer time in ns."""
    sec, nanosec = divmod(stamp_ns, 1_000_000_000)
    return Time(sec=sec, nanosec=nanosec)
