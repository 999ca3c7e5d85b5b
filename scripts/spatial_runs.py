"""Haar-uniform attitude manoeuvres of a spatial robot through the package's run path.

Each pair draws a start and a target attitude uniformly on SO(3) (normalised Gaussian
quaternions) and start and target joints uniformly in the joint box less ``planner.margin``;
the bundled config (``--config``) with those as ``initial:`` / ``target:`` (and ``--set``
overrides) is validated and run by :func:`vcc_mj.runner.simulate` -- the code path of
``vcc-mj run`` (MuJoCo on the free joint, the planner re-planning from the measured attitude).
``--spread s`` draws the plant's masses and inertias off the model's (``plant.spread``, seed
= the pair's index), ``--noise`` sets ``sensors.noise_std`` (seed = the pair's index).

    nice -n 10 python scripts/spatial_runs.py --pairs 200 --seed 11 \
        --out results/spatial_runs/nominal.jsonl

One JSON line per pair (flushed as it ends: a cut run keeps its rows); ``--summary`` writes the
summary of a rows file (``--summarise ROWS``) as a small JSON.
"""

from __future__ import annotations

import argparse
import itertools
import json
import sys
import time
from pathlib import Path

import numpy as np

from vcc_mj import robots
from vcc_mj.config import apply_overrides, read_raw_config, validate
from vcc_mj.core.spatial.rotations import geodesic, haar_quaternions
from vcc_mj.runner import simulate


def draw_pairs(rng: np.random.Generator, n: int, box, margin: float):
    """n (q0, phi0, qt, phit): Haar attitudes, joints uniform in the box less margin."""
    lo = np.array([b[0] for b in box]) + margin
    hi = np.array([b[1] for b in box]) - margin
    for _ in range(n):
        q0, qt = haar_quaternions(rng, 2)
        yield q0, rng.uniform(lo, hi), qt, rng.uniform(lo, hi)


def run_pair(raw: dict, robot, i: int, q0, phi0, qt, phit, model: str) -> dict:
    raw = json.loads(json.dumps(raw))
    joints = robot.coordinate_names()
    raw["initial"] = {
        "attitude": list(map(float, q0)),
        **dict(zip(joints, map(float, phi0), strict=True)),
    }
    raw["target"] = {
        "attitude": list(map(float, qt)),
        **dict(zip(joints, map(float, phit), strict=True)),
    }
    raw.setdefault("plant", {})["seed"] = i
    raw.setdefault("sensors", {})["seed"] = i
    cfg = validate(raw)
    t0 = time.perf_counter()
    m = simulate(cfg, model).metrics()
    return {
        "i": i,
        "angle": float(geodesic(q0, qt)),
        "status": m["status"],
        "reason": m["reason"],
        "geodesic_error": m["geodesic_error"],
        "joint_error": m["joint_error"],
        "errors_after_plans": m["errors_after_plans"],
        "plans": m["plans"],
        "manoeuvre_time": m["manoeuvre_time"],
        "max_joint_speed": m["max_joint_speed"],
        "relative_momentum_drift": m["relative_momentum_drift"],
        "tolerance": m["tolerance"],
        "wall_s": time.perf_counter() - t0,
    }


def summarise(rows: list[dict], bins=(0, 30, 60, 90, 120, 150, 180)) -> dict:
    """The counts and extremes of a rows file, and by rotation angle."""
    tol = rows[0]["tolerance"]["attitude"] if rows else None
    conv = [r for r in rows if r["status"] == "converged"]
    bad = [r for r in conv if r["geodesic_error"] > r["tolerance"]["attitude"]]
    drift = [r["relative_momentum_drift"] for r in rows if r["relative_momentum_drift"] is not None]
    by = []
    for a, b in itertools.pairwise(bins):
        sel = [
            r for r in rows if a <= np.degrees(r["angle"]) < b or (b == 180 and r["angle"] >= np.pi)
        ]
        by.append(
            {
                "angle_deg": [a, b],
                "pairs": len(sel),
                "converged": sum(r["status"] == "converged" for r in sel),
                "median_time_s": float(np.median([r["manoeuvre_time"] for r in sel]))
                if sel
                else None,
            }
        )
    return {
        "pairs": len(rows),
        "tolerance_attitude_rad": tol,
        "converged": len(conv),
        "within_1e-3": sum(r["geodesic_error"] <= 1e-3 for r in rows),
        "reported_converged_above_tolerance": len(bad),
        "statuses": {
            s: sum(r["status"] == s for r in rows) for s in sorted({r["status"] for r in rows})
        },
        "largest_geodesic_error_rad": max((r["geodesic_error"] for r in rows), default=None),
        "largest_joint_error_rad": max((r["joint_error"] for r in rows), default=None),
        "largest_relative_momentum_drift": max(drift, default=None),
        "max_joint_speed_rad_s": max((r["max_joint_speed"] for r in rows), default=None),
        "manoeuvre_time_s": {
            "median": float(np.median([r["manoeuvre_time"] for r in rows])) if rows else None,
            "max": max((r["manoeuvre_time"] for r in rows), default=None),
        },
        "within_60_s": sum(r["manoeuvre_time"] <= 60 for r in rows),
        "plans_most": max((r["plans"] for r in rows), default=None),
        "wall_s_per_pair_median": float(np.median([r["wall_s"] for r in rows])) if rows else None,
        "by_angle": by,
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", default="two_arm_satellite")
    ap.add_argument("--pairs", type=int, default=5)
    ap.add_argument("--seed", type=int, default=11)
    ap.add_argument("--model", default="mujoco", choices=("mujoco", "reduced"))
    ap.add_argument("--spread", type=float, default=0.0, help="plant.spread")
    ap.add_argument("--noise", type=float, default=0.0, help="sensors.noise_std [rad]")
    ap.add_argument("--set", dest="overrides", action="append", default=[])
    ap.add_argument("--out", default="results/spatial_runs/pairs.jsonl")
    ap.add_argument("--summarise", default=None, metavar="ROWS", help="summarise a rows file")
    ap.add_argument("--summary", default=None, metavar="JSON", help="where the summary goes")
    args = ap.parse_args(argv)
    if args.summarise:
        rows = [json.loads(x) for x in Path(args.summarise).read_text().splitlines() if x]
        doc = {"rows": args.summarise, **summarise(rows)}
        if args.summary:  # compact: docs/ keeps its summaries small
            Path(args.summary).write_text(json.dumps(doc, separators=(",", ":")) + "\n")
        print(json.dumps(doc, indent=1))
        return 0
    raw = read_raw_config(args.config)[0]
    raw = apply_overrides(
        raw, [*args.overrides, f"plant.spread={args.spread}", f"sensors.noise_std={args.noise}"]
    )
    cfg = validate(raw)
    robot = robots.get(cfg.system)
    rng = np.random.default_rng(args.seed)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    command = " ".join(["python", *sys.argv])
    # the pairs of this seed and setting already in the file are not run again: an interrupted
    # measurement resumes where it stopped (the draws are made in order either way)
    done = set()
    if out.exists():
        for line in out.read_text().splitlines():
            if line.strip():
                r = json.loads(line)
                if (r.get("seed"), r.get("spread"), r.get("noise")) == (
                    args.seed,
                    args.spread,
                    args.noise,
                ):
                    done.add(r["i"])
    with out.open("a") as f:
        for i, pair in enumerate(
            draw_pairs(rng, args.pairs, robot.joint_ranges(), cfg.raw["planner"]["margin"])
        ):
            if i in done:
                continue
            row = run_pair(cfg.raw, robot, i, *pair, args.model)
            row |= {
                "seed": args.seed,
                "spread": args.spread,
                "noise": args.noise,
                "command": command,
            }
            f.write(json.dumps(row) + "\n")
            f.flush()
            print(
                json.dumps(
                    {k: row[k] for k in ("i", "angle", "status", "geodesic_error", "wall_s")}
                ),
                flush=True,
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
