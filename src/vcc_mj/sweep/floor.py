"""The floor of a MuJoCo chunk: its simulated seconds at the rate of bare batch stepping.

Bare stepping is ``mujoco.batch`` stepping the chunk's model with no controller (ctrl at
zero, :func:`vcc_mj.sim.plants.mujoco.bare_stepping`), in the process that ran the chunk and
right after it, with the chunk's thread count: the rate no controller on that core can beat
at that physics setting. Measured where and when the chunk ran, it sees the same core, the
same neighbours (the other workers, another user's processes) and the same load, so the ratio
of a sweep's floor to its wall time says what the sweep's own code costs -- a floor measured
once, in another process or at another time, also measures how the machine's load moved.
"""

from __future__ import annotations

import math
import time
from typing import Any

#: share of a chunk's physics steps its floor measurement steps (its cost to the sweep)
FLOOR_SHARE = 0.0025
#: runs of the bare batch (its per-step cost does not depend on the batch's size, measured:
#: scripts/bench_sweep_ab.py) and the bounds of the physics steps it takes
FLOOR_RUNS = 64
FLOOR_MIN_STEPS, FLOOR_MAX_STEPS = 5_000, 200_000


def floor_steps(chunk_steps: float) -> int:
    """Physics steps of a chunk's floor measurement for a chunk that took ``chunk_steps``."""
    if not math.isfinite(chunk_steps):
        return FLOOR_MIN_STEPS
    return int(min(FLOOR_MAX_STEPS, max(FLOOR_MIN_STEPS, FLOOR_SHARE * chunk_steps)))


def chunk_floor(cfg: Any, simulated_s: float, nthread: int = 1) -> dict[str, float]:
    """The floor of a chunk of ``cfg`` (validated) that simulated ``simulated_s`` seconds
    [s] in all: its bare stepping rate here and now, and those seconds at that rate.

    Returns
    -------
    dict
        ``floor_s`` (the chunk's simulated seconds at the bare rate [s]),
        ``bare_rate`` (simulated seconds per wall second of bare stepping),
        ``bare_wall_s`` (the measurement's own wall time [s]).
    """
    from ..simulation import bare_batch_stepping

    mj = cfg.sections.mujoco
    dt_ctrl = 1.0 / mj.control_rate
    steps = floor_steps(simulated_s / mj.timestep)
    # whole control periods of FLOOR_RUNS runs: the closed loop's calls (nstep = substeps)
    T = max(dt_ctrl, round(steps / FLOOR_RUNS * mj.timestep / dt_ctrl) * dt_ctrl)
    t0 = time.perf_counter()
    bare = bare_batch_stepping(cfg, FLOOR_RUNS, nthread=nthread, T=T)
    rate = bare["simulated_seconds_per_wall_second"]
    return {
        "floor_s": simulated_s / rate,
        "bare_rate": rate,
        "bare_wall_s": time.perf_counter() - t0,
    }


__all__ = ["FLOOR_MAX_STEPS", "FLOOR_MIN_STEPS", "FLOOR_RUNS", "FLOOR_SHARE", "chunk_floor"]
