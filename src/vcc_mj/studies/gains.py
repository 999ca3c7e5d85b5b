"""Gains: final error and peak |u| over (lambda1, lambda2), and the P1 boundary lambda2 = lambda1.

For both robots (the paper's start, target and lambda3; reduced model, vectorised over the
gains), an n x n grid of (lambda1, lambda2) with the paper's fixed schedule but a stage 1 long
enough for H to become small (Ts = 2 s for the space robot, 4 s for the hopping robot, then 4 s
of stage 2): P1 says that for lambda2 < lambda1 the stage-1 input grows like
exp((lambda1 - lambda2) t) as H -> 0 (eqs. 28, 46), for lambda2 > lambda1 it stays bounded. The
config refuses lambda2 <= lambda1; the study sets the gains per run and maps both sides.

Writes gains.png and gains.json into ``--out`` (default in a checkout: docs/studies/, the gains
section of docs/studies.md quotes them) and the per-run gains.csv into ``--work`` (default in a
checkout: results/gains/).

Usage::

    vcc-mj study gains [--n 32] [--out docs/studies]
"""

from __future__ import annotations

import time

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from ..config import load_config
from ..sim.status import Reason
from ..simulation import simulate_batch_reduced
from .common import (
    DEFAULT_OUT,
    THETA_TOL,
    docs_path,
    parser,
    pct,
    save_study,
    with_progress,
    work_path,
)

#: a run whose input exceeds this is stopped as diverged [rad/s or m/s]
U_CAP = 1e3
#: robot -> (stage-1 length Ts [s], lambda range [1/s])
ROBOTS = {"space_robot": (2.0, (0.5, 8.0)), "hopping_robot": (4.0, (0.25, 4.0))}


def main(argv: list[str] | None = None) -> int:
    p = parser("gains", __doc__)
    p.add_argument("--n", type=int, default=32, help="grid points per axis")
    args = p.parse_args(argv)
    out = docs_path(args.out, DEFAULT_OUT, "--out")
    work = work_path(args.work, "gains", args.out)
    n = 6 if args.quick else args.n
    t0 = time.perf_counter()
    summary: dict = {"grid": n, "theta_tol": THETA_TOL}
    rows: dict[str, list] = {
        k: []
        for k in (
            "robot",
            "lambda1",
            "lambda2",
            "theta_error",
            "peak_u1",
            "peak_u2",
            "status",
            "N_excursion",
            "H_switch",
            "F_switch",
        )
    }
    maps = {}
    for robot, (Ts, rng) in ROBOTS.items():
        cfg = load_config(robot, [f"schedule.Ts={Ts}", f"simulation.T={Ts + 4.0}"])
        lam = np.linspace(*rng, n)
        L1, L2 = np.meshgrid(lam, lam, indexing="ij")
        # below the diagonal |u| grows without bound: a run is stopped once |u| > U_CAP
        res = with_progress(
            simulate_batch_reduced,
            cfg,
            f"{robot} gains",
            gains={"lambda1": L1.ravel(), "lambda2": L2.ravel()},
            u_cap=U_CAP,
        )
        peak = np.max(res.peak_u, axis=1)
        above = L2.ravel() > L1.ravel()
        conv = res.ok & (res.theta_error <= THETA_TOL)
        diverged = res.reason == Reason.DIVERGED
        summary[robot] = {
            "Ts": Ts,
            "T": Ts + 4.0,
            "lambda_range": rng,
            "wall_time_s": res.info["wall_time_s"],
            "u_cap": U_CAP,
            "pct_diverged_above_diagonal": pct(diverged[above]),
            "pct_diverged_below_diagonal": pct(diverged[~above]),
            "pct_converged": pct(conv),
            "pct_converged_above_diagonal": pct(conv[above]),
            "pct_converged_below_diagonal": pct(conv[~above]),
            "median_peak_u_above": float(np.median(np.minimum(peak[above], U_CAP))),
            "median_peak_u_below": float(np.median(np.minimum(peak[~above], U_CAP))),
            "paper_gains": load_config(robot).gains,
        }
        print(robot, summary[robot], flush=True)
        maps[robot] = (L1, L2, res.theta_error.reshape(n, n), peak.reshape(n, n))
        m = n * n
        rows["robot"] += [robot] * m
        rows["lambda1"] += list(L1.ravel())
        rows["lambda2"] += list(L2.ravel())
        rows["theta_error"] += list(res.theta_error)
        rows["peak_u1"] += list(res.peak_u[:, 0])
        rows["peak_u2"] += list(res.peak_u[:, 1])
        rows["status"] += list(res.status_names())
        rows["N_excursion"] += list(res.N_excursion)
        rows["H_switch"] += list(res.H_switch)
        rows["F_switch"] += list(res.F_switch)
    save_study(out, work, "gains", rows, summary, lambda path: plot(path, maps), t0)
    return 0


def plot(path, maps) -> None:
    fig, axes = plt.subplots(2, 2, figsize=(10, 8.5), squeeze=False)
    for j, (robot, (L1, L2, err, peak)) in enumerate(maps.items()):
        ax = axes[0, j]
        im0 = ax.pcolormesh(
            L1,
            L2,
            np.log10(np.clip(err, 1e-12, None)),
            cmap="viridis_r",
            vmin=-8,
            vmax=0,
            shading="nearest",
        )
        ax.set_title(f"{robot}: final |theta - theta_r|", fontsize=9)
        fig.colorbar(im0, ax=ax, label="log10 [rad]")
        ax = axes[1, j]
        # a diverged run is stopped just past U_CAP: show it at the cap
        im1 = ax.pcolormesh(
            L1,
            L2,
            np.log10(np.minimum(peak, U_CAP)),
            cmap="magma",
            vmax=np.log10(U_CAP),
            shading="nearest",
        )
        ax.set_title(f"{robot}: peak |u| over the run (capped at {U_CAP:g})", fontsize=9)
        fig.colorbar(im1, ax=ax, label="log10 peak |u| [rad/s or m/s]")
        for ax in axes[:, j]:
            lo, hi = L1.min(), L1.max()
            ax.plot([lo, hi], [lo, hi], "w--", lw=1.5, label="lambda2 = lambda1 (P1)")
            cfg = load_config(robot)
            ax.plot(cfg.gains["lambda1"], cfg.gains["lambda2"], "w*", ms=11, mec="k")
            ax.set_xlabel("lambda1 [1/s]")
            ax.set_ylabel("lambda2 [1/s]")
    axes[0, 0].legend(loc="lower right", fontsize=8)
    fig.suptitle(
        "Gains (paper start/target/lambda3, long stage 1): below the diagonal the stage-1"
        " input grows like exp((lambda1 - lambda2) t); star: paper's gains",
        fontsize=9,
    )
    fig.savefig(path, dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    raise SystemExit(main())
