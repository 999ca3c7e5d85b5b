"""Benchmark of the spatial closed loop in MuJoCo against bare ``mj_step`` (not a test).

One manoeuvre of a spatial config (default ``two_arm_satellite``: a half turn) through
:func:`vcc_mj.sim.spatial.simulate_spatial` on MuJoCo -- planning, the servos' set points along
the plan's timeline at the control rate, the plant's checks and its record, the re-plans from
the measured attitude -- and, in the same process right after, bare ``mj_step`` of the same
model from the same start for the same number of physics steps, the two interleaved (a run,
then the bare stepping, ``--repeat`` times: on a shared machine both see the same load) and
each the best of its ``--repeat``. The ratio is the closed loop's wall time per physics step
over bare stepping's; it is given with and without the planner's own time (its solves,
measured by wrapping ``SpatialPlanner.plan``), since planning is done once per plan, not per
step.

    python scripts/bench_spatial.py [--config two_arm_satellite] [--repeat 3]
                                    [--write docs/performance.md]

``--write`` replaces only this script's section ("spatial") of the file.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time

import mujoco
import numpy as np

from vcc_mj.config import load_config
from vcc_mj.core.spatial import planner as planner_module
from vcc_mj.io import write_section
from vcc_mj.multibody import spatial_compiled
from vcc_mj.sim import spatial


class _TimedMujoco:
    """The mujoco module with its ``mj_step`` timed (what the loop spends in the physics)."""

    def __init__(self, module) -> None:
        self.module = module
        self.seconds = 0.0

    def __getattr__(self, name: str):
        return getattr(self.module, name)

    def mj_step(self, *args, **kwargs) -> None:
        t0 = time.perf_counter()
        self.module.mj_step(*args, **kwargs)
        self.seconds += time.perf_counter() - t0


def bare_seconds(cfg, steps: int, repeat: int = 1) -> tuple[float, float]:
    """The best wall time and the best CPU time of this process [s] of ``steps`` bare mj_step
    of the config's plant model from its start state, the servos' set points zero."""
    sc = spatial.SpatialScenario.of(cfg)
    m = spatial.plant_model(sc)
    best, best_cpu = np.inf, np.inf
    for _ in range(repeat):
        d = mujoco.MjData(m)
        jb = m.joint(sc.base)
        d.qpos[int(jb.qposadr[0]) + 3 : int(jb.qposadr[0]) + 7] = sc.q0
        mujoco.mj_forward(m, d)
        t0, c0 = time.perf_counter(), time.process_time()
        mujoco.mj_step(m, d, nstep=steps)
        best = min(best, time.perf_counter() - t0)
        best_cpu = min(best_cpu, time.process_time() - c0)
    return best, best_cpu


def replay_seconds(cfg, controls: np.ndarray) -> tuple[float, float]:
    """Wall and CPU time [s] of bare mj_step driven by a run's recorded set points
    ``controls`` (instants, n), ``nstep`` physics steps per instant and nothing else: the
    physics of the manoeuvre's own motion, from the run's start state."""
    sc = spatial.SpatialScenario.of(cfg)
    m = spatial.plant_model(sc)
    d = mujoco.MjData(m)
    jb = m.joint(sc.base)
    d.qpos[int(jb.qposadr[0]) + 3 : int(jb.qposadr[0]) + 7] = sc.q0
    d.qpos[[int(m.joint(j).qposadr[0]) for j in sc.actuated]] = sc.phi0
    mujoco.mj_forward(m, d)
    sub = round(1.0 / (float(sc.mujoco["control_rate"]) * m.opt.timestep))
    t0, c0 = time.perf_counter(), time.process_time()
    for u in controls:
        d.ctrl[:] = u
        mujoco.mj_step(m, d, nstep=sub)
    return time.perf_counter() - t0, time.process_time() - c0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", default="two_arm_satellite")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--write", default=None, help="also write this markdown file's section")
    args = ap.parse_args(argv)
    cfg = load_config(args.config)

    planning = [0.0, 0.0]  # wall, CPU [s]
    plan = planner_module.SpatialPlanner.plan

    def timed_plan(self, *a, **k):
        t0, c0 = time.perf_counter(), time.process_time()
        try:
            return plan(self, *a, **k)
        finally:
            planning[0] += time.perf_counter() - t0
            planning[1] += time.process_time() - c0

    planner_module.SpatialPlanner.plan = timed_plan  # type: ignore[method-assign]
    best, bare, steps, first = None, np.inf, 0, None
    best_cpu, bare_cpu = None, np.inf
    timestep = float(spatial.SpatialScenario.of(cfg).mujoco["timestep"])
    for _ in range(args.repeat):
        planning[:] = [0.0, 0.0]
        t0, c0 = time.perf_counter(), time.process_time()
        res = spatial.simulate_spatial(cfg, "mujoco")
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        first = wall if first is None else first
        if best is None or wall < best[0]:
            best = (wall, planning[0], res)
        if best_cpu is None or cpu < best_cpu[0]:
            best_cpu = (cpu, planning[1])
        steps = round(res.info["manoeuvre_time"] / timestep)
        w, c = bare_seconds(cfg, steps)
        bare, bare_cpu = min(bare, w), min(bare_cpu, c)
    # one more run with its physics timed inside the loop: the same motion's mj_step (the bare
    # stepping above holds the start posture, so the arms' collision pairs may differ)
    timed = _TimedMujoco(spatial.mujoco)
    spatial.mujoco = timed  # type: ignore[assignment]
    controls = []
    advance = spatial.MujocoPlant._advance

    def recorded(self) -> None:  # the set points of every instant, for the replay below
        controls.append(self.data.ctrl.copy())
        advance(self)

    spatial.MujocoPlant._advance = recorded  # type: ignore[method-assign]
    try:
        planning[:] = [0.0, 0.0]
        t0 = time.perf_counter()
        spatial.simulate_spatial(cfg, "mujoco")
        timed_wall, timed_plan = time.perf_counter() - t0, planning[0]
    finally:
        spatial.mujoco = timed.module  # type: ignore[assignment]
        planner_module.SpatialPlanner.plan = plan  # type: ignore[method-assign]
        spatial.MujocoPlant._advance = advance  # type: ignore[method-assign]
    # the recorded motion replayed into bare stepping, interleaved with bare stepping at rest
    replay, replay_cpu = np.inf, np.inf
    for _ in range(args.repeat):
        w, c = replay_seconds(cfg, np.array(controls))
        replay, replay_cpu = min(replay, w), min(replay_cpu, c)
        w, c = bare_seconds(cfg, steps)
        bare, bare_cpu = min(bare, w), min(bare_cpu, c)
    wall, plan_s, res = best
    sc = spatial.SpatialScenario.of(cfg)
    out = {
        "config": args.config,
        "status": res.status.value,
        "geodesic_error_rad": res.info["geodesic_error"],
        "manoeuvre_s": res.info["manoeuvre_time"],
        "plans": res.info["plans"],
        "physics_steps": steps,
        "integrator": sc.mujoco["integrator"],
        "timestep_s": timestep,
        "control_rate_hz": sc.mujoco["control_rate"],
        "closed_loop_wall_s": wall,
        "planning_wall_s": plan_s,
        "bare_mj_step_wall_s": bare,
        "ratio": wall / bare,
        "ratio_without_planning": (wall - plan_s) / bare,
        "first_run_wall_s": first,
        "first_run_ratio": first / bare,
        # CPU time of this process: what the others' load on a shared machine changes least
        "closed_loop_cpu_s": best_cpu[0],
        "planning_cpu_s": best_cpu[1],
        "bare_mj_step_cpu_s": bare_cpu,
        "cpu_ratio": best_cpu[0] / bare_cpu,
        "cpu_ratio_without_planning": (best_cpu[0] - best_cpu[1]) / bare_cpu,
        "replay_wall_s": replay,
        "replay_cpu_s": replay_cpu,
        "replay_cpu_ratio": replay_cpu / bare_cpu,
        "timed_run": {
            "wall_s": timed_wall,
            "planning_wall_s": timed_plan,
            "physics_in_loop_s": timed.seconds,
            "loop_over_its_physics": (timed_wall - timed_plan) / timed.seconds,
        },
        "mujoco": mujoco.__version__,
        "numpy": np.__version__,
        "numba": spatial_compiled.numba.__version__ if spatial_compiled.available() else None,
    }
    print(json.dumps(out, indent=1))
    if args.write:
        write_section(args.write, "spatial", report(out, args.repeat))
        print(f"wrote {args.write}")
    return 0


def report(r: dict, repeat: int) -> str:
    """The markdown section of one measurement."""
    load = " ".join(f"{x:.1f}" for x in os.getloadavg())
    steps = r["physics_steps"]
    t = r["timed_run"]
    bare, whole, plan = r["bare_mj_step_wall_s"], r["closed_loop_wall_s"], r["planning_wall_s"]
    loop = whole - plan
    instants = round(r["manoeuvre_s"] * r["control_rate_hz"])
    sub = round(1 / (r["timestep_s"] * r["control_rate_hz"]))
    cpu = platform.processor() or platform.machine()
    numba = f"numba {r['numba']}" if r.get("numba") else "here: not installed"
    cbare, cwhole, cplan = r["bare_mj_step_cpu_s"], r["closed_loop_cpu_s"], r["planning_cpu_s"]
    rw, rc = r["replay_wall_s"], r["replay_cpu_s"]
    rows = [
        ("bare `mj_step`", bare, "1", cbare, "1"),
        (
            "bare `mj_step` replaying the run's set points",
            rw,
            f"{rw / bare:.2f}",
            rc,
            f"{rc / cbare:.2f}",
        ),
        (
            "the closed loop without the planner's solves",
            loop,
            f"{loop / bare:.2f}",
            cwhole - cplan,
            f"{(cwhole - cplan) / cbare:.2f}",
        ),
        (
            "the whole run (`simulate_spatial`)",
            whole,
            f"**{whole / bare:.2f}**",
            cwhole,
            f"**{cwhole / cbare:.2f}**",
        ),
    ]
    table = "\n".join(
        f"| {a} | {w:.2f} | {1e6 * w / steps:.2f} | {x} | {c:.2f} | {y} |" for a, w, x, c, y in rows
    )
    table += (
        f"\n| its first run (the reduced model fitted) | {r['first_run_wall_s']:.2f} | "
        f"{1e6 * r['first_run_wall_s'] / steps:.2f} | {r['first_run_ratio']:.2f} | | |"
    )
    return f"""## The spatial closed loop: `vcc-mj run {r["config"]} --model mujoco`

`python scripts/bench_spatial.py --repeat {repeat} --write docs/performance.md`: one manoeuvre
({r["status"]}, {r["plans"]} plans, {r["manoeuvre_s"]:.1f} s simulated, geodesic error
{r["geodesic_error_rad"]:.2e} rad) against bare `mj_step` of the same model for the same
{steps:,} physics steps ({r["integrator"]} at {r["timestep_s"]:g} s, set points at
{r["control_rate_hz"]:g} Hz), each the best of {repeat} in one process, interleaved.
{cpu}, {os.cpu_count()} cores, load average {load} when it ended; MuJoCo {r["mujoco"]},
numpy {r["numpy"]}. Wall times and this process's CPU times, each the best of its repeats
(the CPU time is what other processes on a shared machine change least).

| | wall [s] | per physics step [us] | against bare `mj_step` | CPU [s] | against bare (CPU) |
|---|---|---|---|---|---|
{table}

The floor of every ratio is bare `mj_step` of the same model for the same number of steps from
the start posture, the servos' set points zero. Replaying the run's recorded set points into
bare `mj_step` (`nstep` {sub} per instant, nothing else) is the physics of the manoeuvre's own
motion: {rc / cbare:.2f}x the floor in CPU time (no contact in either: the bundled robots'
links cannot touch inside their ranges), so that share of every ratio is MuJoCo's and not the
loop's. Against it, the loop without the planner's solves adds
{1e6 * (cwhole - cplan - rc) / instants:.0f} us CPU per control instant (setup included);
in one more run with its `mj_step` calls timed, the loop cost
{t["loop_over_its_physics"]:.2f}x its own physics in wall time. The planner's solves
({r["plans"]} plans) took {cplan:.2f} s CPU ({plan:.2f} s wall), once per plan, not per step:
given apart, and included in the whole run. The process's first run also fits the reduced
model from MuJoCo's momentum matrix (`load_spatial`, cached per file for the later runs) and,
where numba is installed ({numba}), imports it and loads the compiled holonomy from its cache
(about 1 s together on this machine; the first run after installing or changing the code
compiles it instead, once), as every `vcc-mj run` does.

Per instant the loop evaluates nothing of the plan: the set points of a segment are computed
for all its instants at once (`SpeedProfile.timeline`); each instant computes the servo law,
its fault checks and the momentum's maximum on a few Python floats read from MuJoCo's arrays,
and a sample is written into a preallocated row buffer whose geodesic errors are computed once
at the end. The solves evaluate the reduced model on the products of the hinges' bases that
carry a coefficient (80 of 625 for this robot), I_lock inverted by its adjugate, in the compiled
holonomy where numba is installed (`vcc_mj.multibody.spatial_compiled`; else numpy's).
"""


if __name__ == "__main__":
    raise SystemExit(main())
