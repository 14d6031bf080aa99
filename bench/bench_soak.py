"""Soak: a realtime rig at 1 kHz for 10 minutes with a law switch every 10 s (not a test).

Plant, controller and recorder run as the installed executables (separate processes, as on a
lab machine); a parameter client in this process switches the law pd <-> lqr every
``--switch-s``. Figures: messages lost (the recorder's tally against the publishers' sample
indices) against messages published, the plant's overruns against its samples (worst lateness in
the note), switches accepted against requested, and each process's resident memory at the end
against at the first switch (kernels loaded).

    python bench/bench_soak.py [--minutes 10] [--switch-s 10] [--rate-hz 1000] [--json]

Every process it starts is stopped by its pid at the end (SIGINT, then SIGKILL if need be).
"""

from __future__ import annotations

import argparse
import json
import os
import random
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from maglev_experiments.cli.up import executable
from maglev_experiments.rig.param_client import ParamClient

from figures import Figure, print_table


def rss_mib(pid: int) -> float:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024.0
    return float("nan")


def main(argv: list[str] | None = None) -> list[Figure]:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--minutes", type=float, default=10.0, help="plant time = wall time to run, min")
    ap.add_argument("--switch-s", type=float, default=10.0, help="seconds between law switches")
    ap.add_argument("--rate-hz", type=float, default=1000.0, help="sample rate, Hz")
    ap.add_argument("--json", action="store_true", help="print the figures as JSON")
    ap.add_argument("--keep-bag", action="store_true", help="keep the bag (about 380 MB for 10 min; else removed)")
    args = ap.parse_args(argv)
    os.environ.setdefault("ROS_DOMAIN_ID", str(random.Random(os.getpid()).randint(150, 199)))
    bag = Path(tempfile.mkdtemp(prefix="maglev-soak-")) / "bag"
    rig = ["--ros-args", "--log-level", "warn", "-p", "model:=ball_inoue", "-p", f"rate_hz:={args.rate_hz}"]
    procs: dict[str, subprocess.Popen] = {}
    outputs: dict[str, str] = {}
    try:
        procs["recorder"] = subprocess.Popen([executable("maglev_experiments", "recorder"), *rig[:3],
                                              "-p", f"bag_dir:={bag}"], stdout=subprocess.PIPE, text=True)
        procs["controller"] = subprocess.Popen([executable("maglev_control", "controller"), *rig])
        time.sleep(3.0)  # let the recorder and controller subscribe before the plant's first sample
        procs["plant"] = subprocess.Popen([executable("maglev_plant", "plant"), *rig, "-p", "mode:=realtime",
                                           "-p", f"duration_s:={args.minutes * 60.0}"], stdout=subprocess.PIPE,
                                          text=True)
        switches, accepted = 0, 0
        laws = ["lqr", "pd"]
        rss_start: dict[str, float] = {}
        started = time.monotonic()
        with ParamClient("/maglev_controller", timeout_s=10.0) as client:
            next_switch = time.monotonic() + args.switch_s
            rss_end: dict[str, float] = {}
            while procs["plant"].poll() is None:
                for name, p in procs.items():  # the last reading before the plant ends its run
                    if p.poll() is None:
                        rss_end[name] = rss_mib(p.pid)
                if time.monotonic() >= next_switch:
                    if not rss_start:  # at the first switch: every process has loaded its kernels by now
                        rss_start = dict(rss_end)
                    result = client.set({"controller": laws[switches % 2]})
                    switches += 1
                    accepted += bool(result and result[0][1])
                    next_switch += args.switch_s
                    elapsed = time.monotonic() - started
                    print(f"\r{elapsed / 60:5.1f} of {args.minutes:g} min, {switches} switches", end="",
                          file=sys.stderr, flush=True)
                time.sleep(0.5)
        print(file=sys.stderr)
        outputs["plant"] = procs["plant"].stdout.read() if procs["plant"].stdout else ""
    finally:
        for name in ("controller", "recorder", "plant"):
            proc = procs.get(name)
            if proc is None:
                continue
            if proc.poll() is None:
                proc.send_signal(signal.SIGINT)
            try:
                proc.wait(timeout=5)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
        if args.keep_bag:
            print(f"bag kept in {bag}", file=sys.stderr)
        else:  # the figures come from the processes' own reports, not from the bag
            shutil.rmtree(bag.parent, ignore_errors=True)
    recorder_out = procs["recorder"].stdout.read() if procs["recorder"].stdout else ""
    recording = json.loads(next(ln for ln in recorder_out.splitlines() if ln.startswith("{")))
    realtime = json.loads(next(ln for ln in outputs["plant"].splitlines() if ln.startswith("{")))["realtime"]
    figures = {
        "minutes": args.minutes,
        "rate_hz": args.rate_hz,
        "switches": switches,
        "switches_accepted": accepted,
        "lost": recording["lost"],
        "received": {t: a["received"] for t, a in recording["topics"].items()},
        "missing": {t: a["missing"] for t, a in recording["topics"].items() if a["missing"]},
        "realtime": realtime,
        "rss_mib_start": rss_start,
        "rss_mib_end": rss_end,
        "plant_exit": procs["plant"].returncode,
    }
    if args.json:
        print(json.dumps(figures, indent=2))
    published = sum(a["received"] + a["missing"] for a in recording["topics"].values())
    missing = f"missing {figures['missing']}" if figures["missing"] else "no topic missing a message"
    run = f"{args.minutes:g} min at {args.rate_hz:g} Hz"
    out = [
        Figure("bench_soak", f"messages lost (recorder's tally), {run}", recording["lost"], "messages",
               "messages published (received + missing, every recorded topic)", published, goal="= 0",
               note=f"{missing}; bag {'complete' if recording['complete'] else 'INCOMPLETE'}"),
        Figure("bench_soak", "plant overruns (samples late by more than a period)", realtime["overruns"], "samples",
               "samples the plant ran", realtime["samples"],
               note=f"worst lateness {realtime['max_lateness_s'] * 1e3:.2f} ms; holds rate: {realtime['holds_rate']}"),
        Figure("bench_soak", "law switches accepted", accepted, "switches",
               f"law switches requested (pd <-> lqr every {args.switch_s:g} s)", switches,
               note=f"plant exit {figures['plant_exit']}"),
    ]
    out += [Figure("bench_soak", f"{name}: resident memory at the end", rss_end.get(name, float("nan")), "MiB",
                   f"{name}: at the first switch (kernels loaded)", rss_start[name]) for name in rss_start]
    return out


if __name__ == "__main__":
    soak = main()
    if "--json" not in sys.argv[1:]:
        print_table(soak)
