"""``maglev view [--host H] [--port P] [--bag DIR [--rate X] [--loop]]``: watch the rig in Foxglove.

Live: a Foxglove WebSocket server fed from every topic of the domain (:mod:`maglev_experiments.nodes.view`).
``--bag``: the same server fed from a recorded bag at its recorded speed (times ``--rate``), with
no ROS at all (:mod:`maglev_experiments.bags.pacing`); it starts playing when a client first
subscribes to one of its topics. Either way it runs until Ctrl-C / SIGTERM
(or ``--duration`` s of wall time; after a bag's end the server stays up, so the app keeps its
connection and what it was sent) and then prints what it served.
The line ``maglev view: serving ws://HOST:PORT`` on stderr says the server listens.
"""

from __future__ import annotations

import argparse
import sys
import threading
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from maglev_experiments.cli.commands import help_of
from maglev_experiments.cli.common import CliError, bag_directory, check_ros_domain_id, emit, port_number, real
from maglev_experiments.live import DEFAULT_HOST, DEFAULT_PORT

#: The Foxglove layout shipped with the package (gap, current, command, forcing; phase plane; events).
LAYOUT_FILE = "maglev_rig.layout.json"


def layout_path() -> Path:
    """Where the Foxglove layout is: installed (``share/maglev_experiments/foxglove``) or in the source tree."""
    try:
        from ament_index_python.packages import get_package_share_directory

        installed = Path(get_package_share_directory("maglev_experiments")) / "foxglove" / LAYOUT_FILE
        if installed.is_file():
            return installed
    except (ImportError, LookupError, ValueError):
        pass
    return Path(__file__).resolve().parents[2] / "foxglove" / LAYOUT_FILE


def announce(host: str, port: int) -> None:
    """The line that says the server listens (``maglev view: serving ws://HOST:PORT``) and how to open it."""
    shown = "localhost" if host in ("127.0.0.1", "0.0.0.0", "::") else host
    print(f"maglev view: serving ws://{host}:{port}\n"
          f"  in Foxglove: Open connection > Foxglove WebSocket > ws://{shown}:{port}\n"
          f"  layout: Layouts > Import from file > {layout_path()}", file=sys.stderr, flush=True)


def _stop_event() -> tuple[threading.Event, Any]:
    """An event set by SIGINT / SIGTERM (while inside ``process.flag_only``)."""
    from maglev_plant import process

    stop = threading.Event()
    request = process.current()
    if request is not None:
        request.on_stop(stop.set)
    return stop, request


def view_live(host: str, port: int, duration_s: float | None, max_rate_hz: float = 0.0) -> dict[str, Any]:
    """Serve the domain's topics until stopped (or ``duration_s`` of wall time); what was served."""
    import rclpy
    from rclpy.context import Context
    from rclpy.task import Future

    from maglev_experiments.nodes.view import ViewNode
    from maglev_plant import process
    from maglev_plant.ros_spin import make_executor, spin_until

    check_ros_domain_id()
    started = time.monotonic()
    with process.flag_only() as request:
        context = Context()
        rclpy.init(context=context)
        try:
            try:
                node = ViewNode(host=host, port=port, context=context, max_rate_hz=max_rate_hz)
            except RuntimeError as exc:  # the server could not bind
                raise CliError(f"--port {port}: cannot serve on {host}:{port}: {exc}") from None
            executor = make_executor(context)
            executor.add_node(node)
            announce(host, node.bridge.port)
            try:
                # events run in C++ until a stop request (or the duration) completes the wake future
                spin_until(executor, lambda: False, timeout_s=duration_s, wake=Future())
                return {"mode": "live", "url": f"ws://{host}:{node.bridge.port}",
                        "wall_s": time.monotonic() - started,
                        "topics": sorted(node.bridge.advertised), "skipped": dict(node.skipped),
                        "forwarded": node.bridge.forwarded,
                        "stopped": bool(request is not None and request.requested)}
            finally:
                executor.remove_node(node)
                node.close()
                executor.shutdown(timeout_sec=0.5)
        finally:
            context.try_shutdown()


def view_bag(path: Path, host: str, port: int, rate: float, loop: bool, duration_s: float | None) -> dict[str, Any]:
    """Serve the bag at ``path`` at ``rate`` times its recorded speed; the play report."""
    from maglev_experiments.bags.pacing import PlayOptions, play_paced
    from maglev_experiments.bags.playback import CLOCK_TOPIC, BagPlayback, PlaybackMessage
    from maglev_experiments.bags.typestore import maglev_typestore, message_definition
    from maglev_experiments.live.bridge import FoxgloveBridge
    from maglev_plant import process

    playback = BagPlayback(path)
    options = PlayOptions(rate=rate, loop=loop)
    watched = threading.Event()
    with process.flag_only():
        stop, request = _stop_event()
        if request is not None:
            request.on_stop(watched.set)  # (a stop also ends the wait for a client)

        def time_is_up() -> None:
            stop.set()
            watched.set()

        timer = threading.Timer(duration_s, time_is_up) if duration_s is not None else None
        try:
            bridge = FoxgloveBridge(host=host, port=port, on_demand=watched.set,
                                    playback_time_range=(playback.start_ns, playback.end_ns))
        except RuntimeError as exc:
            raise CliError(f"--port {port}: cannot serve on {host}:{port}: {exc}") from None
        try:
            for topic in playback.topics.values():
                definition = topic.definition or message_definition(maglev_typestore(), topic.msgtype)[0]
                bridge.advertise(topic.name, topic.msgtype, definition)
            announce(host, bridge.port)
            if timer is not None:
                timer.start()

            def send(msg: PlaybackMessage) -> bool:
                if msg.topic == CLOCK_TOPIC:
                    bridge.set_time(msg.log_time_ns)
                bridge.forward(msg.topic, msg.data, msg.log_time_ns)
                return True

            watched.wait()  # the bag starts when a client first subscribes: nobody misses its beginning
            report = play_paced(playback, options, stop, send).to_dict()
            bridge.set_time(playback.end_ns, force=True)  # where the bag ends, not where a throttle left it
            stop.wait()  # the clients keep what they were sent, with the server up, until Ctrl-C
            return {"mode": "bag", "url": f"ws://{host}:{bridge.port}", **report}
        finally:
            if timer is not None:
                timer.cancel()
            if request is not None:
                request.remove_on_stop(stop.set)
                request.remove_on_stop(watched.set)
            bridge.close()


def _text(r: Mapping[str, Any]) -> str:
    if r["mode"] == "bag":
        return (f"{r['path']}: {r['messages']} messages served at {r['url']}, {r['duration_s']:.3f} s of "
                f"{r['log_time']} time in {r['wall_s']:.3f} s (rate {r['rate']:g})"
                + (", stopped" if r["stopped"] else ""))
    lines = [f"served {len(r['topics'])} topics at {r['url']} for {r['wall_s']:.1f} s, "
             f"{r['forwarded']} messages forwarded"]
    lines += [f"  not offered: {t} ({why})" for t, why in r["skipped"].items()]
    return "\n".join(lines)


def max_rate_option(p: argparse.ArgumentParser, flag: str = "--max-rate-hz") -> None:
    """The option that thins a live view (``maglev view``, ``maglev up --view``)."""
    p.add_argument(flag, dest="max_rate_hz", type=real("Hz", ge=0), default=0.0,
                   help="forward at most this many messages per topic per second of plant time, Hz "
                   "(default 0: every message; a plot needs a few hundred, and fewer cost the rig less)")


def rig_view_options(p: argparse.ArgumentParser) -> None:
    """``--view [PORT]`` and ``--view-max-rate-hz`` of a command that runs a rig in its own process
    (``maglev up``, ``maglev experiment``); :func:`rig_view` makes the view they ask for."""
    p.add_argument("--view", nargs="?", const=DEFAULT_PORT, type=port_number, metavar="PORT",
                   help=f"serve a Foxglove view from this process, which runs the rig (default port {DEFAULT_PORT}; "
                   "unlike 'maglev view' beside it, it costs a lock-step graph next to nothing: see README)")
    max_rate_option(p, "--view-max-rate-hz")


def rig_view(args: argparse.Namespace) -> Any:
    """What :func:`rig_view_options` asked for: None, or ``nodes(context)``, which makes the view node
    of a rig's process (its server in a process of its own) and says where it serves."""
    if args.max_rate_hz and args.view is None:
        raise CliError("--view-max-rate-hz thins the view: give --view too")
    if args.view is None:
        return None
    port, max_rate_hz = int(args.view), float(args.max_rate_hz)

    def nodes(context: Any) -> list[Any]:
        from maglev_experiments.nodes.view import ViewNode

        try:
            view = ViewNode(port=port, context=context, max_rate_hz=max_rate_hz, server_process=True)
        except RuntimeError as exc:  # the server could not bind
            raise CliError(f"--view {port}: cannot serve on {DEFAULT_HOST}:{port}: {exc}") from None
        announce(view.bridge.host, view.bridge.port)
        return [view]

    return nodes


def _handle(args: argparse.Namespace) -> int:
    if args.bag is not None:
        if args.max_rate_hz:
            raise CliError("--max-rate-hz thins a live view: a bag plays every message")
        result = view_bag(args.bag, args.host, args.port, args.rate, args.loop, args.duration)
    else:
        if args.rate != 1.0 or args.loop:
            raise CliError("--rate and --loop play a bag: give --bag DIR")
        result = view_live(args.host, args.port, args.duration, args.max_rate_hz)
    emit(result, args.json, _text)
    return 0


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "view", help=help_of("view"),
        description="A Foxglove WebSocket server (foxglove-sdk) beside a running rig: every topic of the domain "
        "advertised with its ros2msg schema, every message forwarded as the CDR the graph carries, stamped in "
        "plant time (/clock), which is also the app's clock. A topic is read only while a client subscribes to "
        f"it. Open it in Foxglove (Open connection > Foxglove WebSocket > ws://localhost:{DEFAULT_PORT}) with the "
        f"layout {LAYOUT_FILE}. With --bag the server plays a recorded bag instead (no ROS needed). Watched at "
        "full rate from here, a lock-step graph slows as it would for any DDS reader of those topics; "
        "'maglev up --view' and 'maglev experiment --view' serve from the rig's own process, at next to no cost.")
    p.add_argument("--host", default=DEFAULT_HOST,
                   help=f"address to listen on (default {DEFAULT_HOST}: this machine only; 0.0.0.0: every interface)")
    p.add_argument("--port", type=port_number, default=DEFAULT_PORT,
                   help=f"TCP port (default {DEFAULT_PORT}, Foxglove's; 0: any free port, printed on stderr)")
    p.add_argument("--bag", type=bag_directory, metavar="DIR", help="serve this recorded bag instead of the domain")
    p.add_argument("--rate", type=real("x", gt=0), default=1.0,
                   help="--bag: speed factor on the recorded (plant) time (default 1)")
    p.add_argument("--loop", action="store_true", help="--bag: play it again and again until stopped")
    max_rate_option(p)
    p.add_argument("--duration", type=real("s", gt=0), default=None,
                   help="stop after this much wall time, s (default: run until Ctrl-C / SIGTERM)")
    p.add_argument("--json", action="store_true", help="print what was served as JSON when it ends")
    p.set_defaults(handler=_handle)
