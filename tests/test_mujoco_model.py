"""The MJCF models are the paper's robots, built from the config: what the tests check.

(a) MuJoCo's angular momentum about the centre of mass equals the reduced model's A(q) q_dot / m0
    at random states and velocities, for the paper's and for random parameters;
(d) the models compile from the configs, every element is named, no armature/damping/friction;
(e) every config parameter reaches the compiled model, and changing one changes it;
(f) "the MJCF is the physics": the files as shipped hold the paper's values, the parameters reach
    single models and every run of a batch through the one path of vcc_mj.multibody.params, and
    the physics is the same as before that path existed.
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest
from conftest import PLAIN_SERVO
from mujoco.batch import Batch

from vcc_mj import robots
from vcc_mj.config import load_config
from vcc_mj.errors import ConfigError
from vcc_mj.multibody.model import (
    INTEGRATORS,
    RobotHandles,
    build_model,
    build_spec,
    robot_dir,
    robot_path,
    scene_path,
)
from vcc_mj.multibody.params import (
    apply_batch_params,
    apply_fields,
    physical_fields,
    read_fields,
)
from vcc_mj.multibody.sensors import add_work_sensors
from vcc_mj.scenario import make_system
from vcc_mj.simulation import mujoco_timing

#: the shipped robots' MJCF names, from their modules (vcc_mj.robots)
ACTUATORS = {r.name: r.multibody.actuators for r in robots.REGISTRY.values() if r.multibody}
POINT_BODIES = {r.name: r.multibody.point_bodies for r in robots.REGISTRY.values() if r.multibody}
BASE_BODY = "base"  # the base body of both shipped robots: the paper's body (M, J)

ROBOTS = ("hopping_robot", "space_robot")


def xml_config(name: str):
    """The paper config with the plain velocity servo that its scene XML holds (the configs'
    PI servo adds integral actuators: tests/test_servo.py)."""
    return load_config(name, list(PLAIN_SERVO))


# random robots around the paper's (each factor in [0.5, 2]); they must pass config validation
RANDOM_PARAMS = 3


def _random_configs(name: str, rng: np.random.Generator) -> list:
    cfg = xml_config(name)
    out = [cfg]
    while len(out) < 1 + RANDOM_PARAMS:
        sets = [f"params.{k}={v * rng.uniform(0.5, 2.0)!r}" for k, v in cfg.params.items()]
        try:
            out.append(cfg.with_overrides(sets))
        except ConfigError:  # e.g. no closed-form first integral for these values
            continue
    return out


@pytest.mark.parametrize("name", ROBOTS)
def test_angular_momentum_is_the_reduced_models_A_qdot(name: str) -> None:
    """(a) m0 L_MuJoCo = A(q) q_dot: the MJCF is the robot of eq. (33)-(34) / eq. (50).

    The base's linear velocity is random too: the momentum about the centre of mass must not
    depend on it. The only difference allowed is the point masses' tiny rotational inertia
    I_p omega_z, which the test computes from MuJoCo's own body angular velocities.
    """
    rng = np.random.default_rng(3)
    for cfg in _random_configs(name, rng):
        model = build_model(cfg)
        data = mujoco.MjData(model)
        h = RobotHandles.from_model(model, name)
        system = make_system(cfg)
        m0 = float(system.momentum_scale())
        worst_rel = worst_exact = 0.0
        for _ in range(100):
            data.qpos[:] = rng.uniform(-4, 4, model.nq)
            data.qvel[:] = rng.uniform(-6, 6, model.nv)
            L = h.angular_momentum(model, data)
            q, qd = h.read_q(data), h.read_qdot(data)
            terms = system.A(q) * qd / m0
            L_red = float(terms.sum())
            scale = float(np.abs(terms).sum())
            ids = h.point_bodies
            L_point = float(np.sum(model.body_inertia[ids, 2] * data.cvel[ids, 2]))
            bound = h.point_inertia_momentum_bound(model, data)
            # explained exactly by the point inertias ...
            assert abs(L - L_red - L_point) <= 1e-12 * scale
            # ... and bounded by them
            assert abs(L - L_red) <= bound + 1e-12 * scale
            worst_rel = max(worst_rel, abs(L - L_red) / scale)
            worst_exact = max(worst_exact, abs(L - L_red - L_point) / scale)
        # with point_inertia = 1e-9 the raw agreement is a few 1e-9 of the momentum's scale
        assert worst_rel < 5e-8, worst_rel


@pytest.mark.parametrize("name", ROBOTS)
def test_a_over_m0_is_the_locked_inertia_about_the_centre_of_mass(name: str) -> None:
    """a(q)/m0 - J = sum m_i |x_i - c|^2 over the point masses and the body CG, from MuJoCo's
    positions: the geometric meaning of eq. (34)/(50). For the hopping robot with r = 0 the
    three masses are on one line and this is c1/m0 (c2 = c3 = 0)."""
    rng = np.random.default_rng(5)
    cfgs = [xml_config(name)]
    if name == "hopping_robot":
        cfgs.append(load_config(name, ["params.r=0"]))
    for cfg in cfgs:
        model = build_model(cfg)
        data = mujoco.MjData(model)
        h = RobotHandles.from_model(model, name)
        system = make_system(cfg)
        m0 = float(system.momentum_scale())
        for _ in range(20):
            data.qpos[:] = rng.uniform(-4, 4, model.nq)
            mujoco.mj_kinematics(model, data)
            mujoco.mj_comPos(model, data)
            bodies = [h.base_body, *h.point_bodies]
            rel = data.xipos[bodies, :2] - h.com(data)[:2]
            locked = float(np.sum(model.body_mass[bodies] * np.sum(rel**2, axis=1)))
            a, _, _ = system.abc(h.read_q(data))
            assert locked == pytest.approx(float(a) / m0 - cfg.params["J"], rel=1e-12)
            if name == "hopping_robot" and cfg.params["r"] == 0:
                assert locked == pytest.approx(float(system.c1(h.read_q(data)[0])) / m0, rel=1e-12)


@pytest.mark.parametrize("name", ROBOTS)
def test_zero_momentum_initial_state(name: str) -> None:
    """set_state: joint speeds as asked, centre of mass at rest at the origin, L = 0."""
    cfg = xml_config(name)
    model = build_model(cfg)
    data = mujoco.MjData(model)
    h = RobotHandles.from_model(model, name)
    q = np.array(cfg.q0())
    h.set_state(model, data, q, [0.7, -1.3])
    np.testing.assert_allclose(h.read_q(data), q, rtol=0, atol=0)
    np.testing.assert_allclose(h.read_qdot(data)[:2], [0.7, -1.3], rtol=0, atol=0)
    assert abs(h.angular_momentum(model, data)) < 1e-13
    np.testing.assert_allclose(h.com(data)[:2], 0.0, atol=1e-14)
    mujoco.mj_subtreeVel(model, data)
    np.testing.assert_allclose(data.subtree_linvel[h.base_body], 0.0, atol=1e-13)
    # the reduced model's theta_dot = B(q) u, up to the point inertias (relative ~1e-9)
    system = make_system(cfg)
    theta_dot = float((system.B(q) @ np.array([0.7, -1.3]))[2])
    assert h.read_qdot(data)[2] == pytest.approx(theta_dot, rel=1e-7)


@pytest.mark.parametrize("name", ROBOTS)
def test_handles_read_and_write_named_elements(name: str) -> None:
    model = build_model(xml_config(name))
    data = mujoco.MjData(model)
    h = RobotHandles.from_model(model, name)
    qs, vs = [0.1, 0.2, 0.3], [-0.2, -0.4, -0.6]
    for c, qv, vv in zip(h.coordinates, qs, vs, strict=True):
        data.joint(c).qpos = qv
        data.joint(c).qvel = vv
    np.testing.assert_array_equal(h.read_q(data), qs)
    np.testing.assert_array_equal(h.read_qdot(data), vs)
    h.write_u(data, [1.5, -2.5])
    for j, a in enumerate(ACTUATORS[name]):
        assert data.actuator(a).ctrl[0] == [1.5, -2.5][j]
    # the sensors agree with the accessors
    mujoco.mj_forward(model, data)
    for c in h.coordinates:
        assert data.sensor(f"{c}_pos").data[0] == data.joint(c).qpos[0]
    np.testing.assert_allclose(data.sensor("com").data, h.com(data), rtol=0, atol=1e-15)
    L = h.angular_momentum(model, data)
    assert data.sensor("angmom").data[2] == pytest.approx(L, rel=1e-12, abs=1e-15)


@pytest.mark.parametrize("name", ROBOTS)
def test_models_compile_and_every_element_is_named(name: str) -> None:
    """(d) compile from the config; every body, joint, geom, site, actuator, sensor is named."""
    model = build_model(xml_config(name))
    kinds = {
        mujoco.mjtObj.mjOBJ_BODY: model.nbody,
        mujoco.mjtObj.mjOBJ_JOINT: model.njnt,
        mujoco.mjtObj.mjOBJ_GEOM: model.ngeom,
        mujoco.mjtObj.mjOBJ_SITE: model.nsite,
        mujoco.mjtObj.mjOBJ_ACTUATOR: model.nu,
        mujoco.mjtObj.mjOBJ_SENSOR: model.nsensor,
        mujoco.mjtObj.mjOBJ_CAMERA: model.ncam,
        mujoco.mjtObj.mjOBJ_LIGHT: model.nlight,
    }
    for kind, n in kinds.items():
        names = [mujoco.mj_id2name(model, kind, i) for i in range(n)]
        assert all(names), (kind, names)
        assert len(set(names)) == len(names), (kind, names)
    assert model.nq == model.nv == 5 and model.nu == 2
    assert [model.actuator(i).name for i in range(model.nu)] == list(ACTUATORS[name])
    assert model.body(BASE_BODY).id == 1 and model.camera("track").id >= 0
    assert model.site("base_cg").bodyid[0] == model.body(BASE_BODY).id


@pytest.mark.parametrize("name", ROBOTS)
def test_physics_has_only_what_the_paper_has(name: str) -> None:
    """No gravity, contacts, armature, damping, friction, springs or joint limits."""
    model = build_model(xml_config(name))
    np.testing.assert_array_equal(model.opt.gravity, 0.0)
    np.testing.assert_array_equal(model.dof_armature, 0.0)
    np.testing.assert_array_equal(model.dof_damping, 0.0)
    np.testing.assert_array_equal(model.dof_frictionloss, 0.0)
    np.testing.assert_array_equal(model.jnt_stiffness, 0.0)
    np.testing.assert_array_equal(model.jnt_limited, 0)
    np.testing.assert_array_equal(model.geom_contype, 0)
    np.testing.assert_array_equal(model.geom_conaffinity, 0)
    # mass comes only from the paper's bodies and point masses
    cfg = xml_config(name)
    p = cfg.params
    m0 = p["M"] + p["m1"] + p["m2"]
    assert model.body_subtreemass[model.body(BASE_BODY).id] == pytest.approx(m0, rel=1e-15)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    assert not data.warning.number.any()


def _expected_fields(name: str, cfg) -> dict[str, list[tuple[str, str, object]]]:
    """Config key -> [(model field, element name, expected value)] it must set."""
    p, mj = cfg.params, cfg.mujoco
    pi = mj["point_inertia"]
    out: dict[str, list] = {}
    if name == "hopping_robot":
        out["M"] = [("body_mass", "base", p["M"])]
        out["J"] = [("body_inertia", "base", [p["J"]] * 3)]
        out["r"] = [("body_pos", "upper_leg", [0, -p["r"], 0])]
        out["m1"] = [("body_mass", "lower_leg", p["m1"])]
        out["m2"] = [("body_mass", "upper_leg", p["m2"])]
        out["d"] = [
            ("body_ipos", "upper_leg", [p["d"], 0, 0]),
            ("body_pos", "lower_leg", [2 * p["d"], 0, 0]),
        ]
    else:
        out["M"] = [("body_mass", "base", p["M"])]
        out["J"] = [("body_inertia", "base", [p["J"]] * 3)]
        out["r"] = [("body_pos", "arm1", [p["r"], 0, 0]), ("body_pos", "arm2", [-p["r"], 0, 0])]
        out["m1"] = [("body_mass", "arm1", p["m1"])]
        out["m2"] = [("body_mass", "arm2", p["m2"])]
        out["l1"] = [("body_ipos", "arm1", [p["l1"], 0, 0])]
        out["l2"] = [("body_ipos", "arm2", [p["l2"], 0, 0])]
    out["point_inertia"] = [("body_inertia", b, [pi] * 3) for b in POINT_BODIES[name]]
    return out


def _field(model: mujoco.MjModel, field: str, element: str) -> np.ndarray:
    return np.asarray(getattr(model, field)[model.body(element).id])


@pytest.mark.parametrize("name", ROBOTS)
def test_every_config_parameter_reaches_the_compiled_model(name: str) -> None:
    """(e) the config is the one source of truth: each key sets its field, and changing it
    (by a factor 1.3) changes the compiled model there."""
    cfg = xml_config(name)
    model = build_model(cfg)
    expected = _expected_fields(name, cfg)
    mj = cfg.mujoco
    # every parameter and every model-side mujoco setting has a check here (the control rate
    # and the servos' feed-forward are the plant's: a clock and a force it computes at run time)
    model_keys = set(cfg.params) | (set(mj) - {"control_rate", "feedforward"})
    assert model_keys == set(expected) | {
        "timestep", "integrator", "kv", "u_max", "ki", "setpoint_filter"
    }  # fmt: skip
    for items in expected.values():
        for field, element, value in items:
            np.testing.assert_allclose(_field(model, field, element), value, rtol=1e-15, atol=0)
    assert model.opt.timestep == mj["timestep"]
    assert model.opt.integrator == INTEGRATORS[mj["integrator"]]
    np.testing.assert_array_equal(model.actuator_gainprm[:, 0], mj["kv"])
    np.testing.assert_array_equal(model.actuator_biasprm[:, 2], -mj["kv"])
    np.testing.assert_array_equal(model.actuator_ctrlrange, [[-mj["u_max"], mj["u_max"]]] * 2)
    np.testing.assert_array_equal(model.actuator_ctrllimited, 1)

    for key in expected:
        section = "mujoco" if key == "point_inertia" else "params"
        value = mj[key] if section == "mujoco" else cfg.params[key]
        changed = build_model(cfg.with_overrides([f"{section}.{key}={value * 1.3!r}"]))
        cfg2 = cfg.with_overrides([f"{section}.{key}={value * 1.3!r}"])
        for field, element, new in _expected_fields(name, cfg2)[key]:
            got = _field(changed, field, element)
            np.testing.assert_allclose(got, new, rtol=1e-15, atol=0)
            assert not np.allclose(got, _field(model, field, element), rtol=1e-6, atol=0)
    for key, value, check in (
        ("timestep", 2e-4, lambda m: m.opt.timestep == 2e-4),
        ("integrator", "implicitfast", lambda m: m.opt.integrator == 3),
        ("kv", 321.0, lambda m: np.all(m.actuator_gainprm[:, 0] == 321.0)),
        ("u_max", 7.5, lambda m: np.all(m.actuator_ctrlrange[:, 1] == 7.5)),
        # the servos' integral parts: gain ki on their activation, -ki on the joint position
        ("ki", 4e5, lambda m: m.nu == 4 and np.all(m.actuator_gainprm[2:, 0] == 4e5)),
        ("ki", 4e5, lambda m: np.all(m.actuator_biasprm[2:, 1] == -4e5)),
        # the set-point filter: MuJoCo's filter dynamics with the time constant
        ("setpoint_filter", 3e-3, lambda m: np.all(m.actuator_dyntype == 2)),
        ("setpoint_filter", 3e-3, lambda m: np.all(m.actuator_dynprm[:, 0] == 3e-3)),
    ):
        assert check(build_model(cfg.with_overrides([f"mujoco.{key}={value}"]))), key
    with_ff = build_model(cfg.with_overrides(["mujoco.feedforward=backward"]))
    assert with_ff.nu == model.nu and with_ff.nq == model.nq
    np.testing.assert_array_equal(with_ff.actuator_gainprm, model.actuator_gainprm)


def test_changing_a_mass_changes_the_dynamics() -> None:
    """(e) the mass reaches the physics, not just a field: theta_dot for the same joint speeds."""
    rates = []
    for m1 in (0.5, 0.8):
        cfg = load_config("hopping_robot", [f"params.m1={m1}"])
        model = build_model(cfg)
        data = mujoco.MjData(model)
        h = RobotHandles.from_model(model, cfg.system)
        h.set_state(model, data, np.array(cfg.q0()), [0.5, 1.0])
        rates.append(h.read_qdot(data)[2])
    assert abs(rates[0] - rates[1]) > 1e-3


@pytest.mark.parametrize("name", ROBOTS)
def test_mjcf_files_hold_the_paper_values(name: str) -> None:
    """The files open as they are with the paper's robot: compiling the scene XML directly gives
    the same model as building it from the paper config (nothing in the XML is stale)."""
    raw = mujoco.MjModel.from_xml_path(str(scene_path(name)))
    built = build_model(xml_config(name))
    for field in (
        "body_mass",
        "body_inertia",
        "body_pos",
        "body_quat",
        "body_ipos",
        "jnt_pos",
        "jnt_axis",
        "jnt_type",
        "geom_size",
        "geom_pos",
        "geom_quat",
        "site_pos",
        "cam_pos",
        "actuator_gainprm",
        "actuator_biasprm",
        "actuator_ctrlrange",
    ):
        np.testing.assert_allclose(
            getattr(raw, field), getattr(built, field), rtol=1e-12, atol=1e-15, err_msg=field
        )
    assert raw.opt.timestep == built.opt.timestep
    assert raw.opt.integrator == built.opt.integrator
    np.testing.assert_array_equal(raw.opt.gravity, 0.0)
    # the robot file is one robot, loadable on its own
    assert mujoco.MjModel.from_xml_path(str(robot_path(name))).nu == 2
    # every field the parameters set holds exactly the paper config's value in the file itself
    cfg = xml_config(name)
    fields = physical_fields(name, cfg.params, cfg.mujoco["point_inertia"])
    for key, value in read_fields(raw, fields).items():
        np.testing.assert_array_equal(value, fields[key], err_msg=str(key))
    # ... and in the robot file alone, as MuJoCo reads it (no scene, no config)
    alone = mujoco.MjModel.from_xml_path(str(robot_path(name)))
    for key, value in read_fields(alone, fields).items():
        np.testing.assert_array_equal(value, fields[key], err_msg=str(key))


@pytest.mark.parametrize("name", ROBOTS)
def test_spec_is_free_of_controller_state(name: str) -> None:
    """build_spec returns a fresh spec each call: two calls compile to the same model, and
    editing one spec (as a parameter sweep or a controller might) changes neither the other
    spec nor any spec built later."""
    cfg = xml_config(name)
    s1, s2 = build_spec(cfg), build_spec(cfg)
    fields = ("body_mass", "body_inertia", "body_pos", "actuator_gainprm", "actuator_biasprm")
    ref = s2.compile()
    np.testing.assert_array_equal(s1.compile().body_mass, ref.body_mass)
    s1.body(BASE_BODY).mass = 3.0 * s1.body(BASE_BODY).mass
    s1.actuator(ACTUATORS[name][0]).set_to_velocity(kv=1.0)
    edited = s1.compile()
    assert edited.body(BASE_BODY).mass[0] == pytest.approx(3.0 * ref.body(BASE_BODY).mass[0])
    assert edited.actuator(ACTUATORS[name][0]).gainprm[0] == 1.0
    assert ref.actuator(ACTUATORS[name][0]).gainprm[0] == cfg.mujoco["kv"]
    for model in (s2.compile(), build_spec(cfg).compile()):
        for field in fields:
            np.testing.assert_array_equal(getattr(model, field), getattr(ref, field), field)
    assert Path(scene_path(name)).is_file() and Path(robot_path(name)).is_file()


def test_control_period_must_be_whole_physics_steps() -> None:
    cfg = load_config("space_robot")
    timing = mujoco_timing(cfg)
    assert timing.substeps == round(1 / (cfg.mujoco["control_rate"] * cfg.mujoco["timestep"]))
    assert timing.dt_ctrl == pytest.approx(1 / cfg.mujoco["control_rate"], rel=1e-12)
    assert timing.n_ctrl * timing.dt_ctrl == pytest.approx(cfg.simulation["T"], rel=1e-12)
    with pytest.raises(ConfigError, match="whole number of physics steps"):
        mujoco_timing(cfg.with_overrides(["mujoco.control_rate=1500"]))


def test_no_multibody_model_for_the_chained_form() -> None:
    with pytest.raises(ConfigError, match="no multibody model"):
        build_model(load_config("chained_form"))


# ---- (f) the MJCF is the physics: one path from the parameters to the model fields ------------
def _legacy_layout(system: str, p: dict[str, float], pi: float) -> dict[str, dict]:
    """``vcc_mj.multibody.model.layout`` as it was before ``vcc_mj.multibody.params`` (commit
    38f1466), frozen here to pin that the refactor left the models as they were."""
    pi3 = [pi] * 3
    if system == "hopping_robot":
        M, J, r, m1, m2, d = (p[k] for k in ("M", "J", "r", "m1", "m2", "d"))
        hy = max(r, 0.25 * d)
        return {
            "body": {
                "base": {"mass": M, "inertia": [J, J, J], "ipos": [0, 0, 0]},
                "upper_leg": {"pos": [0, -r, 0], "mass": m2, "inertia": pi3, "ipos": [d, 0, 0]},
                "lower_leg": {"pos": [2 * d, 0, 0], "mass": m1, "inertia": pi3, "ipos": [0, 0, 0]},
            },
            "geom": {
                "base_box": {"size": [0.6 * hy, hy, 0.15 * hy]},
                "upper_leg_capsule": {"fromto": [0, 0, 0, 2 * d, 0, 0], "size": [0.06 * d]},
                "m2_sphere": {"pos": [d, 0, 0], "size": [0.1 * d]},
                "lower_leg_capsule": {"fromto": [-2 * d, 0, 0, 0, 0, 0], "size": [0.035 * d]},
                "foot_sphere": {"size": [0.15 * d]},
            },
            "site": {},
            "camera": {"track": {"pos": [0, 0, 8 * d]}},
        }
    M, J, r, m1, m2, l1, l2 = (p[k] for k in ("M", "J", "r", "m1", "m2", "l1", "l2"))
    s = 0.5 * (l1 + l2)
    hx = max(r, 0.2 * s)
    return {
        "body": {
            "base": {"mass": M, "inertia": [J, J, J], "ipos": [0, 0, 0]},
            "arm1": {"pos": [r, 0, 0], "mass": m1, "inertia": pi3, "ipos": [l1, 0, 0]},
            "arm2": {"pos": [-r, 0, 0], "mass": m2, "inertia": pi3, "ipos": [l2, 0, 0]},
        },
        "geom": {
            "base_box": {"size": [hx, 0.6 * hx, 0.15 * hx]},
            "arm1_capsule": {"fromto": [0, 0, 0, l1, 0, 0], "size": [0.05 * s]},
            "tip1_sphere": {"pos": [l1, 0, 0], "size": [0.12 * s]},
            "arm2_capsule": {"fromto": [0, 0, 0, l2, 0, 0], "size": [0.05 * s]},
            "tip2_sphere": {"pos": [l2, 0, 0], "size": [0.12 * s]},
        },
        "site": {"tip1": {"pos": [l1, 0, 0]}, "tip2": {"pos": [l2, 0, 0]}},
        "camera": {"track": {"pos": [0, 0, 7 * s]}},
    }


def _legacy_build_model(cfg) -> mujoco.MjModel:
    """The builder of commit 38f1466 (MjSpec, every layout value overwritten), on today's files."""
    mj = cfg.mujoco
    spec = mujoco.MjSpec.from_file(str(scene_path(cfg.system)))
    spec.modelname = cfg.scenario
    spec.option.timestep = float(mj["timestep"])
    spec.option.integrator = INTEGRATORS[mj["integrator"]]
    spec.option.gravity = np.zeros(3)
    lay = _legacy_layout(cfg.system, cfg.params, mj["point_inertia"])
    for kind in ("body", "geom", "site", "camera"):
        for name, values in lay[kind].items():
            element = getattr(spec, kind)(name)
            for attr, v in values.items():
                if attr == "size":
                    v = [*v, *[0.0] * (3 - len(v))]
                v = np.asarray(v, float) if np.ndim(v) else float(v)
                setattr(element, attr, v)
    for name in ACTUATORS[cfg.system]:
        act = spec.actuator(name)
        act.set_to_velocity(kv=float(mj["kv"]))
        act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
        act.ctrlrange = np.array([-mj["u_max"], mj["u_max"]], float)
    # and the sensors of the joints' torques and work, which every model carries since
    robot = robots.get(cfg.system)
    add_work_sensors(spec, robot.coordinate_names()[: robot.n_joints])
    return spec.compile()


#: model fields of the visual geometry (no mass): the new builder scales the MJCF's sizes where
#: the old one multiplied hand-kept ratios, so they may differ in the last bit. dof_length is the
#: compiler's characteristic length of a dof, from the geom sizes; the dynamics here don't use it.
VISUAL_FIELDS = frozenset(
    {"geom_size", "geom_aabb", "geom_rbound", "cam_pos", "cam_pos0", "cam_poscom0", "dof_length"}
)


def _parameter_sets(name: str, n_random: int = 4, seed: int = 11) -> list:
    """The paper config, r = 0, and random robots (parameters and point inertia)."""
    rng = np.random.default_rng(seed)
    cfg = xml_config(name)
    out = [cfg, cfg.with_overrides(["params.r=0"])]
    while len(out) < 2 + n_random:
        sets = [f"params.{k}={v * rng.uniform(0.5, 2.0)!r}" for k, v in cfg.params.items()]
        sets.append(f"mujoco.point_inertia={rng.uniform(1e-9, 1e-6)!r}")
        try:
            out.append(cfg.with_overrides(sets))
        except ConfigError:
            continue
    return out


def _array_fields(model: mujoco.MjModel) -> dict[str, np.ndarray]:
    out = {}
    for name in dir(model):
        if name.startswith("_"):
            continue
        value = getattr(model, name, None)
        if isinstance(value, np.ndarray) and value.dtype.kind in "fiub":
            out[name] = value
    return out


@pytest.mark.parametrize("name", ROBOTS)
def test_build_equals_the_builder_before_the_one_path(name: str) -> None:
    """build_model is the old builder's model, field by field, over six parameter sets: every
    numeric field bit-equal (masses, inertias, positions, joints, actuators, the compiler's and
    mj_setConst's constants, options), the visual geometry to a few ulps."""
    for cfg in _parameter_sets(name):
        new, old = build_model(cfg), _legacy_build_model(cfg)
        fields_new, fields_old = _array_fields(new), _array_fields(old)
        assert fields_new.keys() == fields_old.keys()
        for field, value in fields_new.items():
            if field in VISUAL_FIELDS:
                np.testing.assert_allclose(
                    value, fields_old[field], rtol=1e-14, atol=0, err_msg=field
                )
            else:
                np.testing.assert_array_equal(value, fields_old[field], err_msg=field)
        for opt in ("timestep", "integrator", "gravity"):
            np.testing.assert_array_equal(getattr(new.opt, opt), getattr(old.opt, opt))
        for stat in ("meaninertia", "meanmass", "meansize", "extent"):
            np.testing.assert_allclose(
                getattr(new.stat, stat), getattr(old.stat, stat), rtol=1e-14, err_msg=stat
            )
        assert new.opt.timestep == cfg.mujoco["timestep"]


#: the model fields that carry the physics of these robots, and the constants derived from them
PHYSICS_FIELDS = (
    "body_mass",
    "body_inertia",
    "body_ipos",
    "body_iquat",
    "body_pos",
    "body_quat",
    "body_subtreemass",
    "body_invweight0",
    "dof_invweight0",
    "jnt_pos",
    "jnt_axis",
    "actuator_gainprm",
    "actuator_biasprm",
    "actuator_ctrlrange",
    "actuator_acc0",
)


def _step_runs(models: list[mujoco.MjModel], rng: np.random.Generator, n: int):
    """(qpos, qvel, ctrl) starts for each model and the states after n mj_step each."""
    nq, nv, nu = models[0].nq, models[0].nv, models[0].nu
    starts = [
        (rng.uniform(-2, 2, nq), rng.uniform(-3, 3, nv), rng.uniform(-5, 5, nu)) for _ in models
    ]
    ends = []
    for model, (qpos, qvel, ctrl) in zip(models, starts, strict=True):
        data = mujoco.MjData(model)
        data.qpos[:], data.qvel[:], data.ctrl[:] = qpos, qvel, ctrl
        for _ in range(n):
            mujoco.mj_step(model, data)
        ends.append((data.qpos.copy(), data.qvel.copy()))
    return starts, ends


@pytest.mark.parametrize("name", ROBOTS)
def test_batch_runs_get_the_physics_of_separately_built_models(name: str) -> None:
    """apply_batch_params on a Batch of the base model gives run i the physics of
    build_model(cfg_i): the same fields, and the same states after 40 mj_step, bit for bit."""
    cfgs = _parameter_sets(name, n_random=3)
    base = cfgs[0]
    cfgs = [
        c.with_overrides([f"mujoco.point_inertia={base.mujoco['point_inertia']!r}"]) for c in cfgs
    ]
    per_run = {k: np.array([c.params[k] for c in cfgs]) for k in base.params}
    batch = Batch(build_model(base), len(cfgs), nthread=2)
    apply_batch_params(batch, name, per_run, base.params, base.mujoco["point_inertia"])
    refs = [build_model(c) for c in cfgs]
    for i, ref in enumerate(refs):
        got = batch.get_model(i)
        for field in PHYSICS_FIELDS:
            np.testing.assert_array_equal(getattr(got, field), getattr(ref, field), err_msg=field)
    starts, ends = _step_runs(refs, np.random.default_rng(2), 40)
    qpos, qvel, ctrl = batch.bind("qpos"), batch.bind("qvel"), batch.bind("ctrl")
    for i, (q, v, u) in enumerate(starts):
        qpos[i], qvel[i], ctrl[i] = q, v, u
    batch.step(nstep=40)
    for i, (q, v) in enumerate(ends):
        np.testing.assert_array_equal(qpos[i], q)
        np.testing.assert_array_equal(qvel[i], v)


@pytest.mark.parametrize("name", ROBOTS)
def test_apply_fields_reparameterises_a_compiled_model(name: str) -> None:
    """apply_fields on a compiled MjModel (then mj_setConst) is build_model of the new parameters,
    in the physics fields and in 40 mj_step."""
    cfgs = _parameter_sets(name, n_random=2, seed=4)
    for cfg in cfgs[1:]:
        model = build_model(cfgs[0])
        apply_fields(model, physical_fields(name, cfg.params, cfg.mujoco["point_inertia"]))
        ref = build_model(cfg)
        for field in PHYSICS_FIELDS:
            np.testing.assert_array_equal(getattr(model, field), getattr(ref, field), err_msg=field)
        rng = np.random.default_rng(8)
        (start,), (end,) = _step_runs([ref], rng, 40)
        data = mujoco.MjData(model)
        data.qpos[:], data.qvel[:], data.ctrl[:] = start
        for _ in range(40):
            mujoco.mj_step(model, data)
        np.testing.assert_array_equal(data.qpos, end[0])
        np.testing.assert_array_equal(data.qvel, end[1])


@pytest.mark.parametrize("name", ROBOTS)
def test_physical_fields_are_the_parameters_only(name: str) -> None:
    """One function for one run and for many: per-run arrays give the rows of the scalar calls;
    a missing or unknown parameter is an error; the batch entry point checks its inputs."""
    cfgs = _parameter_sets(name, n_random=3)
    pi = 3e-9
    arrays = {k: np.array([c.params[k] for c in cfgs]) for k in cfgs[0].params}
    many = physical_fields(name, arrays, pi)
    for i, cfg in enumerate(cfgs):
        one = physical_fields(name, cfg.params, pi)
        assert one.keys() == many.keys()
        for key, value in one.items():
            np.testing.assert_array_equal(many[key][i], value, err_msg=str(key))
    # only mass-carrying body fields, every body of the robot, the point inertia where it belongs
    assert {kind for kind, _, _ in many} == {"body"}
    assert {attr for _, _, attr in many} == {"mass", "inertia", "ipos", "pos"}
    for body in POINT_BODIES[name]:
        np.testing.assert_array_equal(many[("body", body, "inertia")], pi)
    params = dict(cfgs[0].params)
    with pytest.raises(ConfigError, match="missing"):
        physical_fields(name, {k: v for k, v in params.items() if k != "M"}, pi)
    with pytest.raises(ConfigError, match="unknown"):
        physical_fields(name, {**params, "l3": 1.0}, pi)
    batch = Batch(build_model(cfgs[0]), 3, nthread=1)
    with pytest.raises(ConfigError, match="no parameter"):
        apply_batch_params(batch, name, {"l3": np.ones(3)}, params, pi)
    with pytest.raises(ValueError, match=r"shape \(3,\)"):
        apply_batch_params(batch, name, {"M": np.ones(4)}, params, pi)
    # a scalar override is every run's value; no override leaves the base model's physics
    apply_batch_params(batch, name, {"M": 7.0}, params, pi)
    np.testing.assert_array_equal(batch.body(BASE_BODY).mass[:, 0], 7.0)


@pytest.mark.parametrize("name", ROBOTS)
def test_visual_geometry_follows_the_physics(name: str) -> None:
    """The massless geoms are where the physics puts the joints and masses, for any parameters:
    capsule ends on the joints and point masses, spheres and tip sites on the point masses; their
    sizes scale with the robot's length, the base box reaches the joint(s)."""
    raw = mujoco.MjModel.from_xml_path(str(scene_path(name)))
    rng = np.random.default_rng(9)
    for cfg in _parameter_sets(name):
        model = build_model(cfg)
        data = mujoco.MjData(model)
        data.qpos[:] = rng.uniform(-2, 2, model.nq)
        mujoco.mj_kinematics(model, data)

        def ends(geom: str, m=model, d=data) -> np.ndarray:
            g = m.geom(geom).id
            half = m.geom_size[g, 1] * d.geom_xmat[g].reshape(3, 3)[:, 2]
            return np.array([d.geom_xpos[g] - half, d.geom_xpos[g] + half])

        def near(a, b) -> None:
            np.testing.assert_allclose(a, b, rtol=0, atol=1e-12)

        p = cfg.params
        if name == "hopping_robot":
            # the knee is the upper leg's end (the lower leg's frame moves with the slide l)
            upper = data.body("upper_leg")
            waist = upper.xpos
            knee = waist + upper.xmat.reshape(3, 3) @ model.body("lower_leg").pos
            near(sorted(map(tuple, ends("upper_leg_capsule"))), sorted([tuple(waist), tuple(knee)]))
            near(data.geom("m2_sphere").xpos, data.body("upper_leg").xipos)
            near(data.geom("foot_sphere").xpos, data.body("lower_leg").xipos)
            k, reach, reach0 = p["d"], max(p["r"], 0.25 * p["d"]), 1.0
        else:
            for i in (1, 2):
                arm = data.body(f"arm{i}")
                hinge_and_tip = sorted([tuple(arm.xpos), tuple(arm.xipos)])
                near(sorted(map(tuple, ends(f"arm{i}_capsule"))), hinge_and_tip)
                near(data.geom(f"tip{i}_sphere").xpos, arm.xipos)
                near(data.site(f"tip{i}").xpos, arm.xipos)
            s = 0.5 * (p["l1"] + p["l2"])
            k, reach, reach0 = s / 0.325, max(p["r"], 0.2 * s), 0.18
        for g in range(model.ngeom):
            geom = model.geom(g).name
            if geom == "backdrop":
                continue
            scale = reach / reach0 if geom == "base_box" else k
            np.testing.assert_allclose(
                model.geom(g).size[0], raw.geom(geom).size[0] * scale, rtol=1e-14, err_msg=geom
            )
        assert model.camera("track").pos[2] == pytest.approx(raw.camera("track").pos[2] * k)


def _readme_rows(system: str) -> dict[str, list[str]]:
    """First-column name (in backticks) -> cells, from every table of the robot's README."""
    rows = {}
    for line in (robot_dir(system) / "README.md").read_text(encoding="utf-8").splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if line.startswith("|") and cells[0].startswith("`") and len(cells) >= 5:
            rows[cells[0].strip("`")] = cells
    return rows


@pytest.mark.parametrize("name", ROBOTS)
def test_robot_readme_tables_hold_the_shipped_values(name: str) -> None:
    """Each robot folder (Menagerie layout) has its README, whose parameter and settings tables
    give exactly the paper config's values, i.e. what the MJCF holds."""
    from fractions import Fraction

    assert {p.name for p in robot_dir(name).iterdir()} >= {f"{name}.xml", "scene.xml", "README.md"}
    cfg = xml_config(name)
    rows = _readme_rows(name)
    values = {**cfg.params, **cfg.mujoco}
    expected = [*cfg.params, "point_inertia", "timestep", "integrator", "kv", "u_max"]
    assert set(rows) == set(expected)
    for key in expected:
        cell = rows[key][2]
        if key == "integrator":
            assert cell == values[key]
        else:
            assert float(Fraction(cell)) == values[key], (key, cell)
    # the README's viewer command names this scene
    text = (robot_dir(name) / "README.md").read_text(encoding="utf-8")
    assert f"python -m mujoco.viewer --mjcf assets/robots/{name}/scene.xml" in text


@pytest.mark.parametrize("name", ["space_robot", "hopping_robot", "hopping_robot_hop"])
def test_empty_constraint_stage_is_skipped_bit_for_bit(name: str) -> None:
    """The paper robots have no contact, limit, equality or friction loss: build_model switches
    MuJoCo's constraint stage off, and the states are bit for bit those with it on."""
    cfg = xml_config(name)
    fast = build_model(cfg)
    assert fast.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_CONSTRAINT
    full = build_spec(cfg).compile()
    assert not full.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_CONSTRAINT
    states = []
    for model in (fast, full):
        data = mujoco.MjData(model)
        data.qvel[:] = np.linspace(-0.7, 0.9, model.nv)
        data.ctrl[:] = np.linspace(0.5, -1.5, model.nu)
        mujoco.mj_step(model, data, nstep=2000)
        states.append(np.r_[data.qpos, data.qvel, data.sensordata])
    np.testing.assert_array_equal(states[0], states[1])


def test_friction_keeps_the_constraint_stage() -> None:
    """plant.friction is a friction-loss constraint: the stage must stay on, or it would vanish."""
    model = build_model(load_config("space_robot", ["plant.friction=0.01"]))
    assert not model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_CONSTRAINT
    assert np.any(model.dof_frictionloss > 0)
