"""The plant node's process: ``ros2 run maglev_plant plant`` (started through :mod:`maglev_plant.entry`)."""

from __future__ import annotations

import json
import sys

from maglev_plant.plant_node import PlantNode
from maglev_plant.ros_spin import run_node_process


def main(args: list[str] | None = None) -> None:
    """Entry point of ``ros2 run maglev_plant plant``.

    Exit status: 0 at the end of a ``duration_s`` run or after SIGINT / SIGTERM, 3 after a fault
    that stopped the plant (a peer timeout with ``duration_s``, a second plant), 2 for bad input.
    It prints one JSON line on stdout when it ends: the samples it advanced, and a realtime plant's
    accounting under ``"realtime"``.
    """
    nodes: list[PlantNode] = []

    def build() -> list[PlantNode]:
        nodes.append(PlantNode())
        return nodes

    def finished() -> bool:  # a run with duration_s > 0 (or a refused plant) ends the process
        node = nodes[0]
        return node.finished and (node.duration_s > 0.0 or node.exit_status != 0)

    def report() -> None:
        if not nodes:
            return
        node = nodes[0]
        summary: dict[str, object] = {"samples": node.sim.index, "faulted": node.faulted}
        if node.mode == "realtime":
            summary["realtime"] = node.realtime_report()
        sys.stdout.write(json.dumps(summary) + "\n")

    run_node_process("maglev_plant", build, args=args, done=finished,
                     exit_code=lambda: nodes[0].exit_status if nodes else 0, after=report)


if __name__ == "__main__":
    main()
