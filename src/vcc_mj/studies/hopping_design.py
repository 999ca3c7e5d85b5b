"""Hopping robot design map: which (r, m1) and (r, J) let VCC turn the robot from the paper's start.

Over an n x n grid of each pair (the other parameters at the paper's values; start and target
the paper's, read as (theta, psi, l) like configs/hopping_robot.yaml):

* ``h1 > h2``: the paper's design condition (47) at l = l_r = 0, with h1, h2 of eq. (43) as they
  follow from eq. (34) (``HoppingRobot.h1_h2``; the printed h2 differs only in its l-term);
* ``D vanishes``: D(l, psi) = -m1 l (h1(l) + h2(l) cos psi) has a zero for some psi and some l in
  [0, l(0)] besides l = 0, i.e. h2(l) >= h1(l) somewhere on the way (h1 > 0, h2 >= 0 for r >= 0);
* ``converges``: the closed loop ends with |theta - theta_r| <= 1e-3 rad, (a) with the paper's
  schedule (Ts = 0.2 s, T = 8 s) and (b) with the event schedule of
  configs/hopping_robot_converged.yaml (kind: event: stage 1 until |H| and |F - F0| <= 1e-6,
  T = 20 s), on the reduced model (vcc_mj.simulation.simulate_batch_reduced, vectorised over
  the parameters), and on MuJoCo over a coarse grid (``--mujoco-n``) with the converged
  schedule itself (kind cycles; vcc_mj.simulation.simulate_batch_mujoco, per-run body masses
  and positions in one mujoco.batch).

Writes hopping_design.png and hopping_design.json into ``--out`` (default in a checkout:
docs/studies/, the hopping design section of docs/studies.md quotes them) and the per-run
hopping_design.csv into ``--work`` (default in a checkout: results/hopping_design/).

Usage::

    vcc-mj study hopping_design [--n 40] [--out docs/studies]
"""

from __future__ import annotations

import time

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from ..config import load_config
from ..core.systems import HoppingRobot
from ..sim.status import Reason
from ..simulation import simulate_batch_mujoco, simulate_batch_reduced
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

#: (name of the second parameter, its range); r always spans RANGE_R
PAIRS = (("m1", (0.05, 4.0)), ("J", (0.05, 4.0)))
RANGE_R = (0.0, 4.0)


def design_conditions(params: dict[str, np.ndarray], l0: float) -> dict[str, np.ndarray]:
    """h1 > h2 at l = 0; D = 0 for some psi and l in (0, l0]; closed form of eq. (40) exists."""
    p = {k: np.asarray(v, float) for k, v in params.items()}
    M, J, r, m1, m2, d = (p[k] for k in ("M", "J", "r", "m1", "m2", "d"))
    m0 = m1 + m2 + M
    # eq. (34) at l = 0: alpha > |beta| is needed by the closed-form first integral (eq. 40)
    c1 = (m1 * m2 + 4 * m1 * M + m2 * M) * d**2
    c2 = r * M * (m1 * 2 * d + m2 * d)
    alpha, beta = m0 * J + c1 + M * (m1 + m2) * r**2, 2 * c2
    closed = alpha > np.abs(beta)
    safe = {k: np.where(closed, v, np.median(v)) for k, v in p.items()}
    sysm = HoppingRobot(safe, [0.0, 0.0, 0.0])
    h1_0, h2_0 = sysm.h1_h2(0.0)
    ls = np.linspace(0.0, l0, 64)[:, None]
    h1, h2 = sysm.h1_h2(ls)
    return {
        "closed_form": closed,
        "h1_gt_h2": np.asarray(h1_0 > h2_0) & closed,
        "D_vanishes": np.any(h2 >= h1, axis=0) & closed,
        "h2_over_h1": np.where(closed, h2_0 / h1_0, np.nan),
    }


def run_pair(name: str, rng: tuple[float, float], n: int, paper, event) -> dict:
    r = np.linspace(*RANGE_R, n)
    y = np.linspace(*rng, n)
    R, Y = np.meshgrid(r, y, indexing="ij")
    params = {**{k: np.full(n * n, v) for k, v in paper.params.items()}}
    params["r"], params[name] = R.ravel(), Y.ravel()
    cond = design_conditions(params, paper.q0()[0])
    ok = cond["closed_form"]
    # runs only where the first integral exists; the others are marked and left out
    sub = {k: v[ok] for k, v in params.items()}
    out = {"r": R.ravel(), name: Y.ravel(), **cond}
    for tag, cfg in (("paper", paper), ("event", event)):
        res = with_progress(
            simulate_batch_reduced, cfg, f"{tag} design", params=sub, stop_when_converged=None
        )
        conv = np.zeros(n * n, bool)
        conv[ok] = res.ok & (res.theta_error <= THETA_TOL)
        err = np.full(n * n, np.nan)
        err[ok] = res.theta_error
        sing = np.zeros(n * n, bool)
        sing[ok] = res.reason == Reason.SINGULAR_P2
        out[f"{tag}_theta_error"] = err
        out[f"{tag}_converged"] = conv
        out[f"{tag}_singular"] = sing
        out[f"{tag}_wall_s"] = res.info["wall_time_s"]
        print(
            f"{name} {tag}: {res.info['wall_time_s']:.0f} s for {len(res.status)} runs", flush=True
        )
    return out


def mujoco_check(name: str, rng: tuple[float, float], n: int, paper, cycles) -> dict:
    """The converged schedule (configs/hopping_robot_converged.yaml, kind cycles) on MuJoCo over a
    coarse grid (per-run body masses and positions in one mujoco.batch), next to the reduced model
    with the same schedule on the same points."""
    r = np.linspace(*RANGE_R, n)
    y = np.linspace(*rng, n)
    R, Y = np.meshgrid(r, y, indexing="ij")
    params = {"r": R.ravel(), name: Y.ravel()}
    full = {**{k: np.full(n * n, v) for k, v in paper.params.items()}, **params}
    ok = design_conditions(full, paper.q0()[0])["closed_form"]
    sub = {k: v[ok] for k, v in params.items()}
    mj = with_progress(simulate_batch_mujoco, cycles, "cycles [mujoco]", params=sub)
    red = with_progress(simulate_batch_reduced, cycles, "cycles [reduced]", params=sub)
    conv_mj = mj.ok & (mj.theta_error <= THETA_TOL)
    conv_red = red.ok & (red.theta_error <= THETA_TOL)
    print(
        f"{name} mujoco check: {mj.info['wall_time_s']:.0f} s for {len(mj.status)} runs", flush=True
    )
    return {
        "r": R.ravel()[ok],
        name: Y.ravel()[ok],
        "converged_mujoco": conv_mj,
        "converged_reduced": conv_red,
        "theta_error_mujoco": mj.theta_error,
        "theta_error_reduced": red.theta_error,
        "cycles_mujoco": mj.cycles,
        "cycles_reduced": red.cycles,
        "summary": {
            "grid": n,
            "runs": int(ok.sum()),
            "pct_converged_mujoco": pct(conv_mj),
            "pct_converged_reduced": pct(conv_red),
            "pct_agree": pct(conv_mj == conv_red),
            "max_relative_momentum_drift": float(np.nanmax(mj.extra["relative_momentum_drift"])),
            "wall_time_s": mj.info["wall_time_s"],
        },
    }


def summarise(name: str, d: dict) -> dict:
    cf = d["closed_form"]
    h = d["h1_gt_h2"]
    s = {
        "grid_points": len(cf),
        "pct_closed_form": pct(cf),
        "pct_h1_gt_h2": pct(h),
        "pct_D_vanishes": pct(d["D_vanishes"]),
    }
    for tag in ("paper", "event"):
        c = d[f"{tag}_converged"]
        s[f"pct_{tag}_converges"] = pct(c)
        s[f"pct_{tag}_singular"] = pct(d[f"{tag}_singular"])
        # does h1 > h2 predict convergence? fractions of the closed-form points
        s[f"{tag}_h1gth2_and_converges"] = pct(h & c)
        s[f"{tag}_h1gth2_not_converges"] = pct(h & ~c)
        s[f"{tag}_h1leh2_converges"] = pct(cf & ~h & c)
        s[f"{tag}_pct_converging_with_h1leh2"] = (
            100.0 * float(np.sum(cf & ~h & c)) / max(1, int(np.sum(c)))
        )
        s[f"{tag}_pct_h1gth2_that_converge"] = 100.0 * float(np.sum(h & c)) / max(1, int(h.sum()))
        s[f"{tag}_wall_s"] = d[f"{tag}_wall_s"]
    return s


def main(argv: list[str] | None = None) -> int:
    p = parser("hopping_design", __doc__)
    p.add_argument("--n", type=int, default=40, help="grid points per axis")
    p.add_argument(
        "--mujoco-n",
        type=int,
        default=8,
        help="coarse grid per axis for the MuJoCo check (0: none)",
    )
    args = p.parse_args(argv)
    out = docs_path(args.out, DEFAULT_OUT, "--out")
    work = work_path(args.work, "hopping_design", args.out)
    n = 8 if args.quick else args.n
    n_mj = min(args.mujoco_n, 3) if args.quick else args.mujoco_n
    paper = load_config("hopping_robot")
    event = load_config("hopping_robot_converged", ["schedule.kind=event"])
    t0 = time.perf_counter()
    results, summary = {}, {"grid": n, "theta_tol": THETA_TOL, "range_r": RANGE_R}
    for name, rng in PAIRS:
        d = run_pair(name, rng, n, paper, event)
        results[name] = (d, rng)
        summary[f"r_x_{name}"] = summarise(name, d)
        summary[f"r_x_{name}"]["range"] = rng
        if n_mj:
            chk = mujoco_check(name, rng, n_mj, paper, load_config("hopping_robot_converged"))
            d["mujoco_check"] = chk
            summary[f"r_x_{name}"]["mujoco_check"] = chk["summary"]
        print(name, summary[f"r_x_{name}"], flush=True)
    summary["paper_point"] = {k: paper.params[k] for k in ("r", "m1", "J")}
    # one CSV, one row per grid point and pair
    rows = {
        "pair": [],
        "r": [],
        "other": [],
        "closed_form": [],
        "h1_gt_h2": [],
        "D_vanishes": [],
        "h2_over_h1": [],
    }
    for tag in ("paper", "event"):
        rows.update({f"{tag}_theta_error": [], f"{tag}_converged": [], f"{tag}_singular": []})
    for name, (d, _) in results.items():
        m = len(d["r"])
        rows["pair"] += [f"r_x_{name}"] * m
        rows["r"] += list(d["r"])
        rows["other"] += list(d[name])
        for k in list(rows)[3:]:
            rows[k] += list(d[k])
    draw = lambda path: plot(path, results, n, paper)  # noqa: E731
    save_study(out, work, "hopping_design", rows, summary, draw, t0)
    return 0


def plot(path, results, n, paper) -> None:
    fig, axes = plt.subplots(2, 2, figsize=(10, 8.5), squeeze=False)
    for j, (name, (d, _rng)) in enumerate(results.items()):
        R = d["r"].reshape(n, n)
        Y = d[name].reshape(n, n)
        for i, tag in enumerate(("paper", "event")):
            ax = axes[i, j]
            err = np.log10(np.clip(d[f"{tag}_theta_error"], 1e-12, None)).reshape(n, n)
            im = ax.pcolormesh(R, Y, err, cmap="viridis_r", vmin=-8, vmax=0, shading="nearest")
            sing = np.where(d[f"{tag}_singular"].reshape(n, n), 1.0, np.nan)
            ax.pcolormesh(R, Y, sing, cmap="Greys", vmin=0, vmax=1.5, shading="nearest")
            ratio = d["h2_over_h1"].reshape(n, n)
            ax.contour(R, Y, ratio, levels=[1.0], colors="r", linewidths=1.5)
            ax.contour(
                R,
                Y,
                d["D_vanishes"].reshape(n, n).astype(float),
                levels=[0.5],
                colors="orange",
                linewidths=1.2,
                linestyles="--",
            )
            ax.contour(
                R,
                Y,
                d[f"{tag}_converged"].reshape(n, n).astype(float),
                levels=[0.5],
                colors="w",
                linewidths=1.0,
            )
            nocf = np.where(~d["closed_form"].reshape(n, n), 1.0, np.nan)
            ax.pcolormesh(R, Y, nocf, cmap="Reds", vmin=0, vmax=1.2, shading="nearest", alpha=0.5)
            ax.plot(paper.params["r"], paper.params[name], "w*", ms=11, mec="k")
            chk = d.get("mujoco_check")
            if tag == "event" and chk is not None:
                c = chk["converged_mujoco"]
                ax.plot(
                    chk["r"][c],
                    chk[name][c],
                    "o",
                    mfc="none",
                    mec="w",
                    ms=7,
                    label="MuJoCo, cycles: converged",
                )
                ax.plot(
                    chk["r"][~c],
                    chk[name][~c],
                    "x",
                    color="m",
                    ms=7,
                    label="MuJoCo, cycles: not converged",
                )
                ax.legend(fontsize=7, loc="upper right")
            sched = "paper schedule (Ts = 0.2 s)" if tag == "paper" else "event schedule (reduced)"
            ax.set_title(f"r x {name}, {sched}", fontsize=9)
            ax.set_xlabel("r [m]")
            ax.set_ylabel(f"{name} [{'kg' if name == 'm1' else 'kg m^2'}]")
    cb = fig.colorbar(im, ax=axes.ravel().tolist(), shrink=0.8)
    cb.set_label("log10 final |theta - theta_r| [rad] (grey: stopped at D = 0)")
    fig.suptitle(
        "Hopping robot design map. red: h1 = h2 at l = 0 (h1 > h2 left of it); orange "
        "dashed: D = 0 reachable on l in [0, l0];\nwhite: converged (1e-3 rad) boundary;"
        " star: paper's robot",
        fontsize=9,
    )
    fig.savefig(path, dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    raise SystemExit(main())
