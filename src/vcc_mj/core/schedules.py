"""When VCC leaves stage 1 for stage 2 (and, for repeated cycles, returns): the schedules.

A schedule is a small state machine over :class:`~vcc_mj.core.stages.Segment` objects:
``start(t0, q0)`` gives the first segment, ``advance(t, q, segment)`` the next one (or None: hold
the last one to the end of the run). The supervisor of :mod:`vcc_mj.sim.supervisor` drives it the
same way for every plant: a root-finding integrator ends a segment on its ``event`` exactly, a
sampled plant (MuJoCo, the batch RK4) at the first instant where the event has crossed zero.

``fixed``
    the paper's schedule (problem P3): stage 1 on [0, Ts), stage 2 on [Ts, T].
``event``
    stage 1 until |H| <= ``H_tol`` and |F - F0| <= ``F_tol`` (at most ``Ts_max`` seconds), then
    stage 2 to the end of the run: too early a switch leaves H, F - F0 for stage 2 to carry into
    the final body angle, too late one lets the zero dynamics N drift far.
``cycles``
    the event schedule, repeated. Stage 2 of a cycle ends once |H| <= ``H_tol`` and
    |N - N0| <= ``N_tol``, i.e. at the target up to the body angle. If the body angle is within
    ``theta_tol`` the run holds stage 2 to its end; otherwise (up to ``max_cycles`` cycles) the
    robot leaves H = 0 with the departure motion and runs stages 1 and 2 again. A start on the
    constraint (|H(q0)| <= ``H_tol``) begins with that departure too.

The departure motion (stage 0, the paper's "additional control before VCC so as to leave q2 from
q_r2", Section 2.3) is one function, :func:`departure_segment`: H_dot = -lambda1 (H - H_ref) with N
held, until |H| reaches ``DEPART_FRACTION`` |H_ref| (ln(10)/lambda1 s in the reduced model), at
most ``DEPART_MAX_TIME_CONSTANTS``/lambda1 s. ``depart: true`` puts it in front of the fixed or
event schedule (:class:`DepartureFirst`).

Everything here is a function of typed values: :class:`ScheduleSpec` is built from the config at
the edge (:mod:`vcc_mj.scenario`).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from .angles import wrap_angle
from .control import VCCController, reference_margin
from .stages import Segment, Stage
from .systems.base import ReducedSystem

#: A departure ends when |H| reaches this fraction of |H_ref| (an exponential approach never ends).
DEPART_FRACTION = 0.9
#: ... or after this many time constants 1/lambda1 (ln 10 = 2.3 suffice in the reduced model).
DEPART_MAX_TIME_CONSTANTS = 10.0
#: Lower bounds of coordinates that a departure must respect (the hopping leg length l >= 0).
COORDINATE_LOWER_BOUNDS: dict[str, dict[str, float]] = {"hopping_robot": {"l": 0.0}}


class Schedule(Protocol):
    """A state machine over segments (see the module docstring)."""

    def start(self, t0: float, q0: np.ndarray) -> Segment:
        """The first segment of a run that starts at (t0, q0)."""
        ...

    def advance(self, t: float, q: np.ndarray, seg: Segment) -> Segment | None:
        """The segment after ``seg``, which ended at (t, q); None: hold ``seg`` to the end."""
        ...


@dataclass(frozen=True)
class ScheduleSpec:
    """The schedule a scenario asks for (the config's ``schedule:`` section, typed).

    Attributes
    ----------
    kind
        ``fixed``, ``event`` or ``cycles``.
    Ts
        switch time of the fixed schedule [s].
    H_tol, F_tol, N_tol
        stage-1 end |H| <= H_tol and |F - F0| <= F_tol; a cycle's stage-2 end |N - N0| <= N_tol.
    Ts_max
        longest stage 1 [s] (None: up to T).
    lambda2_stage1
        stage-1 lambda2 [1/s] (None: the gains').
    theta_tol, max_cycles
        cycles: another cycle while |theta - theta_r| > theta_tol [rad], at most max_cycles.
    departure
        |H_ref| of the departure motion [unit of H].
    depart
        start with the departure if |H(q0)| <= H_tol (fixed and event schedules).
    """

    kind: str = "fixed"
    Ts: float = 0.5
    H_tol: float = 1e-6
    F_tol: float = 1e-6
    N_tol: float = 1e-6
    Ts_max: float | None = None
    lambda2_stage1: float | None = None
    theta_tol: float = 1e-5
    max_cycles: int = 1
    departure: float = 0.05
    depart: bool = False


# ----------------------------------------------------------------------------------------------
# event functions: continuous in q, positive while the stage must go on, <= 0 once it may end
def _scalar_or_array(v: np.ndarray) -> np.ndarray | float:
    # one state gives a float (the root finder of the reference integrator), a batch an array
    return float(v) if np.ndim(v) == 0 else v


def stage1_converged(
    system: ReducedSystem, q: np.ndarray, H_tol: float, F_tol: float
) -> np.ndarray | float:
    """max(|H|/H_tol, |F - F0|/F_tol) - 1 (<= 0: stage 1 has reached its invariant manifold).

    The one test of stage-1 convergence: the event schedule ends stage 1 on it, and the P2 guard
    of :mod:`vcc_mj.sim.supervisor` stops watching det(R1) once it holds (det(R1) -> 0 is then
    P1's expected zero, not P2).
    """
    h = np.abs(system.H(q)) / H_tol
    f = np.abs(system.F(q) - system.F0) / F_tol
    return _scalar_or_array(np.maximum(h, f) - 1.0)


@dataclass(frozen=True, eq=False)
class Stage1Converged:
    """Event: :func:`stage1_converged` has reached 0."""

    system: ReducedSystem
    H_tol: float
    F_tol: float

    def __call__(self, q: np.ndarray) -> np.ndarray | float:
        return stage1_converged(self.system, q, self.H_tol, self.F_tol)

    def key(self) -> tuple[Any, ...]:
        """What tells this event from another, apart from the system it reads."""
        return ("stage1", self.H_tol, self.F_tol)


@dataclass(frozen=True, eq=False)
class AtTarget:
    """Event max(|H|/H_tol, |N - N0|/N_tol) - 1: stage 2 has brought every joint to its target."""

    system: ReducedSystem
    H_tol: float
    N_tol: float

    def __call__(self, q: np.ndarray) -> np.ndarray | float:
        h = np.abs(self.system.H(q)) / self.H_tol
        n = np.abs(self.system.N(q) - self.system.N0) / self.N_tol
        return _scalar_or_array(np.maximum(h, n) - 1.0)

    def key(self) -> tuple[Any, ...]:
        """What tells this event from another, apart from the system it reads."""
        return ("target", self.H_tol, self.N_tol)


@dataclass(frozen=True, eq=False)
class Departed:
    """Event level - |H|: the departure has moved H to ``level`` = DEPART_FRACTION |H_ref|."""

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
def departure_direction(controller: VCCController, q0: np.ndarray, size: float) -> float:
    """+1 or -1: the sign of H_ref whose stage-1 start has the larger P2 margin on the target's
    side of the singular curves."""
    s = controller.system
    g = np.asarray(s.dH(q0), float)
    e = g / float(g @ g)
    m_target = reference_margin(controller)
    bounds = COORDINATE_LOWER_BOUNDS.get(s.name, {})
    best, best_score = 1.0, -math.inf
    for sign in (1.0, -1.0):
        qc = np.asarray(q0, float) + sign * size * e
        if any(qc[s.coordinates.index(c)] < lo for c, lo in bounds.items()):
            continue
        with np.errstate(all="ignore"):
            m = float(controller.p2_margin(qc))
        if not math.isfinite(m):
            continue
        score = abs(m) if np.sign(m) == np.sign(m_target) else -1.0 / (abs(m) + 1e-300)
        if score > best_score:
            best, best_score = sign, score
    return best


def departure_segment(
    controller: VCCController, t: float, q: np.ndarray, size: float, T: float
) -> Segment:
    """Stage 0 from (t, q): H -> H_ref = +-size with N held, ended by :class:`Departed`."""
    H_ref = departure_direction(controller, np.asarray(q, float), size) * size
    t_end = t + DEPART_MAX_TIME_CONSTANTS / controller.gains.lambda1
    return Segment(
        Stage.DEPARTURE,
        min(t_end, T),
        Departed(controller.system, DEPART_FRACTION * abs(H_ref)),
        H_ref=H_ref,
    )


# ----------------------------------------------------------------------------------------------
class FixedSchedule:
    """The paper's schedule: stage 1 on [0, Ts), stage 2 on [Ts, T]."""

    def __init__(self, Ts: float, T: float) -> None:
        self.Ts, self.T = float(Ts), float(T)

    def start(self, t0: float, q0: np.ndarray) -> Segment:
        return Segment(Stage.STAGE1, self.Ts)

    def advance(self, t: float, q: np.ndarray, seg: Segment) -> Segment | None:
        if seg.stage == Stage.STAGE1:
            return Segment(Stage.STAGE2, self.T)
        return None


class EventSchedule:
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
        stage-1 lambda2 [1/s] (None: the controller's gain).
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
            Stage.STAGE1,
            min(t + self.Ts_max, self.T),
            self.stage1_event,
            lambda2=self.lambda2_stage1,
        )

    def start(self, t0: float, q0: np.ndarray) -> Segment:
        return self.stage1(t0)

    def advance(self, t: float, q: np.ndarray, seg: Segment) -> Segment | None:
        if seg.stage == Stage.STAGE1:
            return Segment(Stage.STAGE2, self.T)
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
        |H_ref| of the departure motion that starts a cycle (:func:`departure_segment`).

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
        self.cycles = 0
        self.log: list[dict[str, float | bool]] = []
        self._cycle_start = 0.0

    def _depart(self, t: float, q: np.ndarray) -> Segment:
        self._cycle_start = float(t)
        return departure_segment(self.controller, t, q, self.departure, self.T)

    def _stage1(self, t: float) -> Segment:
        self.cycles += 1
        return self.stage1(t)

    def start(self, t0: float, q0: np.ndarray) -> Segment:
        self._cycle_start = float(t0)
        if abs(float(self.controller.system.H(q0))) <= self.H_tol:
            return self._depart(t0, q0)
        return self._stage1(t0)

    def advance(self, t: float, q: np.ndarray, seg: Segment) -> Segment | None:
        if seg.stage == Stage.DEPARTURE:
            return self._stage1(t)
        if seg.stage == Stage.STAGE1:
            return Segment(Stage.STAGE2, self.T, self.target_event)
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
        return Segment(Stage.STAGE2, self.T)  # hold the target to the end of the run


class DepartureFirst:
    """Stage 0 first if |H(q0)| <= H_tol, then ``inner`` with its times shifted by the departure.

    Parameters
    ----------
    inner
        the configured schedule (fixed or event).
    controller
        the run's controller (its system gives H; its lambda1 the departure rate).
    size
        |H_ref| of the departure.
    H_tol
        |H(q0)| at or below this counts as on the constraint.
    T
        length of the run [s].
    """

    def __init__(
        self, inner: Schedule, controller: VCCController, *, size: float, H_tol: float, T: float
    ) -> None:
        self.inner = inner
        self.controller = controller
        self.size, self.H_tol, self.T = float(size), float(H_tol), float(T)
        self.offset = 0.0
        #: H_ref of the departure, None if the run did not start on the constraint
        self.H_ref: float | None = None
        self._departure: Segment | None = None
        self._inner_seg: Segment | None = None
        self._t0 = 0.0

    def _shift(self, seg: Segment | None) -> Segment | None:
        self._inner_seg = seg
        if seg is None or self.offset == 0.0:
            return seg
        return dataclasses.replace(seg, t_end=seg.t_end + self.offset)

    def start(self, t0: float, q0: np.ndarray) -> Segment:
        if abs(float(self.controller.system.H(q0))) > self.H_tol:
            return self._shift(self.inner.start(t0, q0))
        self._t0 = float(t0)
        self._departure = departure_segment(self.controller, t0, q0, self.size, self.T)
        self.H_ref = self._departure.H_ref
        return self._departure

    def advance(self, t: float, q: np.ndarray, seg: Segment) -> Segment | None:
        if self._departure is not None and seg is self._departure:
            self._departure = None
            self.offset = float(t) - self._t0
            return self._shift(self.inner.start(self._t0, q))
        inner_seg = self._inner_seg if self._inner_seg is not None else seg
        return self._shift(self.inner.advance(t - self.offset, q, inner_seg))


def make_schedule(spec: ScheduleSpec, T: float, controller: VCCController) -> Schedule:
    """The schedule ``spec`` asks for, for one run of length T [s] with ``controller``.

    Each run needs its own schedule object (the cycles schedule counts its cycles).
    """
    common = {
        "H_tol": spec.H_tol,
        "F_tol": spec.F_tol,
        "Ts_max": spec.Ts_max,
        "lambda2_stage1": spec.lambda2_stage1,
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
            **common,
        )
    else:
        raise ValueError(f"schedule kind {spec.kind!r}: choose fixed, event or cycles")
    if spec.depart:
        schedule = DepartureFirst(schedule, controller, size=spec.departure, H_tol=spec.H_tol, T=T)
    return schedule


__all__ = [
    "COORDINATE_LOWER_BOUNDS",
    "DEPART_FRACTION",
    "DEPART_MAX_TIME_CONSTANTS",
    "AtTarget",
    "CyclesSchedule",
    "Departed",
    "DepartureFirst",
    "EventSchedule",
    "FixedSchedule",
    "Schedule",
    "ScheduleSpec",
    "Stage1Converged",
    "body_angle_error",
    "departure_direction",
    "departure_segment",
    "make_schedule",
    "stage1_converged",
]
