"""Which runs of a sweep share one batch simulation (a chunk), and what varies inside it.

A batch (:func:`vcc_mj.scenario.make_runs`) varies per run the initial state, the gains, most
of the schedule's keys and, on the reduced model, the parameters; everything else (the
integrator and timestep, the control rate, ``simulation.T``, the tolerances, the schedule's kind
and guard thresholds, the plant's faults, the sensors) is one value per batch. Runs are grouped
by everything a batch cannot vary, and each group is dealt into the fewest chunks of at most
``chunk_size`` runs, round robin (run j of a group goes to chunk j mod k): every chunk samples the
whole grid, so chunks cost about the same (a 2-worker sweep ends with both busy) and none is a
block of starts that all stop early (a batch whose runs have stopped keeps paying the
controller's per-instant cost for a few runs). On MuJoCo the parameters are a group key too: a
chunk's model is compiled from its parameters exactly as a single run's is (per-run model
fields written into ``mujoco.batch`` agree with a compiled model only to about 1e-9, not bit for
bit), so that every row equals the single run of its point. Noisy sensors draw one stream per
batch: such runs go one per chunk.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..config import Config

#: schedule keys one batch cannot vary: the kind (one supervisor's segments), the joint-speed
#: bound (one controller) and the guard thresholds (one GuardLimits)
SCHEDULE_PER_BATCH = ("kind", "u_limit", "H_tol", "F_tol")


@dataclass(frozen=True)
class Chunk:
    """Runs ``runs`` (indices into the sweep's points) as one batch of ``cfg``.

    ``q0`` (B, 3); ``params``, ``gains``: the keys that differ inside the chunk, (B,) each;
    ``schedules``: each run's schedule section where some key differs, else None.
    """

    index: int
    runs: tuple[int, ...]
    cfg: dict[str, Any]
    q0: np.ndarray
    params: dict[str, np.ndarray]
    gains: dict[str, np.ndarray]
    schedules: list[dict[str, Any]] | None

    @property
    def B(self) -> int:
        return len(self.runs)


def group_key(cfg: Config, model: str) -> str:
    """Everything of ``cfg`` one batch holds fixed, as canonical JSON."""
    raw = dict(cfg.raw)  # shallow: the sections changed below are replaced, never edited
    raw.pop("description", None)
    raw["initial"] = {k: v for k, v in raw["initial"].items() if k not in cfg.coordinates}
    raw.pop("gains", None)
    raw["schedule"] = {k: v for k, v in raw["schedule"].items() if k in SCHEDULE_PER_BATCH}
    if model == "reduced":
        raw.pop("params", None)
        raw.pop("video", None)
        raw.pop("mujoco", None)  # the reduced model's batch reads only mujoco.u_max
        raw["u_max"] = cfg.mujoco["u_max"]
    return json.dumps(raw, sort_keys=True)


def _varying(dicts: list[dict[str, Any]]) -> list[str]:
    keys = sorted({k for d in dicts for k in d})
    return [k for k in keys if any(d.get(k) != dicts[0].get(k) for d in dicts)]


def plan_chunks(configs: list[Config], model: str, chunk_size: int) -> list[Chunk]:
    """The chunks of a sweep, in the order of the points' first appearance."""
    groups: dict[str, list[int]] = {}
    for i, cfg in enumerate(configs):
        groups.setdefault(group_key(cfg, model), []).append(i)
    chunks: list[Chunk] = []
    for members in groups.values():
        first = configs[members[0]]
        size = 1 if model == "mujoco" and first.sensors["noise_std"] > 0 else chunk_size
        k = -(-len(members) // size)  # ceil: the fewest chunks of at most `size` runs
        for c in range(k):
            runs = members[c::k]
            cfgs = [configs[i] for i in runs]
            gains = {
                k: np.array([c.gains[k] for c in cfgs], float)
                for k in _varying([c.gains for c in cfgs])
            }
            params = {}
            if model == "reduced":
                params = {
                    k: np.array([c.params[k] for c in cfgs], float)
                    for k in _varying([c.params for c in cfgs])
                }
            sch = [c.schedule for c in cfgs]
            chunks.append(
                Chunk(
                    index=len(chunks),
                    runs=tuple(runs),
                    cfg=first.to_dict(),
                    q0=np.array([c.q0() for c in cfgs], float),
                    params=params,
                    gains=gains,
                    schedules=sch if _varying(sch) else None,
                )
            )
    return chunks


__all__ = ["SCHEDULE_PER_BATCH", "Chunk", "group_key", "plan_chunks"]
