"""The maps of the global study: batches of any start to six body-angle targets per robot,
schedule and model, their per-run CSVs, summaries and figures."""

from __future__ import annotations

import csv
import math
import re
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from ...config import load_config
from ...core.control import Gains, VCCController
from ...core.reorient import plan_path
from ...errors import ConfigError
from ...scenario import build, make_system
from ...simulation import simulate_batch_mujoco, simulate_batch_reduced, simulate_reduced
from ..common import (
    cell_centres,
    with_progress,
    write_csv,
)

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


def ended(statuses: dict[str, int]) -> str:
    return ", ".join(f"{k} {v}" for k, v in statuses.items())
