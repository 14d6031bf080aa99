"""The index of ``maglev``'s commands: name, the module that builds its parser, its one-line help.

Light on purpose (no import beyond the standard library): ``maglev --help`` lists the commands
from here without importing any of them, and ``maglev NAME ...`` imports only NAME's module, so a
command pays for the libraries it uses and for no other's. Each module's ``add_parser`` takes its
help text from here.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Command:
    """A top-level command: the module whose ``add_parser(subparsers)`` registers it, and its help."""

    module: str
    help: str


COMMANDS: dict[str, Command] = {
    "up": Command("maglev_experiments.cli.up", "bring up plant + controller (one process, or --processes separate)"),
    "demo": Command("maglev_experiments.cli.demo",
                    "Inoue's main experiment: f0 = 0.98 N sweep down and up, recorded and analysed"),
    "controller": Command("maglev_experiments.cli.controller", "switch or query the law of a running controller node"),
    "param": Command("maglev_experiments.cli.param",
                     "set, get, list, describe, dump or load parameters of any running node (like ros2 param)"),
    "linearize": Command("maglev_experiments.cli.linearize",
                         "linearise a plant model at its equilibrium (and close the loop with a law)"),
    "experiment": Command("maglev_experiments.cli.experiment",
                          "run a protocol on the rig, record every topic into a bag, analyse it"),
    "bag": Command("maglev_experiments.cli.bag", "inspect, analyse, repair (ROS-free) and play recorded bags"),
    "view": Command("maglev_experiments.cli.view",
                    "watch the rig (or a bag) live in Foxglove: a WebSocket server on port 8765"),
    "orbits": Command("maglev_experiments.cli.orbits", "periodic orbits of the forced loop (shooting, continuation)"),
    "mu": Command("maglev_experiments.cli.mu", "structured singular value analysis and mu-synthesis"),
    "repro": Command("maglev_experiments.cli.repro", "reproduce a source paper's results (report + figures)"),
    "identify": Command("maglev_experiments.cli.identify",
                        "a rig's force law, coil L and R and parameter set from its recordings (Hata ch. 5)"),
    "trials": Command("maglev_experiments.cli.trials", "Monte-Carlo impulse trials (success rate, settling time)"),
}


def help_of(name: str) -> str:
    """The one-line help of command ``name``."""
    return COMMANDS[name].help
