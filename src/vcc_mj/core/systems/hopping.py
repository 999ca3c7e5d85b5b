"""Hopping robot in flight (Section 3, Fig. 2): prismatic lower leg l and waist hinge psi.

q = (l, psi, theta): l [m] is the lower-leg extension, psi [rad] the waist angle between body and
upper leg, theta [rad] the absolute body angle. Conservation of angular momentum, eqs. (33)-(34):
a(psi, l) theta_dot + b(psi) l_dot + c(psi, l) psi_dot = 0, where a, b, c are m0 times the
inertias (m0 = m1 + m2 + M): the physical angular momentum about the system CG is A q_dot / m0.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ..first_integral import check_closed_form, closed_form_integral, integrand
from .base import ReducedSystem, as_params


class HoppingRobot(ReducedSystem):
    """Reduced model of eqs. (33)-(35) with the VCC design of eqs. (36)-(49).

    H = l - l_r (eq. 36), F = theta + g(psi) (eq. 39) with g of eq. (40), where the hat quantities
    are taken at l = l_r (the paper sets l_r = 0 "without loss of generality"; here any l_r works),
    and N = psi (eq. 48).
    """

    name = "hopping_robot"
    coordinates = ("l", "psi", "theta")
    zero_dynamics = "psi"
    constrained = "l"
    inputs = ("l_dot", "psi_dot")
    angles = ("psi", "theta")

    def __init__(self, params: dict, qr: ArrayLike) -> None:
        p = as_params(params)
        self.params = p
        M, J, r, m1, m2, _d = (p[k] for k in ("M", "J", "r", "m1", "m2", "d"))
        self.m0 = m1 + m2 + M
        self.c3 = M * (m1 + m2) * r**2
        lr = float(np.asarray(qr, float)[0])
        # eq. (38): a_hat = alpha + beta cos psi, c_hat = gamma + eta cos psi, at l = l_r
        c1r, c2r = self.c1(lr), self.c2(lr)
        self.alpha = self.m0 * J + c1r + self.c3
        self.beta = 2 * c2r
        self.gamma = c1r
        self.eta = c2r
        check_closed_form(self.alpha, self.beta, "hopping robot at l = l_r")
        super().__init__(params, qr)

    # eq. (34)
    def c1(self, l: ArrayLike) -> np.ndarray:
        p = self.params
        m1, m2, M, d = p["m1"], p["m2"], p["M"], p["d"]
        return (
            m1 * (m2 + M) * l**2
            + (m1 * m2 + 4 * m1 * M + m2 * M) * d**2
            + 2 * m1 * (m2 + 2 * M) * l * d
        )

    def c2(self, l: ArrayLike) -> np.ndarray:
        p = self.params
        return p["r"] * p["M"] * (p["m1"] * (l + 2 * p["d"]) + p["m2"] * p["d"])

    def abc(self, q: ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """a(psi, l), b(psi), c(psi, l) of eq. (34)."""
        q = np.asarray(q, float)
        l, psi = q[..., 0], q[..., 1]
        c1, c2 = self.c1(l), self.c2(l)
        cp = np.cos(psi)
        a = self.m0 * self.params["J"] + c1 + 2 * c2 * cp + self.c3
        b = self.params["m1"] * self.params["M"] * self.params["r"] * np.sin(psi)
        c = c1 + c2 * cp
        return a, b, c

    def A(self, q: ArrayLike) -> np.ndarray:
        a, b, c = self.abc(q)
        return np.stack([b, c, a], axis=-1)

    def momentum_scale(self) -> np.ndarray:
        return self.m0

    def a_hat(self, psi: ArrayLike) -> np.ndarray:
        return self.alpha + self.beta * np.cos(psi)

    def c_hat(self, psi: ArrayLike) -> np.ndarray:
        return self.gamma + self.eta * np.cos(psi)

    def g(self, psi: ArrayLike) -> np.ndarray:
        """Eq. (40), continuous over turns: g'(psi) = c_hat / a_hat."""
        return closed_form_integral(psi, self.alpha, self.beta, self.gamma, self.eta)

    def D(self, q: ArrayLike) -> np.ndarray:
        """D = a c_hat - a_hat c (eq. 43), computed from eq. (34), not from the printed h1, h2."""
        a, _, c = self.abc(q)
        psi = np.asarray(q, float)[..., 1]
        return a * self.c_hat(psi) - self.a_hat(psi) * c

    def h1_h2(self, l: ArrayLike = 0.0, *, printed: bool = False) -> tuple[np.ndarray, np.ndarray]:
        """h1, h2 with D = -m1 (l - l_r) (h1 + h2 cos psi) for l_r = 0 (eq. 43).

        ``printed=True`` gives the expressions as printed in the paper; the default gives the
        ones that follow from eq. (34). They differ in h2's l-term: the paper prints
        (m2 + M)(2 m1 + M) l where eq. (34) gives (m2 + M)(2 m1 + m2) l (checked symbolically in
        tests/test_hopping.py). At l = 0 -- the value that decides P2, eq. (45) -- both agree.
        """
        p = self.params
        M, J, r, m1, m2, d = (p[k] for k in ("M", "J", "r", "m1", "m2", "d"))
        l = np.asarray(l, float)
        Jt = self.m0 * J + M * (m1 + m2) * r**2
        h1 = Jt * ((m2 + M) * l + 2 * (m2 + 2 * M) * d)
        lcoef = (m2 + M) * (2 * m1 + M) if printed else (m2 + M) * (2 * m1 + m2)
        h2 = (
            M * r * d * (lcoef * l + (3 * m1 * m2 + 2 * m2**2 + 4 * m1 * M + 3 * m2 * M) * d)
            + M * r * Jt
        )
        return h1, h2

    def F(self, q: ArrayLike) -> np.ndarray:
        q = np.asarray(q, float)
        return q[..., 2] + self.g(q[..., 1])

    def dF(self, q: ArrayLike) -> np.ndarray:
        q = np.asarray(q, float)
        psi = q[..., 1]
        slope = integrand(psi, self.alpha, self.beta, self.gamma, self.eta)
        return np.stack([np.zeros_like(psi), slope, np.ones_like(psi)], axis=-1)
