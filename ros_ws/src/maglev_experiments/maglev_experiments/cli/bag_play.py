"""``maglev bag play DIR [--rate X] [--topics ...] [--loop]``: republish a bag onto the domain.

The typed command function, then its argparse front (registered by :mod:`maglev_experiments.cli.bag`).
rclpy is imported only when a bag is played, so ``maglev bag info|analyze|repair`` stay ROS-free.
"""

from __future__ import annotations

import argparse
import threading
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from maglev_experiments.cli.common import bag_directory, check_ros_domain_id, count, emit, real


def play_command(
    path: Path,
    *,
    rate: float = 1.0,
    topics: Sequence[str] | None = None,
    loop: bool = False,
    clock: bool = True,
    clock_period_s: float = 0.0,
    wait_for_subscribers: int = 0,
    wait_timeout_s: float = 10.0,
) -> dict[str, Any]:
    """Play the bag at ``path`` (see :class:`maglev_experiments.nodes.player.BagPlayer`); the report as a dict.

    SIGINT / SIGTERM end it at the next message (the report says ``"stopped": true``).
    """
    import rclpy
    from rclpy.context import Context

    from maglev_experiments.bags.playback import BagPlayback
    from maglev_experiments.nodes.player import PlayOptions, play_bag
    from maglev_plant import process

    check_ros_domain_id()
    playback = BagPlayback(path, topics=topics, clock=clock, clock_period_ns=round(clock_period_s * 1e9))
    options = PlayOptions(rate=rate, loop=loop, wait_for_subscribers=wait_for_subscribers,
                          wait_timeout_s=wait_timeout_s)
    stop = threading.Event()
    with process.flag_only() as request:
        if request is not None:
            request.on_stop(stop.set)
        context = Context()
        rclpy.init(context=context)
        process.reassert_handlers()
        try:
            return play_bag(playback, options, context=context, stop=stop).to_dict()
        finally:
            if request is not None:
                request.remove_on_stop(stop.set)
            context.try_shutdown()


def play_text(r: Mapping[str, Any]) -> str:
    """Human-readable ``bag play``."""
    achieved = "-" if r["achieved_rate"] is None else f"{r['achieved_rate']:.3g}"
    lines = [
        f"{r['path']}: {r['messages']} messages on {len(r['topics'])} topics, {r['duration_s']:.3f} s of "
        f"{r['log_time']} time in {r['wall_s']:.3f} s (rate {r['rate']:g}, achieved {achieved})"
        + (", stopped" if r["stopped"] else ""),
    ]
    if r["generated_clock"]:
        lines.append("/clock generated from the log times (the bag has none)")
    if r["unpublished"]:
        lines.append(f"{r['unpublished']} messages not published (a reliable subscriber did not keep up)")
    lines += [f"  {t:<28}{n:>10}" for t, n in r["topics"].items()]
    return "\n".join(lines)


def _run_play(args: argparse.Namespace) -> int:
    result = play_command(
        args.dir, rate=args.rate, topics=args.topics, loop=args.loop, clock=not args.no_clock,
        clock_period_s=args.clock_period_s, wait_for_subscribers=args.wait_for_subscribers,
        wait_timeout_s=args.wait_timeout_s,
    )
    emit(result, args.json, play_text)
    return 0


def add_play_parser(sub: argparse._SubParsersAction) -> None:
    """Register ``bag play`` under ``sub`` (the ``bag`` subcommands)."""
    play = sub.add_parser(
        "play", help="republish a bag onto the ROS domain at recorded speed (x --rate), /clock included",
        description="Publish every message of the bag as its recorded bytes, with each topic's recorded "
        "QoS, at the speed of its log times (plant time for bags recorded with it) times --rate. "
        "/clock is the bag's own, or generated from the log times when it has none. Ctrl-C stops it.",
    )
    play.add_argument("dir", type=bag_directory, metavar="DIR", help="bag directory")
    play.add_argument("--rate", type=real("", gt=0), default=1.0,
                      help="speed factor: 2 plays twice as fast, 0.5 at half speed (default 1)")
    play.add_argument("--topics", nargs="+", metavar="TOPIC", help="play only these topics (and /clock)")
    play.add_argument("--loop", action="store_true", help="play again from the start until stopped")
    play.add_argument("--no-clock", action="store_true", help="do not publish /clock")
    play.add_argument("--clock-period-s", type=real("s", ge=0), default=0.0,
                      help="generated /clock: at most one per this much log time, s (default 0: every new "
                      "log time)")
    play.add_argument("--wait-for-subscribers", type=count(0, what="subscribers per topic"), default=0,
                      metavar="N", help="before the first message, wait until every topic has N subscribers")
    play.add_argument("--wait-timeout-s", type=real("s", ge=0), default=10.0,
                      help="longest wait for --wait-for-subscribers, s (default 10)")
    play.add_argument("--json", action="store_true", help="print the report as JSON")
    play.set_defaults(handler=_run_play)


__all__ = ["add_play_parser", "play_command", "play_text"]
