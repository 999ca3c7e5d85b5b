"""(f) The paper's scenarios on the reduced model: where each ends, and why.

The paper's settings do not drive every scenario to its target: the stage-1 -> stage-2 switch at a
fixed Ts leaves H != 0, and in stage 2 the first integral then drifts (F_dot = A_hat q_dot != 0).
Where that is the case the tests pin the measured settling error and check its cause;
docs/reproduction.md reports the same numbers.
"""

from __future__ import annotations

import numpy as np
import pytest

from vcc_mj.config import load_config
from vcc_mj.simulation import simulate_reduced


def chained_form_settling_error(q0, qr, lam1, lam2, lam3, Ts, T):
    """Closed-form final errors of the chained form under the paper's two-stage law.

    Stage 1: H = H0 e^{-lam1 t}, F - F0 = dF0 e^{-lam2 t}, u1 of eq. (28). Stage 2: q1 - q1r decays
    with lam3, H with lam1, and F drifts as F_dot = q3_dot - q2r q1_dot = H u1.
    Returns (q1 error, q2 error, q3 error, F - F0 at Ts).
    """
    H0 = q0[1] - qr[1]
    F0 = qr[2] - qr[1] * qr[0]
    dF0 = q0[2] - qr[1] * q0[0] - F0
    q1s = q0[0] - lam2 * dF0 / (H0 * (lam2 - lam1)) * (1 - np.exp(-(lam2 - lam1) * Ts))
    Hs, dFs = H0 * np.exp(-lam1 * Ts), dF0 * np.exp(-lam2 * Ts)
    e1s, tau = q1s - qr[0], T - Ts
    dFT = dFs - lam3 * Hs * e1s * (1 - np.exp(-(lam1 + lam3) * tau)) / (lam1 + lam3)
    e1T = e1s * np.exp(-lam3 * tau)
    return e1T, Hs * np.exp(-lam1 * tau), dFT + qr[1] * e1T, dFs


def test_chained_form_settling_error_matches_closed_form():
    cfg = load_config("chained_form")
    res = simulate_reduced(cfg)
    g, Ts, T = cfg.gains, cfg.schedule["Ts"], cfg.simulation["T"]
    e1, e2, e3, dFs = chained_form_settling_error(
        cfg.q0(), cfg.qr(), g["lambda1"], g["lambda2"], g["lambda3"], Ts, T
    )
    fe = res.final_error()
    np.testing.assert_allclose([fe["q1"], fe["q2"], fe["q3"]], [e1, e2, e3], rtol=1e-7, atol=1e-11)
    # The paper's "settling error < 1e-4" is met by F - F0 at the switch (9.1e-5) ...
    k = int(np.flatnonzero(res.stage == 1)[-1])
    assert abs(res.F[k] - res.F0) == pytest.approx(abs(dFs), rel=1e-6)
    assert abs(dFs) < 1e-4
    # ... but not by q3 at the end: H(Ts) = -5e-3 lets F drift in stage 2.
    assert 1.4e-3 < abs(fe["q3"]) < 1.6e-3


def test_chained_form_converges_when_switching_later():
    # the drift scales like H(Ts) (q1(Ts) - q1r): Ts = 5 brings q3 below 1e-6
    res = simulate_reduced(load_config("chained_form", ["schedule.Ts=5", "simulation.T=9"]))
    assert max(abs(v) for v in res.final_error().values()) < 1e-6


def test_hopping_robot_paper_settings_do_not_converge():
    """Ts = 0.2 s with lambda1 = 1/s switches while l = 0.86 m: F is not yet invariant."""
    cfg = load_config("hopping_robot")
    res = simulate_reduced(cfg)
    fe = res.final_error()
    assert abs(fe["l"]) < 1e-3 and abs(fe["psi"]) < 1e-6  # the joints reach their targets
    k = int(np.flatnonzero(res.stage == 1)[-1])
    assert res.H[k] == pytest.approx(cfg.q0()[0] * np.exp(-0.2), rel=1e-8)
    assert res.metrics()["theta_error"] == pytest.approx(0.3539, abs=2e-4)  # measured, pinned


def test_hopping_robot_converges_with_longer_stage_1():
    res = simulate_reduced(
        load_config("hopping_robot", ["schedule.Ts=6", "gains.lambda1=2", "simulation.T=12"])
    )
    assert res.metrics()["theta_error"] < 1e-4


def test_space_robot_paper_settings():
    """Converges to a few mrad: H(Ts) = -0.14 rad at Ts = 0.5 s leaves F - F0 = -3.8e-3."""
    res = simulate_reduced(load_config("space_robot"))
    fe = res.final_error()
    assert abs(fe["psi1"]) < 1e-5 and abs(fe["psi2"]) < 1e-8
    assert res.metrics()["theta_error"] == pytest.approx(3.788e-3, abs=2e-5)  # measured, pinned
    assert abs(res.F[-1] - res.F0) == pytest.approx(res.metrics()["theta_error"], rel=1e-3)


def test_hopping_literal_reading_is_far_worse():
    lit = simulate_reduced(load_config("hopping_robot_literal"))
    assert lit.metrics()["peak_input"]["psi_dot"] > 70  # the "about -70 rad/s" start
    assert lit.metrics()["theta_error"] > 1.0


@pytest.mark.parametrize("name", ["chained_form", "hopping_robot", "space_robot"])
def test_reported_errors_are_not_integration_error(name):
    """Halving (and tenfold tightening) the ODE tolerances leaves the final state unchanged."""
    cfg = load_config(name)
    sim = cfg.simulation
    base = simulate_reduced(cfg)
    half = simulate_reduced(cfg, rtol=sim["rtol"] / 2, atol=sim["atol"] / 2)
    tight = simulate_reduced(cfg, rtol=sim["rtol"] / 10, atol=sim["atol"] / 10)
    for other in (half, tight):
        np.testing.assert_allclose(other.q[-1], base.q[-1], rtol=0, atol=1e-8)
