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
    robot leaves H = 0 with the departure motion and runs stages 1 and 2 again (or, with
    ``loop_size``, runs a loop, below). A start on the constraint (|H(q0)| <= ``H_tol``) begins
    with that departure too (with ``loop_size``: with stage 2 to the target).

The departure motion (stage 0, the paper's "additional control before VCC so as to leave q2 from
q_r2", Section 2.3) is one function, :func:`departure_segment`: H_dot = -lambda1 (H - H_ref) with N
held, until |H| reaches ``DEPART_FRACTION`` |H_ref| (ln(10)/lambda1 s in the reduced model), at
most ``DEPART_MAX_TIME_CONSTANTS``/lambda1 s. ``depart: true`` puts it in front of the fixed or
event schedule (:class:`DepartureFirst`).

For a plant that is not the controller's model (docs/robustness.md, "A controller that survives
a real plant"), all optional and off when absent:

anti-windup (event, cycles)
    stage 1 also ends once |N - N at its start| reaches ``N_excursion_max``, or once
    |F - F0| / |H|^(lambda2/lambda1) -- constant along the model's stage-1 path -- has grown
    ``F_growth_max`` times (:class:`Stage1Bounded`): off the model, F is not invariant on H = 0,
    and stage 1 may wind N up instead of converging.
loops (cycles with ``loop_size``)
    after the first cycle, each cycle is a loop in the joints from the target: H out to
    h = +-``loop_size`` with N held (the departure law), N by a travel d at that H (stage 1 with
    a very fast lambda2, re-timed to u_limit), H back with N held, N back (stage 2). d makes the
    model's body angle end at its target (:func:`loop_plan`); the body turns by the holonomy of
    the loop, so the plant's error after it is the model's error in that holonomy, a fraction of
    the error before.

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
from .stages import EventBase, Segment, Stage
from .systems.base import ReducedSystem

#: A departure ends when |H| reaches this fraction of |H_ref| (an exponential approach never ends).
DEPART_FRACTION = 0.9
#: ... or after this many time constants 1/lambda1 (ln 10 = 2.3 suffice in the reduced model).
DEPART_MAX_TIME_CONSTANTS = 10.0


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
    N_excursion_max, F_growth_max
        anti-windup of stage 1 (event, cycles; None: off), see :class:`Stage1Bounded`.
    loop_size, loop_max_travel, loop_shrink
        cycles: |h| of the loops after the first cycle (None: departure cycles), their longest N
        travel, and (None: off) h = min(loop_size, loop_shrink sqrt(|theta error|)) for small
        corrections, see :class:`CyclesSchedule`. Global: |h| of its ``loops`` plans are
        loop_size / 2, loop_size, 2 loop_size and 4 loop_size.
    move_tol, max_turns
        global (:class:`vcc_mj.core.reorient.GlobalSchedule`): a leg ends once both joints are
        within move_tol of their references (the last leg of a plan: N_tol); most whole turns
        of a revolute joint in a plan.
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
    N_excursion_max: float | None = None
    F_growth_max: float | None = None
    loop_size: float | None = None
    loop_max_travel: float = 30.0
    loop_shrink: float | None = None
    move_tol: float = 1e-4
    max_turns: int = 2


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
class Stage1Converged(EventBase):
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
class Stage1Bounded(EventBase):
    """Event: stage 1 has converged (:func:`stage1_converged`) or stopped making progress.

    Stage 1 imposes H_dot = -lambda1 H and F_dot = -lambda2 (F - F0), so along its path (however
    the input bound re-times it) |F - F0| / |H|^rho stays at its start value, rho = lambda2 /
    lambda1. A plant that is not the model leaves that path. The event is made at the start of
    a stage-1 segment, with that start's N and ratio as fields (an event is a function of q
    only), and reaches 0 at the first of

    * |H| <= H_tol and |F - F0| <= F_tol (converged);
    * |N - N_start| = N_excursion_max (the zero dynamics winds up);
    * |F - F0| >= F_tol and |F - F0| / |H|^rho = F_growth_max times its start value (F falls
      behind its decay model, or moves away from F0).
    """

    system: ReducedSystem
    H_tol: float
    F_tol: float
    N_start: float
    ratio_start: float
    rho: float
    N_excursion_max: float | None = None
    F_growth_max: float | None = None

    @staticmethod
    def ratio(system: ReducedSystem, q: np.ndarray, rho: float) -> np.ndarray | float:
        """|F - F0| / |H|^rho at q."""
        with np.errstate(divide="ignore", invalid="ignore"):
            r = np.abs(system.F(q) - system.F0) / np.abs(system.H(q)) ** rho
        return _scalar_or_array(r)

    def parts(self, q: np.ndarray) -> dict[str, np.ndarray | float]:
        """Each test's value (<= 0: it has fired)."""
        s = self.system
        out: dict[str, np.ndarray | float] = {
            "converged": stage1_converged(s, q, self.H_tol, self.F_tol)
        }
        if self.N_excursion_max is not None:
            n = np.abs(s.N(q) - self.N_start) / self.N_excursion_max
            out["N_excursion"] = _scalar_or_array(1.0 - n)
        if self.F_growth_max is not None:
            f = np.abs(s.F(q) - s.F0) / self.F_tol
            g = np.asarray(self.ratio(s, q, self.rho)) / (self.F_growth_max * self.ratio_start)
            out["F_growth"] = _scalar_or_array(1.0 - np.fmin(f, g))
        return out

    def __call__(self, q: np.ndarray) -> np.ndarray | float:
        parts = list(self.parts(q).values())
        v = np.asarray(parts[0], float)
        for w in parts[1:]:
            v = np.fmin(v, w)
        return _scalar_or_array(v)

    def why(self, q: np.ndarray) -> str:
        """Which test ended the segment at q ("converged" first if several did)."""
        parts = {k: float(v) for k, v in self.parts(q).items()}
        fired = [k for k, v in parts.items() if v <= 1e-9]
        return fired[0] if fired else min(parts, key=parts.__getitem__)

    def key(self) -> tuple[Any, ...]:
        """What tells this event from another, apart from the system it reads."""
        return (
            "stage1_bounded",
            self.H_tol,
            self.F_tol,
            self.N_start,
            self.ratio_start,
            self.rho,
            self.N_excursion_max,
            self.F_growth_max,
        )


@dataclass(frozen=True, eq=False)
class AtTarget(EventBase):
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
class Departed(EventBase):
    """Event level - |H|: the departure has moved H to ``level`` = DEPART_FRACTION |H_ref|."""

    system: ReducedSystem
    level: float

    def __call__(self, q: np.ndarray) -> np.ndarray | float:
        return _scalar_or_array(self.level - np.abs(self.system.H(q)))

    def key(self) -> tuple[Any, ...]:
        """What tells this event from another, apart from the system it reads."""
        return ("departed", self.level)


def body_angle_error(system: ReducedSystem, q: np.ndarray) -> np.ndarray | float:
    """Error of the last coordinate (theta; q3 of the chained form), wrapped if it is an angle
    whose target is an orientation (not one of ``system.whole_turns``)."""
    e = np.asarray(q, float)[..., -1] - system.qr[-1]
    if system.wraps(system.coordinates[-1]):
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
    bounds = s.lower_bounds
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
# loops (cycles with loop_size): H out, N at that H, H back, N back; planned on the model
#: |lambda2| of a loop's second leg, as a multiple of lambda1: stage 1 then moves N at an almost
#: constant H (H changes by a fraction ~ lambda1 |dF/dN| dN / (lambda2 |F - F0|)); the joint-speed
#: bound re-times the leg to u_limit.
LOOP_LAMBDA2_RATIO = 1e5
#: Grid step [unit of N] on which a loop's travel is planned (the residual is then interpolated).
LOOP_PLAN_STEP = 0.005
#: Gauss-Legendre nodes of the integral along a loop's H legs.
LOOP_PLAN_NODES = 16
#: A loop's N leg runs in stage 1 at H = h: its normalised P2 margin (as the supervisor's guard
#: computes it) must stay above this along the planned travel.
LOOP_P2_MARGIN = 0.1
#: A loop's H leg out ends within this fraction of |h| (the plan uses the corner reached), the
#: H leg back within this fraction squared (stage 2 then takes H to 0 with N)
LOOP_H_FRACTION = 1e-2


@dataclass(frozen=True, eq=False)
class HReached(EventBase):
    """Event |H - H_ref| / tol - 1: a loop's H leg (the departure law) has reached H_ref."""

    system: ReducedSystem
    H_ref: float
    tol: float

    def __call__(self, q: np.ndarray) -> np.ndarray | float:
        return _scalar_or_array(np.abs(self.system.H(q) - self.H_ref) / self.tol - 1.0)

    def key(self) -> tuple[Any, ...]:
        """What tells this event from another, apart from the system it reads."""
        return ("H_reached", self.H_ref, self.tol)


@dataclass(frozen=True, eq=False)
class Travelled(EventBase):
    """Event: a loop's N leg has moved N by ``distance`` from ``N_start``, or F - F0 has come
    within ``f_stop`` of 0 from the side ``f_sign``.

    The leg is stage 1 with a very fast lambda2: N moves at the speed bound while H stays put
    (the law's H rate is scaled down by the same factor). Where F - F0 reaches 0 a positive
    lambda2 holds N (F = F0 attracts); a sampled plant may step past 0, and the leg then goes on
    with lambda2 reversed.
    """

    system: ReducedSystem
    N_start: float
    distance: float
    f_sign: float
    f_stop: float

    def parts(self, q: np.ndarray) -> tuple[np.ndarray | float, np.ndarray | float]:
        s = self.system
        travel = 1.0 - np.abs(s.N(q) - self.N_start) / self.distance
        near = self.f_sign * (s.F(q) - s.F0) / self.f_stop - 1.0
        return _scalar_or_array(travel), _scalar_or_array(near)

    def __call__(self, q: np.ndarray) -> np.ndarray | float:
        travel, near = self.parts(q)
        return _scalar_or_array(np.fmin(travel, near))

    def travelled(self, q: np.ndarray) -> bool:
        """Whether the leg has covered its distance at q."""
        return float(self.parts(q)[0]) <= 1e-9

    def crossed(self, q: np.ndarray) -> bool:
        """Whether F - F0 is on the other side of 0 at q (not only near it)."""
        s = self.system
        return bool(self.f_sign * float(s.F(q) - s.F0) < 0)

    def key(self) -> tuple[Any, ...]:
        """What tells this event from another, apart from the system it reads."""
        return ("travelled", self.N_start, self.distance, self.f_sign, self.f_stop)


def _line(q: np.ndarray, axis: int, values: np.ndarray) -> np.ndarray:
    out = np.broadcast_to(np.asarray(q, float), (*np.shape(values), 3)).copy()
    out[..., axis] = values
    return out


def loop_residuals(
    system: ReducedSystem, q: np.ndarray, max_travel: float
) -> tuple[np.ndarray, np.ndarray]:
    """(d, r): N travels d on a grid over [-max_travel, max_travel] of a loop's remaining legs
    from its corner q, and the reduced model's body-angle error r [rad] each leaves
    (:func:`loop_travel`)."""
    q = np.asarray(q, float)
    iH = system.coordinates.index(system.constrained)
    iN = system.coordinates.index(system.zero_dynamics)
    n0 = float(system.N0)
    step = LOOP_PLAN_STEP
    d = np.arange(-max_travel, max_travel + step / 2, step)
    d = d - d[np.argmin(np.abs(d))]  # 0 on the grid
    n = q[iN] + d
    # N leg at the corner's H, N leg back at H = 0: cumulative trapezoids from d = 0
    w2 = system.B(_line(q, iN, n))[..., 2, iN]
    q0 = q.copy()
    q0[iH] = float(system.qr[iH])
    w4 = system.B(_line(q0, iN, n))[..., 2, iN]

    def cumulative(w: np.ndarray) -> np.ndarray:
        c = np.concatenate([[0.0], np.cumsum(0.5 * (w[1:] + w[:-1]) * step)])
        return c - c[np.argmin(np.abs(d))]

    I2 = cumulative(w2)
    # back at H = 0 from N(q) + d to N0: minus the integral from N0 to N(q) + d
    x, wts = np.polynomial.legendre.leggauss(LOOP_PLAN_NODES)
    gap = n0 - q[iN]  # N0 - N(q), small: the corner is at the target's N
    nodes = q[iN] + 0.5 * gap * (x + 1.0)
    w_gap = system.B(_line(q0, iN, nodes))[..., 2, iN]
    I4 = -(cumulative(w4) - 0.5 * gap * float(np.sum(wts * w_gap)))
    # H leg at each N: Gauss-Legendre from the corner's H to the target's
    h0, h1 = q[iH], float(system.qr[iH])
    hs = h0 + 0.5 * (h1 - h0) * (x + 1.0)
    pts = np.broadcast_to(q, (len(d), len(hs), 3)).copy()
    pts[..., iN] = n[:, None]
    pts[..., iH] = hs[None, :]
    I3 = 0.5 * (h1 - h0) * np.sum(system.B(pts)[..., 2, iH] * wts, axis=-1)
    theta = q[-1] + I2 + I3 + I4
    r = np.asarray(body_angle_error(system, theta[..., None]), float)
    return d, r


def loop_travel(
    system: ReducedSystem, q: np.ndarray, max_travel: float, *, partial: bool = False
) -> float | None:
    """The N travel d of a loop's remaining legs from its corner q (H = h after the H leg) that
    brings the reduced model's body angle to its target, or None.

    The legs: N from N(q) to N(q) + d at H = h, H from h to 0 at that N, N back to N0 at H = 0.
    Their body-angle change is the integral of the model's B[2, :] along them (the holonomy of
    the loop: the body turns by the curvature of the connection times the enclosed area); d is
    its root of smallest |d| within ``max_travel``. With ``partial``, a loop that needs more
    travel than that gets the travel of ``max_travel`` (the end of the grid) that leaves the
    smaller body-angle error, if smaller than the error now: it removes part of the error, and
    another loop the rest.
    """
    d, r = loop_residuals(system, q, max_travel)
    step = LOOP_PLAN_STEP
    # roots: sign changes of r away from its wrap at +-pi
    cross = (np.sign(r[1:]) != np.sign(r[:-1])) & (np.abs(r[1:] - r[:-1]) < 1.0)
    idx = np.flatnonzero(cross)
    if not len(idx):
        if not partial:
            return None
        here = abs(float(r[np.argmin(np.abs(d))]))
        end = 0 if abs(r[0]) < abs(r[-1]) else -1
        return float(d[end]) if abs(float(r[end])) < here else None
    roots = d[idx] - r[idx] * step / (r[idx + 1] - r[idx])
    return float(roots[np.argmin(np.abs(roots))])


def model_corner(system: ReducedSystem, q_start: np.ndarray, H_corner: float) -> np.ndarray:
    """The corner of a loop's H leg from ``q_start`` (N held) to H = ``H_corner``, with the body
    angle the reduced model gives there.

    A loop is planned on the model's corner, not on the measured one: the plant's body turns by
    a different amount on the H leg out and on the H leg back, and only in the closed loop do the
    two differences cancel to one of order (mismatch) x (enclosed area).
    """
    q = np.asarray(q_start, float)
    iH = system.coordinates.index(system.constrained)
    x, wts = np.polynomial.legendre.leggauss(LOOP_PLAN_NODES)
    corner = q.copy()
    corner[iH] = float(system.qr[iH]) + float(H_corner)
    hs = q[iH] + 0.5 * (corner[iH] - q[iH]) * (x + 1.0)
    w = system.B(_line(q, iH, hs))[..., 2, iH]
    corner[-1] = q[-1] + 0.5 * (corner[iH] - q[iH]) * float(np.sum(wts * w))
    return corner


def loop_plan(
    controller: VCCController,
    q: np.ndarray,
    size: float,
    max_travel: float,
    *,
    partial: bool = False,
) -> tuple[float, float] | None:
    """(h, d) of a loop from q (the joints at their target, the body angle off): H leg to
    H = h = +-size, N leg of travel d at H = h, H leg back, N leg back; the sign of h whose loop
    needs the shorter travel and keeps stage 1 off the P2 singular curves (None: neither).
    ``partial``: a loop of travel ``max_travel`` that removes part of the error where no loop
    within it removes all (:func:`loop_travel`); of the two signs the one that leaves less.
    """
    s = controller.system
    q = np.asarray(q, float)
    iN = s.coordinates.index(s.zero_dynamics)
    bounds = s.lower_bounds
    m_target = abs(reference_margin(controller))
    best: tuple[float, float] | None = None
    best_left = math.inf
    for sign in (-1.0, 1.0):
        h = sign * size
        corner = model_corner(s, q, h)
        if any(corner[s.coordinates.index(c)] < lo for c, lo in bounds.items()):
            continue
        d = loop_travel(s, corner, max_travel, partial=partial)
        if d is None:
            continue
        path = _line(corner, iN, corner[iN] + np.linspace(0.0, d, 200))
        with np.errstate(all="ignore"):
            m = np.asarray(controller.p2_margin(path), float)
        scale = max(abs(float(m[0])), m_target)
        if not (np.all(np.isfinite(m)) and np.min(np.sign(m[0]) * m / scale) >= LOOP_P2_MARGIN):
            continue
        if partial:  # both travel max_travel: the one that leaves the smaller error
            grid, r = loop_residuals(s, corner, max_travel)
            left = abs(float(r[np.argmin(np.abs(grid - d))]))
            if best is None or left < best_left:
                best, best_left = (h, d), left
        elif best is None or abs(d) < abs(best[1]):
            best = (h, d)
    return best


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
    N_excursion_max, F_growth_max
        anti-windup (None: off): stage 1 also ends once |N - N at its start| reaches
        ``N_excursion_max``, or once |F - F0| / |H|^(lambda2/lambda1) -- constant on the model's
        stage-1 path -- has grown ``F_growth_max`` times (:class:`Stage1Bounded`).

    Attributes
    ----------
    stage1_log
        one dict per ended stage 1: time and what ended it (``converged``, ``N_excursion``,
        ``F_growth`` or ``time``).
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
        N_excursion_max: float | None = None,
        F_growth_max: float | None = None,
    ) -> None:
        self.controller = controller
        self.T = float(T)
        self.Ts_max = self.T if Ts_max is None else float(Ts_max)
        self.lambda2_stage1 = lambda2_stage1
        self.H_tol, self.F_tol = float(H_tol), float(F_tol)
        self.stage1_event = Stage1Converged(controller.system, self.H_tol, self.F_tol)
        self.N_excursion_max = None if N_excursion_max is None else float(N_excursion_max)
        self.F_growth_max = None if F_growth_max is None else float(F_growth_max)
        self.stage1_log: list[dict[str, Any]] = []

    def stage1(self, t: float, q: np.ndarray | None = None) -> Segment:
        """A stage-1 segment from (t, q) (q is needed only for the anti-windup tests)."""
        event: Any = self.stage1_event
        if self.N_excursion_max is not None or self.F_growth_max is not None:
            s, g = self.controller.system, self.controller.gains
            qq = np.asarray(q, float)
            lam2 = float(g.lambda2 if self.lambda2_stage1 is None else self.lambda2_stage1)
            rho = lam2 / float(g.lambda1)
            event = Stage1Bounded(
                s,
                self.H_tol,
                self.F_tol,
                float(s.N(qq)),
                float(Stage1Bounded.ratio(s, qq, rho)),
                rho,
                self.N_excursion_max,
                self.F_growth_max,
            )
        return Segment(
            Stage.STAGE1, min(t + self.Ts_max, self.T), event, lambda2=self.lambda2_stage1
        )

    def start(self, t0: float, q0: np.ndarray) -> Segment:
        return self.stage1(t0, q0)

    def _log_stage1(self, t: float, q: np.ndarray, seg: Segment) -> None:
        ev = seg.event
        fired = ev is not None and float(ev(q)) <= 1e-9
        if isinstance(ev, Stage1Bounded) and fired:
            why = ev.why(q)
        else:
            why = "converged" if fired else "time"
        self.stage1_log.append({"t": float(t), "ended_by": why})

    def advance(self, t: float, q: np.ndarray, seg: Segment) -> Segment | None:
        if seg.stage == Stage.STAGE1:
            self._log_stage1(t, q, seg)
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
    N_excursion_max, F_growth_max
        as :class:`EventSchedule`.
    loop_size
        None: each further cycle is a departure, stage 1 and stage 2 (the cycles above). A
        number: each further cycle is a loop (:func:`loop_plan`) with its H legs out to
        |H| = loop_size (smaller for small corrections).
    loop_max_travel
        longest N leg of a loop [unit of N].
    loop_shrink
        None: every loop has |h| = loop_size. A number c: |h| = min(loop_size, c sqrt(|e|)) for
        a body-angle error e [unit of H / sqrt(rad)]. A sampled plant ends the N leg up to one
        control period late, which leaves an error ~ |dtheta/dN| ~ curvature x |h| x u_limit x
        period; a smaller loop lowers that floor. Not below ~sqrt(e): the N leg needs
        |F - F0| (~ |h| b/a at the corner) well above what the plant's F may differ from the
        model's over the travel (~ mismatch x e / (curvature |h|)), or F = F0 holds N early.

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
        N_excursion_max: float | None = None,
        F_growth_max: float | None = None,
        loop_size: float | None = None,
        loop_max_travel: float = 30.0,
        loop_shrink: float | None = None,
    ) -> None:
        super().__init__(
            controller,
            T,
            H_tol=H_tol,
            F_tol=F_tol,
            Ts_max=Ts_max,
            lambda2_stage1=lambda2_stage1,
            N_excursion_max=N_excursion_max,
            F_growth_max=F_growth_max,
        )
        self.theta_tol = float(theta_tol)
        self.max_cycles = int(max_cycles)
        self.departure = float(departure)
        self.target_event = AtTarget(controller.system, float(H_tol), float(N_tol))
        self.cycles = 0
        self.log: list[dict[str, Any]] = []
        self._cycle_start = 0.0
        self.loop_size = None if loop_size is None else float(loop_size)
        self.loop_max_travel = float(loop_max_travel)
        self.loop_shrink = None if loop_shrink is None else float(loop_shrink)
        if self.loop_size is not None and controller.u_limit is None:
            raise ValueError("schedule.loop_size needs schedule.u_limit (the N leg is re-timed)")
        #: which leg of a loop runs (1: H out, 2: N, 3: H back; None: no loop)
        self._leg: int | None = None
        self._loop: dict[str, Any] = {}

    def _depart(self, t: float, q: np.ndarray) -> Segment:
        self._cycle_start = float(t)
        return departure_segment(self.controller, t, q, self.departure, self.T)

    def _stage1(self, t: float, q: np.ndarray) -> Segment:
        self.cycles += 1
        return self.stage1(t, q)

    def start(self, t0: float, q0: np.ndarray) -> Segment:
        self._cycle_start = float(t0)
        if abs(float(self.controller.system.H(q0))) <= self.H_tol:
            if self.loop_size is not None:  # the joints to their target first, then loops
                if float(self.target_event(q0)) <= 0:
                    return self._at_target(t0, q0)
                return Segment(Stage.STAGE2, self.T, self.target_event)
            return self._depart(t0, q0)
        return self._stage1(t0, q0)

    # ---- loops ---------------------------------------------------------------------------------
    def _loop_start(self, t: float, q: np.ndarray) -> Segment | None:
        """Leg 1 of a loop (H to h with N held), or None if no loop fits."""
        assert self.loop_size is not None
        size = self.loop_size
        if self.loop_shrink is not None:
            err = abs(float(body_angle_error(self.controller.system, q)))
            size = min(size, self.loop_shrink * math.sqrt(err))
        plan = loop_plan(self.controller, q, size, self.loop_max_travel)
        # an error larger than one loop within loop_max_travel removes: a loop of that travel
        # removes part of it, the next loops the rest
        partial = plan is None
        if partial:
            plan = loop_plan(self.controller, q, size, self.loop_max_travel, partial=True)
        if plan is None:
            return None
        h, d = plan
        self._cycle_start = float(t)
        self.cycles += 1
        self._leg = 1
        self._loop = {"h": h, "planned_travel": d, "q_start": np.array(q, float)}
        if partial:
            self._loop["partial"] = True
        t_end = t + DEPART_MAX_TIME_CONSTANTS / float(self.controller.gains.lambda1)
        t_end += abs(h) / float(self.controller.u_limit or 1.0)
        return Segment(
            Stage.DEPARTURE,
            min(t_end, self.T),
            HReached(self.controller.system, h, LOOP_H_FRACTION * abs(h)),
            H_ref=h,
            leg=1,
        )

    def _loop_N_leg(
        self,
        t: float,
        q: np.ndarray,
        N_start: float,
        distance: float,
        direction: float,
        f_stop: float,
    ) -> Segment | None:
        """Leg 2: stage 1 with a very fast lambda2 of the sign that moves N in ``direction``
        (None: F = F0 already holds N here)."""
        ctl = self.controller
        s = ctl.system
        iN = s.coordinates.index(s.zero_dynamics)
        f = float(s.F(q) - s.F0)
        if abs(f) <= f_stop:
            return None
        lam2 = LOOP_LAMBDA2_RATIO * float(ctl.gains.lambda1)
        u, _ = ctl.input(q, Stage.STAGE1, lambda2=lam2)
        if np.sign(u[iN]) != direction:
            lam2 = -lam2
        ev = Travelled(s, N_start, distance, 1.0 if f > 0 else -1.0, f_stop)
        u_limit = float(ctl.u_limit or 1.0)
        t_end = t + 2.0 * abs(float(s.N(q)) - (N_start + direction * distance)) / u_limit + 0.5
        return Segment(Stage.STAGE1, min(t_end, self.T), ev, lambda2=lam2, leg=2)

    def _loop_H_back(self, t: float) -> Segment:
        """Leg 3: H back to 0 with N held."""
        self._leg = 3
        t_end = t + DEPART_MAX_TIME_CONSTANTS / float(self.controller.gains.lambda1)
        t_end += abs(self._loop["h"]) / float(self.controller.u_limit or 1.0)
        tol = max(LOOP_H_FRACTION**2 * abs(self._loop["h"]), self.H_tol)
        return Segment(
            Stage.DEPARTURE,
            min(t_end, self.T),
            HReached(self.controller.system, 0.0, tol),
            H_ref=0.0,
            leg=3,
        )

    def _loop_advance(self, t: float, q: np.ndarray, seg: Segment) -> Segment:
        s = self.controller.system
        if self._leg == 1:  # at the corner: plan the N leg on the model's corner
            corner = model_corner(s, self._loop["q_start"], float(s.H(q)))
            partial = bool(self._loop.get("partial", False))
            d = loop_travel(s, corner, self.loop_max_travel, partial=partial)
            if d is None or abs(d) < 1e-9:
                self._loop["travel"] = None
                return self._loop_H_back(t)
            self._loop["travel"] = d
            N_start = float(s.N(q))
            self._loop["N_start"] = N_start
            leg = self._loop_N_leg(t, q, N_start, abs(d), float(np.sign(d)), self.F_tol)
            if leg is None:
                return self._loop_H_back(t)
            self._leg = 2
            return leg
        if self._leg == 2:
            ev = seg.event
            if isinstance(ev, Travelled) and not ev.travelled(q) and t < seg.t_end - 1e-9:
                if ev.crossed(q):  # stepped past F = F0: on with lambda2 reversed
                    direction = float(np.sign(self._loop["travel"]))
                    leg = self._loop_N_leg(t, q, ev.N_start, ev.distance, direction, ev.f_stop)
                    if leg is not None:
                        return leg
                else:  # F = F0 holds N here: this loop corrects part of the error
                    self._loop["stopped_short"] = float(s.N(q)) - ev.N_start
            return self._loop_H_back(t)
        self._leg = None  # leg 3 done: leg 4 is stage 2 to the target
        if float(self.target_event(q)) <= 0:  # already there (a loop without N travel)
            return self._at_target(t, q)
        return Segment(Stage.STAGE2, self.T, self.target_event, leg=4)

    def advance(self, t: float, q: np.ndarray, seg: Segment) -> Segment | None:
        if self._leg is not None:
            return self._loop_advance(t, q, seg)
        if seg.stage == Stage.DEPARTURE:
            return self._stage1(t, q)
        if seg.stage == Stage.STAGE1:
            self._log_stage1(t, q, seg)
            return Segment(Stage.STAGE2, self.T, self.target_event)
        if seg.event is None:  # the final stage 2 ran to T
            return None
        return self._at_target(t, q)

    def _at_target(self, t: float, q: np.ndarray) -> Segment:
        """The joints are at their target: another cycle (or loop) if the body angle is off."""
        err = float(body_angle_error(self.controller.system, q))
        # a cycle cut off by the end of the run would leave the robot away from the target:
        # start one only if the time left is at least as long as the last cycle took
        fits = self.T - t >= t - self._cycle_start
        again = abs(err) > self.theta_tol and self.cycles < self.max_cycles and fits
        entry: dict[str, Any] = {
            "t": float(t),
            "theta_error": err,
            "another_cycle": again,
            "time_left": fits,
        }
        if self._loop:
            entry["loop"] = {k: v for k, v in self._loop.items() if k != "q_start"}
            self._loop = {}
        self.log.append(entry)
        if again and self.loop_size is not None:
            nxt = self._loop_start(t, q)
            if nxt is not None:
                return nxt
            entry["another_cycle"] = False
            entry["no_loop"] = True
        elif again:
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


__all__ = [
    "DEPART_FRACTION",
    "DEPART_MAX_TIME_CONSTANTS",
    "AtTarget",
    "CyclesSchedule",
    "Departed",
    "DepartureFirst",
    "EventSchedule",
    "FixedSchedule",
    "HReached",
    "Schedule",
    "ScheduleSpec",
    "Stage1Bounded",
    "Stage1Converged",
    "Travelled",
    "body_angle_error",
    "departure_direction",
    "departure_segment",
    "loop_plan",
    "loop_travel",
    "model_corner",
    "stage1_converged",
]
