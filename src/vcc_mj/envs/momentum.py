"""How well an environment's physics conserves the angular momentum under random actions.

The robot starts at rest with zero angular momentum about its centre of mass; its joints are
internal, so the exact dynamics keep it zero whatever the actions. The numerical integration
(RK4 at ``mujoco.timestep``) does not quite: each step of the set point starts a transient of
the stiff servo (time constant ~ joint inertia / kv), which RK4 resolves with an error that
leaves a little momentum. The environments low-pass the set point
(:data:`vcc_mj.envs.env.SETPOINT_FILTER`) and step the physics at
:data:`vcc_mj.envs.env.TIMESTEP` to keep that error small (docs/envs.md, "Momentum"). The
measure is the one of ``vcc-mj run`` (``relative_momentum_drift``): max |L_z| over the episode
/ max J_eff |theta_dot| (the momentum the base body alone carries).

Usage::

    python -m vcc_mj.envs.momentum [--env ID] [--seeds 100] [--seconds 25] [--hold K]
        [--pattern random|alternate] [--make KEY=VALUE] [--set KEY=VALUE]

prints one JSON document: the running maximum of the relative drift at 2, 10 and 25 s of each
episode, and their maxima and medians over the seeds.
"""

from __future__ import annotations

import argparse
import json
import time
from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np

#: episode times [s] at which the running maximum is recorded
CHECKPOINTS = (2.0, 10.0, 25.0, 40.0)

#: action sequences: uniform random draws, or the largest steps (every step +-u_max, reversed)
PATTERNS = ("random", "alternate")


def random_action_drift(
    env_id: str,
    seed: int,
    seconds: float,
    *,
    overrides: Sequence[str] = (),
    hold: int = 1,
    pattern: str = "random",
    make: dict[str, Any] | None = None,
) -> dict[str, float]:
    """One episode of uniform random actions over the action box, a new draw every ``hold``
    steps (the reset from ``seed``, the draws from ``numpy.random.default_rng(1000 + seed)``: a
    stream of its own); ``pattern="alternate"``: the largest steps instead, every joint from
    -u_max to +u_max and back at every step (neighbouring joints in opposition).

    ``make``: further keywords of :class:`vcc_mj.envs.VCCEnv` (e.g. ``setpoint_filter=0``).

    Returns
    -------
    dict
        ``rel_<t>``: max |L_z| / max J_eff |theta_dot| up to each of :data:`CHECKPOINTS` within
        ``seconds``; ``max_abs_L`` [kg m^2/s] over the episode; ``steps``.
    """
    if pattern not in PATTERNS:
        raise ValueError(f"pattern = {pattern!r}: allowed {', '.join(PATTERNS)}")
    env = gym.make(env_id, overrides=list(overrides), time_limit=seconds, **(make or {}))
    try:
        base = env.unwrapped
        env.reset(seed=seed)
        rng = np.random.default_rng(1000 + seed)
        steps = round(seconds / base.dt)
        marks = {round(t / base.dt): t for t in CHECKPOINTS if t <= seconds + 1e-9}
        L = share = 0.0
        out: dict[str, float] = {}
        n_u = base.n_u
        action = np.zeros(n_u)
        signs = np.where(np.arange(n_u) % 2 == 0, 1.0, -1.0)
        k = 0
        for k in range(1, steps + 1):
            if (k - 1) % hold == 0:
                if pattern == "random":
                    action = rng.uniform(-base.u_max, base.u_max, n_u)
                else:
                    action = base.u_max * signs * (1.0 if ((k - 1) // hold) % 2 else -1.0)
            _, _, terminated, truncated, info = env.step(action)
            L = max(L, abs(float(info["angular_momentum"])))
            share = max(share, base.base_share())
            if k in marks:
                out[f"rel_{marks[k]:g}"] = L / share if share > 0 else float("nan")
            if terminated or truncated:
                break
        out["max_abs_L"] = L
        out["steps"] = float(k)
        return out
    finally:
        env.close()


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m vcc_mj.envs.momentum", description=__doc__)
    p.add_argument("--env", default="vcc_mj/SpaceRobotReorient-v0")
    p.add_argument("--seeds", type=int, default=100)
    p.add_argument("--seconds", type=float, default=25.0)
    p.add_argument("--hold", type=int, default=1, help="steps each random action is held")
    p.add_argument("--pattern", choices=PATTERNS, default="random")
    p.add_argument(
        "--make",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="a keyword of VCCEnv, e.g. setpoint_filter=0 or timestep=5e-5 (a number or None)",
    )
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE")
    args = p.parse_args(argv)
    make: dict[str, Any] = {}
    for item in args.make:
        key, sep, value = item.partition("=")
        if not sep:
            p.error(f"--make {item!r}: give KEY=VALUE")
        try:
            make[key] = None if value == "None" else float(value)
        except ValueError:
            p.error(f"--make {item!r}: the value must be a number or None")
    import vcc_mj.envs  # noqa: F401  (registers the environments)

    t0 = time.perf_counter()
    rows = [
        random_action_drift(
            args.env,
            s,
            args.seconds,
            overrides=args.overrides,
            hold=args.hold,
            pattern=args.pattern,
            make=make,
        )
        for s in range(args.seeds)
    ]
    keys = [k for k in rows[0] if k.startswith("rel_")]
    doc: dict[str, Any] = {
        "env": args.env,
        "overrides": args.overrides,
        "seeds": args.seeds,
        "hold": args.hold,
        "pattern": args.pattern,
        "make": make,
        "max": {k: max(r[k] for r in rows) for k in keys},
        "median": {k: float(np.median([r[k] for r in rows])) for k in keys},
        "max_abs_L": max(r["max_abs_L"] for r in rows),
        "wall_s": time.perf_counter() - t0,
    }
    print(json.dumps(doc, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
