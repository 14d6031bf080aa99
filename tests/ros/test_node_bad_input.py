"""Bad input to a node executable: one line naming what is wrong, exit status 2, no traceback."""

from __future__ import annotations

import subprocess

import pytest

from maglev_experiments.cli.up import executable

CASES = {
    "plant: a text for a number": (("maglev_plant", "plant"), ["-p", "rate_hz:=fast"], "rate_hz"),
    "plant: a negative rate": (("maglev_plant", "plant"), ["-p", "rate_hz:=-5.0"], "rate_hz must be"),
    "plant: an unknown model": (("maglev_plant", "plant"), ["-p", "model:=nosuch"], "no plant model 'nosuch'"),
    "plant: a bad mode": (("maglev_plant", "plant"), ["-p", "mode:=fast"], "mode must be"),
    "plant: a zero peer timeout": (("maglev_plant", "plant"), ["-p", "peer_timeout_s:=0.0"], "peer_timeout_s"),
    "plant: a malformed --ros-args": (("maglev_plant", "plant"), ["-p"], "failed to initialize rcl"),
    "controller: an unknown law": (("maglev_control", "controller"), ["-p", "controller:=fuzzy"],
                                   "unknown control law 'fuzzy'"),
    "controller: a missing controller file": (("maglev_control", "controller"),
                                              ["-p", "controller:=mu", "-p", "mu.controller_file:=/nonexistent.npz"],
                                              "/nonexistent.npz"),
    "experiment: a text for a number": (("maglev_experiments", "experiment"), ["-p", "peer_timeout_s:=soon"],
                                        "peer_timeout_s"),
}


@pytest.mark.parametrize("case", list(CASES))
def test_bad_input_is_one_line(case: str, tmp_path) -> None:
    (package, name), params, words = CASES[case]
    done = subprocess.run([executable(package, name), "--ros-args", *params], capture_output=True, text=True,
                          timeout=60, cwd=tmp_path)
    lines = [ln for ln in done.stderr.splitlines() if ln.strip() and not ln.startswith("[ERROR] [")]
    assert done.returncode == 2, done.stderr
    assert "Traceback" not in done.stderr + done.stdout
    assert len(lines) == 1 and words in lines[0], done.stderr


def test_recorder_refuses_a_bag_that_exists(tmp_path) -> None:
    (tmp_path / "bag").mkdir()
    done = subprocess.run([executable("maglev_experiments", "recorder"), "--ros-args", "-p",
                           f"bag_dir:={tmp_path / 'bag'}"], capture_output=True, text=True, timeout=60)
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert done.stderr.startswith("maglev_recorder: ") and str(tmp_path / "bag") in done.stderr
