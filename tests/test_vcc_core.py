"""The generic VCC core against the paper's closed forms and decay models (eqs. 8-32, 42, 53)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from vcc_mj.config import load_config
from vcc_mj.core.control import Gains, VCCController
from vcc_mj.core.stages import Stage
from vcc_mj.core.systems import ChainedForm
from vcc_mj.scenario import make_system
from vcc_mj.simulation import simulate_reduced


def _random_states(s, rng, n=300):
    q = rng.uniform(-3, 3, size=(n, 3))
    q[:, 0] = s.qr[0] + rng.uniform(0.05, 1.0, n) * rng.choice([-1, 1], n)  # H != 0
    if s.name == "chained_form":
        q[:, 1] = s.qr[1] + rng.uniform(0.05, 1.0, n) * rng.choice([-1, 1], n)
    return q


def test_pfaffian_annihilates_input_map(controller, rng):
    """A(q) B(q) = 0 (eq. 3): every input respects the momentum constraint."""
    s = controller.system
    q = rng.uniform(-5, 5, size=(500, 3))
    AB = np.einsum("ni,nij->nj", s.A(q), s.B(q))
    np.testing.assert_allclose(AB, 0, atol=1e-12 * np.abs(s.A(q)).max())


def test_chained_form_closed_forms_27_32(rng):
    cfg = load_config("chained_form")
    s = make_system(cfg)
    g = Gains.from_dict(cfg.gains)
    ctl = VCCController(s, g)
    q = _random_states(s, rng)
    H, F, N = s.H(q), s.F(q), s.N(q)
    u1, _ = ctl.input(q, Stage.STAGE1)
    np.testing.assert_allclose(u1[:, 0], -g.lambda2 * (F - s.F0) / H, rtol=1e-12)  # eq. (27)
    np.testing.assert_allclose(u1[:, 1], -g.lambda1 * H, rtol=1e-12)
    u2, _ = ctl.input(q, Stage.STAGE2)
    np.testing.assert_allclose(u2[:, 0], -g.lambda3 * (N - s.N0), rtol=1e-12)  # eq. (32)
    np.testing.assert_allclose(u2[:, 1], -g.lambda1 * H, rtol=1e-12)
    # eq. (26): R1 = [[0, 1], [H, 0]]
    R1 = ctl.R1(q)
    np.testing.assert_allclose(R1[:, 1, 0], H, rtol=1e-12)
    np.testing.assert_allclose(R1[:, 0, :], np.tile([0.0, 1.0], (len(q), 1)))


def test_hopping_robot_closed_forms_42_49(rng):
    cfg = load_config("hopping_robot")
    s = make_system(cfg)
    g = Gains.from_dict(cfg.gains)
    ctl = VCCController(s, g)
    q = _random_states(s, rng)
    l, psi = q[:, 0] - s.qr[0], q[:, 1]
    a, b, c = s.abc(q)
    ah, ch = s.a_hat(psi), s.c_hat(psi)
    D = a * ch - ah * c
    F = s.F(q)
    u, _ = ctl.input(q, Stage.STAGE1)
    np.testing.assert_allclose(u[:, 0], -g.lambda1 * l, rtol=1e-12)
    u2 = -b * ah * g.lambda1 / D * l - a * ah * g.lambda2 / D * (F - s.F0)  # eq. (42)
    np.testing.assert_allclose(u[:, 1], u2, rtol=1e-9)
    u, _ = ctl.input(q, Stage.STAGE2)
    np.testing.assert_allclose(u, np.stack([-g.lambda1 * l, -g.lambda3 * (psi - s.qr[1])], -1))


def test_space_robot_closed_forms_53_55(rng):
    cfg = load_config("space_robot")
    s = make_system(cfg)
    g = Gains.from_dict(cfg.gains)
    ctl = VCCController(s, g)
    q = _random_states(s, rng)
    H, psi2 = q[:, 0] - s.qr[0], q[:, 1]
    a, b, c = s.abc(q)
    ah, ch = s.a_hat(psi2), s.c_hat(psi2)
    D = ah * c - ch * a  # eq. (54)
    F = s.F(q)
    u, _ = ctl.input(q, Stage.STAGE1)
    np.testing.assert_allclose(u[:, 0], -g.lambda1 * H, rtol=1e-12)
    u2 = g.lambda1 * b * ah * H / D - g.lambda2 * a * ah * (F - s.F0) / D  # eq. (53)
    np.testing.assert_allclose(u[:, 1], u2, rtol=1e-9)
    u, _ = ctl.input(q, Stage.STAGE2)
    np.testing.assert_allclose(u, np.stack([-g.lambda1 * H, -g.lambda3 * (psi2 - s.qr[1])], -1))


def test_decay_models_hold_pointwise(controller, rng):
    """(dH/dq) B u = -lambda1 H and (dF/dq) B u = -lambda2 (F - F0) in stage 1 (eq. 8);
    (dN/dq) B u = -lambda3 (N - N0) in stage 2 (eq. 10), at arbitrary states."""
    s, g = controller.system, controller.gains
    q = _random_states(s, rng)
    for stage, (grad, val) in {
        Stage.STAGE1: (s.dF, lambda q: -g.lambda2 * (s.F(q) - s.F0)),
        Stage.STAGE2: (s.dN, lambda q: -g.lambda3 * (s.N(q) - s.N0)),
    }.items():
        u, _ = controller.input(q, stage)
        qdot = np.einsum("nij,nj->ni", s.B(q), u)
        np.testing.assert_allclose(
            np.einsum("ni,ni->n", s.dH(q), qdot), -g.lambda1 * s.H(q), rtol=1e-9, atol=1e-12
        )
        np.testing.assert_allclose(
            np.einsum("ni,ni->n", grad(q), qdot), val(q), rtol=1e-7, atol=1e-9
        )


def test_decay_models_hold_along_closed_loop_trajectory(cfg):
    """Integrated: H(t) = H(0) exp(-lambda1 t) in both stages, F(t) - F0 = (F(0) - F0)
    exp(-lambda2 t) in stage 1, to integration tolerance (rtol 1e-10)."""
    res = simulate_reduced(cfg)
    g = cfg.gains
    H0, dF0 = res.H[0], res.F[0] - res.F0
    np.testing.assert_allclose(res.H, H0 * np.exp(-g["lambda1"] * res.t), rtol=1e-7, atol=1e-10)
    st1 = res.stage == Stage.STAGE1
    t1 = res.t[st1]
    np.testing.assert_allclose(
        res.F[st1] - res.F0, dF0 * np.exp(-g["lambda2"] * t1), rtol=1e-6, atol=1e-10
    )
    # the residual of the ODE, Hdot + lambda1 H, from the trajectory itself (central differences)
    t = res.t[st1]
    dt = np.diff(t)
    ok = np.isclose(dt[1:], dt[:-1])
    Hd = (res.H[st1][2:] - res.H[st1][:-2]) / (t[2:] - t[:-2])
    resid = (Hd + g["lambda1"] * res.H[st1][1:-1])[ok]
    assert np.max(np.abs(resid)) < 1e-3 * max(1.0, abs(H0) * g["lambda1"]) * (dt.max() / 0.005) ** 2


def test_first_integral_invariant_while_H_held_zero(cfg):
    """(b) With H = 0 exactly and any motion of the free joint, F stays constant while N moves."""
    s = make_system(cfg)
    q0 = np.array(cfg.q0(), float)
    q0[s.coordinates.index(s.constrained)] = s.qr[s.coordinates.index(s.constrained)]
    k_free = next(i for i in range(2) if s.coordinates[i] != s.constrained)

    def rhs(t, q):
        u = np.zeros(2)
        u[k_free] = 3.0 * np.sin(2.0 * t) + 1.5  # drives N over more than a turn
        return s.B(q) @ u

    sol = solve_ivp(rhs, (0, 6.0), q0, method="DOP853", rtol=1e-12, atol=1e-13, dense_output=True)
    t = np.linspace(0, 6.0, 400)
    q = sol.sol(t).T
    assert np.ptp(s.N(q)) > 2 * np.pi
    np.testing.assert_allclose(s.F(q), s.F(q0), rtol=0, atol=1e-9)
    # H = 0 holds here by construction (the constrained joint's rate is its input, held at 0):
    # what shows that F's invariance is the H = 0 property is that the same motion with H held
    # at h != 0 does move F, in proportion to h (F_dot = O(H)).
    drift = {}
    for h in (0.02, 0.01):
        q_h = q0.copy()
        q_h[s.coordinates.index(s.constrained)] += h
        sol_h = solve_ivp(
            rhs, (0, 6.0), q_h, method="DOP853", rtol=1e-12, atol=1e-13, dense_output=True
        )
        drift[h] = np.max(np.abs(s.F(sol_h.sol(t).T) - s.F(q_h)))
    assert drift[0.01] > 1e3 * 1e-9  # far above the tolerance the H = 0 run meets
    assert drift[0.02] / drift[0.01] == pytest.approx(2.0, rel=0.01)


def test_chained_form_u1_matches_eq_28():
    cfg = load_config("chained_form")
    res = simulate_reduced(cfg)
    g = cfg.gains
    st1 = res.stage == Stage.STAGE1
    t = res.t[st1]
    u1 = -g["lambda2"] * np.exp(-(g["lambda2"] - g["lambda1"]) * t) * (res.F[0] - res.F0) / res.H[0]
    np.testing.assert_allclose(res.u[st1, 0], u1, rtol=1e-6)


def _chained_stage1_inputs(lambda1, lambda2, t_end):
    s = ChainedForm({}, [2.0, 2.0, 2.0])
    ctl = VCCController(s, Gains(lambda1, lambda2, 5.0))
    sol = solve_ivp(
        lambda t, q: s.B(q) @ ctl.input(q, Stage.STAGE1)[0],
        (0, t_end),
        [0.0, 0.0, 0.0],
        method="DOP853",
        rtol=1e-11,
        atol=1e-13,
        dense_output=True,
    )
    t = np.linspace(0, t_end, 200)
    q = sol.sol(t).T
    return t, np.abs(ctl.input(q, Stage.STAGE1)[0]), s.H(q)


def test_P1_inputs_bounded_when_lambda2_above_lambda1():
    # (H is q2 - 2: below ~1e-12 it is lost to rounding, so the runs stop before that)
    _, u, H = _chained_stage1_inputs(3.0, 5.0, 4.0)
    assert abs(H[-1]) < 1e-4  # H -> 0 ...
    assert u[:, 0].max() <= u[0, 0] * (1 + 1e-9)  # ... and |u1| only decays
    np.testing.assert_allclose(u[-1, 0] / u[0, 0], np.exp(-2.0 * 4.0), rtol=1e-6)  # eq. (28)


def test_P1_input_grows_without_bound_when_lambda2_below_lambda1():
    t, u, H = _chained_stage1_inputs(5.0, 3.0, 3.0)
    assert abs(H[-1]) < 1e-5
    # |u1| = lambda2 |F0 - F(0)| / |H0| exp((lambda1 - lambda2) t): exponential growth, no bound
    growth = np.log(u[1:, 0] / u[0, 0]) / t[1:]
    np.testing.assert_allclose(growth, 2.0, rtol=1e-5)
    assert u[-1, 0] > 300 * u[0, 0]


def test_P1_hopping_inputs_bounded_as_H_to_zero():
    """Eq. (43)-(46): l/D tends to a constant and (F - F0)/D to zero for lambda2 > lambda1."""
    cfg = load_config("hopping_robot", ["schedule.Ts=12", "simulation.T=12"])
    res = simulate_reduced(cfg)
    assert abs(res.H[-1]) < 1e-4
    late = res.t > 6
    assert np.all(np.abs(res.u[late]) <= np.abs(res.u[np.searchsorted(res.t, 6)]) * 1.01 + 1e-12)
    assert np.abs(res.u[-1]).max() < 1e-3


def test_p2_margin_from_the_inputs_determinant_equals_p2_margin(controller, rng):
    """The control loops hand the guard the det(R1) that input() returns: the margin must be the
    one p2_margin computes from R1 itself, to the bit (det(R1)/H, eqs. 15 and 44-45)."""
    q = _random_states(controller.system, rng)
    _, det = controller.input(q, Stage.STAGE1)
    with np.errstate(all="ignore"):
        np.testing.assert_array_equal(
            controller.p2_margin_from_det(q, det), controller.p2_margin(q)
        )
    # and it is not a constant: the check would see a wrong determinant
    assert np.ptp(controller.p2_margin(q)) > 0 or controller.system.name == "chained_form"
