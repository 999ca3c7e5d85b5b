"""The servos' integral part (``mujoco.ki``): a PI velocity servo, kv (u - q_dot) + ki (integral
of u - q), built as a second actuator whose activation integrates the same set point."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from vcc_mj.config import load_config
from vcc_mj.multibody.model import RobotHandles, build_model
from vcc_mj.simulation import simulate_batch_mujoco, simulate_mujoco

#: viscous joint damping [N m s/rad]: a load the velocity servo alone follows with a steady error
DAMPING = 250.0


def joint_speed_under_load(ki: float, u: float = 1.0, T: float = 0.4) -> tuple[float, float]:
    """psi1 driven at the constant set point u [rad/s] against DAMPING (psi2 held at 0): its
    mean speed over the last 0.1 s and how far it lags the integral of u at T [rad]."""
    cfg = load_config(
        "space_robot_converged", [f"mujoco.ki={ki}", f"plant.joint_damping={DAMPING}"]
    )
    model = build_model(cfg)
    h = RobotHandles.from_model(model, cfg.system)
    data = mujoco.MjData(model)
    q0 = np.asarray(cfg.q0(), float)
    h.set_state(model, data, q0, np.zeros(2))
    h.write_u(data, [u, 0.0])
    n = round(T / model.opt.timestep)
    n_last = round(0.1 / model.opt.timestep)
    mujoco.mj_step(model, data, nstep=n - n_last)
    p0 = float(h.read_q(data)[0])
    mujoco.mj_step(model, data, nstep=n_last)
    p1 = float(h.read_q(data)[0])
    return (p1 - p0) / 0.1, (q0[0] + u * T) - p1


def test_a_velocity_servo_under_load_runs_slow_by_damping_over_kv_plus_damping():
    """The velocity servo alone: steady speed kv u / (kv + c) against viscous damping c, to 1 %
    (the arm's inertia coupling to the floating base is transient)."""
    kv = load_config("space_robot_converged").mujoco["kv"]
    speed, _ = joint_speed_under_load(0.0)
    assert speed == pytest.approx(kv / (kv + DAMPING), rel=1e-2)
    assert speed < 0.95


def test_the_integral_part_removes_the_steady_speed_error():
    """With ki = 2e6 N m/rad the same joint runs at the set point (within 1e-3 relative) and its
    position follows the integral of u to within 1e-3 rad."""
    speed, lag = joint_speed_under_load(2e6)
    assert speed == pytest.approx(1.0, rel=1e-3)
    assert abs(lag) < 1e-3


def test_single_and_batch_agree_with_the_integral_part():
    """The integral parts start at the joints' positions in both backends: identical states."""
    cfg = load_config("space_robot_converged", ["mujoco.ki=3e5", "simulation.T=0.6"])
    single = simulate_mujoco(cfg)
    batch = simulate_batch_mujoco(cfg, q0=np.array([cfg.q0(), cfg.q0()]), nthread=1)
    np.testing.assert_allclose(batch.q_final, np.tile(single.q[-1], (2, 1)), rtol=0, atol=1e-12)


def test_no_integral_actuator_without_ki():
    model = build_model(load_config("space_robot_converged", ["mujoco.ki=0"]))
    assert model.nu == 2 and model.na == 0
    model = build_model(load_config("space_robot_converged", ["mujoco.ki=1e5"]))
    assert model.nu == 4 and model.na == 2
