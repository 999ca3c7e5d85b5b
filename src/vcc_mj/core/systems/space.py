"""Two-arm space robot (Section 4, Fig. 4): arm hinges psi1, psi2 at +-r from the body CG.

q = (psi1, psi2, theta) [rad]. Conservation of angular momentum, eq. (50):
a(psi1, psi2) theta_dot - b psi1_dot - c psi2_dot = 0 -- the arm angles are measured in the sense
opposite to theta. a, b, c are m0 times the inertias (m0 = m1 + m2 + M).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ..first_integral import check_closed_form, closed_form_integral, integrand
from .base import ReducedSystem, as_params


class SpaceRobot(ReducedSystem):
    """Reduced model of eq. (50) with the VCC design of eqs. (51)-(55).

    H = psi1 - psi1r (eq. 51); F = theta - G(psi2) with G' = c_hat / a_hat (eq. 52), hats at
    psi1 = psi1r; N = psi2.
    """

    name = "space_robot"
    coordinates = ("psi1", "psi2", "theta")
    zero_dynamics = "psi2"
    constrained = "psi1"
    inputs = ("psi1_dot", "psi2_dot")
    angles = ("psi1", "psi2", "theta")

    def __init__(self, params: dict, qr: ArrayLike) -> None:
        p = as_params(params)
        self.params = p
        M, J, r, m1, m2, l1, l2 = (p[k] for k in ("M", "J", "r", "m1", "m2", "l1", "l2"))
        self.m0 = m1 + m2 + M
        psi1r = float(np.asarray(qr, float)[0])
        # eq. (52)
        self.W1 = (
            self.m0 * J
            + m1 * M * (l1**2 + r**2)
            + m1 * m2 * (l1**2 + l2**2 + 4 * r**2)
            + m2 * M * (l2**2 + r**2)
            + 2 * m1 * l1 * r * (M + 2 * m2) * np.cos(psi1r)
        )
        self.W2 = 2 * m2 * l2 * ((M + 2 * m1) * r + m1 * l1 * np.cos(psi1r))
        self.W3 = 2 * m1 * m2 * l1 * l2 * np.sin(psi1r)
        self.W4 = m2 * (M + m1) * l2**2
        self.W5 = 0.5 * self.W2
        self.W6 = 0.5 * self.W3
        # W2 cos + W3 sin = R cos(psi2 - phi): reduces eq. (52) to the integral of eq. (40)
        self.R = np.hypot(self.W2, self.W3)
        self.phi = np.arctan2(self.W3, self.W2)
        check_closed_form(self.W1, self.R, "space robot at psi1 = psi1r")
        super().__init__(params, qr)

    def abc(self, q: ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """a, b, c of eq. (50)."""
        p = self.params
        M, J, r, m1, m2, l1, l2 = (p[k] for k in ("M", "J", "r", "m1", "m2", "l1", "l2"))
        q = np.asarray(q, float)
        p1, p2 = q[..., 0], q[..., 1]
        c1, c2, c12 = np.cos(p1), np.cos(p2), np.cos(p1 - p2)
        a = (
            self.m0 * J
            + m1 * M * (l1**2 + r**2)
            + m1 * m2 * (l1**2 + l2**2 + 4 * r**2)
            + m2 * M * (l2**2 + r**2)
            + 2 * m1 * l1 * r * (M + 2 * m2) * c1
            + 2 * m2 * l2 * r * (M + 2 * m1) * c2
            + 2 * m1 * m2 * l1 * l2 * c12
        )
        b = m1 * (M + m2) * l1**2 + m1 * l1 * r * (M + 2 * m2) * c1 + m1 * m2 * l1 * l2 * c12
        c = m2 * (M + m1) * l2**2 + m2 * l2 * r * (M + 2 * m1) * c2 + m1 * m2 * l1 * l2 * c12
        return a, b, c

    def A(self, q: ArrayLike) -> np.ndarray:
        a, b, c = self.abc(q)
        return np.stack([-b, -c, a], axis=-1)

    def momentum_scale(self) -> np.ndarray:
        return self.m0

    def a_hat(self, psi2: ArrayLike) -> np.ndarray:
        return self.W1 + self.W2 * np.cos(psi2) + self.W3 * np.sin(psi2)

    def c_hat(self, psi2: ArrayLike) -> np.ndarray:
        return self.W4 + self.W5 * np.cos(psi2) + self.W6 * np.sin(psi2)

    def G(self, psi2: ArrayLike) -> np.ndarray:
        """Antiderivative of c_hat/a_hat (eq. 52), continuous over turns."""
        return closed_form_integral(
            np.asarray(psi2, float) - self.phi, self.W1, self.R, self.W4, 0.5 * self.R
        )

    def D(self, q: ArrayLike) -> np.ndarray:
        """D = a_hat c - c_hat a (eq. 54)."""
        a, _, c = self.abc(q)
        psi2 = np.asarray(q, float)[..., 1]
        return self.a_hat(psi2) * c - self.c_hat(psi2) * a

    def F(self, q: ArrayLike) -> np.ndarray:
        q = np.asarray(q, float)
        return q[..., 2] - self.G(q[..., 1])

    def dF(self, q: ArrayLike) -> np.ndarray:
        q = np.asarray(q, float)
        psi2 = q[..., 1]
        slope = integrand(psi2 - self.phi, self.W1, self.R, self.W4, 0.5 * self.R)
        return np.stack([np.zeros_like(psi2), -slope, np.ones_like(psi2)], axis=-1)
