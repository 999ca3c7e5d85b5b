"""Stage schedules: when VCC leaves stage 1 for stage 2 (and, for repeated cycles, returns).

The paper switches at a fixed time Ts (problem P3). A schedule is a small state machine over
:class:`Segment` objects, evaluated the same way by the reduced-model integrator (which ends a
segment on its ``event`` by root finding) and by the MuJoCo loop (which checks it at every control
instant), so both models follow the same logic.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .vcc import STAGE_1, STAGE_2, VCCController


@dataclass(frozen=True)
class Segment:
    """One stretch of constant stage.

    Attributes
    ----------
    stage
        0 departure, 1 or 2.
    t_end
        the latest time the segment lasts to [s].
    event
        optional continuous function of q; the segment ends early where it reaches 0 from above.
    H_ref
        H target of a departure stage.
    lambda2
        stage-1 lambda2 override (None: the config's gain).
    """

    stage: int
    t_end: float
    event: Callable[[np.ndarray], float] | None = None
    H_ref: float = 0.0
    lambda2: float | None = None


class Schedule:
    """Base schedule: ``start`` gives the first segment, ``advance`` the next (or None: hold)."""

    def start(self, t0: float, q0: np.ndarray) -> Segment:
        raise NotImplementedError

    def advance(self, t: float, q: np.ndarray, seg: Segment) -> Segment | None:
        raise NotImplementedError


class FixedSchedule(Schedule):
    """The paper's schedule: stage 1 on [0, Ts), stage 2 on [Ts, T]."""

    def __init__(self, Ts: float, T: float) -> None:
        self.Ts, self.T = float(Ts), float(T)

    def start(self, t0: float, q0: np.ndarray) -> Segment:
        return Segment(STAGE_1, self.Ts)

    def advance(self, t: float, q: np.ndarray, seg: Segment) -> Segment | None:
        if seg.stage == STAGE_1:
            return Segment(STAGE_2, self.T)
        return None


_FACTORIES: dict[str, Callable[[dict, float, VCCController], Schedule]] = {
    "fixed": lambda sch, T, ctl: FixedSchedule(sch["Ts"], T),
}


def register_schedule(kind: str, factory: Callable[[dict, float, VCCController], Schedule]) -> None:
    """Make ``schedule.kind: KIND`` available (used by :mod:`vcc_mj.schedules_extra`)."""
    _FACTORIES[kind] = factory


def make_schedule(schedule_cfg: dict, T: float, controller: VCCController) -> Schedule:
    """The schedule a config asks for."""
    from . import adaptive_schedule  # noqa: F401  (registers kinds "event" and "cycles")

    if schedule_cfg.get("u_limit") is not None:  # joint-speed bound: vcc.scale_to_limit
        controller.u_limit = float(schedule_cfg["u_limit"])
    kind = schedule_cfg.get("kind", "fixed")
    if kind not in _FACTORIES:
        raise NotImplementedError(f"schedule.kind = {kind!r} is not implemented yet")
    schedule = _FACTORIES[kind](schedule_cfg, T, controller)
    if schedule_cfg.get("depart", False) and kind != "cycles":  # cycles departs by itself
        # stage 0 first if H(q0) = 0 (vcc_mj.departure)
        from .departure import DepartureSchedule

        schedule = DepartureSchedule(
            schedule, controller, size=schedule_cfg["departure"], H_tol=schedule_cfg["H_tol"]
        )
    return schedule
