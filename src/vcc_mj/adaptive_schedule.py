"""Schedules that switch on the state instead of the clock: ``kind: event`` and ``kind: cycles``.

The paper leaves stage 1 at a fixed time Ts (problem P3): too early and H, F - F0 are not yet
small, so stage 2 -- which keeps F invariant only on H = 0 -- carries the residual into the final
body angle; too late and the zero dynamics N (an integrator) has drifted far, which stage 2 must
undo. Both kinds here end stage 1 on the *state* it was built to reach:

``event``
    stage 1 until |H| <= ``H_tol`` and |F - F0| <= ``F_tol`` (at most ``Ts_max`` seconds), then
    stage 2 to the end of the run.
``cycles``
    the event schedule, repeated. Stage 2 of a cycle ends once |H| <= ``H_tol`` and
    |N - N0| <= ``N_tol``, i.e. at the target up to the body angle. If the body angle is within
    ``theta_tol`` the run holds stage 2 to its end; otherwise (up to ``max_cycles`` cycles) the
    robot leaves H = 0 with the short departure motion the paper asks for when H(q0) = 0
    (stage 0: H -> H_ref = +-``departure`` with N held) and runs stages 1 and 2 again. A start
    on the constraint (|H(q0)| <= ``H_tol``) begins with that departure too.

Both kinds may use a stage-1 gain ``lambda2_stage1`` (> lambda1, P1) and a joint-speed bound
``u_limit`` (:func:`vcc_mj.vcc.scale_to_limit`, set on the controller by
:func:`vcc_mj.schedule.make_schedule`): the law then moves along its own path, only slower where
it would be faster than the actuators allow, so the state where an event fires is the same.

The event functions are small frozen dataclasses that broadcast over a batch of states: the batch
simulators (:mod:`vcc_mj.batch_reduced`, :mod:`vcc_mj.batch_mujoco`) group runs by ``key()`` and
evaluate one event for the whole group, on the batch's own (array-parameter) system
(``dataclasses.replace(event, system=...)``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .errors import ConfigError
from .result import wrap_angle
from .schedule import Schedule, Segment, register_schedule
from .systems.base import ReducedSystem
from .vcc import STAGE_1, STAGE_2, STAGE_DEPARTURE, VCCController

#: A departure ends when |H| reaches this fraction of |H_ref| (an exponential approach never ends).
DEPART_FRACTION = 0.9
#: ... or after this many time constants 1/lambda1 (ln 10 = 2.3 suffice in the reduced model).
DEPART_MAX_TIME_CONSTANTS = 10.0


# ----------------------------------------------------------------------------------------------
# event functions: continuous in q, positive while the stage must go on, <= 0 once it may end
def _scalar_or_array(v: np.ndarray) -> np.ndarray | float:
    # one state gives a float (the reduced simulator's root finder), a batch an array
    return float(v) if np.ndim(v) == 0 else v


@dataclass(frozen=True, eq=False)
class _NearManifold:
    """max(|H|/H_tol, second(q)) - 1, the second term being a subclass's scaled distance."""

    system: ReducedSystem
    H_tol: float

    def _second(self, q: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def __call__(self, q: np.ndarray) -> np.ndarray | float:
        h = np.abs(self.system.H(q)) / self.H_tol
        return _scalar_or_array(np.maximum(h, self._second(q)) - 1.0)


@dataclass(frozen=True, eq=False)
class Stage1Converged(_NearManifold):
    """max(|H|/H_tol, |F - F0|/F_tol) - 1: stage 1 has reached its invariant manifold."""

    F_tol: float

    def _second(self, q: np.ndarray) -> np.ndarray:
        return np.abs(self.system.F(q) - self.system.F0) / self.F_tol

    def key(self) -> tuple[Any, ...]:
        """What tells this event from another, apart from the system it reads."""
        return ("stage1", self.H_tol, self.F_tol)


@dataclass(frozen=True, eq=False)
class AtTarget(_NearManifold):
    """max(|H|/H_tol, |N - N0|/N_tol) - 1: stage 2 has brought every joint to its target."""

    N_tol: float

    def _second(self, q: np.ndarray) -> np.ndarray:
        return np.abs(self.system.N(q) - self.system.N0) / self.N_tol

    def key(self) -> tuple[Any, ...]:
        """What tells this event from another, apart from the system it reads."""
        return ("target", self.H_tol, self.N_tol)


@dataclass(frozen=True, eq=False)
class Departed:
    """level - |H|: the departure has moved H to ``level`` = DEPART_FRACTION |H_ref|."""

    system: ReducedSystem
    level: float

    def __call__(self, q: np.ndarray) -> np.ndarray | float:
        return _scalar_or_array(self.level - np.abs(self.system.H(q)))

    def key(self) -> tuple[Any, ...]:
        """What tells this event from another, apart from the system it reads."""
        return ("departed", self.level)


def body_angle_error(system: ReducedSystem, q: np.ndarray) -> np.ndarray | float:
    """Error of the last coordinate (theta; q3 of the chained form), wrapped if it is an angle."""
    e = np.asarray(q, float)[..., -1] - system.qr[-1]
    if system.coordinates[-1] in system.angles:
        e = wrap_angle(e)
    return _scalar_or_array(e)


# ----------------------------------------------------------------------------------------------
class EventSchedule(Schedule):
    """Stage 1 until :class:`Stage1Converged` fires (at most ``Ts_max``), then stage 2 to ``T``.

    Parameters
    ----------
    controller
        the run's controller (its system gives H, F, N).
    T
        length of the run [s].
    H_tol, F_tol
        stage 1 ends once |H| <= H_tol and |F - F0| <= F_tol.
    Ts_max
        longest stage 1 [s] (None: up to T).
    lambda2_stage1
        stage-1 lambda2 (None: the config's gain).
    """

    def __init__(
        self,
        controller: VCCController,
        T: float,
        *,
        H_tol: float,
        F_tol: float,
        Ts_max: float | None = None,
        lambda2_stage1: float | None = None,
    ) -> None:
        self.controller = controller
        self.T = float(T)
        self.Ts_max = self.T if Ts_max is None else float(Ts_max)
        self.lambda2_stage1 = lambda2_stage1
        self.stage1_event = Stage1Converged(controller.system, float(H_tol), float(F_tol))

    def stage1(self, t: float) -> Segment:
        return Segment(
            STAGE_1, min(t + self.Ts_max, self.T), self.stage1_event, lambda2=self.lambda2_stage1
        )

    def start(self, t0: float, q0: np.ndarray) -> Segment:
        return self.stage1(t0)

    def advance(self, t: float, q: np.ndarray, seg: Segment) -> Segment | None:
        if seg.stage == STAGE_1:
            return Segment(STAGE_2, self.T)
        return None


class CyclesSchedule(EventSchedule):
    """Repeated VCC cycles (departure, stage 1, stage 2) until |theta - theta_r| <= theta_tol.

    Parameters
    ----------
    controller, T, H_tol, F_tol, Ts_max, lambda2_stage1
        as :class:`EventSchedule`.
    N_tol
        stage 2 of a cycle ends once |H| <= H_tol and |N - N0| <= N_tol.
    theta_tol
        body-angle error [rad] that ends the cycling.
    max_cycles
        most stage-1/stage-2 cycles; another cycle also needs at least as much time left in the
        run as the last one took (a cycle cut off at T would end away from the target).
    departure
        |H_ref| of the departure motion [unit of H]; its sign is the side of the constraint with
        the larger P2 margin (:func:`vcc_mj.departure.departure_direction`).

    Attributes
    ----------
    cycles
        stage-1 starts so far.
    log
        one dict per finished stage 2: time, body-angle error, whether another cycle follows.
    """

    def __init__(
        self,
        controller: VCCController,
        T: float,
        *,
        H_tol: float,
        F_tol: float,
        N_tol: float,
        theta_tol: float,
        max_cycles: int,
        departure: float,
        Ts_max: float | None = None,
        lambda2_stage1: float | None = None,
    ) -> None:
        super().__init__(
            controller, T, H_tol=H_tol, F_tol=F_tol, Ts_max=Ts_max, lambda2_stage1=lambda2_stage1
        )
        self.H_tol = float(H_tol)
        self.theta_tol = float(theta_tol)
        self.max_cycles = int(max_cycles)
        self.departure = float(departure)
        self.target_event = AtTarget(controller.system, float(H_tol), float(N_tol))
        self.departed_event = Departed(controller.system, DEPART_FRACTION * self.departure)
        self.cycles = 0
        self.log: list[dict[str, float | bool]] = []

    def _depart(self, t: float, q: np.ndarray) -> Segment:
        from .departure import departure_direction

        self._cycle_start = float(t)

        sign = departure_direction(self.controller, np.asarray(q, float), self.departure)
        t_end = t + DEPART_MAX_TIME_CONSTANTS / self.controller.gains.lambda1
        return Segment(
            STAGE_DEPARTURE, min(t_end, self.T), self.departed_event, H_ref=sign * self.departure
        )

    def _stage1(self, t: float) -> Segment:
        self.cycles += 1
        return self.stage1(t)

    def start(self, t0: float, q0: np.ndarray) -> Segment:
        self._cycle_start = float(t0)
        if abs(float(self.controller.system.H(q0))) <= self.H_tol:
            return self._depart(t0, q0)
        return self._stage1(t0)

    def advance(self, t: float, q: np.ndarray, seg: Segment) -> Segment | None:
        if seg.stage == STAGE_DEPARTURE:
            return self._stage1(t)
        if seg.stage == STAGE_1:
            return Segment(STAGE_2, self.T, self.target_event)
        if seg.event is None:  # the final stage 2 ran to T
            return None
        err = float(body_angle_error(self.controller.system, q))
        # a cycle cut off by the end of the run would leave the robot away from the target:
        # start one only if the time left is at least as long as the last cycle took
        fits = self.T - t >= t - self._cycle_start
        again = abs(err) > self.theta_tol and self.cycles < self.max_cycles and fits
        self.log.append(
            {"t": float(t), "theta_error": err, "another_cycle": again, "time_left": fits}
        )
        if again:
            return self._depart(t, q)
        return Segment(STAGE_2, self.T)  # hold the target to the end of the run


# ----------------------------------------------------------------------------------------------
def _common(sch: dict, controller: VCCController) -> dict[str, Any]:
    lam1 = controller.gains.lambda1
    lam2 = sch.get("lambda2_stage1")
    if lam2 is not None and lam2 <= lam1:
        raise ConfigError(
            f"schedule.lambda2_stage1 = {lam2:g} must be greater than gains.lambda1 = {lam1:g} "
            "(P1: otherwise the stage-1 input grows like exp((lambda1 - lambda2) t) as H -> 0)",
            fields=("schedule.lambda2_stage1", "gains.lambda1"),
        )
    return {
        "H_tol": sch["H_tol"],
        "F_tol": sch["F_tol"],
        "Ts_max": sch.get("Ts_max"),
        "lambda2_stage1": lam2,
    }


def make_event_schedule(sch: dict, T: float, controller: VCCController) -> EventSchedule:
    """Factory of ``schedule.kind: event``."""
    return EventSchedule(controller, T, **_common(sch, controller))


def make_cycles_schedule(sch: dict, T: float, controller: VCCController) -> CyclesSchedule:
    """Factory of ``schedule.kind: cycles``."""
    return CyclesSchedule(
        controller,
        T,
        N_tol=sch.get("N_tol", 1e-6),
        theta_tol=sch["theta_tol"],
        max_cycles=sch["max_cycles"],
        departure=sch["departure"],
        **_common(sch, controller),
    )


register_schedule("event", make_event_schedule)
register_schedule("cycles", make_cycles_schedule)

__all__ = [
    "DEPART_FRACTION",
    "AtTarget",
    "CyclesSchedule",
    "Departed",
    "EventSchedule",
    "Stage1Converged",
    "body_angle_error",
    "make_cycles_schedule",
    "make_event_schedule",
]
