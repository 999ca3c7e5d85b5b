"""Two-arm space robot (Section 4, Fig. 4): arm hinges psi1, psi2 at +-r from the body CG.

q = (psi1, psi2, theta) [rad]. Conservation of angular momentum, eq. (50):
a(psi1, psi2) theta_dot - b psi1_dot - c psi2_dot = 0 -- the arm angles are measured in the sense
opposite to theta. a, b, c are m0 times the inertias (m0 = m1 + m2 + M).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..first_integral import ClosedForm, integrand
from ..floatmath import cos, plain, sin
from .base import ReducedSystem, as_params, coords, full_like, scalar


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
        # plain floats (np.float64 arithmetic costs several times a float's on one state)
        self.W1, self.W2, self.W3, self.W5, self.W6, self.R, self.phi = (
            plain(v) for v in (self.W1, self.W2, self.W3, self.W5, self.W6, self.R, self.phi)
        )
        self._half_R = 0.5 * self.R
        self._G = ClosedForm(self.W1, self.R, self.W4, 0.5 * self.R, "space robot at psi1 = psi1r")
        # constants of eq. (50): a = a0 + a1 cos psi1 + a2 cos psi2 + a12 cos(psi1 - psi2), ...
        # (each the leading terms or factors of the formula, so the same roundings)
        self._a0 = (
            self.m0 * J
            + m1 * M * (l1**2 + r**2)
            + m1 * m2 * (l1**2 + l2**2 + 4 * r**2)
            + m2 * M * (l2**2 + r**2)
        )
        self._a1 = 2 * m1 * l1 * r * (M + 2 * m2)
        self._a2 = 2 * m2 * l2 * r * (M + 2 * m1)
        self._a12 = 2 * m1 * m2 * l1 * l2
        self._b0 = m1 * (M + m2) * l1**2
        self._b1 = m1 * l1 * r * (M + 2 * m2)
        self._bc12 = m1 * m2 * l1 * l2
        self._c0 = m2 * (M + m1) * l2**2
        self._c2 = m2 * l2 * r * (M + 2 * m1)
        super().__init__(params, qr)

    def kernel_constants(self) -> dict[str, float]:
        """The constants every formula of the model reads (eq. 50's a, b, c, eq. 52's W and
        its closed form), as floats by name: a compiled closed loop
        (:mod:`vcc_mj.sim.plants.compiled`) evaluates the same formulas from them. Only for
        scalar parameters (one robot)."""
        g = self._G
        out = {
            k: float(getattr(self, "_" + k))
            for k in ("a0", "a1", "a2", "a12", "b0", "b1", "bc12", "c0", "c2", "half_R")
        }
        out.update(W1=float(self.W1), R=float(self.R), W4=float(self.W4), phi=float(self.phi))
        out.update(c_lin=float(g.c_lin), c_atan=float(g.c_atan), k=float(g.k), e=float(g.e))
        out.update(e2=float(g.e2), alpha=float(g.alpha), gamma=float(g.gamma), eta=float(g.eta))
        out["small"] = float(bool(g.small))
        return out

    def _abc(self, x: tuple) -> tuple:
        p1, p2 = x[0], x[1]
        c1, c2, c12 = cos(p1), cos(p2), cos(p1 - p2)
        a = self._a0 + self._a1 * c1 + self._a2 * c2 + self._a12 * c12
        b = self._b0 + self._b1 * c1 + self._bc12 * c12
        c = self._c0 + self._c2 * c2 + self._bc12 * c12
        return a, b, c

    def abc(self, q: ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """a, b, c of eq. (50)."""
        return tuple(scalar(v) for v in self._abc(coords(q)))

    def _A(self, x: tuple) -> tuple:
        a, b, c = self._abc(x)
        return -b, -c, a

    def momentum_scale(self) -> np.ndarray:
        return self.m0

    def a_hat(self, psi2: ArrayLike) -> np.ndarray:
        return self.W1 + self.W2 * cos(psi2) + self.W3 * sin(psi2)

    def c_hat(self, psi2: ArrayLike) -> np.ndarray:
        return self.W4 + self.W5 * cos(psi2) + self.W6 * sin(psi2)

    def G(self, psi2: ArrayLike) -> np.ndarray:
        """Antiderivative of c_hat/a_hat (eq. 52), continuous over turns."""
        if type(psi2) is not float:
            psi2 = np.asarray(psi2, float)
        return self._G(psi2 - self.phi)

    def _D(self, x: tuple) -> Any:
        a, _, c = self._abc(x)
        psi2 = x[1]
        return self.a_hat(psi2) * c - self.c_hat(psi2) * a

    def D(self, q: ArrayLike) -> np.ndarray:
        """D = a_hat c - c_hat a (eq. 54)."""
        return scalar(self._D(coords(q)))

    def _F(self, x: tuple) -> Any:
        return x[2] - self.G(x[1])

    def _dF(self, x: tuple) -> tuple:
        psi2 = x[1]
        slope = integrand(psi2 - self.phi, self.W1, self.R, self.W4, self._half_R)
        return full_like(0.0, psi2), -slope, full_like(1.0, psi2)
