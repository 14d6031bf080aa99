"""A command imports what it uses and nothing else: ``maglev --help`` loads no command's module."""

from __future__ import annotations

import argparse
import json
import subprocess
import sys

from maglev_experiments.cli.commands import COMMANDS
from maglev_experiments.cli.main import build_parser

HEAVY = ("numpy", "scipy", "control", "matplotlib", "numba", "rclpy")
SNIPPET = """
import contextlib, io, json, sys
from maglev_experiments.cli.main import main
with contextlib.redirect_stdout(io.StringIO()):
    try:
        code = main(sys.argv[1:])
    except SystemExit as stop:  # argparse's --help
        code = stop.code
print(json.dumps([code, sorted(sys.modules)]))
"""


def _modules_after(*argv: str) -> set[str]:
    """The modules a fresh interpreter holds after ``maglev argv`` (which must exit 0)."""
    done = subprocess.run([sys.executable, "-c", SNIPPET, *argv], capture_output=True, text=True, timeout=120,
                          check=True)
    code, modules = json.loads(done.stdout.splitlines()[-1])
    assert code == 0, done.stderr
    return set(modules)


def _top(modules: set[str]) -> set[str]:
    return {name.split(".")[0] for name in modules}


def test_top_level_help_imports_no_command_and_no_heavy_library() -> None:
    modules = _modules_after("--help")
    assert not _top(modules) & set(HEAVY)
    assert not {entry.module for entry in COMMANDS.values()} & modules


def test_a_command_loads_its_own_module_only() -> None:
    modules = _modules_after("bag", "--help")
    assert "maglev_experiments.cli.bag" in modules
    others = {entry.module for entry in COMMANDS.values()} - {"maglev_experiments.cli.bag"}
    assert not others & modules
    assert "rclpy" not in _top(modules)  # the bag tools are ROS-free


def test_every_command_of_the_index_is_registered_by_its_module_with_its_help() -> None:
    subs = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    helps = {action.dest: action.help for action in subs._choices_actions}
    assert helps == {name: entry.help for name, entry in COMMANDS.items()}
    assert all(sub.get_default("handler") or sub._subparsers for sub in subs.choices.values())
