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
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from vcc_mj.core.gait import speed_profile
from vcc_mj.sim.gait import gait_summary, run_gait

SCENARIOS = {
    "flat": {"rough": False, "gravity": 9.81},
    "rough": {"rough": True, "gravity": 9.81},
    "mars": {"rough": False, "gravity": 3.71},
    "moon": {"rough": False, "gravity": 1.62},
}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--hops", type=int, default=100)
    ap.add_argument("--scenario", action="append", choices=sorted(SCENARIOS))
    ap.add_argument("--out", default="results/gait")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    for name in args.scenario or list(SCENARIOS):
        res = run_gait(speed_profile(args.hops), args.hops, **SCENARIOS[name])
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
