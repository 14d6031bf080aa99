"""Shell completion of ``maglev`` (argcomplete): command names, a command's options and its choices."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from maglev_experiments.cli.commands import COMMANDS


def _complete(line: str, tmp_path: Path) -> list[str]:
    """What the shell would be offered for ``line`` (the cursor at its end)."""
    out = tmp_path / "completions.txt"
    env = {**os.environ, "_ARGCOMPLETE": "1", "_ARGCOMPLETE_IFS": "\n", "COMP_LINE": line,
           "COMP_POINT": str(len(line)), "_ARGCOMPLETE_STDOUT_FILENAME": str(out)}
    done = subprocess.run([sys.executable, "-m", "maglev_experiments.cli.main"], env=env, capture_output=True,
                          text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    return [word.strip() for word in out.read_text().split("\n") if word.strip()]


def test_the_command_names_complete(tmp_path: Path) -> None:
    assert set(_complete("maglev ", tmp_path)) >= set(COMMANDS)
    assert _complete("maglev rep", tmp_path) == ["repro"]


@pytest.mark.parametrize(("line", "expected"), [
    ("maglev repro ", {"hasegawa2006", "hata1998", "inoue2004", "--effect-trials", "--json"}),
    ("maglev repro hasegawa2006 --eff", {"--effect-trials"}),
    ("maglev repro hasegawa2006 --start ", {"rest", "setpoint"}),
])
def test_a_commands_options_and_choices_complete(line: str, expected: set[str], tmp_path: Path) -> None:
    assert expected <= set(_complete(line, tmp_path))


def test_without_the_shells_request_nothing_is_completed(tmp_path: Path) -> None:
    from maglev_experiments.cli.main import complete

    assert "_ARGCOMPLETE" not in os.environ
    complete()  # returns: a normal run goes on
