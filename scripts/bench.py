"""Benchmark of the MuJoCo closed loop (a benchmark, not a test).

Per robot (paper scenario, the config's integrator, timestep, kv and control rate), in one run:

* simulated seconds per wall second of the whole closed loop (:func:`simulate_mujoco`);
* the closed loop's cost per physics step divided by the cost of a bare ``mj_step`` on the same
  model, timed in the same process right before and after (target: ratio <= 2, i.e. controller
  and logging cost no more than the physics);
* where the rest goes: one VCC input (``VCCController.input``) and one momentum/COM evaluation.

Each timing is the best of ``--repeat`` tries (the least disturbed by the machine).

Usage::

    python scripts/bench.py [--repeat 3] [--write docs/performance.md]

``--write`` replaces only this script's section of the file (``scripts/bench_batch.py`` owns
another one).
"""

from __future__ import annotations

import argparse
import os
import platform
import subprocess
import time
from pathlib import Path

import mujoco
import numpy as np

from vcc_mj.config import load_config
from vcc_mj.io import write_section
from vcc_mj.multibody.model import RobotHandles, build_model
from vcc_mj.multibody.sim import simulate_mujoco, substeps
from vcc_mj.reduced_sim import build

ROBOTS = ("hopping_robot", "space_robot")


def _best(fn, repeat: int) -> float:
    out = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t0)
    return min(out)


def bare_step_time(cfg, n_steps: int, repeat: int) -> float:
    """Seconds per bare physics step: mj_step in C, nstep at a time, from the run's start state."""
    model = build_model(cfg)
    data = mujoco.MjData(model)
    h = RobotHandles.from_model(model, cfg.system)
    ctl, schedule = build(cfg)
    q0 = np.asarray(cfg.q0(), float)
    u0, _ = ctl.input(q0, schedule.start(0.0, q0).stage)
    n_sub = substeps(cfg)

    def go() -> None:
        h.set_state(model, data, q0, np.clip(u0, -cfg.mujoco["u_max"], cfg.mujoco["u_max"]))
        for _ in range(n_steps // n_sub):
            mujoco.mj_step(model, data, nstep=n_sub)

    return _best(go, repeat) / n_steps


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


def bench(name: str, repeat: int) -> dict:
    cfg = load_config(name)
    mj, T = cfg.mujoco, cfg.simulation["T"]
    n_steps = round(T / mj["timestep"])
    bare_before = bare_step_time(cfg, n_steps, repeat)
    runs = []
    for _ in range(repeat):
        res = simulate_mujoco(cfg)
        assert res.status == "ok", res.message
        runs.append(res.wall_time_s)
    wall = min(runs)
    bare_after = bare_step_time(cfg, n_steps, repeat)
    bare = min(bare_before, bare_after)
    # the parts of a control instant
    ctl, _ = build(cfg)
    q = np.asarray(cfg.q0(), float)
    k = 2000
    t_ctl = _best(lambda: [ctl.input(q, 1) for _ in range(k)], repeat) / k
    model = build_model(cfg)
    data = mujoco.MjData(model)
    h = RobotHandles.from_model(model, cfg.system)
    h.set_state(model, data, q, [0.1, 0.1])

    def measure() -> None:
        for _ in range(k):
            h.angular_momentum(model, data)
            h.base_share(model, data)

    t_mom = _best(measure, repeat) / k
    n_sub = substeps(cfg)
    return {
        "robot": name,
        "integrator": mj["integrator"],
        "timestep": mj["timestep"],
        "control_rate": mj["control_rate"],
        "substeps": n_sub,
        "T": T,
        "physics_steps": n_steps,
        "wall": wall,
        "realtime": T / wall,
        "bare_step_us": bare * 1e6,
        "closed_loop_step_us": wall / n_steps * 1e6,
        "ratio": wall / n_steps / bare,
        "ctl_us": t_ctl * 1e6,
        "momentum_us": t_mom * 1e6,
        "bare_realtime": 1.0 / (bare * (1 / mj["timestep"])),
    }


def report(rows: list[dict], info: dict[str, str], repeat: int) -> str:
    lines = [
        "| robot | integrator | timestep [s] | control rate [Hz] | substeps | simulated s / wall s "
        "| bare mj_step [us] | closed loop per step [us] | ratio | VCC input [us] | "
        "momentum + COM [us] |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['robot']} | {r['integrator']} | {r['timestep']:g} | {r['control_rate']:g} | "
            f"{r['substeps']} | {r['realtime']:.2f} | {r['bare_step_us']:.2f} | "
            f"{r['closed_loop_step_us']:.2f} | **{r['ratio']:.2f}** | {r['ctl_us']:.1f} | "
            f"{r['momentum_us']:.1f} |"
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
    ap.add_argument("--write", default=None, help="also write this markdown file")
    args = ap.parse_args()
    info = machine()
    rows = [bench(n, args.repeat) for n in ROBOTS]
    table = report(rows, info, args.repeat)
    print(table)
    if args.write:
        path = Path(args.write)
        text = PERFORMANCE_HEAD + "\n" + table + "\n" + PERFORMANCE_TAIL
        write_section(path, "closed-loop", text, title=TITLE)
        print(f"wrote {path}")


TITLE = "Performance"

PERFORMANCE_HEAD = """## One run: the MuJoCo closed loop

Measured by `python scripts/bench.py --write docs/performance.md` (a benchmark, not a test: speed
is a ratio measured in one run, never a timed unit test).

* **simulated s / wall s**: the whole closed loop of the paper scenario (`simulate_mujoco`:
  physics, controller, schedule, momentum and centre of mass at every control instant, logging).
* **ratio**: closed-loop wall time per physics step divided by a bare `mj_step` on the same model
  in the same process (the `nstep` loop in C from the same start state), timed before and after
  the closed loop. The target is ratio <= 2: the controller and the logging cost no more than the
  physics.
* **VCC input**: one call of the generic core `VCCController.input` on a single state;
  **momentum + COM**: `RobotHandles.angular_momentum` + `base_share` (kinematics, com
  position/velocity, `mj_subtreeVel`).
"""

PERFORMANCE_TAIL = """
### Reading the numbers

Per control period the loop does `substeps` physics steps in C and, in Python, one VCC input,
the run guards (finite state, joint jumps, the P2 margin in stage 1, the saturation count) and
the momentum bookkeeping. The VCC input is almost all NumPy overhead on a single state: the
reduced models evaluate their formulas on 0-d NumPy arrays (they are written for batches), some
tens of microseconds per call (column "VCC input": stage 1 at the start, whose first integral is
the dearest part; stage 2 costs about half). With 20 physics steps per control period (RK4 at
0.05 ms, control at 1 kHz) the Python side stays below the physics cost; at the 10 steps of a
0.1 ms step it would be about equal (ratio ~2). The controller is the shared core (never a copy
of the control law), so making it faster is a change to the reduced models (e.g. keep scalar
parameters as Python floats), not to the loop.
"""

if __name__ == "__main__":
    main()
