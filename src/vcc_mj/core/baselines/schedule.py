"""The baselines' outer loop: steer the joints to their target, then loops re-planned from the
measured body angle until it is within ``theta_tol`` (or the run ends).

Every segment is a :class:`~.paths.PathSegment` that ends on an event of the measured joints
(:class:`~.paths.Reached`, :class:`~.paths.QuarterDone`) or, if the plant never gets there, at a
time limit well beyond the nominal one; whatever happened, the next decision reads the state.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..angles import wrap_angle
from ..schedules import body_angle_error
from ..stages import Stage
from .curvature import connection
from .paths import Ellipse, JointPathController, Line, PathSegment, QuarterDone, Reached
from .planners import plan_rectangle, plan_sinusoid

KINDS = ("sinusoids", "holonomy_loops")
#: A segment lasts at most this many times its nominal duration (plus 10 / gain) before the
#: schedule moves on anyway.
TIME_MARGIN = 3.0


@dataclass(frozen=True)
class BaselineSpec:
    """A baseline as the config's ``controller:`` section asks for it (typed at the edge).

    Attributes
    ----------
    kind
        ``sinusoids`` or ``holonomy_loops``.
    gain
        rate at which the joints return to their path [1/s].
    size1, size2
        largest excursion of the first / second actuated joint from its target in a loop
        [joint units].
    waypoint_tol
        a straight-line motion has arrived once every joint is within this [joint units].
    theta_tol
        another loop while |theta - theta_r| exceeds this [rad].
    """

    kind: str
    gain: float = 20.0
    size1: float = 0.5
    size2: float = 1.0
    waypoint_tol: float = 1e-4
    theta_tol: float = 1e-4


class BaselineSchedule:
    """The :class:`~vcc_mj.core.schedules.Schedule` of a baseline (see the module docstring).

    ``log`` holds one entry per planned loop: the time, the measured body-angle error and what
    the plan predicted it to change by.
    """

    def __init__(self, spec: BaselineSpec, controller: JointPathController, T: float) -> None:
        if spec.kind not in KINDS:
            raise ValueError(f"baseline kind must be one of {KINDS}, got {spec.kind!r}")
        self.spec = spec
        self.controller = controller
        self.system = controller.system
        self.T = float(T)
        self.queue: list[tuple[PathSegment, float]] = []
        self.log: list[dict[str, Any]] = []

    # ---- the Schedule interface ------------------------------------------------------------
    def start(self, t0: float, q0: np.ndarray) -> PathSegment:
        self.queue, self.log = [], []
        return self._decide(t0, q0)

    def advance(self, t: float, q: np.ndarray, seg: Any) -> PathSegment | None:
        while self.queue:
            nxt, duration = self.queue.pop(0)
            if nxt.event is not None and float(nxt.event(q)) <= 0:
                continue  # already there (a leg of zero length)
            return self._timed(nxt, t, duration)
        return self._decide(t, q)

    @property
    def loops(self) -> int:
        return len(self.log)

    # ---- decisions ---------------------------------------------------------------------------
    def target_joints(self, q: np.ndarray) -> tuple[float, float]:
        """The target joints nearest to q (angles a whole number of turns from q_r, unless
        their target is taken literally: ``system.whole_turns``)."""
        s, out = self.system, []
        for j in range(2):
            x, xr = float(q[j]), float(s.qr[j])
            out.append(x + wrap_angle(xr - x) if s.wraps(s.coordinates[j]) else xr)
        return out[0], out[1]

    def _timed(self, seg: PathSegment, t: float, duration: float) -> PathSegment:
        limit = TIME_MARGIN * duration + 10.0 / self.controller.gain
        return PathSegment(seg.stage, min(self.T, t + limit), seg.event, path=seg.path)

    def _line(self, w: tuple[float, float], q: np.ndarray) -> tuple[PathSegment, float]:
        start = (float(q[0]), float(q[1]))
        ev = Reached(self.system, w[0], w[1], self.spec.waypoint_tol)
        path = Line(*w, start=start)
        return PathSegment(Stage.STEER, self.T, ev, path=path), self._duration(start, w)

    def _duration(self, a: tuple[float, float], b: tuple[float, float]) -> float:
        """Nominal time of a straight leg from a to b [s]: at the bound, plus what the ramp up
        to it costs (u_limit / (2 accel))."""
        c = self.controller
        ramp = 0.0 if c.accel is None else 0.5 * c.u_limit / c.accel
        return max(abs(b[0] - a[0]), abs(b[1] - a[1])) / c.u_limit + ramp

    def _hold(self, w: tuple[float, float]) -> PathSegment:
        return PathSegment(Stage.STEER, self.T, None, path=Line(*w))

    def _decide(self, t: float, q: np.ndarray) -> PathSegment:
        q = np.asarray(q, float)
        w = self.target_joints(q)
        off = max(abs(float(q[0]) - w[0]), abs(float(q[1]) - w[1]))
        if off > 2 * self.spec.waypoint_tol:
            seg, duration = self._line(w, q)
            return self._timed(seg, t, duration)
        # theta_r - theta, less what the last step to the target joints still turns the body
        # (J at the midpoint: the joints may be waypoint_tol away, and J is 2 on the chained
        # form at its target, so that step alone moves q3 by 2 waypoint_tol)
        mid = connection(self.system, 0.5 * (q[0] + w[0]), 0.5 * (q[1] + w[1]))
        step = float(mid[0] * (w[0] - q[0]) + mid[1] * (w[1] - q[1]))
        err = -float(body_angle_error(self.system, q)) - step
        if abs(err) <= self.spec.theta_tol:
            return self._hold(w)
        legs = self._plan(w, err)
        if not legs:
            return self._hold(w)  # no loop turns the body here: the run ends where it is
        self.queue = legs
        nxt, duration = self.queue.pop(0)
        return self._timed(nxt, t, duration)

    def _plan(self, w: tuple[float, float], err: float) -> list[tuple[PathSegment, float]]:
        sp, s, u_lim = self.spec, self.system, self.controller.u_limit
        if sp.kind == "sinusoids":
            p = plan_sinusoid(
                s,
                w,
                err,
                size1=sp.size1,
                size2=sp.size2,
                u_limit=u_lim,
                bounds={s.name: s.lower_bounds},
            )
            if p is None:
                return []
            self.log.append({"error": err, "predicted": p.predicted, "a1": p.a1, "a2": p.a2})
            path = Ellipse(p.c1, p.c2, p.a1, p.a2, p.omega)
            quarter = 0.5 * math.pi / p.omega
            return [
                (PathSegment(Stage.SINUSOID, self.T, QuarterDone(s, path, j), path=path), quarter)
                for j in range(4)
            ]
        p = plan_rectangle(
            s, w, err, size1=sp.size1, size2=sp.size2, bounds={s.name: s.lower_bounds}
        )
        if p is None:
            return []
        self.log.append({"error": err, "predicted": p.predicted, "h1": p.h1, "h2": p.h2})
        c1, c2 = w
        corners = [(c1 + p.h1, c2), (c1 + p.h1, c2 + p.h2), (c1, c2 + p.h2), (c1, c2)]
        legs, prev = [], w
        for c in corners:
            ev = Reached(s, c[0], c[1], sp.waypoint_tol)
            path = Line(*c, start=prev)
            legs.append((PathSegment(Stage.STEER, self.T, ev, path=path), self._duration(prev, c)))
            prev = c
        return legs


__all__ = ["KINDS", "BaselineSchedule", "BaselineSpec"]
