"""Joint paths of a spatial manoeuvre: straight legs and closed Fourier loops inside the box.

Every path is a function of s in [0, 1] returning (phi, dphi/ds), each (..., n), with batch
dimensions where its parameters have them (a batch of loops integrates in one pass,
:func:`vcc_mj.core.spatial.connection.holonomy`). The attitude a path turns the body by does not
depend on how fast it is traversed (the holonomy is geometric), so a manoeuvre is planned as a
curve and timed afterwards along its length in the joint-rate norm |.| of :func:`speed_norm`
(a smooth bound of the largest joint's rate), each segment from rest to rest on a trapezoidal
profile of that length with cruise speed u_max (:func:`ramp_time`, :func:`arc_at`): the joints'
rates are |phi_dot_j| <= |phi_dot| <= u_max at every instant, continuous across segments.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

#: The norm of the joint rates a path is timed by (:func:`speed_norm`).
P_NORM = 8
#: Harmonics of a loop: x(s) = sum_k a_k (1 - cos 2 pi k s) + b_k sin 2 pi k s.
HARMONICS = 2


@dataclass(frozen=True)
class Leg:
    """A straight joint path from ``start`` to ``end`` (n,) [rad]."""

    start: np.ndarray
    end: np.ndarray

    def __call__(self, s: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        s = np.asarray(s, float)[..., None]
        d = np.asarray(self.end, float) - np.asarray(self.start, float)
        return self.start + s * d, np.broadcast_to(d, (*s.shape[:-1], d.shape[-1]))


@dataclass(frozen=True)
class Loop:
    """A closed joint path based at ``base`` (n,) [rad] (default ``center``), inside the box
    ``center +- half``:

        x_j(s) = sum_k a_kj (1 - cos 2 pi k s) + b_kj sin 2 pi k s,
        phi_j(s) = center_j + half_j tanh(beta_j + x_j(s) / half_j),
        beta_j = atanh((base_j - center_j) / half_j)

    (the tanh keeps every joint strictly inside its range whatever the coefficients, so a
    Newton step on them can never leave the box; at the centre it is the identity to first
    order).

    Attributes
    ----------
    center, half
        (n,) [rad]: the centre and the half-widths of the box.
    coef
        (..., 2 HARMONICS, n): a_1, b_1, a_2, b_2 per joint [rad]; batch dimensions first.
    base
        (n,) [rad]: where the loop starts and ends, strictly inside the box (None: the centre).
    """

    center: np.ndarray
    half: np.ndarray
    coef: np.ndarray
    base: np.ndarray | None = None

    @property
    def end(self) -> np.ndarray:
        """Where the loop ends (and starts) [rad]."""
        return np.asarray(self.center if self.base is None else self.base, float)

    def __call__(self, s: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        s = np.asarray(s, float)
        c = np.asarray(self.coef, float)
        batch = c.shape[:-2]
        w = 2 * np.pi * s.reshape(s.shape + (1,) * (len(batch) + 1))
        x = np.zeros(s.shape + c.shape[:-2] + c.shape[-1:])
        dx = np.zeros_like(x)
        for k in range(1, HARMONICS + 1):
            a, b = c[..., 2 * k - 2, :], c[..., 2 * k - 1, :]
            ck, sk = np.cos(k * w), np.sin(k * w)
            x += a * (1 - ck) + b * sk
            dx += 2 * np.pi * k * (a * sk + b * ck)
        beta = 0.0 if self.base is None else np.arctanh((self.base - self.center) / self.half)
        t = np.tanh(beta + x / self.half)
        return self.center + self.half * t, (1 - t * t) * dx

    def reversed(self) -> Loop:
        """The same loop traversed backwards (its holonomy is the inverse): the sine terms
        change sign, since x(1 - s) has them negated."""
        c = np.array(self.coef, float)
        c[..., 1::2, :] *= -1.0
        return Loop(self.center, self.half, c, self.base)


def speed_norm(dphi: ArrayLike) -> np.ndarray:
    """The p-norm (p = :data:`P_NORM`) of joint rates (..., n) over the joints: at least
    max_j |dphi_j| (so a path timed by it keeps every joint within the bound) and at most
    n^(1/p) times it (1.19 for four joints), but smooth where the fastest joint changes -- a
    timing by the max itself has kinks there, and the set points of the other joints jump."""
    a = np.abs(np.asarray(dphi, float))
    m = np.max(a, axis=-1, keepdims=True)
    safe = np.where(m > 0, m, 1.0)
    return m[..., 0] * np.sum((a / safe) ** P_NORM, axis=-1) ** (1.0 / P_NORM)


def speed_profile(path, samples: int = 257) -> tuple[np.ndarray, np.ndarray]:
    """s (samples,) and the joint-rate norm |dphi/ds| (:func:`speed_norm`) (samples,) [rad per
    unit s] along a path (no batch)."""
    s = np.linspace(0.0, 1.0, samples)
    return s, speed_norm(path(s)[1])


def path_length(path, samples: int = 257) -> float:
    """The path's length in the joint-rate norm, integral of |dphi/ds| ds [rad] (Simpson's
    rule on a smooth integrand)."""
    s, v = speed_profile(path, samples)
    h = s[1] - s[0]
    return float(h / 3 * (v[0] + v[-1] + 4 * v[1:-1:2].sum() + 2 * v[2:-1:2].sum()))


def ramp_time(length: float, u_max: float, accel: float) -> float:
    """The time [s] of a trapezoidal speed profile over ``length`` [rad] (joint-rate norm):
    from rest to rest, accelerating at ``accel`` [rad/s^2] to u_max [rad/s] (a triangle when
    the path is too short to reach it). Every segment starts and ends at rest, so the joints'
    set points are continuous across segments (a velocity servo cannot follow a jump)."""
    if length <= u_max * u_max / accel:
        return 2.0 * float(np.sqrt(length / accel))
    return length / u_max + u_max / accel


def cruise_speed(path, u_max: float, accel: float, samples: int = 513) -> float:
    """The segment's cruise speed [rad/s]: u_max, or less where the path bends so sharply that
    at u_max the joints would accelerate by more than ``accel`` [rad/s^2] (a small loop at
    full speed): v = min(u_max, sqrt(accel / max_j |d^2 phi_j / d ell^2|)), ell the length in
    the joint-rate norm (second differences on ``samples`` points)."""
    if np.isinf(accel):
        return u_max
    s, v = speed_profile(path, samples)
    phi = path(s)[0]
    ell = np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * np.diff(s))])
    if ell[-1] <= 0:
        return u_max
    d1 = np.gradient(phi, ell, axis=0)
    d2 = np.gradient(d1, ell, axis=0)
    bend = float(np.max(np.abs(d2[1:-1]))) if len(s) > 2 else 0.0
    return u_max if bend <= 0 else min(u_max, float(np.sqrt(accel / bend)))


def duration(path, u_max: float, accel: float = np.inf, samples: int = 257) -> float:
    """The time [s] to traverse ``path`` with the joint-rate norm at most u_max [rad/s] (module
    docstring), on the trapezoidal profile of :func:`ramp_time` at the segment's
    :func:`cruise_speed` (``accel`` inf: at u_max throughout)."""
    length = path_length(path, samples)
    if np.isinf(accel):
        return length / u_max
    return ramp_time(length, cruise_speed(path, u_max, accel), accel)


def arc_at(
    t: ArrayLike, length: float, u_max: float, accel: float
) -> tuple[np.ndarray, np.ndarray]:
    """The distance travelled along a path [rad] (joint-rate norm) and its rate [rad/s] at
    times t [s] of the trapezoidal profile of :func:`ramp_time`."""
    t = np.asarray(t, float)
    T = ramp_time(length, u_max, accel)
    v = min(u_max, float(np.sqrt(length * accel)))  # the cruise (or peak) speed
    t1 = v / accel
    t = np.clip(t, 0.0, T)
    up = 0.5 * accel * t * t
    cruise = 0.5 * accel * t1 * t1 + v * (t - t1)
    down = length - 0.5 * accel * (T - t) ** 2
    arc = np.where(t < t1, up, np.where(t <= T - t1, cruise, down))
    return arc, np.maximum(0.0, np.minimum(np.minimum(accel * t, v), accel * (T - t)))


__all__ = [
    "HARMONICS",
    "Leg",
    "Loop",
    "arc_at",
    "cruise_speed",
    "duration",
    "path_length",
    "ramp_time",
    "speed_norm",
    "speed_profile",
]
