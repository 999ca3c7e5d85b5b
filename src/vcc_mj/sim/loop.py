"""The closed loop, for any plant, any controller and 1..N runs.

At every supervised instant of the plant::

    t, q = plant.state()
    sup.update(t, q)              # schedule: segments that are due advance
    u, det = sup.inputs(q)        # the controller of each run's segment
    sup.check(t, q, u, det)       # guards: tripped runs stop
    plant.apply(u, sup)           # set points of the runs still going
    ... record, stop the runs at their end ...
    plant.step(sup)               # to the next instant; plant faults stop runs too

Ctrl-C and SIGTERM (raised as KeyboardInterrupt, :mod:`vcc_mj.errors`) stop every run that is
still going with status ``interrupted``; what was simulated is kept.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

import numpy as np

from ..core.stages import Segment
from ..errors import interruption_name
from .arrays import any_true
from .plants import Plant
from .rest import Settling
from .supervisor import Supervisor, Tolerance


class Sensor(Protocol):
    """What the controller reads of the true state q (B, 3)."""

    def __call__(self, q: np.ndarray) -> np.ndarray: ...


class GaussianSensor:
    """Every coordinate plus independent Gaussian noise of standard deviation ``std``
    [rad or m], from a seeded generator (the same seed gives the same readings)."""

    def __init__(self, std: float, seed: int = 0) -> None:
        self.std = float(std)
        self.rng = np.random.default_rng(seed)

    def __call__(self, q: np.ndarray) -> np.ndarray:
        return q + self.rng.normal(0.0, self.std, q.shape)


class Recorder(Protocol):
    """Keeps samples of a run's trajectory (optional; studies keep only the summaries)."""

    def switched(self, sup: Supervisor, plant: Plant, changes: list[tuple[int, Segment]]) -> None:
        """Runs whose stage changed at this instant: sample the old stage's end."""
        ...

    def sample(
        self, sup: Supervisor, plant: Plant, idx: np.ndarray, u: np.ndarray, last: np.ndarray
    ) -> None:
        """Runs ``idx`` at this instant with inputs u (B, 2); ``last[j]``: run idx[j] stops
        here (sample it whether or not this is one of its sampling instants)."""
        ...


#: simulated seconds between two progress reports of a run or batch [s]
PROGRESS_EVERY = 0.1


def run(
    plant: Plant,
    sup: Supervisor,
    *,
    recorder: Recorder | None = None,
    measure: Callable[[np.ndarray], None] | None = None,
    sensor: Sensor | None = None,
    stop_when_converged: tuple[float, float] | None = None,
    progress: Callable[[float], None] | None = None,
    progress_every: float = PROGRESS_EVERY,
    settling: Settling | None = None,
) -> None:
    """Close the loop of ``plant`` under ``sup`` until every run has stopped.

    Parameters
    ----------
    plant
        what moves the runs (:mod:`vcc_mj.sim.plants`).
    sup
        the runs' supervisor; it holds every outcome when this returns.
    recorder
        keeps trajectory samples, if given.
    measure
        called with the indices of the active runs at every instant, before the guards (the
        MuJoCo plant's read-outs of momentum, centre of mass and joint speeds).
    sensor
        what the controller and the supervisor read of the true state (noise); None: the true
        state. The outcome is judged, and trajectories recorded, on the true state.
    stop_when_converged
        ``(theta_tol, joint_tol)``: a run that holds its final stage with the body angle within
        theta_tol and the joints within joint_tol stops (``sup.converged_time``).
    progress
        called with the simulated time [s] every ``progress_every`` seconds of it.
    settling
        records converged times and ends the runs at rest in their final segment
        (:class:`vcc_mj.sim.rest.Settling`; the plant then needs ``rates`` and
        ``skip_to_end``).
    """
    sup.start(0.0, sup.runs.q0)
    plant.reset(sup)
    # numpy's floating-point warnings are the guards' business (non-finite, P2), not the user's
    with np.errstate(all="ignore"):
        _close(
            plant,
            sup,
            recorder,
            measure,
            sensor,
            stop_when_converged,
            progress,
            progress_every,
            settling,
        )
    if settling is not None:
        settling.conclude(sup)


def _close(
    plant: Plant,
    sup: Supervisor,
    recorder: Recorder | None,
    measure: Callable[[np.ndarray], None] | None,
    sensor: Sensor | None,
    stop_when_converged: tuple[float, float] | None,
    progress: Callable[[float], None] | None,
    progress_every: float,
    settling: Settling | None = None,
) -> None:
    next_progress = 0.0
    stop_tol = None if stop_when_converged is None else Tolerance(*stop_when_converged)
    # runs that start at their target end at once (Supervisor.start), after one sample
    done_at_start: np.ndarray | None = sup.at_target_start.copy()
    if not any_true(done_at_start):
        done_at_start = None
    u: np.ndarray | None = None  # the last inputs applied
    try:
        if recorder is not None:
            _sample_stopped_at_start(sup, plant, recorder)
        while True:
            t, q = plant.state()
            if sensor is not None:
                q = sensor(q)
            live = sup.active_indices()  # a cached array the supervisor replaces, never changes
            if measure is not None:
                measure(live)
            changes = sup.update(t, q)
            if recorder is not None and changes:
                recorder.switched(sup, plant, changes)
            u, det = sup.inputs(q, quiet=True)  # run()'s np.errstate holds
            sup.check(t, q, u, det)
            idx = sup.active_indices()  # the runs still going (a new array once one stops)
            if recorder is not None and idx is not live:
                tripped = live[~sup.active[live]]
                if len(tripped):
                    recorder.sample(sup, plant, tripped, u, np.ones(len(tripped), bool))
            plant.apply(u, sup)
            if stop_tol is not None:
                done = idx[sup.converged_mask(plant.state()[1], idx, stop_tol)]
                sup.converged_time[done] = t[done]
                sup.finish(done)
                idx = sup.active_indices()
            if settling is not None:  # runs at rest leave: their state now is their end state
                done = settling.observe(plant, sup, t, plant.state()[1], u)
                if len(done):
                    if recorder is not None:
                        recorder.sample(sup, plant, done, u, np.ones(len(done), bool))
                    plant.skip_to_end(done)
                    sup.finish(done)
                    idx = sup.active_indices()
            # the runs that end here; only the active ones count, and the recorder is told
            # of those it samples (the active ones), so at_end[idx] = ends[idx]
            ends = plant.at_end()
            if done_at_start is not None:
                ends = ends | done_at_start
                done_at_start = None
            if recorder is not None:
                recorder.sample(sup, plant, idx, u, ends if len(idx) == len(ends) else ends[idx])
            if any_true(ends):
                at_end = sup.active & ends
                if any_true(at_end):
                    sup.finish(np.flatnonzero(at_end))
                    idx = sup.active_indices()
            if not len(idx):
                break
            if progress is not None:
                now = float(np.min(t[sup.active]))
                if now >= next_progress:
                    progress(now)
                    next_progress = now + progress_every
            plant.step(sup)
    except KeyboardInterrupt as exc:  # Ctrl-C / SIGTERM: keep what was simulated
        t, _ = plant.state()
        idx = sup.active_indices()
        if recorder is not None and u is not None and len(idx):
            # the trajectory's last sample is the instant the message names
            recorder.sample(sup, plant, idx, u, np.ones(len(idx), bool))
        sup.interrupt(t, interruption_name(exc))
    sup.conclude(plant.state()[1])


def _sample_stopped_at_start(sup: Supervisor, plant: Plant, recorder: Recorder) -> None:
    """The one sample of the runs that :meth:`Supervisor.start` stopped (a stage-1 start on a
    singular curve): the loop never sees them active, and their trajectory is their start,
    with the input the law commands there."""
    stopped = np.flatnonzero(~sup.active)
    if not len(stopped):
        return
    _, q = plant.state()
    u = np.zeros((sup.B, 2))
    for i in stopped:
        u[i] = sup.segment_input(int(i), q[i])
    recorder.sample(sup, plant, stopped, u, np.ones(len(stopped), bool))


__all__ = ["PROGRESS_EVERY", "GaussianSensor", "Recorder", "Sensor", "run"]
