"""Attitude manoeuvres of the two-arm satellite on its reduced model: Haar-uniform pairs.

Each pair draws a start and a target attitude uniformly on SO(3) (the Haar measure: normalised
Gaussian quaternions) and start and target joints uniformly in the joint box (the planner's
margin kept); ``--flips`` more pairs turn by exactly pi (about random axes and about the body's
x, y, z). The planner (vcc_mj.core.spatial.planner) plans legs and loops on the model, the
"plant" is a fine integration of the executed path, and it re-plans from that attitude until the
geodesic error is within ``--tol``. Per pair: the status, the geodesic and joint errors, the
manoeuvre time at the joint-speed bound, the largest joint speed and the least distance to a
joint limit along the executed timeline, and the CPU time. The time is at the speed bound
alone (``time``) and with every segment from rest to rest at 20 rad/s^2 (``time_accel20``,
what the MuJoCo servos are driven with, scripts/spatial_mujoco.py).

    python scripts/spatial_reach.py --pairs 1000 --flips 30 --seed 0

writes results/spatial_reach/pairs.csv and a summary (JSON) to results/spatial_reach/summary.json
(``--summary`` elsewhere, e.g. docs/spatial_reach.json).
"""

from __future__ import annotations

import argparse
import csv
import json
import time
from pathlib import Path

import numpy as np

from vcc_mj.core.spatial.paths import joint_path_length, speed_norm
from vcc_mj.core.spatial.planner import SpatialPlanner, Status
from vcc_mj.core.spatial.rotations import geodesic, haar_quaternions, qexp, qmul
from vcc_mj.core.spatial.sinusoids import SinusoidSteering
from vcc_mj.multibody.spatial import load_spatial

SCENE = "assets/robots/two_arm_satellite/scene.xml"
JOINTS = ("yaw1", "pitch1", "yaw2", "pitch2")
#: failures a summary lists (the count is always there)
FAILURES_LISTED = 10


def timeline_checks(planner: SpatialPlanner, outcome, u_max: float) -> tuple[float, float]:
    """The largest joint speed [rad/s] and the least distance to a joint limit [rad] along
    every plan's segments, each at its cruise speed (ds/dt = u_max / |dphi/ds|, the norm of
    vcc_mj.core.spatial.paths.speed_norm; the ramps are slower), at 513 points per segment."""
    lo, hi = np.asarray(planner.smap.lower), np.asarray(planner.smap.upper)
    vmax, margin = 0.0, np.inf
    s = np.linspace(0, 1, 513)
    for plan in outcome.plans:
        for seg in plan.segments:
            phi, dphi = seg(s)
            scale = speed_norm(dphi)[..., None]
            rate = np.divide(u_max, scale, out=np.zeros_like(scale), where=scale > 0)
            vmax = max(vmax, float(np.max(np.abs(dphi * rate))))
            margin = min(margin, float(np.min(np.minimum(phi - lo, hi - phi))))
    return vmax, margin


def pairs(rng: np.random.Generator, n: int, flips: int, planner: SpatialPlanner):
    """(kind, q0, phi0, qt, phit) for n Haar pairs and ``flips`` exact half turns."""
    for _ in range(n):
        q0, qt = haar_quaternions(rng, 2)
        yield (
            "haar",
            q0,
            rng.uniform(planner.lo, planner.hi),
            qt,
            rng.uniform(planner.lo, planner.hi),
        )
    axes = [np.eye(3)[k % 3] for k in range(min(flips, 6))]
    while len(axes) < flips:
        v = rng.standard_normal(3)
        axes.append(v / np.linalg.norm(v))
    for axis in axes:
        q0 = haar_quaternions(rng, 1)[0]
        # a half turn about a body axis (x, y, z) or a random one
        qt = qmul(q0, qexp(np.pi * axis))
        yield (
            "flip",
            q0,
            rng.uniform(planner.lo, planner.hi),
            qt,
            rng.uniform(planner.lo, planner.hi),
        )


def summarise(rows: list[dict], args) -> dict:
    """The summary of per-pair rows (as written, or read back from pairs.csv)."""
    ok = [r for r in rows if r["status"] == Status.CONVERGED.value]
    failed = [r for r in rows if r["status"] != Status.CONVERGED.value]
    err = np.array([r["error"] for r in rows])
    summary = {
        "robot": "two_arm_satellite",
        "method": args.method,
        "pairs": args.pairs,
        "flips": args.flips,
        "seed": args.seed,
        "tol_rad": args.tol,
        "u_max_rad_s": args.u_max,
        "converged": len(ok),
        "total": len(rows),
        "converged_above_tol": sum(r["error"] > args.tol for r in ok),
        "error_max_rad": float(err[np.isfinite(err)].max()) if np.isfinite(err).any() else None,
        "joint_error_max_rad": max(r["joint_error"] for r in rows),
        "time_s": {
            "median": float(np.median([r["time"] for r in ok])) if ok else None,
            "max": max((r["time"] for r in ok), default=None),
        },
        "time_accel20_s": {
            "median": float(np.median([r["time_accel20"] for r in ok])) if ok else None,
            "max": max((r["time_accel20"] for r in ok), default=None),
            "within_60s": sum(r["time_accel20"] <= 60.0 for r in ok),
        },
        "within_60s": sum(r["time"] <= 60.0 for r in ok),
        "path_length_rad": {
            "median": float(np.median([r["path_length"] for r in ok])) if ok else None,
            "max": max((r["path_length"] for r in ok), default=None),
        },
        "max_speed_rad_s": max(r["max_speed"] for r in rows),
        "least_limit_margin_rad": min(r["limit_margin"] for r in rows),
        "plans_max": max(r["plans"] for r in rows),
        "cpu_s_median": float(np.median([r["cpu"] for r in rows])),
        "by_angle": [
            {
                "deg": [lo, lo + 30],
                "pairs": len(b),
                "converged": sum(r["status"] == Status.CONVERGED.value for r in b),
                "time_median_s": float(np.median([r["time"] for r in b])) if b else None,
                "time_accel20_median_s": (
                    float(np.median([r["time_accel20"] for r in b])) if b else None
                ),
                "path_length_median_rad": (
                    float(np.median([r["path_length"] for r in b])) if b else None
                ),
            }
            for lo in range(0, 180, 30)
            for b in [[r for r in rows if lo <= np.degrees(r["angle"]) < lo + 30 + (lo == 150)]]
        ],
        "failures_total": len(failed),
        # the first few (every one is in pairs.csv)
        "failures": [
            {k: r[k] for k in ("i", "kind", "angle", "error", "reason")}
            for r in failed[:FAILURES_LISTED]
        ],
    }
    return summary


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pairs", type=int, default=1000)
    ap.add_argument("--flips", type=int, default=30)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--tol", type=float, default=1e-4, help="geodesic tolerance [rad]")
    ap.add_argument("--u-max", type=float, default=2.0, help="joint-speed bound [rad/s]")
    ap.add_argument(
        "--method",
        choices=("planner", "sinusoids"),
        default="planner",
        help="the planner (legs and solved loops) or the baseline (iterated first-order "
        "sinusoidal steering, vcc_mj.core.spatial.sinusoids)",
    )
    ap.add_argument(
        "--max-time", type=float, default=60.0, help="the baseline's manoeuvre time limit [s]"
    )
    ap.add_argument("--out", type=Path, default=Path("results/spatial_reach"))
    ap.add_argument("--summary", type=Path, default=None)
    ap.add_argument("--from-csv", type=Path, default=None, help="summarise a pairs.csv only")
    ap.add_argument(
        "--drop-accel",
        action="store_true",
        help="leave time_accel20 out of the summary (a pairs.csv timed by an older profile)",
    )
    args = ap.parse_args(argv)
    if args.from_csv:
        rows = list(csv.DictReader(args.from_csv.open()))
        for r in rows:
            for k, v in r.items():
                if k not in ("kind", "status", "reason"):
                    r[k] = float(v)
        if args.drop_accel:
            for r in rows:
                r["time_accel20"] = float("nan")
        args.pairs = sum(r["kind"] == "haar" for r in rows)
        args.flips = sum(r["kind"] == "flip" for r in rows)
        doc = summarise(rows, args)
        if args.summary:  # compact: docs/ keeps its summaries small
            args.summary.write_text(json.dumps(doc, separators=(",", ":")) + "\n")
        print(json.dumps(doc, indent=1))
        return 0
    args.out.mkdir(parents=True, exist_ok=True)
    _, _, smap = load_spatial(SCENE, "base", JOINTS)
    planner = SpatialPlanner(smap)
    method = planner if args.method == "planner" else SinusoidSteering(smap, max_time=args.max_time)
    rng = np.random.default_rng(args.seed)
    rows = []
    path = args.out / "pairs.csv"
    with path.open("w", newline="") as fh:
        w = None
        for i, (kind, q0, p0, qt, pt) in enumerate(pairs(rng, args.pairs, args.flips, planner)):
            t0 = time.process_time()
            out = method.manoeuvre(q0, p0, qt, pt, u_max=args.u_max, tol=args.tol)
            cpu = time.process_time() - t0
            vmax, margin = timeline_checks(planner, out, args.u_max)
            row = {
                "i": i,
                "kind": kind,
                "angle": float(geodesic(q0, qt)),
                "status": out.status.value,
                "reason": out.reason,
                "error": out.error,
                "joint_error": out.joint_error,
                "time": out.time,
                "time_accel20": sum(p.duration(args.u_max, 20.0) for p in out.plans),
                "plans": len(out.plans),
                "loops": sum(p.loops for p in out.plans),
                # the Euclidean length the joints travel over every plan [rad]
                "path_length": sum(joint_path_length(g) for p in out.plans for g in p.segments),
                "max_speed": vmax,
                "limit_margin": margin,
                "cpu": cpu,
            }
            rows.append(row)
            if w is None:
                w = csv.DictWriter(fh, fieldnames=list(row))
                w.writeheader()
            w.writerow(row)
            fh.flush()
            print(
                f"{i} {kind} {row['angle']:.3f} {row['status']} {out.error:.2e} "
                f"T={out.time:.1f}s cpu={cpu:.1f}s {out.reason}",
                flush=True,
            )
    summary = summarise(rows, args)
    text = json.dumps(summary, indent=1)
    (args.out / "summary.json").write_text(text + "\n")
    if args.summary:  # compact: docs/ keeps its summaries small
        args.summary.write_text(json.dumps(summary, separators=(",", ":")) + "\n")
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
