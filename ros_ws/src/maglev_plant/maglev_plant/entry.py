"""Entry points of the node executables: signal handling first, then the heavy imports.

``ros2 run maglev_plant plant`` (and the controller, experiment and recorder executables) start
here so that a SIGINT / SIGTERM that arrives while numpy, the numba kernels and rclpy are still
importing, or while the node is being built, ends the process quietly with status 0 instead of a
``KeyboardInterrupt`` traceback. Only this module and :mod:`maglev_plant.process` load before the
handler is in place (the package's exports are lazy).
"""

from __future__ import annotations

import importlib
from typing import NoReturn

from maglev_plant import process


def _run(module: str, label: str) -> NoReturn:
    # Until the node spins, a stop signal raises KeyboardInterrupt (unwinds imports and the build);
    # run_node_process switches to flag-only before spinning.
    process.install(raise_in_main=True, label=label)
    try:
        main = importlib.import_module(module).main
    except KeyboardInterrupt:
        process.exit_now(0)
    main()
    process.exit_now(0)


def plant() -> NoReturn:
    _run("maglev_plant.plant_main", "maglev_plant")


def controller() -> NoReturn:
    _run("maglev_control.controller_node", "maglev_controller")


def experiment() -> NoReturn:
    _run("maglev_experiments.nodes.experiment", "maglev_experiment")


def recorder() -> NoReturn:
    _run("maglev_experiments.nodes.recorder", "maglev_recorder")
