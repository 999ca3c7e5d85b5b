"""The 3-state chained form of Section 2.3 (eqs. 20-32): a test bench without P2 and P3."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .base import ReducedSystem, full_like


class ChainedForm(ReducedSystem):
    """q_dot = [u1, u2, q2 u1] (eq. 20), from A(q) q_dot = q3_dot - q2 q1_dot = 0 (eq. 21).

    Control constraint H = q2 - q2r (eq. 22), first integral F = q3 - q2r q1 (eq. 24),
    zero dynamics N = q1 (eq. 30).
    """

    name = "chained_form"
    coordinates = ("q1", "q2", "q3")
    zero_dynamics = "q1"
    constrained = "q2"
    inputs = ("u1", "u2")

    def _A(self, x: tuple) -> tuple:
        q2 = x[1]
        return -q2, full_like(0.0, q2), full_like(1.0, q2)

    def _F(self, x: tuple) -> Any:
        return x[2] - self._qr[1] * x[0]

    def _dF(self, x: tuple) -> tuple[float, float, float]:
        return (-self._qr[1], 0.0, 1.0)

    def dF(self, q: ArrayLike) -> np.ndarray:
        return np.broadcast_to(np.array(self._dF(())), np.shape(q)).copy()
