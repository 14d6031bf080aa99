"""Throughput of the controller kernel in a compiled loop with a linear (ZOH) ball plant.

Usage: ``python bench/bench_controller_kernel.py [n_samples]`` (default 2,000,000). Figures:
samples/s of the ``lqr`` law on ball_inoue at 1 kHz against the ``pd`` law in the same loop. The
plant step here is a 3x3 matvec, a stand-in for the lead's nonlinear plant kernel.
"""

from __future__ import annotations

import argparse
import time

import numba
import numpy as np

from maglev_control import controller_step, get_law, pack_controller
from maglev_control.plant_info import zoh
from maglev_plant.models import load_model

from figures import Figure, print_table


@numba.njit(cache=True)
def run(params, nc, p, m, phi, gamma, c_out, y_eq, u_eq, x0, n_samples):
    n = phi.shape[0]
    x = x0.copy()
    xn = np.empty(n)
    xc = np.zeros(nc)
    work = np.empty(nc + m)
    command = np.empty(m)
    saturated = np.empty(m, dtype=np.bool_)
    y = np.empty(p)
    for _ in range(n_samples):
        for i in range(p):
            acc = y_eq[i]
            for k in range(n):
                acc += c_out[i, k] * x[k]
            y[i] = acc
        controller_step(params, nc, p, m, xc, y, work, command, saturated)
        for k in range(n):
            acc = 0.0
            for q in range(n):
                acc += phi[k, q] * x[q]
            for j in range(m):
                acc += gamma[k, j] * (command[j] - u_eq[j])
            xn[k] = acc
        x[:] = xn
    return x


LAWS = ("pd", "lqr")  #: the first is the baseline of the others


def main(argv: list[str] | None = None) -> list[Figure]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("n_samples", type=int, nargs="?", default=2_000_000, help="samples per law")
    n_samples = parser.parse_args(argv).n_samples
    plant = load_model("ball_inoue").linearize()
    dt_s = 1e-3
    phi, gamma, _ = zoh(plant, dt_s)
    x0 = np.array([1e-4, 0.0, 0.0])
    rates: dict[str, tuple[float, str]] = {}
    for law in LAWS:
        data = pack_controller(get_law(law).design(plant, dt_s))
        args = (data.params, data.n_states, data.n_outputs, data.n_inputs, phi, gamma, plant.C,
                plant.y_eq, plant.u_eq, x0)
        run(*args, 10)  # compile
        t0 = time.perf_counter()
        x = run(*args, n_samples)
        elapsed = time.perf_counter() - t0
        rates[law] = (n_samples / elapsed, f"{elapsed:.3f} s for {n_samples:,}; final |x| = {np.abs(x).max():.3g}")
    base = LAWS[0]
    return [Figure("bench_controller_kernel", f"{law} law, compiled loop with a ZOH ball plant", rate, "samples/s",
                   f"{base} law, the same loop", rates[base][0], note=note)
            for law, (rate, note) in rates.items() if law != base]


if __name__ == "__main__":
    print_table(main())
