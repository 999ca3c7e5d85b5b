"""Random start/target pairs of a robot with any number of actuated joints, global schedule.

Each pair draws every joint angle and both body angles uniformly from [-pi, pi) (a seeded
generator: the same seed gives the same pairs) and runs the config's scenario from the start to
the target on MuJoCo (``mujoco.batch``, one run per pair: the target is the model's, so pairs do
not share a batch), stopped once it holds the target within the config's tolerance. A pair meets
the bar when its run ends ``converged`` (every joint and theta, wrapped, within the tolerance)
with a relative angular-momentum drift of at most ``--drift`` (1e-5).

    vcc-mj study n_joints --pairs 20 --seed 7        # configs/three_joint_space_robot.yaml
"""

from __future__ import annotations

import argparse
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..config import Config, load_config, validate

#: the config these pairs are drawn for by default
CONFIG = "three_joint_space_robot"
#: largest relative momentum drift a pair may have (the bar of docs/global.md's maps)
DRIFT_MAX = 1e-5


@dataclass(frozen=True)
class PairResult:
    """One pair's run.

    Attributes
    ----------
    q0, qr
        start and target, in the system's coordinates [rad].
    status, reason
        how the run ended.
    theta_error, joint_error
        |theta - theta_r| (wrapped) and the largest joint error (wrapped) at the end [rad].
    drift
        relative angular-momentum drift (max |L| / max base share).
    converged_time
        when the run first held its target within tolerance [s] (NaN: never).
    cycles
        plans the schedule made (the first and the corrections).
    wall_s
        wall time of the run [s].
    """

    q0: tuple[float, ...]
    qr: tuple[float, ...]
    status: str
    reason: str
    theta_error: float
    joint_error: float
    drift: float
    converged_time: float
    cycles: int
    wall_s: float

    def met(self, drift_max: float = DRIFT_MAX) -> bool:
        """Converged within the tolerance and within the drift bound."""
        return self.status == "converged" and self.drift <= drift_max


def random_pairs(n_q: int, count: int, seed: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """``count`` (start, target) pairs of n_q coordinates, each uniform in [-pi, pi) [rad]."""
    rng = np.random.default_rng(seed)
    return [
        (rng.uniform(-math.pi, math.pi, n_q), rng.uniform(-math.pi, math.pi, n_q))
        for _ in range(count)
    ]


def with_pair(cfg: Config, q0: np.ndarray, qr: np.ndarray) -> Config:
    """``cfg`` with its ``initial`` and ``target`` set to q0 and qr (validated again)."""
    raw = cfg.to_dict()
    raw["initial"] = {k: float(v) for k, v in zip(cfg.coordinates, q0, strict=True)}
    raw["target"] = {k: float(v) for k, v in zip(cfg.coordinates, qr, strict=True)}
    return validate(raw)


def run_pair(cfg: Config, q0: np.ndarray, qr: np.ndarray, *, nthread: int = 1) -> PairResult:
    """One pair on MuJoCo, stopped once it holds the target within the config's tolerance."""
    from ..simulation import simulate_batch_mujoco

    c = with_pair(cfg, q0, qr)
    tol = c.tolerance
    wall = time.perf_counter()
    res = simulate_batch_mujoco(
        c, nthread=nthread, stop_when_converged=(float(tol["theta"]), float(tol["joints"]))
    )
    wall = time.perf_counter() - wall
    err = np.abs(res.error[0])
    return PairResult(
        q0=tuple(float(v) for v in q0),
        qr=tuple(float(v) for v in qr),
        status=str(res.status_names()[0]),
        reason=str(res.reason_names()[0]),
        theta_error=float(err[-1]),
        joint_error=float(np.max(err[:-1])),
        drift=float(res.extra["relative_momentum_drift"][0]),
        converged_time=float(res.converged_time[0]),
        cycles=int(res.cycles[0]),
        wall_s=wall,
    )


def table(results: Sequence[PairResult]) -> str:
    """The pairs as a Markdown table, and a line with the totals."""
    lines = [
        "| pair | start (joints, theta) [rad] | target [rad] | status | theta error [rad] "
        "| joint error [rad] | momentum drift | plans | time to converge [s] |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for i, r in enumerate(results):

        def fmt(v: Sequence[float]) -> str:
            return "(" + ", ".join(f"{x:+.2f}" for x in v) + ")"

        status = r.status + (f" ({r.reason})" if r.reason else "")
        lines.append(
            f"| {i} | {fmt(r.q0)} | {fmt(r.qr)} | {status} | {r.theta_error:.2g} "
            f"| {r.joint_error:.2g} | {r.drift:.2g} | {r.cycles} | {r.converged_time:.2f} |"
        )
    met = sum(r.met() for r in results)
    worst_theta = max((r.theta_error for r in results), default=math.nan)
    worst_drift = max((r.drift for r in results), default=math.nan)
    lines.append("")
    lines.append(
        f"{met} of {len(results)} pairs converged within the tolerance with a relative momentum "
        f"drift <= {DRIFT_MAX:g}; largest theta error {worst_theta:.2g} rad, largest drift "
        f"{worst_drift:.2g}."
    )
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``--pairs`` random pairs of ``--config`` and print their table."""
    ap = argparse.ArgumentParser(prog="vcc-mj study n_joints", description=__doc__.split("\n")[0])
    ap.add_argument("--config", default=CONFIG, help="config name or path")
    ap.add_argument("--pairs", type=int, default=20, help="random start/target pairs")
    ap.add_argument("--seed", type=int, default=7, help="seed of the pairs")
    args = ap.parse_args(argv)
    cfg = load_config(args.config)
    n_q = len(cfg.q0())
    out: list[PairResult] = []
    for q0, qr in random_pairs(n_q, args.pairs, args.seed):
        out.append(run_pair(cfg, q0, qr))
        print(f"pair {len(out) - 1}: {out[-1].status}, {out[-1].wall_s:.1f} s", flush=True)
    print(table(out))
    return 0 if all(r.met() for r in out) else 1


__all__ = ["CONFIG", "DRIFT_MAX", "PairResult", "main", "random_pairs", "run_pair", "table"]
