"""Joint paths of a spatial manoeuvre: straight legs and closed Fourier loops inside the box.

Every path is a function of s in [0, 1] returning (phi, dphi/ds), each (..., n), with batch
dimensions where its parameters have them (a batch of loops integrates in one pass,
:func:`vcc_mj.core.spatial.connection.holonomy`). The attitude a path turns the body by does not
depend on how fast it is traversed (the holonomy is geometric), so a manoeuvre is planned as a
curve and timed afterwards along its length in the joint-rate norm |.| of :func:`speed_norm`
(a smooth bound of the largest joint's rate) at u_max, so |phi_dot_j| <= |phi_dot| <= u_max at
every instant; or, for a plant whose servos need continuous set points, from rest to rest
within an acceleration bound too (:class:`SpeedProfile`).
"""

from __future__ import annotations

import math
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


def _simpson(v: np.ndarray) -> float:
    """Simpson's rule over s in [0, 1] on an odd number of equally spaced samples."""
    h = 1.0 / (len(v) - 1)
    return float(h / 3 * (v[0] + v[-1] + 4 * v[1:-1:2].sum() + 2 * v[2:-1:2].sum()))


def path_length(path, samples: int = 257) -> float:
    """The path's length in the joint-rate norm, integral of |dphi/ds| ds [rad] (Simpson's
    rule on a smooth integrand): the time at the speed bound is this over u_max."""
    return _simpson(speed_profile(path, samples)[1])


def joint_path_length(path, samples: int = 257) -> float:
    """The path's Euclidean length in joint space, integral of |dphi/ds|_2 ds [rad] (what
    the joints travel together; Simpson's rule)."""
    s = np.linspace(0.0, 1.0, samples)
    return _simpson(np.linalg.norm(path(s)[1], axis=-1))


class SpeedProfile:
    """The fastest timing of a path from rest to rest with |phi_dot_j| <= u_max [rad/s] and
    |phi_ddot_j| <= accel [rad/s^2] on every joint (a velocity servo cannot follow a jump).

    Along the length ell in the joint-rate norm (|dphi/d ell|_inf <= 1), phi_ddot =
    phi_ell ell_ddot + phi_ell_ell ell_dot^2: half the acceleration budget goes to each term,
    so the speed is capped where the path bends, v <= sqrt(accel / 2 / max_j |phi_ell_ell|), and
    the speed changes at most by accel / 2 (a forward pass from rest, a backward pass to rest on
    ``samples`` points: the time-optimal profile under these caps, to the grid's resolution).
    With accel inf the path runs at u_max throughout (a leg's time is its length over u_max).

    Attributes
    ----------
    s, ell, v, t
        (samples,): the path parameter, the length [rad], the speed d ell/dt [rad/s] and the
        time [s] at each grid point.
    """

    def __init__(self, path, u_max: float, accel: float = np.inf, samples: int = 1025) -> None:
        s, rate = speed_profile(path, samples)
        ell = np.concatenate([[0.0], np.cumsum(0.5 * (rate[1:] + rate[:-1]) * np.diff(s))])
        self.s, self.ell, self.rate = s, ell, rate
        if ell[-1] <= 0:
            self.v, self.t = np.zeros_like(s), np.zeros_like(s)
            return
        if np.isinf(accel):
            self.v = np.full_like(s, u_max)
            self.t = ell / u_max
            return
        phi = path(s)[0]
        d1 = np.gradient(phi, ell, axis=0)
        bend = np.max(np.abs(np.gradient(d1, ell, axis=0)), axis=-1)
        cap = np.minimum(u_max, np.sqrt(0.5 * accel / np.maximum(bend, 1e-300)))
        dl = np.diff(ell)
        # the two passes on Python floats (correctly rounded sqrt and squares, as numpy's):
        # a thousand numpy scalar operations each cost more than the rest of the profile
        w, step, a = cap.tolist(), dl.tolist(), float(accel)
        w[0] = w[-1] = 0.0
        for i in range(1, len(w)):  # from rest: v^2 grows by at most 2 (accel/2) d ell
            w[i] = min(w[i], math.sqrt(w[i - 1] ** 2 + a * step[i - 1]))
        for i in range(len(w) - 2, -1, -1):  # to rest
            w[i] = min(w[i], math.sqrt(w[i + 1] ** 2 + a * step[i]))
        v = np.array(w)
        self.v = v
        # time: d ell over the mean speed of each interval (the speed is linear in time there)
        self.t = np.concatenate([[0.0], np.cumsum(2.0 * dl / np.maximum(v[1:] + v[:-1], 1e-300))])

    @property
    def duration(self) -> float:
        """The time to traverse the path [s]."""
        return float(self.t[-1])

    def at(self, t: float) -> tuple[float, float]:
        """(s, ds/dt) at time t [s] (clamped to the path's time): within each grid interval
        the speed is linear in time (constant acceleration), the length quadratic."""
        s, sdot = self.timeline(np.array([float(t)]))
        return float(s[0]), float(sdot[0])

    def timeline(self, t: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """(s, ds/dt) at the times t (k,) [s], each as :meth:`at` (one pass over the times:
        what a plant's control instants along a segment need)."""
        t = np.clip(np.asarray(t, float), 0.0, self.duration)
        if self.duration <= 0:
            return np.where(t > 0, self.s[-1], self.s[0]), np.zeros_like(t)
        i = np.minimum(np.searchsorted(self.t, t, side="right") - 1, len(self.t) - 2)
        tau = t - self.t[i]
        span = self.t[i + 1] - self.t[i]
        acc = np.divide(self.v[i + 1] - self.v[i], span, out=np.zeros_like(span), where=span > 0)
        ell = self.ell[i] + self.v[i] * tau + 0.5 * acc * tau * tau
        vk = self.v[i] + acc * tau
        sk = np.interp(ell, self.ell, self.s)
        rate = np.interp(sk, self.s, self.rate)
        return sk, np.divide(vk, rate, out=np.zeros_like(vk), where=rate > 0)


def duration(path, u_max: float, accel: float = np.inf) -> float:
    """The time [s] to traverse ``path`` within the joint-speed bound u_max [rad/s] and (if
    finite) the joint acceleration bound ``accel`` [rad/s^2] (:class:`SpeedProfile`; with accel
    inf its length over u_max, by Simpson's rule)."""
    if np.isinf(accel):
        return path_length(path) / u_max
    return SpeedProfile(path, u_max, accel).duration


__all__ = [
    "HARMONICS",
    "Leg",
    "Loop",
    "SpeedProfile",
    "duration",
    "joint_path_length",
    "path_length",
    "speed_norm",
    "speed_profile",
]
