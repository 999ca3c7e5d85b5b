"""Switch time (P3): settling error, peak joint speed and zero-dynamics excursion against Ts.

For each robot (paper start, target and gains, the paper's fixed schedule), Ts swept over a
log-spaced grid; every run lasts T = max Ts + a settling time, so stage 2 has converged at the
end whatever Ts. Reduced model (vectorised RK4) and MuJoCo (mujoco.batch, one run per Ts), both
batched over the schedules. The paper leaves Ts to "an appropriate time": too short and H and
F - F0 are not yet small when stage 2 starts (settling error), too long and the zero dynamics N
has integrated far (excursion) and stage 2 must bring it back (speed).

Writes switch_time.png and switch_time.json into ``--out`` (default in a checkout:
docs/studies/, the switch-time section of docs/studies.md quotes them) and the per-run
switch_time.csv into ``--work`` (default in a checkout: results/switch_time/).

Usage::

    vcc-mj study switch_time [--n 30] [--models reduced,mujoco] [--out docs/studies]
"""

from __future__ import annotations

import time

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from ..config import load_config
from ..simulation import simulate_batch_mujoco, simulate_batch_reduced
from .common import DEFAULT_OUT, docs_path, parser, save_study, with_progress, work_path

#: robot -> (shortest Ts, longest Ts, settling time after the longest) [s]
ROBOTS = {"hopping_robot": (0.05, 12.0, 6.0), "space_robot": (0.05, 5.0, 4.0)}


def main(argv: list[str] | None = None) -> int:
    p = parser("switch_time", __doc__)
    p.add_argument("--n", type=int, default=30, help="switch times per robot")
    p.add_argument("--models", default="reduced,mujoco", help="comma-separated: reduced,mujoco")
    args = p.parse_args(argv)
    out = docs_path(args.out, DEFAULT_OUT, "--out")
    work = work_path(args.work, "switch_time", args.out)
    n = 5 if args.quick else args.n
    models = [m.strip() for m in args.models.split(",") if m.strip()]
    t0 = time.perf_counter()
    rows: dict[str, list] = {
        k: []
        for k in (
            "robot",
            "model",
            "Ts",
            "theta_error",
            "peak_speed",
            "N_excursion",
            "stage1_drift",
            "H_switch",
            "F_switch",
            "status",
            "relative_momentum_drift",
        )
    }
    summary: dict = {"switch_times": n}
    curves: dict = {}
    for robot, (lo, hi, settle) in ROBOTS.items():
        T = hi + settle
        cfg = load_config(robot, [f"simulation.T={T}"])
        Ts = np.geomspace(lo, hi, n)
        if cfg.schedule["Ts"] not in Ts:
            Ts = np.sort(np.append(Ts, cfg.schedule["Ts"]))
        scheds = [{"Ts": float(x)} for x in Ts]
        for model in models:
            if model == "reduced":
                res = with_progress(simulate_batch_reduced, cfg, "Ts sweep", schedules=scheds)
                speed = np.max(res.peak_u, axis=1)
                drift = np.full(len(Ts), np.nan)
            else:
                res = with_progress(
                    simulate_batch_mujoco, cfg, "Ts sweep [mujoco]", schedules=scheds
                )
                speed = res.extra["peak_joint_speed"]
                drift = res.extra["relative_momentum_drift"]
            ok = res.ok  # a failed run's last numbers are not a result: not drawn
            names = res.status_names()
            curves[(robot, model)] = (Ts[ok], res.theta_error[ok], speed[ok], res.N_excursion[ok])
            k = int(np.argmin(np.where(ok, res.theta_error, np.inf)))
            paper_i = int(np.flatnonzero(np.isclose(Ts, cfg.schedule["Ts"]))[0])
            summary[f"{robot}:{model}"] = {
                "T": T,
                "wall_time_s": res.info["wall_time_s"],
                "best_Ts": float(Ts[k]),
                "best_theta_error": float(res.theta_error[k]),
                "peak_speed_at_best": float(speed[k]),
                "excursion_at_best": float(res.N_excursion[k]),
                "paper_Ts": cfg.schedule["Ts"],
                "paper_theta_error": float(res.theta_error[paper_i]),
                "paper_peak_speed": float(speed[paper_i]),
                "paper_excursion": float(res.N_excursion[paper_i]),
                "longest_Ts_theta_error": float(res.theta_error[-1]),
                "longest_Ts_peak_speed": float(speed[-1]),
                "longest_Ts_excursion": float(res.N_excursion[-1]),
                "failed": int(np.sum(~ok)),
                "failed_Ts": [float(x) for x in Ts[~ok]],
                "failed_status": [str(x) for x in names[~ok]],
            }
            print(robot, model, summary[f"{robot}:{model}"], flush=True)
            m = len(Ts)
            rows["robot"] += [robot] * m
            rows["model"] += [model] * m
            rows["Ts"] += list(Ts)
            rows["theta_error"] += list(res.theta_error)
            rows["peak_speed"] += list(speed)
            rows["N_excursion"] += list(res.N_excursion)
            rows["stage1_drift"] += list(res.stage1_drift)
            rows["H_switch"] += list(res.H_switch)
            rows["F_switch"] += list(res.F_switch)
            rows["status"] += list(names)
            rows["relative_momentum_drift"] += list(drift)
    save_study(out, work, "switch_time", rows, summary, lambda path: plot(path, curves), t0)
    return 0


def plot(path, curves) -> None:
    fig, axes = plt.subplots(3, 2, figsize=(10, 9.5), sharex="col", squeeze=False)
    labels = (
        "final |theta - theta_r| [rad]",
        "peak joint speed [rad/s, m/s]",
        "max |N - N0| (zero dynamics) [rad]",
    )
    for j, robot in enumerate(ROBOTS):
        paper_Ts = load_config(robot).schedule["Ts"]
        for (rb, model), (Ts, err, speed, exc) in curves.items():
            if rb != robot:
                continue
            style = "o-" if model == "reduced" else "s--"
            for i, y in enumerate((err, speed, exc)):
                axes[i, j].loglog(Ts, y, style, ms=3, label=model)
        for i in range(3):
            axes[i, j].axvline(paper_Ts, color="gray", lw=1, ls=":")
            axes[i, j].set_ylabel(labels[i], fontsize=8)
            axes[i, j].grid(True, which="both", alpha=0.3)
        axes[0, j].set_title(f"{robot} (dotted: the paper's Ts)", fontsize=9)
        axes[2, j].set_xlabel("switch time Ts [s]")
        axes[0, j].legend(fontsize=8)
    fig.suptitle("Switch time trade-off (P3), paper's fixed schedule", fontsize=10)
    fig.savefig(path, dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    raise SystemExit(main())
