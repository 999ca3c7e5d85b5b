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
    arc_at,
    cruise_speed,
    duration,
    ramp_time,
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


def test_trapezoidal_profile_from_rest_to_rest():
    """The arc length of the trapezoid: 0 at rest, the whole length at ramp_time, its rate
    continuous, within the cruise speed, and the slope of the arc (central differences)."""
    L, v, a = 3.0, 2.0, 10.0
    T = ramp_time(L, v, a)
    assert T == pytest.approx(L / v + v / a, rel=1e-14)
    t = np.linspace(0, T, 20001)
    arc, rate = arc_at(t, L, v, a)
    assert arc[0] == 0.0 and arc[-1] == pytest.approx(L, abs=1e-12)
    assert rate[0] == 0.0 and rate[-1] == pytest.approx(0.0, abs=1e-9) and rate.max() <= v
    np.testing.assert_allclose(np.gradient(arc, t)[1:-1], rate[1:-1], atol=2e-3)
    assert np.max(np.abs(np.diff(rate))) <= a * (t[1] - t[0]) * (1 + 1e-9)  # no jump
    # too short to reach v: a triangle
    assert ramp_time(0.1, v, a) == pytest.approx(2 * np.sqrt(0.1 / a), rel=1e-14)


def test_cruise_speed_caps_the_acceleration_on_a_bend():
    """On a circle of radius R (two joints) at speed v the joints accelerate by about v^2 / R:
    the cruise speed is below sqrt(a R) (when that is below u_max), and traversing the circle at
    it (the arc length in the rate norm growing at v) the joints' accelerations, by second
    differences in time, stay within a."""
    R = 0.1
    center = np.zeros(4)

    def circle(s):
        w = 2 * np.pi * np.asarray(s)[..., None]
        e0, e1 = np.eye(4)[0], np.eye(4)[1]
        return center + R * (np.cos(w) * e0 + np.sin(w) * e1), 2 * np.pi * R * (
            -np.sin(w) * e0 + np.cos(w) * e1
        )

    v = cruise_speed(circle, u_max=2.0, accel=10.0, samples=4001)
    assert 0.5 * np.sqrt(10.0 * R) < v <= np.sqrt(10.0 * R) * (1 + 1e-3)
    s = np.linspace(0, 1, 40001)
    rate = speed_norm(circle(s)[1])
    ell = np.concatenate([[0.0], np.cumsum(0.5 * (rate[1:] + rate[:-1]) * np.diff(s))])
    t = np.linspace(0, ell[-1] / v, 4001)
    phi = circle(np.interp(v * t, ell, s))[0]
    acc = np.diff(phi, 2, axis=0) / (t[1] - t[0]) ** 2
    assert np.max(np.abs(acc)) <= 10.0 * 1.01
    assert cruise_speed(circle, u_max=0.5, accel=10.0) == 0.5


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
