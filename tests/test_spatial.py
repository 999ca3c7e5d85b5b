"""The spatial reduced model: the mechanical connection from MuJoCo, its curvature, the attitude.

omega = A(phi) phi_dot with A = -I_lock^-1 Sigma (vcc_mj.core.spatial.connection), fitted to
MuJoCo's mj_angmomMat (vcc_mj.multibody.spatial), on the two-arm satellite
(assets/robots/two_arm_satellite/).
"""

from __future__ import annotations

import itertools

import mujoco
import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.interpolate import CubicHermiteSpline

from vcc_mj.core.spatial.connection import holonomy
from vcc_mj.core.spatial.rotations import (
    attitude_field,
    attitude_from,
    geodesic,
    haar_quaternions,
    qexp,
    qlog,
    qmat,
    qmul,
)
from vcc_mj.errors import ConfigError
from vcc_mj.multibody.mjcf import resolve_path
from vcc_mj.multibody.spatial import effective_inertia, load_spatial, servo_stiffness

SCENE = "assets/robots/two_arm_satellite/scene.xml"
JOINTS = ("yaw1", "pitch1", "yaw2", "pitch2")


@pytest.fixture(scope="module")
def loaded():
    return load_spatial(SCENE, "base", JOINTS)


@pytest.fixture(scope="module")
def smap(loaded):
    return loaded[2]


# ---- rotations ----
def test_quaternion_exp_log_and_matrix():
    rng = np.random.default_rng(0)
    v = rng.normal(size=(50, 3))
    v *= (rng.uniform(0, np.pi, 50) / np.linalg.norm(v, axis=1))[:, None]
    np.testing.assert_allclose(qlog(qexp(v)), v, atol=1e-12)
    # the matrix of a product is the product of the matrices (body-to-world composition)
    p, q = haar_quaternions(rng, 2)
    np.testing.assert_allclose(qmat(qmul(p, q)), qmat(p) @ qmat(q), atol=1e-14)
    # a rotation by a about z turns x into (cos a, sin a, 0)
    np.testing.assert_allclose(
        qmat(qexp([0, 0, 0.7])) @ [1, 0, 0], [np.cos(0.7), np.sin(0.7), 0], atol=1e-15
    )
    # the geodesic distance: the angle of the relative rotation, pi at a half turn, q ~ -q
    assert geodesic(p, qmul(p, qexp([0, np.pi, 0]))) == pytest.approx(np.pi, abs=1e-12)
    assert geodesic(p, -p) == pytest.approx(0.0, abs=1e-12)
    assert geodesic(p, qmul(p, qexp([1e-7, 0, 0]))) == pytest.approx(1e-7, rel=1e-8)


def test_attitude_from_forms_and_errors():
    q = attitude_from({"axis": [0, 0, 2], "angle": np.pi})
    np.testing.assert_allclose(q, [0, 0, 0, 1], atol=1e-15)
    np.testing.assert_allclose(attitude_from([0, 0, np.pi]), q, atol=1e-15)
    np.testing.assert_allclose(attitude_from([0, 0, 0, 1]), q, atol=1e-15)
    for bad, words in [
        ([1, 1, 0, 0], "unit norm"),
        ([np.nan, 0, 0], "not finite"),
        ([1, 0], "2 values"),
        ({"axis": [0, 0, 0], "angle": 1}, "not be zero"),
        ({"axis": [0, 0, 1]}, "axis and angle"),
    ]:
        with pytest.raises(ValueError, match=words):
            attitude_from(bad)


def test_attitude_field_names_the_field():
    np.testing.assert_allclose(
        attitude_field({"axis": [1, 0, 0], "angle": np.pi / 2}, "target.attitude"),
        [np.sqrt(0.5), np.sqrt(0.5), 0, 0],
        atol=1e-15,
    )
    with pytest.raises(ConfigError, match=r"initial.attitude = \[1, 1, 0, 0\]: .*unit norm") as e:
        attitude_field([1, 1, 0, 0], "initial.attitude")
    assert e.value.fields == ("initial.attitude",)
    with pytest.raises(ConfigError, match="rotation vector"):
        attitude_field("upside down", "target.attitude")


# ---- the fit ----
def test_connection_matches_mj_angmomMat_off_grid(loaded):
    """At random postures and attitudes, the fitted connection equals MuJoCo's own: A =
    -(R^T M_rot)^-1 R^T M_phi from mj_angmomMat. 1e-9: the fit is an exact interpolation
    (the entries are trigonometric of degree two per hinge), so what is left is rounding in the
    5^4-point inversion, ~1e-13 here; 1e-9 leaves 1e4 for other processors."""
    model, _robot, smap = loaded
    data = mujoco.MjData(model)
    mat = np.zeros((3, model.nv))
    rng = np.random.default_rng(11)
    for q in haar_quaternions(rng, 10):
        phi = rng.uniform(-np.pi, np.pi, 4)
        data.qpos[:3] = rng.normal(size=3)
        data.qpos[3:7] = q
        data.qpos[7:] = phi
        mujoco.mj_forward(model, data)
        mujoco.mj_angmomMat(model, data, mat, 1)
        R = qmat(q)
        A_mj = -np.linalg.solve(R.T @ mat[:, 3:6], R.T @ mat[:, 6:])
        np.testing.assert_allclose(smap.connection(phi), A_mj, rtol=0, atol=1e-9)


@pytest.mark.parametrize(
    ("scene", "joints"),
    [
        (SCENE, JOINTS),
        ("assets/robots/three_appendage_satellite/scene.xml", ("hinge1", "hinge2", "hinge3")),
    ],
    ids=["two_arm", "three_appendage"],
)
def test_connection_against_mujoco_free_motion(scene, joints):
    """MuJoCo's own motion: the satellite set moving with joint velocities phi_dot and the body
    rate the model gives for zero momentum, then left alone (servos off). Every step the
    measured body rate qvel[3:6] equals A(phi) phi_dot, and the attitude the model integrates
    along MuJoCo's joint path equals MuJoCo's, both to 1e-9 [rad/s relative, rad]. The reasons
    for 1e-9: the momentum MuJoCo conserves is zero to rounding at the start and RK4 at 1e-4 s
    keeps it to ~1e-13; the joint path between samples is cubic Hermite (error ~h^4 phi'''' ~
    1e-15 rad); the model's own Magnus integration on the samples ~1e-14."""
    _, _, smap = load_spatial(scene, "base", joints)
    n = len(joints)
    model = mujoco.MjModel.from_xml_path(str(resolve_path(scene)))
    model.opt.timestep = 1e-4
    model.actuator_gainprm[:, 0] = 0.0  # servos off: no joint torque at all
    model.actuator_biasprm[:, 2] = 0.0
    data = mujoco.MjData(model)
    rng = np.random.default_rng(3)
    q0 = haar_quaternions(rng, 1)[0]
    phi0 = rng.uniform(-0.5, 0.5, n)
    dphi0 = rng.uniform(-1.0, 1.0, n)
    data.qpos[3:7] = q0
    data.qpos[7:] = phi0
    data.qvel[3:6] = smap.connection(phi0) @ dphi0
    data.qvel[6:] = dphi0
    mujoco.mj_forward(model, data)
    steps = 4000  # 0.4 s: the joints stay well inside their ranges (no limit impulse)
    t, phis, dphis, worst = [0.0], [phi0.copy()], [dphi0.copy()], 0.0
    for _ in range(steps):
        mujoco.mj_step(model, data)
        phi, dphi = data.qpos[7:].copy(), data.qvel[6:].copy()
        omega = smap.connection(phi) @ dphi
        worst = max(
            worst, float(np.max(np.abs(data.qvel[3:6] - omega))) / float(np.max(np.abs(omega)))
        )
        t.append(data.time)
        phis.append(phi)
        dphis.append(dphi)
    assert worst < 1e-9
    assert np.ptp(np.array(phis), axis=0).max() > 0.2  # the joints did move
    spline = CubicHermiteSpline(np.array(t), np.array(phis), np.array(dphis))
    T = t[-1]

    def path(s):
        return spline(s * T), spline(s * T, 1) * T

    q_model = holonomy(smap, path, steps, q0)
    turned = geodesic(q0, data.qpos[3:7])
    assert turned > 0.05  # the body turned
    assert geodesic(q_model, data.qpos[3:7]) < 1e-9


# ---- attitude propagation ----
def _loop(center, a, b):
    """A closed joint path: phi(s) = center + a (1 - cos 2 pi s) + b sin 2 pi s."""
    c, a, b = (np.asarray(x, float) for x in (center, a, b))

    def path(s):
        s = np.asarray(s)
        w = 2 * np.pi * s.reshape(s.shape + (1,) * a.ndim)
        return c + a * (1 - np.cos(w)) + b * np.sin(w), 2 * np.pi * (a * np.sin(w) + b * np.cos(w))

    return path


def test_holonomy_against_a_fine_integration(smap):
    """The Magnus propagation against DOP853 at rtol 1e-13 on q_dot = q (0, omega)/2 along a
    large loop: 1e-9 rad at 400 steps, and the error falls 16-fold per halving of the step
    (fourth order: a wrong sign of the commutator term would make it second order)."""
    path = _loop([0.2, -0.3, 0.1, 0.4], [0.5, -0.4, 0.3, 0.6], [0.4, 0.5, -0.6, 0.2])
    q0 = np.array([0.5, 0.5, -0.5, 0.5])

    def rhs(s, y):
        phi, dphi = path(np.array(s))
        w = smap.connection(phi) @ dphi
        return 0.5 * qmul(y, np.concatenate([[0.0], w]))

    fine = solve_ivp(rhs, (0, 1), q0, method="DOP853", rtol=1e-13, atol=1e-14).y[:, -1]
    fine /= np.linalg.norm(fine)
    assert geodesic(q0, fine) > 0.02  # a loop that turns the body
    errs = [float(geodesic(holonomy(smap, path, n, q0), fine)) for n in (25, 50, 400)]
    assert errs[2] < 1e-9
    assert 12 < errs[0] / errs[1] < 21


def test_batched_holonomy_equals_single(smap):
    """Loops in a batch turn the body as each loop alone (to rounding: numpy's batched solve
    and matmul may order their sums differently from a single one)."""
    rng = np.random.default_rng(5)
    a, b = rng.uniform(-0.4, 0.4, (2, 3, 4))
    batch = holonomy(smap, _loop(np.zeros(4), a, b), 40)
    for k in range(3):
        single = holonomy(smap, _loop(np.zeros(4), a[k], b[k]), 40)
        np.testing.assert_allclose(batch[k], single, rtol=0, atol=1e-14)


# ---- curvature ----
def test_connection_derivatives_against_finite_differences(smap):
    rng = np.random.default_rng(2)
    phi = rng.uniform(-1, 1, 4)
    A, dA = smap.connection_derivatives(phi)
    np.testing.assert_allclose(A, smap.connection(phi), rtol=0, atol=1e-14)
    eps = 1e-6
    for k in range(4):
        e = np.zeros(4)
        e[k] = eps
        fd = (smap.connection(phi + e) - smap.connection(phi - e)) / (2 * eps)
        # central differences: error ~eps^2 |A'''| ~ 1e-12, rounding ~1e-16/eps = 1e-10
        np.testing.assert_allclose(dA[k], fd, rtol=0, atol=1e-8)


def test_small_loops_turn_by_the_curvature(smap):
    """A small square loop of side eps in the (phi_i, phi_j) plane (first +phi_i, then +phi_j)
    turns the body by eps^2 F_ij + O(eps^3): the rotation vector over eps^2 tends to F_ij, its
    error falling linearly with eps (measured 2x per halving, within 1.6-2.4)."""
    phi = np.array([0.3, 0.2, -0.1, 0.4])
    F = smap.curvature(phi)
    np.testing.assert_allclose(F, -np.swapaxes(F, 0, 1), atol=1e-15)

    def square(i, j, eps):
        corners = [phi.copy() for _ in range(5)]
        corners[1][i] += eps
        corners[2][i] += eps
        corners[2][j] += eps
        corners[3][j] += eps
        q = np.array([1.0, 0, 0, 0])
        for p0, p1 in itertools.pairwise(corners):

            def leg(s, p0=p0, p1=p1):
                s = np.asarray(s)[..., None]
                return p0 + s * (p1 - p0), np.broadcast_to(p1 - p0, (*s.shape[:-1], 4))

            q = holonomy(smap, leg, 20, q)
        return qlog(q) / eps**2

    for i, j in [(0, 1), (0, 3), (1, 2), (2, 3)]:
        errs = [float(np.linalg.norm(square(i, j, e) - F[i, j])) for e in (2e-3, 1e-3)]
        assert errs[1] < 1e-2 * np.linalg.norm(F[i, j]) + 1e-4
        assert 1.6 < errs[0] / errs[1] < 2.4


def test_brackets_span_all_three_axes(smap):
    """The joints' Lie brackets F_ij span R^3 at generic postures (the attitude is controllable
    by loops): the smallest singular value of the six F_ij is above 1e-3 rad per rad^2 at 20
    random postures of the box (measured 6.8e-3 at the least). The largest is 0.2-3.5: the
    brackets turn the body far more easily about one axis than the others. At phi = 0 the arms'
    symmetry leaves the roll axis x out of the connection itself."""
    rng = np.random.default_rng(4)
    for phi in rng.uniform(smap.lower, smap.upper, (20, 4)):
        F = smap.curvature(phi)
        s = np.linalg.svd(F[np.triu_indices(4, 1)], compute_uv=False)
        assert s[2] > 1e-3
    np.testing.assert_allclose(smap.connection(np.zeros(4))[0], 0.0, atol=1e-12)


# ---- refusals and the servo stiffness ----
def test_refuses_a_planar_base_and_a_missing_joint():
    with pytest.raises(ConfigError, match="not a free joint") as e:
        load_spatial(
            "assets/robots/three_joint_space_robot/scene.xml", "yaw", ("shoulder1", "elbow1")
        )
    assert e.value.fields == ("mjcf.base",)
    with pytest.raises(ConfigError, match="no joint 'elbow'") as e:
        load_spatial(SCENE, "base", ("yaw1", "elbow"))
    assert e.value.fields == ("mjcf.actuated",)
    with pytest.raises(ConfigError, match="n >= 2"):
        load_spatial(SCENE, "base", ("yaw1",))


def test_servo_stiffness_names_the_soft_posture(loaded):
    """The README's table: the softest mode of I_eff over the grid of the box is 0.0143 kg m^2
    with both arms pitched onto their yaw axes (it is the yaw joints' mode), and kv 200 at
    5e-5 s gives kv h / I_eff = 0.70 (a 5^4 grid here: it holds the README's 9^4 grid's
    softest posture, the pitch limits)."""
    model, robot, _ = loaded
    st = servo_stiffness(model, robot, kv=200, h=5e-5, points=5)
    assert st.inertia == pytest.approx(0.014285, rel=1e-4)
    assert st.ratio == pytest.approx(0.70, abs=0.005)
    assert abs(st.posture[1]) == 1.5 and abs(st.posture[3]) == 1.5
    assert st.joint in ("yaw1", "yaw2")
    # the effective inertia is the inverse of the joint block of M^-1 (two formulas, one matrix)
    data = mujoco.MjData(model)
    data.qpos[7:] = st.posture
    mujoco.mj_forward(model, data)
    M = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, M)
    np.testing.assert_allclose(
        effective_inertia(model, robot, st.posture),
        np.linalg.inv(np.linalg.inv(M)[6:, 6:]),
        rtol=1e-10,
    )
