"""`vcc-mj sweep` on Dask distributed: one LocalCluster of 2 worker processes for the module.

The same sweep in process and on the cluster gives the same rows; a worker killed (SIGKILL)
while it holds a chunk does not cost a row: the scheduler gives its task to another worker.
"""

from __future__ import annotations

import logging
import os
import signal

import dask
import numpy as np
import pytest

from vcc_mj.sweep import parse_spec, run_sweep

distributed = pytest.importorskip("distributed")

SPEC = {
    "base": "space_robot",
    "model": "mujoco",
    "overrides": ["simulation.T=0.15", "schedule.Ts=0.1"],
    "grid": {"initial.psi1": {"linspace": [-0.6, 0.6, 4]}, "gains.lambda2": [4.0, 6.0]},
    "chunk_size": 1,
}
COMPARED = ("status", "reason", "theta_error", "final_psi1", "final_psi2", "final_theta",
            "peak_psi1_dot", "peak_psi2_dot", "switch_time", "relative_momentum_drift")  # fmt: skip


@pytest.fixture(scope="module")
def client():
    # processes: the kill test needs a worker process to kill (threads would die with pytest)
    cluster = distributed.LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        processes=True,
        dashboard_address=None,
        silence_logs=logging.CRITICAL,
    )
    c = distributed.Client(cluster)
    yield c
    c.close()
    cluster.close()


@pytest.fixture(scope="module")
def in_process(tmp_path_factory):
    spec = parse_spec(SPEC)
    return run_sweep(spec, tmp_path_factory.mktemp("inproc"), scheduler="inprocess", progress=False)


def _same_rows(a: dict, b: dict) -> None:
    assert a["run"] == b["run"] == list(range(8))
    for key in COMPARED:
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)


def test_a_local_cluster_gives_the_rows_of_the_in_process_sweep(client, in_process, tmp_path):
    res = run_sweep(parse_spec(SPEC), tmp_path / "o", client=client, progress=False)
    assert res.summary["status"] == "complete" and sorted(res.computed) == list(range(8))
    _same_rows(res.columns, in_process.columns)


def test_a_killed_worker_costs_no_row(client, in_process, tmp_path):
    """After the first chunk is on disk, SIGKILL a worker that holds a chunk (deterministic:
    chosen from the scheduler's own record of what each worker is processing)."""
    killed: list[int] = []

    def kill_a_busy_worker(index: int, done: int) -> None:
        if killed:
            return
        busy = [w for w, keys in client.processing().items() if keys]
        assert busy, "no worker holds a chunk: nothing left to kill mid-sweep"
        pid = client.run(os.getpid, workers=[busy[0]])[busy[0]]
        os.kill(pid, signal.SIGKILL)
        killed.append(pid)

    res = run_sweep(
        parse_spec(SPEC), tmp_path / "o", client=client, progress=False, on_chunk=kill_a_busy_worker
    )
    assert killed
    assert res.summary["status"] == "complete" and res.summary["runs_done"] == 8
    _same_rows(res.columns, in_process.columns)
    client.wait_for_workers(2, timeout=60)  # the nanny restarted it
    assert killed[0] not in client.run(os.getpid).values()


def test_the_sweeps_own_cluster_quiets_its_workers_periodic_work():
    """The LocalCluster a sweep starts gives its workers LOCAL_WORKER_CONFIG (no stack
    profiler, slow ticks, no spilling): their event loops take the GIL from the chunks' Python
    controller otherwise (docs/performance.md)."""
    from vcc_mj.sweep.runner import LOCAL_WORKER_CONFIG, _Executor

    with _Executor("local", 1) as ex:
        seen = ex.client.run(
            lambda: {k: dask.config.get(k) for k in LOCAL_WORKER_CONFIG}  # in the worker
        )
    assert list(seen.values()) == [LOCAL_WORKER_CONFIG]
    assert dask.config.get("distributed.worker.profile.enabled")  # the caller's is untouched


def test_the_sweeps_own_cluster_starts_its_workers_without_the_malloc_trim_threshold(
    monkeypatch,
):
    """Dask's nanny sets MALLOC_TRIM_THRESHOLD_ for its workers (glibc's mmap threshold then
    stays fixed: large allocations map fresh pages at every call); the sweep's LocalCluster
    starts them without it -- also when this process has it, as after another cluster's
    nanny wrote it here -- and leaves this process's environment as it was."""
    from vcc_mj.sweep.runner import LOCAL_WORKER_UNSET_ENV, _Executor

    monkeypatch.setenv("MALLOC_TRIM_THRESHOLD_", "65536")
    before = dict(os.environ)
    with _Executor("local", 1) as ex:
        seen = ex.client.run(lambda: {k: os.environ.get(k) for k in LOCAL_WORKER_UNSET_ENV})
        threads = ex.client.run(lambda: os.environ.get("OMP_NUM_THREADS"))
    assert list(seen.values()) == [dict.fromkeys(LOCAL_WORKER_UNSET_ENV)]
    assert list(threads.values()) == ["1"]  # the rest of the nanny's environment stays
    assert dict(os.environ) == before
