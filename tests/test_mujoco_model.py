"""The MJCF models are the paper's robots, built from the config (issue 3, tests a, d, e).

(a) MuJoCo's angular momentum about the centre of mass equals the reduced model's A(q) q_dot / m0
    at random states and velocities, for the paper's and for random parameters;
(d) the models compile from the configs, every element is named, no armature/damping/friction;
(e) every config parameter reaches the compiled model, and changing one changes it.
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest

from vcc_mj.config import load_config
from vcc_mj.errors import ConfigError
from vcc_mj.multibody.model import (
    ACTUATORS,
    BASE_BODY,
    INTEGRATORS,
    POINT_BODIES,
    RobotHandles,
    build_model,
    build_spec,
    layout,
    robot_path,
    scene_path,
)
from vcc_mj.multibody.sim import substeps
from vcc_mj.systems import make_system

ROBOTS = ("hopping_robot", "space_robot")

# random robots around the paper's (each factor in [0.5, 2]); they must pass config validation
RANDOM_PARAMS = 3


def _random_configs(name: str, rng: np.random.Generator) -> list:
    cfg = load_config(name)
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
    cfgs = [load_config(name)]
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
    cfg = load_config(name)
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
    model = build_model(load_config(name))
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
    model = build_model(load_config(name))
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
    model = build_model(load_config(name))
    np.testing.assert_array_equal(model.opt.gravity, 0.0)
    np.testing.assert_array_equal(model.dof_armature, 0.0)
    np.testing.assert_array_equal(model.dof_damping, 0.0)
    np.testing.assert_array_equal(model.dof_frictionloss, 0.0)
    np.testing.assert_array_equal(model.jnt_stiffness, 0.0)
    np.testing.assert_array_equal(model.jnt_limited, 0)
    np.testing.assert_array_equal(model.geom_contype, 0)
    np.testing.assert_array_equal(model.geom_conaffinity, 0)
    # mass comes only from the paper's bodies and point masses
    cfg = load_config(name)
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
    cfg = load_config(name)
    model = build_model(cfg)
    expected = _expected_fields(name, cfg)
    mj = cfg.mujoco
    # every parameter and every model-side mujoco setting has a check here
    model_keys = set(cfg.params) | (set(mj) - {"control_rate"})
    assert model_keys == set(expected) | {"timestep", "integrator", "kv", "u_max"}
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
    ):
        assert check(build_model(cfg.with_overrides([f"mujoco.{key}={value}"]))), key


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
    built = build_model(load_config(name))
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
    # the layout of the paper config is what the XML holds (sizes of the visual geoms too)
    lay = layout(name, load_config(name).params, load_config(name).mujoco["point_inertia"])
    for geom, values in lay["geom"].items():
        if "size" in values and "fromto" not in values:
            assert raw.geom(geom).size[0] == pytest.approx(values["size"][0], rel=1e-12)


@pytest.mark.parametrize("name", ROBOTS)
def test_spec_is_free_of_controller_state(name: str) -> None:
    """build_spec returns a fresh spec each call: two calls compile to the same model, and
    editing one spec (as a parameter sweep or a controller might) changes neither the other
    spec nor any spec built later."""
    cfg = load_config(name)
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
    assert substeps(cfg) == round(1 / (cfg.mujoco["control_rate"] * cfg.mujoco["timestep"]))
    with pytest.raises(ConfigError, match="whole number of physics steps"):
        substeps(cfg.with_overrides(["mujoco.control_rate=1500"]))


def test_no_multibody_model_for_the_chained_form() -> None:
    with pytest.raises(ConfigError, match="no multibody model"):
        build_model(load_config("chained_form"))
