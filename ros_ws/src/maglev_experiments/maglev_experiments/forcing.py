"""The forcing node: publishes a protocol's excitation for every gap sample (lock-step safe).

For each new sample ``k`` on ``gap`` it publishes ``force`` with ``sample_index = k``;
a lock-step plant with ``wait_for_force`` advances only once it has it, so the
excitation each sample sees is deterministic.
"""

from __future__ import annotations

from maglev_interfaces.msg import ExternalForce, GapMeasurement
from rclpy.node import Node

from maglev_experiments.protocols import Protocol
from maglev_plant.plant_node import DATA_QOS, FORCE_WIRE, GAP_WIRE


class ForcingNode(Node):
    """Thin adapter: gap sample in, ``Protocol.excitation`` out."""

    def __init__(self, protocol: Protocol, rate_hz: float, n_actuators: int = 1, *,
                 node_name: str = "maglev_forcing", **kwargs: object) -> None:
        super().__init__(node_name, **kwargs)
        self.protocol = protocol
        self.dt_s = 1.0 / rate_hz
        self.n_actuators = n_actuators
        self._last_index = -1
        self._last_msg: bytes | None = None
        self.pub = self.create_publisher(ExternalForce, "force", DATA_QOS)
        self.create_subscription(GapMeasurement, "gap", self._on_gap, DATA_QOS, raw=True)

    def _on_gap(self, data: bytes) -> None:
        gap = GAP_WIRE.decode(data)
        if gap.sample_index == self._last_index and self._last_msg is not None:
            self.pub.publish(self._last_msg)  # the plant re-sent a stalled sample
            return
        exc = self.protocol.excitation(gap.sample_index * self.dt_s, self.dt_s)
        offset = (exc.actuator_offset,) * self.n_actuators if exc.actuator_offset else ()
        out = FORCE_WIRE.encode_values((gap.header, gap.sample_index, exc.force_n, offset))
        self._last_index, self._last_msg = gap.sample_index, out
        self.pub.publish(out)
