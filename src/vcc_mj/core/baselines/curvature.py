"""The body angle as a connection on the joint plane, and what a closed joint loop turns it by.

With zero angular momentum every reduced model of :mod:`vcc_mj.core.systems` gives the body
angle's rate from the joint speeds alone, theta_dot = J1(phi) phi1_dot + J2(phi) phi2_dot, where
(J1, J2) is the last row of B(q) (eq. 3) and phi = (q1, q2) are the actuated coordinates (none of
the three B depends on theta). Around a closed joint loop C bounding the region A, Green's
theorem turns the line integral into an area integral (Reyhanoglu & McClamroch 1992):

    delta theta = oint_C J . dphi = iint_A kappa dphi1 dphi2,
    kappa = dJ2/dphi1 - dJ1/dphi2                       [rad per unit of phi1 phi2],

C counterclockwise in the (phi1, phi2) plane. tests/test_baselines.py checks the area integral
against integrating the reduced model around loops.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ..systems.base import ReducedSystem

#: Relative step of the central differences of J [unit of each joint].
_FD_STEP = 1e-5
#: Gauss-Legendre nodes per axis of a rectangle's area integral (kappa is smooth).
QUADRATURE_NODES = 16


def connection(system: ReducedSystem, phi1: ArrayLike, phi2: ArrayLike) -> np.ndarray:
    """(J1, J2) = B(q)[2, :] at the joints (phi1, phi2), shape (..., 2)."""
    phi1, phi2 = np.broadcast_arrays(np.asarray(phi1, float), np.asarray(phi2, float))
    q = np.stack([phi1, phi2, np.zeros_like(phi1)], axis=-1)
    return np.asarray(system.B(q), float)[..., 2, :]


def curvature(system: ReducedSystem, phi1: ArrayLike, phi2: ArrayLike) -> np.ndarray:
    """kappa = dJ2/dphi1 - dJ1/dphi2 at (phi1, phi2) (central differences), shape (...)."""
    phi1, phi2 = np.asarray(phi1, float), np.asarray(phi2, float)
    h1 = _FD_STEP * np.maximum(1.0, np.abs(phi1))
    h2 = _FD_STEP * np.maximum(1.0, np.abs(phi2))
    dJ2 = connection(system, phi1 + h1, phi2)[..., 1] - connection(system, phi1 - h1, phi2)[..., 1]
    dJ1 = connection(system, phi1, phi2 + h2)[..., 0] - connection(system, phi1, phi2 - h2)[..., 0]
    return dJ2 / (2 * h1) - dJ1 / (2 * h2)


def rectangle_holonomy(
    system: ReducedSystem,
    corner: ArrayLike,
    h1: ArrayLike,
    h2: ArrayLike,
    nodes: int = QUADRATURE_NODES,
) -> np.ndarray:
    """The body-angle change of the rectangular joint loop from ``corner`` (phi1, phi2): phi1 by
    h1 (phi2 held), phi2 by h2, phi1 back, phi2 back -- the integral of kappa over
    [phi1, phi1 + h1] x [phi2, phi2 + h2] with oriented limits (counterclockwise for h1, h2 > 0).
    h1, h2 may be arrays (broadcast together); Gauss-Legendre with ``nodes`` per axis."""
    x, w = np.polynomial.legendre.leggauss(nodes)
    s, ws = 0.5 * (x + 1.0), 0.5 * w  # nodes and weights on [0, 1]
    h1, h2 = np.broadcast_arrays(np.asarray(h1, float), np.asarray(h2, float))
    p1 = corner[0] + h1[..., None, None] * s[:, None]
    p2 = corner[1] + h2[..., None, None] * s[None, :]
    k = curvature(system, p1, p2)
    return h1 * h2 * np.einsum("...ij,i,j->...", k, ws, ws)


def ellipse_area(a1: ArrayLike, a2: ArrayLike) -> np.ndarray:
    """Signed area (counterclockwise positive) of the loop phi = c + (-a1 cos s, a2 sin s),
    s from 0 to 2 pi, with signed semi-axes a1, a2: oint phi1 dphi2 = -pi a1 a2."""
    return -np.pi * np.asarray(a1, float) * np.asarray(a2, float)


__all__ = ["connection", "curvature", "ellipse_area", "rectangle_holonomy"]
