"""Run the real ``maglev`` CLI in-process and check how it refuses bad input.

Every refusal is exactly one non-empty line on stderr (``maglev <command>: <message>``) with a
non-zero exit, no traceback anywhere, and under ``--json`` also a JSON object with an ``error`` key
on stdout. The message must name the bad option or field.
"""

from __future__ import annotations

import json
import os
from collections.abc import Sequence
from dataclasses import dataclass
from unittest import mock

from maglev_experiments.cli.main import main


@dataclass(frozen=True)
class Outcome:
    code: int
    out: str
    err: str

    @property
    def err_lines(self) -> list[str]:
        return [line for line in self.err.splitlines() if line.strip()]


def run_cli(argv: Sequence[str], capsys) -> Outcome:
    """``maglev argv`` in this process, with MAGLEV_DEBUG unset and the environment restored after."""
    capsys.readouterr()
    with mock.patch.dict(os.environ):  # (maglev demo sets ROS_DOMAIN_ID for its own graph)
        os.environ.pop("MAGLEV_DEBUG", None)
        code = main(list(argv))
    captured = capsys.readouterr()
    return Outcome(code, captured.out, captured.err)


def assert_refused(result: Outcome, names: Sequence[str], *, code: int = 2) -> str:
    """One line, exit ``code``, no traceback, every one of ``names`` in it; returns the line."""
    assert "Traceback" not in result.out + result.err
    assert result.code == code, (result.code, result.err)
    assert len(result.err_lines) == 1, result.err
    line = result.err_lines[0]
    assert line.startswith("maglev"), line
    for name in names:
        assert name in line, (name, line)
    return line


def check(argv: Sequence[str], names: Sequence[str], capsys, *, code: int = 2) -> str:
    """Run ``argv`` and assert the refusal; with ``--json`` in ``argv`` also the JSON error object."""
    result = run_cli(argv, capsys)
    line = assert_refused(result, names, code=code)
    if "--json" in argv:
        data = json.loads(result.out)
        assert set(data) >= {"error", "command"}
        assert line.endswith(data["error"])
        for name in names:
            assert name in data["error"]
    else:
        assert result.out == ""
    return line


def every_case(cases: dict[str, list[tuple[list[str], list[str]]]]) -> list:
    """The ``(argv, names)`` pairs of a ``{command: cases}`` table as pytest params, one list for
    one test over every command of a file (ids: the argv)."""
    import pytest

    return [pytest.param(argv, names, id=" ".join(argv)) for table in cases.values() for argv, names in table]
