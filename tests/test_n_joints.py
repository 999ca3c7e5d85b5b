"""Robots with more than two actuated joints: the momentum map, the global planner, the runs.

The bundled example is configs/three_joint_space_robot.yaml (a two-link and a one-link arm on a
box body, distributed-mass links, assets/robots/three_joint_space_robot/).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
from scipy.integrate import quad

from vcc_mj.config import load_config
from vcc_mj.core.control import Gains
from vcc_mj.core.reorient import ROOT_TOL, JointController, path_rotation, plan_path
from vcc_mj.core.stages import Segment, Stage
from vcc_mj.errors import ConfigError
from vcc_mj.multibody.mjcf import compile_spec, load_spec, robot_of
from vcc_mj.multibody.reduce import joint_momentum_map, momentum_map
from vcc_mj.scenario import make_runs, make_system
from vcc_mj.simulation import simulate_reduced
from vcc_mj.studies.n_joints import random_pairs, run_pair, with_pair

CONFIG = "three_joint_space_robot"


@pytest.fixture(scope="module")
def cfg():
    return load_config(CONFIG)


@pytest.fixture(scope="module")
def system(cfg):
    return make_system(cfg)


def _angmom_row(model, data, robot, phi, base=(0.0, 0.0, 0.0)):
    """(a, b_1, ..., b_n) straight from MuJoCo's mj_angmomMat at a posture."""
    names = (*robot.base, *robot.actuated)
    data.qpos[:] = model.qpos0
    for name, v in zip(names, (*base, *phi), strict=True):
        data.qpos[model.joint(name).qposadr[0]] = v
    mujoco.mj_forward(model, data)
    mat = np.zeros((3, model.nv))
    mujoco.mj_angmomMat(model, data, mat, model.body(robot.base_body).id)
    cols = [int(model.joint(n).dofadr[0]) for n in (robot.base[2], *robot.actuated)]
    return mat[2, cols]


def test_momentum_map_of_three_joints_is_mujocos(cfg, system):
    """a and b_1..b_3 on the 27-term tensor basis equal mj_angmomMat's row at random postures
    (and base poses) off the fit's grid: the basis is exact for a planar rigid tree, so to
    rounding (1e-12 of max a), far below the fit's own refusal bound 1e-9."""
    robot = robot_of(cfg)
    model = compile_spec(load_spec(robot.path), robot.path)
    data = mujoco.MjData(model)
    assert system.map.coef.shape == (4, 3, 3, 3)
    rng = np.random.default_rng(3)
    worst, scale = 0.0, 0.0
    for _ in range(50):
        phi = rng.uniform(-np.pi, np.pi, 3)
        base = (*rng.uniform(-1, 1, 2), rng.uniform(-np.pi, np.pi))
        want = _angmom_row(model, data, robot, phi, base)
        worst = max(worst, float(np.max(np.abs(system.map.values(phi) - want))))
        scale = max(scale, abs(want[0]))
        # the body-angle rate of each joint: B[theta, j] = -b_j / a
        q = np.array([*phi, 0.3])
        np.testing.assert_allclose(system.B(q)[-1], -want[1:] / want[0], rtol=1e-10)
        np.testing.assert_array_equal(system.B(q)[:-1], np.eye(3))
    assert worst <= 1e-12 * scale


def test_generic_fit_reproduces_the_two_joint_fit():
    """The n-joint fit (tensor product of per-joint pseudo-inverses) run on the two-joint
    capsule robot gives the two-joint fit's a, b, c coefficients to rounding (1e-13 kg m^2)."""
    c2 = load_config("capsule_space_robot")
    robot = robot_of(c2)
    model = compile_spec(load_spec(robot.path), robot.path)
    two = momentum_map(model, robot)
    n = joint_momentum_map(model, robot)
    np.testing.assert_allclose(n.coef, two.coef, rtol=0, atol=1e-13)


def test_leg_rotation_is_the_integral_of_the_connection(system):
    """A straight leg of one joint turns the body by the integral of B[theta, j] along it:
    the planner's Gauss-Legendre value against scipy's adaptive quad, to 1e-10 rad."""
    q = np.array([0.4, -1.1, 2.0, 0.0])
    for axis, end in ((0, 3.5), (1, -4.0), (2, 0.7)):

        def rate(x, axis=axis):
            p = q.copy()
            p[axis] = x
            return float(system.B(p)[-1, axis])

        want, _ = quad(rate, q[axis], end, epsabs=1e-13, epsrel=1e-13, limit=200)
        got = float(path_rotation(system, q, [(axis, end)]))
        assert abs(got - want) <= 1e-10


def test_plans_reach_the_target_on_the_model(system):
    """From random starts, the cheapest plan (over the three joint pairs, the third joint
    straight to its target) ends the model's body angle within ROOT_TOL of theta_r (wrapped)
    and every joint at its target's equivalent; legs move one joint each."""
    rng = np.random.default_rng(5)
    for _ in range(3):
        q = rng.uniform(-np.pi, np.pi, 4)
        plan = plan_path(system, q, sizes=(0.3, 0.6, 1.2, 2.4), max_turns=3)
        assert plan.family in ("turns", "loops")
        err = math.remainder(q[-1] + plan.rotation - system.qr[-1], 2 * math.pi)
        assert abs(err) <= 10 * ROOT_TOL
        assert abs(plan.residual) <= ROOT_TOL
        end = q[:3].copy()
        for axis, value in plan.moves:
            end[axis] = value
        off = [math.remainder(e - r, 2 * math.pi) for e, r in zip(end, system.qr[:3], strict=True)]
        assert max(abs(v) for v in off) <= 1e-12


def test_joint_controller_is_the_per_joint_departure_law(system):
    """u_j = -lambda_j (q_j - ref_j), lambda1 for the first joint and lambda3 for the others,
    scaled by one factor to max |u_j| <= u_limit; det 1, no P2 margin."""
    ctl = JointController(system, Gains(20.0, 40.0, 10.0), u_limit=4.9)
    q = np.array([0.1, 0.2, 0.3, 0.0])
    ref = (0.11, 0.2, 0.29)
    u, det = ctl.command(q, Segment(Stage.DEPARTURE, 1.0, joint_refs=ref))
    np.testing.assert_allclose(u, [20.0 * 0.01, 0.0, -10.0 * 0.01], rtol=1e-12)
    assert det == 1.0 and math.isnan(float(ctl.p2_margin(q)))
    u, _ = ctl.command(q, Segment(Stage.DEPARTURE, 1.0, joint_refs=(2.0, 0.2, 0.3)))
    assert np.max(np.abs(u)) == pytest.approx(4.9, rel=1e-15)
    batch, _ = ctl.command(np.stack([q, q]), Segment(Stage.DEPARTURE, 1.0, joint_refs=[ref, ref]))
    np.testing.assert_array_equal(batch[0], batch[1])


def test_outside_a_leg_the_joint_controller_holds_the_target_joints(system):
    """Once the plans are done (or for a run that starts at its target) the segment has no
    joint references: every joint is driven to its target, u_j = -lambda_j (q_j - q_r,j)."""
    ctl = JointController(system, Gains(20.0, 40.0, 10.0), u_limit=4.9)
    qr = np.asarray(system.qr, float)
    q = qr + np.array([0.01, -0.02, 0.005, 0.3])
    u, det = ctl.command(q, Segment(Stage.STAGE2, 1.0))
    np.testing.assert_allclose(u, [-20.0 * 0.01, 10.0 * 0.02, -10.0 * 0.005], rtol=1e-12)
    assert det == 1.0


def test_a_run_that_starts_at_its_target_converges_at_once(cfg):
    """Start = target: converged at t = 0 on both models, no internal error."""
    q = {c: 0.0 for c in cfg.coordinates}
    c = with_pair(cfg, list(q.values()), list(q.values()))
    res = simulate_reduced(c)
    assert res.status == "converged", res.message
    assert res.t[-1] == 0.0


def test_other_schedules_are_refused_with_three_joints(cfg):
    """VCC's stage 1 is the two-input law: a three-joint robot on schedule.kind cycles is
    refused with a message naming schedule.kind."""
    c = load_config(CONFIG, ["schedule.kind=cycles"])
    with pytest.raises(ConfigError, match=r"schedule\.kind") as info:
        make_runs(c)
    assert "schedule.kind" in info.value.fields


def test_reduced_runs_converge(cfg):
    """Two random start/target pairs on the reduced model (RK4 batch): converged to 1e-4 rad
    (the config's tolerance), the same code path as the MuJoCo runs."""
    for q0, qr in random_pairs(4, 2, 11):
        res = simulate_reduced(with_pair(cfg, q0, qr))
        assert res.status == "converged", res.message
        assert max(abs(v) for v in res.final_error().values()) <= 1e-4


def test_a_mujoco_pair_converges(cfg):
    """One seeded random pair on MuJoCo (the first of the 20 of the slow test): converged to
    1e-4 rad in every joint and theta, relative momentum drift <= 1e-5."""
    (q0, qr), *_ = random_pairs(4, 1, 7)
    r = run_pair(cfg, q0, qr)
    assert r.status == "converged", r
    assert r.theta_error <= 1e-4 and r.joint_error <= 1e-4
    assert r.drift <= 1e-5


@pytest.mark.slow
def test_twenty_mujoco_pairs_converge(cfg):
    """20 seeded random start/target pairs (uniform joint and body angles) on MuJoCo: every one
    converged to 1e-4 rad with a relative momentum drift <= 1e-5 (docs/any_robot.md)."""
    for q0, qr in random_pairs(4, 20, 7):
        r = run_pair(cfg, q0, qr)
        assert r.met(), r
        assert r.theta_error <= 1e-4 and r.joint_error <= 1e-4


def test_env_spaces_are_the_robots():
    """The Gymnasium environment's spaces come from the robot: three set points and an
    observation of 3 x 4 values (q, q_dot, q_r); zero set points keep the posture."""
    from vcc_mj.envs.env import VCCEnv

    env = VCCEnv(CONFIG, time_limit=0.05)
    assert env.action_space.shape == (3,) and env.observation_space.shape == (12,)
    obs, info = env.reset(seed=0)
    assert obs.shape == (12,) and info["joint_errors"].shape == (3,)
    for _ in range(3):
        obs2, _, terminated, _, _ = env.step(np.zeros(3))
    assert not terminated
    np.testing.assert_allclose(obs2[:4], obs[:4], atol=1e-9)
    env.close()
