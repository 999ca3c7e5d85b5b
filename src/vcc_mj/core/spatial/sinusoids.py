"""A baseline from the literature: steering by sinusoids at the first-order Lie brackets.

Murray and Sastry (1993, "Nonholonomic motion planning: steering using sinusoids") steer a
driftless system along its Lie-bracket directions by sinusoids in pairs of inputs; iterated,
the first-order (nilpotent) approximation becomes a feedback (Lafferriere and Sussmann 1991).
For a free-floating robot with zero momentum the bracket of joints i and j is the curvature
F_ij (:meth:`vcc_mj.core.spatial.connection.SpatialMap.curvature`): a small closed loop of
signed area a_ij in the (phi_i, phi_j) plane turns the body by F_ij a_ij + O(r^3).

:class:`SinusoidSteering` goes to a base posture c where the brackets span R^3 best, then
repeats a *cycle*: with the measured attitude q and the rotation still needed e (body frame),
the areas of least norm with sum_ij F_ij(c) a_ij = e over all n (n - 1) / 2 joint planes,
scaled down so that no circle leaves the room its plane has at c, one circle of each area in
turn (one period of phi_i = c_i + r sin 2 pi s, phi_j = c_j + r (1 - cos 2 pi s), its
orientation the sign of a_ij); then it measures again. Near the goal a cycle leaves an error of
O(|e|^(3/2)) (the third-order terms of circles of radius ~ |e|^(1/2)); far from it the capped
cycles are steps along the first-order direction, their radius halved after a step that did
not reduce the error. The last leg goes to the target joints, corrected there by more cycles.

It uses the same reduced model, joint box, timing (:mod:`vcc_mj.core.spatial.paths`) and
:class:`~vcc_mj.core.spatial.planner.Outcome` as :class:`~vcc_mj.core.spatial.planner.
SpatialPlanner`, so the two run side by side on the same pairs and plants
(scripts/spatial_reach.py ``--method sinusoids``).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike

from .connection import SpatialMap
from .paths import HARMONICS, Leg, Loop
from .planner import ACCEL, Outcome, Plan, Status, measure_plan
from .rotations import geodesic, qconj, qlog, qmul

#: A circle's largest radius, relative to half the room its plane has at the base [-].
RADIUS = 0.9
#: The manoeuvre time after which a steering gives up [s].
MAX_TIME = 60.0
#: Cycles without the error falling by :data:`STALL_GAIN` after which it gives up.
STALL_CYCLES = 20
#: The relative fall of the error that counts as progress [-].
STALL_GAIN = 0.01


class SinusoidSteering:
    """Iterated first-order sinusoidal steering on one :class:`SpatialMap`.

    Parameters
    ----------
    smap
        the reduced model.
    margin
        distance kept from every joint limit [rad] (the box of
        :class:`~vcc_mj.core.spatial.planner.SpatialPlanner` with the same margin).
    radius
        the circles' largest radius relative to half the room their plane has at the base (the
        distance to the nearer limit of its two joints) [-], below 1.
    max_time
        the manoeuvre time [s] after which it stops as not converged.
    seed
        the draw of the postures the cycles' base is chosen from.
    """

    def __init__(
        self,
        smap: SpatialMap,
        margin: float = 0.05,
        radius: float = RADIUS,
        max_time: float = MAX_TIME,
        seed: int = 0,
    ) -> None:
        if not 0.0 < radius < 1.0:
            raise ValueError(
                f"radius must be in (0, 1) (of half the room a joint plane has), got {radius}"
            )
        self.smap = smap
        self.radius = float(radius)
        self.max_time = float(max_time)
        lo = np.where(np.isfinite(smap.lower), smap.lower, -np.pi)
        hi = np.where(np.isfinite(smap.upper), smap.upper, np.pi)
        self.center = 0.5 * (lo + hi)
        self.half = 0.5 * (hi - lo) - margin
        if np.any(self.half <= 0):
            raise ValueError(f"margin {margin} rad leaves no room inside the joint ranges")
        self.lo, self.hi = self.center - self.half, self.center + self.half
        n = smap.n
        #: the joint planes (i, j), i < j, in the order of the areas
        self.planes = [(i, j) for i in range(n) for j in range(i + 1, n)]
        #: where the cycles run [rad]: of 256 postures in the inner half of the box (room for
        #: circles), the one whose brackets span R^3 best (largest least singular value; at a
        #: symmetric posture such as the box centre they can all point one way)
        rng = np.random.default_rng(seed)
        cand = self.center + rng.uniform(-0.5, 0.5, (256, n)) * self.half
        sv = np.linalg.svd(self.brackets(cand), compute_uv=False)[:, -1]
        self.base = cand[int(np.argmax(sv))]
        #: the least singular value of the brackets there [rad per rad^2]
        self.base_sigma = float(np.max(sv))

    def brackets(self, phi: ArrayLike) -> np.ndarray:
        """The curvature of every joint plane at phi (..., n) as columns, (..., 3, planes)
        [rad per rad^2]: the first-order rotation per unit area of each plane's circle."""
        F = self.smap.curvature(phi)
        return np.stack([F[..., i, j, :] for i, j in self.planes], axis=-1)

    def circle(self, base: np.ndarray, i: int, j: int, area: float) -> Loop:
        """One period of a circle of signed ``area`` [rad^2] in the (phi_i, phi_j) plane from
        ``base`` (positive: first along +phi_i, then +phi_j), inside the box (the loop's tanh,
        the identity to first order at the box centre)."""
        r = float(np.sqrt(abs(area) / np.pi))
        # the loop's tanh has slope 1 - t^2 at the base: scaled by its inverse, the circle's
        # area in the joints is pi r^2 to first order
        t = (np.asarray(base, float) - self.center) / self.half
        stretch = 1.0 / (1.0 - t * t)
        coef = np.zeros((2 * HARMONICS, self.smap.n))
        # x_i = r sin, x_j = r (1 - cos): counter-clockwise in (i, j), area +pi r^2
        a, b = (j, i) if area >= 0 else (i, j)
        coef[0, a] = r * stretch[a]  # a_1: the (1 - cos) term
        coef[1, b] = r * stretch[b]  # b_1: the sin term
        return Loop(self.center, self.half, coef, base)

    def cycle(self, q: ArrayLike, goal: ArrayLike, base: np.ndarray, radius: float) -> Plan:
        """The circles that turn the body from q towards ``goal`` at the joints ``base``, by
        the first-order bracket approximation, no circle's radius above ``radius`` times half
        the room its plane has at the base; ``residual`` is that approximation's remaining error
        [rad] (zero unless the circles were capped)."""
        e = qlog(qmul(qconj(np.asarray(q, float)), np.asarray(goal, float)))
        M = self.brackets(base)
        areas = np.linalg.lstsq(M, e, rcond=None)[0]
        # a circle reaches r either way along phi_i and 2 r along phi_j (or the reverse): the
        # tanh keeps it inside the box regardless, but a saturated circle turns less
        room = np.minimum(base - self.lo, self.hi - base)
        cap = np.array([np.pi * (radius * min(room[i], room[j]) / 2) ** 2 for i, j in self.planes])
        big = np.abs(areas) > cap
        scale = float(np.min(cap[big] / np.abs(areas[big]))) if np.any(big) else 1.0
        areas = areas * scale
        segments = tuple(
            self.circle(base, i, j, a)
            for (i, j), a in zip(self.planes, areas, strict=True)
            if a != 0.0
        )
        return Plan(segments, float(np.linalg.norm(e - M @ areas)), len(segments))

    def manoeuvre(
        self,
        q_start: ArrayLike,
        phi_start: ArrayLike,
        q_target: ArrayLike,
        phi_target: ArrayLike,
        u_max: float = 2.0,
        tol: float = 1e-4,
        accel: float = ACCEL,
        plant: Callable | None = None,
    ) -> Outcome:
        """Steer from (q_start, phi_start) to (q_target, phi_target) within ``tol`` [rad].

        A leg to the cycles' base c (:attr:`base`); cycles at c towards q_target H^-1 (H the
        model's holonomy of the leg from c to the target joints), measured after each; the
        leg to the target joints; then, if the measured error is above ``tol``, correction
        cycles at the target joints. It gives up once the manoeuvre time exceeds
        ``max_time`` or :data:`STALL_CYCLES` cycles pass without the error falling by
        :data:`STALL_GAIN`. A cycle that increases the error halves the circles' radius, one
        that decreases it lets it grow back (by 1.5, up to ``radius``): first-order steps are
        trusted only as far as they work.

        ``plant(q, plan) -> q_after`` or ``(q_after, phi_after)`` as for
        :meth:`SpatialPlanner.manoeuvre` (default: the model's fine integration)."""
        plant = plant or (lambda q, plan: measure_plan(self.smap, q, plan))
        q_target = np.asarray(q_target, float)
        phi_target = np.asarray(phi_target, float)
        if np.any(phi_target < self.lo) or np.any(phi_target > self.hi):
            raise ValueError(
                f"target joints {phi_target} outside the box [{self.lo}, {self.hi}] (margin kept)"
            )
        run = _Run(
            self, plant, Outcome(Status.NOT_CONVERGED, "", np.inf, np.inf, 0.0), u_max, accel
        )
        run.q = np.asarray(q_start, float)
        phi = np.clip(np.asarray(phi_start, float), self.lo, self.hi)
        leg_in, leg_out = Leg(phi, self.base), Leg(self.base, phi_target)
        H = measure_plan(self.smap, np.array([1.0, 0.0, 0.0, 0.0]), Plan((leg_out,), np.nan, 0))
        goal = qmul(q_target, qconj(H))  # at c: q G H = q_target
        run.execute(Plan((leg_in,), np.nan, 0), q_target, phi_target)
        if run.steer(self.base, goal, 0.5 * tol, q_target, phi_target):
            run.execute(Plan((leg_out,), np.nan, 0), q_target, phi_target)
            if run.out.error > tol:
                run.steer(phi_target, q_target, tol, q_target, phi_target)
        out = run.out
        if out.error <= tol and not out.reason:
            out.status = Status.CONVERGED
        return out


class _Run:
    """The state of one steering: the measured attitude and the outcome so far."""

    def __init__(self, steering, plant, out: Outcome, u_max: float, accel: float) -> None:
        self.steering, self.plant, self.out = steering, plant, out
        self.u_max, self.accel = u_max, accel
        self.q = np.array([1.0, 0.0, 0.0, 0.0])

    def execute(self, plan: Plan, q_target: np.ndarray, phi_target: np.ndarray) -> None:
        got = self.plant(self.q, plan)
        if isinstance(got, tuple):
            self.q, phi = np.asarray(got[0], float), np.asarray(got[1], float)
        else:
            self.q, phi = np.asarray(got, float), np.asarray(plan.segments[-1].end, float)
        out = self.out
        out.plans.append(plan)
        out.time += plan.duration(self.u_max, self.accel)
        out.error = float(geodesic(self.q, q_target))
        out.errors.append(out.error)
        out.joint_error = float(np.max(np.abs(phi - phi_target)))

    def steer(self, base, goal, tol, q_target, phi_target) -> bool:
        """Cycles at ``base`` until the attitude is within ``tol`` of ``goal`` (True), or the
        steering gives up (False, the reason in the outcome)."""
        st, out = self.steering, self.out
        radius = st.radius
        err = float(geodesic(self.q, goal))
        best, since = err, 0
        while err > tol:
            if out.time > st.max_time:
                out.reason = (
                    f"{_cycles(out)} cycles, {out.time:.1f} s of manoeuvre (limit "
                    f"{st.max_time:g} s) and still {out.error:.3g} rad from the target"
                )
                return False
            if since >= STALL_CYCLES:
                out.reason = (
                    f"stalled: {STALL_CYCLES} cycles without the error falling by "
                    f"{STALL_GAIN:.0%} "
                    f"(still {out.error:.3g} rad after {_cycles(out)} cycles)"
                )
                return False
            self.execute(st.cycle(self.q, goal, base, radius), q_target, phi_target)
            new = float(geodesic(self.q, goal))
            radius = radius / 2 if new >= err else min(st.radius, 1.5 * radius)
            err = new
            if err < (1.0 - STALL_GAIN) * best:
                best, since = err, 0
            else:
                since += 1
        return True


def _cycles(out: Outcome) -> int:
    """The cycles an outcome holds (its plans other than the legs)."""
    return sum(p.loops > 0 for p in out.plans)


__all__ = ["MAX_TIME", "RADIUS", "STALL_CYCLES", "STALL_GAIN", "SinusoidSteering"]
