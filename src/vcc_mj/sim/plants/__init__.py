"""Plants: what moves the runs between two supervised instants.

Every plant has the interface :class:`Plant`; :func:`vcc_mj.sim.loop.run` drives any of them
with one :class:`~vcc_mj.sim.supervisor.Supervisor`.

* :class:`~vcc_mj.sim.plants.reduced.RK4Plant`: the reduced model q_dot = B(q) u(q), vectorised
  fixed-step RK4 for batches;
* :class:`~vcc_mj.sim.plants.reduced.ReferencePlant`: the same model on scipy's DOP853 with root
  finding of the schedule's and the P2 guard's events -- the reference integrator of single runs;
* :class:`~vcc_mj.sim.plants.mujoco.MujocoPlant`: the multibody model on velocity servos, on one
  ``MjData`` or on ``mujoco.batch.Batch``, with the same read-outs for both.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from ..supervisor import Supervisor


class Plant(Protocol):
    """What :func:`vcc_mj.sim.loop.run` needs of a plant of B runs."""

    def reset(self, sup: Supervisor) -> None:
        """Put every run at its initial state ``sup.runs.q0`` (the supervisor has started)."""
        ...

    def state(self) -> tuple[np.ndarray, np.ndarray]:
        """Time of each run (B,) [s] and its state q (B, 3), as the controller measures it."""
        ...

    def apply(self, u: np.ndarray, sup: Supervisor) -> None:
        """Hand the inputs u (B, 2) of this instant to the runs that are still active."""
        ...

    def at_end(self) -> np.ndarray:
        """Which runs have reached the end of the simulated time, (B,) bool."""
        ...

    def step(self, sup: Supervisor) -> None:
        """Advance the active runs to their next supervised instant; faults go to ``sup.fail``."""
        ...


__all__ = ["Plant"]
