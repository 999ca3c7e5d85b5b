"""The global configs on plants whose parameters are each off by +-5 %."""

from __future__ import annotations

import itertools
import json
import math
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import numpy as np

from ... import robots
from ...config import load_config
from ...robots import Spread
from ...simulation import simulate_batch_mujoco, simulate_batch_reduced
from ..common import (
    with_progress,
    write_csv,
)
from .maps import CONFIGS, TOL, ended, fmt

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
