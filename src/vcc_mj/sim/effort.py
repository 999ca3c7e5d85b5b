"""What a run costs, whatever controller drove it: a :class:`~vcc_mj.sim.loop.Recorder` that
integrates joint path length and input energy and finds when the run entered its tolerance for
good, on the samples of the closed loop (every RK4 step, every MuJoCo control instant).

* joint path length  int |phi_dot| dt = sum |phi(k+1) - phi(k)| over the actuated joints
  (Euclidean in the joint plane; for the hopping robot metres and radians together);
* input energy       int |u|^2 dt = sum |u(k)|^2 (t(k+1) - t(k)), u held over each step as the
  sampled plants hold it;
* time to converge   the first sample after which every later sample has |theta - theta_r| and
  every joint within tolerance (NaN if the last sample is outside).

The peak joint speed is the plants' own read-out (``BatchResult.peak_u`` on the reduced model,
where q_dot = u; MuJoCo's ``qvel`` in ``BatchResult.extra["peak_joint_speed"]``).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..core.stages import Segment
from .supervisor import Supervisor


class EffortRecorder:
    """Per-run sums over the samples of B runs (see the module docstring).

    Parameters
    ----------
    B
        number of runs.
    theta_tol, joint_tol
        the tolerance that decides the time to converge [rad; rad or m].
    keep
        also keep every sample (t, q, u) of each run, for figures.
    """

    def __init__(self, B: int, theta_tol: float, joint_tol: float, *, keep: bool = False) -> None:
        self.theta_tol, self.joint_tol = float(theta_tol), float(joint_tol)
        self.path_length = np.zeros(B)
        self.energy = np.zeros(B)
        self._t = np.full(B, np.nan)
        # the last sample's q and u, sized from the first sample (the system's n and m)
        self._q: np.ndarray | None = None
        self._u: np.ndarray | None = None
        self._B = B
        self._entered = np.full(B, np.nan)
        self.keep = keep
        self.samples: list[list[tuple[float, ...]]] = [[] for _ in range(B)]

    def switched(self, sup: Supervisor, plant: Any, changes: list[tuple[int, Segment]]) -> None:
        return None

    def sample(
        self, sup: Supervisor, plant: Any, idx: np.ndarray, u: np.ndarray, last: np.ndarray
    ) -> None:
        t, q = plant.state()
        ti, qi, ui = np.asarray(t, float)[idx], np.asarray(q, float)[idx], u[idx]
        if self._q is None or self._u is None:
            self._q = np.full((self._B, np.shape(q)[-1]), np.nan)
            self._u = np.zeros((self._B, np.shape(u)[-1]))
        dt = ti - self._t[idx]
        seen = np.isfinite(dt)
        dphi = qi[:, :-1] - self._q[idx, :-1]  # the actuated joints: all but the body angle
        step = np.where(seen, _norm(dphi), 0.0)
        self.path_length[idx] += step
        self.energy[idx] += np.where(seen, np.sum(self._u[idx] ** 2, axis=1) * dt, 0.0)
        err = sup.errors(qi)
        inside = (np.abs(err[:, -1]) <= self.theta_tol) & np.all(
            np.abs(err[:, :-1]) <= self.joint_tol, axis=1
        )
        entered = self._entered[idx]
        self._entered[idx] = np.where(inside, np.where(np.isnan(entered), ti, entered), np.nan)
        self._t[idx], self._q[idx], self._u[idx] = ti, qi, ui
        if self.keep:
            for j, i in enumerate(idx):
                self.samples[i].append((float(ti[j]), *qi[j].tolist(), *ui[j].tolist()))

    @property
    def time_to_converge(self) -> np.ndarray:
        """Per run [s]: when it entered the tolerance for the rest of its samples (NaN: it ended
        outside)."""
        return self._entered.copy()

    def trajectory(self, i: int) -> dict[str, np.ndarray]:
        """Run i's kept samples: ``t`` (n,), ``q`` (n, n_q), ``u`` (n, n_u)."""
        n_q = 0 if self._q is None else self._q.shape[1]
        n_u = 0 if self._u is None else self._u.shape[1]
        a = np.array(self.samples[i], float).reshape(-1, 1 + n_q + n_u)
        t, q, u = np.split(a, [1, 1 + n_q], axis=1)
        return {"t": t[:, 0], "q": q, "u": u}


def _norm(d: np.ndarray) -> np.ndarray:
    """Euclidean length of each row of d (runs, joints); np.hypot for two joints."""
    if d.shape[1] == 2:
        return np.hypot(d[:, 0], d[:, 1])
    return np.sqrt(np.sum(d * d, axis=1))


__all__ = ["EffortRecorder"]
