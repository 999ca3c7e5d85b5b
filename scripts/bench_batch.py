"""Benchmark of the batch simulators (a benchmark, not a test: speeds are ratios in one run).

* **MuJoCo**: the 3,600-run sweep of the space robot (60 x 60 grid of initial (psi1, psi2), the
  paper's scenario: Ts = 0.5 s, T = 4 s, the config's RK4 timestep and 1 kHz control) through
  :func:`vcc_mj.simulation.simulate_batch_mujoco`, against bare stepping of the same model with
  the same number of simulations and the same ``Batch.step`` calls but no controller
  (:func:`vcc_mj.simulation.bare_batch_stepping`, over ``--bare-fraction`` of the length, half
  timed right before the closed loop and half right after, so a change of the machine's load
  shows as a difference of the two), all in this process. Runs that the P2 guard stops early
  stop stepping, so the fair comparison is physics steps per wall second; simulated seconds per
  wall second and runs per wall second are given too. The closed loop's wall time is split by
  timing, inside that run, the loop (:func:`vcc_mj.sim.loop.run`) and the physics in it (the
  MuJoCo plant's ``Batch.step`` calls); the rest of the loop is the controller's share.
* **Reduced model**: the same sweep through :func:`vcc_mj.simulation.simulate_batch_reduced`,
  against ``--single`` runs of :func:`vcc_mj.simulation.simulate_reduced` (DOP853) one by one,
  extrapolated to 3,600.

Usage::

    python scripts/bench_batch.py [--n 60] [--write docs/performance.md]

``--write`` replaces only this script's section of the file (``scripts/bench.py`` owns another
one); the MuJoCo part is written as soon as it is measured.
"""

from __future__ import annotations

import argparse
import os
import platform
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from unittest import mock

import mujoco
import numpy as np

import vcc_mj.simulation
from vcc_mj.config import load_config
from vcc_mj.io import write_section
from vcc_mj.sim.plants import mujoco as mujoco_plant
from vcc_mj.sim.status import Reason
from vcc_mj.simulation import (
    bare_batch_stepping,
    simulate_batch_mujoco,
    simulate_batch_reduced,
    simulate_reduced,
)
from vcc_mj.studies.common import arm_angle_grid


def head(load0: tuple[float, float, float]) -> list[str]:
    return [
        "## Batch sweeps: many closed-loop runs at once",
        "",
        "Measured by `python scripts/bench_batch.py --write docs/performance.md` (a benchmark, not "
        f"a test). Machine: {platform.processor() or platform.machine()}, nproc = "
        f"{os.cpu_count()}, {platform.platform()}; MuJoCo {mujoco.__version__}, numpy "
        f"{np.__version__}. Load average at the start {load0[0]:.1f} {load0[1]:.1f} "
        f"{load0[2]:.1f} (1, 5, 15 min): the machine is shared, so absolute times vary; the ratio "
        "is timed in the same process.",
        "",
    ]


@contextmanager
def loop_clock() -> Iterator[dict[str, float]]:
    """Wall time [s] of the closed loop (``loop``: :func:`vcc_mj.sim.loop.run` as the simulators
    call it) and of the physics in it (``physics``: the MuJoCo batch backend's ``Batch.step``)
    while the block runs; what the loop spends besides the physics is the controller's share
    (supervisor, VCC inputs, read-outs, MuJoCo's warning check)."""
    clock = {"loop": 0.0, "physics": 0.0}
    run, step = vcc_mj.simulation.run, mujoco_plant._BatchBackend.step

    def timed(fn, key):
        def wrapper(*args, **kwargs):
            t0 = time.perf_counter()
            try:
                return fn(*args, **kwargs)
            finally:
                clock[key] += time.perf_counter() - t0

        return wrapper

    with (
        mock.patch.object(vcc_mj.simulation, "run", timed(run, "loop")),
        mock.patch.object(mujoco_plant._BatchBackend, "step", timed(step, "physics")),
    ):
        yield clock


def write(path: Path | None, load0: tuple[float, float, float], lines: list[str]) -> None:
    if path is not None:
        write_section(path, "batch", "\n".join(head(load0) + lines), title="Performance")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--n", type=int, default=60, help="grid points per axis (runs = n^2)")
    p.add_argument("--timestep", type=float, default=None, help="override mujoco.timestep [s]")
    p.add_argument(
        "--bare-fraction",
        type=float,
        default=0.1,
        help="bare stepping runs this fraction of T, half before and half after the closed loop",
    )
    p.add_argument("--single", type=int, default=20, help="single reduced runs to time")
    p.add_argument("--skip-reduced", action="store_true")
    p.add_argument("--write", type=Path, default=None, help="write a markdown report here")
    args = p.parse_args()
    over = [] if args.timestep is None else [f"mujoco.timestep={args.timestep}"]
    cfg = load_config("space_robot", over)
    _, q0 = arm_angle_grid(args.n, cfg.q0()[2])  # the region-of-attraction study's grid
    B, T = len(q0), cfg.simulation["T"]
    load0 = os.getloadavg()
    lines = []

    bare_T = 0.5 * args.bare_fraction * T
    before = bare_batch_stepping(cfg, B, T=bare_T)
    with loop_clock() as clock:
        res = simulate_batch_mujoco(cfg, q0=q0)
    after = bare_batch_stepping(cfg, B, T=bare_T)
    dt = cfg.mujoco["timestep"]
    steps = float(np.sum(np.round(res.t_final / dt)))
    mj_rate = steps / res.info["wall_time_s"]
    rates = [b["physics_steps_per_wall_second"] for b in (before, after)]
    bare_rate = float(np.mean(rates))
    spread = abs(rates[0] - rates[1]) / bare_rate
    bare_wall = before["wall_time_s"] + after["wall_time_s"]
    ctl = (clock["loop"] - clock["physics"]) / res.info["wall_time_s"]
    print(res.info, clock, before, after, flush=True)
    lines += [
        "### MuJoCo: 3,600-run sweep of the space robot"
        if B == 3600
        else f"### MuJoCo: {B}-run sweep of the space robot",
        "",
        f"{args.n} x {args.n} grid of initial (psi1, psi2) in [-pi, pi)^2, theta(0) and target "
        f"the paper's, paper schedule (Ts = {cfg.schedule['Ts']:g} s, T = {T:g} s), "
        f"{cfg.mujoco['integrator']} at {dt:g} s, control {cfg.mujoco['control_rate']:g} Hz, "
        f"kv {cfg.mujoco['kv']:g}, `mujoco.batch.Batch` with nthread = {res.info['nthread']}.",
        "",
        "| | closed loop (simulate_batch_mujoco) | bare batch stepping |",
        "|---|---|---|",
        f"| wall time [s] | **{res.info['wall_time_s']:.0f}** ({res.info['wall_time_s'] / 60:.1f} "
        f"min) | {bare_wall:.1f} (for {args.bare_fraction:g} T) |",
        f"| physics steps / wall s | {mj_rate:.3g} | {bare_rate:.3g} (before {rates[0]:.3g}, "
        f"after {rates[1]:.3g}) |",
        f"| simulated s / wall s | {res.info['simulated_seconds_per_wall_second']:.2f} | "
        f"{bare_rate * dt:.2f} |",
        f"| runs / wall s | {res.info['runs_per_wall_second']:.2f} | - |",
        f"| controller share of wall time | {ctl:.1%} | - |",
        "",
        f"**Ratio closed loop / bare stepping (physics steps per wall second): "
        f"{mj_rate / bare_rate:.2f}.** Runs stopped early by the P2 guard (singular curve of "
        f"Fig. 5): {100 * np.mean(res.reason == Reason.SINGULAR_P2):.1f} %; simulated in total "
        f"{steps * dt:.0f} s of {B * T:.0f} s. The controller (the closed loop besides the "
        "physics steps: VCC input for the whole batch, schedule events, guards, momentum "
        f"bookkeeping, in numpy) takes {ctl:.1%} of the closed loop's wall time; "
        f"the bare rate moved by {spread:.1%} between its two measurements (the machine's load), "
        "which is how precisely the ratio is known.",
        "",
    ]
    write(args.write, load0, lines)  # the MuJoCo part is the long one: keep it if the rest fails
    if not args.skip_reduced:
        rcfg = load_config("space_robot")
        red = simulate_batch_reduced(rcfg, q0=q0)
        # (the grid has a column on psi1 = psi1r, H(q0) = 0, which a single run refuses)
        regular = np.flatnonzero(np.abs(q0[:, 0] - rcfg.qr()[0]) > 1e-3)
        idx = np.random.default_rng(1).choice(regular, size=min(args.single, B), replace=False)
        w = time.perf_counter()
        for i in idx:
            simulate_reduced(
                rcfg.with_overrides([f"initial.psi1={q0[i, 0]}", f"initial.psi2={q0[i, 1]}"])
            )
        per_run = (time.perf_counter() - w) / len(idx)
        print(red.info, per_run, flush=True)
        lines += [
            "### Reduced model: the same sweep",
            "",
            "| | batch (vectorised RK4, 1 ms) | one by one (simulate_reduced, DOP853) |",
            "|---|---|---|",
            f"| wall time for {B} runs [s] | **{red.info['wall_time_s']:.0f}** | "
            f"{per_run * B:.0f} (extrapolated from {len(idx)} random runs) |",
            f"| runs / wall s | {red.info['runs_per_wall_second']:.1f} | {1 / per_run:.1f} |",
            f"| simulated s / wall s | {red.info['simulated_seconds_per_wall_second']:.0f} | - |",
            "",
            f"Speed-up of the batch: {per_run * B / red.info['wall_time_s']:.1f}x "
            f"(RK4 steps: {red.info['steps']}).",
            "",
        ]
    print("\n".join(head(load0) + lines))
    write(args.write, load0, lines)


if __name__ == "__main__":
    main()
