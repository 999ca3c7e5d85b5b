"""The schedule a :class:`~vcc_mj.core.schedules.ScheduleSpec` asks for, of any kind: fixed,
event, cycles (:mod:`vcc_mj.core.schedules`) or global (:mod:`vcc_mj.core.reorient`, which
builds on the cycles schedule), optionally after a departure."""

from __future__ import annotations

from .control import VCCController
from .reorient import GlobalSchedule
from .schedules import (
    CyclesSchedule,
    DepartureFirst,
    EventSchedule,
    FixedSchedule,
    Schedule,
    ScheduleSpec,
)


def make_schedule(spec: ScheduleSpec, T: float, controller: VCCController) -> Schedule:
    """The schedule ``spec`` asks for, for one run of length T [s] with ``controller``.

    Each run needs its own schedule object (the cycles schedule counts its cycles).
    """
    common = {
        "H_tol": spec.H_tol,
        "F_tol": spec.F_tol,
        "Ts_max": spec.Ts_max,
        "lambda2_stage1": spec.lambda2_stage1,
        "N_excursion_max": spec.N_excursion_max,
        "F_growth_max": spec.F_growth_max,
    }
    schedule: Schedule
    if spec.kind == "fixed":
        schedule = FixedSchedule(spec.Ts, T)
    elif spec.kind == "event":
        schedule = EventSchedule(controller, T, **common)
    elif spec.kind == "cycles":  # departs by itself
        return CyclesSchedule(
            controller,
            T,
            N_tol=spec.N_tol,
            theta_tol=spec.theta_tol,
            max_cycles=spec.max_cycles,
            departure=spec.departure,
            loop_size=spec.loop_size,
            loop_max_travel=spec.loop_max_travel,
            loop_shrink=spec.loop_shrink,
            **common,
        )
    elif spec.kind == "global":
        size = 0.6 if spec.loop_size is None else spec.loop_size
        return GlobalSchedule(
            controller,
            T,
            theta_tol=spec.theta_tol,
            max_cycles=spec.max_cycles,
            move_tol=spec.move_tol,
            final_tol=spec.N_tol,
            sizes=(0.5 * size, size, 2.0 * size, 4.0 * size),
            max_turns=spec.max_turns,
        )
    else:
        raise ValueError(f"schedule kind {spec.kind!r}: choose fixed, event, cycles or global")
    if spec.depart:
        schedule = DepartureFirst(schedule, controller, size=spec.departure, H_tol=spec.H_tol, T=T)
    return schedule


__all__ = ["make_schedule"]
