"""Measure the hopper's gait in MuJoCo (a measurement, not a test): hops without a fall,
touchdown attitude and leg-angle errors, apex height, forward-speed tracking, the angular
momentum's constancy in flight.

Scenarios (``--scenario``, repeatable; all by default):

* ``flat``: flat ground, Earth's gravity, forward speed 0 -> 1 m/s -> 0 over the hops
  (a third each), apex 3.6 m, body attitude 0;
* ``rough``: the same on ``scene_rough.xml`` (steps of +-5 cm the controller does not know);
* ``mars``, ``moon``: flat ground at 3.71 and 1.62 m/s^2.

Writes ``results/gait/<scenario>.json`` (per-hop records and the summary) and prints the
summaries. Usage::

    python scripts/gait_measure.py [--hops 100] [--scenario flat ...] [--out results/gait]
    python scripts/gait_measure.py --alternating 90 --hops 12
    python scripts/gait_measure.py --rough-seeds 1 2 3 4 5
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

from vcc_mj.core.gait import HopCommand, speed_profile
from vcc_mj.sim.gait import GaitOptions, Steps, gait_summary, run_gait

SCENARIOS = {
    "flat": {"rough": False, "gravity": 9.81},
    "rough": {"rough": True, "gravity": 9.81},
    "mars": {"rough": False, "gravity": 3.71},
    "moon": {"rough": False, "gravity": 1.62},
}


def largest_turn(gravity: float, degrees: list[float]) -> dict:
    """Hop 1 upright, then one flight that turns the body by each of ``degrees`` (a run of
    two hops ending at the turn's touchdown): landed within 1 deg or not, and the errors."""
    rows = []
    for deg in degrees:
        cmds = [HopCommand(3.6, 0.0, 0.0), HopCommand(3.6, 0.0, deg * math.pi / 180.0)]
        res = run_gait(cmds, 2, GaitOptions(gravity=gravity))
        td = res.touchdowns()
        h = td[-1] if len(td) == 2 else None
        err = math.inf if h is None else max(abs(h.theta_error), abs(h.leg_angle_error))
        rows.append(
            {
                "turn_deg": deg,
                "landed": h is not None,
                "max_error_rad": err,
                "within_1deg": err <= math.pi / 180.0,
                "flight_s": math.nan if h is None else h.t_touchdown - h.t_liftoff,
                "loop_rad": math.nan if h is None else h.loop,
            }
        )
    ok = [r["turn_deg"] for r in rows if r["within_1deg"]]
    return {"gravity": gravity, "largest_within_1deg": max(ok, default=None), "turns": rows}


def alternating(apexes: list[float], degrees: float, hops: int) -> list[dict]:
    """Attitude commands 0, +Delta, 0, -Delta, ... (a change of Delta between successive
    touchdowns) over ``hops`` hops at each apex command: the run's status, and per touchdown
    the attitude and leg-angle errors [rad] and the flight's length [s]."""
    rows = []
    seq = (0.0, 1.0, 0.0, -1.0)
    for apex in apexes:
        cmds = [HopCommand(apex, 0.0, seq[i % 4] * math.radians(degrees)) for i in range(hops)]
        res = run_gait(cmds, hops)
        td = res.touchdowns()
        errs = [max(abs(h.theta_error), abs(h.leg_angle_error)) for h in td]
        rows.append(
            {
                "apex_m": apex,
                "change_deg": degrees,
                "status": str(res.status),
                "message": res.message,
                "touchdowns": len(td),
                "max_error_rad": max(errs[1:], default=math.nan),
                "within_1deg": sum(e <= math.radians(1.0) for e in errs),
                "errors_rad": errs,
                "flights_s": [h.t_touchdown - h.t_liftoff for h in td],
                "apex_measured_m": [h.apex for h in td],
            }
        )
        print(json.dumps({k: v for k, v in rows[-1].items() if "_s" not in k}), flush=True)
    return rows


def rough_layouts(seeds: list[int], hops: int, height: float = 0.05) -> list[dict]:
    """The flat scenario's commands (0 -> 1 m/s -> 0) on rough grounds of steps of
    +-``height`` [m] drawn from each seed (:class:`vcc_mj.sim.gait.Steps`): hops without a
    fall, and the summary, per layout."""
    rows = []
    for seed in seeds:
        res = run_gait(speed_profile(hops), hops, GaitOptions(steps=Steps(height, seed)))
        s = gait_summary(res)
        rows.append({"seed": seed, "step_height_m": height, "summary": s})
        print(json.dumps(rows[-1]), flush=True)
        rows[-1]["hops"] = res.table()
    return rows


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--hops", type=int, default=100)
    ap.add_argument("--scenario", action="append", choices=sorted(SCENARIOS))
    ap.add_argument("--out", default="results/gait")
    ap.add_argument(
        "--turns",
        action="store_true",
        help="instead: the largest body turn landed within 1 deg in one flight, per gravity",
    )
    ap.add_argument(
        "--alternating",
        type=float,
        metavar="DEG",
        help="instead: attitude commands 0, +DEG, 0, -DEG, ... over --hops hops at apex "
        "commands 3.6 to 4.6 m",
    )
    ap.add_argument(
        "--rough-seeds",
        type=int,
        nargs="+",
        metavar="SEED",
        help="instead: the flat scenario on rough grounds of +-5 cm steps drawn from each seed",
    )
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    if args.rough_seeds:
        rows = rough_layouts(args.rough_seeds, args.hops)
        name = "_".join(str(k) for k in args.rough_seeds)
        (out / f"rough_seeds_{name}.json").write_text(json.dumps(rows, indent=1))
        return 0
    if args.alternating is not None:
        rows = alternating([3.6, 3.8, 4.0, 4.1, 4.2, 4.6], args.alternating, args.hops)
        (out / f"alternating_{args.alternating:g}.json").write_text(json.dumps(rows, indent=1))
        return 0
    if args.turns:
        degrees = [30.0, 60.0, 90.0, 120.0, 150.0, 180.0]
        table = [largest_turn(g, degrees) for g in (9.81, 3.71, 1.62)]
        (out / "turns.json").write_text(json.dumps(table, indent=1))
        print(json.dumps(table, indent=1))
        return 0
    for name in args.scenario or list(SCENARIOS):
        res = run_gait(speed_profile(args.hops), args.hops, GaitOptions(**SCENARIOS[name]))
        s = gait_summary(res)
        (out / f"{name}.json").write_text(
            json.dumps(
                {"scenario": name, **SCENARIOS[name], "summary": s, "hops": res.table()}, indent=1
            )
        )
        print(name, json.dumps(s, indent=1), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
