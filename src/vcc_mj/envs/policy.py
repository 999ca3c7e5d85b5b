"""The VCC controller as a reference policy of the environments: ``policy(obs) -> action``.

It is the closed loop of ``vcc-mj run``, cut open at the plant: the same VCC law
(:class:`vcc_mj.core.control.VCCController`), the same schedule of the config (fixed, event,
cycles, the robust anti-windup and holonomy loops) and the same supervisor
(:class:`vcc_mj.sim.supervisor.Supervisor`) with the config's guards, designed on the
controller's model (the config's ``params``, the episode's start and target). Only the plant is
the environment's. A run the supervisor stops (a P2 singularity ahead, a non-finite input)
commands zero joint speed from then on (``policy.status`` says why).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from ..scenario import make_runs
from ..sim.supervisor import Supervisor
from ..simulation import supervisor
from .env import VCCEnv


class VCCPolicy:
    """VCC as a policy of a :class:`~vcc_mj.envs.env.VCCEnv` (possibly wrapped).

    Parameters
    ----------
    env
        the environment the policy acts in. Its time and episode count tell the schedule when
        an episode started (a reset starts the schedule again at the observed state).

    Examples
    --------
    >>> env = gymnasium.make("vcc_mj/SpaceRobotReorient-v0")  # doctest: +SKIP
    >>> policy = VCCPolicy(env)                                # doctest: +SKIP
    >>> obs, info = env.reset(seed=0)                          # doctest: +SKIP
    >>> obs, reward, terminated, truncated, info = env.step(policy(obs))  # doctest: +SKIP
    """

    def __init__(self, env: gym.Env) -> None:
        base = env.unwrapped
        if not isinstance(base, VCCEnv):
            raise TypeError(f"VCCPolicy needs a vcc_mj environment, got {type(base).__name__}")
        self.env = base
        self._episode = -1
        self._sup: Supervisor | None = None

    def _start(self, q: np.ndarray, t: float) -> Supervisor:
        cfg = self.env.episode_config  # the controller's model: params, start, target
        runs = make_runs(cfg, q0=q[None], T=self.env.time_limit)
        sup = supervisor(cfg, runs, "mujoco")
        sup.start(t, q[None])
        self._episode = self.env.episode
        return sup

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        """Joint-speed set points (2,) for the observation ``obs`` of the environment."""
        env = self.env
        q = np.asarray(obs, float)[:3].copy()
        t = np.array([env.time])
        if self._sup is None or self._episode != env.episode:
            self._sup = self._start(q, float(t[0]))
        sup = self._sup
        if not sup.active[0]:
            return np.zeros(2)
        qb = q[None]
        with np.errstate(all="ignore"):
            sup.update(t, qb)
            u, det = sup.inputs(qb)
            sup.check(t, qb, u, det)
        if not sup.active[0]:
            return np.zeros(2)
        return np.clip(u[0], -env.u_max, env.u_max)

    def verdict(self, obs: np.ndarray) -> tuple[str, str | None, str | None]:
        """(status, reason, message) that ``vcc-mj run`` would give a run ending at ``obs``:
        ``converged``, or ``not_converged`` with the schedule's reason (e.g. ``no_time_left``,
        ``cycles_exhausted``), or ``failed`` with the guard's. Call it once, at the end."""
        sup = self._sup
        if sup is None:
            raise RuntimeError("the policy has not acted yet")
        sup.conclude(np.asarray(obs, float)[None, :3])
        status, reason, message = sup.outcome(0)
        return str(status), None if reason is None else str(reason), message

    @property
    def status(self) -> dict[str, Any]:
        """The supervisor's view of the episode: stage, whether it stopped the run and why."""
        sup = self._sup
        if sup is None:
            return {"stage": None, "active": None, "reason": None, "message": None}
        trip = sup.trips[0]
        return {
            "stage": int(sup.stage[0]),
            "active": bool(sup.active[0]),
            "reason": None if trip is None else str(trip.reason),
            "message": None if trip is None else trip.message,
        }


__all__ = ["VCCPolicy"]
