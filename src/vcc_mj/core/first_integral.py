r"""Closed-form first integral of the constrained momentum balance (eqs. 38-40 and 52).

The integrand is :math:`(\gamma+\eta\cos x)/(\alpha+\beta\cos x)`.

Both robots reduce, once the control constraint holds, to this one quadrature:

* hopping robot, eq. (38)-(40): :math:`\hat a(\psi) = \alpha + \beta\cos\psi`,
  :math:`\hat c(\psi) = \gamma + \eta\cos\psi`;
* space robot, eq. (52):
  :math:`W_2\cos\psi_2 + W_3\sin\psi_2 = R\cos(\psi_2-\varphi)` with
  :math:`R = \sqrt{W_2^2+W_3^2}`, :math:`\varphi = \operatorname{atan2}(W_3, W_2)`, and since
  :math:`W_5 = W_2/2`, :math:`W_6 = W_3/2` the numerator is
  :math:`W_4 + \tfrac{R}{2}\cos(\psi_2-\varphi)`:
  the same integral with :math:`\alpha=W_1, \beta=R, \gamma=W_4, \eta=R/2`.

The antiderivative (eq. 40) is made continuous over any number of turns as the paper's footnote
says: on :math:`(2m-1)\pi \le x \le (2m+1)\pi` the arctan is shifted by :math:`m\pi`.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from ..errors import ClosedFormError
from .floatmath import atan2, cos, div, floor, plain, sin

# Below this |beta|/alpha the split eta/beta * x + (gamma - eta*alpha/beta) * I(x) loses digits
# to cancellation; the series in beta is used instead (error ~ (beta/alpha)^3, far below 1e-12).
_SMALL_BETA = 1e-6

_PI = math.pi
_TWO_PI = 2 * math.pi
_INF, _NAN = math.inf, math.nan


def check_closed_form(alpha: ArrayLike, beta: ArrayLike, where: str = "") -> None:
    """Raise :class:`ClosedFormError` unless ``alpha > |beta|`` (the integrand has no pole)."""
    a, b = np.asarray(alpha, float), np.asarray(beta, float)
    bad = ~(a > np.abs(b))
    if np.any(bad):
        ai, bi = (
            float(np.broadcast_to(a, bad.shape)[bad].flat[0]),
            float(np.broadcast_to(b, bad.shape)[bad].flat[0]),
        )
        raise ClosedFormError(
            f"{where + ': ' if where else ''}the closed-form first integral (eq. 40) needs "
            f"alpha > |beta|, got alpha = {ai:.6g}, beta = {bi:.6g}: the reduced inertia "
            "alpha + beta cos(psi) would vanish for some psi"
        )


def integrand(x: ArrayLike, alpha: ArrayLike, beta: ArrayLike, gamma: ArrayLike, eta: ArrayLike):
    """:math:`(\\gamma + \\eta\\cos x)/(\\alpha + \\beta\\cos x)`, the slope of the integral."""
    cx = cos(x)
    return div(gamma + eta * cx, alpha + beta * cx)


def unwrapped_half_angle_atan(x: ArrayLike, k: ArrayLike) -> np.ndarray:
    """:math:`\\tan^{-1}(k\\tan(x/2))` continued across every branch point (paper's footnote).

    With :math:`m = \\lfloor (x+\\pi)/2\\pi \\rfloor` and :math:`y = x - 2m\\pi \\in [-\\pi, \\pi)`,
    the value is :math:`m\\pi + \\operatorname{atan2}(k\\sin(y/2), \\cos(y/2))`; ``atan2`` avoids
    evaluating tan at its poles, and the pieces join continuously at :math:`y = \\pm\\pi`.
    """
    return _half_angle_atan(np.asarray(x, float), k)


def _half_angle_atan(x, k):
    m = floor((x + _PI) / _TWO_PI)
    y = x - _TWO_PI * m
    return m * _PI + atan2(k * sin(y / 2), cos(y / 2))


class ClosedForm:
    """:math:`g(x)` of eq. (40) for fixed alpha, beta, gamma, eta (see
    :func:`closed_form_integral`): the constants that depend only on them are computed once, so
    the reduced models evaluate their first integral at every state for the cost of the terms in
    x. Call it with an array or, for one state, a float.

    Raises
    ------
    ClosedFormError
        if ``alpha <= |beta|`` anywhere.
    """

    def __init__(
        self, alpha: ArrayLike, beta: ArrayLike, gamma: ArrayLike, eta: ArrayLike, where: str = ""
    ) -> None:
        alpha, beta = np.asarray(alpha, float), np.asarray(beta, float)
        gamma, eta = np.asarray(gamma, float), np.asarray(eta, float)
        check_closed_form(alpha, beta, where)
        small = np.abs(beta) < _SMALL_BETA * alpha
        safe_beta = np.where(small, 1.0, beta)
        s = np.sqrt(alpha**2 - beta**2)
        e = beta / alpha
        #: where the series in beta = e alpha replaces the split (a bool or an array of them)
        self.small = bool(small) if small.ndim == 0 else small
        self._any_small = bool(np.any(small))
        self._all_small = bool(np.all(small))
        self.alpha, self.gamma, self.eta = plain(alpha), plain(gamma), plain(eta)
        self.k = plain(np.sqrt((alpha - beta) / (alpha + beta)))
        self.e, self.e2 = plain(e), plain(e**2)
        # exact = eta / beta * x + 2 (gamma - eta alpha / beta) / s * atan(...)
        self.c_lin = plain(eta / safe_beta)
        self.c_atan = plain(2 * (gamma - eta * alpha / safe_beta) / s)

    def __call__(self, x):
        if type(x) is not float:
            x = np.asarray(x, float)
        if not self._any_small:
            return self._exact(x)
        if self._all_small:
            return self._series(x)
        return np.where(self.small, self._series(x), self._exact(x))

    def _exact(self, x):
        return self.c_lin * x + self.c_atan * _half_angle_atan(x, self.k)

    def _series(self, x):
        # second-order series in e = beta/alpha of 1/(alpha + beta cos x), integrated term by term
        e, alpha = self.e, self.alpha
        i0 = x
        i1 = -sin(x)
        i2 = x / 2 + sin(2 * x) / 4
        inv = (i0 + e * i1 + self.e2 * i2) / alpha  # integral of 1/(alpha + beta cos)
        cos_inv = (sin(x) - e * i2) / alpha  # integral of cos/(alpha + beta cos), O(e^2) error
        return self.gamma * inv + self.eta * cos_inv


def closed_form_integral(
    x: ArrayLike, alpha: ArrayLike, beta: ArrayLike, gamma: ArrayLike, eta: ArrayLike
) -> np.ndarray:
    """:math:`g(x) = \\int_0^x (\\gamma+\\eta\\cos s)/(\\alpha+\\beta\\cos s)\\,ds`, eq. (40).

    Continuous over any number of turns, ``g(0) = 0``. Broadcasts over all arguments, so a
    batch of states or of parameters is evaluated in one call (:class:`ClosedForm` keeps the
    parameters' constants for many calls).

    Raises
    ------
    ClosedFormError
        if ``alpha <= |beta|`` anywhere.
    """
    return ClosedForm(alpha, beta, gamma, eta)(np.asarray(x, float))
