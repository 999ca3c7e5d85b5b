"""The spatial baseline: iterated first-order sinusoidal steering (Murray-Sastry, Lafferriere-
Sussmann) on the two-arm satellite's reduced model. Its reach over Haar-uniform pairs beside the
planner's is scripts/spatial_reach.py --method sinusoids (docs/spatial.md)."""

from __future__ import annotations

import numpy as np
import pytest

from vcc_mj.core.spatial.connection import holonomy
from vcc_mj.core.spatial.planner import Status, measure_plan
from vcc_mj.core.spatial.rotations import geodesic, qexp, qlog, qmul
from vcc_mj.core.spatial.sinusoids import SinusoidSteering
from vcc_mj.multibody.spatial import load_spatial

SCENE = "assets/robots/two_arm_satellite/scene.xml"
JOINTS = ("yaw1", "pitch1", "yaw2", "pitch2")


@pytest.fixture(scope="module")
def steering() -> SinusoidSteering:
    return SinusoidSteering(load_spatial(SCENE, "base", JOINTS)[2])


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_a_small_circle_turns_the_body_by_the_bracket_times_its_signed_area(steering, sign):
    # rotation / area -> F_ij with an error of order r (the next term of the loop's holonomy):
    # halving r halves it; a wrong orientation or area (the tanh's slope off the box centre)
    # would leave an error of order one
    base = steering.center + 0.3
    F = steering.smap.curvature(base)
    for i, j in steering.planes:
        errs = []
        for r in (0.01, 0.005):
            area = sign * np.pi * r * r
            rot = qlog(holonomy(steering.smap, steering.circle(base, i, j, area), 256))
            errs.append(np.linalg.norm(rot / area - F[i, j]) / np.linalg.norm(F[i, j]))
        assert errs[1] < 0.02, (i, j, errs)
        assert 1.6 < errs[0] / errs[1] < 2.5, (i, j, errs)


def test_the_cycles_run_where_the_brackets_span_three_axes(steering):
    # at the box centre (a symmetric posture) every bracket points along one axis: cycles
    # there could turn the body about that axis only
    at_center = np.linalg.svd(steering.brackets(steering.center), compute_uv=False)
    assert at_center[-1] < 1e-9 * at_center[0]
    sv = np.linalg.svd(steering.brackets(steering.base), compute_uv=False)
    assert sv[-1] == pytest.approx(steering.base_sigma)
    assert sv[-1] >= 1e-3  # rad per rad^2 (docs/spatial.md: >= 6.8e-3 at random postures)
    room = np.minimum(steering.base - steering.lo, steering.hi - steering.base)
    assert np.all(room >= 0.5 * steering.half - 1e-12)


def test_a_small_turn_converges_and_the_joints_end_at_their_target(steering):
    rng = np.random.default_rng(4)
    phi_t = steering.base + rng.uniform(-0.2, 0.2, 4)
    q0 = np.array([0.5, 0.5, -0.5, 0.5])
    axis = rng.standard_normal(3)
    qt = qmul(q0, qexp(0.05 * axis / np.linalg.norm(axis)))
    out = steering.manoeuvre(q0, phi_t + 0.1, qt, phi_t, tol=1e-4)
    assert out.status is Status.CONVERGED, out.reason
    assert out.error <= 1e-4
    assert out.error == pytest.approx(float(geodesic(steering_final(steering, q0, out), qt)))
    assert out.joint_error <= 1e-12  # every segment ends exactly where the next begins
    assert out.time > 0 and len(out.plans) >= 3  # leg, cycles, leg


def steering_final(steering: SinusoidSteering, q0: np.ndarray, out) -> np.ndarray:
    """The attitude after every plan of an outcome, integrated again on the model."""
    q = q0
    for plan in out.plans:
        q = measure_plan(steering.smap, q, plan)
    return q


def test_a_steering_that_runs_out_of_time_says_so(steering):
    short = SinusoidSteering(steering.smap, max_time=5.0)
    q0 = np.array([1.0, 0.0, 0.0, 0.0])
    qt = qexp(np.array([0.0, np.pi, 0.0]))  # a half turn
    out = short.manoeuvre(q0, short.base, qt, short.base, tol=1e-4)
    assert out.status is Status.NOT_CONVERGED
    assert out.error > 1e-4
    assert "limit 5 s" in out.reason and f"{out.error:.3g} rad" in out.reason


def test_radius_outside_its_range_is_refused(steering):
    with pytest.raises(ValueError, match="radius must be in"):
        SinusoidSteering(steering.smap, radius=1.5)
