"""Crash safety: a SIGKILLed recording keeps every flushed chunk; `repair_bag` makes it readable."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from rosbags.highlevel import AnyReader

from maglev_experiments.bags import (
    BagFormatError,
    McapBag,
    WriterOptions,
    bag_info,
    read_topic_arrays,
    repair_bag,
    write_arrays_bag,
)

CHILD = r"""
import os, signal, sys
import numpy as np
from maglev_experiments.bags import BagRecorder, ExperimentMetadata, WriterOptions
from maglev_experiments.bags.from_arrays import serialize_rows
from maglev_experiments.bags.typestore import GAP_MEASUREMENT, maglev_typestore
store = maglev_typestore()
n = 3000
rows = serialize_rows(store, GAP_MEASUREMENT, np.arange(n) * 1_000_000,
                      {"gap_m": np.arange(n)[:, None] * 1e-6, "in_range": np.ones((n, 1), bool)},
                      {"gap_m": 1, "in_range": 1})
meta = ExperimentMetadata(protocol="impulse", sample_rate_hz=1000.0, software_version="test")
rec = BagRecorder(sys.argv[1], typestore=store, experiment=meta,
                  options=WriterOptions(chunk_size_bytes=1 << 20, flush_period_ns=0)).open()
for k in range(n):
    rec.receive("/gap", GAP_MEASUREMENT, rows[k].tobytes(), k * 1_000_000, sequence=k)
    if k in (999, 1999):
        rec.flush()
        print(k + 1, flush=True)
os.kill(os.getpid(), signal.SIGKILL)  # 1000 messages received after the last flush, never flushed
"""


def _env() -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(sys.path)
    return env


def test_sigkill_mid_run_keeps_flushed_chunks(tmp_path):
    bag = tmp_path / "killed"
    proc = subprocess.run(
        [sys.executable, "-c", CHILD, str(bag)], capture_output=True, text=True, env=_env(), timeout=120
    )
    assert proc.returncode == -9, proc.stderr
    flushed = int(proc.stdout.split()[-1])
    assert flushed == 2000
    assert not (bag / "metadata.yaml").exists()
    info = bag_info(bag)
    assert not info["healthy"] and "repair" in info["message"]
    with pytest.raises(BagFormatError, match="repair"):
        McapBag(bag)

    report = repair_bag(bag)
    assert report.repaired and report.recovered == {"/gap": flushed}
    assert report.accounting["recovered_at_least_tally"]
    assert report.backup is not None and report.backup.exists()
    with AnyReader([bag]) as reader:
        assert reader.message_count == flushed
    arrays = read_topic_arrays(bag, "/gap")
    np.testing.assert_array_equal(arrays.fields["sample_index"], np.arange(flushed))
    assert bag_info(bag)["experiment"]["protocol"] == "impulse"  # custom data survived the crash
    assert not repair_bag(bag).repaired  # now intact


def test_truncated_copies_recover_a_prefix(tmp_path):
    src = tmp_path / "whole"
    n = 2000
    write_arrays_bag(
        src,
        stamps_ns=np.arange(n) * 1_000_000,
        gap_m=np.arange(n) * 1e-6,
        options=WriterOptions(chunk_size_bytes=8192, flush_period_ns=0),
    )
    data = (src / "whole_0.mcap").read_bytes()
    previous = -1
    for frac in (0.05, 0.33, 0.5, 0.77, 0.95):
        cut = tmp_path / f"cut{int(frac * 100)}"
        cut.mkdir()
        (cut / f"{cut.name}_0.mcap").write_bytes(data[: int(len(data) * frac)])
        report = repair_bag(cut)
        got = report.recovered.get("/gap", 0)
        assert report.dropped_bytes > 0
        assert got >= previous
        previous = got
        if got:
            idx = read_topic_arrays(cut, "/gap").fields["sample_index"]
            np.testing.assert_array_equal(idx, np.arange(got))  # a prefix, nothing invented
    assert 0 < previous < n


def test_repair_refuses_a_directory_without_mcap(tmp_path):
    with pytest.raises(BagFormatError, match=r"exactly one \.mcap"):
        repair_bag(tmp_path)
    with pytest.raises(BagFormatError, match="not a bag directory"):
        repair_bag(tmp_path / "missing")
    bad = tmp_path / "bad"
    bad.mkdir()
    Path(bad / "bad_0.mcap").write_bytes(b"not an mcap file at all" * 3)
    with pytest.raises(BagFormatError, match="MCAP magic"):
        repair_bag(bad)
