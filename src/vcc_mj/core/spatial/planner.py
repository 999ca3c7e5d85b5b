"""A planner from any attitude and joint posture to any other, on the spatial reduced model.

With zero angular momentum a joint path turns the body by its holonomy
(:mod:`vcc_mj.core.spatial.connection`): the attitude after a path is q_start * P(path). A plan
is

    leg   phi_start -> c          (straight, c the centre of the joint box)
    loops m times the loop p at c (or a loop and the reverse of another, for small corrections)
    leg   c -> phi_target

and the loops' coefficients p are solved so that q_start * H_1 * P(p) * H_2 = q_target:
a Newton (Gauss-Newton, least-norm) solve of the three components of the rotation-vector
error on the loops' 2 HARMONICS n coefficients, from the library loop whose holonomy (to the
power m) is nearest the one needed (several shapes: random two-harmonic loops of the box),
Jacobian by forward differences on a batch. The joints end exactly at their target.

:func:`manoeuvre` then re-plans from the measured attitude until the geodesic error is within
tolerance: on the reduced model the "measurement" is a fine integration of the executed path
(8x the plan's steps), in MuJoCo the plant's quaternion. Every joint stays strictly inside its
range (the loops' tanh, the legs are straight in a convex box) and is traversed with its
fastest joint at most u_max (and, if asked, each segment from rest to rest within an
acceleration bound: :class:`vcc_mj.core.spatial.paths.SpeedProfile`).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from .connection import SpatialMap, holonomy
from .paths import HARMONICS, Leg, Loop, SpeedProfile, duration
from .rotations import geodesic, qconj, qexp, qlog, qmul

#: Magnus steps per loop and per leg of a plan.
PLAN_STEPS = 64
#: The joints' acceleration bound of every segment's timing [rad/s^2] by default: none (the
#: speed bound alone; a plant whose servos need continuous set points passes one).
ACCEL = np.inf
#: A goal rotation below this [rad] is planned as a correction (a loop and a reversed one).
SMALL_GOAL = 0.1
#: The fine integration that checks a plan (the reduced model's "measurement").
CHECK_STEPS = 16 * PLAN_STEPS


class Status(enum.Enum):
    """How a manoeuvre ended."""

    CONVERGED = "converged"
    NOT_CONVERGED = "not_converged"


@dataclass(frozen=True)
class Plan:
    """One plan: its joint paths in order, and what the model says it reaches.

    Attributes
    ----------
    segments
        the legs and loops, traversed one after the other.
    residual
        the planned attitude's geodesic error at the plan's own integration [rad].
    loops
        how many loops (m, or 2 for a correction pair).
    """

    segments: tuple
    residual: float
    loops: int
    # the segments' timings by (u_max, accel), made once (a plant executes a plan along them
    # and the manoeuvre sums their durations)
    _timings: dict = field(default_factory=dict, compare=False, repr=False)

    def profiles(self, u_max: float, accel: float = ACCEL) -> tuple[SpeedProfile, ...]:
        """Each segment's :class:`~vcc_mj.core.spatial.paths.SpeedProfile` at the joint-speed
        bound u_max [rad/s] and acceleration bound ``accel`` [rad/s^2] (computed once per
        pair of bounds)."""
        key = (float(u_max), float(accel))
        if key not in self._timings:
            self._timings[key] = tuple(SpeedProfile(p, u_max, accel) for p in self.segments)
        return self._timings[key]

    def duration(self, u_max: float, accel: float = ACCEL) -> float:
        """The time to traverse the plan at the joint-speed bound [s] (and, if ``accel`` is
        finite, every segment from rest to rest within that joint acceleration [rad/s^2]:
        :class:`vcc_mj.core.spatial.paths.SpeedProfile`)."""
        if np.isinf(accel):
            return sum(duration(p, u_max, accel) for p in self.segments)
        return sum(prof.duration for prof in self.profiles(u_max, accel))


@dataclass
class Outcome:
    """A manoeuvre's result (re-planned until within tolerance or out of tries).

    Attributes
    ----------
    status, reason
        converged within ``tol`` or not, and why not.
    error
        the final geodesic error from the target attitude [rad].
    joint_error
        the largest final joint error [rad].
    time
        the manoeuvre's time at the speed bound, every plan's segments [s].
    plans
        the plans made (the first and the corrections).
    errors
        the measured geodesic error after each plan [rad].
    """

    status: Status
    reason: str
    error: float
    joint_error: float
    time: float
    plans: list = field(default_factory=list)
    errors: list = field(default_factory=list)


class SpatialPlanner:
    """Plans on one :class:`SpatialMap` (the library of loop shapes is made once).

    Parameters
    ----------
    smap
        the reduced model.
    margin
        distance kept from every joint limit [rad].
    library
        how many random loop shapes to start Newton from.
    seed
        the library's seed (the plan is deterministic for a given seed).
    shape_scale
        the library loops' coefficients relative to the box's half-widths [-] (larger loops
        turn the body more but saturate the tanh: sharper bends, slower at an acceleration
        bound).
    """

    def __init__(
        self,
        smap: SpatialMap,
        margin: float = 0.05,
        library: int = 256,
        seed: int = 0,
        shape_scale: float = 1.0,
    ) -> None:
        self.smap = smap
        #: Newton starts the last :meth:`plan` tried
        self.tries = 0
        # where the loops being solved start and end (None: the box centre)
        self._base: np.ndarray | None = None
        lo = np.where(np.isfinite(smap.lower), smap.lower, -np.pi)
        hi = np.where(np.isfinite(smap.upper), smap.upper, np.pi)
        self.center = 0.5 * (lo + hi)
        self.half = 0.5 * (hi - lo) - margin
        if np.any(self.half <= 0):
            raise ValueError(f"margin {margin} rad leaves no room inside the joint ranges")
        self.lo, self.hi = self.center - self.half, self.center + self.half
        rng = np.random.default_rng(seed)
        n = smap.n
        # shapes: first harmonics of the size of the box, second harmonics smaller
        scale = shape_scale * np.array([1.0, 1.0, 0.4, 0.4])[:, None] * self.half
        coef = rng.normal(size=(library, 2 * HARMONICS, n)) * scale
        self.library = coef
        #: coefficients beyond this [rad] saturate the tanh (a start that gets there is dropped)
        self.p_max = 3.0 * float(np.max(self.half))
        self.library_rot = qlog(holonomy(smap, self._loop(coef), PLAN_STEPS))

    def _loop(self, coef: np.ndarray) -> Loop:
        return Loop(self.center, self.half, coef, self._base)

    def _loops_holonomy(self, p: np.ndarray, kind: str, m: int, steps: int) -> np.ndarray:
        """The holonomy of the loop section for parameters p (..., k)."""
        n = self.smap.n
        if kind == "repeat":
            one = holonomy(self.smap, self._loop(p.reshape(*p.shape[:-1], 2 * HARMONICS, n)), steps)
            out = one
            for _ in range(m - 1):
                out = qmul(out, one)
            return out
        c = p.reshape(*p.shape[:-1], 2, 2 * HARMONICS, n)
        first = holonomy(self.smap, self._loop(c[..., 0, :, :]), steps)
        return qmul(first, holonomy(self.smap, self._loop(c[..., 1, :, :]), steps))

    def _residual(self, goal, pp, kind, m, steps):
        return qlog(qmul(qconj(goal), self._loops_holonomy(pp, kind, m, steps)))

    def _newton(
        self, goal: np.ndarray, p: np.ndarray, kind: str, m: int, tol: float, iters: int = 30
    ) -> tuple[np.ndarray, float, np.ndarray | None]:
        """Levenberg-Marquardt on p for loops' holonomy = goal at the plan's steps; returns
        (p, |residual| [rad], the last Jacobian (3, k) or None).

        The least-norm step -J^T (J J^T + mu I)^-1 r keeps the loops near their start (three
        equations, 2 HARMONICS n unknowns); mu falls after a step that reduces the error and
        rises after one that does not."""
        delta, mu = 1e-6, 1e-3
        r = self._residual(goal, p, kind, m, PLAN_STEPS)
        err, J = float(np.linalg.norm(r)), None
        for _ in range(iters):
            if err < tol:
                break
            rr = self._residual(goal, p + delta * np.eye(p.size), kind, m, PLAN_STEPS)
            J = (rr - r).T / delta  # (3, k)
            JJ = J @ J.T
            for _ in range(8):
                step = -J.T @ np.linalg.solve(JJ + mu * np.trace(JJ) / 3 * np.eye(3), r)
                cand = p + step
                rc = self._residual(goal, cand, kind, m, PLAN_STEPS)
                ec = float(np.linalg.norm(rc))
                if ec < err:
                    p, r, err, mu = cand, rc, ec, max(mu / 10, 1e-9)
                    break
                mu *= 10
            else:
                break
        return p, err, J

    def _solve(self, goal, p0, kind, m, tol):
        """Newton from p0 along a homotopy: intermediate goals on the geodesic from the start's
        holonomy to ``goal`` (steps of at most 0.25 rad), each solved loosely, the last to
        ``tol`` at the plan's steps; then refined at :data:`CHECK_STEPS` (simplified Newton
        with the last Jacobian: the fine and the plan's integration differ by ~1e-6 rad, so
        each refinement gains ~5 orders). Returns (p, error at CHECK_STEPS) or None."""
        start = self._loops_holonomy(p0, kind, m, PLAN_STEPS)
        gap = qlog(qmul(qconj(start), goal))
        k = max(1, int(np.ceil(np.linalg.norm(gap) / 0.25)))
        p, J = p0, None
        for i in range(1, k + 1):
            sub = qmul(start, qexp(gap * i / k))
            last = i == k
            p, err, Ji = self._newton(sub, p, kind, m, tol if last else 1e-3, 30 if last else 10)
            J = Ji if Ji is not None else J
            # a start whose loops grow deep into the tanh's saturation has lost its Jacobian
            if err > (tol if last else 1e-2) or np.max(np.abs(p)) > self.p_max:
                return None
        if J is None:  # converged without a step: the start was the solution
            rr = self._residual(goal, p + 1e-6 * np.eye(p.size), kind, m, PLAN_STEPS)
            J = (rr - self._residual(goal, p, kind, m, PLAN_STEPS)).T / 1e-6
        pinv = J.T @ np.linalg.inv(J @ J.T)
        for _ in range(3):
            r = self._residual(goal, p, kind, m, CHECK_STEPS)
            if np.linalg.norm(r) < tol:
                break
            p = p - pinv @ r
        r = self._residual(goal, p, kind, m, CHECK_STEPS)
        return p, float(np.linalg.norm(r))

    def plan(
        self,
        q_start: ArrayLike,
        phi_start: ArrayLike,
        q_target: ArrayLike,
        phi_target: ArrayLike,
        tol: float = 1e-8,
        correction: bool = False,
    ) -> Plan | None:
        """A plan from (q_start, phi_start) to (q_target, phi_target), its loops solved to
        ``tol`` [rad] (at :data:`CHECK_STEPS`); None if no library start converges.
        ``correction`` (or a goal rotation below :data:`SMALL_GOAL`): solved by a loop and the
        reverse of another (they cancel at the start, and their Jacobian is full)."""
        q_start, q_target = np.asarray(q_start, float), np.asarray(q_target, float)
        phi_start = np.clip(np.asarray(phi_start, float), self.lo, self.hi)
        phi_target = np.asarray(phi_target, float)
        if np.any(phi_target < self.lo) or np.any(phi_target > self.hi):
            raise ValueError(
                f"target joints {phi_target} outside the box [{self.lo}, {self.hi}] (margin kept)"
            )
        # a correction's loops are based at the target joints: no legs out and back (the
        # shorter the path, the more exactly a plant executes it); at the box centre if that
        # fails (a target joint near its limit leaves the loops little room)
        small = correction or (
            geodesic(q_start, q_target) < SMALL_GOAL
            and np.max(np.abs(phi_start - phi_target)) < SMALL_GOAL
        )
        bases = [np.clip(phi_target, self.lo + 1e-3, self.hi - 1e-3), None] if small else [None]
        self.tries = 0
        for base in bases:
            plan = self._plan_at(base, q_start, phi_start, q_target, phi_target, tol, small)
            if plan is not None:
                return plan
        return None

    def _plan_at(self, base, q_start, phi_start, q_target, phi_target, tol, small):
        self._base = base
        at = self.center if base is None else base
        legs = (Leg(phi_start, at), Leg(at, phi_target))
        H1 = holonomy(self.smap, legs[0], CHECK_STEPS)
        H2 = holonomy(self.smap, legs[1], CHECK_STEPS)
        # q_start H1 G H2 = q_target  =>  G = H1^-1 q_start^-1 q_target H2^-1
        goal = qmul(qmul(qconj(H1), qmul(qconj(q_start), q_target)), qconj(H2))
        for kind, m, p0 in self._starts(goal, small):
            self.tries += 1
            got = self._solve(goal, p0, kind, m, tol)
            if got is None or got[1] > 10 * tol:
                continue
            p, err = got
            n = self.smap.n
            if kind == "repeat":
                loops = (self._loop(p.reshape(2 * HARMONICS, n)),) * m
            else:
                c = p.reshape(2, 2 * HARMONICS, n)
                loops = (self._loop(c[0]), self._loop(c[1]))
            segments = (legs[0], *loops, legs[1])
            # legs of zero length (a correction at the target joints) are left out
            keep = [g for g in segments if not isinstance(g, Leg) or np.any(g.end != g.start)]
            return Plan(tuple(keep), err, len(loops))
        return None

    def _starts(self, goal: np.ndarray, correction: bool):
        """Newton's starting points, nearest first: (kind, m, p0)."""
        w = qlog(goal)
        if correction or np.linalg.norm(w) < SMALL_GOAL:
            # a library loop and its reverse: the identity, nearest goal when goal is small;
            # the smaller shapes first, scaled to the goal (a loop turns the body by its area,
            # and a small path is executed more exactly by a plant)
            order = np.argsort(np.linalg.norm(self.library, axis=(1, 2)))
            f = float(np.clip(np.sqrt(np.linalg.norm(w) / SMALL_GOAL), 0.1, 0.5))
            for k in order[:8]:
                c = f * self.library[k]
                rev = self._loop(c).reversed().coef
                yield "pair", 2, np.concatenate([c.ravel(), rev.ravel()])
            return
        cands = []
        for m in (1, 2, 3, 4):
            # the loop's holonomy to the power m: rotation vector m x its own (exact for one
            # axis); compared with the goal's
            d = np.linalg.norm(m * self.library_rot - w, axis=1)
            for k in np.argsort(d)[:4]:
                cands.append((float(d[k]) + 0.15 * (m - 1), m, int(k)))
        for _, m, k in sorted(cands):
            yield "repeat", m, self.library[k].ravel().copy()

    def measure(self, q_start: ArrayLike, plan: Plan) -> np.ndarray:
        """The attitude after ``plan`` from q_start on the model (:func:`measure_plan`)."""
        return measure_plan(self.smap, q_start, plan)

    def manoeuvre(
        self,
        q_start: ArrayLike,
        phi_start: ArrayLike,
        q_target: ArrayLike,
        phi_target: ArrayLike,
        u_max: float = 2.0,
        tol: float = 1e-4,
        accel: float = ACCEL,
        max_plans: int = 4,
        plant=None,
        first: Plan | None = None,
    ) -> Outcome:
        """Plan, execute, measure, re-plan until the geodesic error is within ``tol`` [rad].

        ``plant(q, plan) -> q_after`` executes a plan from q and returns the measured attitude,
        or ``(q_after, phi_after)`` with the measured joints (default :meth:`measure`: the
        joints end at phi_target exactly on the model). ``first``: the first plan, if the
        caller has made it (from the same start and target)."""
        plant = plant or self.measure
        q = np.asarray(q_start, float)
        phi = np.asarray(phi_start, float)
        out = Outcome(Status.NOT_CONVERGED, "", np.inf, np.inf, 0.0)
        for i in range(max_plans):
            if i == 0 and first is not None:
                plan = first
            else:
                plan = self.plan(q, phi, q_target, phi_target, correction=i > 0)
            if plan is None:
                out.reason = f"plan {i + 1}: no loop of the library converged (Newton)"
                break
            got = plant(q, plan)
            if isinstance(got, tuple):
                q, phi = np.asarray(got[0], float), np.asarray(got[1], float)
            else:
                q, phi = np.asarray(got, float), np.asarray(plan.segments[-1].end, float)
            out.plans.append(plan)
            out.time += plan.duration(u_max, accel)
            out.error = float(geodesic(q, q_target))
            out.errors.append(out.error)
            out.joint_error = float(np.max(np.abs(phi - np.asarray(phi_target, float))))
            if out.error <= tol:
                out.status, out.reason = Status.CONVERGED, ""
                return out
        else:
            out.reason = f"{max_plans} plans and still {out.error:.3g} rad from the target"
        return out


def measure_plan(smap: SpatialMap, q_start: ArrayLike, plan: Plan) -> np.ndarray:
    """The attitude after ``plan`` from q_start by the fine integration (:data:`CHECK_STEPS`
    per segment): the reduced model's plant."""
    q = np.asarray(q_start, float)
    for seg in plan.segments:
        q = holonomy(smap, seg, CHECK_STEPS, q)
    return q


def random_rotation_about(rng: np.random.Generator, angle: float) -> np.ndarray:
    """A rotation by ``angle`` [rad] about a uniformly random axis (unit quaternion)."""
    v = rng.standard_normal(3)
    return qexp(v / np.linalg.norm(v) * angle)


__all__ = [
    "ACCEL",
    "CHECK_STEPS",
    "PLAN_STEPS",
    "Outcome",
    "Plan",
    "SpatialPlanner",
    "Status",
    "measure_plan",
    "random_rotation_about",
]
