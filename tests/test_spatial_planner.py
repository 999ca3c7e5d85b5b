"""The spatial planner: legs and loops in joint space whose holonomy is solved on the model.

On the two-arm satellite's reduced model (assets/robots/two_arm_satellite/). The long
measurement over Haar-uniform pairs is scripts/spatial_reach.py (docs/spatial.md).
"""

from __future__ import annotations

import numpy as np
import pytest

from vcc_mj.core.spatial.connection import holonomy
from vcc_mj.core.spatial.paths import (
    Leg,
    Loop,
    SpeedProfile,
    duration,
    joint_path_length,
    path_length,
    speed_norm,
)
from vcc_mj.core.spatial.planner import CHECK_STEPS, SpatialPlanner, Status
from vcc_mj.core.spatial.rotations import geodesic, haar_quaternions, qexp, qmul
from vcc_mj.multibody.spatial import load_spatial

SCENE = "assets/robots/two_arm_satellite/scene.xml"
JOINTS = ("yaw1", "pitch1", "yaw2", "pitch2")


@pytest.fixture(scope="module")
def planner() -> SpatialPlanner:
    return SpatialPlanner(load_spatial(SCENE, "base", JOINTS)[2])


def test_loops_are_closed_inside_the_box_and_reverse_to_the_inverse(planner):
    rng = np.random.default_rng(0)
    coef = 10.0 * rng.normal(size=(4, 4))  # far beyond the box: the tanh holds it inside
    loop = Loop(planner.center, planner.half, coef)
    s = np.linspace(0, 1, 1001)
    phi, dphi = loop(s)
    assert np.all(phi >= planner.lo) and np.all(phi <= planner.hi)
    assert np.ptp(phi, axis=0).min() > planner.half.min()  # and it reaches out
    np.testing.assert_allclose(phi[0], planner.center, atol=1e-15)
    np.testing.assert_allclose(phi[-1], planner.center, atol=1e-12)
    # dphi/ds is the derivative of phi (central differences, error ~h^2 |phi'''|)
    fd = (loop(s[2:])[0] - loop(s[:-2])[0]) / (2 * (s[1] - s[0]))
    np.testing.assert_allclose(dphi[1:-1], fd, atol=2e-2 * np.abs(dphi).max())
    small = Loop(planner.center, planner.half, 0.3 * rng.normal(size=(4, 4)))
    P = holonomy(planner.smap, small, 400)
    back = holonomy(planner.smap, small.reversed(), 400)
    # the reverse path's holonomy is the inverse, to the integration's error (~1e-11 here)
    assert geodesic(qmul(P, back), [1.0, 0, 0, 0]) < 1e-9
    assert geodesic(P, [1.0, 0, 0, 0]) > 1e-3


def test_a_leg_is_timed_by_the_joint_rate_norm():
    """A leg's time at the speed bound is its length in the p-norm of the joint rates over
    u_max: at least the largest excursion over u_max (every joint within the bound) and at most
    4^(1/8) times it."""
    d = np.array([1.0, -1.0, 1.2, 0.0])
    leg = Leg(np.array([0.0, 0.5, -1.0, 0.2]), np.array([0.0, 0.5, -1.0, 0.2]) + d)
    T = duration(leg, u_max=2.0)
    assert T == pytest.approx(float(speed_norm(d)) / 2.0, rel=1e-12)
    assert 0.6 < T < 0.6 * 4 ** (1 / 8)
    assert float(speed_norm(d)) == pytest.approx(
        float(np.sum(np.abs(d) ** 8) ** (1 / 8)), rel=1e-14
    )


def test_speed_profile_on_a_leg_is_the_trapezoid():
    """On a straight leg (no bend) the profile accelerates at accel / 2 (half the budget goes
    to the bends) to u_max and back: T = L / v + 2 v / accel, from rest to rest."""
    d = np.array([3.0, 0.0, 0.0, 0.0])
    leg = Leg(np.zeros(4), d)
    prof = SpeedProfile(leg, u_max=2.0, accel=10.0, samples=4001)
    assert prof.duration == pytest.approx(3.0 / 2.0 + 2 * 2.0 / 10.0, rel=1e-3)
    assert prof.v[0] == 0.0 and prof.v[-1] == 0.0 and prof.v.max() == pytest.approx(2.0)
    assert prof.at(0.0) == (0.0, 0.0)
    assert prof.at(prof.duration)[0] == 1.0


def _scalar_at(prof: SpeedProfile, t: float) -> tuple[float, float]:
    """The profile at one time, written out on Python floats (the formula of
    :meth:`SpeedProfile.at`): the reference the one-pass timeline is held to."""
    t = min(max(float(t), 0.0), prof.duration)
    i = int(min(np.searchsorted(prof.t, t, side="right") - 1, len(prof.t) - 2))
    tau = t - prof.t[i]
    span = prof.t[i + 1] - prof.t[i]
    acc = (prof.v[i + 1] - prof.v[i]) / span if span > 0 else 0.0
    ell = prof.ell[i] + prof.v[i] * tau + 0.5 * acc * tau * tau
    vk = prof.v[i] + acc * tau
    sk = float(np.interp(ell, prof.ell, prof.s))
    rate = float(np.interp(sk, prof.s, prof.rate))
    return sk, (vk / rate if rate > 0 else 0.0)


def test_the_timeline_of_many_instants_is_the_profile_at_each(planner):
    # a plant's control instants in one pass (SpeedProfile.timeline) against one at a time:
    # the same arithmetic on the same doubles, so equal bit for bit (one process)
    loop = Loop(planner.center, planner.half, np.random.default_rng(3).normal(size=(4, 4)))
    prof = SpeedProfile(loop, u_max=1.8, accel=20.0)
    t = np.arange(0.001, prof.duration + 0.0005, 0.001)
    s, sdot = prof.timeline(t)
    ref = np.array([_scalar_at(prof, tk) for tk in t])
    assert np.array_equal(s, ref[:, 0]) and np.array_equal(sdot, ref[:, 1])
    assert prof.at(t[7]) == (s[7], sdot[7])
    assert np.all(np.diff(s) > 0) and s[-1] <= 1.0 and sdot[0] > 0


def test_speed_profile_honours_both_bounds_on_a_bend():
    """On a small circle (R = 0.1 rad, two joints) traversed on its profile, every joint's
    speed stays within u_max and its acceleration (second differences in time) within accel,
    and the speed at the bend is about sqrt(accel R / 2)."""
    R = 0.1

    def circle(s):
        w = 2 * np.pi * np.asarray(s)[..., None]
        e0, e1 = np.eye(4)[0], np.eye(4)[1]
        return R * (np.cos(w) * e0 + np.sin(w) * e1), 2 * np.pi * R * (
            -np.sin(w) * e0 + np.cos(w) * e1
        )

    prof = SpeedProfile(circle, u_max=2.0, accel=10.0, samples=4001)
    t = np.linspace(0, prof.duration, 8001)
    phi = np.array([circle(np.array([prof.at(tk)[0]]))[0][0] for tk in t])
    h = t[1] - t[0]
    vel = np.diff(phi, axis=0) / h
    acc = np.diff(phi, 2, axis=0) / h**2
    assert np.max(np.abs(vel)) <= 2.0
    assert np.max(np.abs(acc)) <= 10.0 * 1.02
    assert 0.5 * np.sqrt(5.0 * R) < prof.v.max() <= 1.01 * np.sqrt(5.0 * R)
    # the speed bound alone: the whole circle at u_max in the rate norm
    assert duration(circle, u_max=2.0) == pytest.approx(path_length(circle) / 2.0)


def test_the_joint_path_length_is_the_euclidean_length_in_joint_space():
    # a straight leg: exactly the distance between its ends (Simpson is exact on a constant)
    a, b = np.array([0.1, -0.2, 0.3, 0.0]), np.array([-0.4, 0.5, 0.3, 1.2])
    assert joint_path_length(Leg(a, b)) == pytest.approx(np.linalg.norm(b - a), rel=1e-14)
    # a circle of radius R in the plane of two joints: 2 pi R (a constant integrand again)
    R = 0.3

    def circle(s):
        w = 2 * np.pi * np.asarray(s, float)[..., None]
        e0, e1 = np.eye(4)[0], np.eye(4)[1]
        return R * (np.cos(w) * e0 + np.sin(w) * e1), 2 * np.pi * R * (
            -np.sin(w) * e0 + np.cos(w) * e1
        )

    assert joint_path_length(circle) == pytest.approx(2 * np.pi * R, rel=1e-12)
    # a loop's integrand varies: Simpson converges to a fine trapezoid sum of the same path
    loop = Loop(np.zeros(4), np.full(4, 1.2), 0.2 * np.arange(16.0).reshape(4, 4) / 16)
    s = np.linspace(0.0, 1.0, 200001)
    v = np.linalg.norm(loop(s)[1], axis=-1)
    fine = float(np.sum((v[1:] + v[:-1]) / 2) * (s[1] - s[0]))
    # (measured 1.7e-5 relative at the default 257 samples, 1e-13 at 4097: Simpson's h^4)
    assert joint_path_length(loop) == pytest.approx(fine, rel=1e-4)
    assert joint_path_length(loop, samples=4097) == pytest.approx(fine, rel=1e-9)
    # in the rate norm (a smoothed max over the joints) the same loop is shorter
    assert path_length(loop) < joint_path_length(loop)


@pytest.mark.parametrize(
    "axis",
    [np.array([1.0, 0, 0]), pytest.param(np.array([0, 0, 1.0]), marks=pytest.mark.slow)],
    ids=["roll", "yaw"],
)
def test_a_half_turn_from_any_posture_to_any_posture(planner, axis):
    """A 180-degree flip about a body axis, from random joints to random joints: converged
    within 1e-4 rad by the fine integration of the executed path (an independent integration,
    16x the plan's steps), the joints at their target, inside their ranges, within 60 s at
    2 rad/s."""
    rng = np.random.default_rng(1)
    q0 = haar_quaternions(rng, 1)[0]
    qt = qmul(q0, qexp(np.pi * axis))
    p0, pt = rng.uniform(planner.lo, planner.hi, (2, 4))
    out = planner.manoeuvre(q0, p0, qt, pt, u_max=2.0, tol=1e-4)
    assert out.status is Status.CONVERGED, out.reason
    q = q0
    for plan in out.plans:
        for seg in plan.segments:
            q = holonomy(planner.smap, seg, CHECK_STEPS, q)
    assert geodesic(q, qt) <= 1e-4
    assert out.error == pytest.approx(float(geodesic(q, qt)), abs=1e-12)
    assert out.joint_error == 0.0
    assert out.time <= 60.0
    s = np.linspace(0, 1, 257)
    for seg in out.plans[-1].segments:
        phi = seg(s)[0]
        assert np.all(phi >= planner.lo - 1e-12) and np.all(phi <= planner.hi + 1e-12)


def test_a_small_correction_is_a_loop_and_a_reversed_loop(planner):
    """From 1e-3 rad off the target at the target joints, the correction plan's two loops
    (starting as a loop and its reverse, which cancel) land within 1e-8 rad."""
    rng = np.random.default_rng(2)
    qt = haar_quaternions(rng, 1)[0]
    q0 = qmul(qt, qexp([6e-4, -5e-4, 5.5e-4]))
    pt = rng.uniform(planner.lo, planner.hi)
    plan = planner.plan(q0, pt, qt, pt, correction=True)
    assert plan is not None and plan.loops == 2
    assert geodesic(planner.measure(q0, plan), qt) < 1e-8


def test_not_converged_says_why(planner):
    """A plant that turns the body 1e-3 rad off every plan (an unmodelled bias) never lands:
    the manoeuvre stops after max_plans with the reason and the error it ended at."""
    rng = np.random.default_rng(3)
    qt = haar_quaternions(rng, 1)[0]
    q0 = qmul(qt, qexp([0.0, 0.02, 0.0]))
    p0 = pt = planner.center

    def biased(q, plan):
        return qmul(planner.measure(q, plan), qexp([1e-3, 0, 0]))

    out = planner.manoeuvre(q0, p0, qt, pt, tol=1e-4, max_plans=2, plant=biased)
    assert out.status is Status.NOT_CONVERGED
    assert "2 plans and still" in out.reason
    assert out.error == pytest.approx(1e-3, rel=1e-3)
    assert len(out.errors) == 2


def test_the_three_appendage_satellite_turns_from_any_attitude_to_any_other():
    """The same planner on the smaller example (three hinges, 5^3 basis): Haar pairs with random
    joints converge within 1e-4 rad on the model's fine integration, within 60 s at 2 rad/s."""
    smap = load_spatial(
        "assets/robots/three_appendage_satellite/scene.xml", "base", ("hinge1", "hinge2", "hinge3")
    )[2]
    small = SpatialPlanner(smap)
    rng = np.random.default_rng(6)
    for _ in range(3):
        q0, qt = haar_quaternions(rng, 2)
        p0, pt = rng.uniform(small.lo, small.hi, (2, 3))
        out = small.manoeuvre(q0, p0, qt, pt, u_max=2.0, tol=1e-4)
        assert out.status is Status.CONVERGED, out.reason
        assert out.error <= 1e-4 and out.time <= 60.0
