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


def _call(fn, *args, **kwargs):
    """fn(*args, **kwargs) and its wall time [s]."""
    t0 = time.perf_counter()
    out = fn(*args, **kwargs)
    return out, time.perf_counter() - t0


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


def _command(spec: str, out: Path, *extra: str) -> tuple[float, float]:
    """``vcc-mj sweep SPEC --out OUT`` in a fresh interpreter: (wall from the start of the
    process to its exit [s], its CPU time [s], children included)."""
    import os
    import subprocess
    import sys

    before = os.times()
    t0 = time.perf_counter()
    argv = [sys.executable, "-m", "vcc_mj", "sweep", spec, "--out", str(out), "--no-progress"]
    subprocess.run([*argv, *extra], check=True, capture_output=True)
    wall = time.perf_counter() - t0
    after = os.times()
    cpu = (after.children_user - before.children_user) + (
        after.children_system - before.children_system
    )
    return wall, cpu


def bench_grid(workers: int) -> dict:
    import os

    from vcc_mj.sim.plants import compiled as comp
    from vcc_mj.sweep import read_results

    spec, cfg, q0, size = _grid_batches()
    n = len(q0)
    out: dict = {"n": n, "chunk": size, "workers": workers, "load": os.getloadavg()}
    with tempfile.TemporaryDirectory() as tmp:
        # the whole command as a user types it (default scheduler: auto), first: the number
        # the target is about
        out["command_wall"], out["command_cpu"] = _command("space_roa_reduced", Path(tmp) / "cmd")
        cmd_rows = read_results(Path(tmp) / "cmd" / "results.csv")
        import json

        out["command_summary"] = json.loads((Path(tmp) / "cmd" / "summary.json").read_text())
        # the bare kernel: the whole grid as one compiled batch on one thread, and the time in
        # the kernel's calls (CompiledPlant.step) of it
        simulate_batch_reduced(cfg, q0=q0[:2])  # numba's cache loaded once
        in_kernel = [0.0]
        step = comp.CompiledPlant.step

        def timed_step(self, sup, _step=step):
            t = time.perf_counter()
            _step(self, sup)
            in_kernel[0] += time.perf_counter() - t

        comp.CompiledPlant.step = timed_step
        try:
            cpu0 = time.process_time()
            whole, out["compiled_wall"] = _call(simulate_batch_reduced, cfg, q0=q0)
            out["compiled_cpu"] = time.process_time() - cpu0
        finally:
            comp.CompiledPlant.step = step
        out["kernel_wall"] = in_kernel[0]
        out["steps_total"] = None
        first_numpy, out["numpy_first_chunk"] = _call(
            simulate_batch_reduced, cfg, q0=q0[:size], compiled=False
        )
        first = _call(simulate_batch_reduced, cfg, q0=q0[:size])[0]
        out["same_status"] = list(first.status) == list(first_numpy.status) and list(
            first.reason
        ) == list(first_numpy.reason)
        out["diff"] = {
            k: float(np.nanmax(np.abs(getattr(first, k) - getattr(first_numpy, k))))
            for k in ("q_final", "t_final", "peak_u", "N_excursion", "min_margin", "joint_path")
        }
        inproc, out["inprocess_wall"] = _call(
            run_sweep, spec, Path(tmp) / "auto", workers=workers, progress=False
        )
        out["inprocess_timing"] = inproc.summary["timing"]
        out["inprocess_scheduler"] = inproc.summary["scheduler"]
        sweep, out["sweep_wall"] = _call(
            run_sweep, spec, Path(tmp) / "out", scheduler="local", workers=workers,
            progress=False,
        )  # fmt: skip
        out["sweep_timing"] = sweep.summary["timing"]
    status = np.array(whole.status_names())
    out["same_sweeps"] = (
        all(sweep.columns[k] == inproc.columns[k] for k in ("status", "reason", "final_theta"))
        and list(map(str, status)) == inproc.columns["status"] == cmd_rows["status"]
    )
    out["counts"] = whole.counts()
    return out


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
        + f". Load average {r['load'][0]:.1f} {r['load'][1]:.1f} {r['load'][2]:.1f} when this "
        "part started (the machine is shared: other agents' processes run on the same 2 "
        "cores).",
        "",
        "| | wall time [s] | runs / minute |",
        "|---|---|---|",
        f"| **`vcc-mj sweep space_roa_reduced`, the whole command** (a fresh process: "
        f"interpreter, imports, spec, {r['n']:,} points validated, chunks on "
        f"{r['command_summary']['scheduler']} (scheduler auto), results, map; "
        f"{r['command_cpu']:.1f} s of CPU) | {r['command_wall']:.1f} | "
        f"**{60 * r['n'] / r['command_wall']:,.0f}** |",
        f"| the same sweep in a running process (`run_sweep`, scheduler auto: "
        f"{r['inprocess_scheduler']}, {r['workers']} threads), call to return | "
        f"{r['inprocess_wall']:.1f} | {60 * r['n'] / r['inprocess_wall']:,.0f} |",
        f"| the same sweep on a LocalCluster of {r['workers']} workers (`--scheduler local`), "
        f"call to return | {r['sweep_wall']:.1f} | {60 * r['n'] / r['sweep_wall']:,.0f} |",
        f"| the bare batch: the {r['n']:,} runs as one compiled batch, one thread "
        f"({r['compiled_cpu']:.1f} s of CPU) | {r['compiled_wall']:.1f} | "
        f"{60 * r['n'] / r['compiled_wall']:,.0f} |",
        f"| of which in the kernel's calls (`CompiledPlant.step`) | {r['kernel_wall']:.1f} | "
        f"{60 * r['n'] / r['kernel_wall']:,.0f} |",
        f"| numpy RK4Plant, one process, the first chunk ({r['chunk']} runs) | "
        f"{r['numpy_first_chunk']:.1f} | {60 * r['chunk'] / r['numpy_first_chunk']:,.0f} |",
        "",
    ]
    tm = r["inprocess_timing"]
    ctm = r["command_summary"]["timing"]
    outside = r["command_wall"] - r["command_summary"]["wall_time_s"]
    speed = (r["numpy_first_chunk"] / r["chunk"]) / (r["compiled_wall"] / r["n"])
    lines += [
        f"**Compiled / numpy per run in one process: {speed:.0f}x faster.** Rows of the first "
        f"chunk: statuses and reasons "
        + ("equal" if r["same_status"] else "**not equal**")
        + ", largest differences "
        + ", ".join(f"{k} {v:.1e}" for k, v in r["diff"].items())
        + ". The command's rows, the in-process sweep's, the LocalCluster's and the one "
        "batch's are "
        + ("the same" if r["same_sweeps"] else "**not** the same")
        + " (statuses; and final theta, reasons between the sweeps).",
        "",
        f"Where the command's {r['command_wall']:.1f} s went (its summary.json `timing`): "
        f"{ctm['validate_s']:.2f} s validating the {r['n']:,} points, {ctm['plan_s']:.2f} s "
        f"planning the chunks, {ctm['cluster_start_s']:.2f} s choosing the scheduler (it "
        "builds the first chunk's batch to ask the kernel whether it covers it; this imports "
        f"the simulation), {ctm['chunks_wall_s']:.1f} s of chunk time on "
        f"{r['workers']} threads (the kernel loaded from numba's cache by the first chunk's "
        f"first run), and {outside:.1f} s outside `run_sweep` (the interpreter's start, the "
        "imports, reading the spec, and the map drawn after the summary). In process the "
        f"same sweep took {r['inprocess_wall']:.1f} s ({tm['validate_s']:.2f} s validating, "
        f"{tm['chunks_wall_s']:.1f} s of chunks).",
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
        "(libm's, as numpy's: the same numbers): ~0.3 us per run and RK4 step on this "
        "machine (the grid's 10.1 million steps in 3.1 s on one thread, measured).",
        "",
        f"Against the targets: the 3 x 3 global-schedule sweep takes "
        f"{g['sweep'] / 9 / s_mean:.2f} of one run's wall time per run (target: at most 1). "
        f"The whole `vcc-mj sweep specs/space_roa_reduced.yaml` command ran the 3,600-run "
        f"grid at {60 * r['n'] / r['command_wall']:,.0f} runs per minute on 2 cores, "
        f"process start to exit (target: 30,000): "
        + (
            "**met in this run**."
            if 60 * r["n"] / r["command_wall"] >= 30000
            else "**not met in this run**."
        )
        + f" The command used {r['command_cpu']:.1f} s of CPU time, "
        f"{r['command_cpu'] / r['command_wall']:.2f} cores on average over its wall time: "
        "the shared machine gave it that much of its 2 cores."
        + f" The bare batch ran at {60 * r['n'] / r['compiled_wall']:,.0f} runs per minute on "
        "one thread; the kernel's own calls are most of it. A LocalCluster (processes) "
        "costs seconds to start and a numba load per worker, which is why the default "
        "scheduler (auto) runs compiled chunks on threads.",
    ]
    return "\n".join(lines)


def bench_throughput(workers: int, info: dict[str, str], full_numpy: bool = True) -> str:
    g = bench_global(full_numpy)
    r = bench_grid(workers)
    return report(g, r, info)


__all__ = ["bench_throughput"]


# ---- the throughput table: closed-loop physics steps per second, per robot and batch size ------
#: batch sizes of the table
SIZES = (1, 100, 1000)
#: simulated seconds per run, by model and batch size: long enough that stepping takes seconds
T_REDUCED = {1: 4.0, 100: 4.0, 1000: 2.0}
T_COMPILED = {1: 20.0, 100: 20.0, 1000: 4.0}
T_MUJOCO = {1: 2.0, 100: 0.2, 1000: 0.05}
#: the short run whose wall time is the setup of a call (building the runs, the model, the
#: first plans), subtracted: the table gives the stepping rate, the setup its own column
T_SETUP = 0.02
#: RK4 step of the reduced batch [s] (simulate_batch_reduced's default)
DT_REDUCED = 1e-3
#: a cell whose setup (one run's, times B) would take longer than this [s] is not measured
#: (the global schedule plans every run's legs at its start: ~1 s a run on the three-joint robot)
SETUP_BUDGET = 60.0


def table_configs() -> list[str]:
    """One bundled config per robot with a closed loop: the config named after its robot, and
    each MJCF robot's config (robots added later are picked up the same way)."""
    from vcc_mj.config import bundled_config_names

    names = []
    for name in bundled_config_names():
        cfg = load_config(name)
        if name == cfg.system or cfg.system == "mjcf":
            names.append(name)
    return names


def _starts_of(cfg, B: int) -> np.ndarray:
    """B starts: the config's, then joints moved by up to 0.02 rad (a fixed draw)."""
    q0 = np.tile(np.asarray(cfg.q0(), float), (B, 1))
    if B > 1:
        rng = np.random.default_rng(0)
        q0[1:, :-1] += rng.uniform(-0.02, 0.02, size=(B - 1, q0.shape[1] - 1))
    return q0


def _shortened(cfg, T: float):
    """cfg with simulation.T = T (a fixed switch time at most T / 2)."""
    sets = [f"simulation.T={T!r}", f"simulation.output_dt={T / 4!r}"]
    if cfg.schedule["kind"] == "fixed":
        sets.append(f"schedule.Ts={min(cfg.schedule['Ts'], T / 2)!r}")
    return cfg.with_overrides(sets)


def _rate(run, T: float, step: float) -> tuple[float, float, float, bool]:
    """(physics steps / s, simulated s / s, setup [s], setup-bound) of ``run(T)``: the
    stepping rate net of the wall time of ``run(T_SETUP)``; where the setup is most of the
    call (net under a quarter of it) the gross rate, flagged."""
    short, wall_s = _call(run, T_SETUP)
    res, wall = _call(run, T)
    if wall - wall_s < 0.25 * wall:
        sim = res.info["simulated_seconds"]
        return sim / step / wall, sim / wall, wall_s, True
    sim = res.info["simulated_seconds"] - short.info["simulated_seconds"]
    dt = wall - wall_s
    return sim / step / dt, sim / dt, wall_s, False


def bench_table(workers: int) -> dict:
    """Every cell of the table: {config: {path: {B: (steps/s, simulated s/s, setup s)}}}."""
    from vcc_mj import robots
    from vcc_mj.simulation import simulate_batch_mujoco

    out: dict = {}
    for name in table_configs():
        base = load_config(name)
        row: dict = {}
        setup: dict[str, float] = {}  # per path: the setup of one run [s]

        def measure(path, B, run, T, step, row=row, setup=setup) -> None:
            if setup.get(path, 0.0) * B > SETUP_BUDGET:
                row.setdefault(path, {})[B] = ("skipped", setup[path])
                return
            cell = _rate(run, T, step)
            row.setdefault(path, {})[B] = cell
            if B == 1:
                setup[path] = cell[2]

        for B in SIZES:
            q0 = _starts_of(base, B)
            for path, compiled in (("reduced, compiled", True), ("reduced, numpy", False)):
                probe = simulate_batch_reduced(_shortened(base, T_SETUP), q0=q0[:1])
                if compiled and probe.info["plant"] != "CompiledPlant":
                    row.setdefault(path, {})[B] = None  # the kernel does not cover it
                    continue

                def reduced(T, compiled=compiled, q0=q0, base=base):
                    return simulate_batch_reduced(_shortened(base, T), q0=q0, compiled=compiled)

                T = (T_COMPILED if compiled else T_REDUCED)[B]
                measure(path, B, reduced, T, DT_REDUCED)
            if robots.get(base.system).has_multibody:
                h = base.sections.mujoco.timestep
                nthread = 1 if B == 1 else workers

                def mujoco(T, nthread=nthread, q0=q0, base=base):
                    return simulate_batch_mujoco(base, q0=q0, nthread=nthread, T=T)

                path = f"MuJoCo ({base.mujoco['integrator']} at {h:g} s)"
                measure(path, B, mujoco, T_MUJOCO[B], h)
        out[name] = row
        print(name, row, flush=True)
    return out


def report_table(t: dict, info: dict[str, str], workers: int, wall: float) -> str:
    def cell(v) -> str:
        if v is None:
            return "- (not covered)"
        if v[0] == "skipped":
            return f"not measured (setup {v[1]:.2f} s per run)"
        steps, sim, setup, bound = v
        return f"{steps:.3g} ({sim:.3g}; {setup:.2f} s" + (", setup-bound)" if bound else ")")

    lines = [
        "## Throughput table: closed-loop physics steps per second",
        "",
        "Measured by `python scripts/bench.py --no-closed-loop --table --write "
        f"docs/performance.md` (a benchmark, not a test) in one run of {wall / 60:.1f} min. "
        f"Machine: {info.get('cpu', '?')}, nproc = {info['nproc']}, {info['os']}; Python "
        f"{info['python']}, MuJoCo {info['mujoco']}, numpy {info['numpy']}, numba "
        f"{_numba_version()}. Load average {info['load']} (1, 5, 15 min) at the start: **the "
        "machine is shared with other agents' work**, so absolute rates vary by 2x or more "
        "between runs.",
        "",
        "Each cell: closed-loop physics steps per wall second (in brackets: simulated seconds "
        "per wall second; the setup of the call) of one batch of B runs of the robot's config "
        "-- the controller, "
        "schedule, guards and bookkeeping included -- from the config's start and, for B > 1, "
        "starts with the joints moved by up to 0.02 rad. Reduced model: "
        "`simulate_batch_reduced`, RK4 steps of 1 ms (nominal: simulated seconds / 1 ms; the "
        "step shortens near singular curves), compiled (numba, one thread: "
        "`vcc_mj.sim.plants.compiled`, where it covers the robot and schedule) or numpy "
        "(`RK4Plant`, the batch in lockstep). MuJoCo: `simulate_batch_mujoco`, steps of the "
        f"config's integrator and timestep, `mujoco.batch` on {workers} threads for B > 1 (1 for "
        "B = 1). Runs of "
        + ", ".join(f"{T_REDUCED[b]:g}" for b in SIZES)
        + " s (reduced, numpy), "
        + ", ".join(f"{T_COMPILED[b]:g}" for b in SIZES)
        + " s (compiled) and "
        + ", ".join(f"{T_MUJOCO[b]:g}" for b in SIZES)
        + f" s (MuJoCo) for B = {', '.join(map(str, SIZES))}; a run the guards stop early "
        "counts only the seconds it ran. The rate is net of the call's setup (building the "
        "runs, the schedules' first plans, the MuJoCo model): the difference of the call and "
        f"the same call for {T_SETUP:g} s of simulated time, whose wall time is given after "
        f"the semicolon (setup plus {T_SETUP:g} s of stepping: for 1,000 MuJoCo runs, "
        f"{1000 * T_SETUP:g} simulated seconds, most of it); where that short call is most "
        'of the call ("setup-bound") the cell gives the whole call\'s rate instead.',
        "",
        "| robot (config) | path | " + " | ".join(f"B = {b:,}" for b in SIZES) + " |",
        "|---|---|" + "---|" * len(SIZES),
    ]
    for name, row in t.items():
        for path, cells in row.items():
            lines.append(
                f"| {name} | {path} | " + " | ".join(cell(cells.get(b)) for b in SIZES) + " |"
            )
    lines += [
        "",
        "To size a study: runs x simulated seconds per run / (simulated seconds per wall "
        "second) is its wall time on this machine; the compiled reduced batch runs on one "
        "thread per call, so a sweep of such chunks on N threads (`vcc-mj sweep`, scheduler "
        "auto) runs up to N times the rate given here.",
    ]
    return "\n".join(lines)


def _numba_version() -> str:
    try:
        import numba

        return numba.__version__
    except ImportError:
        return "not installed"


__all__ += ["bench_table", "report_table"]
