"""Joint torques and mechanical work of MuJoCo runs (vcc_mj.sim.plants.work): the quadrature,
the work-energy balance on closed-loop runs, units in metrics.json and trajectory.csv, and the
reduced model saying it has none."""

from __future__ import annotations

import json

import mujoco
import numpy as np
import pytest

from vcc_mj.cli import main
from vcc_mj.config import load_config
from vcc_mj.multibody.sensors import add_work_sensors
from vcc_mj.result import read_trajectory_csv
from vcc_mj.sim.plants.work import WorkMeter, joint_feedback
from vcc_mj.simulation import simulate_mujoco, simulate_reduced

HINGE = """<mujoco><option timestep="5e-5" integrator="RK4" gravity="0 0 0"/>
<worldbody><body name="link"><joint name="j" type="hinge" axis="0 0 1"/>
<inertial pos="0 0 0" mass="1" diaginertia="{I} {I} {I}"/></body></worldbody>
<actuator><velocity name="servo" joint="j" kv="{kv}"/></actuator></mujoco>"""


def _hinge(ki: float = 0.0) -> tuple[mujoco.MjModel, mujoco.MjData]:
    """One hinge (inertia I = 0.143 kg m^2) on a fixed base with a velocity servo kv = 2000:
    h kv / I = 0.7, the space robot's servo (the configs' comment)."""
    spec = mujoco.MjSpec.from_string(HINGE.format(I=0.143, kv=2000.0))
    if ki > 0:  # the integral part as the configs add it: force ki (act - q), act_dot = u
        from vcc_mj.multibody.servo import set_servo
        from vcc_mj.sections import MujocoSettings

        mj = MujocoSettings.of(
            {
                **{"timestep": 5e-5, "integrator": "RK4", "control_rate": 1000.0},
                **{"kv": 2000.0, "ki": ki, "feedforward": "none", "u_max": 50.0},
                **{"setpoint_filter": 0.0, "point_inertia": 1e-9},
            }
        )
        set_servo(spec, spec.actuator("servo"), mj)
    add_work_sensors(spec, ["j"])
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    return model, data


def _hinge_step_work(as_sampled: bool = False) -> tuple[float, float]:
    """The hinge at rest, its set point stepped to a = 3 rad/s: the work of one control
    period of 20 physics steps and the kinetic energy then."""
    model, data = _hinge()
    meter = WorkMeter(model, data, ("j",), np.array([0]), model.body("link").id)
    if as_sampled:  # the torque integrated as sampled (the trapezoid), for comparison
        meter._b1[:] = 0.0
        meter._b2[:] = 0.0
    data.ctrl[0] = 3.0
    meter.step(20)
    return float(meter.work[0]), meter.kinetic_energy()


def test_servo_feedback_coefficients_are_read_from_the_model():
    model, _ = _hinge()
    b1, b2 = joint_feedback(model, np.array([0]))
    assert b1.tolist() == [0.0] and b2.tolist() == [-2000.0]
    model, _ = _hinge(ki=3e5)  # a PI servo: the integral part's position feedback -ki
    b1, b2 = joint_feedback(model, np.array([0]))
    assert b1.tolist() == [-3e5] and b2.tolist() == [-2000.0]


def test_work_of_a_servo_step_is_the_kinetic_energy_it_gives():
    """Work-energy theorem on one joint: the servo's power tau q_dot = kv a^2 (e^-s - e^-2s),
    s = t kv / I, is over within 1.4 physics steps. The velocity feedback's impulse
    -kv (q1 - q0) and RK4's dq_dot come from the same stage speeds, so the work is the kinetic
    energy to rounding (1e-12 relative, 20 steps). The torque's impulse integrated as sampled
    (the trapezoid) is off by > 2 % (measured 4.4 %)."""
    W, T = _hinge_step_work()
    # the joint at a (the transient's e^-14 = 8e-7 left), at rest before
    assert T == pytest.approx(0.5 * 0.143 * 9.0, rel=1e-5)
    assert W == pytest.approx(T, rel=1e-12)
    W_sampled, _ = _hinge_step_work(as_sampled=True)
    assert abs(W_sampled - T) > 2e-2 * T


def _mujoco(overrides):
    return simulate_mujoco(load_config("space_robot_robust", ["simulation.T=2", *overrides]))


def test_closed_loop_work_balances_the_kinetic_energy_and_is_in_the_trajectory(tmp_path):
    """space_robot_robust for 2 s (the first VCC stage, set points stepped at 1 kHz and at the
    switch): no damping, no gravity, so W_motors = Delta T. The servo's velocity feedback is
    integrated exactly, the rest (set point, feed-forward) by the trapezoid and the coupling of
    the joints within a step to second order: measured 1.0e-6 of the positive work over these
    2 s (7.6e-7 over 8 s), bound 1e-5. Through the 2 ms set-point filter the filter's part is
    sampled (trapezoid on kv a, a the filter's state): measured 1.0e-5 (2.8e-4 over 8 s),
    bound 2e-3."""
    res = _mujoco([])
    mech = res.info["mechanics"]
    assert mech["damping_work"] == 0.0 and mech["gravity_work"] == 0.0
    assert mech["relative_energy_balance_residual"] <= 1e-5
    assert (
        abs(mech["mechanical_work"] - mech["kinetic_energy_change"])
        <= 1e-5 * (mech["positive_work"])
    )
    assert mech["mechanical_work"] == pytest.approx(sum(mech["joint_work"].values()), rel=1e-12)
    assert mech["units"] == {"work": "J", "joint_torque": {"psi1": "N m", "psi2": "N m"}}
    # the servo steps at the switch: a torque of kv du (2000 N m s/rad x up to 10 rad/s)
    assert 0 < max(mech["peak_joint_torque"].values()) <= 2000.0 * 2 * 10.0 * 1.01
    # the trajectory's running work ends at the metrics' (the last sample is the end)
    np.testing.assert_allclose(
        [res.extra["work_psi1"][-1], res.extra["work_psi2"][-1]],
        [mech["joint_work"]["psi1"], mech["joint_work"]["psi2"]],
        rtol=1e-12,
    )
    path = res.write_csv(tmp_path / "trajectory.csv")
    header = path.read_text().splitlines()[0]
    assert "tau_psi1 [N m]" in header and "work_psi2 [J]" in header
    cols = read_trajectory_csv(path)
    assert cols["work_psi1"][-1] == mech["joint_work"]["psi1"]  # written exactly
    filtered = _mujoco(["mujoco.setpoint_filter=0.002"]).info["mechanics"]
    assert filtered["relative_energy_balance_residual"] <= 2e-3


def test_damping_work_closes_the_balance():
    """With viscous damping on the actuated joints (plant.joint_damping = 0.5 N m s/rad) the
    motors' work is the kinetic energy plus what the dampers took (int b q_dot^2 dt > 0): the
    balance closes within the same bound (measured 2.5e-7), and without the damping term it
    would not (W = 26.0 J, W_damping = -25.0 J, Delta T = 0.99 J)."""
    mech = _mujoco(["plant.joint_damping=0.5"]).info["mechanics"]
    assert mech["damping_work"] < 0
    W, D, dT = mech["mechanical_work"], mech["damping_work"], mech["kinetic_energy_change"]
    assert abs(W + D - dT) <= 1e-5 * mech["positive_work"]
    assert abs(W - dT) > 10 * abs(W + D - dT)


def test_a_slide_joint_has_a_force_in_newtons(tmp_path):
    out = tmp_path / "hop"
    args = ["run", "hopping_robot_robust", "--model", "mujoco", "--set", "simulation.T=0.2"]
    code = main([*args, "--out", str(out), "--no-figures"])
    assert code in (0, 3)  # 0.2 s: not converged yet
    doc = json.loads((tmp_path / "hop" / "metrics.json").read_text())
    assert doc["mechanics"]["units"]["joint_torque"] == {"l": "N", "psi": "N m"}
    header = (tmp_path / "hop" / "trajectory.csv").read_text().splitlines()[0]
    assert "tau_l [N]" in header and "tau_psi [N m]" in header and "work_l [J]" in header


def test_the_reduced_model_says_it_has_no_torques():
    res = simulate_reduced(load_config("space_robot_robust", ["simulation.T=0.1"]))
    mech = res.metrics()["mechanics"]
    assert mech["joint_torque"] is None and mech["mechanical_work"] is None
    assert "no joint torques" in mech["note"]
    assert not any(k.startswith(("tau_", "work_")) for k in res.extra)
