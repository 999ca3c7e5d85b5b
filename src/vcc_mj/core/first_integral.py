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

import numpy as np
from numpy.typing import ArrayLike

from ..errors import ClosedFormError

# Below this |beta|/alpha the split eta/beta * x + (gamma - eta*alpha/beta) * I(x) loses digits
# to cancellation; the series in beta is used instead (error ~ (beta/alpha)^3, far below 1e-12).
_SMALL_BETA = 1e-6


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
    cx = np.cos(x)
    return (gamma + eta * cx) / (alpha + beta * cx)


def unwrapped_half_angle_atan(x: ArrayLike, k: ArrayLike) -> np.ndarray:
    """:math:`\\tan^{-1}(k\\tan(x/2))` continued across every branch point (paper's footnote).

    With :math:`m = \\lfloor (x+\\pi)/2\\pi \\rfloor` and :math:`y = x - 2m\\pi \\in [-\\pi, \\pi)`,
    the value is :math:`m\\pi + \\operatorname{atan2}(k\\sin(y/2), \\cos(y/2))`; ``atan2`` avoids
    evaluating tan at its poles, and the pieces join continuously at :math:`y = \\pm\\pi`.
    """
    x = np.asarray(x, float)
    m = np.floor((x + np.pi) / (2 * np.pi))
    y = x - 2 * np.pi * m
    return m * np.pi + np.arctan2(k * np.sin(y / 2), np.cos(y / 2))


def closed_form_integral(
    x: ArrayLike, alpha: ArrayLike, beta: ArrayLike, gamma: ArrayLike, eta: ArrayLike
) -> np.ndarray:
    """:math:`g(x) = \\int_0^x (\\gamma+\\eta\\cos s)/(\\alpha+\\beta\\cos s)\\,ds`, eq. (40).

    Continuous over any number of turns, ``g(0) = 0``. Broadcasts over all arguments, so a
    batch of states or of parameters is evaluated in one call.

    Raises
    ------
    ClosedFormError
        if ``alpha <= |beta|`` anywhere.
    """
    x = np.asarray(x, float)
    alpha, beta = np.asarray(alpha, float), np.asarray(beta, float)
    gamma, eta = np.asarray(gamma, float), np.asarray(eta, float)
    check_closed_form(alpha, beta)
    small = np.abs(beta) < _SMALL_BETA * alpha
    safe_beta = np.where(small, 1.0, beta)
    s = np.sqrt(alpha**2 - beta**2)
    k = np.sqrt((alpha - beta) / (alpha + beta))
    exact = eta / safe_beta * x + 2 * (gamma - eta * alpha / safe_beta) / s * (
        unwrapped_half_angle_atan(x, k)
    )
    # second-order series in e = beta/alpha of 1/(alpha + beta cos x), integrated term by term
    e = beta / alpha
    i0 = x
    i1 = -np.sin(x)
    i2 = x / 2 + np.sin(2 * x) / 4
    inv = (i0 + e * i1 + e**2 * i2) / alpha  # integral of 1/(alpha + beta cos)
    cos_inv = (np.sin(x) - e * i2) / alpha  # integral of cos/(alpha + beta cos), O(e^2) error
    series = gamma * inv + eta * cos_inv
    return np.where(small, series, exact)
