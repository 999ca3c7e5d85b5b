"""Space robot design atlas: the converged schedule's region of attraction over (r, m1/M, J).

For every design of a grid of the arm joints' offset r, the arm-1 tip mass over the body mass
m1/M (M = 5 kg, the paper's) and the body inertia J (the other parameters the paper's), the
fraction of an n x n grid of initial arm angles (psi1, psi2) in [-pi, pi)^2 (cell centres;
theta(0) and the target the paper's) from which the converged schedule
(configs/space_robot_converged.yaml) ends with theta and both joints within 1e-4 rad of the
target on the reduced model: the region of attraction's area, as a fraction of the joint square.
A run counts when its status is ``converged`` under ``tolerance.theta = tolerance.joints =
1e-4`` (the one success test, ``Tolerance.within``, at the end of the run). Each design is one
batch of the compiled kernel (vcc_mj.sim.plants.compiled: the cycles schedule's events in
numba); the designs run on ``--workers`` threads (the kernel releases the GIL). A design whose
VCC quantities do not exist (the config refuses it) has no area.

The MuJoCo check runs ``--mujoco-points`` starts of each of ``--mujoco-designs`` designs (the
largest area, the paper's design, the smallest non-zero area; starts dealt evenly from those
the reduced model turns and those it does not) on the multibody model with the same schedule
and tolerance, and counts the starts on which the two models agree.

Writes design_atlas.png and design_atlas.json into ``--out`` (default in a checkout:
docs/studies/) and the per-run design_atlas.csv into ``--work`` (default: results/design_atlas/,
with one part file per finished design: an interrupted atlas resumes from them).

Usage::

    vcc-mj study design_atlas [--n-r 8] [--n-m 8] [--n-J 6] [--n 17] [--workers 2]
"""

from __future__ import annotations

import json
import math
import os
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from ..config import Config, load_config
from ..errors import ConfigError
from ..io import write_json
from ..simulation import simulate_batch_mujoco, simulate_batch_reduced
from .common import DEFAULT_OUT, arm_angle_grid, docs_path, parser, save_study, work_path

BASE = "space_robot_converged"
#: the atlas's precision: theta and both joints within this of the target [rad]
GOAL_TOL = 1e-4
#: the body mass of every design [kg] (the paper's)
M = 5.0
#: the design axes' ranges: r [m], m1/M, J [kg m^2] (the paper's design: 0.18, 0.6, 1.0)
R_RANGE, M_RANGE, J_RANGE = (0.04, 0.32), (0.2, 1.2), (0.5, 2.0)
PAPER = {"r": 0.18, "m1/M": 0.6, "J": 1.0}


def design_axes(n_r: int, n_m: int, n_J: int) -> dict[str, np.ndarray]:
    """The grid's values on each axis (J on a logarithmic scale)."""
    return {
        "r": np.linspace(*R_RANGE, n_r),
        "m1/M": np.linspace(*M_RANGE, n_m),
        "J": np.geomspace(*J_RANGE, n_J),
    }


def design_config(r: float, ratio: float, J: float) -> Config:
    """The converged schedule's config of one design, at the atlas's tolerance (a ConfigError
    where the design's VCC quantities do not exist)."""
    return load_config(
        BASE,
        [
            f"params.r={r!r}",
            f"params.m1={ratio * M!r}",
            f"params.M={M!r}",
            f"params.J={J!r}",
            f"tolerance.theta={GOAL_TOL!r}",
            f"tolerance.joints={GOAL_TOL!r}",
        ],
    )


def _part_path(work: Path, n: int, r: float, ratio: float, J: float) -> Path:
    return work / "parts" / f"n{n}-r{r:.6f}-m{ratio:.6f}-J{J:.6f}.json"


def run_design(work: Path, n: int, r: float, ratio: float, J: float) -> dict[str, Any]:
    """One design's batch (or its part file, if an earlier call finished it)."""
    part = _part_path(work, n, r, ratio, J)
    if part.exists():
        try:
            return json.loads(part.read_text())
        except ValueError:
            pass  # a part that does not parse is redone
    out: dict[str, Any] = {"r": r, "m1/M": ratio, "J": J, "n": n}
    try:
        cfg = design_config(r, ratio, J)
    except ConfigError as exc:
        out.update(area=math.nan, runs=0, refused=str(exc))
        write_json(part, out)
        return out
    _, q0 = arm_angle_grid(n, cfg.q0()[2])
    res = simulate_batch_reduced(cfg, q0=q0)
    status = res.status_names()
    out.update(
        runs=len(q0),
        area=float(np.mean(status == "converged")),
        plant=res.info["plant"],
        wall_time_s=res.info["wall_time_s"],
        simulated_seconds=res.info["simulated_seconds"],
        status=list(map(str, status)),
        reason=list(map(str, res.reason_names())),
        theta_error=res.theta_error.tolist(),
        converged_time=res.converged_time.tolist(),
        t_final=res.t_final.tolist(),
        cycles=res.cycles.tolist(),
    )
    write_json(part, out)
    return out


def run_atlas(
    axes: dict[str, np.ndarray], n: int, work: Path, workers: int
) -> tuple[list[dict[str, Any]], float]:
    """Every design of the grid, on ``workers`` threads: (designs, wall time [s])."""
    designs = [(r, m, J) for J in axes["J"] for m in axes["m1/M"] for r in axes["r"]]
    t0 = time.perf_counter()
    first = design_config(PAPER["r"], PAPER["m1/M"], PAPER["J"])
    # one run alone first: the compiled kernel is loaded once, before the threads need it
    simulate_batch_reduced(first, q0=np.array([first.q0()]))
    done: list[dict[str, Any]] = []
    bar = _bar(len(designs) * n * n)
    with ThreadPoolExecutor(max_workers=workers) as pool:
        futures = [
            pool.submit(run_design, work, n, float(r), float(m), float(J)) for r, m, J in designs
        ]
        for fut in futures:
            d = fut.result()
            done.append(d)
            if bar is not None:
                bar.update(n * n)
    if bar is not None:
        bar.close()
    return done, time.perf_counter() - t0


def _bar(total: int) -> Any:
    from ..progress import on_terminal

    if not on_terminal():
        return None
    from tqdm import tqdm

    return tqdm(total=total, unit="run", desc="design atlas", dynamic_ncols=True)


def mujoco_check(
    designs: list[dict[str, Any]], axes: dict[str, np.ndarray], n: int, k_designs: int, k: int,
    workers: int,
) -> dict[str, Any]:  # fmt: skip
    """The sample of grid points run on MuJoCo (see the module docstring)."""
    found = [d for d in designs if d["runs"]]
    if not found or k_designs <= 0 or k <= 0:
        return {"designs": []}
    paper = min(
        found,
        key=lambda d: sum(abs(math.log(d[a] / PAPER[a])) for a in ("r", "m1/M", "J")),
    )
    ranked = sorted(found, key=lambda d: d["area"])
    nonzero = [d for d in ranked if d["area"] > 0]
    picks = [ranked[-1], paper, *(nonzero[:1] or ranked[:1])]
    seen: list[dict[str, Any]] = []
    for d in picks:
        if d not in seen:
            seen.append(d)
    out = []
    t0 = time.perf_counter()
    for d in seen[:k_designs]:
        cfg = design_config(d["r"], d["m1/M"], d["J"])
        _, q0 = arm_angle_grid(n, cfg.q0()[2])
        reduced_ok = np.array(d["status"]) == "converged"
        yes, no = np.flatnonzero(reduced_ok), np.flatnonzero(~reduced_ok)
        n_yes = min(len(yes), (k + 1) // 2) if len(no) else min(len(yes), k)
        n_no = min(len(no), k - n_yes)
        take = [*yes[np.linspace(0, len(yes) - 1, n_yes).round().astype(int)]] if n_yes else []
        take += [*no[np.linspace(0, len(no) - 1, n_no).round().astype(int)]] if n_no else []
        idx = np.array(sorted(set(int(i) for i in take)), int)
        res = simulate_batch_mujoco(cfg, q0=q0[idx], nthread=workers)
        mj_ok = res.status_names() == "converged"
        out.append(
            {
                "r": d["r"],
                "m1/M": d["m1/M"],
                "J": d["J"],
                "area_reduced": d["area"],
                "points": idx.tolist(),
                "reduced_converged": reduced_ok[idx].tolist(),
                "mujoco_converged": mj_ok.tolist(),
                "mujoco_status": list(map(str, res.status_names())),
                "mujoco_reason": list(map(str, res.reason_names())),
                "mujoco_theta_error": res.theta_error.tolist(),
                "agree": int(np.sum(mj_ok == reduced_ok[idx])),
                "wall_time_s": res.info.get("wall_time_s", math.nan),
            }
        )
        print(
            f"MuJoCo check r={d['r']:.3f} m1/M={d['m1/M']:.3f} J={d['J']:.3f}: agree on "
            f"{out[-1]['agree']} of {len(idx)}",
            flush=True,
        )
    return {
        "designs": out,
        "agree": sum(c["agree"] for c in out),
        "points": sum(len(c["points"]) for c in out),
        "wall_time_s": time.perf_counter() - t0,
    }


def area_cube(designs: list[dict[str, Any]], axes: dict[str, np.ndarray]) -> np.ndarray:
    """Areas as an array [J, m1/M, r] (NaN: no design)."""
    A = np.full((len(axes["J"]), len(axes["m1/M"]), len(axes["r"])), np.nan)
    for d in designs:
        k = int(np.argmin(np.abs(axes["J"] - d["J"])))
        j = int(np.argmin(np.abs(axes["m1/M"] - d["m1/M"])))
        i = int(np.argmin(np.abs(axes["r"] - d["r"])))
        A[k, j, i] = d["area"]
    return A


def plot(path: Path, axes: dict[str, np.ndarray], A: np.ndarray, title: str) -> None:
    nJ = len(axes["J"])
    cols = min(3, nJ)
    rows = -(-nJ // cols)
    fig, axs = plt.subplots(
        rows, cols, figsize=(3.6 * cols + 1.0, 3.1 * rows + 0.6), squeeze=False,
        layout="constrained", sharex=True, sharey=True,
    )  # fmt: skip
    vmax = float(np.nanmax(A)) if np.isfinite(A).any() else 1.0
    kp = int(np.argmin(np.abs(np.log(axes["J"] / PAPER["J"]))))
    im = None
    for k in range(rows * cols):
        ax = axs[k // cols][k % cols]
        if k >= nJ:
            ax.axis("off")
            continue
        im = ax.pcolormesh(
            axes["r"], axes["m1/M"], 100 * A[k], shading="nearest", cmap="viridis",
            vmin=0, vmax=100 * vmax,
        )  # fmt: skip
        if k == kp:
            ax.plot(PAPER["r"], PAPER["m1/M"], "r*", ms=11, label="paper's design")
            ax.legend(loc="upper right", fontsize=7)
        ax.set_title(f"J = {axes['J'][k]:.2f} kg m$^2$", fontsize=9)
        if k % cols == 0:
            ax.set_ylabel("m1 / M")
        if k // cols == rows - 1:
            ax.set_xlabel("r [m]")
    fig.colorbar(im, ax=axs, label="region of attraction [% of the joint square]")
    fig.suptitle(title, fontsize=9)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    p = parser("design_atlas", __doc__)
    p.add_argument("--n-r", type=int, default=8, help="values of r on its axis")
    p.add_argument("--n-m", type=int, default=8, help="values of m1/M on its axis")
    p.add_argument("--n-J", type=int, default=6, help="values of J on its axis")
    p.add_argument("--n", type=int, default=17, help="starts per joint axis (n x n per design)")
    p.add_argument("--workers", type=int, default=os.cpu_count() or 1, help="threads")
    p.add_argument("--mujoco-designs", type=int, default=3, help="designs checked on MuJoCo")
    p.add_argument("--mujoco-points", type=int, default=8, help="starts per checked design")
    args = p.parse_args(argv)
    for name in ("n_r", "n_m", "n_J", "n", "workers"):
        if getattr(args, name) < 1:
            raise ConfigError(f"--{name.replace('_', '-')} {getattr(args, name)}: allowed >= 1")
    out = docs_path(args.out, DEFAULT_OUT, "--out")
    work = work_path(args.work, "design_atlas", args.out)
    if args.quick:
        args.n_r, args.n_m, args.n_J, args.n = 2, 2, 1, 4
        args.mujoco_designs, args.mujoco_points = 1, 2
    t0 = time.perf_counter()
    load0 = list(os.getloadavg())
    axes = design_axes(args.n_r, args.n_m, args.n_J)
    designs, wall = run_atlas(axes, args.n, work, args.workers)
    runs = sum(d["runs"] for d in designs)
    load1 = list(os.getloadavg())
    A = area_cube(designs, axes)
    check = mujoco_check(designs, axes, args.n, args.mujoco_designs, args.mujoco_points, 2)
    found = [d for d in designs if d["runs"]]
    best = max(found, key=lambda d: d["area"]) if found else None
    summary: dict[str, Any] = {
        "base": BASE,
        "goal_tol": GOAL_TOL,
        "axes": {k: v.tolist() for k, v in axes.items()},
        "M": M,
        "joint_grid": args.n,
        "designs": len(designs),
        "designs_refused": sum(1 for d in designs if not d["runs"]),
        "runs": runs,
        "reduced_wall_time_s": wall,
        "runs_per_minute": 60 * runs / wall if wall > 0 else math.nan,
        "workers": args.workers,
        "load_average_start": load0,
        "load_average_end_reduced": load1,
        "plants": sorted({d.get("plant", "") for d in found}),
        "area": A.tolist(),
        "best": None if best is None else {k: best[k] for k in ("r", "m1/M", "J", "area")},
        "paper_design_area": _paper_area(found),
        "mujoco_check": check,
    }
    rows: dict[str, list[Any]] = {k: [] for k in ("r", "m1_over_M", "J", "psi1_0", "psi2_0")}
    for key in ("status", "reason", "theta_error", "converged_time", "t_final", "cycles"):
        rows[key] = []
    for d in found:
        cfg = design_config(d["r"], d["m1/M"], d["J"])
        _, q0 = arm_angle_grid(d["n"], cfg.q0()[2])
        rows["r"] += [d["r"]] * d["runs"]
        rows["m1_over_M"] += [d["m1/M"]] * d["runs"]
        rows["J"] += [d["J"]] * d["runs"]
        rows["psi1_0"] += q0[:, 0].tolist()
        rows["psi2_0"] += q0[:, 1].tolist()
        for key in ("status", "reason", "theta_error", "converged_time", "t_final", "cycles"):
            rows[key] += d[key]
    title = (
        f"converged schedule, reduced model: area within {GOAL_TOL:g} rad of the target; "
        f"{len(designs)} designs x {args.n}x{args.n} starts = {runs:,} runs in "
        f"{wall / 60:.1f} min"
    )
    print(title, flush=True)
    save_study(out, work, "design_atlas", rows, summary, lambda p_: plot(p_, axes, A, title), t0)
    return 0


def _paper_area(found: list[dict[str, Any]]) -> dict[str, Any] | None:
    """The grid's design nearest the paper's, and its area."""
    if not found:
        return None
    d = min(found, key=lambda d: sum(abs(math.log(d[a] / PAPER[a])) for a in PAPER))
    return {k: d[k] for k in ("r", "m1/M", "J", "area")}
