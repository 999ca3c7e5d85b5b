"""Throughput of many reduced runs, as ratios measured in one run (``scripts/bench.py
--throughput``; a benchmark, not a test).

* **A batch against one run**: the 3 x 3 sweep of ``space_robot_global`` starts (psi1, psi2 in
  {-2, 0, 2}) as ``vcc-mj sweep`` runs it (in process), and the same batch directly (compiled,
  then the numpy RK4Plant with and without runs leaving at rest), each per run, against one
  ``simulate_reduced`` (DOP853, what ``vcc-mj run space_robot_global --model reduced`` does) of
  each start.
* **The region-of-attraction grid** of ``specs/space_roa_reduced.yaml`` (3,600 runs): the
  compiled batch in one process, RK4Plant on the grid's first chunk, the rows of the two
  compared, and the whole ``vcc-mj sweep`` on a LocalCluster.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np

from vcc_mj.config import load_config
from vcc_mj.simulation import simulate_batch_reduced, simulate_reduced
from vcc_mj.sweep import load_spec, run_sweep

GLOBAL_STARTS = (-2.0, 0.0, 2.0)


def _timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t0


def _global_spec(tmp: Path) -> Path:
    path = tmp / "global3.yaml"
    grid = "[" + ", ".join(f"{v:g}" for v in GLOBAL_STARTS) + "]"
    path.write_text(
        "base: space_robot_global\nmodel: reduced\ngrid:\n"
        f"  initial.psi1: {grid}\n  initial.psi2: {grid}\nchunk_size: 9\n"
    )
    return path


def bench_global(full_numpy: bool = True) -> dict:
    cfg = load_config("space_robot_global")
    pairs = [(a, b) for a in GLOBAL_STARTS for b in GLOBAL_STARTS]
    q0 = np.array([[a, b, cfg.q0()[2]] for a, b in pairs])
    singles = []
    for a, b in pairs:
        res = simulate_reduced(cfg.with_overrides([f"initial.psi1={a}", f"initial.psi2={b}"]))
        assert res.status == "converged", res.message
        singles.append(res.wall_time_s)
    out: dict = {"single": singles}
    with tempfile.TemporaryDirectory() as tmp:
        spec = load_spec(str(_global_spec(Path(tmp))))
        sweep, wall = _timed(  # as `vcc-mj sweep` runs it (one chunk: in this process)
            lambda: run_sweep(spec, Path(tmp) / "out", scheduler="local", progress=False)
        )
        out["sweep"] = wall
        out["sweep_rows"] = sweep.columns
    out["compiled"] = _timed(lambda: simulate_batch_reduced(cfg, q0=q0))
    out["numpy_rest"] = _timed(lambda: simulate_batch_reduced(cfg, q0=q0, compiled=False))
    if full_numpy:
        out["numpy_full"] = _timed(
            lambda: simulate_batch_reduced(cfg, q0=q0, compiled=False, rest_tol=None)
        )
    return out


def _grid_batches(chunk: int | None = None):
    spec = load_spec("space_roa_reduced")
    cfgs = spec.configs()
    cfg = cfgs[0]
    q0 = np.array([c.q0() for c in cfgs], float)
    size = spec.chunk_size if chunk is None else chunk
    return spec, cfg, q0, size


def bench_grid(workers: int) -> dict:
    spec, cfg, q0, size = _grid_batches()
    n = len(q0)
    simulate_batch_reduced(cfg, q0=q0[:2])  # numba's cache loaded once, as in a worker
    t0 = time.perf_counter()
    chunks = [simulate_batch_reduced(cfg, q0=q0[i : i + size]) for i in range(0, n, size)]
    compiled_wall = time.perf_counter() - t0
    first_numpy, numpy_wall = _timed(
        lambda: simulate_batch_reduced(cfg, q0=q0[:size], compiled=False)
    )
    first = chunks[0]
    same_status = list(first.status) == list(first_numpy.status)
    same_reason = list(first.reason) == list(first_numpy.reason)
    diff = {
        k: float(np.nanmax(np.abs(getattr(first, k) - getattr(first_numpy, k))))
        for k in ("q_final", "t_final", "peak_u", "N_excursion", "min_margin", "joint_path")
    }
    with tempfile.TemporaryDirectory() as tmp:
        sweep, sweep_wall = _timed(
            lambda: run_sweep(
                spec, Path(tmp) / "out", scheduler="local", workers=workers, progress=False
            )
        )
        threads, threads_wall = _timed(
            lambda: run_sweep(
                spec, Path(tmp) / "thr", scheduler="threads", workers=workers, progress=False
            )
        )
    same_sweeps = all(
        sweep.columns[k] == threads.columns[k] for k in ("status", "reason", "final_theta")
    )
    counts = {}
    for c in chunks:
        for k, v in c.counts().items():
            counts[k] = counts.get(k, 0) + v
    return {
        "n": n,
        "chunk": size,
        "compiled_wall": compiled_wall,
        "numpy_first_chunk": numpy_wall,
        "same_status": same_status and same_reason,
        "diff": diff,
        "counts": counts,
        "sweep_wall": sweep_wall,
        "threads_wall": threads_wall,
        "threads_timing": threads.summary["timing"],
        "same_sweeps": same_sweeps,
        "sweep_timing": sweep.summary["timing"],
        "sweep_counts": sweep.summary["counts"],
        "workers": workers,
    }


def report(g: dict, r: dict, info: dict[str, str]) -> str:
    single = np.array(g["single"])
    s_mean = float(np.mean(single))
    _, comp_wall = g["compiled"]
    _, rest_wall = g["numpy_rest"]
    lines = [
        "## Many runs at once: runs that leave when done, the reduced batch compiled",
        "",
        "Measured by `python scripts/bench.py --no-closed-loop --throughput --write "
        "docs/performance.md` (a benchmark, not a test), every number of a table in one run of "
        f"it. Machine: {info.get('cpu', '?')}, nproc = {info['nproc']}; load average "
        f"{info['load']} (1, 5, 15 min) at the start. **The machine is shared with other "
        "agents' work**: absolute times vary by 2x or more between runs; the ratios, measured "
        "in one run within minutes, move much less.",
        "",
        "### A batch against one run: the 3 x 3 global-schedule sweep",
        "",
        "Starts psi1, psi2 in {-2, 0, 2} rad of `space_robot_global` (reduced model, T = 30 s, "
        "every run converged). One run: `simulate_reduced` (DOP853 at rtol 1e-10, what `vcc-mj "
        "run space_robot_global --model reduced` does), timed for each start.",
        "",
        "| | wall time [s] | per run [s] | per run / one run |",
        "|---|---|---|---|",
        f"| one run (`simulate_reduced`, mean of the 9 starts) | - | {s_mean:.3f} "
        f"(max {float(single.max()):.3f}) | 1 |",
        f"| `vcc-mj sweep` of the 3 x 3 grid (one chunk: in process) | {g['sweep']:.2f} | "
        f"{g['sweep'] / 9:.3f} | **{g['sweep'] / 9 / s_mean:.2f}** |",
        f"| the batch, compiled (`simulate_batch_reduced`) | {comp_wall:.2f} | "
        f"{comp_wall / 9:.3f} | {comp_wall / 9 / s_mean:.2f} |",
        f"| the batch on numpy's RK4Plant, runs leaving at rest | {rest_wall:.2f} | "
        f"{rest_wall / 9:.3f} | {rest_wall / 9 / s_mean:.2f} |",
    ]
    if "numpy_full" in g:
        _, full_wall = g["numpy_full"]
        lines.append(
            f"| the batch before: RK4Plant, every run stepped to T | {full_wall:.2f} | "
            f"{full_wall / 9:.3f} | {full_wall / 9 / s_mean:.2f} |"
        )
    rows = g["sweep_rows"]
    ct = np.array(rows["converged_time"], float)
    rt = np.array(rows["rest_time"], float)
    lines += [
        "",
        f"The sweep's rows: {sum(s == 'converged' for s in rows['status'])} of 9 converged, "
        f"t_final 30 s each; converged_time {np.nanmin(ct):.2f}-{np.nanmax(ct):.2f} s, and the "
        f"runs left the batch at rest {np.nanmin(rt - ct):.2f}-{np.nanmax(rt - ct):.2f} s "
        f"later (at {np.nanmin(rt):.2f}-{np.nanmax(rt):.2f} s). The sweep's time includes "
        "validating the spec, writing the rows and map, and loading the compiled kernel from "
        "numba's cache in the process.",
        "",
        "### The region-of-attraction grid: 3,600 reduced runs",
        "",
        f"`specs/space_roa_reduced.yaml`: 60 x 60 starts, the paper's fixed schedule with the "
        f"departure first, T = 4 s, RK4 at 1 ms, chunks of {r['chunk']}. Rows: "
        + ", ".join(f"{v} {k}" for k, v in r["counts"].items() if v)
        + ".",
        "",
        "| | wall time [s] | runs / minute |",
        "|---|---|---|",
        f"| compiled batch, one process (the {r['n'] // r['chunk']} chunks one after another) | "
        f"{r['compiled_wall']:.1f} | {60 * r['n'] / r['compiled_wall']:,.0f} |",
        f"| numpy RK4Plant, one process, the first chunk ({r['chunk']} runs) | "
        f"{r['numpy_first_chunk']:.1f} | {60 * r['chunk'] / r['numpy_first_chunk']:,.0f} |",
        f"| `vcc-mj sweep space_roa_reduced`, LocalCluster of {r['workers']} workers, "
        f"whole command | {r['sweep_wall']:.1f} | {60 * r['n'] / r['sweep_wall']:,.0f} |",
        f"| `vcc-mj sweep space_roa_reduced --scheduler threads --workers {r['workers']}` "
        f"(in process), whole command | {r['threads_wall']:.1f} | "
        f"**{60 * r['n'] / r['threads_wall']:,.0f}** |",
        "",
    ]
    tm = r["sweep_timing"]
    setup = tm["validate_s"] + tm["plan_s"] + tm["cluster_start_s"]
    compute = r["sweep_wall"] - setup
    speed = (r["numpy_first_chunk"] / r["chunk"]) / (r["compiled_wall"] / r["n"])
    lines += [
        f"**Compiled / numpy per run in one process: {speed:.0f}x faster.** Rows of the first "
        f"chunk: statuses and reasons "
        + ("equal" if r["same_status"] else "**not equal**")
        + ", largest differences "
        + ", ".join(f"{k} {v:.1e}" for k, v in r["diff"].items())
        + f". Of the sweep's {r['sweep_wall']:.1f} s, {tm['validate_s']:.1f} s validated the "
        f"3,600 configs, {tm['plan_s']:.1f} s planned the chunks and {tm['cluster_start_s']:.1f}"
        f" s started the cluster; the other {compute:.1f} s ran the chunks on {r['workers']} "
        f"workers ({tm['chunks_wall_s']:.1f} s of worker time, "
        f"{60 * r['n'] / compute:,.0f} runs per minute of that) and wrote the results. "
        f"On threads the sweep starts no processes ({r['threads_timing']['validate_s']:.1f} s "
        f"validating, {r['threads_timing']['chunks_wall_s']:.1f} s of chunks on "
        f"{r['workers']} threads); its rows are "
        + ("the LocalCluster's" if r["same_sweeps"] else "**not** the LocalCluster's")
        + " (statuses, reasons, final theta).",
        "",
        "### Reading the numbers",
        "",
        "The numpy batch (`RK4Plant`) steps every run in lockstep: one step of the batch is "
        "some hundred numpy operations of ~1 us overhead each, whatever the batch's size, and "
        "the batch takes as many steps as its slowest run (near a singular curve `max_dq` "
        "shortens the steps). Before, it also stepped every run to T: 30,000 steps of 1 ms for "
        "runs that had converged by 2-4 s. Two changes: a run at rest in its final segment "
        "leaves the batch (`vcc_mj.sim.rest`), and the reduced space robot's batch runs on a "
        "numba kernel (`vcc_mj.sim.plants.compiled`) that steps each run on its own through "
        "the instants at which nothing happens and hands every other instant to the loop's "
        "one supervisor. What a step costs there is the law's transcendental functions "
        "(libm's, as numpy's: the same numbers), ~1 us per run and step on this machine.",
        "",
        f"Against the targets: the 3 x 3 global-schedule sweep takes "
        f"{g['sweep'] / 9 / s_mean:.2f} of one run's wall time per run (target: at most 1). "
        f"The 3,600-run grid ran at {60 * r['n'] / r['compiled_wall']:,.0f} runs per minute "
        f"in one process, on one core; the whole `vcc-mj sweep` command at "
        f"{60 * r['n'] / r['threads_wall']:,.0f} per minute on {r['workers']} threads and "
        f"{60 * r['n'] / r['sweep_wall']:,.0f} on a LocalCluster of {r['workers']} workers "
        "(target: 30,000 per minute on 2 cores). The LocalCluster's fixed cost, "
        f"{setup:.1f} s (validating 3,600 configs, starting the cluster), is alone "
        f"{setup / (r['n'] / 500):.0%} of the 7.2 s the target allows, and its workers ran "
        f"the chunks {tm['chunks_wall_s'] / r['compiled_wall']:.1f}x as long as one process "
        "did (each loads numba and the kernel, and the shared machine runs other agents' "
        "processes on the same 2 cores). "
        + (
            "The target is met by the threads scheduler in this run."
            if 60 * r["n"] / r["threads_wall"] >= 30000
            else "The 30,000 per minute of the whole command are not shown on this machine."
        )
        + " (The reduced rows of the batch section "
        "above, `scripts/bench_batch.py`, were measured on the numpy batch before these "
        "changes.)",
    ]
    return "\n".join(lines)


def bench_throughput(workers: int, info: dict[str, str], full_numpy: bool = True) -> str:
    g = bench_global(full_numpy)
    r = bench_grid(workers)
    return report(g, r, info)


__all__ = ["bench_throughput"]
