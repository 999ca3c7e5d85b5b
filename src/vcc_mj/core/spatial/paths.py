"""Joint paths of a spatial manoeuvre: straight legs and closed Fourier loops inside the box.

Every path is a function of s in [0, 1] returning (phi, dphi/ds), each (..., n), with batch
dimensions where its parameters have them (a batch of loops integrates in one pass,
:func:`vcc_mj.core.spatial.connection.holonomy`). The attitude a path turns the body by does not
depend on how fast it is traversed (the holonomy is geometric), so a manoeuvre is planned as a
curve and timed afterwards: traversed with the fastest joint at the speed bound u_max,

    t(s) = integral_0^s max_j |dphi_j/ds'| ds' / u_max                [s],

which honours |phi_dot_j| <= u_max on every joint at every instant (:func:`duration`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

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
    """A closed joint path based at ``center`` (n,) [rad], inside the box ``center +- half``:

        x_j(s) = sum_k a_kj (1 - cos 2 pi k s) + b_kj sin 2 pi k s,
        phi_j(s) = center_j + half_j tanh(x_j(s) / half_j)

    (the tanh keeps every joint strictly inside its range whatever the coefficients, so a
    Newton step on them can never leave the box; it is the identity to first order).

    Attributes
    ----------
    center, half
        (n,) [rad]: the base posture and the half-widths of the box around it.
    coef
        (..., 2 HARMONICS, n): a_1, b_1, a_2, b_2 per joint [rad]; batch dimensions first.
    """

    center: np.ndarray
    half: np.ndarray
    coef: np.ndarray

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
        t = np.tanh(x / self.half)
        return self.center + self.half * t, (1 - t * t) * dx

    def reversed(self) -> Loop:
        """The same loop traversed backwards (its holonomy is the inverse): the sine terms
        change sign, since x(1 - s) has them negated."""
        c = np.array(self.coef, float)
        c[..., 1::2, :] *= -1.0
        return Loop(self.center, self.half, c)


def speed_profile(path, samples: int = 257) -> tuple[np.ndarray, np.ndarray]:
    """s (samples,) and max_j |dphi_j/ds| (samples,) [rad per unit s] along a path (no batch)."""
    s = np.linspace(0.0, 1.0, samples)
    return s, np.max(np.abs(path(s)[1]), axis=-1)


def duration(path, u_max: float, samples: int = 257) -> float:
    """The time [s] to traverse ``path`` with its fastest joint at u_max [rad/s] (module
    docstring): Simpson's rule on max_j |dphi_j/ds| (a leg's is constant; a loop's is smooth
    but for the kinks where the fastest joint changes, so the rule is accurate to ~1e-6 s)."""
    s, v = speed_profile(path, samples)
    h = s[1] - s[0]
    integral = h / 3 * (v[0] + v[-1] + 4 * v[1:-1:2].sum() + 2 * v[2:-1:2].sum())
    return float(integral) / u_max


__all__ = ["HARMONICS", "Leg", "Loop", "duration", "speed_profile"]
