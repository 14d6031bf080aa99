"""The Foxglove bridge, ROS-free: what a real WebSocket client speaking the protocol sees."""

from __future__ import annotations

import threading

import pytest

from maglev_experiments.bags.playback import clock_cdr
from maglev_experiments.bags.typestore import maglev_typestore, message_definition
from maglev_experiments.live.bridge import FoxgloveBridge
from maglev_experiments.live.client import FoxgloveClient

CLOCK = "rosgraph_msgs/msg/Clock"


@pytest.fixture
def bridge():
    changed = threading.Event()
    with FoxgloveBridge(port=0, on_demand=changed.set) as b:
        b.changed = changed  # type: ignore[attr-defined]  # (the test's handle on on_demand)
        yield b


def test_a_topic_is_advertised_with_its_ros2msg_schema_and_forwarded_as_cdr(bridge) -> None:
    definition, _ = message_definition(maglev_typestore(), CLOCK)
    bridge.advertise("/clock", CLOCK, definition)
    with FoxgloveClient.open(bridge.port) as client:
        assert client.wait_for(lambda c: "/clock" in c.channels, 10)
        channel = client.channels["/clock"]
        assert (channel["encoding"], channel["schemaEncoding"], channel["schemaName"]) == ("cdr", "ros2msg", CLOCK)
        assert channel["schema"] == definition and "time" in client.server_info["capabilities"]
        assert bridge.wanted() == set()
        client.subscribe("/clock")
        assert bridge.changed.wait(10) and bridge.wanted() == {"/clock"}  # on_demand: someone watches now
        data = clock_cdr(1_250_000_000)
        bridge.forward("/clock", data, 1_250_000_000)
        assert bridge.set_time(1_250_000_000)
        assert client.wait_for(lambda c: c.of("/clock") and c.times_ns, 10)
        assert client.of("/clock") == [(1_250_000_000, data)]  # the bytes as they came, in plant time
        assert client.times_ns == [1_250_000_000]
        assert bridge.forwarded == 1  # messages, not the time that went out between them
        store = maglev_typestore()
        assert store.deserialize_cdr(client.of("/clock")[0][1], CLOCK).clock.nanosec == 250_000_000
        bridge.changed.clear()
    assert bridge.changed.wait(10) and bridge.wanted() == set()  # a client that left watches nothing


def test_time_goes_out_at_most_once_per_interval_unless_forced(bridge) -> None:
    assert bridge.set_time(1, wall_ns=10**12)
    assert not bridge.set_time(2, wall_ns=10**12 + 1)
    assert bridge.set_time(3, wall_ns=10**12 + 1, force=True)


def test_a_port_in_use_or_out_of_range_is_refused(bridge) -> None:
    with pytest.raises(RuntimeError, match="bind"):
        FoxgloveBridge(port=bridge.port)
    with pytest.raises(ValueError, match=r"^port:"):
        FoxgloveBridge(port=70000)
