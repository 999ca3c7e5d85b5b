"""A whole MuJoCo `vcc-mj sweep` against bare batch stepping of its simulated seconds, one run.

Called by ``python scripts/bench.py --no-closed-loop --sweep SPEC [--split] --write
docs/performance.md``. Three floors, each bare ``mujoco.batch`` stepping (ctrl at zero, the
closed loop's calls: ``nstep`` = the substeps of a control period, ``stage`` = VEL) of the
spec's model:

* one process with nthread = workers stepping all the runs (before and after the sweep);
* ``workers`` plain processes with nthread = 1, each stepping its share of the runs at once --
  the arrangement the sweep's workers step in (before and after);
* in each worker right after each of its chunks (summary.json ``floor``,
  :mod:`vcc_mj.sweep.floor`): the same core, neighbours and load as the chunk.

``--split``: two chunks of the spec's first runs (at most 600 each) again, on a LocalCluster of 1
worker and of ``workers`` (the 1-vs-2-worker split of the same chunks).
"""

from __future__ import annotations

import dataclasses
import os
import tempfile
import time
from pathlib import Path
from typing import Any

import mujoco
from bench_sweep_ab import Plain, together


def processes_floor(spec_path: str, n: int, T: float, workers: int) -> dict[str, float]:
    """``workers`` plain processes, nthread = 1, stepping n runs between them at once for T."""
    from vcc_mj.sweep import load_spec

    procs = [Plain() for _ in range(workers)]
    try:
        shares = [n // workers + (i < n % workers) for i in range(workers)]
        for p, k in zip(procs, shares, strict=True):
            p.call("prepare_bare", spec_path, k, T, 1, "floor")
        res = together(procs, "step_bare", [("floor",)] * workers)
    finally:
        for p in procs:
            p.close()
    dt = load_spec(spec_path).configs()[0].sections.mujoco.timestep
    wall = max(r["wall"] for r in res)
    return {
        "wall_time_s": wall,
        "simulated_seconds_per_wall_second": sum(r["steps"] for r in res) * dt / wall,
    }


def bench_sweep(
    spec_path: str,
    workers: int,
    fraction: float,
    info: dict[str, str],
    runs: int | None = None,
    split: bool = False,
) -> str:
    """The sweep section of docs/performance.md (see the module docstring)."""
    from vcc_mj.simulation import bare_batch_stepping
    from vcc_mj.sweep import load_spec, run_sweep

    full = load_spec(spec_path)
    spec = full if runs is None else dataclasses.replace(full, points=full.points[:runs])
    cfg = spec.configs()[0]
    n = len(spec)
    T = float(cfg.simulation["T"])
    load0 = os.getloadavg()
    key = "simulated_seconds_per_wall_second"

    def floors() -> tuple[dict, dict]:
        one = bare_batch_stepping(cfg, n, nthread=workers, T=fraction * T)
        return one, processes_floor(spec_path, n, fraction * T, workers)

    one0, procs0 = floors()
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        res = run_sweep(spec, Path(tmp) / "out", scheduler="local", workers=workers)
        wall = time.perf_counter() - t0
    one1, procs1 = floors()
    load1 = os.getloadavg()
    sim_s = float(sum(res.columns["t_final"]))
    rate = sim_s / wall
    one_rate = 0.5 * (one0[key] + one1[key])
    procs_rate = 0.5 * (procs0[key] + procs1[key])
    fl = res.summary["floor"]
    tm = res.summary["timing"]
    counts = ", ".join(f"{v} {k}" for k, v in res.summary["counts"].items() if v)
    mj = cfg.mujoco

    def spread(a: dict, b: dict) -> str:
        return f"{100 * abs(a[key] - b[key]) / (0.5 * (a[key] + b[key])):.0f} %"

    lines = [
        f"## A whole sweep: `vcc-mj sweep {spec_path}`",
        "",
        f"Measured by `python scripts/bench.py --no-closed-loop --sweep {spec_path} "
        + (f"--runs {n} " if n != len(full) else "")
        + ("--split " if split else "")
        + "--write docs/performance.md` (scripts/bench_sweep.py): the sweep exactly as the "
        "command runs it (spec validated, chunks planned, a Dask LocalCluster of "
        f"{workers} worker processes started and stopped, every chunk written, results.csv, "
        "summary.json and map.png), timed from the call to its return, against three floors "
        "of bare `mujoco.batch` stepping of the same model (ctrl at zero, the closed loop's "
        f"calls of {round(1 / (mj['control_rate'] * mj['timestep']))} substeps): one process "
        f"with nthread = {workers} stepping all {n} runs, and {workers} plain processes with "
        "nthread = 1 stepping their shares at once (as the workers step), each for "
        f"{fraction:g} T right before and after the sweep; and the floor each worker measured "
        "right after each of its chunks (summary.json `floor`: the chunk's simulated seconds "
        "at the bare rate of its worker, same core and same load as the chunk).",
        "",
        f"{n} runs of `{spec.base}` ({spec.model}), {mj['integrator']} at "
        f"{mj['timestep']:g} s, control {mj['control_rate']:g} Hz, kv {mj['kv']:g}, "
        f"chunks of {spec.chunk_size}: {counts}; simulated {sim_s:.0f} s of {n * T:.0f} s "
        "(runs the P2 guard stops end early).",
        "",
        "| | simulated s / wall s | the sweep's simulated s at this rate [s] | sweep / floor |",
        "|---|---|---|---|",
        f"| **vcc-mj sweep** ({wall:.0f} s wall, {n / wall:.1f} runs / s) | {rate:.2f} | "
        f"{wall:.0f} | 1 |",
        f"| floor: 1 process, nthread = {workers} (before {one0[key]:.2f}, after "
        f"{one1[key]:.2f}; spread {spread(one0, one1)}) | {one_rate:.2f} | "
        f"{sim_s / one_rate:.0f} | **{rate / one_rate:.2f}** |",
        f"| floor: {workers} processes, nthread = 1 (before {procs0[key]:.2f}, after "
        f"{procs1[key]:.2f}; spread {spread(procs0, procs1)}) | {procs_rate:.2f} | "
        f"{sim_s / procs_rate:.0f} | **{rate / procs_rate:.2f}** |",
        f"| floor in the workers after each chunk (summary.json) | "
        f"{fl['simulated_s'] / fl['floor_wall_s']:.2f} | {fl['floor_wall_s']:.0f} | "
        f"**{fl['floor_to_wall']:.2f}** |",
        "",
    ]
    if n != len(full):
        lines += [
            f"**Only the first {n} of the spec's {len(full)} runs were timed** (`--runs {n}`); "
            f"at the measured {n / wall:.2f} runs / wall s the whole sweep would take about "
            f"{len(full) / (n / wall) / 60:.0f} min here (extrapolated, not measured).",
            "",
        ]
    per = fl["per_worker"]
    lines += [
        "Per worker (summary.json `floor.per_worker`):",
        "",
        "| worker | chunks | chunk wall [s] | of which stepping [s] | CPU [s] | simulated s | "
        "floor [s] | simulated s / wall s |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for i, w in enumerate(per.values()):
        lines.append(
            f"| {i} | {w['chunks']} | {w['wall_s']:.0f} | {w['physics_s']:.0f} | "
            f"{w['cpu_s']:.0f} | {w['simulated_s']:.0f} | {w['floor_s']:.0f} | "
            f"{w['simulated_s'] / w['wall_s']:.2f} |"
        )
    setup = tm["validate_s"] + tm["plan_s"] + tm["cluster_start_s"]
    busy = max(w["wall_s"] for w in per.values())
    lines += [
        "",
        f"Where the wall time went (summary.json `timing`): {setup:.1f} s validating, planning "
        f"and starting the cluster; the busiest worker's chunks {busy:.0f} s "
        f"({100 * busy / wall:.0f} % of the wall time); the chunks' stepping "
        f"{100 * tm['chunks_physics_s'] / tm['chunks_wall_s']:.1f} % of their wall time (the "
        "controller, read-outs, bookkeeping and setup of the batch: the rest), their CPU time "
        f"{100 * tm['chunks_cpu_s'] / tm['chunks_wall_s']:.0f} % of their wall time (below 100 "
        "%: the machine's other processes took the core). Load average "
        f"{load0[0]:.1f} {load0[1]:.1f} {load0[2]:.1f} at the start, {load1[0]:.1f} "
        f"{load1[1]:.1f} {load1[2]:.1f} at the end. Machine: {info.get('cpu', '?')}, nproc = "
        f"{os.cpu_count()}; MuJoCo {mujoco.__version__}.",
    ]
    if split:
        lines += ["", *_split(spec, workers)]
    return "\n".join(lines)


#: runs per chunk of ``--split`` at most (two chunks: a few minutes on 1 worker)
SPLIT_CHUNK = 600


def _split(spec: Any, workers: int) -> list[str]:
    """Two chunks of the spec's first runs (at most :data:`SPLIT_CHUNK` each) on 1 worker and
    on ``workers``: the same chunks."""
    from vcc_mj.sweep import run_sweep

    size = min(spec.chunk_size, SPLIT_CHUNK)
    sub = dataclasses.replace(spec, points=spec.points[: 2 * size], chunk_size=size)
    rows = []
    for w in (1, workers):
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            res = run_sweep(sub, Path(tmp) / "o", scheduler="local", workers=w, progress=False)
            wall = time.perf_counter() - t0
        sim = float(sum(res.columns["t_final"]))
        rows.append((w, wall, sim, res.summary["floor"]["floor_to_wall"]))
    (w1, wall1, sim1, f1), (w2, wall2, sim2, f2) = rows
    return [
        f"1 against {workers} workers on the same two chunks (the spec's first {len(sub)} runs, "
        f"{sim1:.0f} simulated s; `--split`):",
        "",
        "| workers | wall [s] | simulated s / wall s | floor in the workers / wall |",
        "|---|---|---|---|",
        f"| {w1} | {wall1:.0f} | {sim1 / wall1:.2f} | {f1:.2f} |",
        f"| {w2} | {wall2:.0f} | {sim2 / wall2:.2f} | {f2:.2f} |",
        "",
        f"Throughput of {workers} workers / 1 worker: {(sim2 / wall2) / (sim1 / wall1):.2f}.",
    ]
