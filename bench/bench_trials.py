"""Monte-Carlo trials per minute: serial vs a local process pool (2 workers, spawn and forkserver).

Usage: ``python bench/bench_trials.py [n_trials]`` (default 40). Cases: ball_hata + lqr at 1 kHz,
1.0 s per trial, and the plate (plate_hasegawa + lqr, Q = I, R = I, 0.18 mm plate flown with the
0.3 mm design) at 1 kHz, 3.0 s per trial (half as many trials), every randomisation on.
Figures: trials/min of each pool (wall clock of
``run_trials``, pool start-up included) against serial, with per worker process the time of its
first trial (nominal design + compiling the trial loop) and the median of the others in the note.
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Sequence

from maglev_experiments.simulation.trials import ImpulseSpec, LocalPoolScheduler, Randomisation, TrialSpec, run_trials
from maglev_experiments.simulation.trials.run import TrialResult, run_trial

from figures import Figure, print_table

SPEC = TrialSpec(
    model="ball_hata", law="lqr", rate_hz=1000.0, duration_s=1.0,
    impulse=ImpulseSpec(0.5, pulse_s=0.002, at_s=0.1), band_m=50e-6, hold_s=0.2,
    randomisation=Randomisation(sensor_noise_std_m=1e-6, initial_gap_offset_m=50e-6,
                                impulse_jitter_samples=1.0, resistance_drift=0.05,
                                resistance_field="resistance_ohm"),
    seed=1,
)
PLATE_SPEC = TrialSpec(
    model="plate_hasegawa", law="lqr", rate_hz=1000.0, duration_s=3.0,
    impulse=ImpulseSpec(-0.14, pulse_s=0.005, at_s=1.0), band_m=1e-4, hold_s=0.5,
    overrides={"thickness_m": 1.8e-4}, design_overrides={"thickness_m": 3e-4},
    law_settings={"q_gap": 1.0, "q_velocity": 1.0, "q_current": 1.0, "r": 1.0},
    randomisation=Randomisation(sensor_noise_std_m=5e-6, initial_gap_offset_m=0.2e-3,
                                impulse_jitter_samples=1.0, resistance_drift=0.05,
                                resistance_field="resistance_ohm"),
    seed=1,
)


def _quiet(*_: object) -> None:
    pass


def _per_worker(results: Sequence[TrialResult]) -> str:
    """Per worker process: its first trial (nominal design + compiling the loop) and the median of the others."""
    parts = []
    for pid in sorted({r.process_id for r in results}):
        mine = [r for r in results if r.process_id == pid]
        first = [r.elapsed_s for r in mine if r.compiled_loop]
        rest = [r.elapsed_s * 1e3 for r in mine if not r.compiled_loop]
        part = f"{len(mine)} trials"
        if first:
            part += f", first (compiling) {sum(first):.2f} s"
        if rest:
            part += f", {'others median' if first else 'median'} {statistics.median(rest):.1f} ms"
        parts.append(part)
    return "per worker: " + "; ".join(parts)


def bench_case(label: str, spec: TrialSpec, n_trials: int) -> list[Figure]:
    t0 = time.perf_counter()
    run_trial(spec, 10_000)  # design + compile in this process, outside the serial figure
    warm_s = time.perf_counter() - t0
    serial = run_trials(spec, n_trials, scheduler="serial", progress=_quiet)
    serial_rate = 60.0 * n_trials / serial.wall_s
    steady = statistics.median(r.elapsed_s for r in serial.results)
    print(f"{label}, {n_trials} trials of {spec.duration_s} s at {spec.rate_hz:.0f} Hz; first trial in this "
          f"process (design + compile) {warm_s:.2f} s; serial {serial_rate:.0f} trials/min ({serial.wall_s:.2f} s), "
          f"steady state {steady * 1e3:.1f} ms/trial = {60.0 / steady:.0f} trials/min/core", flush=True)
    baseline = "serial, the same trials in this process"
    figures = []
    for method in ("spawn", "forkserver"):
        with LocalPoolScheduler(workers=2, start_method=method) as scheduler:
            for run_label in ("cold", "warm"):  # warm: the same open pool, loops already compiled
                pool = run_trials(spec, n_trials, scheduler=scheduler, progress=_quiet)
                assert pool.results == serial.results, "the pool must reproduce the serial results"
                figures.append(Figure(
                    "bench_trials", f"{label}, local pool (2 workers, {method}), {run_label}",
                    60.0 * n_trials / pool.wall_s, "trials/min", baseline, serial_rate,
                    note=f"{n_trials} trials; " + _per_worker(pool.results),
                ))  # fmt: skip
    return figures


def main(argv: list[str] | None = None) -> list[Figure]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("n_trials", type=int, nargs="?", default=40, help="ball trials (the plate: half as many)")
    args = parser.parse_args(argv)
    return [*bench_case("ball_hata+lqr", SPEC, args.n_trials),
            *bench_case("plate_hasegawa+lqr (0.18 mm plate, 0.3 mm design)", PLATE_SPEC, max(2, args.n_trials // 2))]


if __name__ == "__main__":
    print_table(main())
