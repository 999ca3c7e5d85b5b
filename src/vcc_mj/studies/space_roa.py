"""Space robot: region of attraction over the initial arm angles (psi1, psi2), paper's targets.

For every point of an n x n grid of initial (psi1, psi2) in [-pi, pi)^2 (cell centres; theta(0)
and the target are the paper's), the final |theta - theta_r| and whether stage 1 ran into a
singular curve of Fig. 5 (the P2 guard of vcc_mj.sim.supervisor stopped it), for

* the paper's schedule (configs/space_robot.yaml: Ts = 0.5 s, T = 4 s), reduced model and MuJoCo;
* the converged schedule (configs/space_robot_converged.yaml), reduced model on the whole grid
  and MuJoCo on the points the paper's schedule turns to within 1e-2 rad in MuJoCo, checked
  against the converged schedule's criteria (theta and joints within 1e-4, relative momentum
  drift <= 1e-5, no joint faster than mujoco.u_max).

Writes space_roa.png and space_roa.json into ``--out`` (default in a checkout: docs/studies/;
the numbers of docs/studies.md) and the per-run space_roa.csv into ``--work`` (default in a
checkout: results/space_roa/; ``--replot`` redraws the PNG from it). Per
panel the CSV has ``<panel>_status`` (how the run ended, ``BatchResult.status_names``: e.g.
``singular_P2``; empty where the panel did not run the point) and ``<panel>_ok`` (1: the run
reached its end, 0: it was stopped early; NaN: not run).

Usage::

    vcc-mj study space_roa [--n 60] [--models reduced,mujoco] [--out docs/studies]
"""

from __future__ import annotations

import csv
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from ..config import load_config
from ..core.control import Gains, VCCController
from ..scenario import make_system
from ..sim.status import Reason
from ..simulation import simulate_batch_mujoco, simulate_batch_reduced
from .common import (
    DEFAULT_OUT,
    arm_angle_grid,
    docs_path,
    parser,
    pct,
    save_study,
    with_progress,
    work_path,
)

PAPER_TOL = 1e-2  # the paper's schedule "turns" a point when it ends within this [rad]
GOAL_TOL = 1e-4  # the converged schedule's target precision [rad]
DRIFT_TOL = 1e-5


def singular_curves(cfg, n: int = 721):
    """det(R1)/H on a fine grid: its zero level is the D = 0 curves of Fig. 5."""
    ctl = VCCController(make_system(cfg), Gains.from_dict(cfg.gains))
    x = np.linspace(-np.pi, np.pi, n)
    X1, X2 = np.meshgrid(x, x, indexing="ij")
    q = np.stack([X1, X2, np.zeros_like(X1)], -1)
    with np.errstate(all="ignore"):
        m = ctl.p2_margin(q)
    return x, m


def criteria_met(res, u_max: float) -> np.ndarray:
    e = res.error
    ok = res.ok & (np.abs(e[:, 2]) <= GOAL_TOL) & np.all(np.abs(e[:, :2]) <= GOAL_TOL, 1)
    if "relative_momentum_drift" in res.extra:
        ok &= res.extra["relative_momentum_drift"] <= DRIFT_TOL
        ok &= res.extra["peak_joint_speed"] <= u_max
    return ok


def main(argv: list[str] | None = None) -> int:
    p = parser("space_roa", __doc__)
    p.add_argument("--n", type=int, default=60, help="grid points per axis")
    p.add_argument("--models", default="reduced,mujoco", help="comma-separated: reduced,mujoco")
    p.add_argument("--replot", action="store_true", help="only redraw the PNG from the CSV")
    args = p.parse_args(argv)
    out = docs_path(args.out, DEFAULT_OUT, "--out")
    work = work_path(args.work, "space_roa", args.out)
    if args.replot:
        x, maps = maps_from_csv(work / "space_roa.csv")
        plot(out / "space_roa.png", x, maps, load_config("space_robot"))
        return 0
    n = 12 if args.quick else args.n
    models = [m.strip() for m in args.models.split(",") if m.strip()]
    paper = load_config("space_robot")
    conv = load_config("space_robot_converged")
    x, q0 = arm_angle_grid(n, paper.q0()[2])
    cols: dict[str, np.ndarray] = {"psi1_0": q0[:, 0], "psi2_0": q0[:, 1]}
    summary: dict = {"grid": n, "points": n * n, "theta0": paper.q0()[2]}
    maps: dict[str, np.ndarray] = {}

    def record(tag: str, res, mask=None) -> None:
        full = np.full(n * n, np.nan)
        sel = np.arange(n * n) if mask is None else np.flatnonzero(mask)

        def put(v):
            out = full.copy()
            out[sel] = v
            return out

        singular = res.reason == Reason.SINGULAR_P2
        status = np.full(n * n, "", dtype=object)  # empty: this panel did not run the point
        status[sel] = res.status_names()
        cols[f"{tag}_theta_error"] = put(res.theta_error)
        cols[f"{tag}_status"] = status
        cols[f"{tag}_ok"] = put(res.ok)
        cols[f"{tag}_D_crossed"] = put(singular | (res.min_margin < 0))
        cols[f"{tag}_peak_u2"] = put(res.peak_u[:, 1])
        cols[f"{tag}_saturation_count"] = put(res.saturation_count)
        for k, v in res.extra.items():
            cols[f"{tag}_{k}"] = put(v)
        maps[tag] = put(np.where(res.ok, res.theta_error, np.nan))
        maps[tag + "_sing"] = put(singular)
        summary[tag] = {
            "runs": len(sel),
            "wall_time_s": res.info["wall_time_s"],
            "runs_per_wall_second": res.info["runs_per_wall_second"],
            "simulated_seconds_per_wall_second": res.info["simulated_seconds_per_wall_second"],
            "pct_singular": pct(singular),
            "pct_ok": pct(res.ok),
            "pct_within_1e-2": pct(res.ok & (res.theta_error <= 1e-2)),
            "pct_within_1e-3": pct(res.ok & (res.theta_error <= 1e-3)),
            "pct_within_1e-4": pct(res.ok & (res.theta_error <= 1e-4)),
        }
        print(tag, summary[tag], flush=True)

    t0 = time.perf_counter()
    if "reduced" in models:
        record("reduced_paper", with_progress(simulate_batch_reduced, paper, "paper", q0=q0))
        res = with_progress(simulate_batch_reduced, conv, "converged", q0=q0)
        record("reduced_converged", res)
        summary["reduced_converged"]["pct_criteria"] = pct(criteria_met(res, np.inf))
    if "mujoco" in models:
        mj = with_progress(simulate_batch_mujoco, paper, "paper [mujoco]", q0=q0)
        record("mujoco_paper", mj)
        turned = mj.ok & (mj.theta_error <= PAPER_TOL)
        summary["mujoco_paper_turned"] = int(turned.sum())
        if turned.any():
            res = with_progress(simulate_batch_mujoco, conv, "converged [mujoco]", q0=q0[turned])
            record("mujoco_converged", res, turned)
            met = criteria_met(res, conv.mujoco["u_max"])
            summary["mujoco_converged"]["pct_criteria_of_turned"] = pct(met)
            summary["mujoco_converged"]["criteria_met"] = int(met.sum())
            summary["mujoco_converged"]["worst_theta_error_met"] = float(
                np.max(res.theta_error[met]) if met.any() else np.nan
            )
            summary["mujoco_converged"]["max_drift"] = float(
                np.nanmax(res.extra["relative_momentum_drift"])
            )
            summary["mujoco_converged"]["max_joint_speed"] = float(
                np.max(res.extra["peak_joint_speed"])
            )
            summary["mujoco_converged"]["max_converged_time_s"] = float(np.max(res.t_final))
            crit = np.full(n * n, np.nan)
            crit[turned] = met
            cols["mujoco_converged_criteria_met"] = crit
    save_study(out, work, "space_roa", cols, summary, lambda path: plot(path, x, maps, paper), t0)
    return 0


#: numeric status codes of CSVs written before the status columns held names
_LEGACY_OK, _LEGACY_SINGULAR = ("0", "0.0"), ("1", "1.0")


def maps_from_csv(path: Path) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """The grid and the panels' arrays back from space_roa.csv (for --replot): the status
    columns are names (``singular_P2``, ...; empty: not run), the others numbers. A CSV of the
    old layout (numeric status codes, 0 ok, 1 singular, no ``<panel>_ok``) is read too."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    names, body = rows[0], np.array(rows[1:], dtype=object)
    col: dict[str, np.ndarray] = {}
    for i, k in enumerate(names):
        if k.endswith("_status"):
            col[k] = np.array([str(v) for v in body[:, i]], dtype=object)
        else:
            col[k] = np.array([float(v) if v != "" else np.nan for v in body[:, i]])
    x = np.unique(col["psi1_0"])
    maps = {}
    for tag in ("reduced_paper", "mujoco_paper", "reduced_converged", "mujoco_converged"):
        if f"{tag}_status" not in col:
            continue
        st, err = col[f"{tag}_status"], col[f"{tag}_theta_error"]
        ok = col[f"{tag}_ok"] == 1.0 if f"{tag}_ok" in col else np.isin(st, _LEGACY_OK)
        maps[tag] = np.where(ok, err, np.nan)
        maps[tag + "_sing"] = (st == str(Reason.SINGULAR_P2)) | np.isin(st, _LEGACY_SINGULAR)
    return x, maps


def plot(path: Path, x: np.ndarray, maps: dict[str, np.ndarray], paper) -> None:
    xs, margin = singular_curves(paper)
    panels = [
        ("reduced_paper", "reduced model, paper schedule (Ts = 0.5 s, T = 4 s)"),
        ("mujoco_paper", "MuJoCo, paper schedule"),
        ("reduced_converged", "reduced model, converged schedule (T = 20 s)"),
        (
            "mujoco_converged",
            "MuJoCo, converged schedule, on the points the\n"
            "paper's schedule turns to 1e-2 rad in MuJoCo",
        ),
    ]
    # room between the rows for the two-line title of the last panel
    fig, axes = plt.subplots(2, 2, figsize=(10.5, 9.5), squeeze=False, gridspec_kw={"hspace": 0.38})
    n = len(x)
    h = (x[1] - x[0]) / 2
    extent = [x[0] - h, x[-1] + h, x[0] - h, x[-1] + h]
    im = None
    for ax, (tag, title) in zip(axes.ravel(), panels, strict=True):
        ax.set_title(title, fontsize=9)
        ax.set_xlabel("psi1(0) [rad]")
        ax.set_ylabel("psi2(0) [rad]")
        ax.contour(xs, xs, margin.T, levels=[0.0], colors="r", linewidths=1.2)
        ax.plot(*paper.q0()[:2], "w*", ms=11, mec="k")
        ax.plot(*paper.qr()[:2], "wo", ms=7, mec="k")
        if tag not in maps:
            ax.text(0, 0, "not run", ha="center")
            continue
        err = np.log10(np.clip(maps[tag], 1e-12, None)).reshape(n, n)
        im = ax.imshow(
            err.T, origin="lower", extent=extent, cmap="viridis_r", vmin=-7, vmax=0, aspect="auto"
        )
        # == 1: points a panel did not run are NaN, which must not read as "stopped at D = 0"
        stopped = np.asarray(maps[tag + "_sing"], float).reshape(n, n) == 1.0
        sing = np.where(stopped, 1.0, np.nan)
        ax.imshow(
            sing.T,
            origin="lower",
            extent=extent,
            cmap="Greys",
            vmin=0,
            vmax=1.5,
            aspect="auto",
            alpha=0.9,
        )
        ax.set_xlim(extent[:2])
        ax.set_ylim(extent[2:])
    if im is not None:
        cb = fig.colorbar(im, ax=axes.ravel().tolist(), shrink=0.8)
        cb.set_label(
            "log10 final |theta - theta_r| [rad];  grey: stopped at a D = 0 curve "
            "(P2 guard);  white: not run / failed otherwise"
        )
    fig.suptitle(
        "Space robot, region of attraction over the initial arm angles (paper's "
        "theta(0) and target)\nred: singular curve det(R1)/H = 0 (D = 0, Fig. 5); "
        "star: paper's start; circle: target",
        fontsize=10,
    )
    fig.savefig(path, dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    raise SystemExit(main())
