"""Hopping robot in flight (Section 3, Fig. 2): prismatic lower leg l and waist hinge psi.

q = (l, psi, theta): l [m] is the lower-leg extension, psi [rad] the waist angle between body and
upper leg, theta [rad] the absolute body angle. Conservation of angular momentum, eqs. (33)-(34):
a(psi, l) theta_dot + b(psi) l_dot + c(psi, l) psi_dot = 0, where a, b, c are m0 times the
inertias (m0 = m1 + m2 + M): the physical angular momentum about the system CG is A q_dot / m0.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike

from ..first_integral import ClosedForm, integrand
from ..floatmath import cos, plain, sin, sq
from .base import ReducedSystem, as_params, coords, full_like, scalar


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
    lower_bounds: ClassVar[dict[str, float]] = {"l": 0.0}  # the lower leg's length [m]

    def __init__(self, params: dict, qr: ArrayLike) -> None:
        p = as_params(params)
        self.params = p
        M, J, r, m1, m2, d = (p[k] for k in ("M", "J", "r", "m1", "m2", "d"))
        self.m0 = m1 + m2 + M
        self.c3 = M * (m1 + m2) * r**2
        # constants of eq. (34), each the leading factors of its term (the same products)
        self._m0J = self.m0 * J
        self._m1Mr = m1 * M * r
        self._c1_ll = m1 * (m2 + M)
        self._c1_0 = (m1 * m2 + 4 * m1 * M + m2 * M) * d**2
        self._c1_l = 2 * m1 * (m2 + 2 * M)
        self._rM, self._2d, self._m2d = r * M, 2 * d, m2 * d
        self._d = d
        # np.float64: its square is pow(l_r, 2), as the float l_r of the formula always had
        lr = np.float64(np.asarray(qr, float)[0])
        # eq. (38): a_hat = alpha + beta cos psi, c_hat = gamma + eta cos psi, at l = l_r
        c1r, c2r = plain(self.c1(lr)), plain(self.c2(lr))
        self.alpha = self._m0J + c1r + self.c3
        self.beta = 2 * c2r
        self.gamma = c1r
        self.eta = c2r
        self._g = ClosedForm(
            self.alpha, self.beta, self.gamma, self.eta, "hopping robot at l = l_r"
        )
        super().__init__(params, qr)

    # eq. (34)
    def c1(self, l: ArrayLike) -> np.ndarray:
        return self._c1_ll * sq(l) + self._c1_0 + self._c1_l * l * self._d

    def c2(self, l: ArrayLike) -> np.ndarray:
        return self._rM * (self.params["m1"] * (l + self._2d) + self._m2d)

    def _abc(self, x: tuple) -> tuple:
        l, psi = x[0], x[1]
        c1, c2 = self.c1(l), self.c2(l)
        cp = cos(psi)
        a = self._m0J + c1 + 2 * c2 * cp + self.c3
        b = self._m1Mr * sin(psi)
        c = c1 + c2 * cp
        return a, b, c

    def abc(self, q: ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """a(psi, l), b(psi), c(psi, l) of eq. (34)."""
        return tuple(scalar(v) for v in self._abc(coords(q)))

    def _A(self, x: tuple) -> tuple:
        a, b, c = self._abc(x)
        return b, c, a

    def momentum_scale(self) -> np.ndarray:
        return self.m0

    def a_hat(self, psi: ArrayLike) -> np.ndarray:
        return self.alpha + self.beta * cos(psi)

    def c_hat(self, psi: ArrayLike) -> np.ndarray:
        return self.gamma + self.eta * cos(psi)

    def g(self, psi: ArrayLike) -> np.ndarray:
        """Eq. (40), continuous over turns: g'(psi) = c_hat / a_hat."""
        return self._g(psi)

    def _D(self, x: tuple) -> Any:
        a, _, c = self._abc(x)
        psi = x[1]
        return a * self.c_hat(psi) - self.a_hat(psi) * c

    def D(self, q: ArrayLike) -> np.ndarray:
        """D = a c_hat - a_hat c (eq. 43), computed from eq. (34), not from the printed h1, h2."""
        return scalar(self._D(coords(q)))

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

    def _F(self, x: tuple) -> Any:
        return x[2] + self._g(x[1])

    def _dF(self, x: tuple) -> tuple:
        psi = x[1]
        slope = integrand(psi, self.alpha, self.beta, self.gamma, self.eta)
        return full_like(0.0, psi), slope, full_like(1.0, psi)
