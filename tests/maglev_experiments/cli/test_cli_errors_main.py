"""The one place errors become lines: ``maglev_experiments.cli.main``.

User errors exit 2 with ``maglev <command>: <message>``, a failure of the program exits 3 as one
``internal error`` line (``MAGLEV_DEBUG=1`` re-raises it), usage errors are one line too and JSON
under ``--json``; and every leaf command of the parser has its bad-input cases in this folder.
"""

from __future__ import annotations

import argparse
import importlib
import json
from pathlib import Path

import pytest
from cli_error_helpers import assert_refused, check, run_cli

from maglev_experiments.cli import linearize as linearize_cli
from maglev_experiments.cli.main import build_parser, is_user_error, main, message_of, wants_json


def test_no_command_and_an_unknown_one(capsys):
    assert run_cli([], capsys).code == 2
    check(["nosuch"], ["COMMAND", "'nosuch'"], capsys)
    check(["nosuch", "--json"], ["COMMAND"], capsys)


def test_usage_errors_are_one_line_and_json_under_json(capsys):
    line = check(["linearize", "ball_inoue", "--json", "--rate"], ["--rate", "expected one argument"], capsys)
    assert line.startswith("maglev linearize: --rate") and "maglev linearize --help" in line
    result = run_cli(["bag", "analyze", "--json"], capsys)
    assert_refused(result, ["DIR"])
    assert json.loads(result.out)["command"] == "bag analyze"


def test_an_unexpected_exception_is_one_internal_error_line(capsys, monkeypatch):
    def broken(*_args, **_kwargs):
        raise RuntimeError("boom\nsecond line")

    monkeypatch.setattr(linearize_cli, "linearize", broken)
    line = check(["linearize", "ball_inoue", "--json"], ["internal error: RuntimeError: boom; second line",
                                                         "MAGLEV_DEBUG=1"], capsys, code=70)
    assert line.startswith("maglev linearize: ")


def test_maglev_debug_re_raises(monkeypatch):
    monkeypatch.setattr(linearize_cli, "linearize", lambda *a, **k: 1 / 0)
    monkeypatch.setenv("MAGLEV_DEBUG", "1")
    with pytest.raises(ZeroDivisionError):
        main(["linearize", "ball_inoue"])


def test_ctrl_c_is_one_line(capsys, monkeypatch):
    def interrupted(*_args, **_kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(linearize_cli, "linearize", interrupted)
    check(["linearize", "ball_inoue"], ["interrupted"], capsys, code=130)


def test_which_errors_are_the_users():
    from maglev_control.errors import UnknownLawError
    from maglev_experiments.rig.param_client import ParamClientError
    from maglev_plant.errors import UnknownModelError

    for exc in (UnknownModelError("no plant model"), UnknownLawError("x", ["pd"]), ParamClientError("no node"),
                FileNotFoundError(2, "No such file or directory", "/x"), ValueError("bad")):
        assert is_user_error(exc), exc
    for exc in (RuntimeError("bug"), KeyError("k"), TypeError("t"), ZeroDivisionError()):
        assert not is_user_error(exc), exc
    assert message_of(FileNotFoundError(2, "No such file or directory", "/x")) == "/x: No such file or directory"


def test_wants_json():
    assert wants_json(["bag", "info", "d", "--json"]) and wants_json(["linearize", "--js"])
    assert not wants_json(["experiment", "--", "--json"]) and not wants_json(["bag", "--jump-ratio", "2"])


def _leaf_commands(parser: argparse.ArgumentParser, path: tuple[str, ...] = ()) -> set[str]:
    subs = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    if not subs:
        return {" ".join(path)}
    return {leaf for a in subs for name, sub in a.choices.items() for leaf in _leaf_commands(sub, (*path, name))}


def test_every_command_has_its_bad_input_cases():
    covered: set[str] = set()
    for module in sorted(Path(__file__).parent.glob("test_cli_errors_*.py")):
        cases = getattr(importlib.import_module(module.stem), "CASES", {})
        covered |= {name for name, rows in cases.items() if rows}
    assert _leaf_commands(build_parser()) <= covered
