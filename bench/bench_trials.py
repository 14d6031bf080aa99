"""Monte-Carlo trials per minute: serial vs a local process pool (2 workers, spawn and forkserver).

Usage: ``python bench/bench_trials.py [n_trials]`` (default 40). Cases: ball_hata + lqr at 1 kHz,
1.0 s per trial, and the plate (plate_hasegawa + lqr, Q = I, R = I, 0.18 mm plate flown with the
0.3 mm design) at 1 kHz, 3.0 s per trial (half as many trials), every randomisation on.
Prints trials/min of each scheduler (wall clock of
``run_trials``, pool start-up included), the ratio to serial, and per worker process the time of
its first trial (nominal design + compiling the trial loop) against the median of the others.
"""

from __future__ import annotations

import statistics
import sys
import time

from maglev_experiments.simulation.trials import ImpulseSpec, LocalPoolScheduler, Randomisation, TrialSpec, run_trials
from maglev_experiments.simulation.trials.run import run_trial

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


def _per_worker(results: tuple) -> None:
    for pid in sorted({r.process_id for r in results}):
        mine = [r for r in results if r.process_id == pid]
        first = sum(r.elapsed_s for r in mine if r.compiled_loop)
        rest = [r.elapsed_s * 1e3 for r in mine if not r.compiled_loop]
        print(f"      worker {pid}: {len(mine)} trials, compiling first trial {first:.2f} s, "
              f"others median {statistics.median(rest) if rest else float('nan'):.1f} ms")


def bench_case(label: str, spec: TrialSpec, n_trials: int) -> None:
    t0 = time.perf_counter()
    run_trial(spec, 10_000)  # design + compile in this process, outside the serial figure
    warm_s = time.perf_counter() - t0
    serial = run_trials(spec, n_trials, scheduler="serial", progress=_quiet)
    rate = {"serial": 60.0 * n_trials / serial.wall_s}
    print(f"{label}, {n_trials} trials of {spec.duration_s} s at {spec.rate_hz:.0f} Hz; "
          f"first trial in this process (design + compile) {warm_s:.2f} s")
    print(f"  serial                    {rate['serial']:9.0f} trials/min  ({serial.wall_s:.2f} s)")
    for method in ("spawn", "forkserver"):
        with LocalPoolScheduler(workers=2, start_method=method) as scheduler:
            for run_label in ("cold", "warm"):  # warm: the same open pool, loops already compiled
                pool = run_trials(spec, n_trials, scheduler=scheduler, progress=_quiet)
                assert pool.results == serial.results, "the pool must reproduce the serial results"
                rate[method] = 60.0 * n_trials / pool.wall_s
                print(f"  local(2, {method:10s}) {run_label} {rate[method]:9.0f} trials/min  "
                      f"({pool.wall_s:.2f} s)  "
                      f"x{rate[method] / rate['serial']:.2f} vs serial")
                _per_worker(pool.results)
    steady = statistics.median(r.elapsed_s for r in serial.results)
    print(f"  serial steady state {steady * 1e3:.1f} ms/trial = {60.0 / steady:.0f} trials/min/core")


def main(n_trials: int = 40) -> None:
    bench_case("ball_hata+lqr", SPEC, n_trials)
    bench_case("plate_hasegawa+lqr (0.18 mm plate, 0.3 mm design)", PLATE_SPEC, max(2, n_trials // 2))


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 40)
