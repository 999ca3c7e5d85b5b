"""The servos' computed-torque feed-forward (``mujoco.feedforward``): the effective dynamics of the
actuated joints under a free base (the Schur complement of MuJoCo's inertia), and that the force
M_eff u_dot + c_eff beside the velocity servo makes a joint track a ramp of set points."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from vcc_mj import config as config_module
from vcc_mj.config import load_config
from vcc_mj.errors import ConfigError
from vcc_mj.multibody.model import RobotHandles, build_model
from vcc_mj.sim.plants import mujoco as mujoco_plant_module
from vcc_mj.sim.plants.feedforward import EffectiveDynamics
from vcc_mj.simulation import mujoco_plant, mujoco_timing

CONFIGS = ("space_robot", "hopping_robot_converged")


def random_state(cfg_name: str, seed: int) -> tuple[mujoco.MjModel, mujoco.MjData, np.ndarray]:
    """A model of the config at a random posture and random velocities (forward done), and the
    dofs of its actuated joints."""
    cfg = load_config(cfg_name)
    model = build_model(cfg)
    h = RobotHandles.for_config(model, cfg)
    data = mujoco.MjData(model)
    rng = np.random.default_rng(seed)
    q = np.asarray(cfg.q0(), float) + rng.normal(0.0, 0.3, 3)
    h.set_state(model, data, q, rng.normal(0.0, 2.0, 2))
    data.qvel[:] += rng.normal(0.0, 1.0, model.nv)  # any velocities: c has every term
    mujoco.mj_forward(model, data)
    return model, data, np.asarray(h.dof_index[:2], np.intp)


@pytest.mark.parametrize("name", CONFIGS)
def test_dense_inertia_is_mujocos_full_matrix(name):
    model, data, dofs = random_state(name, 1)
    full = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, full)
    dense = EffectiveDynamics(model, dofs).dense(np.asarray(data.M)[None])[0]
    np.testing.assert_allclose(dense, full, rtol=0, atol=1e-14)
    assert np.all(np.linalg.eigvalsh(full) > 0)


@pytest.mark.parametrize("name", CONFIGS)
def test_effective_dynamics_predict_mujocos_joint_accelerations(name):
    """Any force tau on the actuated joints, nothing on the base: MuJoCo's qacc of the joints
    satisfies M_eff qdd_a + c_eff = tau (to 1e-9 of tau), and M_eff is symmetric positive
    definite and smaller than the joints' own block M_aa (the base gives way)."""
    model, data, dofs = random_state(name, 2)
    dyn = EffectiveDynamics(model, dofs)
    M_eff, c_eff = dyn(np.asarray(data.M)[None], np.asarray(data.qfrc_bias)[None])
    tau = np.array([3.0, -1.5])
    data.ctrl[:] = 0.0
    data.ctrl[: len(dofs)] = data.qvel[dofs]  # the velocity servos exert no force
    data.qfrc_applied[dofs] = tau
    mujoco.mj_forward(model, data)
    np.testing.assert_allclose(data.actuator_force[:2], 0.0, atol=1e-12)
    lhs = M_eff[0] @ data.qacc[dofs] + c_eff[0]
    np.testing.assert_allclose(lhs, tau, rtol=0, atol=1e-9 * np.abs(tau).max())
    np.testing.assert_allclose(M_eff[0], M_eff[0].T, atol=1e-12)
    full = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, full)
    M_aa = full[np.ix_(dofs, dofs)]
    assert np.all(np.linalg.eigvalsh(M_eff[0]) > 0)
    assert np.all(np.linalg.eigvalsh(M_aa - M_eff[0]) > -1e-12)


def path_error(feedforward: str, rate: float = 2000.0, top: float = 200.0) -> np.ndarray:
    """Largest error [rad] of psi1 and psi2 against the integral of their set points over 0.2 s:
    psi1 commanded u = min(rate t, top) [rad/s] from rest, psi2 u = 0 (the reaction of psi1's
    acceleration and the centrifugal forces load its servo), the paper's space robot (kv 500,
    no integral part, 1 kHz control) on the plant's own set_points / advance."""
    over = [f"mujoco.feedforward={feedforward}", "mujoco.ki=0", "mujoco.u_max=1000"]
    cfg = load_config("space_robot", over)
    timing = mujoco_timing(cfg)
    plant = mujoco_plant(cfg, timing, B=0)
    q0 = np.asarray(cfg.q0(), float)
    plant.reset_to(q0[None], np.zeros((1, 2)))
    ids, dt, path = np.array([0]), timing.dt_ctrl, 0.0
    err = np.zeros(2)
    for k in range(round(0.2 / dt)):
        u = min(rate * k * dt, top)
        plant.set_points(np.array([[u, 0.0]]))
        plant.advance(ids)
        path += u * dt
        q = plant.state()[1][0]
        err = np.maximum(err, np.abs([q[0] - q0[0] - path, q[1] - q0[1]]))
    return err


def test_feedforward_makes_the_servo_track_a_ramp_under_load():
    """The plain servo runs behind the ramp (its speed error (M_eff u_dot + c_eff) / kv,
    integrated: 0.08 rad) and lets the loaded psi2 drift (0.04 rad); the feed-forward keeps
    both joints within a tenth of that."""
    plain = path_error("none")
    ff = path_error("backward")
    assert np.all(plain > 0.02)  # the lag the feed-forward removes is there to remove
    assert np.all(ff < plain / 10)


def test_feedforward_key_is_checked_and_the_plant_knows_the_same_choices():
    assert config_module.FEEDFORWARD is mujoco_plant_module.FEEDFORWARD
    # the paper's configs use it; the robust ones keep the plain servo they were accepted with
    assert load_config("space_robot").mujoco["feedforward"] == "backward"
    assert load_config("space_robot_robust").mujoco["feedforward"] == "none"
    with pytest.raises(ConfigError, match=r"mujoco\.feedforward"):
        load_config("space_robot", ["mujoco.feedforward=forward"])


@pytest.mark.parametrize("name", CONFIGS)
def test_one_state_on_floats_is_the_batch_formula(name):
    """torque_one (a single run, plain floats, Gaussian elimination) gives the vectorised
    torque (np.linalg.solve) to 1e-12 relative, at random postures and velocities."""
    for seed in range(5):
        model, data, dofs = random_state(name, 10 + seed)
        dyn = EffectiveDynamics(model, dofs)
        u_dot = np.random.default_rng(seed).normal(0.0, 50.0, 2)
        M, bias = np.asarray(data.M), np.asarray(data.qfrc_bias)
        want = dyn.torque(M[None], bias[None], u_dot[None])[0]
        got = dyn.torque_one(M.tolist(), bias.tolist(), u_dot.tolist())
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12 * np.max(np.abs(want)))


def test_single_and_batch_feedforward_agree():
    """One implementation for MjData and mujoco.batch: the same final state to 1e-12."""
    from vcc_mj.simulation import simulate_batch_mujoco, simulate_mujoco

    cfg = load_config("space_robot_converged", ["mujoco.feedforward=backward", "simulation.T=0.3"])
    single = simulate_mujoco(cfg)
    batch = simulate_batch_mujoco(cfg, q0=np.array([cfg.q0(), cfg.q0()]), nthread=1)
    np.testing.assert_allclose(batch.q_final, np.tile(single.q[-1], (2, 1)), rtol=0, atol=1e-12)


def test_physics_table_keeps_the_servo_fidelity_section():
    """`vcc-mj study physics_table` rewrites docs/physics.md but keeps the sections the
    physics_defaults and servo_fidelity studies write there."""
    from vcc_mj.studies.physics_table import keep_sections

    old = (
        "# old\n<!-- begin physics-defaults -->\nA\n<!-- end physics-defaults -->\n"
        "<!-- begin servo-fidelity -->\nB\n<!-- end servo-fidelity -->\n"
    )
    new = keep_sections("# new\n", old)
    assert new.startswith("# new\n") and "# old" not in new
    assert "<!-- begin servo-fidelity -->\nB\n<!-- end servo-fidelity -->" in new
    assert "<!-- begin physics-defaults -->\nA\n<!-- end physics-defaults -->" in new


def test_no_slope_is_taken_across_a_switch_of_segment():
    """At the stage switch of the converged space config the set point jumps; the servo alone
    closes a step within M_eff / kv, so a slope (u_k - u_k-1) / dt taken across the jump would
    push the joint past its new set point (measured 6.44 rad/s against the schedule's 5 rad/s
    bound). The feed-forward skips it: the peak joint speed, at every control instant, stays
    within 1 % of the bound (measured 5.013)."""
    from vcc_mj.simulation import simulate_batch_mujoco

    over = ["mujoco.ki=0", "simulation.T=5"]  # the switch is at 4.6 s
    cfg = load_config("space_robot_converged", over)
    res = simulate_batch_mujoco(cfg, q0=np.array([cfg.q0()]))
    assert res.switch_time[0] == pytest.approx(4.6, abs=0.05)
    bound = cfg.schedule["u_limit"]
    assert res.extra["peak_joint_speed"][0] <= 1.01 * bound
