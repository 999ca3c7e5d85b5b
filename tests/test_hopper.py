"""The hopping robot with a foot: its MJCF against its module, its momentum map with the drift
term against MuJoCo in flight, contact phases and a short gait."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from vcc_mj import robots
from vcc_mj.core.gait import GaitGains, HopCommand, speed_profile
from vcc_mj.core.hopper_flight import (
    HopperBody,
    body_turn,
    correct_flight,
    gauss_nodes,
    placement_angle,
    plan_flight,
    touchdown_time,
)
from vcc_mj.core.systems.hopping import HoppingRobot
from vcc_mj.robots.hopper import CONTACT
from vcc_mj.sim.gait import (
    PAPER_PARAMS,
    GaitOptions,
    Handles,
    build_hopper,
    gait_summary,
    run_gait,
)
from vcc_mj.sim.status import Reason, Status

ROBOT = robots.get("hopping_robot_foot")
BODY = HopperBody.from_params(PAPER_PARAMS, CONTACT.m_foot)


def test_the_mjcf_holds_the_contact_values_of_the_robot_module():
    m = build_hopper()
    spring = m.joint(CONTACT.spring_joint)
    assert m.jnt_stiffness[spring.id] == CONTACT.spring_stiffness
    assert m.dof_damping[spring.dofadr[0]] == CONTACT.spring_damping
    assert m.qpos_spring[spring.qposadr[0]] == CONTACT.spring_preload
    assert tuple(m.jnt_range[spring.id]) == (-CONTACT.spring_travel, 0.0)
    foot = m.geom(CONTACT.foot_geom)
    assert m.geom_size[foot.id][0] == CONTACT.foot_radius
    assert m.geom_friction[foot.id][0] == CONTACT.friction
    assert m.body_mass[m.body(CONTACT.foot_body).id] == CONTACT.m_foot
    # the paper's m1 is the tip and the foot together
    assert m.body_mass[m.body("lower_leg").id] + CONTACT.m_foot == pytest.approx(0.5, abs=1e-15)
    for rough in (False, True):
        mr = build_hopper(rough=rough)
        assert np.array_equal(mr.opt.gravity, [0.0, -9.81, 0.0])
        ground = [g for g in range(mr.ngeom) if mr.geom_bodyid[g] == 0 and mr.geom_conaffinity[g]]
        assert len(ground) == (180 if rough else 1)


def test_the_momentum_map_with_two_tip_masses_is_eq_34_at_rest_of_the_spring():
    """With s = 0 the tip and the foot are the paper's m1: a, c, b of eq. (34) over m0."""
    rng = np.random.default_rng(0)
    red = HoppingRobot(PAPER_PARAMS, [0.0, 0.0, 0.0])
    for _ in range(50):
        l, psi = rng.uniform(0, 1.5), rng.uniform(-np.pi, np.pi)
        a, b, c = red.abc([l, psi, 0.0])
        A, C, B_l, _ = BODY.coefficients(l, psi)
        assert A == pytest.approx(a, rel=1e-14) and C == pytest.approx(c, rel=1e-13, abs=1e-13)
        assert B_l == pytest.approx(b, rel=1e-14, abs=1e-15)


def _set_random(m, d, h, rng):
    for n in ("base_x", "theta", "psi"):
        d.qpos[h.qpos[n]] = rng.uniform(-1, 1)
    d.qpos[h.qpos["base_y"]] = 10.0  # far above the ground: no contact
    d.qpos[h.qpos["l"]] = rng.uniform(0.1, 1.2)
    d.qpos[h.qpos[CONTACT.spring_joint]] = rng.uniform(-0.3, -0.01)
    d.qvel[:] = rng.uniform(-3, 3, m.nv)


def test_mujocos_momentum_and_positions_are_the_flight_models():
    """At random states and rates (spring compressed too): L about the centre of mass, the
    centre of mass and the foot. The only difference allowed in L is the point masses' own
    rotational inertia (1e-9 kg m^2 each, 3 of them, at body rates <= ~10 rad/s)."""
    m = build_hopper()
    d = mujoco.MjData(m)
    h = Handles.of(m)
    rng = np.random.default_rng(1)
    for _ in range(100):
        _set_random(m, d, h, rng)
        mujoco.mj_forward(m, d)
        q = {n: d.qpos[h.qpos[n]] for n in h.qpos}
        v = {n: d.qvel[h.dof[n]] for n in h.dof}
        s, sd = q[CONTACT.spring_joint], v[CONTACT.spring_joint]
        L = BODY.angular_momentum(q["l"], q["psi"], v["theta"], v["l"], v["psi"], s, sd)
        assert abs(d.sensor("angmom").data[2] - L) <= 3e-8
        p = BODY.points(q["l"], q["psi"], q["theta"], s)
        base = d.xpos[h.base_body][:2]
        np.testing.assert_allclose(p["com"], d.subtree_com[h.base_body][:2] - base, atol=1e-12)
        np.testing.assert_allclose(p["foot"], d.xpos[h.foot_body][:2] - base, atol=1e-12)
        # the drift form: theta_dot from L and the joint rates
        rate = BODY.theta_rate(L, q["l"], q["psi"], v["l"], v["psi"], s, sd)
        assert rate == pytest.approx(v["theta"], rel=1e-12, abs=1e-12)


#: the trapezoids' error at 0.025 ms steps (measured 5.7e-7 rad: the foot's spring rings on its
#: stop at ~1 kHz)
TOL = 5e-6


def test_in_flight_with_momentum_the_body_turns_as_the_drift_model_says():
    """MuJoCo in the air (the same gravity, no contact) with L != 0 while the servos move the
    joints: the momentum stays constant to 1e-9 relative, and theta(t) integrated from the
    measured joint rates by the drift model (trapezoids, every physics step) matches MuJoCo's
    to TOL rad over 0.5 s. The instantaneous relation is exact to rounding (previous test); TOL
    bounds the trapezoids' error at 0.05 ms steps; an error in the drift term (m0 L / a) would
    show as ~L t / J_eff ~ 0.05 rad."""
    m = build_hopper()
    d = mujoco.MjData(m)
    h = Handles.of(m)
    d.qpos[h.qpos["base_y"]] = 30.0
    d.qpos[h.qpos["l"]] = 0.5
    d.qvel[h.dof["theta"]] = 0.4  # the body spinning: L != 0
    d.qvel[h.dof["base_y"]] = 2.0
    mujoco.mj_forward(m, d)
    L0 = float(d.sensor("angmom").data[2])
    assert abs(L0) > 0.5
    theta_model = float(d.qpos[h.qpos["theta"]])
    prev = None
    Lmax = rate_err = 0.0
    n = round(1e-3 / m.opt.timestep)
    dt = m.opt.timestep
    for k in range(500 * n):
        t = k * dt
        # smooth set points (every physics step): the rates' trapezoids resolve them
        d.ctrl[h.act["l_dot"]] = 0.8 * math.cos(9 * t)
        d.ctrl[h.act["psi_dot"]] = 2.0 * math.sin(7 * t)
        q = {nm: float(d.qpos[h.qpos[nm]]) for nm in h.qpos}
        v = {nm: float(d.qvel[h.dof[nm]]) for nm in h.dof}
        rate = BODY.theta_rate(L0, q["l"], q["psi"], v["l"], v["psi"], q["spring"], v["spring"])
        rate_err = max(rate_err, abs(rate - v["theta"]))
        if prev is not None:
            theta_model += 0.5 * (rate + prev) * dt
        prev = rate
        mujoco.mj_step(m, d)
        Lmax = max(Lmax, abs(float(d.sensor("angmom").data[2]) - L0))
        assert d.ncon == 0
    q = {nm: float(d.qpos[h.qpos[nm]]) for nm in h.qpos}
    v = {nm: float(d.qvel[h.dof[nm]]) for nm in h.dof}
    rate = BODY.theta_rate(L0, q["l"], q["psi"], v["l"], v["psi"], q["spring"], v["spring"])
    theta_model += 0.5 * (rate + prev) * dt
    assert Lmax <= 1e-9 * abs(L0)  # measured 4.0e-12
    # with L held at its initial value the model's rate is MuJoCo's at every step (measured
    # 5.8e-10 rad/s), so the angle's difference is the trapezoids' error on the foot spring's
    # fast ringing against its stop
    assert rate_err <= 1e-8, rate_err
    assert abs(theta_model - q["theta"]) <= TOL, abs(theta_model - q["theta"])


def test_the_flight_plan_lands_at_its_target_under_momentum():
    """The plan's loop is solved so that the drift model's body turn lands at theta_T; the
    64-node quadrature agrees with a 256-node one to 1e-12 rad."""
    L = -0.3
    plan = plan_flight(
        BODY, L, 0.0, 0.55, (0.6, 0.05, 0.1), (0.8, 0.3), (0.5, -0.02, 0.0), retract=0.3
    )
    assert plan.solved and abs(plan.theta_T) < 1e-12
    fine = 0.1 + body_turn(BODY, L, plan, 0.0, plan.t_end, nodes=gauss_nodes(256))
    assert abs(fine) < 1e-12
    l, p, dl, dp = plan.path(np.array([0.0, plan.t_end]))
    np.testing.assert_allclose([l[0], p[0], l[1], p[1]], [0.6, 0.05, 0.5, -0.02], atol=1e-15)
    np.testing.assert_allclose([dl[0], dp[0]], [0.8, 0.3], rtol=1e-12)


def test_a_correction_lands_at_its_target():
    """A correction from a state off the plan (joints 1 cm / 0.02 rad off, theta 0.01 rad off)
    lands at theta_T by the model, checked with a 256-node rule over the time left (the
    64-node rule is converged to 1e-11 rad here; 32 nodes are 4e-6 rad off)."""
    L = 0.2
    plan = plan_flight(
        BODY, L, 0.0, 0.55, (0.6, 0.05, 0.1), (0.8, 0.3), (0.5, -0.02, 0.0), retract=0.3
    )
    t = 0.2
    l, p, _, _ = plan.path(t)
    theta = 0.1 + body_turn(BODY, L, plan, 0.0, t) + 0.01
    q = (float(l) + 0.01, float(p) - 0.02, theta)
    flight, solved = correct_flight(BODY, L, plan, t, q, 0.0)
    assert solved
    fine = theta + body_turn(BODY, L, flight, t, plan.t_end, nodes=gauss_nodes(256))
    assert abs(fine) < 1e-11
    l1, p1, _, _ = flight.path(np.array([t, plan.t_end]))
    np.testing.assert_allclose([l1[0], p1[0]], q[:2], atol=1e-15)
    np.testing.assert_allclose([l1[1], p1[1]], [0.5, -0.02], atol=1e-15)


def test_touchdown_time_and_placement():
    # from rest with the foot's bottom h above the ground: t = sqrt(2 h / g)
    h = 0.3
    t = touchdown_time(3.0, 0.0, 9.81, -2.7 + 0.05, 0.05, 0.0)
    assert t == pytest.approx(math.sqrt(2 * h / 9.81), rel=1e-12)
    phi = placement_angle(BODY, 0.5, 0.1, 0.2)
    assert float(BODY.foot_from_com(0.5, phi - 0.1, 0.1)[0]) == pytest.approx(0.2, abs=1e-12)
    assert phi > 0


# ---- the gait: phases from contacts, hop after hop -------------------------------------------


@pytest.fixture(scope="module")
def forward_run():
    """Four hops at 0.5 m/s from rest at a 3.6 m apex (about 2.6 s of MuJoCo)."""
    return run_gait(HopCommand(apex_height=3.6, forward_speed=0.5), 4)


def test_touchdown_and_liftoff_come_from_the_contact_force(forward_run):
    """Touchdown is the first step with a foot contact force, lift-off the first without one
    after the thrust: the stance lasts about half the spring-mass period pi sqrt(m0 / k)
    (0.146 s; longer, as the leg also thrusts), never a clock's guess, and every flight is as
    long as its ballistic lift-off state says (within 2 control periods)."""
    res = forward_run
    assert res.status == Status.CONVERGED, res.message
    half_period = math.pi * math.sqrt(BODY.m0 / CONTACT.spring_stiffness)
    hops = res.touchdowns()
    assert len(hops) == 4
    for h in hops[:-1]:
        assert 0.9 * half_period < h.stance_time < 1.3 * half_period, h.stance_time
    for h in hops[1:]:
        flight = h.t_touchdown - h.t_liftoff
        assert abs(flight - h.flight_time_planned) < 2e-3, (flight, h.flight_time_planned)


def test_flight_momentum_is_constant_and_the_landing_on_command(forward_run):
    """In every flight after a stance, MuJoCo's angular momentum about the centre of mass stays
    at its lift-off value to 1e-6 relative (measured ~1e-10), and the flight lands the body and
    the leg within 0.1 deg (1.75 mrad) of their commands (measured <= 2e-4 rad)."""
    for h in forward_run.touchdowns()[1:]:
        assert abs(h.L_liftoff) > 0.01  # a stance leaves momentum: the drift term is exercised
        assert h.momentum_drift <= 1e-6, h.momentum_drift
        assert abs(h.theta_error) <= 1.75e-3 and abs(h.leg_angle_error) <= 1.75e-3


def test_a_fall_is_failed_with_reason_fell_and_the_hop_number():
    """Asked for 2 m/s from rest with a placement gain 7x too large, the stances throw the
    foot far behind the centre of mass until it slips beyond 5 cm: a fall, in the hop the
    message names (the last record's)."""
    res = run_gait(
        [HopCommand(3.6, 0.0), HopCommand(3.6, 2.0)], 6, GaitOptions(gains=GaitGains(k_speed=1.0))
    )
    assert res.status == Status.FAILED and res.reason == Reason.FELL
    assert f"fell in hop {len(res.hops)} " in res.message and "slipped" in res.message
    assert len(res.hops) < 6 and res.hops[-1].reason == "fell"
    assert all(h.reason is None for h in res.hops[:-1])


@pytest.mark.slow
def test_one_hundred_hops_on_flat_ground_with_a_speed_step():
    """100 hops, forward speed 0 -> 1 m/s -> 0 (a third each), apex 3.6 m, Earth's gravity:
    no fall; every touchdown within 0.1 deg of the commanded attitude and leg angle
    (measured <= 3e-4 rad); apex within 2 % after 5 hops of each command; the speed within
    10 % of the step after 5 hops; momentum constant in every flight to 1e-6 relative."""
    res = run_gait(speed_profile(100), 100)
    s = gait_summary(res)
    assert res.status == Status.CONVERGED and s["hops_landed"] == 100, res.message
    assert s["touchdowns_within_0.1deg"] == 100
    assert s["max_apex_error_rel_after_5_hops"] <= 0.02
    for step in s["speed_steps"]:
        assert step["max_error_after_5_hops_m_s"] <= 0.1, step
    assert s["max_momentum_drift_rel"] <= 1e-6


@pytest.mark.slow
def test_rough_ground_hops_without_falling():
    """The same 100 hops on steps of +-5 cm the controller does not know: >= 95 hops
    without a fall (the touchdown errors grow with the step: the posture is reached at the
    flat ground's touchdown time), and the momentum of every flight constant from the first
    state without a foot contact (the ground acts only in stance): to 1e-6 of the larger of
    |L| and the body's share (measured 5.4e-10), and to 1e-6 of |L| where |L| >= 0.01
    (measured 1.7e-7). Below, the integrator's error of the joints' loop, <= 2e-9 kg m^2/s
    (measured), is the larger: 1.06e-6 of |L| = 1.9e-3 in hop 88."""
    res = run_gait(speed_profile(100), 100, GaitOptions(rough=True))
    landed = len(res.touchdowns()) - (0 if res.reason is None else 1)
    assert landed >= 95, res.message
    assert gait_summary(res)["max_momentum_drift_rel"] <= 1e-6
    moving = [h for h in res.touchdowns()[1:] if abs(h.L_liftoff) >= 0.01]
    assert len(moving) >= 30
    assert max(h.momentum_deviation / abs(h.L_liftoff) for h in moving) <= 1e-6


def test_one_flight_turns_the_body_by_90_degrees_and_lands_on_command():
    """Hop 1 upright, hop 2's flight (0.8 s) turns the body by 90 deg with the leg at its
    placement angle at touchdown: both within 0.1 deg (measured 1e-6 rad). The loop reaches
    ~2.5 rad of the waist, where the joints' holonomy is strongest (the leg over the body)."""
    res = run_gait([HopCommand(3.6, 0.0, 0.0), HopCommand(3.6, 0.0, math.pi / 2)], 2)
    assert res.status == Status.CONVERGED, res.message
    h = res.touchdowns()[-1]
    assert h.theta_cmd == math.pi / 2 and h.plan_solved
    assert abs(h.theta_error) <= 1.75e-3 and abs(h.leg_angle_error) <= 1.75e-3


@pytest.mark.slow
def test_the_attitude_alternates_by_45_degrees_between_touchdowns():
    """Hop after hop the body lands upright, then at 45 deg, then upright...: every touchdown
    within 0.1 deg of its commands (measured <= 5.7e-5 rad). (90 deg changes:
    tests/test_hopper_turns.py, at a higher apex.)"""
    cmds = [HopCommand(3.6, 0.0, (i % 2) * math.pi / 4) for i in range(8)]
    res = run_gait(cmds, 8)
    assert res.status == Status.CONVERGED, res.message
    for h in res.touchdowns():
        assert abs(h.theta_error) <= 1.75e-3 and abs(h.leg_angle_error) <= 1.75e-3
