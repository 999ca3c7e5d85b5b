"""A run's path in joint space on the singular-curve map: path.png of ``vcc-mj run`` and the
predicted path of ``vcc-mj check --plot``.

The map is :func:`vcc_mj.plotting.singular_map_figure` (the plane of the two actuated joints,
shaded by the sign of D, the P2 curves in red); on it the run's joint path, its start and end,
and what the schedule did along it:

* the paper's schedules (fixed, event, cycles): the stage switches, each a cross where the path
  is at that instant (a cycles schedule's loops start and end at switches);
* the global schedule: each finished plan's legs (``metrics.json`` ``plans``: one joint moves
  at a time), the planned waypoints joined in order, numbered ``plan.leg``, the plan's family
  (``turns``, ``loops``, ``direct``) in the legend. A plan still running at the end of the run
  is not in ``plans`` and is not marked.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from . import robots
from .config import Config
from .result import SimulationResult


def applies(cfg: Config) -> str | None:
    """None if the config's robot has a singular-curve map of its two actuated joints, else why
    not (a sentence)."""
    robot = robots.get(cfg.system)
    if not robot.singular_curves:
        return f"{robot.title} has no singular curves (no D) to draw"
    if len(cfg.coordinates) != 3:
        return (
            f"the singular-curve map is the plane of two actuated joints; this robot has "
            f"{len(cfg.coordinates) - 1}"
        )
    return None


def _joints_at(res: SimulationResult, t: float) -> tuple[float, float]:
    """The two actuated joints at time t (the last sample at or before it)."""
    k = max(int(np.searchsorted(res.t, t, side="right")) - 1, 0)
    return float(res.q[k, 0]), float(res.q[k, 1])


def switch_points(res: SimulationResult) -> list[tuple[float, float, float]]:
    """(t, joint 1, joint 2) at each stage switch of the run."""
    return [(float(t), *_joints_at(res, float(t))) for t in res.switch_times]


def plan_legs(res: SimulationResult) -> list[dict[str, Any]]:
    """The global schedule's finished plans along the run: for each, ``t0``, ``t1`` [s] (when
    it started and ended), ``family`` and ``points``: the joints where it started and at the
    end of each leg (a leg moves one joint to its planned value)."""
    plans = res.info.get("plans") or []
    out = []
    t0 = float(res.t[0]) if len(res.t) else 0.0
    for entry in plans:
        plan = entry["plan"]
        cur = list(_joints_at(res, t0))
        points = [tuple(cur)]
        for axis, value in plan["moves"]:
            if int(axis) < 2:  # legs of the two joints on the map
                cur[int(axis)] = float(value)
                points.append(tuple(cur))
        out.append({"t0": t0, "t1": float(entry["t"]), "family": plan["family"], "points": points})
        t0 = float(entry["t"])
    return out


def joint_path_figure(
    cfg: Config,
    results: Sequence[SimulationResult],
    path: str | Path,
    *,
    labels: Sequence[str] | None = None,
    title: str | None = None,
) -> Path:
    """The singular-curve map of ``cfg``'s target with the joint paths of ``results`` and their
    switches or planned legs (the module docstring); a converged run that reached the target at
    an equivalent (a joint whole turns from its target) has that equivalent marked too."""
    import matplotlib.pyplot as plt

    from .plotting import aimed_target, singular_map_figure
    from .scenario import make_system

    why = applies(cfg)
    if why is not None:
        raise ValueError(why)
    runs = list(results)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]

    def marks(ax: Any) -> None:
        for res in runs:
            if not len(res.t):
                continue
            pts = switch_points(res)
            if pts:
                ax.plot(
                    [p[1] for p in pts],
                    [p[2] for p in pts],
                    marker="x",
                    ms=7,
                    mew=1.6,
                    color="k",
                    ls="none",
                    label=f"stage switch ({len(pts)})",
                )
            for k, plan in enumerate(plan_legs(res), 1):
                xs, ys = zip(*plan["points"], strict=True)
                legs = len(xs) - 1
                ax.plot(
                    xs,
                    ys,
                    ls=":",
                    lw=1.1,
                    marker="o",
                    ms=3.5,
                    color=colors[(k + 2) % len(colors)],
                    label=f"plan {k} ({plan['family']}): {legs} leg{'s' * (legs != 1)}, "
                    f"t = {plan['t0']:.3g}-{plan['t1']:.3g} s",
                )
                for i, (x, y) in enumerate(plan["points"][1:], 1):
                    ax.annotate(
                        f"{k}.{i}", (x, y), xytext=(3, 3), textcoords="offset points", fontsize=6
                    )
            aimed = [aimed_target(res, i) for i in (0, 1)]
            # a converged run reached the target at an equivalent: mark the one it reached
            if res.status == "converged" and any(turns for _, turns in aimed):
                turns = ", ".join(
                    f"{c}$_r$ {n:+d} × 2π"
                    for c, (_, n) in zip(res.coordinates, aimed, strict=False)
                    if n
                )
                ax.plot(
                    aimed[0][0],
                    aimed[1][0],
                    marker="*",
                    ms=13,
                    color="k",
                    mfc="none",
                    ls="none",
                    label=f"target as reached ({turns})",
                )
            ax.plot(
                res.q[-1, 0],
                res.q[-1, 1],
                marker="s",
                ms=6,
                color="k",
                mfc="none",
                ls="none",
                label=f"end ({res.status})",
            )

    res0 = runs[0]
    return singular_map_figure(
        make_system(cfg),
        path,
        q0=cfg.q0(),
        trajectories=runs,
        labels=labels,
        marks=marks,
        title=title or f"{res0.scenario} [{res0.model}]: joint path, {res0.status}",
    )


__all__ = ["applies", "joint_path_figure", "plan_legs", "switch_points"]
