"""Joint paths the baselines move along, and the one controller that follows them.

A baseline is a sequence of joint motions planned from the measured state: straight lines to a
point (:class:`Line`: steering the joints to their target, the legs of a rectangular holonomy
loop, holding the target) and periods of sinusoidal inputs (:class:`Ellipse`). The input is a
function of the measured joints only -- the ellipse's phase is read off the joints -- so the same
law serves every plant (a root-finding integrator, RK4 sub-steps, a sampled MuJoCo loop) without
a clock, and the plant's own errors (servo lag, a model that is not the plant) are fed back.

On the reduced model the ellipse law reproduces the open-loop sinusoids exactly: on the path the
phase s advances at ds/dt = omega and u = (omega a1 sin s, omega a2 cos s), i.e. Murray and
Sastry's u1 = a sin(omega t), u2 = b cos(omega t) with a = omega a1, b = omega a2.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..control import scale_to_limit
from ..stages import EventBase, Segment
from ..systems.base import ReducedSystem


@dataclass(frozen=True)
class Line:
    """The joints to the point (w1, w2) on a straight line: u = gain (w - phi), scaled to the
    speed bound as a whole (the direction, hence the line, is kept). ``start``: the joints the
    line departs from, where :class:`JointPathController` ramps the speed up (None: a hold,
    no departure)."""

    w1: float
    w2: float
    start: tuple[float, float] | None = None

    def velocity(self, x1: Any, x2: Any, gain: float) -> tuple[Any, Any]:
        return gain * (self.w1 - x1), gain * (self.w2 - x2)


@dataclass(frozen=True)
class Ellipse:
    """One period of sinusoidal inputs as a joint path: phi(s) = c + (-a1 cos s, a2 sin s) from
    s = 0 (phi = c - (a1, 0), the loop's start) to s = 2 pi, at ds/dt = omega.

    ``a1``, ``a2`` are signed semi-axes [joint units]; the loop is counterclockwise where
    a1 a2 < 0. The phase is read off the measured joints, the input is the path's velocity there
    plus ``gain`` times the way back to the path.
    """

    c1: float
    c2: float
    a1: float
    a2: float
    omega: float

    @property
    def start(self) -> tuple[float, float]:
        return self.c1 - self.a1, self.c2

    def phase(self, x1: Any, x2: Any) -> tuple[Any, Any]:
        """cos s, sin s of the measured joints."""
        p, r = -(x1 - self.c1) / self.a1, (x2 - self.c2) / self.a2
        n = math.hypot(p, r) if type(p) is float and type(r) is float else np.hypot(p, r)
        return p / n, r / n

    def velocity(self, x1: Any, x2: Any, gain: float) -> tuple[Any, Any]:
        c, s = self.phase(x1, x2)
        ref1, ref2 = self.c1 - self.a1 * c, self.c2 + self.a2 * s
        return (
            self.omega * self.a1 * s + gain * (ref1 - x1),
            self.omega * self.a2 * c + gain * (ref2 - x2),
        )


@dataclass(frozen=True)
class PathSegment(Segment):
    """A schedule segment of a baseline: its stage (:attr:`Stage.STEER` or
    :attr:`Stage.SINUSOID`) and the joint path it follows."""

    path: Line | Ellipse | None = None

    def control_key(self) -> tuple[Any, ...]:
        """Runs share one input evaluation only on the same path."""
        return (int(self.stage), self.path)


def _joints(q: np.ndarray) -> tuple[Any, Any]:
    q = np.asarray(q, float)
    if q.shape == (3,):
        x1, x2, _ = q.tolist()
        return x1, x2
    return q[..., 0], q[..., 1]


@dataclass(frozen=True, eq=False)
class Reached(EventBase):
    """Event max(|phi1 - w1|, |phi2 - w2|) / tol - 1: a :class:`Line` has reached its point."""

    system: ReducedSystem
    w1: float
    w2: float
    tol: float

    def __call__(self, q: np.ndarray) -> np.ndarray | float:
        x1, x2 = _joints(q)
        v = np.maximum(np.abs(x1 - self.w1), np.abs(x2 - self.w2)) / self.tol - 1.0
        return float(v) if np.ndim(v) == 0 else v

    def key(self) -> tuple[Any, ...]:
        return ("reached", self.w1, self.w2, self.tol)


@dataclass(frozen=True, eq=False)
class QuarterDone(EventBase):
    """Event: the phase s of an :class:`Ellipse` has passed (quarter + 1) pi/2. Its value is
    cos s, sin s, -cos s, -sin s for quarters 0..3: 1 where the quarter starts, 0 where it
    ends, continuous in between."""

    system: ReducedSystem
    path: Ellipse
    quarter: int

    def __call__(self, q: np.ndarray) -> np.ndarray | float:
        c, s = self.path.phase(*_joints(q))
        v = (c, s, -c, -s)[self.quarter]
        return float(v) if np.ndim(v) == 0 else v

    def key(self) -> tuple[Any, ...]:
        return ("quarter", self.path, self.quarter)


class JointPathController:
    """The :class:`~vcc_mj.core.control.Controller` of the baselines: the joint velocity of the
    segment's path, at most ``u_limit`` in every input (one factor for both inputs,
    :func:`~vcc_mj.core.control.scale_to_limit`), and, with ``accel``, at most

        v(d) = sqrt(start_speed^2 + 2 accel d),    d = max_i |phi_i - start_i|,

    where ``start`` is the point the path departs from (a :class:`Line`'s ``start``, an
    :class:`Ellipse`'s loop start). Along a path the speed max_i |phi_i_dot| bounds the rate of
    d, so the speed rises from ``start_speed`` at an acceleration of at most ``accel`` instead
    of stepping to the bound when a segment begins, and an ellipse, which ends where it started,
    slows down into its end the same way. One positive factor on both inputs only re-times the
    motion: the joint path, and so the loop's holonomy, is the law's own.

    Why: a velocity servo cannot follow a step of its set point; the PI servo of the MuJoCo
    plant (``mujoco.ki``) lags the step by about M_eff du / kv and then recovers that angle by
    passing the new set point (docs/physics.md), so a step to ``u_limit`` would take the joint
    above it.

    Parameters
    ----------
    system
        the reduced model the baseline plans on (its target ``qr``).
    gain
        rate at which the joints return to their path [1/s].
    u_limit
        bound on max_i |u_i| [the inputs' units], the one VCC gets.
    accel
        largest acceleration of a departure [the inputs' units per s]; None: none (the path's
        velocity from the first instant).
    start_speed
        speed at the start point itself [the inputs' units]; > 0 where ``accel`` is given (a
        joint exactly at its start must move).
    """

    def __init__(
        self,
        system: ReducedSystem,
        gain: float,
        u_limit: float,
        accel: float | None = None,
        start_speed: float = 0.0,
    ) -> None:
        self.system = system
        self.gain = float(gain)
        self.u_limit = float(u_limit)
        self.accel = None if accel is None else float(accel)
        self.start_speed = float(start_speed)
        if self.accel is not None and not (self.accel > 0 and self.start_speed > 0):
            raise ValueError(
                f"accel and start_speed must be > 0, got {self.accel!r}, {self.start_speed!r}"
            )

    def speed_limit(self, path: Line | Ellipse, x1: Any, x2: Any) -> Any:
        """The bound on max_i |u_i| at the joints (x1, x2) on ``path``: ``u_limit``, or less
        near the path's start (see the class docstring)."""
        start = path.start
        if self.accel is None or start is None:
            return self.u_limit
        d1, d2 = abs(x1 - start[0]), abs(x2 - start[1])
        if type(d1) is float and type(d2) is float:
            d = d1 if d1 >= d2 else d2
            return min(self.u_limit, math.sqrt(self.start_speed**2 + 2.0 * self.accel * d))
        v = np.sqrt(self.start_speed**2 + 2.0 * self.accel * np.maximum(d1, d2))
        return np.minimum(self.u_limit, v)

    def command(self, q: np.ndarray, segment: Segment) -> tuple[np.ndarray, np.ndarray]:
        """Input of shape (..., 2) and a NaN determinant (no decoupling matrix is inverted)."""
        if not isinstance(segment, PathSegment) or segment.path is None:
            raise ValueError(f"a baseline segment needs a joint path, got {segment!r}")
        x1, x2 = _joints(q)
        path = segment.path
        u1, u2 = path.velocity(x1, x2, self.gain)
        limit = self.speed_limit(path, x1, x2)
        if type(u1) is float and type(u2) is float:
            peak = max(abs(u1), abs(u2))
            f = limit / peak if peak > limit else 1.0
            return np.array([u1 * f, u2 * f]), np.float64(np.nan)
        u = np.stack(np.broadcast_arrays(u1, u2), axis=-1)
        u = scale_to_limit(u, limit if np.ndim(limit) == 0 else np.asarray(limit)[..., None])
        return u, np.full(u.shape[:-1], np.nan)

    def singularity_margin(self, q: np.ndarray, det: np.ndarray) -> np.ndarray:
        return np.full(np.shape(det), np.nan)

    def p2_margin(self, q: np.ndarray) -> np.ndarray:
        return np.full(np.shape(q)[:-1], np.nan)


__all__ = ["Ellipse", "JointPathController", "Line", "PathSegment", "QuarterDone", "Reached"]
