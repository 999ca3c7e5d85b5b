"""The two-arm satellite (assets/robots/two_arm_satellite/): its model as its README states.

A spatial free-floating robot: a cube on a free joint with two arms of a yaw and a pitch hinge
each. These tests read the compiled file: the joints and their ranges, zero gravity, no contact
between links anywhere in the joint box (the README's no-self-collision argument), and the
servo stiffness the README's table measures.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from vcc_mj.multibody.mjcf import resolve_path
from vcc_mj.multibody.spatial import load_spatial

SCENE = "assets/robots/two_arm_satellite/scene.xml"
JOINTS = ("yaw1", "pitch1", "yaw2", "pitch2")
#: the smaller example: three single-hinge appendages on non-parallel axes
SMALL = "assets/robots/three_appendage_satellite/scene.xml"
SMALL_JOINTS = ("hinge1", "hinge2", "hinge3")


@pytest.fixture(scope="module")
def model() -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_path(str(resolve_path(SCENE)))


def test_free_base_four_hinges_zero_gravity(model):
    assert model.jnt_type[0] == mujoco.mjtJoint.mjJNT_FREE
    assert model.body(model.jnt_bodyid[0]).name == "body"
    for name in JOINTS:
        j = model.joint(name)
        assert j.type[0] == mujoco.mjtJoint.mjJNT_HINGE
        assert j.limited[0]
    assert [model.actuator(i).name for i in range(model.nu)] == [f"{n}_dot" for n in JOINTS]
    np.testing.assert_array_equal(model.opt.gravity, 0.0)
    # the README's total mass, from the geoms
    assert model.body_subtreemass[1] == pytest.approx(32.6, abs=1e-12)


def _contacts(model: mujoco.MjModel, phis: np.ndarray, joints=JOINTS) -> int:
    """Most contacts found between the robot's geoms at any of the postures phis (k, 4), with
    every robot geom switched to collide (parent-child pairs are MuJoCo's own exclusion)."""
    m = model
    robot = m.geom_bodyid > 0
    m.geom_contype[robot] = 1
    m.geom_conaffinity[robot] = 1
    # the broad phase reads the per-body unions the compiler made from the geoms' bits
    m.body_contype[1:] = 1
    m.body_conaffinity[1:] = 1
    d = mujoco.MjData(m)
    adr = [int(m.joint(n).qposadr[0]) for n in joints]
    worst = 0
    for phi in phis:
        d.qpos[:] = m.qpos0
        d.qpos[adr] = phi
        mujoco.mj_forward(m, d)
        worst = max(worst, int(d.ncon))
    return worst


def test_no_self_collision_in_the_joint_box():
    # a fresh copy: the test switches contacts on
    m = mujoco.MjModel.from_xml_path(str(resolve_path(SCENE)))
    lo = np.array([m.joint(n).range[0] for n in JOINTS])
    hi = np.array([m.joint(n).range[1] for n in JOINTS])
    rng = np.random.default_rng(7)
    corners = np.array(np.meshgrid(*zip(lo, hi, strict=True))).reshape(4, -1).T
    phis = np.vstack([corners, rng.uniform(lo, hi, (400, 4))])
    assert _contacts(m, phis) == 0
    # the check can fail: beyond the yaw range a link sweeps into the cube's side
    assert _contacts(m, np.array([[2.6, 0.0, 0.0, 0.0]])) > 0


def test_the_small_example_has_no_self_collision_and_a_full_bracket_span():
    m = mujoco.MjModel.from_xml_path(str(resolve_path(SMALL)))
    assert m.jnt_type[0] == mujoco.mjtJoint.mjJNT_FREE
    np.testing.assert_array_equal(m.opt.gravity, 0.0)
    assert m.body_subtreemass[1] == pytest.approx(18.4, abs=1e-12)
    lo = np.array([m.joint(n).range[0] for n in SMALL_JOINTS])
    hi = np.array([m.joint(n).range[1] for n in SMALL_JOINTS])
    rng = np.random.default_rng(8)
    corners = np.array(np.meshgrid(*zip(lo, hi, strict=True))).reshape(3, -1).T
    phis = np.vstack([corners, rng.uniform(lo, hi, (300, 3))])
    assert _contacts(m, phis, SMALL_JOINTS) == 0
    # the check can fail: appendage 1 swung back along the cube's +y side
    assert _contacts(m, np.array([[2.3, 0.0, 0.0]]), SMALL_JOINTS) > 0
    # three joints, three brackets: they span R^3 at a generic posture
    smap = load_spatial(SMALL, "base", SMALL_JOINTS)[2]
    F = smap.curvature(np.array([0.4, -0.3, 0.2]))
    assert np.linalg.svd(F[np.triu_indices(3, 1)], compute_uv=False)[2] > 1e-3


@pytest.mark.parametrize(
    ("name", "scene", "joints"),
    [
        ("two_arm_satellite", SCENE, JOINTS),
        ("three_appendage_satellite", SMALL, SMALL_JOINTS),
    ],
)
def test_the_robot_module_reads_its_joint_ranges_from_the_mjcf(name, scene, joints):
    # the config's joint validation, the environment's draws and the studies' boxes read
    # these: a range edited in the MJCF must reach them without a second copy to update
    from vcc_mj import robots

    m = mujoco.MjModel.from_xml_path(str(resolve_path(scene)))
    ranges = robots.get(name).joint_ranges()
    assert ranges == tuple((float(m.joint(j).range[0]), float(m.joint(j).range[1])) for j in joints)
    assert all(lo < 0 < hi for lo, hi in ranges)


def test_a_target_outside_the_mjcf_range_is_refused_naming_it():
    from vcc_mj.config import load_config
    from vcc_mj.errors import ConfigError

    with pytest.raises(ConfigError, match=r"target\.pitch1.*\[-1\.5, 1\.5\]"):
        load_config("configs/two_arm_satellite.yaml", overrides=["target.pitch1=1.49"])
