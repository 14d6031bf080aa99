"""What a plant says on ``/diagnostics`` (``diagnostic_msgs/DiagnosticArray``, about 1 Hz).

One status per plant: OK, WARN while messages go unpublished (a slow subscriber), while a realtime
plant is behind schedule or a lock-step peer is silent, ERROR when a realtime plant cannot hold its
rate, a second plant claims the rig, or the plant faulted. The key-value pairs carry the sample
index, rate and model, and a realtime plant's accounting (:class:`~maglev_plant.realtime.RealtimeReport`).
"""

from __future__ import annotations

from dataclasses import dataclass

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

from maglev_plant.realtime import RealtimeReport

__all__ = ["PlantHealth", "diagnostic_array"]


@dataclass(frozen=True)
class PlantHealth:
    """What the status is made of. ``realtime``: the accounting of a realtime plant that has started
    (None in lock-step or before the start); ``behind``: an overrun in its last second;
    ``peer_silent``: a lock-step plant's peer is silent (reported when there is no ``realtime``)."""

    name: str
    rig_id: str
    sample_index: int
    rate_hz: float
    model: str
    unpublished_messages: int
    realtime: RealtimeReport | None
    behind: bool
    peer_silent: bool
    second_plant: bool
    faulted: bool


def diagnostic_array(health: PlantHealth, stamp: Time) -> DiagnosticArray:
    """The ``/diagnostics`` message of ``health``, stamped ``stamp``."""
    status = DiagnosticStatus(name=health.name, hardware_id=health.rig_id, level=DiagnosticStatus.OK, message="ok")
    values: dict[str, object] = {"sample_index": health.sample_index, "rate_hz": health.rate_hz,
                                 "model": health.model, "unpublished_messages": health.unpublished_messages}
    if health.unpublished_messages:
        status.level, status.message = DiagnosticStatus.WARN, "messages not published: a slow subscriber"
    if health.realtime is not None:
        values.update(health.realtime.to_dict())
        if not health.realtime.holds_rate:
            status.level, status.message = DiagnosticStatus.ERROR, f"cannot hold {health.realtime.rate_hz:g} Hz"
        elif health.behind:
            status.level, status.message = DiagnosticStatus.WARN, "behind schedule"
    else:
        values["peer_silent"] = health.peer_silent
        if health.peer_silent:
            status.level, status.message = DiagnosticStatus.WARN, "lock-step peer silent"
    if health.second_plant:
        status.level, status.message = DiagnosticStatus.ERROR, "a second plant claims this rig"
    if health.faulted:
        status.level = DiagnosticStatus.ERROR
    status.values = [KeyValue(key=k, value=str(v)) for k, v in values.items()]
    array = DiagnosticArray(status=[status])
    array.header.stamp = stamp
    return array
