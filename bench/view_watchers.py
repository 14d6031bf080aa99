"""The processes bench_view.py starts beside the graph, as scripts for ``python -c``: the app
watching on and off, a bare DDS subscriber, and the Foxglove traffic of a watched graph without it."""

from __future__ import annotations

#: The app, watching on and off: subscribes to ``argv[3:]`` for ``argv[2]`` s, unsubscribes for as
#: long, and so on; at SIGTERM prints each switch's monotonic time and the messages of each block.
TOGGLING_CLIENT = """
import json, signal, sys, time
from maglev_experiments.live.client import FoxgloveClient
stop = []
signal.signal(signal.SIGTERM, lambda *a: stop.append(1))
block_s, topics = float(sys.argv[2]), sys.argv[3:]
switches, received = [], []
with FoxgloveClient.open(int(sys.argv[1]), retry_s=60) as c:  # (in-process, the server comes up with the graph)
    if not c.wait_for(lambda c: set(topics) <= c.channels.keys(), 60):
        sys.exit(f"not advertised: {sorted(set(topics) - c.channels.keys())}")
    print("ready", flush=True)
    while not stop and not c.closed:  # (in-process, the server ends with the graph)
        watching = not c.subscribed
        c.subscribe(*topics) if watching else c.unsubscribe()
        switches.append((time.monotonic(), watching))
        end, n = time.monotonic() + block_s, 0
        while time.monotonic() < end and not stop and not c.closed:
            c.pump(0.02)
            n += len(c.received)
            c.received.clear()  # (counted, not kept: a run is millions of messages)
        received.append(n)
print(json.dumps({"switches": switches, "received": received}), flush=True)
"""

#: A bare rclpy subscriber of the same topics in a process of its own, no Foxglove: what any DDS
#: reader beside the graph costs it (the writer hands each message to it in the publishing call).
BARE_SUBSCRIBER = """
import json, signal, sys
import rclpy
from rclpy.context import Context
from rclpy.experimental import EventsExecutor
from maglev_experiments.nodes.recorder import message_class
from maglev_experiments.nodes.view import view_qos
stop = []
context = Context()
rclpy.init(context=context)
signal.signal(signal.SIGTERM, lambda *a: stop.append(1))
node = rclpy.create_node("bare_subscriber", context=context)
counts = {}
for arg in sys.argv[1:]:
    topic, msgtype = arg.split("=")
    counts[topic] = 0
    def heard(data, topic=topic):
        counts[topic] += 1
    node.create_subscription(message_class(msgtype), topic, heard, view_qos(), raw=True)
executor = EventsExecutor(context=context)
executor.add_node(node)
print("subscribed", flush=True)
while not stop:
    executor.spin_once(timeout_sec=0.1)
print(json.dumps(counts), flush=True)
executor.shutdown()
node.destroy_node()
context.try_shutdown()
"""

#: The Foxglove traffic of a watched graph without the graph: a relayed server (live/relay.py, as
#: ``maglev up --view`` has) fed ``argv[2]`` messages a second per topic of the watched topics'
#: sizes, for the client; beside an unwatched graph it says what that traffic on the other CPUs
#: costs the graph's CPU by itself (this machine's CPUs share more than their memory).
TRAFFIC = """
import signal, sys, time
from maglev_experiments.bags.playback import clock_cdr
from maglev_experiments.live.relay import RelayedBridge
port, per_topic_hz, sizes = int(sys.argv[1]), float(sys.argv[2]), [int(n) for n in sys.argv[3].split(",")]
topics = sys.argv[4:]
stop = []
signal.signal(signal.SIGTERM, lambda *a: stop.append(1))
with RelayedBridge(port=port) as bridge:
    sends = []
    for topic, size in zip(topics, sizes):
        bridge.advertise(topic, "rosgraph_msgs/msg/Clock", "builtin_interfaces/Time clock\\n")
        sends.append((bridge.stamped_sender(topic), bytes(max(0, size - 12))))
    print("feeding", flush=True)
    start, sent = time.monotonic(), 0
    while not stop:
        due = int((time.monotonic() - start) * per_topic_hz)
        for k in range(sent, due):
            t = int(k * 1e9 / per_topic_hz)
            for send, padding in sends:
                send(clock_cdr(t) + padding)
        sent = due
        time.sleep(0.002)
"""
