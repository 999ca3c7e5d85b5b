"""Benchmark of the batch simulators (a benchmark, not a test: speeds are ratios in one run).

* **MuJoCo**: the 3,600-run sweep of the space robot (60 x 60 grid of initial (psi1, psi2), the
  paper's scenario: Ts = 0.5 s, T = 4 s, the config's RK4 timestep and 1 kHz control) through
  :func:`vcc_mj.batch_mujoco.simulate_batch_mujoco`, against bare stepping of the same model with
  the same number of simulations and the same ``Batch.step`` calls but no controller
  (:func:`vcc_mj.batch_mujoco.bare_batch_stepping`, over ``--bare-fraction`` of the length), both
  in this process. Runs that the P2 guard stops early stop stepping, so the fair comparison is
  physics steps per wall second; simulated seconds per wall second and runs per wall second are
  given too.
* **Reduced model**: the same sweep through :func:`vcc_mj.batch_reduced.simulate_batch_reduced`,
  against ``--single`` runs of :func:`vcc_mj.reduced_sim.simulate_reduced` (DOP853) one by one,
  extrapolated to 3,600.

Usage::

    python scripts/bench_batch.py [--n 60] [--write docs/performance_batch.md]
"""

from __future__ import annotations

import argparse
import os
import platform
import time
from pathlib import Path

import mujoco
import numpy as np

from vcc_mj.batch_mujoco import bare_batch_stepping, simulate_batch_mujoco
from vcc_mj.batch_reduced import simulate_batch_reduced
from vcc_mj.config import load_config
from vcc_mj.io import write_text
from vcc_mj.reduced_sim import simulate_reduced


def grid(cfg, n: int) -> np.ndarray:
    edges = np.linspace(-np.pi, np.pi, n + 1)
    x = 0.5 * (edges[:-1] + edges[1:])
    P1, P2 = np.meshgrid(x, x, indexing="ij")
    return np.stack([P1.ravel(), P2.ravel(), np.full(n * n, cfg.q0()[2])], -1)


def head(load0: tuple[float, float, float]) -> list[str]:
    return [
        "# Performance of the batch simulators",
        "",
        "Measured by `scripts/bench_batch.py` (a benchmark, not a test). "
        f"Machine: {platform.processor() or platform.machine()}, nproc = {os.cpu_count()}, "
        f"{platform.platform()}; MuJoCo {mujoco.__version__}, numpy {np.__version__}. Load "
        f"average at the start {load0[0]:.1f} {load0[1]:.1f} {load0[2]:.1f}: the machine is "
        "shared, so absolute times vary; the ratio is timed in the same process.",
        "",
    ]


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--n", type=int, default=60, help="grid points per axis (runs = n^2)")
    p.add_argument("--timestep", type=float, default=None, help="override mujoco.timestep [s]")
    p.add_argument(
        "--bare-fraction",
        type=float,
        default=0.25,
        help="bare stepping runs this fraction of T (its rate is per step)",
    )
    p.add_argument("--single", type=int, default=20, help="single reduced runs to time")
    p.add_argument("--skip-reduced", action="store_true")
    p.add_argument("--write", type=Path, default=None, help="write a markdown report here")
    args = p.parse_args()
    over = [] if args.timestep is None else [f"mujoco.timestep={args.timestep}"]
    cfg = load_config("space_robot", over)
    q0 = grid(cfg, args.n)
    B, T = len(q0), cfg.simulation["T"]
    load0 = os.getloadavg()
    lines = []

    res = simulate_batch_mujoco(cfg, q0=q0)
    dt = cfg.mujoco["timestep"]
    steps = float(np.sum(np.round(res.t_final / dt)))
    mj_rate = steps / res.info["wall_time_s"]
    bare = bare_batch_stepping(cfg, B, T=args.bare_fraction * T)
    ratio = mj_rate / bare["physics_steps_per_wall_second"]
    print(res.info, bare, flush=True)
    lines += [
        "## MuJoCo: 3,600-run sweep of the space robot" if B == 3600 else f"## MuJoCo: {B} runs",
        "",
        f"{args.n} x {args.n} grid of initial (psi1, psi2) in [-pi, pi)^2, theta(0) and target "
        f"the paper's, paper schedule (Ts = {cfg.schedule['Ts']:g} s, T = {T:g} s), "
        f"{cfg.mujoco['integrator']} at {dt:g} s, control {cfg.mujoco['control_rate']:g} Hz, "
        f"kv {cfg.mujoco['kv']:g}, `mujoco.batch.Batch` with nthread = {res.info['nthread']}.",
        "",
        "| | closed loop (simulate_batch_mujoco) | bare batch stepping |",
        "|---|---|---|",
        f"| wall time [s] | **{res.info['wall_time_s']:.0f}** | {bare['wall_time_s']:.1f} "
        f"(for {args.bare_fraction:g} T) |",
        f"| physics steps / wall s | {mj_rate:.3g} | {bare['physics_steps_per_wall_second']:.3g} |",
        f"| simulated s / wall s | {res.info['simulated_seconds_per_wall_second']:.2f} | "
        f"{bare['simulated_seconds_per_wall_second']:.2f} |",
        f"| runs / wall s | {res.info['runs_per_wall_second']:.2f} | - |",
        f"| controller share of wall time | "
        f"{res.info['controller_wall_time_s'] / res.info['wall_time_s']:.1%} | - |",
        "",
        f"**Ratio closed loop / bare stepping (physics steps per wall second): {ratio:.2f}.** "
        f"Runs stopped early by the P2 guard (singular curve of Fig. 5): "
        f"{100 * np.mean(res.status == 1):.1f} %; simulated in total {steps * dt:.0f} s of "
        f"{B * T:.0f} s.",
        "",
    ]
    if args.write:  # the MuJoCo part is the long one: keep it even if the rest fails
        write_text(args.write, "\n".join(head(load0) + lines))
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
            "## Reduced model: the same sweep",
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
    text = "\n".join(head(load0) + lines)
    print(text)
    if args.write:
        write_text(args.write, text)


if __name__ == "__main__":
    main()
