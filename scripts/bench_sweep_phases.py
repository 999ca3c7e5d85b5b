"""CPU time of each phase of a MuJoCo sweep chunk's control instant (a benchmark, not a test).

One chunk of N spread points of ``specs/space_roa.yaml`` (``simulate_batch_mujoco``, nthread =
1) for T and for 2 T in this process; each phase of the closed loop (the plant's state,
measure, apply, step and the batch's own stepping; the supervisor's update, inputs, check;
the rest test) wrapped with a CPU-time (``time.thread_time``) accumulator. The difference of
the two calls is the cost of T of control instants without the chunk's setup.

  python scripts/bench_sweep_phases.py --runs 600 --T 0.04
"""

from __future__ import annotations

import argparse
import collections
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import bench_sweep_ab as ab

from vcc_mj.sim import rest
from vcc_mj.sim import supervisor as sv
from vcc_mj.sim.plants import mujoco as pm

ACC: collections.Counter = collections.Counter()


def _wrap(cls: type, name: str, label: str) -> None:
    orig = getattr(cls, name)

    def timed(*a, **k):
        c = time.thread_time()
        try:
            return orig(*a, **k)
        finally:
            ACC[label] += time.thread_time() - c

    setattr(cls, name, timed)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=600)
    ap.add_argument("--T", type=float, default=0.04)
    args = ap.parse_args()
    for name in ("state", "measure", "apply"):
        _wrap(pm.MujocoPlant, name, f"plant.{name}")
    _wrap(pm._BatchBackend, "step", "stepping (Batch.step)")
    for name in ("update", "inputs", "check"):
        _wrap(sv.Supervisor, name, f"supervisor.{name}")
    _wrap(rest.Settling, "observe", "settling.observe")
    ab.closed_loop(ab.SPEC, args.runs, 0.001)  # imports, the chunk planned
    got = []
    for T in (args.T, 2 * args.T):
        ACC.clear()
        c0 = time.thread_time()
        ab.closed_loop(ab.SPEC, args.runs, T)
        got.append((time.thread_time() - c0, dict(ACC)))
    (c1, a1), (c2, a2) = got
    n = round(args.T * 1000)  # control instants of T at 1 kHz
    step = a2["stepping (Batch.step)"] - a1["stepping (Batch.step)"]
    print(
        f"{args.runs} runs, {n} instants (the difference of T = {2 * args.T:g} s and {args.T:g} s)"
    )
    print(f"  stepping: {1e3 * step / n:.2f} ms per instant")
    for k in sorted(a2, key=lambda k: -(a2[k] - a1.get(k, 0.0))):
        if k.startswith("stepping"):
            continue
        d = a2[k] - a1.get(k, 0.0)
        print(f"  {k}: {1e3 * d / n:.3f} ms per instant ({100 * d / step:.2f} % of the stepping)")
    rest_of = (c2 - c1) - step
    print(f"  all but the stepping: {1e3 * rest_of / n:.2f} ms ({100 * rest_of / step:.2f} %)")


if __name__ == "__main__":
    main()
