"""Serial, local pool and Dask give identical results for one seed; progress; scheduler errors."""

from __future__ import annotations

import os

import pytest
from trial_fixtures import hata_spec

from maglev_experiments.progress import progress_policy
from maglev_experiments.simulation.trials import (
    LocalPoolScheduler,
    SchedulerError,
    TrialResult,
    TrialSpecError,
    run_trials,
)

N = 6


@pytest.fixture(scope="module")
def serial():
    return run_trials(hata_spec(), N, scheduler="serial", progress=lambda *a: None)


def test_serial_results_are_ordered_and_differ_per_trial(serial) -> None:
    assert [r.index for r in serial.results] == list(range(N))
    assert len({r.conditions.resistance_scale for r in serial.results}) == N
    assert serial.summary.n_trials == N


def test_local_pool_gives_the_serial_results(serial) -> None:
    calls: list[tuple[int, int, TrialResult]] = []
    pool = run_trials(hata_spec(), N, scheduler="local", workers=2, progress=lambda *a: calls.append(a))
    assert pool.results == serial.results
    assert [c[0] for c in calls] == list(range(1, N + 1)) and {c[1] for c in calls} == {N}
    pids = {r.process_id for r in pool.results}
    assert os.getpid() not in pids and 1 <= len(pids) <= 2
    # Each worker process compiles the trial loop on its first trial only.
    assert sum(r.compiled_loop for r in pool.results) == len(pids)


def test_dask_local_cluster_gives_the_serial_results(serial) -> None:
    distributed = pytest.importorskip("distributed")
    cluster = distributed.LocalCluster(n_workers=2, processes=True, threads_per_worker=1,
                                       dashboard_address=None)
    with cluster:
        with distributed.Client(cluster) as client:
            on_client = run_trials(hata_spec(), N, scheduler=client, progress=lambda *a: None)
            by_address = run_trials(hata_spec(), 2, scheduler=cluster.scheduler_address, start=4,
                                    progress=lambda *a: None)
    assert on_client.results == serial.results
    assert by_address.results == serial.results[4:]
    assert on_client.scheduler.startswith("dask(")


def test_default_progress_bar_follows_the_policy(capsys) -> None:
    run_trials(hata_spec(), 2, scheduler="serial")
    assert capsys.readouterr().err == ""  # captured stderr is no terminal: a log gets no bar
    with progress_policy(True):  # what --progress sets
        run_trials(hata_spec(), 2, scheduler="serial")
    err = capsys.readouterr().err
    assert err.startswith("\rtrials |") and err.endswith("\n") and err.count("\n") == 1
    assert err.rstrip().endswith("100.0 %, 2/2 ok 2 fail 0")


def test_unknown_scheduler_and_bad_arguments_raise() -> None:
    with pytest.raises(SchedulerError, match=r"^scheduler: 'threads' is neither"):
        run_trials(hata_spec(), 2, scheduler="threads")
    with pytest.raises(SchedulerError, match=r"^scheduler: cannot run trials on a int"):
        run_trials(hata_spec(), 2, scheduler=3)
    with pytest.raises(TrialSpecError, match=r"^n:"):
        run_trials(hata_spec(), 0, scheduler="serial")
    with pytest.raises(TrialSpecError, match=r"^workers:"):
        LocalPoolScheduler(workers=0)


def test_an_open_forkserver_pool_compiles_once_across_calls(serial) -> None:
    with LocalPoolScheduler(workers=2, start_method="forkserver") as pool:
        first = run_trials(hata_spec(), N, scheduler=pool, progress=lambda *a: None)
        again = run_trials(hata_spec(), N, scheduler=pool, progress=lambda *a: None)
    assert first.results == serial.results and again.results == serial.results
    assert not any(r.compiled_loop for r in again.results)  # the workers kept their compiled loop
    assert {r.process_id for r in again.results} <= {r.process_id for r in first.results}
