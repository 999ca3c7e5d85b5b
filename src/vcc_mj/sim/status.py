"""How a run ended (:class:`Status`) and why it stopped early (:class:`Reason`).

Both are ``StrEnum``: they compare equal to, and serialise as, their values (``"ok"``,
``"singular_P2"``, ...), which is what metrics.json and the CSVs carry.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

import numpy as np


class Status(StrEnum):
    """Outcome of a run."""

    #: ran to its end with the body angle and every joint within tolerance of the target
    CONVERGED = "converged"
    #: ran to its end, but some coordinate is not within tolerance (the reason says why)
    NOT_CONVERGED = "not_converged"
    #: stopped early by a guard or a plant fault
    FAILED = "failed"
    #: stopped by Ctrl-C or SIGTERM
    INTERRUPTED = "interrupted"

    @property
    def completed(self) -> bool:
        """The run reached its end (converged or not)."""
        return self in (Status.CONVERGED, Status.NOT_CONVERGED)


class Reason(StrEnum):
    """Why a run stopped before its end, or why it ended away from the target."""

    # ---- not converged
    #: the run's time ran out before the target was reached (e.g. the paper's fixed Ts)
    RUN_ENDED = "run_ended"
    #: the last stage 1 ended at its time limit (schedule.Ts_max), not at convergence
    STAGE_TIMED_OUT = "stage_timed_out"
    #: the cycles schedule used its schedule.max_cycles
    CYCLES_EXHAUSTED = "cycles_exhausted"
    #: another cycle would not have fitted in the time left
    NO_TIME_LEFT = "no_time_left"
    #: the robot carries angular momentum: no posture can be held (the body keeps turning)
    ANGULAR_MOMENTUM = "angular_momentum"
    #: the schedule stopped making progress before the end of the run: from some instant on
    #: it held a posture off the target without another try (the message says when, with
    #: the error then, and why it did not try again)
    STALLED = "stalled"
    # ---- failed
    #: stage 1 reached a singularity of R1 before convergence (the paper's P2, D = 0)
    SINGULAR_P2 = "singular_P2"
    #: the state or the input stopped being finite
    NON_FINITE = "non_finite"
    #: the reference ODE integrator could not continue: the step it needs fell below DOP853's
    #: floor (ten spacings of floating-point numbers at t), e.g. at a finite-time blow-up
    INTEGRATION_FAILED = "integration_failed"
    #: MuJoCo raised a warning (bad qacc, ...)
    MUJOCO_WARNING = "mujoco_warning"
    #: the joints moved faster than the clamped servos allow: numerical instability
    UNSTABLE = "unstable"
    #: the batch integrator's step fell below its minimum, or the step budget ran out
    STEP_COLLAPSED = "step_collapsed"
    #: the input grew beyond the batch's cap (e.g. lambda2 < lambda1, P1)
    DIVERGED = "diverged"
    #: a hopping robot's body or leg touched the ground, or its foot slipped beyond its bound
    FELL = "fell"
    #: Ctrl-C or SIGTERM
    INTERRUPTED = "interrupted"


def num(v: Any) -> float | str:
    """A JSON-safe number: NaN/Inf become strings rather than invalid JSON."""
    x = float(v)
    return x if np.isfinite(x) else repr(x)


def format_state(coords: tuple[str, ...], q: np.ndarray) -> str:
    """``c1 = v1, c2 = v2, ...`` of a state, for messages."""
    return ", ".join(f"{c} = {float(v):.6g}" for c, v in zip(coords, np.asarray(q), strict=True))


@dataclass
class Trip:
    """Why and where a run had to stop.

    Attributes
    ----------
    reason
        machine-readable tag.
    message
        one-paragraph explanation for the user, with time and state.
    t, q, stage
        where it happened [s], the state, the stage.
    coordinates
        names of q.
    details
        numbers behind the message (margins, thresholds, side of the start, ...).
    """

    reason: Reason
    message: str
    t: float
    q: np.ndarray
    stage: int
    coordinates: tuple[str, ...] = ()
    details: dict[str, Any] = field(default_factory=dict)
    status: Status = Status.FAILED

    def event(self) -> dict[str, Any]:
        """The entry for a result's ``events`` (and metrics.json)."""
        if self.status == Status.INTERRUPTED:
            return {"kind": "interrupted", "t": float(self.t), "message": self.message}
        names = self.coordinates or tuple(f"q{i + 1}" for i in range(len(self.q)))
        return {
            "kind": "failure",
            "reason": str(self.reason),
            "t": float(self.t),
            "stage": int(self.stage),
            "state": {c: num(v) for c, v in zip(names, np.asarray(self.q, float), strict=True)},
            **self.details,
        }


__all__ = ["Reason", "Status", "Trip", "format_state", "num"]
