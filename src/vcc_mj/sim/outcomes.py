"""How a run ended and why, in words: the statuses and reasons of the supervisor's runs, and
the text for a run that ended short of its target. :class:`Outcomes` is that part of
:class:`~vcc_mj.sim.supervisor.Supervisor`."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..core.schedules import CyclesSchedule, FixedSchedule
from .status import Reason, Status


class Outcomes:
    """Statuses, reasons and messages of :class:`~vcc_mj.sim.supervisor.Supervisor`'s runs."""

    def outcome(self, i: int) -> tuple[Status | None, Reason | None, str | None]:
        """(status, reason, message) of run i; status None while it is still going."""
        trip = self.trips[i]
        if trip is not None:
            return trip.status, trip.reason, trip.message
        return self.outcomes[i] or (None, None, None)

    @property
    def status(self) -> list[Status | None]:
        return [self.outcome(i)[0] for i in range(self.B)]

    @property
    def reason(self) -> list[Reason | None]:
        return [self.outcome(i)[1] for i in range(self.B)]

    def conclude(self, q: np.ndarray) -> None:
        """Judge the runs that reached their end (no trip) at their final states q (B, 3):
        converged if every coordinate is within :attr:`tolerance`, otherwise not converged with
        the reason the schedule or the plant gives."""
        err = self.errors(np.asarray(q, float))
        tol = self.tolerance
        theta_name = self.coordinates[-1]
        for i in range(self.B):
            if self.trips[i] is not None:
                continue
            e_th = abs(float(err[i, -1]))
            e_j = np.abs(err[i, :-1])
            if tol.within(err[i]):
                self.outcomes[i] = (Status.CONVERGED, None, None)
                continue
            worst = int(np.argmax(e_j))
            off = (
                f"|{theta_name} - {theta_name}_r| = {e_th:.3g} (tolerance.theta = {tol.theta:g})"
                if e_th > tol.theta
                else f"|{self.coordinates[worst]} - target| = {e_j[worst]:.3g} "
                f"(tolerance.joints = {tol.joints:g})"
            )
            reason, why = self._why_not(i)
            self.outcomes[i] = (Status.NOT_CONVERGED, reason, f"not converged: {off}; {why}")

    def _why_not(self, i: int) -> tuple[Reason, str]:
        L0 = self.runs.L0
        if L0 is not None and L0[i] != 0:
            return Reason.ANGULAR_MOMENTUM, (
                f"the robot carries angular momentum {L0[i]:.3g} kg m^2/s about its centre of "
                "mass: no joint motion holds a posture, the body keeps turning"
            )
        if self.stage1_timed_out[i]:
            return Reason.STAGE_TIMED_OUT, (
                "the last stage 1 ended at its time limit (schedule.Ts_max), not at "
                "convergence (|H| <= H_tol and |F - F0| <= F_tol)"
            )
        sched = self.schedules[i]
        if isinstance(sched, CyclesSchedule) and sched.log and not sched.log[-1]["another_cycle"]:
            last = sched.log[-1]
            if sched.cycles >= sched.max_cycles:
                return Reason.CYCLES_EXHAUSTED, (
                    f"the schedule ran its schedule.max_cycles = {sched.max_cycles} cycles"
                )
            if not last["time_left"]:
                took = last["t"] - sched.log[-2]["t"] if len(sched.log) > 1 else last["t"]
                return Reason.NO_TIME_LEFT, (
                    f"at t = {last['t']:.4g} s (|{self.coordinates[-1]} - "
                    f"{self.coordinates[-1]}_r| = {abs(last['theta_error']):.3g} rad then) another "
                    f"VCC cycle, the last of which took {took:.3g} s, would not have fitted in "
                    f"the {self.T - last['t']:.3g} s left of simulation.T = {self.T:g} s"
                )
            if abs(last["theta_error"]) > sched.theta_tol:
                return Reason.STALLED, self._stalled(sched, last)
        if isinstance(sched, FixedSchedule) and np.isfinite(self.switch_time[i]):
            return Reason.RUN_ENDED, (
                f"the fixed switch at t = {self.switch_time[i]:.4g} s (schedule.Ts) left "
                f"|H| = {abs(self.H_switch[i]):.3g} and |F - F0| = {abs(self.F_switch[i]):.3g}, "
                "which stage 2 carries into the final posture (the paper's problem P3); "
                "schedule.kind: event or cycles switches on the state instead"
            )
        return Reason.RUN_ENDED, (
            f"the run ended at simulation.T = {self.T:g} s before the target was reached"
        )

    def _stalled(self, sched: CyclesSchedule, last: dict[str, Any]) -> str:
        """Why a cycles (or global) schedule stopped trying while the body angle was off."""
        if last.get("no_loop"):
            why = (
                "no loop of the joints fits: on both sides of the target the loop's N leg "
                "would bring stage 1 near a P2 singular curve, or it would not reduce the "
                f"error within schedule.loop_max_travel = {sched.loop_max_travel:g}"
            )
        elif "plan" in last:  # the global schedule's planned legs
            why = (
                f"the planner found no plan of joint legs within schedule.max_turns = "
                f"{getattr(sched, 'max_turns', math.nan)} that reduces the error"
            )
        else:
            why = "the schedule found no further cycle to run"
        if "plan" not in last:
            why += "; schedule.kind: global (docs/global.md) plans any start to any target"
        return (
            f"the run stalled at t = {last['t']:.4g} s with |{self.coordinates[-1]} - "
            f"{self.coordinates[-1]}_r| = {abs(last['theta_error']):.3g} rad and held that "
            f"posture for the remaining {self.T - last['t']:.3g} s of simulation.T = "
            f"{self.T:g} s: {why}"
        )


__all__ = ["Outcomes"]
