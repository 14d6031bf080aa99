"""Closure kernels cached on disk (:mod:`maglev_plant.jit_cache`), and commands whose second run compiles nothing."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest
from numba import njit

from maglev_plant.jit_cache import UncacheableClosureError, cached_njit, interpreted, stable_token
from maglev_plant.models import list_models, load_model

# Runs a CLI command in this interpreter, then lists every numba dispatcher that compiled code in this
# process instead of loading it from the disk cache (a miss, or no disk cache at all).
_COMPILED_IN_PROCESS = textwrap.dedent("""
    import gc, json, sys
    from maglev_experiments.cli.main import main
    code = main(sys.argv[1:])
    from numba.core.caching import NullCache
    from numba.core.dispatcher import Dispatcher
    compiled = sorted(
        d.py_func.__qualname__ for d in gc.get_objects() if isinstance(d, Dispatcher) and d.overloads
        and (isinstance(d._cache, NullCache) or sum(d.stats.cache_misses.values()) > 0))
    print(json.dumps({"code": code, "compiled": compiled}), file=sys.stderr)
""")


@njit(cache=True)
def _double(x):
    return 2.0 * x


@njit(cache=True)
def _triple(x):
    return 3.0 * x


def test_tokens_are_equal_for_equal_code_and_data_and_differ_otherwise():
    assert stable_token(np.arange(3.0)) == stable_token(np.arange(3.0))
    assert stable_token(np.arange(3.0)) != stable_token(np.arange(3))  # dtype
    assert stable_token(np.zeros((2, 3))) != stable_token(np.zeros((3, 2)))  # shape
    assert stable_token((1, 2.0, "a")) == stable_token((1, 2.0, "a"))
    assert stable_token(1) != stable_token(1.0)
    assert stable_token(_double) == stable_token(_double)
    assert stable_token(_double) != stable_token(_triple)


def test_a_closure_over_a_value_without_a_token_is_refused_by_name():
    thing = object()

    def kernel(x):
        return thing

    with pytest.raises(UncacheableClosureError, match=r"kernel\.thing.*object"):
        cached_njit(kernel)
    with pytest.raises(TypeError, match="implied"):
        cached_njit(cache=True)


def test_closure_kernels_compile_once_per_machine_and_load_in_later_processes(tmp_path):
    (tmp_path / "kernmod.py").write_text(textwrap.dedent("""
        from numba import njit
        from maglev_plant.jit_cache import cached_njit

        @njit(cache=True)
        def rhs(x):
            return -x

        def make(n):
            @cached_njit
            def flow(x):
                for _ in range(n):
                    x = x + 0.1 * rhs(x)
                return x
            return flow
    """))
    probe = textwrap.dedent("""
        import json, sys
        import kernmod
        n = int(sys.argv[1])
        flow = kernmod.make(n)
        value = flow(1.0)
        print(json.dumps({"value": value, "hits": sum(flow.stats.cache_hits.values()),
                          "misses": sum(flow.stats.cache_misses.values())}))
    """)
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"),
               PYTHONPATH=os.pathsep.join([str(tmp_path), os.environ.get("PYTHONPATH", "")]))

    def run(n: int) -> dict:
        done = subprocess.run([sys.executable, "-c", probe, str(n)], env=env, capture_output=True, text=True,
                              timeout=120, check=True)
        return json.loads(done.stdout)

    first, second, other = run(3), run(3), run(4)
    assert (first["hits"], first["misses"]) == (0, 1)
    assert (second["hits"], second["misses"]) == (1, 0)  # numba's own key would miss here (issue 6264)
    assert second["value"] == first["value"] == pytest.approx(0.9**3)
    assert (other["hits"], other["misses"]) == (0, 1)  # another captured n is another kernel
    assert other["value"] == pytest.approx(0.9**4)


def _parts(result):  # rhs returns an array, jac a tuple (A, B, E)
    return (result,) if isinstance(result, np.ndarray) else tuple(result)


@pytest.mark.parametrize("name", list_models())
def test_interpreted_kernels_give_the_compiled_kernels_numbers(name):
    """What ``PlantModel.linearize`` relies on: the kernels' Python source, run as Python, is the model."""
    model = load_model(name)
    x_eq, u_eq = model.equilibrium()
    x = x_eq * (1.0 + 1e-3 * np.arange(x_eq.size))  # off the equilibrium: every term non-zero
    kernels = model.kernels()
    for kernel in (kernels.rhs, kernels.jac):
        compiled = kernel(0.0, x, u_eq * 1.01, 0.3, kernels.params)
        python = interpreted(kernel)(0.0, x, u_eq * 1.01, 0.3, kernels.params)
        for c, p in zip(_parts(compiled), _parts(python), strict=True):
            np.testing.assert_allclose(p, c, rtol=1e-14, atol=0.0)
    assert interpreted(len) is len  # not a kernel: as it is


@pytest.mark.parametrize("command", [
    ["orbits", "response-curve", "ball_inoue", "--freq", "12:13", "--json"],
    ["orbits", "diagram", "ball_inoue", "--freq", "12:12.2", "--step", "0.1", "--transient", "2", "--record", "2",
     "--json"],
    ["orbits", "diagram", "ball_hata", "--form", "sampled", "--freq", "20:20.2", "--step", "0.1", "--transient", "2",
     "--record", "2", "--json"],
    ["linearize", "ball_inoue", "--json"],
    ["trials", "run", "--model", "ball_hata", "--law", "lqr", "--impulse", "0.5", "--pulse-s", "0.002",
     "--at-s", "0.05", "--band-m", "50e-6", "--hold-s", "0.05", "--duration-s", "0.12", "--rate-hz", "1000", "--n", "1",
     "--scheduler", "serial", "--json"],
], ids=["response-curve", "diagram", "diagram-sampled", "linearize", "trials"])
def test_a_commands_second_run_compiles_nothing(command):
    def run() -> dict:
        done = subprocess.run([sys.executable, "-c", _COMPILED_IN_PROCESS, *command], capture_output=True,
                              text=True, timeout=300)
        return json.loads(done.stderr.strip().splitlines()[-1])

    run()  # compiles what is not on disk yet (the first run on this machine, or after an edit)
    second = run()
    assert second["code"] == 0
    assert second["compiled"] == []
