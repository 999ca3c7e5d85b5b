"""Run a sweep: every chunk is one batch simulation, a task on Dask distributed or in process.

The batch is :func:`vcc_mj.simulation.simulate_batch_mujoco` or
:func:`~vcc_mj.simulation.simulate_batch_reduced` -- the code path of a single run (a single
MuJoCo run and each run of a batch share every line of supervision, control and measurement).
Results come back to this process, which writes each finished chunk atomically
(:mod:`vcc_mj.sweep.io`) as soon as it arrives: an interruption (Ctrl-C, SIGTERM) or a lost
worker never costs a finished chunk, and ``resume=True`` computes only the chunks not on disk.
A worker that dies takes its running task with it; Dask's scheduler gives the task to another
worker (the nanny restarts the dead one), so the sweep still completes with every row.
"""

from __future__ import annotations

import logging
import math
import os
import socket
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..config import Config, validate
from ..errors import ConfigError
from ..progress import on_terminal
from .floor import chunk_floor
from .io import (
    check_out_dir,
    finished_chunks,
    preload_map,
    write_chunk,
    write_manifest,
    write_map,
    write_results,
    write_summary,
)
from .plan import Chunk, plan_chunks
from .spec import SweepSpec

#: ``scheduler`` values besides a scheduler address: a LocalCluster, no Dask at all, or no Dask
#: and a thread per worker in this process (the reduced model's compiled batch releases the
#: GIL: its chunks run in parallel without starting worker processes), or the choice between
#: threads and a LocalCluster made by the sweep (:func:`choose_scheduler`)
LOCAL, IN_PROCESS, THREADS, AUTO = "local", "inprocess", "threads", "auto"
#: Dask settings of the workers of the LocalCluster a sweep starts (a cluster given by address
#: keeps its own). A worker runs its task in a thread beside its event loop, whose periodic
#: work takes the GIL from the chunk's Python controller: the statistical profiler sampling
#: the task's stack every 10 ms, the 20 ms tick, the memory monitor every 100 ms and its
#: spilling (a chunk keeps no data on a worker). Measured on the 3,600-run space_roa sweep
#: in two chunks of 1800: each chunk took 144-147 s with Dask's defaults, 135-139 s without
#: the profiler, 126-128 s with these settings -- as long as the same chunk in a plain
#: process next to another (127 s). The system monitor (psutil's CPU, memory and disk counters
#: every 0.5 s, for the dashboard) samples every 10 s, without the disk: a worker's bare stepping
#: took 1.011-1.016 of a plain process's CPU time with Dask's monitor, 1.005-1.010 with this one
#: (quiet / Dask's: paired median 0.995 in two runs of 15 rotated pairs;
#: scripts/bench_sweep_monitor.py).
LOCAL_WORKER_CONFIG = {
    "distributed.worker.profile.enabled": False,
    "distributed.admin.tick.interval": "1s",
    "distributed.worker.memory.monitor-interval": "1s",
    "distributed.worker.memory.target": False,
    "distributed.worker.memory.spill": False,
    "distributed.worker.memory.pause": False,
    "distributed.admin.system-monitor.interval": "10s",
    "distributed.admin.system-monitor.disk": False,
}

#: variables of Dask's ``distributed.nanny.pre-spawn-environ`` the sweep's LocalCluster starts
#: its workers without. MALLOC_TRIM_THRESHOLD_ (65536 by Dask's default) switches off glibc's
#: dynamic mmap threshold: every allocation of 128 KiB or more then maps fresh pages and faults
#: them in, at every call. A chunk keeps no data on its worker (what the trimming is for), and
#: its closed loop allocates such arrays at every control instant: 1206 minor page faults in 10
#: instants of a 600-run chunk with it, 203 without. Its cost is small (scripts/bench_sweep_ab.py,
#: CPU time, interleaved: the closed loop with / without it 1.013 for 600 runs, 1.019 for 1800,
#: against a spread of +-1-3 % between two identical processes; bare stepping 1.002).
LOCAL_WORKER_UNSET_ENV = ("MALLOC_TRIM_THRESHOLD_",)


def local_cluster(n_workers: int) -> Any:
    """The LocalCluster a sweep starts: ``n_workers`` processes of one thread, with
    :data:`LOCAL_WORKER_CONFIG` and without :data:`LOCAL_WORKER_UNSET_ENV`. The caller's
    ``os.environ`` is as it was after the start (a nanny writes its pre-spawn environment into
    the process that runs it)."""
    import dask
    from dask.distributed import LocalCluster

    unset = {f"distributed.nanny.pre-spawn-environ.{k}": None for k in LOCAL_WORKER_UNSET_ENV}
    saved = dict(os.environ)
    try:
        for k in LOCAL_WORKER_UNSET_ENV:  # a spawned worker inherits this process's environment
            os.environ.pop(k, None)
        with dask.config.set({**LOCAL_WORKER_CONFIG, **unset}):  # the workers take it at start
            return LocalCluster(
                n_workers=n_workers,
                threads_per_worker=1,
                processes=True,
                dashboard_address=None,
                silence_logs=logging.ERROR,
            )
    finally:
        os.environ.clear()
        os.environ.update(saved)


def run_chunk(chunk: Chunk, model: str, nthread: int = 1) -> dict[str, list[Any]]:
    """One batch simulation of ``chunk``: per-run columns (a task; runs on a Dask worker)."""
    from ..scenario import make_system
    from ..simulation import simulate_batch_mujoco, simulate_batch_reduced

    cfg = validate(chunk.cfg)
    kwargs = dict(
        q0=chunk.q0,
        params=chunk.params or None,
        gains=chunk.gains or None,
        schedules=chunk.schedules,
    )
    t0, c0 = time.perf_counter(), time.thread_time()
    if model == "mujoco":
        res = simulate_batch_mujoco(cfg, nthread=nthread, **kwargs)
    else:
        res = simulate_batch_reduced(cfg, **kwargs)
    wall, cpu = time.perf_counter() - t0, time.thread_time() - c0
    floor = {"floor_s": math.nan, "bare_rate": math.nan}
    if model == "mujoco":  # the chunk's floor, measured here and now (vcc_mj.sweep.floor)
        floor = chunk_floor(cfg, float(res.info["simulated_seconds"]), nthread)
    B = chunk.B
    coords = cfg.coordinates
    inputs = make_system(cfg).inputs
    nan = np.full(B, np.nan)
    cols: dict[str, Any] = {
        "status": res.status_names(),
        "reason": res.reason_names(),
        "theta_error": res.theta_error,
    }
    for i, c in enumerate(coords):
        cols[f"error_{c}"] = res.error[:, i]
    for i, c in enumerate(coords):
        cols[f"final_{c}"] = res.q_final[:, i]
    for j, name in enumerate(inputs):
        cols[f"peak_{name}"] = res.peak_u[:, j]
    cols.update(
        switch_time=res.switch_time,
        t_final=res.t_final,
        relative_momentum_drift=res.extra.get("relative_momentum_drift", nan),
        max_abs_angular_momentum=res.extra.get("max_abs_angular_momentum", nan),
        com_drift=res.extra.get("com_drift", nan),
        peak_joint_speed=res.extra.get("peak_joint_speed", nan),
        saturation_count=res.saturation_count,
        cycles=res.cycles,
        min_margin=res.min_margin,
        N_excursion=res.N_excursion,
        converged_time=res.converged_time,
        # when the run left its batch at rest (NaN: stepped to its end; vcc_mj.sim.rest)
        rest_time=res.rest_time if len(res.rest_time) == B else nan,
        wall_time_s=np.full(B, wall / B),
        chunk_wall_time_s=np.full(B, wall),
        # of which in MuJoCo's stepping (NaN: the reduced model)
        chunk_physics_time_s=np.full(B, res.info.get("physics_wall_time_s", np.nan)),
        # the CPU time of the chunk's thread: its wall time less what the machine's other
        # processes took of its core
        chunk_cpu_time_s=np.full(B, cpu),
        # the chunk's simulated seconds at the bare stepping rate of its worker (NaN: the
        # reduced model)
        chunk_floor_s=np.full(B, floor["floor_s"]),
        chunk_simulated_s=np.full(B, float(res.info.get("simulated_seconds", np.nan))),
        chunk_worker=[f"{socket.gethostname()}:{os.getpid()}"] * B,  # its process
    )
    return {k: np.asarray(v).tolist() for k, v in cols.items()}


@dataclass
class SweepOutcome:
    """What a sweep wrote and did: the folder, the rows (by column), the summary, and which
    chunks this call computed and which it found finished on disk."""

    out_dir: Path
    columns: dict[str, list[Any]]
    summary: dict[str, Any]
    computed: list[int] = field(default_factory=list)
    resumed: list[int] = field(default_factory=list)


@dataclass
class _Executor:
    """Chunks to results: in process, or as tasks on a Dask client."""

    scheduler: str
    workers: int | None
    client: Any = None
    _own: list[Any] = field(default_factory=list)

    def __enter__(self) -> _Executor:
        if self.scheduler in (IN_PROCESS, THREADS) or self.client is not None:
            return self
        from dask.distributed import Client

        if self.scheduler == LOCAL:
            cluster = local_cluster(self.workers or os.cpu_count() or 1)
            self._own.append(cluster)
            self.client = Client(cluster)
        else:
            try:
                self.client = Client(self.scheduler, timeout=10)
            except (OSError, TimeoutError, ValueError) as exc:
                raise ConfigError(
                    f"--scheduler {self.scheduler!r}: cannot reach a Dask scheduler there "
                    f"({exc}); give local, or an address such as tcp://host:8786"
                ) from None
        self._own.insert(0, self.client)
        return self

    def _threads(self, chunks: list[Chunk], model: str) -> Iterator[tuple[Chunk, dict]]:
        yield from _thread_results(chunks, model, self.workers or os.cpu_count() or 1)

    def n_workers(self) -> int:
        """How many chunks run at once: the cluster's workers, the threads, or 1."""
        if self.client is not None:
            return max(1, len(self.client.scheduler_info().get("workers", {})))
        if self.scheduler == THREADS:
            return self.workers or os.cpu_count() or 1
        return 1

    def __exit__(self, *exc: object) -> None:
        for obj in self._own:  # the client first, then its cluster
            try:
                obj.close()
            except Exception:  # a cluster half torn down by an interrupt
                pass

    def results(self, chunks: list[Chunk], model: str) -> Iterator[tuple[Chunk, dict]]:
        if self.client is None and self.scheduler == THREADS and len(chunks) > 1:
            yield from self._threads(chunks, model)
            return
        if self.client is None:
            for ch in chunks:
                yield ch, run_chunk(ch, model)
            return
        from dask.distributed import as_completed

        futures = {
            self.client.submit(
                run_chunk, ch, model, key=f"vcc-sweep-chunk-{ch.index}-{id(self)}", pure=False
            ): ch
            for ch in chunks
        }
        try:
            for fut in as_completed(futures):
                yield futures[fut], fut.result()
        finally:
            for fut in futures:
                fut.cancel()


def first_run(chunk: Chunk) -> Chunk:
    """The chunk's first run alone, as a chunk of its own (same index)."""
    return Chunk(
        index=chunk.index,
        runs=chunk.runs[:1],
        cfg=chunk.cfg,
        q0=chunk.q0[:1],
        params={k: v[:1] for k, v in chunk.params.items()},
        gains={k: v[:1] for k, v in chunk.gains.items()},
        schedules=None if chunk.schedules is None else chunk.schedules[:1],
    )


def _thread_results(chunks: list[Chunk], model: str, workers: int) -> Iterator[tuple[Chunk, dict]]:
    """The chunks on a pool of ``workers`` threads, each result as it finishes. The first
    chunk's first run goes alone first (its result is not used): it imports the simulation
    and loads the compiled kernel once, before two threads could, so that no chunk runs alone
    (the whole first chunk alone left a core idle for a ninth of the space_roa_reduced grid)."""
    from concurrent.futures import ThreadPoolExecutor, as_completed

    run_chunk(first_run(chunks[0]), model)
    with ThreadPoolExecutor(max_workers=workers) as pool:
        futures = {pool.submit(run_chunk, ch, model): ch for ch in chunks}
        try:
            for fut in as_completed(futures):
                yield futures[fut], fut.result()
        finally:
            for fut in futures:
                fut.cancel()


def choose_scheduler(spec: SweepSpec, chunks: list[Chunk]) -> str:
    """What ``scheduler="auto"`` runs on: threads in this process where the first chunk is a
    compiled reduced batch (its kernel releases the GIL; a LocalCluster takes seconds to start
    and every worker loads the kernel again: 21.1 s against 14.0 s for the 3,600 runs of
    specs/space_roa_reduced.yaml, measured), else a LocalCluster of processes (MuJoCo, and the
    numpy batch, which holds the GIL between its small array operations)."""
    if spec.model != "reduced" or not chunks:
        return LOCAL
    from ..simulation import compiled_reason

    ch = first_run(chunks[0])
    why = compiled_reason(
        validate(ch.cfg),
        q0=ch.q0,
        params=ch.params or None,
        gains=ch.gains or None,
        schedules=ch.schedules,
    )
    return THREADS if why is None else LOCAL


def run_sweep(
    spec: SweepSpec,
    out: str | Path,
    *,
    scheduler: str = AUTO,
    workers: int | None = None,
    resume: bool = False,
    client: Any = None,
    progress: bool = True,
    on_chunk: Callable[[int, int], None] | None = None,
    command: list[str] | None = None,
) -> SweepOutcome:
    """Run every point of ``spec`` and write ``out``/results.csv, summary.json (and map.png
    for two swept keys).

    Parameters
    ----------
    spec
        the validated spec.
    out
        output folder: new or empty, or one this spec wrote before with ``resume=True``.
    scheduler
        ``"auto"`` (threads where the chunks are compiled reduced batches, else a
        LocalCluster: :func:`choose_scheduler`), ``"local"`` (a LocalCluster of ``workers``
        processes), ``"inprocess"`` (no Dask),
        ``"threads"`` (no Dask, ``workers`` threads in this process: the reduced model's
        compiled batch releases the GIL) or a scheduler address (``tcp://host:8786``); ignored
        when ``client`` is given.
    workers
        LocalCluster size (default: the number of CPUs).
    resume
        keep the chunks already in ``out`` and compute only the others.
    client
        an existing ``dask.distributed.Client`` to submit to (tests share one).
    on_chunk
        called as ``on_chunk(chunk_index, chunks_done)`` after each chunk is on disk.
    """
    t0 = time.perf_counter()
    named = (LOCAL, IN_PROCESS, THREADS, AUTO)
    if client is None and scheduler not in named and ":" not in scheduler:
        raise ConfigError(
            f"--scheduler {scheduler!r}: choose auto (threads for the compiled reduced batch, "
            "else local), local (a LocalCluster), inprocess (no Dask), threads (no Dask, a "
            "thread per worker) or a Dask scheduler's address such as tcp://host:8786"
        )
    configs = spec.configs()  # every point validated before anything runs
    t_valid = time.perf_counter()
    chunks = plan_chunks(configs, spec.model, spec.chunk_size)
    t_plan = time.perf_counter()
    out = Path(out)
    check_out_dir(out, spec, resume=resume)
    if client is None and scheduler == AUTO:
        scheduler = choose_scheduler(spec, chunks)
    if client is None and scheduler == LOCAL and len(chunks) == 1:
        # one chunk: a cluster parallelises nothing and takes seconds to start (3.8 s against
        # a 2.2 s chunk of nine runs, measured): the chunk runs in this process
        scheduler = IN_PROCESS
    where = "client" if client is not None else scheduler
    with _Executor(scheduler, workers, client) as ex:  # connected before anything is written
        t_up = time.perf_counter()
        write_manifest(out, spec, chunks, command=command)
        done = finished_chunks(out, spec, len(chunks)) if resume else {}
        todo = [ch for ch in chunks if ch.index not in done]
        preload = None
        if len(spec.keys) == 2 and todo:
            # matplotlib's import (0.8 s) while the chunks run, not after them
            preload = threading.Thread(target=preload_map, name="vcc-sweep-map", daemon=True)
            preload.start()
        computed: list[int] = []
        bar = None
        if progress and on_terminal():  # as every bar of the package: only on a terminal
            from tqdm import tqdm

            bar = tqdm(
                total=len(spec),
                initial=sum(chunks[i].B for i in done),
                unit="run",
                desc="sweep",
                dynamic_ncols=True,
            )
        status = "failed"
        try:
            for ch, cols in ex.results(todo, spec.model):
                write_chunk(out, spec, ch, cols)
                done[ch.index] = cols
                computed.append(ch.index)
                if bar is not None:
                    bar.update(ch.B)
                if on_chunk is not None:
                    on_chunk(ch.index, len(done))
            status = "complete"
        except KeyboardInterrupt:
            status = "interrupted"
            raise
        finally:
            if bar is not None:
                bar.close()
            columns = _rows(spec, configs, chunks, done)
            wall = time.perf_counter() - t0
            summary = write_summary(
                out,
                spec,
                columns,
                status=status,
                chunks=len(chunks),
                chunks_done=len(done),
                computed=len(computed),
                wall_time_s=wall,
                scheduler=where,
                workers=workers,
                timing=_timing(t0, t_valid, t_plan, t_up, [done[i] for i in computed]),
                floor=_floor([done[i] for i in computed], ex.n_workers(), wall),
            )
            write_results(out, columns)
            if preload is not None:
                preload.join()
    if len(spec.keys) == 2:
        write_map(out / "map.png", spec, columns)
    return SweepOutcome(out, columns, summary, computed, sorted(set(done) - set(computed)))


def _timing(
    t0: float, t_valid: float, t_plan: float, t_up: float, chunks: list[dict[str, list]]
) -> dict[str, float]:
    """Where the sweep's wall time went [s]: validating the points, planning the chunks,
    starting (or reaching) the cluster, and, summed over the chunks this call computed, their
    batch simulations' wall time and the part of it in MuJoCo's stepping."""

    def total(key: str) -> float:
        return float(sum(cols[key][0] for cols in chunks if cols.get(key)))

    out = {
        "validate_s": t_valid - t0,
        "plan_s": t_plan - t_valid,
        "cluster_start_s": t_up - t_plan,
        "chunks_wall_s": total("chunk_wall_time_s"),
    }
    physics = total("chunk_physics_time_s")
    if chunks and math.isfinite(physics):  # MuJoCo chunks computed by this call
        out["chunks_physics_s"] = physics
        out["chunks_floor_s"] = total("chunk_floor_s")
    out["chunks_cpu_s"] = total("chunk_cpu_time_s")
    return out


def _floor(chunks: list[dict[str, list]], workers: int, wall: float) -> dict[str, Any] | None:
    """The floor of the chunks this call computed (MuJoCo; None: no chunk has one): their
    simulated seconds at the bare stepping rate each chunk's worker measured after it
    (:mod:`vcc_mj.sweep.floor`), as wall time on ``workers`` workers, its ratio to this call's
    wall time, and the split by worker -- each worker's chunks, their wall, CPU, physics and
    floor time [s] and simulated seconds."""
    floors = [c for c in chunks if c.get("chunk_floor_s") and math.isfinite(c["chunk_floor_s"][0])]
    if not floors:
        return None
    split: dict[str, dict[str, float]] = {}
    keys = (
        ("wall_s", "chunk_wall_time_s"),
        ("cpu_s", "chunk_cpu_time_s"),
        ("physics_s", "chunk_physics_time_s"),
        ("floor_s", "chunk_floor_s"),
        ("simulated_s", "chunk_simulated_s"),
    )
    for c in floors:
        w = split.setdefault(c["chunk_worker"][0], {"chunks": 0, **{k: 0.0 for k, _ in keys}})
        w["chunks"] += 1
        for k, col in keys:
            w[k] += float(c[col][0])
    floor_s = sum(w["floor_s"] for w in split.values())
    simulated = sum(w["simulated_s"] for w in split.values())
    return {
        "workers": workers,
        "simulated_s": simulated,
        "floor_wall_s": floor_s / workers,
        # 1: the sweep ran as fast as bare stepping of its simulated seconds on its workers
        "floor_to_wall": floor_s / workers / wall if wall > 0 else math.nan,
        "per_worker": {k: split[k] for k in sorted(split)},
    }


def _rows(
    spec: SweepSpec, configs: list[Config], chunks: list[Chunk], done: dict[int, dict]
) -> dict[str, list[Any]]:
    """The finished runs as columns, in the order of the points: run, swept keys, results
    (each column put in order at once: no row of its own per run)."""
    if not done:
        return {"run": [], **{key: [] for key in spec.keys}}
    order = sorted(done)
    runs = np.concatenate([np.asarray(chunks[i].runs, np.int64) for i in order])
    perm = np.argsort(runs, kind="stable")
    out: dict[str, list[Any]] = {"run": runs[perm].tolist()}
    for key in spec.keys:
        out[key] = [spec.points[r][key] for r in out["run"]]
    take = perm.tolist()
    joined: dict[str, list[Any]] = {name: [] for name in done[order[0]]}
    joined["chunk"] = []
    for i in order:
        for name, col in done[i].items():
            joined[name] += col
        joined["chunk"] += [i] * chunks[i].B
    for name, col in joined.items():
        out[name] = [col[j] for j in take]
    return out


__all__ = [
    "AUTO",
    "IN_PROCESS",
    "LOCAL",
    "LOCAL_WORKER_CONFIG",
    "LOCAL_WORKER_UNSET_ENV",
    "THREADS",
    "SweepOutcome",
    "choose_scheduler",
    "first_run",
    "local_cluster",
    "run_chunk",
    "run_sweep",
]
