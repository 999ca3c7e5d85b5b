"""VCC stages and the schedule segment: one stretch of the run with one control law."""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum
from typing import Any, Protocol

import numpy as np


class Stage(IntEnum):
    """The stage a run is in (an int, so trajectories store it as a number): VCC's 0, 1, 2 and
    the baselines' joint motions 3, 4 (:mod:`vcc_mj.core.baselines`)."""

    #: H -> H_ref with the zero dynamics held: the paper's departure when H(q0) = 0 (Sec. 2.3);
    #: with a segment's N_ref, N -> N_ref as well (a joint-space move, :mod:`vcc_mj.core.reorient`)
    DEPARTURE = 0
    #: H_dot = -lambda1 H, F_dot = -lambda2 (F - F0) (eqs. 14-16)
    STAGE1 = 1
    #: H_dot = -lambda1 H, N_dot = -lambda3 (N - N0) (eqs. 17-19)
    STAGE2 = 2
    #: baselines: the joints on a straight line to a point (steering, a rectangle's leg, holding)
    STEER = 3
    #: baselines: a period of sinusoidal joint inputs (a closed ellipse in the joint plane)
    SINUSOID = 4


class Event(Protocol):
    """A continuous function of the state that ends a segment where it reaches 0 from above."""

    def __call__(self, q: np.ndarray) -> np.ndarray | float:
        """Value at states q (..., 3): a float for one state, an array for a batch."""
        ...

    def key(self) -> tuple[Any, ...]:
        """What tells this event from another apart from the system it reads: runs of a batch
        whose events have equal keys share one evaluation."""
        ...

    def family(self) -> tuple[Any, ...]:
        """The key without the numbers that may differ from run to run: events of one family
        are evaluated as one (:meth:`stack`)."""
        ...

    def stack(self, events: list[Event]) -> Event:
        """One event of ``events`` (all of this family) whose value at their states, stacked
        (len(events), 3), is each event's value at its own state."""
        ...


class EventBase:
    """What an event without per-run numbers does as a batch: runs share one evaluation only
    where their keys are equal (family = key, a stack is the event itself)."""

    def key(self) -> tuple[Any, ...]:
        raise NotImplementedError

    def family(self) -> tuple[Any, ...]:
        return self.key()

    def stack(self, events: list[Event]) -> Event:
        return events[0]


@dataclass(frozen=True)
class Segment:
    """One stretch of constant stage.

    Attributes
    ----------
    stage
        which law runs.
    t_end
        the latest time the segment lasts to [s].
    event
        optional :class:`Event`; the segment ends early where it reaches 0 from above.
    H_ref
        H target of a departure stage [unit of H].
    lambda2
        stage-1 lambda2 override [1/s] (None: the configured gain).
    N_ref
        N target of a departure stage [unit of N] (None: N held, the paper's departure).
    leg
        which leg of a holonomy loop this segment is (1-4; None: a stage of the VCC law
        itself). A loop's N leg is stage 1 ended by its travel, not by convergence: its time
        limit says nothing about whether stage 1 converges.
    joint_refs
        references of every actuated joint [rad or m] of a joint-space move of a robot with
        more than two actuated joints (:class:`vcc_mj.core.reorient.JointController`); a batch
        of such moves holds one row per run. None: the move is given by H_ref and N_ref.
    """

    stage: Stage
    t_end: float
    event: Event | None = None
    H_ref: float = 0.0
    lambda2: float | None = None
    N_ref: float | None = None
    leg: int | None = None
    joint_refs: tuple[float, ...] | np.ndarray | None = None

    def control_key(self) -> tuple[int, float | None, float | str]:
        """What decides the control law: runs with equal keys share one input evaluation.

        Joint-space moves (a departure with ``N_ref``) share one key whatever their references:
        the supervisor evaluates them together with per-run H_ref and N_ref arrays."""
        if self.N_ref is not None or self.joint_refs is not None:
            return (int(self.stage), self.lambda2, "joint_refs")
        return (int(self.stage), self.lambda2, self.H_ref)


__all__ = ["Event", "EventBase", "Segment", "Stage"]
