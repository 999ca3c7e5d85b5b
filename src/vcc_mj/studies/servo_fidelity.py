"""Servo fidelity: MuJoCo against the reduced model on starts that need fast joints.

The reduced model takes q1_dot = u exactly; MuJoCo's velocity servos follow u through a lag
I_eff / kv and, under a load (the reaction of the other arm, centrifugal forces), with a steady
speed error load / kv. Which servo makes MuJoCo's final theta agree with the reduced model's?

The starts: the paper's space-robot schedule (fixed Ts, no speed bound) over a grid of arm
angles, those whose peak joint speed is between 150 and 300 rad/s on the reduced model (RK4
batch, which agrees with DOP853 to 1e-8 here); ``mujoco.u_max`` raised to 1000 so that nothing
saturates. For each servo setting: |theta_mujoco - theta_reduced| at the end of the run, the
saturation count and the relative momentum drift.

Then the hopping design maps' MuJoCo check (vcc_mj.studies.hopping_design, ``mujoco_check``:
the converged schedule on an 8 x 8 grid of r x m1 and r x J) with the velocity servo and with
its integral part: on how many designs MuJoCo and the reduced model agree on convergence.
Writes the page ``--doc`` (default in a checkout: docs/servo_fidelity.md) and
``servo_fidelity.json`` into ``--out`` (default in a checkout: docs/studies/).

Usage::

    vcc-mj study servo_fidelity [--grid 30] [--starts 12] [--out DIR --doc PAGE.md]
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from ..config import load_config
from ..io import atomic_write
from ..simulation import simulate_batch_mujoco, simulate_batch_reduced
from .common import (
    DEFAULT_OUT,
    argument_parser,
    arm_angle_grid,
    docs_path,
    with_progress,
    write_summary,
)
from .hopping_design import PAIRS, mujoco_check

#: servo settings compared: name -> overrides (the paper config: RK4, 5e-5 s, kv 500)
SERVOS = {
    "velocity, kv 500 (paper config)": [],
    "PI, kv 500, ki 3e5": ["mujoco.ki=3e5"],
    "velocity, kv 2000": ["mujoco.kv=2000"],
    "PI, kv 2000, ki 2e6": ["mujoco.kv=2000", "mujoco.ki=2e6"],
}
#: the issue's criterion [rad]
AGREE = 5e-3
#: hopping servo settings compared on the design maps (configs/hopping_robot_converged.yaml:
#: kv 1000): ki ~ kv^2 / (4 I_eff) damps the slide critically for I_eff ~ 0.8 kg
HOPPING_SERVOS = {
    "velocity, kv 1000 (converged config)": [],
    "PI, kv 1000, ki 3e5": ["mujoco.ki=3e5"],
}


def main(argv: list[str] | None = None) -> int:
    p = argument_parser("servo_fidelity", __doc__)
    p.add_argument("--grid", type=int, default=30, help="n x n arm-angle grid searched")
    p.add_argument("--starts", type=int, default=12, help="starts compared (spread over peaks)")
    p.add_argument("--mujoco-n", type=int, default=8, help="hopping design grid per axis (0: skip)")
    p.add_argument(
        "--out",
        type=Path,
        default=None,
        help=f"folder of servo_fidelity.json (default in a checkout: {DEFAULT_OUT})",
    )
    p.add_argument(
        "--doc",
        type=Path,
        default=None,
        help="the page written (default in a checkout: docs/servo_fidelity.md)",
    )
    args = p.parse_args(argv)
    out = docs_path(args.out, DEFAULT_OUT, "--out")
    doc = docs_path(args.doc, "docs/servo_fidelity.md", "--doc")
    t0 = time.perf_counter()
    base = ["mujoco.u_max=1000"]
    cfg = load_config("space_robot", base)
    _, grid = arm_angle_grid(args.grid, cfg.q0()[2])
    scan = with_progress(simulate_batch_reduced, cfg, "scan [reduced]", q0=grid)
    peak = np.max(scan.peak_u, axis=1)
    pick = np.flatnonzero(scan.ok & (peak > 150) & (peak < 300))
    pick = pick[np.argsort(peak[pick])[::-1]]
    pick = pick[np.linspace(0, len(pick) - 1, min(args.starts, len(pick))).round().astype(int)]
    q0 = grid[pick]
    red = with_progress(simulate_batch_reduced, cfg, "starts [reduced]", q0=q0)
    rows: dict[str, dict] = {}
    for name, ov in SERVOS.items():
        mj = with_progress(
            simulate_batch_mujoco,
            load_config("space_robot", base + ov),
            f"{name} [mujoco]",
            q0=q0,
            nthread=2,
        )
        d = np.abs(np.angle(np.exp(1j * (mj.q_final[:, 2] - red.q_final[:, 2]))))
        rows[name] = {
            "dtheta": d.tolist(),
            "saturated_instants": int(np.sum(mj.saturation_count)),
            "drift": float(np.max(mj.extra["relative_momentum_drift"])),
            "status": mj.status_names().tolist(),
        }
        print(f"{name}: max {d.max():.3g}, {int(np.sum(d <= AGREE))}/{len(d)} within {AGREE:g}")
    hopping: dict[str, dict] = {}
    if args.mujoco_n:
        paper = load_config("hopping_robot")
        for name, ov in HOPPING_SERVOS.items():
            cycles = load_config("hopping_robot_converged", ov)
            hopping[name] = {
                pair: mujoco_check(pair, rng, args.mujoco_n, paper, cycles)["summary"]
                for pair, rng in PAIRS
            }
            print(name, {k: v["pct_agree"] for k, v in hopping[name].items()}, flush=True)
    wall = time.perf_counter() - t0
    write_summary(
        out / "servo_fidelity.json",
        {
            "q0": q0.tolist(),
            "peak_u": peak[pick].tolist(),
            "servos": rows,
            "hopping_design": hopping,
            "wall_time_s": wall,
        },
    )
    lines = [
        "# Servo fidelity",
        "",
        "Generated by `vcc-mj study servo_fidelity` (the numbers of the run that wrote it).",
        "",
        f"{len(q0)} starts of the paper's space-robot schedule (fixed Ts = 0.5 s, T = 4 s) whose "
        f"peak joint speed on the reduced model is {peak[pick].min():.0f}-{peak[pick].max():.0f} "
        f"rad/s (of {np.sum(scan.ok)} completed starts on a {args.grid} x {args.grid} grid of arm "
        "angles), `mujoco.u_max` = 1000 so that nothing saturates, RK4 at 5e-5 s, 1 kHz control. "
        "|theta_mujoco - theta_reduced| at the end of the run [rad]:",
        "",
        f"| servo | max | median | within {AGREE:g} | saturated instants | relative momentum "
        "drift |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    for name, r in rows.items():
        d = np.asarray(r["dtheta"])
        lines.append(
            f"| {name} | {d.max():.2g} | {np.median(d):.2g} | {int(np.sum(d <= AGREE))}/{len(d)} "
            f"| {r['saturated_instants']} | {r['drift']:.2g} |"
        )
    lines += [
        "",
        "A velocity servo kv (u - q_dot) leaves each joint a speed error of (load + I_eff u_dot) "
        "/ kv, and its integral -- a position error along the path -- accumulates over the "
        "run: the joints trace a different path in the (psi1, psi2) plane, and theta, the "
        "holonomy of that path, differs. A stiffer servo shrinks the error only as 1/kv and "
        "costs momentum drift (an explicit integrator needs h kv / I_eff small). The integral "
        "part `mujoco.ki` (a PI servo: kv (u - q_dot) + ki (integral of u - q)) keeps the "
        "joints on the integral of the commanded speeds, so the path error does not accumulate.",
        "",
    ]
    if hopping:
        lines += [
            "## Hopping design maps",
            "",
            f"The MuJoCo check of docs/studies.md ({args.mujoco_n} x {args.mujoco_n} designs per "
            "map, `configs/hopping_robot_converged.yaml`, designs where the first integral "
            "exists): converged = |theta - theta_r| <= 1e-3 at the end; agree = MuJoCo and the "
            "reduced model both converge or both do not.",
            "",
            "| servo | map | designs | converged, reduced | converged, MuJoCo | agree | max "
            "relative momentum drift |",
            "|---|---|---:|---:|---:|---:|---:|",
        ]
        for name, maps in hopping.items():
            for pair, m in maps.items():
                lines.append(
                    f"| {name} | r x {pair} | {m['runs']} | {m['pct_converged_reduced']:.1f} % | "
                    f"{m['pct_converged_mujoco']:.1f} % | {m['pct_agree']:.1f} % | "
                    f"{m['max_relative_momentum_drift']:.2g} |"
                )
        lines.append("")
    lines += [
        f"Wall time {wall:.0f} s on a shared 2-core machine.",
        "",
    ]
    text = "\n".join(lines)
    atomic_write(doc, lambda f: f.write(text))
    print(f"wrote {doc}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
