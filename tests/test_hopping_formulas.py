"""The printed D, h1, h2 of eq. (43) checked symbolically against eq. (34)."""

from __future__ import annotations

import numpy as np
import pytest

from vcc_mj.config import load_config
from vcc_mj.scenario import make_system

sp = pytest.importorskip("sympy")

M, J, r, m1, m2, d, l, psi = sp.symbols("M J r m1 m2 d l psi", positive=True)
m0 = m1 + m2 + M
c1 = m1 * (m2 + M) * l**2 + (m1 * m2 + 4 * m1 * M + m2 * M) * d**2 + 2 * m1 * (m2 + 2 * M) * l * d
c2 = r * M * (m1 * (l + 2 * d) + m2 * d)
c3 = M * (m1 + m2) * r**2
a = m0 * J + c1 + 2 * c2 * sp.cos(psi) + c3
c = c1 + c2 * sp.cos(psi)
D = sp.expand(a * c.subs(l, 0) - a.subs(l, 0) * c)  # D = a c_hat - a_hat c, l_r = 0
Jt = m0 * J + M * (m1 + m2) * r**2
h1 = Jt * ((m2 + M) * l + 2 * (m2 + 2 * M) * d)
h2_rest = (3 * m1 * m2 + 2 * m2**2 + 4 * m1 * M + 3 * m2 * M) * d
h2_printed = M * r * d * ((m2 + M) * (2 * m1 + M) * l + h2_rest) + M * r * Jt
h2_derived = M * r * d * ((m2 + M) * (2 * m1 + m2) * l + h2_rest) + M * r * Jt


def test_D_has_the_printed_form_with_corrected_h2():
    assert sp.simplify(D - sp.expand(-m1 * l * (h1 + h2_derived * sp.cos(psi)))) == 0


def test_printed_h2_differs_in_its_l_term_only():
    diff = sp.factor(sp.simplify(D - sp.expand(-m1 * l * (h1 + h2_printed * sp.cos(psi)))))
    # the printed (2 m1 + M) should read (2 m1 + m2): the two agree only if M = m2 or l = 0
    assert sp.simplify(diff - (-m1 * l**2 * M * r * d * (m2 + M) * (m2 - M) * sp.cos(psi))) == 0
    assert sp.simplify(diff.subs(l, 0)) == 0  # L(psi) of eq. (45) is unaffected


def test_code_D_and_h1_h2_agree_with_eq34(rng):
    s = make_system(load_config("hopping_robot"))
    q = rng.uniform(-2, 2, size=(100, 3))
    h1n, h2n = s.h1_h2(q[:, 0])
    Dn = -s.params["m1"] * q[:, 0] * (h1n + h2n * np.cos(q[:, 1]))
    np.testing.assert_allclose(s.D(q), Dn, rtol=1e-10, atol=1e-12)
    _, h2p = s.h1_h2(q[:, 0], printed=True)
    assert np.max(np.abs(h2p - h2n)) > 1e-3  # the printed h2 is really different for l != 0
    np.testing.assert_allclose(s.h1_h2(0.0, printed=True), s.h1_h2(0.0), rtol=1e-14)


def test_paper_robot_satisfies_h1_gt_h2():
    """Eq. (47) holds for the paper's parameters at every l the paper run visits (0 <= l <=
    l(0)), so D vanishes only on l = 0 there; and D really changes sign at l = 0."""
    cfg = load_config("hopping_robot")
    s = make_system(cfg)
    ls = np.linspace(0.0, cfg.q0()[0], 50)
    h1, h2 = s.h1_h2(ls)
    assert np.all(h1 > np.abs(h2))
    psi = np.linspace(-np.pi, np.pi, 73)
    for lv in (-1e-3, 1e-3, 0.5):
        Dv = s.D(np.stack([np.full_like(psi, lv), psi, np.zeros_like(psi)], -1))
        assert np.all(np.sign(Dv) == -np.sign(lv))
