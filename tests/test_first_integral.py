"""Closed-form first integrals (eq. 40 and its space-robot analogue of eq. 52) vs quadrature."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from scipy.integrate import quad

from vcc_mj.config import load_config
from vcc_mj.core.first_integral import closed_form_integral, integrand
from vcc_mj.errors import ClosedFormError
from vcc_mj.scenario import make_system

TURNS = 3
XS = np.linspace(-TURNS * 2 * np.pi, TURNS * 2 * np.pi, 97)


def _quad(f, x: float) -> float:
    # split at every branch point (2m+1) pi so quad never straddles one
    pts = [0.0] + [
        k * np.pi
        for k in range(-2 * TURNS - 1, 2 * TURNS + 2, 2)
        if 0 < abs(k * np.pi) < abs(x) and np.sign(k) == np.sign(x)
    ]
    pts = sorted({*pts, x}, key=abs)
    return sum(
        quad(f, a, b, epsabs=1e-14, epsrel=1e-13, limit=200)[0] for a, b in itertools.pairwise(pts)
    )


@pytest.mark.parametrize(
    "alpha,beta,gamma,eta",
    [
        (3.0, 2.0, 1.0, 1.0),  # strongly non-uniform
        (5.0, -4.5, 2.0, -1.0),  # negative beta, near the existence limit
        (2.0, 1e-9, 0.7, 0.3),  # beta ~ 0: the series branch
        (1.0, 0.0, 0.5, 0.2),  # r = 0: beta exactly 0
    ],
)
def test_closed_form_matches_quadrature(alpha, beta, gamma, eta):
    g = closed_form_integral(XS, alpha, beta, gamma, eta)
    ref = np.array([_quad(lambda s: integrand(s, alpha, beta, gamma, eta), x) for x in XS])
    np.testing.assert_allclose(g, ref, rtol=0, atol=1e-10)


@pytest.mark.parametrize("alpha,beta", [(3.0, 2.0), (5.0, -4.5)])
def test_continuous_across_every_branch_point(alpha, beta):
    eps = 1e-9
    for m in range(-TURNS, TURNS + 1):
        x = (2 * m + 1) * np.pi
        left, right = closed_form_integral(np.array([x - eps, x + eps]), alpha, beta, 1.0, 0.4)
        slope = integrand(x, alpha, beta, 1.0, 0.4)
        # the jump across the branch point is only the slope times 2 eps
        assert abs(right - left - 2 * eps * slope) < 1e-12, (m, right - left)


def test_closed_form_refuses_alpha_not_above_beta():
    with pytest.raises(ClosedFormError, match=r"alpha > \|beta\|"):
        closed_form_integral(0.3, 1.0, 1.0, 0.5, 0.5)
    with pytest.raises(ClosedFormError):
        closed_form_integral(0.3, 1.0, -1.5, 0.5, 0.5)


@pytest.mark.parametrize("name", ["hopping_robot", "space_robot"])
def test_system_first_integral_gradient_is_constrained_pfaffian(name, rng):
    """dF/dq = A_hat / a_hat (eq. 6) in the free directions: F is constant on H = 0.

    The constrained coordinate does not move while H = 0 holds, so only the psi and theta
    components of A_hat are part of eq. (6).
    """
    cfg = load_config(name)
    s = make_system(cfg)
    q = rng.uniform(-8, 8, size=(200, 3))
    q[:, 0] = s.qr[0]  # on H = 0
    A_hat = s.A(q) / s.A(q)[:, 2:3]
    np.testing.assert_allclose(s.dF(q)[:, 1:], A_hat[:, 1:], rtol=1e-12, atol=1e-12)
    # and dF really is the gradient of F (central differences, any q)
    q = rng.uniform(-8, 8, size=(50, 3))
    h = 1e-6
    for i in range(3):
        e = np.zeros(3)
        e[i] = h
        fd = (s.F(q + e) - s.F(q - e)) / (2 * h)
        np.testing.assert_allclose(s.dF(q)[:, i], fd, rtol=0, atol=1e-8)


def test_space_robot_integral_matches_quadrature_of_eq52():
    s = make_system(load_config("space_robot"))
    x = np.linspace(-6 * np.pi, 6 * np.pi, 41)
    G = s.G(x) - s.G(0.0)
    ref = [_quad(lambda p: float(s.c_hat(p) / s.a_hat(p)), float(v)) for v in x]
    np.testing.assert_allclose(G, ref, rtol=0, atol=1e-10)
