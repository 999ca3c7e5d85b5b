"""system: mjcf -- the reduced model of any planar free-floating robot, derived from its MJCF.

The paper's two robots through ``system: mjcf`` (their own files in assets/robots/) must give
the hand-derived a, b, c, F, N, D and runs; F must be the quadrature of c_hat / a_hat; the
momentum map must be the one the MuJoCo plant measures; an unsuitable file must be refused in
one paragraph naming the element.
"""

from __future__ import annotations

import copy
import functools
import math
import tempfile
from pathlib import Path

import mujoco
import numpy as np
import pytest
import yaml
from scipy.integrate import quad

from vcc_mj.cli import EXIT_USAGE, main
from vcc_mj.config import read_raw_config, validate
from vcc_mj.multibody.model import RobotHandles, build_model, robot_dir
from vcc_mj.multibody.reduce import mjcf_momentum_map
from vcc_mj.scenario import make_system
from vcc_mj.simulation import simulate_mujoco, simulate_reduced

#: the paper robots as system: mjcf: (bundled config, base joints, actuated joints)
PAPER = {
    "space_robot": (("base_x", "base_y", "theta"), ("psi1", "psi2")),
    "hopping_robot": (("base_x", "base_y", "theta"), ("l", "psi")),
}
#: the paper's parametrisation carries a, b, c (and A) m0 times the physical inertias; the space
#: robot measures its arm angles clockwise, so its b, c are the negatives of MuJoCo's
SIGN_BC = {"space_robot": -1.0, "hopping_robot": 1.0}


def as_mjcf(name: str, **overrides) -> dict:
    """The bundled config of a paper robot, rewritten as system: mjcf on its own scene file."""
    raw, _, _ = read_raw_config(name)
    raw = copy.deepcopy(raw)
    base, actuated = PAPER[name]
    raw.pop("params")
    raw["system"] = "mjcf"
    raw["scenario"] = f"{name}_mjcf"
    raw["mjcf"] = {
        "path": str(robot_dir(name) / "scene.xml"),
        "base": list(base),
        "actuated": list(actuated),
    }
    for key, value in overrides.items():
        section, _, field = key.partition(".")
        raw.setdefault(section, {})[field] = value
    return raw


@functools.cache
def pair(name: str, T: float | None = None, point_inertia: float | None = None):
    """(hand-derived config, system: mjcf config) of a paper robot; with ``point_inertia``, both
    on robots whose point masses have that rotational inertia (the mjcf one on a copy of the
    file, the hand-derived one through mujoco.point_inertia)."""
    over = {} if T is None else {"simulation.T": T}
    hand_raw, _, _ = read_raw_config(name)
    hand_raw = copy.deepcopy(hand_raw)
    if T is not None:
        hand_raw["simulation"]["T"] = T
    mj_raw = as_mjcf(name, **over)
    if point_inertia is not None:
        hand_raw["mujoco"]["point_inertia"] = point_inertia
        folder = Path(tempfile.mkdtemp(prefix=f"{name}-"))
        for f in (f"{name}.xml", "scene.xml"):
            text = (robot_dir(name) / f).read_text()
            pi = f"{point_inertia:g}"
            text = text.replace('diaginertia="1e-9 1e-9 1e-9"', f'diaginertia="{pi} {pi} {pi}"')
            (folder / f).write_text(text)
        mj_raw["mjcf"]["path"] = str(folder / "scene.xml")
    return validate(hand_raw), validate(mj_raw)


def states(name: str, rng: np.random.Generator, n: int = 300) -> np.ndarray:
    q = rng.uniform(-2 * np.pi, 2 * np.pi, (n, 3))
    if name == "hopping_robot":
        q[:, 0] = rng.uniform(0.0, 2.0, n)  # the leg extension l [m]
    return q


@pytest.mark.parametrize("name", list(PAPER))
def test_paper_robots_reduce_to_their_hand_derived_models(name, rng):
    """a, b, c, A, F - F0, dF, N, D of the MuJoCo-derived model equal eqs. (34)/(50) to 1e-8.

    The MJCF point masses carry the rotational inertia mujoco.point_inertia = 1e-9 kg m^2 the
    paper's have not: that, not the numerics, is the ~1e-9 relative difference left."""
    cfg_hand, cfg_mj = pair(name)
    hand, tab = make_system(cfg_hand), make_system(cfg_mj)
    assert tab.coordinates == hand.coordinates and tab.angles == hand.angles
    q = states(name, rng)
    s = float(hand.momentum_scale())
    a_h, b_h, c_h = hand.abc(q)
    a_t, b_t, c_t = tab.abc(q)
    scale = np.max(np.abs(a_h))
    assert np.max(np.abs(a_h - s * a_t)) <= 1e-8 * scale
    assert np.max(np.abs(b_h - SIGN_BC[name] * s * b_t)) <= 1e-8 * scale
    assert np.max(np.abs(c_h - SIGN_BC[name] * s * c_t)) <= 1e-8 * scale
    assert np.max(np.abs(hand.A(q) - s * tab.A(q))) <= 1e-8 * scale
    assert np.max(np.abs((hand.F(q) - hand.F0) - (tab.F(q) - tab.F0))) <= 1e-8
    assert np.max(np.abs(hand.dF(q) - tab.dF(q))) <= 1e-8
    assert np.array_equal(hand.N(q), tab.N(q)) and hand.N0 == tab.N0
    D_h = hand.D(q)
    assert np.max(np.abs(D_h - s**2 * tab.D(q))) <= 1e-8 * np.max(np.abs(D_h))
    # one state on the float fast path gives the batch's numbers
    for x in q[:5]:
        assert tab.F(x) == pytest.approx(float(tab.F(x[None])[0]), abs=1e-15)
        assert np.allclose(tab.dF(x), tab.dF(x[None])[0], rtol=0, atol=1e-15)


@pytest.mark.parametrize("name", list(PAPER))
def test_first_integral_is_the_adaptive_quadrature_of_c_hat_over_a_hat(name, rng):
    """G(phi2) - G(0) against scipy's adaptive quadrature, over several turns, to 1e-9; the
    gradient dF/dphi2 is the integrand itself."""
    _, cfg_mj = pair(name)
    tab = make_system(cfg_mj)
    for x in rng.uniform(-3 * np.pi, 3 * np.pi, 12):
        ref, err = quad(tab.slope, 0.0, float(x), epsabs=1e-13, epsrel=1e-13, limit=400)
        assert err < 1e-11
        assert abs((tab.G(float(x)) - tab.G(0.0)) - ref) <= 1e-9
    assert tab.G.error <= 1e-10  # the table's own check between its nodes


def test_momentum_map_is_what_the_mujoco_plant_measures(rng):
    """a theta_dot + b phi1_dot + c phi2_dot equals the plant's angmom sensor (subtree angular
    momentum about the centre of mass) for any velocities, and the Schur complement of the base
    rows of MuJoCo's mass matrix (how RobotHandles.set_state solves the base velocities)."""
    cfg = validate(yaml.safe_load(_capsule_config_text()))
    mmap = mjcf_momentum_map(cfg)
    model = build_model(cfg)
    h = RobotHandles.for_config(model, cfg)
    data = mujoco.MjData(model)
    sensor = model.sensor("angmom").adr[0] + 2
    for _ in range(10):
        data.qpos[:] = rng.uniform(-3, 3, model.nq)
        data.qvel[:] = rng.uniform(-2, 2, model.nv)
        mujoco.mj_forward(model, data)
        phi1, phi2 = data.qpos[h.qpos_index[:2]]
        a, b, c = mmap.abc(float(phi1), float(phi2))
        qd = data.qvel[h.dof_index]
        L = a * qd[2] + b * qd[0] + c * qd[1]
        assert L == pytest.approx(float(data.sensordata[sensor]), rel=1e-12, abs=1e-12)
        M = np.zeros((model.nv, model.nv))
        mujoco.mj_fullM(model, data, M)
        t, th = h.base_dofs[:2], h.base_dofs[2]
        act = h.dof_index[:2]
        Mtt_inv = np.linalg.inv(M[np.ix_(t, t)])
        a_s = M[th, th] - M[th, t] @ Mtt_inv @ M[t, th]
        bc_s = M[th, act] - M[th, t] @ Mtt_inv @ M[np.ix_(t, act)]
        assert np.allclose([a, b, c], [a_s, *bc_s], rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize("name", list(PAPER))
def test_short_reduced_run_matches_the_hand_derived_one(name):
    """theta to 1e-8; the joints to 1e-7 (the zero dynamics psi2 moves at up to 66 rad/s in the
    space robot's stage 1, which turns the 1e-9 model difference into ~1e-8 of psi2)."""
    cfg_hand, cfg_mj = pair(name, T=1.0)
    r_h, r_t = simulate_reduced(cfg_hand), simulate_reduced(cfg_mj)
    assert r_h.status == r_t.status and len(r_h.t) == len(r_t.t)
    files = r_t.info["mjcf_files"]  # which files ran, by content
    assert any(k.endswith(f"{name}.xml") for k in files) and all(
        len(v) == 64 for v in files.values()
    )
    assert np.max(np.abs(r_h.coord("theta") - r_t.coord("theta"))) <= 1e-8
    assert np.max(np.abs(r_h.q - r_t.q)) <= 1e-7


def test_without_point_inertia_the_reduction_is_exact_to_rounding(tmp_path, rng):
    """The space robot with point masses of 1e-14 kg m^2 (MuJoCo's smallest): what is left
    of the difference to eq. (50) is the numerics of the reduction (fit and table)."""
    robot = (robot_dir("space_robot") / "space_robot.xml").read_text()
    robot = robot.replace('diaginertia="1e-9 1e-9 1e-9"', 'diaginertia="1e-14 1e-14 1e-14"')
    raw = as_mjcf("space_robot")
    raw["mjcf"]["path"] = str(_write(tmp_path, robot))
    hand, tab = make_system(pair("space_robot")[0]), make_system(validate(raw))
    q = states("space_robot", rng)
    s = float(hand.momentum_scale())
    assert np.max(np.abs(hand.A(q) - s * tab.A(q))) <= 1e-13 * np.max(np.abs(hand.A(q)))
    assert np.max(np.abs((hand.F(q) - hand.F0) - (tab.F(q) - tab.F0))) <= 1e-11


#: just past each paper scenario's switch time Ts (0.5 s, 0.2 s)
SHORT_T = {"space_robot": 0.55, "hopping_robot": 0.25}


@pytest.mark.parametrize("name", list(PAPER))
def test_short_mujoco_run_matches_the_hand_derived_one(name):
    """The plant is the same file either way; only the controller's model differs. With point
    masses of 1e-14 kg m^2 the runs agree to 1e-9 in every coordinate."""
    cfg_hand, cfg_mj = pair(name, T=SHORT_T[name], point_inertia=1e-14)
    r_h, r_t = simulate_mujoco(cfg_hand), simulate_mujoco(cfg_mj)
    assert len(r_h.t) == len(r_t.t)
    assert np.max(np.abs(r_h.q - r_t.q)) <= 1e-9
    assert r_t.info["relative_momentum_drift"] == pytest.approx(
        r_h.info["relative_momentum_drift"], rel=1e-3, abs=1e-12
    )


@pytest.mark.slow
@pytest.mark.parametrize("name", list(PAPER))
def test_short_mujoco_run_on_the_shipped_files(name):
    """On the shipped files the MuJoCo-derived controller knows the point masses' 1e-9 kg m^2
    the hand-derived one does not: theta agrees to 1e-8, the fast zero dynamics to 1e-7."""
    cfg_hand, cfg_mj = pair(name, T=0.6)
    r_h, r_t = simulate_mujoco(cfg_hand), simulate_mujoco(cfg_mj)
    assert np.max(np.abs(r_h.coord("theta") - r_t.coord("theta"))) <= 1e-8
    assert np.max(np.abs(r_h.q - r_t.q)) <= 1e-7


@pytest.mark.slow
@pytest.mark.parametrize("name", list(PAPER))
def test_full_paper_runs_match_the_hand_derived_ones(name):
    """The paper scenarios of Figs. 3 and 6, reduced (1e-8) and MuJoCo (1e-9), whole run, on
    point masses of 1e-14 kg m^2 (see test_short_mujoco_run_matches_the_hand_derived_one)."""
    cfg_hand, cfg_mj = pair(name, point_inertia=1e-14)
    for sim, tol in ((simulate_reduced, 1e-8), (simulate_mujoco, 1e-9)):
        r_h, r_t = sim(cfg_hand), sim(cfg_mj)
        assert r_h.status == r_t.status
        assert np.max(np.abs(r_h.q - r_t.q)) <= tol


# ---- the example robot beyond the paper ---------------------------------------------------------
def _capsule_config_text() -> str:
    return (
        Path(__file__).resolve().parents[1] / "configs" / "capsule_space_robot.yaml"
    ).read_text()


def test_capsule_robot_has_distributed_mass_and_off_centre_joints():
    cfg = validate(yaml.safe_load(_capsule_config_text()))
    model = build_model(cfg)
    for arm in ("arm1", "arm2"):
        b = model.body(arm)
        assert b.inertia[2] > 1e-4  # a capsule's own inertia, not a point mass
        assert np.linalg.norm(b.ipos) > 0.1  # mass spread out along the arm
    base = model.body("body")
    for arm in ("arm1", "arm2"):
        hinge = model.body(arm).pos[:2]
        offset = hinge - base.ipos[:2]
        assert abs(offset[1]) > 0.02  # off the body's CG axis through the hinges
    system = make_system(cfg)
    assert system.name == "mjcf" and system.coordinates == ("shoulder1", "shoulder2", "theta")


@pytest.mark.slow
def test_capsule_robot_converges_in_mujoco():
    """A robot of one's own meets the paper robots' bar: |theta - theta_r| <= 1e-4 in MuJoCo,
    relative momentum drift <= 1e-5."""
    cfg = validate(yaml.safe_load(_capsule_config_text()))
    res = simulate_mujoco(cfg)
    assert res.status == "converged", res.message
    assert res.metrics()["theta_error"] <= 1e-4
    assert res.info["relative_momentum_drift"] <= 1e-5


# ---- unsuitable files ----------------------------------------------------------------------------
SPACE_XML = (robot_dir("space_robot") / "space_robot.xml").read_text()
SCENE_XML = (robot_dir("space_robot") / "scene.xml").read_text()


def _write(tmp_path: Path, robot: str, scene: str = SCENE_XML) -> Path:
    (tmp_path / "space_robot.xml").write_text(robot)
    (tmp_path / "scene.xml").write_text(scene)
    return tmp_path / "scene.xml"


def _cfg_file(tmp_path: Path, path: Path, **mjcf) -> Path:
    raw = as_mjcf("space_robot")
    raw["mjcf"]["path"] = str(path)
    raw["mjcf"].update(mjcf)
    out = tmp_path / "cfg.yaml"
    out.write_text(yaml.safe_dump(raw))
    return out


FREE_BASE = (
    SPACE_XML.replace(
        """<joint name="base_x" type="slide" axis="1 0 0"/>
      <joint name="base_y" type="slide" axis="0 1 0"/>
      <joint name="theta" type="hinge" axis="0 0 1"/>""",
        """<freejoint name="theta"/>""",
    )
    .replace("""<jointpos name="theta_pos" joint="theta"/>""", "")
    .replace("""<jointvel name="theta_vel" joint="theta"/>""", "")
)
EXTRA_JOINT = SPACE_XML.replace(
    """<site name="tip2" pos="0.35 0 0"/>""",
    """<site name="tip2" pos="0.35 0 0"/>
        <body name="hand2" pos="0.35 0 0"><joint name="wrist2" type="hinge" axis="0 0 1"/>
          <inertial pos="0.05 0 0" mass="0.1" diaginertia="1e-6 1e-6 1e-6"/></body>""",
)
MOTOR = SPACE_XML.replace(
    """<velocity name="psi2_dot" class="servo" joint="psi2"/>""",
    """<motor name="psi2_motor" joint="psi2"/>""",
)
COLLIDES = SPACE_XML.replace(
    """<geom name="tip1_sphere" type="sphere" pos="0.3 0 0" size="0.039" material="mass_mat"/>""",
    """<geom name="tip1_sphere" type="sphere" pos="0.3 0 0" size="0.039" material="mass_mat"
         contype="1" conaffinity="1"/>""",
)
FLOOR = SCENE_XML.replace('contype="0" conaffinity="0"', 'contype="1" conaffinity="1"')
DAMPED_BASE = SPACE_XML.replace(
    """<joint name="theta" type="hinge" axis="0 0 1"/>""",
    """<joint name="theta" type="hinge" axis="0 0 1" damping="0.1"/>""",
)
TILTED = SPACE_XML.replace(
    """<joint type="hinge" axis="0 0 -1"/>""", """<joint type="hinge" axis="0 1 -1"/>"""
)

UNSUITABLE = {
    # case: (robot xml, scene xml or None (robot file alone), mjcf overrides, fragments)
    "gravity on": (SPACE_XML, None, {}, ["option/@gravity = 0 0 -9.81", "gravity is on"]),
    "no planar base (a free joint)": (
        FREE_BASE,
        SCENE_XML,
        {},
        ["mjcf.base = ['base_x'", "base is a free joint", "spatial", 'axis="0 0 1"'],
    ),
    "misnamed joint": (
        SPACE_XML,
        SCENE_XML,
        {"actuated": ["psi1", "psi_2"]},
        ["'psi_2'", "did you mean 'psi2'"],
    ),
    "free joint named as the base hinge": (
        FREE_BASE,
        SCENE_XML,
        {"base": ["psi1", "psi2", "theta"], "actuated": ["psi1", "psi2"]},
        ["'psi1' is a hinge joint", "x slide must be a slide"],
    ),
    "more free joints than the two actuated": (
        EXTRA_JOINT,
        SCENE_XML,
        {},
        ["hinge joint 'wrist2'", "neither a base joint", "add it to mjcf.actuated"],
    ),
    "actuator that is not a velocity servo": (
        MOTOR,
        SCENE_XML,
        {},
        ["actuator 'psi2_motor'", "joint 'psi2'", "not a velocity servo"],
    ),
    "contact with the world": (
        COLLIDES,
        FLOOR,
        {},
        ["geom 'tip1_sphere'", "geom 'backdrop'", 'contype="0"'],
    ),
    "damped base": (DAMPED_BASE, SCENE_XML, {}, ["base joint 'theta'", "damping=0.1"]),
    "not planar": (TILTED, SCENE_XML, {}, ["hinge joint 'psi1'", "x-y plane"]),
}


@pytest.mark.parametrize("case", list(UNSUITABLE))
def test_unsuitable_mjcf_is_refused_in_one_paragraph(case, tmp_path, capsys):
    robot, scene, mjcf, fragments = UNSUITABLE[case]
    path = _write(tmp_path, robot, scene or SCENE_XML)
    if scene is None:
        path = tmp_path / "space_robot.xml"
    code = main(["check", str(_cfg_file(tmp_path, path, **mjcf))])
    err = capsys.readouterr().err
    assert code == EXIT_USAGE, err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    for f in fragments:
        assert f in err, (f, err)


def test_a_joint_without_an_actuator_gets_a_velocity_servo(tmp_path):
    robot = SPACE_XML.replace("""<velocity name="psi2_dot" class="servo" joint="psi2"/>""", "")
    cfg_raw = as_mjcf("space_robot", **{"simulation.T": 0.05, "schedule.Ts": 0.02})
    cfg_raw["mjcf"]["path"] = str(_write(tmp_path, robot))
    cfg = validate(cfg_raw)
    model = build_model(cfg)
    act = model.actuator("psi2_dot")
    assert act.trnid[0] == model.joint("psi2").id
    assert act.gainprm[0] == cfg.mujoco["kv"] and act.biasprm[2] == -cfg.mujoco["kv"]
    res = simulate_mujoco(cfg)
    assert res.status != "failed" and res.info["relative_momentum_drift"] < 1e-6


def test_mjcf_config_rules(tmp_path):
    raw = as_mjcf("space_robot")
    bad = copy.deepcopy(raw)
    bad["params"] = {"M": 5.0}
    with pytest.raises(Exception, match="takes its masses, inertias and geometry from its MJCF"):
        validate(bad)
    bad = copy.deepcopy(raw)
    bad["mjcf"]["path"] = str(tmp_path / "missing.xml")
    with pytest.raises(Exception, match="no such file"):
        validate(bad)
    cfg = validate(raw)
    assert validate(cfg.to_dict()) == cfg  # a resolved config validates to itself
    assert cfg.coordinates == ("psi1", "psi2", "theta")
    assert math.isfinite(make_system(cfg).F0)


def test_batches_run_on_an_mjcf_robot():
    """The batch plants (vectorised RK4, mujoco.batch) take a system: mjcf config unchanged;
    parameter sweeps are refused (the physics is the file's)."""
    from vcc_mj.errors import ConfigError
    from vcc_mj.simulation import simulate_batch_mujoco, simulate_batch_reduced

    cfg = validate(yaml.safe_load(_capsule_config_text())).with_overrides(
        ["simulation.T=0.1", "schedule.Ts=0.05", "schedule.kind=fixed"]
    )
    q0 = np.array([cfg.q0(), [0.55 * np.pi, 0.1, 0.0]])
    red = simulate_batch_reduced(cfg, q0=q0)
    mj = simulate_batch_mujoco(cfg, q0=q0, nthread=1)
    assert np.max(np.abs(red.q_final - mj.q_final)) < 1e-3  # servo lag, not the model
    assert np.all(mj.extra["relative_momentum_drift"] < 1e-5)  # the switch at Ts costs ~3e-6
    with pytest.raises(ConfigError, match="no parameters to vary"):
        simulate_batch_reduced(cfg, params={"M": [1.0, 2.0]})


def test_a_slide_as_the_zero_dynamics_is_tabulated_over_its_range(tmp_path):
    """The hopping robot with H on the waist and the leg l as N: F is tabulated over l's range
    (the MJCF's), refused without one, and NaN outside it."""
    from vcc_mj.errors import ConfigError

    folder = robot_dir("hopping_robot")
    robot = (folder / "hopping_robot.xml").read_text()
    (tmp_path / "scene.xml").write_text((folder / "scene.xml").read_text())
    raw = as_mjcf("hopping_robot")
    raw["mjcf"].update(path=str(tmp_path / "scene.xml"), actuated=["psi", "l"])
    raw["initial"], raw["target"] = (
        {"psi": 2.0, "l": 0.5, "theta": 0.5},
        {"psi": 0.0, "l": 0.2, "theta": 1.5},
    )
    (tmp_path / "hopping_robot.xml").write_text(robot)
    with pytest.raises(ConfigError, match="give the joint a range"):
        validate(raw)
    limited = robot.replace(
        '<joint name="l" type="slide" axis="1 0 0"/>',
        '<joint name="l" type="slide" axis="1 0 0" limited="true" range="0 1.5"/>',
    )
    assert limited != robot
    (tmp_path / "hopping_robot.xml").write_text(limited)
    system = make_system(validate(raw))
    assert system.G.kappa == 0.0 and not system.G.periodic
    for x in (0.1, 0.7, 1.4):
        ref, _ = quad(system.slope, 0.0, x, epsabs=1e-13, epsrel=1e-13)
        assert abs(system.G(x) - ref) <= 1e-9
    assert math.isnan(system.G(1.6)) and np.isnan(system.F(np.array([[0.0, -0.1, 0.0]]))[0])


def test_abc_gradient_is_the_derivative_of_abc(rng):
    _, cfg_mj = pair("hopping_robot")  # a slide and a hinge
    tab = make_system(cfg_mj)
    q = states("hopping_robot", rng, 20)
    grad = tab.abc_gradient(q)  # (..., 3, 2)
    h = 1e-6
    for j in range(2):
        dq = np.zeros(3)
        dq[j] = h
        fd = (np.stack(tab.abc(q + dq), -1) - np.stack(tab.abc(q - dq), -1)) / (2 * h)
        assert np.max(np.abs(grad[..., j] - fd)) <= 1e-7 * np.max(np.abs(fd)) + 1e-9


@pytest.mark.slow
def test_robust_schedule_runs_on_an_mjcf_robot():
    """The holonomy loops of the robust schedule, planned on the tabulated model."""
    cfg = validate(yaml.safe_load(_capsule_config_text())).with_overrides(
        [
            "schedule.F_growth_max=2.0",
            "schedule.N_excursion_max=2*pi",
            "schedule.loop_size=0.6",
            "schedule.loop_max_travel=30",
            "schedule.max_cycles=10",
        ]
    )
    res = simulate_reduced(cfg)
    assert res.status == "converged" and res.metrics()["theta_error"] <= 1e-5


@pytest.mark.slow
def test_any_robot_script_writes_its_section(tmp_path):
    """vcc-mj study any_robot_map --quick fills the numbers section of a copy of the doc."""
    import subprocess
    import sys

    root = Path(__file__).resolve().parents[1]
    doc = tmp_path / "any_robot.md"
    doc.write_text((root / "docs" / "any_robot.md").read_text())
    out = subprocess.run(
        [sys.executable, "-m", "vcc_mj", "study", "any_robot_map", "--quick", "--out", str(doc)],
        capture_output=True,
        text=True,
        check=True,
    )
    text = doc.read_text()
    assert "wrote" in out.stdout and "largest residual" in text and "| reduced | converged" in text
