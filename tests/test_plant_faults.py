"""A plant that is not the controller's model: parameter mismatch, joint damping, sensor noise,
initial angular momentum -- options of the plants, the same closed loop."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from vcc_mj.config import load_config
from vcc_mj.errors import ConfigError
from vcc_mj.multibody.model import build_model
from vcc_mj.scenario import make_system, plant_system
from vcc_mj.simulation import (
    simulate_batch_mujoco,
    simulate_batch_reduced,
    simulate_mujoco,
    simulate_reduced,
)


# ---- mismatch -------------------------------------------------------------------------------
def test_plant_params_reach_the_plants_and_not_the_controller():
    cfg = load_config("space_robot", ["plant.params.m1=3.3", "plant.params.l2=0.32"])
    assert cfg.params["m1"] == 3.0 and cfg.plant_params["m1"] == 3.3
    nominal, plant = make_system(cfg), plant_system(cfg)
    assert nominal.params["l2"] == 0.35 and plant.params["l2"] == 0.32
    model = build_model(cfg)
    assert model.body("arm1").mass[0] == pytest.approx(3.3, rel=1e-12)
    assert model.body_ipos[model.body("arm2").id][0] == pytest.approx(0.32, rel=1e-12)


def test_a_mismatched_mass_moves_both_plants_alike():
    """m1 10 % heavier than the controller believes: theta ends 5.58e-3 (reduced) and 5.71e-3
    (MuJoCo) off instead of 3.79e-3 / 3.66e-3; the two plants agree to 5e-4 (measured 1.3e-4,
    as without mismatch; 4.6e-4 on the plain velocity servo; nothing saturates)."""
    over = ["plant.params.m1=3.3"]
    red, mj = (
        simulate_reduced(load_config("space_robot", over)),
        simulate_mujoco(load_config("space_robot", over)),
    )
    nominal = simulate_reduced(load_config("space_robot")).final_error()["theta"]
    e_red, e_mj = red.final_error()["theta"], mj.final_error()["theta"]
    assert abs(e_red - nominal) > 1e-3  # the mismatch matters ...
    assert abs(e_red - e_mj) < 5e-4  # ... the same way in both plants
    assert mj.info["saturation_count"] == 0


def test_per_run_plant_params_in_a_batch_equal_single_runs():
    cfg = load_config("space_robot", ["simulation.T=1", "schedule.Ts=0.4"])
    m1 = np.array([2.7, 3.0, 3.3])
    red = simulate_batch_reduced(cfg, plant_params={"m1": m1})
    mj = simulate_batch_mujoco(cfg, plant_params={"m1": m1}, nthread=2)
    for i in (0, 2):
        one = cfg.with_overrides([f"plant.params.m1={m1[i]}"])
        np.testing.assert_allclose(red.q_final[i], simulate_reduced(one).q[-1], atol=1e-7)
        np.testing.assert_array_equal(mj.q_final[i], simulate_mujoco(one).q[-1])
    # the controller is the same in every run: the nominal run is the plain one
    np.testing.assert_array_equal(mj.q_final[1], simulate_mujoco(cfg).q[-1])


# ---- joint damping, armature, friction ----------------------------------------------------
def test_joint_damping_armature_and_friction_are_the_actuated_joints():
    over = ["plant.joint_damping=0.5", "plant.armature=0.01", "plant.friction=0.02"]
    model = build_model(load_config("space_robot", over))
    act = [model.joint(n).dofadr[0] for n in ("psi1", "psi2")]
    base = [model.joint(n).dofadr[0] for n in ("base_x", "base_y", "theta")]
    assert model.dof_damping[act].tolist() == [0.5, 0.5]
    assert model.dof_armature[act].tolist() == [0.01, 0.01]
    assert model.dof_frictionloss[act].tolist() == [0.02, 0.02]
    assert not model.dof_damping[base].any() and not model.dof_armature[base].any()


def test_joint_damping_loads_the_servos_but_keeps_the_momentum():
    """Internal damping is an internal torque: the angular momentum stays conserved."""
    cfg = load_config("space_robot", ["plant.joint_damping=2.0", "simulation.T=0.6"])
    res = simulate_mujoco(cfg)
    ref = simulate_mujoco(load_config("space_robot", ["simulation.T=0.6"]))
    assert not np.allclose(res.q[-1], ref.q[-1], atol=1e-6)
    assert res.info["relative_momentum_drift"] < 1e-6


# ---- sensor noise --------------------------------------------------------------------------
def test_sensor_noise_is_seeded_and_only_what_the_controller_reads():
    base = ["simulation.T=0.5", "schedule.Ts=0.3", "sensors.noise_std=1e-3"]
    a = simulate_mujoco(load_config("space_robot", [*base, "sensors.seed=1"]))
    b = simulate_mujoco(load_config("space_robot", [*base, "sensors.seed=1"]))
    c = simulate_mujoco(load_config("space_robot", [*base, "sensors.seed=2"]))
    clean = simulate_mujoco(load_config("space_robot", base[:2]))
    np.testing.assert_array_equal(a.q, b.q)  # same seed, same trajectory
    assert not np.array_equal(a.q, c.q)
    # the recorded trajectory is the true state: it starts exactly at q0, not at a noisy reading
    np.testing.assert_array_equal(a.q[0], clean.q[0])
    # 1e-3 rad of noise moves the end by much less than a radian but more than rounding
    assert 1e-9 < np.max(np.abs(a.q[-1] - clean.q[-1])) < 0.1


def test_sensor_noise_on_the_reduced_model_is_refused():
    cfg = load_config("space_robot", ["sensors.noise_std=1e-4"])
    with pytest.raises(ConfigError, match=r"sensors\.noise_std"):
        simulate_reduced(cfg)


# ---- initial angular momentum ----------------------------------------------------------
def test_the_robot_starts_with_the_angular_momentum_asked_for_and_keeps_it():
    cfg = load_config("space_robot", ["initial.angular_momentum=1e-3", "simulation.T=1"])
    res = simulate_mujoco(cfg)
    assert res.extra["L_z"][0] == pytest.approx(1e-3, rel=1e-9)
    np.testing.assert_allclose(res.extra["L_z"], 1e-3, rtol=1e-4)
    # no linear momentum: the centre of mass stays put to RK4's error (1e-7 m without momentum)
    assert res.info["com_drift"] < 1e-6


def test_both_plants_turn_the_body_alike_under_angular_momentum():
    """1e-3 kg m^2/s shifts the paper run's final theta by 2.37e-3 rad in both plants."""
    over = ["initial.angular_momentum=1e-3"]
    shift = {}
    for model, sim in (("reduced", simulate_reduced), ("mujoco", simulate_mujoco)):
        with_L = sim(load_config("space_robot", over)).final_error()["theta"]
        without = sim(load_config("space_robot")).final_error()["theta"]
        shift[model] = with_L - without
    assert abs(shift["reduced"]) > 2e-3
    assert shift["reduced"] == pytest.approx(shift["mujoco"], rel=0.02)


def test_a_run_with_momentum_that_misses_says_why():
    res = simulate_reduced(load_config("space_robot", ["initial.angular_momentum=1e-2"]))
    assert res.status == "not_converged" and res.reason == "angular_momentum"
    assert "angular momentum 0.01 kg m^2/s" in res.message


def test_the_reduced_momentum_drift_is_A_qdot_equals_s_L():
    cfg = load_config("space_robot")
    s = make_system(cfg)
    q = np.array(cfg.q0())
    d = s.momentum_drift(q, 2e-3)
    assert d[0] == d[1] == 0.0
    assert float(s.A(q) @ d) == pytest.approx(float(s.momentum_scale()) * 2e-3, rel=1e-12)


def test_mujoco_reads_the_same_momentum_as_its_own_subtree_velocity():
    """The plant's read-out (the angmom sensor after the forward stages) is MuJoCo's
    mj_subtreeVel angular momentum about the centre of mass."""
    cfg = load_config("space_robot", ["initial.angular_momentum=5e-3"])
    model = build_model(cfg)
    data = mujoco.MjData(model)
    from vcc_mj.multibody.model import RobotHandles

    h = RobotHandles.from_model(model, "space_robot")
    h.set_state(model, data, cfg.q0(), [1.0, -2.0], 5e-3)
    sensor = float(data.sensordata[model.sensor("angmom").adr[0] + 2])
    assert sensor == pytest.approx(h.angular_momentum(model, data), rel=1e-12)
    assert sensor == pytest.approx(5e-3, rel=1e-9)
