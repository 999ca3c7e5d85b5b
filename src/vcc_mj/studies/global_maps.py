"""Global reorientation maps (docs/global.md): any start to six body-angle targets.

For each robot, a grid of starts -- the space robot's (psi1, psi2) cell centres of [-pi, pi)^2,
the hopping robot's (l0, psi0) on [0.2, 1.2] m x [-2.5, 2.5] rad, theta(0) the config's -- and
each target theta_r = theta(0) + delta, delta in {-pi, -pi/2, -pi/4, pi/4, pi/2, pi} (the joint
targets the config's), one batch per delta with ``stop_when_converged = (1e-4, 1e-4)``: whether
the run converged (every joint and theta within 1e-4, wrapped), when, its peak joint speed and
its joint travel. Schedules: ``global`` (configs/<robot>_global.yaml), ``paper``
(configs/<robot>.yaml) and ``converged`` (configs/<robot>_converged.yaml). An n x n grid is the
60 x 60 grid or an evenly spaced subgrid of it (n divides 60).

One CSV per (robot, schedule, model, n, delta) in the work folder ``--work`` (default in a
checkout: results/global/, not versioned; an interrupted study keeps the finished ones and skips
them when run again); ``--doc`` reads them all, draws the figures into ``--out`` (default in a
checkout: docs/global/), writes there the page's summary (summary.json: every number the page
shows) and renders the page ``--page`` (default in a checkout: docs/global.md) from it;
``--page-only`` renders the page from that summary alone, running nothing.

``--mismatch`` runs both global configs on plants whose parameters are each off by +-5 % (random
signs, seeded draws) on the reduced model and in MuJoCo (mismatch.csv in the work folder);
``--whole-turns`` the ``target.whole_turns`` examples (whole_turns.json there); ``--hop``
the hop's trade-off curve, its MuJoCo run (there) and its figure and a frame of its video
(in ``--out``).

Usage::

    vcc-mj study global --robot space --schedule global --model reduced --n 60
    vcc-mj study global --robot space --schedule global --model mujoco --n 10
    vcc-mj study global --mismatch --draws 5
    vcc-mj study global --whole-turns
    vcc-mj study global --doc
    vcc-mj study global --page-only
"""

from __future__ import annotations

import csv
import itertools
import json
import math
import os
import re
import time
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from .. import robots
from ..config import load_config
from ..core.control import Gains, VCCController
from ..core.reorient import plan_path
from ..errors import ConfigError
from ..progress import iter_bar
from ..robots import Spread
from ..scenario import build, make_system
from ..simulation import simulate_batch_mujoco, simulate_batch_reduced, simulate_reduced
from .common import (
    add_page_only,
    add_work,
    argument_parser,
    cell_centres,
    docs_path,
    page_from_summary,
    with_progress,
    work_path,
    write_csv,
)

#: the default --out (figures, the page's summary) and --page, inside a checkout
OUT = "docs/global"
DOC = "docs/global.md"
#: the page's summary, in --out: every number the page shows, from which it is rendered
SUMMARY = "summary.json"
DELTAS = {"-pi": -math.pi, "-pi/2": -math.pi / 2, "-pi/4": -math.pi / 4}
DELTAS |= {"pi/4": math.pi / 4, "pi/2": math.pi / 2, "pi": math.pi}
FULL = 60
#: failing runs of a global-schedule study listed on the page with their reasons (the others
#: are counted; every run is in the CSVs)
FAILURES_LISTED = 40
TOL = 1e-4  # [rad, m] every joint and theta
T_MAX = 30.0  # [s]
SPEED_MAX = 5.0  # [rad/s, m/s]
DRIFT_MAX = 1e-5
CONFIGS = {
    ("space", "global"): "space_robot_global",
    ("space", "paper"): "space_robot",
    ("space", "converged"): "space_robot_converged",
    ("hopping", "global"): "hopping_robot_global",
    ("hopping", "paper"): "hopping_robot",
    ("hopping", "converged"): "hopping_robot_converged",
}


def axes(robot: str, n: int) -> tuple[np.ndarray, np.ndarray]:
    """The two start axes of an n x n subgrid of the 60 x 60 grid."""
    if FULL % n:
        raise ConfigError(f"--n {n}: must divide {FULL}")
    if robot == "space":
        a = b = cell_centres(-np.pi, np.pi, FULL)
    else:
        a, b = np.linspace(0.2, 1.2, FULL), np.linspace(-2.5, 2.5, FULL)
    step = FULL // n
    idx = np.arange(n) * step + step // 2
    return a[idx], b[idx]


def starts(robot: str, n: int, theta0: float) -> np.ndarray:
    a, b = axes(robot, n)
    A, B = np.meshgrid(a, b, indexing="ij")
    return np.stack([A.ravel(), B.ravel(), np.full(A.size, theta0)], -1)


def csv_path(out: Path, robot: str, schedule: str, model: str, n: int, key: str) -> Path:
    d = key.replace("/", "_").replace("-", "m")
    return out / f"{robot}_{schedule}_{model}_n{n}_{d}.csv"


def target_config(robot: str, schedule: str, delta: float):
    base = load_config(CONFIGS[robot, schedule])
    theta0 = float(base.q0()[-1])
    return load_config(CONFIGS[robot, schedule], [f"target.theta={theta0 + delta!r}"]), theta0


def run_batch(out: Path, robot: str, schedule: str, model: str, n: int, nthread: int) -> None:
    out.mkdir(parents=True, exist_ok=True)
    for key, delta in DELTAS.items():
        path = csv_path(out, robot, schedule, model, n, key)
        if path.exists():
            print(f"{path.name}: done before, skipped")
            continue
        cfg, theta0 = target_config(robot, schedule, delta)
        q0 = starts(robot, n, theta0)
        t0 = time.perf_counter()
        if model == "reduced":
            res = with_progress(
                simulate_batch_reduced,
                cfg,
                f"delta {key} [reduced]",
                q0=q0,
                dt=4e-3,
                max_dq=0.02,
                stop_when_converged=(TOL, TOL),
            )
            speed = np.max(res.peak_u, axis=1)
            drift = np.full(len(q0), np.nan)
        else:
            res = with_progress(
                simulate_batch_mujoco,
                cfg,
                f"delta {key} [mujoco]",
                q0=q0,
                nthread=nthread,
                stop_when_converged=(TOL, TOL),
            )
            speed = res.extra["peak_joint_speed"]
            drift = res.extra["relative_momentum_drift"]
        wall = time.perf_counter() - t0
        err = np.abs(res.error)
        cols = {
            "q1_0": q0[:, 0],
            "q2_0": q0[:, 1],
            "status": res.status_names(),
            "reason": res.reason_names(),
            "theta_error": res.theta_error,
            "joint_error": np.max(err[:, :2], axis=1),
            "converged_time": res.converged_time,
            "t_final": res.t_final,
            "peak_speed": speed,
            "path1": res.joint_path[:, 0],
            "path2": res.joint_path[:, 1],
            "relative_momentum_drift": drift,
            "cycles": res.cycles,
            "wall_s_per_run": np.full(len(q0), wall / len(q0)),
        }
        write_csv(path, cols)
        print(f"{path.name}: {res.counts()} in {wall:.0f} s")


# ---- the document ------------------------------------------------------------------------------
def cells(path: Path) -> dict[str, list[str]]:
    """A CSV's columns, each cell as written."""
    with path.open() as f:
        rows = list(csv.DictReader(f))
    return {k: [r[k] for r in rows] for k in rows[0]}


def typed(columns: dict[str, list[str]]) -> dict[str, np.ndarray]:
    """The columns of :func:`cells` as arrays: numbers where every cell is one, else strings."""
    out = {}
    for k, v in columns.items():
        try:
            out[k] = np.array(v, float)
        except ValueError:
            out[k] = np.array(v)
    return out


def read(path: Path) -> dict[str, np.ndarray]:
    return typed(cells(path))


def meets(d: dict[str, np.ndarray], model: str) -> np.ndarray:
    ok = (d["status"] == "converged") & (d["theta_error"] <= TOL) & (d["joint_error"] <= TOL)
    ok &= np.nan_to_num(d["converged_time"], nan=np.inf) <= T_MAX
    ok &= d["peak_speed"] <= SPEED_MAX
    if model == "mujoco":
        ok &= d["relative_momentum_drift"] <= DRIFT_MAX
    return ok


def why(d: dict[str, np.ndarray], i: int, model: str) -> str:
    parts = []
    if d["status"][i] != "converged":
        parts.append(f"{d['status'][i]} ({d['reason'][i]})")
    if d["theta_error"][i] > TOL:
        parts.append(f"|theta - theta_r| = {d['theta_error'][i]:.2g}")
    if d["joint_error"][i] > TOL:
        parts.append(f"joint error {d['joint_error'][i]:.2g}")
    if d["peak_speed"][i] > SPEED_MAX:
        parts.append(f"peak joint speed {d['peak_speed'][i]:.4g}")
    if model == "mujoco" and d["relative_momentum_drift"][i] > DRIFT_MAX:
        parts.append(f"momentum drift {d['relative_momentum_drift'][i]:.2g}")
    return "; ".join(parts) or "?"


def summarise(out: Path, robot: str, schedule: str, model: str, n: int) -> dict | None:
    per: dict[str, dict] = {}
    listed = 0
    for key in DELTAS:
        p = csv_path(out, robot, schedule, model, n, key)
        if not p.exists():
            return None
        d = read(p)
        ok = meets(d, model)
        path = d["path1"] + d["path2"]
        per[key] = {
            "runs": len(ok),
            "met": int(ok.sum()),
            "pct": 100.0 * float(ok.mean()),
            "t_median": float(np.median(d["converged_time"][ok])) if ok.any() else math.nan,
            "t_max": float(np.max(d["converged_time"][ok])) if ok.any() else math.nan,
            "speed_max": float(np.max(d["peak_speed"][ok])) if ok.any() else math.nan,
            "path_median": float(np.median(path[ok])) if ok.any() else math.nan,
            "path_max": float(np.max(path[ok])) if ok.any() else math.nan,
            "drift_max": float(np.nanmax(d["relative_momentum_drift"]))
            if model == "mujoco"
            else math.nan,
            "wall_s_per_run": float(d["wall_s_per_run"][0]),
            "statuses": {s: int(np.sum(d["status"] == s)) for s in sorted(set(d["status"]))},
            # the page lists the first FAILURES_LISTED of a global-schedule study with their
            # reasons (the paper's schedule fails thousands of 60 x 60 starts: counted only)
            "failed": int(np.sum(~ok)),
            "failures": [
                {"q0": [float(d["q1_0"][i]), float(d["q2_0"][i])], "why": why(d, i, model)}
                for i in np.flatnonzero(~ok)[: FAILURES_LISTED - listed]
            ]
            if schedule == "global"
            else [],
        }
        listed += len(per[key]["failures"])
    runs = sum(v["runs"] for v in per.values())
    met = sum(v["met"] for v in per.values())
    return {"runs": runs, "met": met, "pct": 100.0 * met / runs, "per_target": per}


def draw_maps(out: Path, robot: str, model: str, n: int, png: Path) -> None:
    """Time to converge of the global schedule per start, one panel per target (grey: not met)."""
    a, b = axes(robot, n)
    fig, axs = plt.subplots(2, 3, figsize=(12, 7.5), sharex=True, sharey=True)
    for ax, key in zip(axs.ravel(), DELTAS, strict=True):
        d = read(csv_path(out, robot, "global", model, n, key))
        ok = meets(d, model)
        t = np.where(ok, d["converged_time"], np.nan).reshape(n, n)
        im = ax.pcolormesh(b, a, t, vmin=0, vmax=10, cmap="viridis", shading="nearest")
        bad = (~ok).reshape(n, n)
        if bad.any():
            B2, A2 = np.meshgrid(b, a)
            ax.plot(B2[bad], A2[bad], "rx", ms=5)
        ax.set_title(f"delta = {key}: {100 * ok.mean():.2f} % met", fontsize=10)
    for ax in axs[1]:
        ax.set_xlabel("psi2(0) [rad]" if robot == "space" else "psi(0) [rad]")
    for ax in axs[:, 0]:
        ax.set_ylabel("psi1(0) [rad]" if robot == "space" else "l(0) [m]")
    fig.colorbar(im, ax=axs, label="time to converge to 1e-4 [s] (red x: not met)")
    title = f"{robot} robot, global schedule, {model}, {n} x {n} starts"
    fig.suptitle(f"{title}, theta_r = theta_0 + delta")
    fig.savefig(png, dpi=90)
    plt.close(fig)


def draw_paths(png: Path) -> dict:
    """Example paths in the joint plane over the P2 singular curves, and theta over time."""
    cfg = load_config("space_robot_global")
    ctl = VCCController(make_system(cfg), Gains.from_dict(cfg.gains))
    examples = [
        ("paper start, theta_r = 0", []),
        ("psi = (2.5, -2.5), theta_r = pi", ["initial.psi1=2.5", "initial.psi2=-2.5"]),
        ("psi = (0, 0), theta_r = -pi/2", ["initial.psi1=0.0", "initial.psi2=0.0"]),
        ("psi = (-2.8, 1.0), theta_r = pi/4", ["initial.psi1=-2.8", "initial.psi2=1.0"]),
    ]
    targets = ["0.0", "pi", "-pi/2", "pi/4"]
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(13, 6))
    info = {}
    lo, hi = np.array([-np.pi, -np.pi]), np.array([np.pi, np.pi])
    for (label, sets), th in zip(examples, targets, strict=True):
        c = load_config("space_robot_global", [*sets, f"target.theta={th}"])
        res = simulate_reduced(c)
        q = res.q
        (line,) = ax.plot(q[:, 1], q[:, 0], lw=1.5, label=label)
        ax.plot(q[0, 1], q[0, 0], "o", color=line.get_color())
        ax.plot(q[-1, 1], q[-1, 0], "*", ms=12, color=line.get_color())
        bx.plot(res.t, q[:, 2], color=line.get_color(), label=label)
        lo, hi = np.minimum(lo, q[:, :2].min(0)), np.maximum(hi, q[:, :2].max(0))
        _, sched = build(c)
        plan = plan_path(make_system(c), q[0], sizes=sched.sizes, max_turns=sched.max_turns)
        info[label] = {
            "status": str(res.status),
            "theta_error": float(abs(res.info.get("theta_error", np.nan)))
            if "theta_error" in res.info
            else float(abs(np.angle(np.exp(1j * (q[-1, 2] - res.q_target[2]))))),
            "family": plan.family,
            "legs": len(plan.moves),
        }
    x1 = np.linspace(lo[0] - 0.5, hi[0] + 0.5, 300)
    x2 = np.linspace(lo[1] - 0.5, hi[1] + 0.5, 600)
    X1, X2 = np.meshgrid(x1, x2, indexing="ij")
    with np.errstate(all="ignore"):
        m = ctl.p2_margin(np.stack([X1, X2, np.zeros_like(X1)], -1))
    ax.contour(X2, X1, m, levels=[0.0], colors="0.6", linewidths=0.8)
    ax.set_xlabel("psi2 [rad]")
    ax.set_ylabel("psi1 [rad]")
    ax.set_title("joint paths (grey: D = 0 singular curves of stage 1, never run here)")
    ax.legend(fontsize=8)
    bx.set_xlabel("t [s]")
    bx.set_ylabel("theta [rad]")
    bx.set_title("body angle (targets modulo 2 pi)")
    fig.tight_layout()
    fig.savefig(png, dpi=90)
    plt.close(fig)
    return info


# ---- the global configs on mismatched plants ---------------------------------------------------
MISMATCH = 0.05  # every plant parameter off by +-5 % of the model's
MISMATCH_SEED = 12
MISMATCH_CSV = "mismatch.csv"  # in --out
MAX_CYCLES_MORE = 10  # the second variant of schedule.max_cycles (the configs': 6)
MISMATCH_LOG = "mismatch_plans.json"


def mismatch_factors(robot: str, draws: int) -> dict[str, np.ndarray]:
    """Plant-over-model ratios 1 +- MISMATCH of each parameter: sign patterns drawn (seeded, one
    stream per robot), each pattern once, in the order drawn (a smaller study is a prefix of a
    larger one)."""
    rng = np.random.default_rng([MISMATCH_SEED, ("space", "hopping").index(robot)])
    system = load_config(CONFIGS[(robot, "global")]).system
    return robots.get(system).randomise(rng, MISMATCH, draws, spread=Spread.SIGNS)


def plan_errors(cfg) -> list[float]:
    """|theta - theta_r| [rad] after each plan of a global-schedule run on the reduced model
    (the plant ``plant.params``): the same make_runs, supervisor, plant and loop as
    :func:`vcc_mj.simulation.simulate_reduced`, kept open to read the schedule's log."""
    from ..sim.loop import run
    from ..simulation import assemble_reduced

    a = assemble_reduced(cfg)
    run(a.plant, a.sup)
    return [abs(float(e["theta_error"])) for e in a.runs.schedules[0].log]


def mismatch_study(out: Path, draws: int, models: tuple[str, ...] = ("reduced", "mujoco")) -> None:
    """Both global configs, the config's target and theta_r = theta_0 + pi, max_cycles 6 and 10,
    on ``draws`` plants off by +-5 %: one batch per (robot, model, target, max_cycles)."""
    rows: dict[str, list] = {}
    for robot in ("space", "hopping"):
        name = CONFIGS[(robot, "global")]
        base = load_config(name)
        f = mismatch_factors(robot, draws)
        pp = {k: base.params[k] * f[k] for k in f}
        label = [";".join(f"{k}{100 * (f[k][i] - 1):+.0f}%" for k in f) for i in range(draws)]
        targets = {"config": [], "theta_0 + pi": [f"target.theta={base.q0()[2] + math.pi!r}"]}
        for model in models:
            for target, sets in targets.items():
                for cycles in (int(base.schedule["max_cycles"]), MAX_CYCLES_MORE):
                    cfg = load_config(name, [*sets, f"schedule.max_cycles={cycles}"])
                    t0 = time.perf_counter()
                    desc = f"{robot} {target} max_cycles {cycles} [{model}]"
                    if model == "reduced":
                        res = with_progress(
                            simulate_batch_reduced,
                            cfg,
                            desc,
                            dt=4e-3,
                            stop_when_converged=(TOL, TOL),
                            plant_params=pp,
                        )
                        drift = np.full(draws, np.nan)
                    else:
                        res = with_progress(
                            simulate_batch_mujoco,
                            cfg,
                            desc,
                            nthread=1,
                            stop_when_converged=(TOL, TOL),
                            plant_params=pp,
                        )
                        drift = res.extra["relative_momentum_drift"]
                    wall = time.perf_counter() - t0
                    cols = {
                        "robot": [robot] * draws,
                        "model": [model] * draws,
                        "target": [target] * draws,
                        "max_cycles": [cycles] * draws,
                        "draw": list(range(draws)),
                        "plant": label,
                        "status": list(res.status_names()),
                        "reason": list(res.reason_names()),
                        "theta_error": list(res.theta_error),
                        "joint_error": list(np.max(np.abs(res.error[:, :2]), axis=1)),
                        "cycles": list(res.cycles),
                        "converged_time": list(res.converged_time),
                        "relative_momentum_drift": list(drift),
                        "wall_s_per_run": [wall / draws] * draws,
                    }
                    for k, v in cols.items():
                        rows.setdefault(k, []).extend(v)
                    print(f"{robot} {model} {target} max_cycles {cycles}: {res.counts()}")
                    write_csv(out / MISMATCH_CSV, rows)  # after every batch: nothing lost
    mismatch_plans(out, draws)


def mismatch_plans(out: Path, draws: int) -> None:
    """Why a run needs its corrections: |theta - theta_r| after each plan (reduced model, half a
    turn, max_cycles 10) on each plant of :func:`mismatch_factors` (MISMATCH_LOG)."""
    logs = {}
    for robot in ("space", "hopping"):
        name = CONFIGS[(robot, "global")]
        base = load_config(name)
        f = mismatch_factors(robot, draws)
        sets = [
            f"target.theta={base.q0()[2] + math.pi!r}",
            f"schedule.max_cycles={MAX_CYCLES_MORE}",
        ]
        logs[robot] = [
            plan_errors(
                load_config(
                    name,
                    [*sets, *(f"plant.params.{k}={float(base.params[k] * f[k][i])!r}" for k in f)],
                )
            )
            for i in range(draws)
        ]
    (out / MISMATCH_LOG).write_text(json.dumps(logs, indent=1))


def mismatch_text(d: dict[str, np.ndarray] | None, plans: dict | None) -> str:
    """The mismatch section from the columns of MISMATCH_CSV and the plans of MISMATCH_LOG."""
    if d is None:
        return "(not run: `vcc-mj study global --mismatch`)"
    lines = [
        "| robot | model | target | max_cycles | runs | how they ended | theta error median / "
        "max [rad] | plans max | time to converge max [s] |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    keys = dict.fromkeys(zip(d["robot"], d["model"], d["target"], d["max_cycles"], strict=True))
    for robot, model, target, cycles in keys:
        m = (d["robot"] == robot) & (d["model"] == model) & (d["target"] == target)
        m &= d["max_cycles"] == cycles
        ended_as: dict[str, int] = {}
        for st, rs in zip(d["status"][m], d["reason"][m], strict=True):
            k = st if st == "converged" or not rs else f"{st} ({rs})"
            ended_as[k] = ended_as.get(k, 0) + 1
        e, ok = d["theta_error"][m], d["status"][m] == "converged"
        t_conv = d["converged_time"][m][ok]
        lines.append(
            f"| {robot} | {model} | {target} | {cycles:g} | {int(m.sum())} | {ended(ended_as)} | "
            f"{np.median(e):.2g} / {np.max(e):.2g} | {np.max(d['cycles'][m]):g} | "
            f"{fmt(np.max(t_conv) if len(t_conv) else math.nan)} |"
        )
    used_up = []
    for cycles in sorted(set(d["max_cycles"])):
        m = (d["max_cycles"] == cycles) & (d["status"] == "converged")
        full = m & (d["cycles"] >= cycles) & (d["theta_error"] > 2e-5)
        worst = f" (theta error up to {np.max(d['theta_error'][full]):.2g})" if full.any() else ""
        used_up.append(
            f"with max_cycles {cycles:g}, {int(full.sum())} of the {int(m.sum())} converged runs "
            f"used every plan and ended above theta_tol = 2e-5 but within the tolerance{worst}"
        )
    draws = int(np.max(d["draw"])) + 1
    plants = sorted(set(zip(d["robot"], d["draw"], d["plant"], strict=True)))
    listed = "\n".join(f"- {r} draw {int(i)}: {p}" for r, i, p in plants)
    why = ""
    if plans is not None:
        parts = []
        for robot, errors in plans.items():
            first = [e[0] for e in errors if e]
            ratios = [b / a for e in errors for a, b in itertools.pairwise(e) if a > 0]
            plans = [len(e) for e in errors]
            parts.append(
                f"{robot} robot: the first plan leaves {min(first):.2g} to {max(first):.2g} rad, "
                f"each correction divides the error by {1 / max(ratios):.3g} to "
                f"{1 / min(ratios):.3g} (median {1 / float(np.median(ratios)):.3g}), and "
                f"{min(plans)} to {max(plans)} plans bring it below theta_tol = 2e-5"
            )
        why = (
            "\n\nWhy it converges, and how fast: every plan is made on the model, so on a "
            "plant 5 % off the same joint path turns the body by a different amount (the "
            "connection B[2, :] differs) and the plan misses; the next plan starts from the "
            "measured theta and misses by a fraction of what it corrects, so the error falls "
            "geometrically, plan after plan, until it is below `schedule.theta_tol`."
            " Measured with `max_cycles` 10 and theta_r = theta_0 + pi on the reduced model "
            "(`mismatch_plans` in docs/global/summary.json): "
            + "; ".join(parts)
            + ". A run whose error "
            "has not fallen below the tolerance after `schedule.max_cycles` plans ends "
            "`not_converged` with the reason `cycles_exhausted` (and `no_time_left` if the next "
            "plan would not fit in `simulation.T`); here " + "; ".join(used_up) + "."
        )
    return (
        f"{draws} plants per robot, every parameter off by exactly +-{MISMATCH:.0%} of the "
        f"model's (sign patterns drawn, seed {MISMATCH_SEED}, no pattern twice), the "
        "controller keeping the model's (`plant.params`); the config's start, its target and "
        "theta_r = theta_0 + pi; "
        "`schedule.max_cycles` the configs' 6 and 10. Converged: every joint and theta within "
        "1e-4 (`tolerance`).\n\n" + "\n".join(lines) + why + "\n\nThe plants:\n\n" + listed
    )


# ---- target.whole_turns -------------------------------------------------------------------------
WHOLE_TURNS_JSON = "whole_turns.json"  # in --out
HOP_TURN = ["target.theta=pi/2+2*pi"]  # the paper's target and a whole turn more
SPACE_TURN = ["target.theta=2*pi"]
#: (config, overrides, models): without the key, theta only, everything literal
WHOLE_TURNS_CASES = [
    ("hopping_robot_global", HOP_TURN, ("reduced", "mujoco")),
    ("hopping_robot_global", [*HOP_TURN, "target.whole_turns=[theta]"], ("reduced", "mujoco")),
    ("hopping_robot_global", [*HOP_TURN, "target.whole_turns=true"], ("reduced", "mujoco")),
    ("space_robot_global", SPACE_TURN, ("reduced", "mujoco")),
    ("space_robot_global", [*SPACE_TURN, "target.whole_turns=[theta]"], ("reduced", "mujoco")),
    ("space_robot_global", [*SPACE_TURN, "target.whole_turns=true"], ("reduced",)),
    (
        "space_robot_global",
        [*SPACE_TURN, "target.whole_turns=true", "simulation.T=60"],
        ("reduced",),
    ),
    ("hopping_robot_converged", HOP_TURN, ("reduced",)),
    ("hopping_robot_converged", [*HOP_TURN, "target.whole_turns=[theta]"], ("reduced",)),
    (
        "hopping_robot_global",
        [
            *HOP_TURN,
            "target.whole_turns=[theta]",
            "controller.kind=holonomy_loops",
            "simulation.T=60",
        ],
        ("reduced",),
    ),
]


def whole_turns_study(out: Path) -> None:
    """Each case of WHOLE_TURNS_CASES on its models: status, the unwrapped final theta, the
    error as judged, the net windings and the joint travel (from the trajectory)."""
    from ..simulation import simulate_mujoco

    rows = []
    for name, sets, models in iter_bar(WHOLE_TURNS_CASES, "whole turns", unit="case"):
        cfg = load_config(name, sets)
        for model in models:
            res = simulate_reduced(cfg) if model == "reduced" else simulate_mujoco(cfg)
            m = res.metrics()
            rows.append(
                {
                    "config": name,
                    "sets": [x for x in sets if not x.startswith("target.theta=")],
                    "theta_r": sets[0].split("=", 1)[1],
                    "model": model,
                    "status": m["status"],
                    "reason": m["reason"] or "",
                    "theta_final": m["final_state"]["theta"],
                    "theta_error": m["theta_error"],
                    "whole_turns": m["whole_turns"],
                    "winding": m["net_winding_turns"],
                    "travel": float(np.sum(np.abs(np.diff(res.q[:, :2], axis=0)))),
                    "T": float(res.t[-1]),
                }
            )
            print(rows[-1])
            (out / WHOLE_TURNS_JSON).write_text(json.dumps(rows, indent=1))


def whole_turns_text(rows: list[dict] | None) -> str:
    if rows is None:
        return "(not run: `vcc-mj study global --whole-turns`)"
    lines = [
        "| config | theta_r | other keys | model | status | theta(T) [rad] | error as judged "
        "[rad] | net winding: theta, joints [turns] | joint travel [rad, m] |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        st = r["status"] + (f" ({r['reason']})" if r["reason"] else "")
        w = r["winding"]
        joints = ", ".join(f"{c} {v:+.3f}" for c, v in w.items() if c != "theta")
        lines.append(
            f"| {r['config']} | {r['theta_r']} | {' '.join(r['sets']) or '–'} | {r['model']} | "
            f"{st} | {r['theta_final']:.6f} | {r['theta_error']:.2g} | {w['theta']:+.4f}; "
            f"{joints} | {r['travel']:.3g} |"
        )
    return "\n".join(lines)


HOP_LIMITS = (3.0, 4.0, 5.0, 7.0, 10.0, 15.0, 20.0)  # [m/s, rad/s]


def hop_tradeoff(out: Path, figures: Path) -> None:
    """Shortest flight against the joint-speed bound (configs/hopping_robot_hop.yaml, reduced
    model, DOP853): the first time after which theta and the joints stay within 1e-3; and the
    config itself in MuJoCo with gravity. The numbers go to ``out``, the figure and the video's
    last frame to ``figures``."""
    rows: dict[str, list] = {"u_limit": [], "t_land": [], "status": []}
    for u in iter_bar(HOP_LIMITS, "hop: u_limit", unit="run"):
        cfg = load_config(
            "hopping_robot_hop",
            [f"schedule.u_limit={u}", "simulation.T=6.0", "flight=null", f"mujoco.u_max={2 * u}"],
        )
        res = simulate_reduced(cfg)
        e = np.abs(res.q - res.q_target)
        e[:, 1:] = np.abs(np.angle(np.exp(1j * (res.q[:, 1:] - res.q_target[1:]))))
        bad = np.flatnonzero(np.any(e > 1e-3, axis=1))
        t_land = float(res.t[bad[-1] + 1]) if len(bad) and bad[-1] + 1 < len(res.t) else math.nan
        rows["u_limit"].append(u)
        rows["t_land"].append(t_land if len(bad) else 0.0)
        rows["status"].append(str(res.status))
        print(f"u_limit {u:g}: lands within 1e-3 after {t_land:.3f} s")
    write_csv(out / "hop_tradeoff.csv", rows)
    from ..simulation import simulate_mujoco

    cfg = load_config("hopping_robot_hop")
    res = simulate_mujoco(cfg)
    info = res.info
    qd = max(np.max(np.abs(res.extra[f"qdot_{c}"])) for c in ("l", "psi"))
    e = res.q[-1] - res.q_target
    hop = {
        "status": str(res.status),
        "theta_error": float(abs(e[2])),
        "joint_error": float(max(abs(e[0]), abs(e[1]))),
        "relative_momentum_drift": float(info["relative_momentum_drift"]),
        "peak_joint_speed": float(qd),
        "com_distance": float(res.extra["com_x"][-1] - res.extra["com_x"][0]),
        **info["flight"],
    }
    (out / "hop_mujoco.json").write_text(json.dumps(hop, indent=1))
    print(hop)
    from ..video import RenderUnavailable, VideoSkipped, save_poster_frame

    try:  # the video's last frame: the whole path of the centre of mass, the ground line
        save_poster_frame(cfg, res, figures / "hop_video.png", t=float(res.t[-1]))
    except (RenderUnavailable, VideoSkipped) as exc:
        print(f"no frame of the video: {exc}")
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(12, 4.5))
    ax.plot(rows["u_limit"], rows["t_land"], "o-")
    ax.axhline(1.0, color="0.5", ls="--", lw=0.8)
    ax.set_xlabel("joint-speed bound u_limit [m/s, rad/s]")
    ax.set_ylabel("shortest flight [s]")
    ax.set_title("landing posture within 1e-3 (reduced model, lambda = 40/s)")
    y = res.extra["com_y"] - res.extra["com_y"][0]
    v0, g = hop["takeoff_speed"], hop["gravity"]
    bx.plot(res.t, y, "k-", lw=2, label="MuJoCo, centre of mass")
    bx.plot(res.t, v0 * res.t - 0.5 * g * res.t**2, "c--", lw=1, label="v0 t - g t^2 / 2")
    cx = bx.twinx()
    cx.semilogy(res.t, np.abs(res.q[:, 2] - res.q_target[2]) + 1e-12, "r-", lw=1)
    cx.set_ylabel("|theta - theta_r| [rad]", color="r")
    bx.set_xlabel("t [s]")
    bx.set_ylabel("height of the centre of mass over take-off [m]")
    bx.set_title(f"MuJoCo, gravity on: theta error at touchdown {hop['theta_error']:.2g} rad")
    bx.legend(loc="lower center", fontsize=8)
    fig.tight_layout()
    figures.mkdir(parents=True, exist_ok=True)
    fig.savefig(figures / "hop.png", dpi=90)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    p = argument_parser("global", __doc__)
    p.add_argument("--robot", choices=["space", "hopping"])
    p.add_argument("--schedule", choices=["global", "paper", "converged"], default="global")
    p.add_argument("--model", choices=["reduced", "mujoco"], default="reduced")
    p.add_argument("--n", type=int, default=FULL)
    p.add_argument("--nthread", type=int, default=1)
    p.add_argument("--hop", action="store_true", help="the hop: trade-off curve and MuJoCo run")
    p.add_argument("--doc", action="store_true", help="figures, summary and page from the CSVs")
    add_page_only(p)
    p.add_argument("--mismatch", action="store_true", help="the global configs on +-5 %% plants")
    p.add_argument("--draws", type=int, default=5, help="plants per robot of --mismatch")
    p.add_argument("--whole-turns", action="store_true", help="the target.whole_turns examples")
    p.add_argument(
        "--out",
        type=Path,
        default=None,
        help=f"folder of the figures and the page's summary (default in a checkout: {OUT})",
    )
    add_work(p, "global")
    p.add_argument(
        "--page",
        type=Path,
        default=None,
        help=f"the page --doc writes (default in a checkout: {DOC})",
    )
    args = p.parse_args(argv)
    runs = args.hop or args.mismatch or args.whole_turns
    if args.robot is None and not (args.doc or args.page_only or runs):
        p.error("--robot is required unless --doc, --page-only, --hop, --mismatch or --whole-turns")
    if args.n < 1 or FULL % args.n:
        p.error(f"--n {args.n}: must divide {FULL}")
    out = docs_path(args.out, OUT, "--out")
    if args.page_only:
        page = docs_path(args.page, DOC, "--page")
        page_from_summary(out / SUMMARY, lambda sm: render(sm, out, page))
        return 0
    work = work_path(args.work, "global", args.out)
    if args.doc:
        write_doc(work, out, docs_path(args.page, DOC, "--page"))
        return 0
    work.mkdir(parents=True, exist_ok=True)
    if args.mismatch:
        mismatch_study(work, args.draws)
        return 0
    if args.whole_turns:
        whole_turns_study(work)
        return 0
    if args.hop:
        hop_tradeoff(work, out)
        return 0
    run_batch(work, args.robot, args.schedule, args.model, args.n, args.nthread)
    return 0


NAME = r"(space|hopping)_(global|paper|converged)_(reduced|mujoco)_n(\d+)_"


def found(folder: Path) -> list[tuple[str, str, str, int]]:
    """(robot, schedule, model, n) of every complete study on disk."""
    out = set()
    for path in folder.glob("*_n*_*.csv"):
        m = re.match(NAME, path.name)
        if m:
            out.add((m[1], m[2], m[3], int(m[4])))
    order = {"global": 0, "converged": 1, "paper": 2}
    done = [k for k in out if summarise(folder, *k) is not None]
    return sorted(done, key=lambda k: (k[0] != "space", order[k[1]], k[2], -k[3]))


def fmt(v: float, spec: str = ".3g") -> str:
    return "–" if not np.isfinite(v) else format(v, spec)


def table(summaries: dict) -> list[str]:
    lines = [
        "| robot | schedule | model | starts | " + " | ".join(DELTAS) + " | all |",
        "|---|---|---|---|" + "---|" * (len(DELTAS) + 1),
    ]
    for (robot, schedule, model, n), sm in summaries.items():
        cells = [f"{v['pct']:.1f} %" for v in sm["per_target"].values()]
        lines.append(
            f"| {robot} | {schedule} | {model} | {n} x {n} | "
            + " | ".join(cells)
            + f" | **{sm['pct']:.2f} %** ({sm['met']}/{sm['runs']}) |"
        )
    return lines


def ended(statuses: dict[str, int]) -> str:
    return ", ".join(f"{k} {v}" for k, v in statuses.items())


def detail(summaries: dict) -> list[str]:
    lines = [
        "| robot | schedule | model | target | met | time to converge: median / max [s] "
        "| peak joint speed [rad/s, m/s] | joint travel: median / max | momentum drift max "
        "| how the runs ended | wall s per run |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for (robot, schedule, model, n), sm in summaries.items():
        for key, v in sm["per_target"].items():
            lines.append(
                f"| {robot} | {schedule} | {model} {n}x{n} | {key} | {v['met']}/{v['runs']} | "
                f"{fmt(v['t_median'])} / {fmt(v['t_max'])} | {fmt(v['speed_max'], '.5g')} | "
                f"{fmt(v['path_median'])} / {fmt(v['path_max'])} | {fmt(v['drift_max'], '.2g')} "
                f"| {ended(v['statuses'])} | {v['wall_s_per_run']:.2f} |"
            )
    return lines


def failures(summaries: dict, limit: int) -> list[str]:
    lines = []
    for (robot, schedule, model, n), sm in summaries.items():
        if schedule != "global":
            continue
        rows = [(key, f) for key, v in sm["per_target"].items() for f in v["failures"]]
        failed = sum(v["failed"] for v in sm["per_target"].values())
        head = f"- **{robot}, {model} {n} x {n}**: {failed} of {sm['runs']} not met"
        if not rows:
            lines.append(head + ".")
            continue
        lines.append(head + ":")
        for key, f in rows[:limit]:
            q = ", ".join(f"{x:.4g}" for x in f["q0"])
            lines.append(f"  - start ({q}), theta_r - theta_0 = {key}: {f['why']}")
        if failed > min(limit, len(rows)):
            lines.append(f"  - ... and {failed - min(limit, len(rows))} more (in the CSVs)")
    return lines


def map_name(robot: str, model: str, n: int) -> str:
    """The figure of :func:`draw_maps`, in --out."""
    return f"{robot}_{model}_n{n}.png"


def write_doc(work: Path, out: Path, page: Path) -> None:
    """From the work folder's results: the figures and the page's summary into ``out``, and
    the page rendered from that summary (:func:`render`)."""
    out.mkdir(parents=True, exist_ok=True)
    studies = []
    for robot, schedule, model, n in found(work):
        studies.append(
            {"robot": robot, "schedule": schedule, "model": model, "n": n}
            | summarise(work, robot, schedule, model, n)
        )
        if schedule == "global":
            draw_maps(work, robot, model, n, out / map_name(robot, model, n))

    def load(name: str) -> Any:
        path = work / name
        if not path.exists():
            return None
        return cells(path) if path.suffix == ".csv" else json.loads(path.read_text())

    summary = {
        "studies": studies,
        "paths": draw_paths(out / "paths.png"),
        "hop": load("hop_mujoco.json"),
        "hop_tradeoff": load("hop_tradeoff.csv"),
        "whole_turns": load(WHOLE_TURNS_JSON),
        "mismatch": load(MISMATCH_CSV),
        "mismatch_plans": load(MISMATCH_LOG),
    }
    page_from_summary(out / SUMMARY, lambda sm: render(sm, out, page), summary)


def render(summary: dict, out: Path, page: Path) -> None:
    """Write the page from its summary (:func:`write_doc`), its figures' links relative to it."""
    summaries = {(s["robot"], s["schedule"], s["model"], s["n"]): s for s in summary["studies"]}
    maps = [(r, m, n) for (r, schedule, m, n) in summaries if schedule == "global"]
    trade = summary["hop_tradeoff"]
    mismatch = summary["mismatch"]
    text = DOC_TEMPLATE.format(
        table="\n".join(table(summaries)),
        detail="\n".join(detail(summaries)),
        failures="\n".join(failures(summaries, FAILURES_LISTED)) or "- (no global study on disk)",
        maps="\n\n".join(
            f"![{r} robot, {m}, {n} x {n}](global/{map_name(r, m, n)})" for r, m, n in maps
        ),
        paths="\n".join(
            f"| {k} | {v['family']} | {v['legs']} | {v['status']} | {v['theta_error']:.2g} |"
            for k, v in summary["paths"].items()
        ),
        hop=hop_text(summary["hop"], None if trade is None else typed(trade)),
        whole_turns=whole_turns_text(summary["whole_turns"]),
        mismatch=mismatch_text(
            None if mismatch is None else typed(mismatch), summary["mismatch_plans"]
        ),
    )
    # the figures' links, written as global/<file>, relative to the page wherever both are
    figures = Path(os.path.relpath(out.resolve(), page.resolve().parent)).as_posix()
    text = text.replace("](global/", f"]({figures}/")
    page.parent.mkdir(parents=True, exist_ok=True)
    page.write_text(text)
    print(f"wrote {page}")


def hop_text(hop: dict | None, trade: dict | None) -> str:
    if hop is None or trade is None:
        return "(not run: `vcc-mj study global --hop`)"
    pairs = zip(trade["u_limit"], trade["t_land"], strict=True)
    u_one = float(np.interp(1.0, trade["t_land"][::-1], trade["u_limit"][::-1]))
    t_five = float(np.interp(5.0, trade["u_limit"], trade["t_land"]))
    rows = "\n".join(f"| {u:g} | {fmt(t, '.3f')} |" for u, t in pairs)
    return (
        f"`vcc-mj run hopping_robot_hop --model mujoco` (gravity {hop['gravity']:g} m/s², "
        f"take-off speed {hop['takeoff_speed']:.4g} m/s up and {hop['forward_speed']:g} m/s "
        f"forward, flight {hop['duration']:g} s, {hop['com_distance']:.4g} m far): "
        f"status **{hop['status']}**, |θ − θr| = {hop['theta_error']:.2g} rad and joints within "
        f"{hop['joint_error']:.2g} at touchdown (t = {hop['t_final']:g} s, centre of mass "
        f"{hop['com_height_final']:.2g} m from its take-off height, apex "
        f"{hop['com_height_max']:.4g} m), "
        f"relative momentum drift {hop['relative_momentum_drift']:.2g}, peak joint speed "
        f"{hop['peak_joint_speed']:.4g} (u_limit 9.8; MuJoCo's servos overshoot it by about "
        "0.2 %, the actuators' range is 15). A 1 s flight needs a bound of "
        f"{u_one:.3g} (linear between the points below); at the global configs' 5 the shortest "
        f"flight is {t_five:.3g} s.\n\n"
        "Shortest flight against the joint-speed bound (reduced model, the hop config's gains, "
        "first time after which θ and the joints stay within 1e-3 of the landing posture):\n\n"
        "| u_limit [m/s, rad/s] | shortest flight [s] |\n|---|---|\n"
        + rows
        + "\n\n![hop](global/hop.png)\n\n"
        "`vcc-mj run hopping_robot_hop --model mujoco --video` films the hop with a fixed camera "
        "framing the whole flight (the parabola of the take-off speeds over `flight.duration`, "
        "swept with every posture of the run, and the simulated centre of mass), the centre of "
        "mass path as dots (solid: travelled; faint: still to come) and a ground line at the "
        "take-off height of the centre of mass; its last frame:\n\n"
        "![the hop's video at touchdown](global/hop_video.png)"
    )


DOC_TEMPLATE = """# Turn from any posture to any posture

*Written by `vcc-mj study global --doc` from the per-run CSVs of its work folder
(`results/global/`, not versioned); every number below is computed there and kept in
`docs/global/summary.json`, from which `vcc-mj study global --page-only` rewrites this page.
Configs: `configs/space_robot_global.yaml`,
`configs/hopping_robot_global.yaml`, `configs/hopping_robot_hop.yaml`.*

## Why VCC's stage 1 is not enough

Stage 1 (H_dot = -lambda1 H, F_dot = -lambda2 (F - F0)) inverts R1 = [dH; dF] B, whose
determinant vanishes on the D = 0 curves of the paper's Fig. 5 (problem P2). From a start on the
wrong side of a curve the run stops there (the P2 guard), and the event and cycles schedules only
repeat stage 1 from the target: docs/studies.md measures how small a part of the (psi1, psi2)
plane the paper's and the converged schedules turn. But off the singular set the momentum
constraint is not integrable, so every posture is reachable from every start; what is missing is
a way that avoids the singular curves.

## The design: joint legs planned on the model

`vcc_mj.core.reorient` never runs stage 1. It moves **one joint at a time** with the VCC law's
stage 0, extended by a reference for N:

    H_dot = -lambda1 (H - H_ref),  N_dot = -lambda3 (N - N_ref)   (u_limit: N slowed first)

Its decoupling matrix R2 = [dH; dN] B is the identity for both robots, so **no singular curve
exists on the way** (a leg may cross D = 0 freely: D only matters to stage 1). A leg moves one
joint along a straight line while the other is held, so the body rotation along it is a path
integral of the connection, independent of how fast the leg runs (the joint-speed bound and
the servos only re-time it):

    rotation of a leg = integral of B[2, j](q) dq_j   (Gauss-Legendre on the reduced model)

A plan is at most four legs, X -> x1, Y -> y1, X -> X_T, Y -> Y_T, with (X, Y) = (H's joint, N's
joint) or swapped (*which joint moves first*: both orders are tried), X_T and Y_T the joint
targets at their **equivalent nearest the current angle** (a revolute joint at q_r + 2 pi k is
the same posture; the hopping robot's l is prismatic and stays >= 0), and one of x1, y1 solved
for so that the model's body angle ends at theta_r **modulo 2 pi** (theta_r + 2 pi k is the same
posture):

- **turns**: y1 = Y_T + 2 pi k, |k| <= `schedule.max_turns`, x1 solved for. A whole turn of
  psi2 at fixed psi1 turns the space robot's body by 0.8-1.3 rad (of either sign by its
  direction), and the turn's return to the same posture costs nothing: some k and x1 reach any
  body angle. The last leg is empty.
- **loops**: x1 = X + h with |h| in `schedule.loop_size` x (1/2, 1, 2, 4), y1 solved for: a
  rectangle in the joints whose holonomy is the body-angle error (the loops of the robust
  schedule, docs/robustness.md, but with joint legs instead of stage-1 legs, so no P2 margin
  has to be checked).

The roots are bracketed on a grid of 241 values and refined by regula falsi on 96-node legs
(the model's body angle then ends within 1e-9 rad of theta_r); the plan with the least joint
travel plus 0.5 per leg wins. `GlobalSchedule` runs a plan as stage-0 segments (each ended once
both joints are within `schedule.move_tol` of their references, the last within `N_tol`),
measures the body angle, and plans again -- a correction, usually a small loop -- while the
wrapped error exceeds `schedule.theta_tol` and the next plan fits in the time left. Then it holds
the joints at the target's equivalent. On a real plant (MuJoCo: servo lag, legs ended at
control instants) a plan may leave a small error; the correction, planned from the measured
state, removes it (the `cycles` column of the CSVs counts the plans of each run).

Example paths (reduced model; grey: the D = 0 curves that stage 1 could not cross, here never
an obstacle):

![paths](global/paths.png)

| example | first plan | legs | status | final theta error [rad] |
|---|---|---|---|---|
{paths}

## Whole turns on request: `target.whole_turns`

Targets are orientations: theta_r + 2 pi k is the same posture as theta_r, and so is a revolute
joint at q_r + 2 pi k, so by default the planner takes the cheapest equivalent (above). A run
that is asked for whole turns says so in its target:

    target: {{l: 0.0, psi: 0.0, theta: pi/2 + 2*pi, whole_turns: [theta]}}   # or true, false

`whole_turns: true` takes theta_r and every revolute joint target literally, a list only the
angles it names (`[theta]`: the body makes its extra turn, the joints may end at any
equivalent). `false` (or no key) is the default. A length (the hopping robot's l), an unknown
name or a system without angles (the chained form) is refused with a message naming
`target.whole_turns` (exit 2). What it changes:

- **The global planner** solves its plans for the unwrapped body angle (the residual is
  theta - theta_r itself, not wrapped), scans as many more whole turns as the rotation wanted
  needs (the turns that the best turn on the scan grid needs, on top of `schedule.max_turns`),
  and lets a joint that wraps come back by whole turns at the end (a leg Y -> Y_T + 2 pi j at
  X_T). A literal joint ends at its target itself: a `turns` plan then brings it back by its
  k turns at X = X_T, a loop whose holonomy is the difference of one turn at x1 and at X_T --
  much smaller than a turn itself, so such plans are long.
- **Every schedule kind and the baselines** judge the literal coordinates unwrapped: the status
  (`tolerance`), the start-at-target check, the cycles' and the global schedule's re-checks,
  the loops' plans (`ReducedSystem.errors` and `wraps`). The `fixed`, `event` and `cycles`
  kinds need nothing else: VCC's stage 1 steers F to F0 of the literal target, so they always
  aimed at the literal theta_r (that is why the converged schedule ends far from
  pi/2 + 2 pi below); the key makes their verdict literal too. The baselines' loops aim at the
  literal error as well.
- metrics.json lists `whole_turns`; its `final_error` of a literal coordinate is not wrapped,
  and `net_winding_turns` gives (q(T) - q(0)) / 2 pi of every angle.

Measured by `vcc-mj study global --whole-turns` (the config's start; theta_0 is
pi/6 for the hopping robot, -0.08 pi for the space robot):

{whole_turns}

With every joint literal too (`true`), the space robot's extra turn of the body must come from
loops that bring psi2 back by its turns, each worth only the difference of a turn's rotation at
two values of psi1: the plan is long, the run with the configs' 30 s ends mid-plan
(`run_ended`), the same with `simulation.T=60` converges. The converged (event-cycles)
schedule aims at the literal pi/2 + 2 pi with or without the key and misses it (stage 1 timed
out); the key only makes its error literal (a whole turn more). The holonomy-loop baseline aims
at the literal error too but removes only part of a whole turn in 60 s.

## Maps: fraction of the starts that converge

A start **meets** the criteria when its run ends `converged` with every joint and theta
(wrapped) within 1e-4, within 30 s (time to converge: the first time the run holds its final
stage within 1e-4), with every joint speed <= 5 rad/s (m/s) -- the controller's input on the
reduced model, MuJoCo's measured joint velocities on MuJoCo -- and, on MuJoCo, a relative
angular-momentum drift <= 1e-5. Starts: the space robot's (psi1, psi2) cell centres of
[-pi, pi)^2, the hopping robot's (l0, psi0) on [0.2, 1.2] m x [-2.5, 2.5] rad (an n x n grid is
an evenly spaced subgrid of the 60 x 60 one), theta(0) the config's; targets theta_r = theta(0) +
delta, the joint targets the paper's. The paper's and the converged schedules run the same
targets from the subgrid in their row with their own configs (their own T: 4 s and 20 s).

{table}

**Grid sizes.** The reduced model runs the whole 60 x 60 grid, MuJoCo the 20 x 20 subgrid;
the smaller subgrids of shorter runs are kept (the size is in each row; the MuJoCo subgrids of
different n hold different starts). The last column is wall time on the shared machine the
runs were made on (load average 12-17 on 2 cores), not CPU time. theta_r - theta_0 = -pi and pi
are the same posture (targets are orientations), so their rows agree. Peak joint speeds are the
measured maxima: MuJoCo's servos overshoot the bound u_limit = 4.9 by about 0.1 %; the paper's
schedule has no bound, and its failed runs are the P2 guard stopping stage 1 at a D = 0 curve
(status failed) or its fixed switch leaving an error (not_converged).

{detail}

### Every start that did not meet the criteria, with its reason

{failures}

### Time to converge over the starts

{maps}

## One flight: the hopping robot in a real hop

`configs/hopping_robot_hop.yaml` turns gravity on in MuJoCo (the `flight:` section: the scene's
gravity -g along y, the vertical of the plane of motion, set through `multibody.model.build_spec`
-- the same model path as every other run -- and the take-off: `MujocoPlant(takeoff_speed=g
duration / 2)` adds that speed to the base slides after the zero-momentum start, a uniform
translation that leaves the angular momentum about the centre of mass at zero). No ground model
is needed: the centre of mass flies a parabola and is back at its take-off height after
`flight.duration`, where the run ends. `flight.forward_speed` (here 1 m/s) adds a horizontal
take-off speed, so that the parabola is one in the plane and not only in time; like the
vertical one it is a uniform translation and changes nothing of the turn. Uniform gravity
exerts no torque about the centre of mass, so the controller is the zero-gravity global one
with a faster bound (9.8 m/s, rad/s) and faster legs (lambda = 40/s).

{hop}

## On mismatched plants

Measured by `vcc-mj study global --mismatch --draws 5` (reduced model: batch RK4 at
4 ms; MuJoCo: the configs' RK4 at 0.05 ms; both stop a run once it holds its target within
1e-4):

{mismatch}

## What is not here

- Whole turns of a joint at a chosen number of turns other than its literal target
  (`whole_turns` takes the target as written; q_r + 2 pi k is written as such).
- Robots whose H and N are not their first two coordinates (the MJCF robots of
  docs/any_robot.md may be): `GlobalSchedule` refuses them with a message.
- Mismatch beyond +-5 % and other plant faults (noise, servo lag, momentum) for the global
  configs: docs/robustness.md studies them for the robust configs only.
"""


if __name__ == "__main__":
    raise SystemExit(main())
