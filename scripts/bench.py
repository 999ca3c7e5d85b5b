"""Benchmark of the MuJoCo closed loop (a benchmark, not a test).

Per robot (paper scenario, the config's integrator, timestep, kv and control rate), in one run:

* simulated seconds per wall second of the whole closed loop (:func:`simulate_mujoco`);
* the closed loop's cost per physics step divided by the cost of a bare ``mj_step`` on the same
  model, timed in the same process right before and after (target: ratio <= 2, i.e. controller
  and logging cost no more than the physics);
* where a control instant's time goes, each part timed on its own on the run's start state (one
  run, B = 1, on MjData, as :func:`simulate_mujoco` steps it): the physics (``substeps`` bare
  ``mj_step``), the supervisor (:class:`vcc_mj.sim.supervisor.Supervisor` ``update``, ``inputs``
  -- with one VCC input, ``VCCController.input`` -- and ``check``), the plant's read-outs
  (:class:`vcc_mj.sim.plants.mujoco.MujocoPlant` ``state``, ``measure``, ``apply``) and its step
  besides the physics (``mj_step1`` to the new state, the warning check); the rest of the loop
  (:func:`vcc_mj.sim.loop.run`: recording, bookkeeping) is the closed loop minus these.

Each timing is the best of ``--repeat`` tries (the least disturbed by the machine).

Usage::

    python scripts/bench.py [--repeat 3] [--T 1.0] [--write docs/performance.md]

``--T`` shortens the runs (a smoke test; the report is measured at the configs' T).
``--throughput`` adds many reduced runs (scripts/bench_throughput.py): a batch against one run,
the compiled batch of the region-of-attraction grid and its sweep.
``--write`` replaces only this script's section of the file (``scripts/bench_batch.py`` owns
another one).
"""

from __future__ import annotations

import argparse
import os
import platform
import subprocess
import textwrap
import time
from collections.abc import Callable
from pathlib import Path

import mujoco
import numpy as np

from vcc_mj.config import Config, load_config
from vcc_mj.io import write_section
from vcc_mj.multibody.model import RobotHandles, build_model
from vcc_mj.scenario import build, guard_limits, make_runs
from vcc_mj.sim.plants.mujoco import Timing
from vcc_mj.sim.status import Status
from vcc_mj.sim.supervisor import Supervisor
from vcc_mj.simulation import mujoco_plant, mujoco_timing, simulate_mujoco

ROBOTS = ("hopping_robot", "space_robot")
#: the same scenarios with another servo (a row each): the plain velocity servo the configs had
#: before the servo-fidelity study (no feed-forward, no integral part; the configs' default is
#: the PI servo with the feed-forward, docs/physics.md)
VARIANTS = (("space_robot", ("mujoco.feedforward=none", "mujoco.ki=0")),)

#: calls per timing of one part of a control instant
CALLS = 2000
#: calls per timing of one part right after a physics step (each call after ``substeps`` steps)
CALLS_AFTER_STEP = 300


def _best(fn: Callable[[], object], repeat: int) -> float:
    out = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t0)
    return min(out)


def _per_call(fn: Callable[[], object], repeat: int, k: int = CALLS) -> float:
    """Seconds per call of fn, best of ``repeat`` tries of k calls."""

    def calls() -> None:
        for _ in range(k):
            fn()

    return _best(calls, repeat) / k


def bare_step_time(cfg: Config, timing: Timing, repeat: int) -> float:
    """Seconds per bare physics step: mj_step in C, ``substeps`` at a time as the closed loop
    calls it, from the run's start state (servos at the first input)."""
    model = build_model(cfg)
    data = mujoco.MjData(model)
    h = RobotHandles.from_model(model, cfg.system)
    ctl, schedule = build(cfg)
    q0 = np.asarray(cfg.q0(), float)
    u0, _ = ctl.command(q0, schedule.start(0.0, q0))
    u_max = cfg.mujoco["u_max"]

    def go() -> None:
        h.set_state(model, data, q0, np.clip(u0, -u_max, u_max))
        for _ in range(timing.n_ctrl):
            mujoco.mj_step(model, data, nstep=timing.substeps)

    return _best(go, repeat) / (timing.n_ctrl * timing.substeps)


def instant_parts(cfg: Config, timing: Timing, repeat: int) -> dict[str, float]:
    """Seconds per call of each part of one control instant of one run (B = 1, MjData), at the
    start state in the first stage: the closed loop's objects, each called on its own."""
    runs = make_runs(cfg)
    sup = Supervisor(runs, guard_limits(cfg, "mujoco"))
    plant = mujoco_plant(cfg, timing, B=0)  # one run on MjData, as simulate_mujoco steps it
    sup.start(0.0, runs.q0)
    plant.reset(sup)
    t, q = plant.state()
    q, idx = q.copy(), np.flatnonzero(sup.active)
    u, det = sup.inputs(q)
    seg, ctl = sup.segments[0], runs.controller
    q1 = q[0].copy()
    data = plant.backend.data

    def plant_io() -> None:
        plant.state()
        plant.apply(u, sup)

    def step_extra() -> None:
        mujoco.mj_step1(plant.model, data)
        plant.backend.warnings()

    parts: dict[str, Callable[[], object]] = {
        "update": lambda: sup.update(t, q),
        "inputs": lambda: sup.inputs(q, quiet=True),  # as the loop calls it
        "check": lambda: sup.check(t, q, u, det),
        "measure": lambda: plant.measure(idx),
        "plant_io": plant_io,
        "step_extra": step_extra,
    }
    # the same calls, each right after `substeps` physics steps (of another MjData of the
    # model, so that the run's state stays as it is): where the loop makes them, MuJoCo's
    # stepping has just run and the Python side's code and data are no longer in the caches
    other = mujoco.MjData(plant.model)
    mujoco.mj_copyData(other, plant.model, data)

    def after_step(fn: Callable[[], object]) -> float:
        best = np.inf
        for _ in range(repeat):
            total = 0.0
            for _ in range(CALLS_AFTER_STEP):
                mujoco.mj_step(plant.model, other, nstep=timing.substeps)
                t0 = time.perf_counter()
                fn()
                total += time.perf_counter() - t0
            best = min(best, total / CALLS_AFTER_STEP)
        return best

    with np.errstate(all="ignore"):  # as in the loop
        out: dict[str, float] = {
            "stage": int(seg.stage),
            "vcc_input": _per_call(
                lambda: ctl.input(q1, seg.stage, lambda2=seg.lambda2, H_ref=seg.H_ref), repeat
            ),
        }
        out.update({k: _per_call(fn, repeat) for k, fn in parts.items()})
        out["after_step"] = sum(after_step(fn) for fn in parts.values())
        return out


def machine() -> dict[str, str]:
    cpu = "unknown"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    try:
        nproc = subprocess.run(["nproc"], capture_output=True, text=True).stdout.strip()
    except OSError:
        nproc = str(os.cpu_count())
    return {
        "cpu": cpu,
        "nproc": nproc,
        "os": platform.platform(),
        "python": platform.python_version(),
        "mujoco": mujoco.__version__,
        "numpy": np.__version__,
        "load": " ".join(f"{x:.1f}" for x in os.getloadavg()),
    }


def bench(name: str, repeat: int, T: float | None = None, overrides: tuple = ()) -> dict:
    cfg = load_config(name, [*overrides, *([] if T is None else [f"simulation.T={T}"])])
    mj, T = cfg.mujoco, cfg.simulation["T"]
    timing = mujoco_timing(cfg)
    n_steps = timing.n_ctrl * timing.substeps
    bare_before = bare_step_time(cfg, timing, repeat)
    runs = []
    for _ in range(repeat):
        res = simulate_mujoco(cfg)
        assert res.status not in (Status.FAILED, Status.INTERRUPTED), res.message
        runs.append(res.wall_time_s)
    wall = min(runs)
    bare_after = bare_step_time(cfg, timing, repeat)
    bare = min(bare_before, bare_after)
    parts = instant_parts(cfg, timing, repeat)
    per_instant = wall / timing.n_ctrl
    physics = timing.substeps * bare
    timed = sum(
        parts[k] for k in ("update", "inputs", "check", "measure", "plant_io", "step_extra")
    )
    us = 1e6
    return {
        "robot": name + (f" ({', '.join(overrides)})" if overrides else ""),
        "scenario": name,
        "overrides": overrides,
        "integrator": mj["integrator"],
        "timestep": mj["timestep"],
        "control_rate": mj["control_rate"],
        "substeps": timing.substeps,
        "T": T,
        "physics_steps": n_steps,
        "wall": wall,
        "realtime": T / wall,
        "bare_step_us": bare * us,
        "closed_loop_step_us": wall / n_steps * us,
        "ratio": wall / n_steps / bare,
        "bare_realtime": 1.0 / (bare * (1 / mj["timestep"])),
        "stage": parts["stage"],
        "instant_us": per_instant * us,
        "physics_us": physics * us,
        "ctl_us": parts["vcc_input"] * us,
        "update_us": parts["update"] * us,
        "inputs_us": parts["inputs"] * us,
        "check_us": parts["check"] * us,
        "measure_us": parts["measure"] * us,
        "plant_io_us": parts["plant_io"] * us,
        "step_extra_us": parts["step_extra"] * us,
        "rest_us": (per_instant - physics - timed) * us,
        "after_step_us": parts["after_step"] * us,
    }


def report(rows: list[dict], info: dict[str, str], repeat: int) -> str:
    lines = [
        "| robot | integrator | timestep [s] | control rate [Hz] | substeps | simulated s / wall s "
        "| bare mj_step [us] | closed loop per step [us] | ratio |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['robot']} | {r['integrator']} | {r['timestep']:g} | {r['control_rate']:g} | "
            f"{r['substeps']} | {r['realtime']:.2f} | {r['bare_step_us']:.2f} | "
            f"{r['closed_loop_step_us']:.2f} | **{r['ratio']:.2f}** |"
        )
    lines += [
        "",
        "Where a control instant goes [us per instant]:",
        "",
        "| robot | closed loop | physics (substeps x mj_step) | Supervisor.update | "
        "Supervisor.inputs | of which VCC input | Supervisor.check | MujocoPlant.measure | "
        "state + apply | mj_step1 + warning check | rest of the loop | "
        "the same parts, each right after a physics step |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['robot']} | {r['instant_us']:.1f} | {r['physics_us']:.1f} | "
            f"{r['update_us']:.1f} | {r['inputs_us']:.1f} | {r['ctl_us']:.1f} | "
            f"{r['check_us']:.1f} | {r['measure_us']:.1f} | {r['plant_io_us']:.1f} | "
            f"{r['step_extra_us']:.1f} | {r['rest_us']:.1f} | {r['after_step_us']:.1f} |"
        )
    lines.append("")
    lines.append(
        f"Machine: {info['cpu']}, nproc = {info['nproc']}, {info['os']}; Python {info['python']}, "
        f"MuJoCo {info['mujoco']}, numpy {info['numpy']}. Best of {repeat} tries each; load "
        f"average {info['load']} (1, 5, 15 min) at the start: the machine is shared, so absolute "
        "times vary by up to 2x between runs, while the ratio, timed in the same process around "
        "the closed loop, moves much less."
    )
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument(
        "--T",
        type=float,
        default=None,
        help="shorter runs [s], at least the schedules' Ts (smoke test; default: the configs' T)",
    )
    ap.add_argument("--write", default=None, help="also write this markdown file")
    ap.add_argument(
        "--sweep",
        default=None,
        metavar="SPEC",
        help="also time `vcc-mj sweep SPEC` (MuJoCo) against bare batch stepping",
    )
    ap.add_argument("--workers", type=int, default=2, help="LocalCluster workers of --sweep")
    ap.add_argument(
        "--bare-fraction",
        type=float,
        default=0.05,
        help="bare stepping of the sweep's batch for this fraction of T (twice: before, after)",
    )
    ap.add_argument("--no-closed-loop", action="store_true", help="only the --sweep case")
    ap.add_argument(
        "--split",
        action="store_true",
        help="with --sweep: also two chunks of the first runs (<= 600 each) on 1 worker and on "
        "--workers",
    )
    ap.add_argument(
        "--throughput",
        action="store_true",
        help="also time many reduced runs: a batch against one run, the compiled batch of the "
        "region-of-attraction grid and its sweep (scripts/bench_throughput.py)",
    )
    ap.add_argument(
        "--table",
        action="store_true",
        help="also measure the throughput table: closed-loop physics steps per second for "
        "1, 100 and 1000 runs of each robot, reduced and MuJoCo (scripts/bench_throughput.py)",
    )
    ap.add_argument(
        "--runs",
        type=int,
        default=None,
        help="time only the spec's first RUNS points (a loaded machine); the full sweep's wall "
        "time is then extrapolated from the measured rate and said to be",
    )
    args = ap.parse_args()
    info = machine()
    if not args.no_closed_loop:
        rows = [bench(n, args.repeat, args.T) for n in ROBOTS]
        rows += [bench(n, args.repeat, args.T, ov) for n, ov in VARIANTS]
        table = report(rows, info, args.repeat)
        print(table)
        if args.write:
            path = Path(args.write)
            text = PERFORMANCE_HEAD + "\n" + table + "\n" + reading(rows)
            write_section(path, "closed-loop", text, title=TITLE)
            print(f"wrote {path}")
    if args.throughput:
        from bench_throughput import bench_throughput

        text = bench_throughput(args.workers, info)
        print(text)
        if args.write:
            write_section(Path(args.write), "throughput", text, title=TITLE)
            print(f"wrote {args.write}")
    if args.table:
        from bench_throughput import bench_table, report_table

        t0 = time.perf_counter()
        cells = bench_table(args.workers)
        text = report_table(cells, info, args.workers, time.perf_counter() - t0)
        print(text)
        if args.write:
            write_section(Path(args.write), "throughput-table", text, title=TITLE)
            print(f"wrote {args.write}")
    if args.sweep:
        from bench_sweep import bench_sweep

        text = bench_sweep(
            args.sweep, args.workers, args.bare_fraction, info, args.runs, args.split
        )
        print(text)
        if args.write:
            write_section(Path(args.write), "sweep", text, title=TITLE)
            print(f"wrote {args.write}")


TITLE = "Performance"

PERFORMANCE_HEAD = """## One run: the MuJoCo closed loop

Measured by `python scripts/bench.py --write docs/performance.md` (a benchmark, not a test: speed
is a ratio measured in one run, never a timed unit test).

* **simulated s / wall s**: the whole closed loop of the paper scenario (`simulate_mujoco`:
  physics, controller, schedule, momentum and centre of mass at every control instant, logging).
* **ratio**: closed-loop wall time per physics step divided by a bare `mj_step` on the same model
  in the same process (the `nstep` loop in C from the same start state), timed before and after
  the closed loop. The target is a ratio <= 1.2 (the controller and the logging cost at most a
  fifth of the physics).
* **where a control instant goes**: each part of one instant of the same run (B = 1, on
  MjData), timed on its own at the start state (stage 1) over many calls: the physics
  (`substeps` bare `mj_step`); the supervisor (`vcc_mj.sim.supervisor.Supervisor`): `update`
  (the schedule's segment end), `inputs` (the controller of the run's segment, with one call of
  the generic core `VCCController.input` on a single state, given on its own as "VCC input") and
  `check` (the guards: finite state, joint jumps, the P2 margin in stage 1, the saturation
  count); the MuJoCo plant (`vcc_mj.sim.plants.mujoco.MujocoPlant`): `measure` (angular
  momentum from the `angmom` sensor, the base body's share, centre of mass, joint speeds),
  `state` + `apply` (q from `qpos`, the clamped set points into `ctrl` and, with
  `mujoco.feedforward`, the servos' feed-forward force) and, besides the physics in its step,
  `mj_step1` (fields and sensors at the new state) and the warning check. "Rest of the loop" is
  the closed loop per instant minus all these (`vcc_mj.sim.loop.run`'s own bookkeeping,
  recording every `output_dt`, the run's setup spread over its instants, and what the parts
  cost more in the loop than in a tight loop of their own). The last column times the same
  parts (not the VCC input on its own) each as the first call after `substeps` physics steps:
  an upper bound of their cost in the loop, where only the first call after the step finds
  the Python side's code and data out of the caches.
"""


def reading(rows: list[dict]) -> str:
    """The closing paragraph of the closed-loop section, with this run's numbers."""

    def span(values: list[float], fmt: str = ".0f") -> str:
        lo, hi = f"{min(values):{fmt}}", f"{max(values):{fmt}}"
        return lo if lo == hi else f"{lo}-{hi}"

    variants = [r for r in rows if r["overrides"]]
    rows = [r for r in rows if not r["overrides"]]
    keys = ("update_us", "inputs_us", "check_us", "measure_us", "plant_io_us", "step_extra_us")
    python = [r["instant_us"] - r["physics_us"] for r in rows]
    parts = [sum(r[k] for k in keys) for r in rows]
    after = [r["after_step_us"] for r in rows]
    physics = [r["physics_us"] for r in rows]
    ctl = [r["ctl_us"] for r in rows]
    over = [r for r in rows if r["ratio"] > 1.2]
    text = (
        "Per control period the loop does `substeps` physics steps in C and, in Python, the "
        "parts of the second table. The VCC input, the supervisor, the plant's read-outs, set "
        "points and feed-forward evaluate one run on plain Python floats (the same formulas as "
        "the batch code, held equal by tests/test_fast_path.py and tests/test_feedforward.py); "
        "the VCC input is measured at the start, in stage 1, whose first integral is the "
        f"dearest part. In this run the VCC input took {span(ctl, '.1f')} us (target: <= 10 "
        f"us), and the whole Python side of an instant {span(python)} us against "
        f"{span(physics)} us of physics: {span(parts)} us in the parts timed in a tight loop of "
        f"their own, {span(after)} us in the same parts each timed as the first call after a "
        "physics step (MuJoCo's stepping leaves the Python side's code and data out of the "
        "caches, so the same calls cost more in the loop than in a tight loop), the rest in "
        "the loop's bookkeeping and recording. "
        f"The ratio <= 1.2 needs the Python side at or below ~{0.2 * min(physics):.0f} us per "
        "instant: "
        + (
            "met on every robot."
            if not over
            else "not met on "
            + ", ".join(
                f"{r['robot']} (ratio {r['ratio']:.2f}, "
                f"{r['instant_us'] - 1.2 * r['physics_us']:.1f} us per instant over)"
                for r in over
            )
            + ". What is left is spread over the Python calls and the small numpy calls of an "
            "instant (the law's helpers, the guards' bookkeeping, the read-outs, the "
            "recording), none of them large; a compiled instant (the reduced model, the law "
            "and the guards in one kernel) would be a second implementation of the control law "
            "beside the one every simulator shares -- not done."
        )
        + " At a coarser physics step the ratio grows (5 RK4 steps at 0.2 ms cost less than the "
        "Python side), which is why sweeps run many runs per batch: there the per-instant "
        "Python cost is shared by the batch (see the batch and sweep sections)."
    )
    for v in variants:
        base = next(r for r in rows if r["scenario"] == v["scenario"])
        python_more = (base["instant_us"] - base["physics_us"]) - (
            v["instant_us"] - v["physics_us"]
        )
        text += (
            f" The row {v['robot']} is the plain velocity servo the configs had before the "
            "servo-fidelity study: the configs' feed-forward (computed in `MujocoPlant.apply` at "
            f"every instant) costs {base['plant_io_us'] - v['plant_io_us']:.1f} us more in "
            f"state + apply timed on its own ({python_more:+.1f} us in the loop's Python side), "
            f"the PI servo's integral part {base['physics_us'] - v['physics_us']:+.1f} us in "
            f"the physics (ratio {base['ratio']:.2f} against {v['ratio']:.2f})."
        )
    return "\n### Reading the numbers\n\n" + textwrap.fill(text, 96) + "\n"


if __name__ == "__main__":
    main()
