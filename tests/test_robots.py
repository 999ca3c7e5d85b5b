"""The robot registry (vcc_mj.robots): one place per robot, consistent with the reduced models
and the MJCF files it names, and free of side effects on import."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import mujoco
import numpy as np
import pytest

from vcc_mj import robots
from vcc_mj.config import bundled_config_names, load_config
from vcc_mj.errors import ConfigError
from vcc_mj.robots import BaseKind, CoordinateKind, Spread, parameter_factors

HAND_DERIVED = [r for r in robots.REGISTRY.values() if r.system_class is not None]
SHIPPED = [r for r in robots.REGISTRY.values() if r.multibody is not None]


def test_importing_the_registry_imports_neither_mujoco_nor_the_config():
    code = (
        "import sys; import vcc_mj.robots; "
        "bad = [m for m in sys.modules if m in ('mujoco', 'vcc_mj.config', 'yaml') "
        "or m.startswith(('vcc_mj.multibody', 'vcc_mj.sim'))]; "
        "print(','.join(bad))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "", out.stdout


def test_every_module_of_the_package_is_a_registered_robot():
    """A robot is registered by its module being in vcc_mj/robots/: no list to edit."""
    folder = Path(robots.__file__).parent
    files = {p.stem for p in folder.glob("*.py")} - {"__init__", "base"}
    modules = {type(r).__module__ for r in robots.REGISTRY.values()}
    assert modules == {"vcc_mj.robots.base"}  # every robot is a Robot value ...
    owners = {sys.modules[f"vcc_mj.robots.{f}"].ROBOT.name for f in files}
    assert owners == set(robots.names())  # ... defined by one module each
    assert robots.names()[-1] == "mjcf"  # the hand-derived robots first


def test_every_bundled_config_names_a_registered_robot():
    for name in bundled_config_names():
        assert load_config(name).system in robots.names()


def test_an_unknown_robot_is_a_config_error_listing_the_known_ones():
    with pytest.raises(ConfigError, match="choose one of chained_form, hopping_robot"):
        robots.get("walker")


@pytest.mark.parametrize("robot", HAND_DERIVED, ids=lambda r: r.name)
def test_a_robots_coordinates_are_its_reduced_models(robot):
    """Names, order, angles and lower bounds: the registry and core/systems say the same."""
    cls = robot.system_class
    assert cls.name == robot.name
    assert robot.coordinate_names() == cls.coordinates
    assert robot.angles == cls.angles
    assert {c.name: c.lower for c in robot.coordinates if c.lower is not None} == cls.lower_bounds
    assert robot.base_kind is BaseKind.PLANAR and robot.n_joints == len(cls.inputs) == 2
    for c in robot.coordinates:
        assert (c.kind is CoordinateKind.ANGLE) == (c.name in cls.angles)


@pytest.mark.parametrize("robot", SHIPPED, ids=lambda r: r.name)
def test_a_shipped_robots_mjcf_has_every_element_the_registry_names(robot):
    model = mujoco.MjModel.from_xml_path(str(robot.scene_path()))
    mb = robot.multibody
    assert [model.actuator(i).name for i in range(model.nu)] == list(mb.actuators)
    for name in (*mb.base_joints, *robot.coordinate_names()):
        assert model.joint(name).id >= 0
    for name in (mb.base_body, mb.joint_body, *mb.point_bodies, *mb.length_bodies):
        assert model.body(name).id >= 0
    assert model.site(mb.track_site).id >= 0 and model.camera(mb.camera).id >= 0
    assert model.geom(mb.base_geom).bodyid[0] == model.body(mb.base_body).id
    assert robot.robot_path().is_file() and (robot.assets_dir() / "README.md").is_file()


@pytest.mark.parametrize("robot", SHIPPED, ids=lambda r: r.name)
def test_the_field_map_sets_only_fields_the_mjcf_has_and_broadcasts(robot):
    """Scalar parameters give the fields' own shapes; arrays of B values give B of each."""
    p = {k: 1.0 + 0.1 * i for i, k in enumerate(robot.param_names)}
    one = robot.fields(p, 1e-6)
    many = robot.fields({k: np.full(4, v) for k, v in p.items()}, 1e-6)
    spec = mujoco.MjSpec.from_file(str(robot.scene_path()))
    for (kind, name, attr), v in one.items():
        assert getattr(spec, kind)(name) is not None, (kind, name)
        np.testing.assert_array_equal(many[(kind, name, attr)], np.broadcast_to(v, (4, *v.shape)))


def test_parameter_factors_are_seeded_and_a_smaller_study_is_a_prefix():
    names = robots.get("space_robot").param_names
    a = parameter_factors(names, np.random.default_rng(11), 0.1, 30, pool=200)
    b = parameter_factors(names, np.random.default_rng(11), 0.1, 190, pool=200)
    assert list(a) == list(names)
    for k in names:
        np.testing.assert_array_equal(a[k], b[k][:30])
        assert np.all(np.abs(b[k] - 1.0) <= 0.1) and np.ptp(b[k]) > 0.15  # spread over the range


def test_sign_factors_are_distinct_corners():
    names = robots.get("hopping_robot").param_names
    f = parameter_factors(names, np.random.default_rng(3), 0.05, 20, spread=Spread.SIGNS)
    rows = np.column_stack([f[k] for k in names])
    assert rows.shape == (20, len(names)) and len({tuple(r) for r in rows}) == 20
    assert set(np.round(np.abs(rows - 1.0), 12).ravel()) == {0.05}
