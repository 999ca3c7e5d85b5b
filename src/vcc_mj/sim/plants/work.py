"""Joint torques and mechanical work of one MuJoCo run, on every physics step.

The torque of an actuated joint is what its motor exerts: MuJoCo's actuator force on the joint
(``qfrc_actuator``: the velocity servo, its set-point filter and its integral part) plus the
feed-forward force of ``mujoco.feedforward`` (``qfrc_applied``, constant over a control period),
in N m on a hinge and N on a slide. The work of joint j is W_j = int tau_j q_j_dot dt [J].

Samples: at the start of every physics step (the sensors of :mod:`vcc_mj.multibody.sensors`
that every model carries: MuJoCo evaluates sensors once per step, at its start, with that
period's set points; RK4's stages skip them) and at the control period's end
(``mj_fwdActuation`` after the position and velocity stages). A set-point step starts a
transient the servo closes within ~M_eff / kv, 1.4 physics steps on the space robot, which no
quadrature of the sampled torque resolves (on one joint stepped from rest: Simpson 1.1 %, the
trapezoid 7 % off the kinetic energy it gives). The stiff part of the torque is the servo's
velocity feedback b2 q_dot (b2 = -kv), and its impulse over a step is exact from the positions:
b2 (q1 - q0). So each step's impulse is

    I = b2 (q1 - q0) + b1 h (q0 + q1) / 2 + h (S0 + S1) / 2,

S = tau - b2 q_dot - b1 q the smooth rest (the set point or its filter, the feed-forward; b1 the
integral part's position feedback, -ki), with b1, b2 from MuJoCo's affine actuator model summed
over the joint's actuators (gear^2 b); and the step's work is its impulse times the joint's
mean speed, W = I (q_dot0 + q_dot1) / 2. On one rigid joint this is the kinetic energy RK4 gives
it, to rounding (RK4's dq and dq_dot come from the same stage velocities); a joint with an
actuator of another kind gets b1 = b2 = 0 (the trapezoid on tau). Viscous damping -b q_dot
(``plant.joint_damping``) is counted the same way: impulse -b (q1 - q0).

The mean torque of a control period is the sum of its impulses / period (what moves the joint,
which a sample at the instant misses).

The exact dynamics give W_motors + W_damping + W_gravity = Delta T (T the kinetic energy);
:meth:`WorkMeter.info` reports each, Delta T from MuJoCo's mass matrix, and the balance's
residual, the quadrature's and RK4's error (friction loss, ``plant.friction``, is not counted:
it acts through the constraint solver).
"""

from __future__ import annotations

import math
from typing import Any

import mujoco
import numpy as np

from ...multibody.sensors import work_sensor_block


class WorkMeter:
    """Torques and work of the actuated joints of one ``MjData`` (see the module docstring).

    Parameters
    ----------
    model, data
        the run's model (with the work sensors) and data (stepped by :meth:`step` only, while
        the meter is in use).
    dofs
        addresses in ``qvel`` of the actuated joints, in input order (the sensors' order).
    base_body
        the robot's root body: its subtree's centre of mass for the work of gravity.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        joints: tuple[str, ...],
        dofs: np.ndarray,
        base_body: int,
    ) -> None:
        self.model, self.data = model, data
        self.dofs = np.asarray(dofs, np.intp)
        self.base_body = int(base_body)
        self.h = float(model.opt.timestep)
        self._block = work_sensor_block(model, joints)
        self._qpos = np.array([int(model.joint(j).qposadr[0]) for j in joints], np.intp)
        self._b1, self._b2 = joint_feedback(model, self.dofs)
        self._g = -float(model.opt.gravity[1])  # gravity along -y [m/s^2] (a hop)
        self._mass = float(model.body_subtreemass[self.base_body])
        self._damping = np.asarray(model.dof_damping[self.dofs], float)
        self._Mv = np.zeros(model.nv)
        self.reset()

    def reset(self) -> None:
        """Start the sums at the data's current state (after ``mj_forward``)."""
        m = len(self.dofs)
        self.work = np.zeros(m)
        self.positive_work = np.zeros(m)
        self.damping_work = 0.0
        self.peak_torque = np.zeros(m)
        #: mean torque over the last control period [N m or N]
        self.mean_torque = np.zeros(m)
        self.T0 = self.kinetic_energy()
        self.y0 = float(self.data.subtree_com[self.base_body, 1])

    def kinetic_energy(self) -> float:
        """T = q_dot^T M q_dot / 2 [J] of the data's state (M as of its last position stage)."""
        mujoco.mj_mulM(self.model, self.data, self._Mv, self.data.qvel)
        return 0.5 * float(self.data.qvel @ self._Mv)

    def step(self, nstep: int) -> None:
        """``nstep`` physics steps of one control period, the sensors read after each; then the
        position and velocity stages and the actuation at the new state (its fields and
        sensors current, as after ``mj_step1``); the sums advance step by step (the module
        docstring)."""
        m, d, h = self.model, self.data, self.h
        k = len(self.dofs)
        rows = np.empty((nstep + 1, 3 * k))  # torques, positions, speeds
        sensors, block, step = d.sensordata, self._block, mujoco.mj_step
        for i in range(nstep):
            step(m, d)
            rows[i] = sensors[block]  # at the step's start, with this period's set points
        mujoco.mj_step1(m, d)  # positions, velocities, sensors at the new state
        mujoco.mj_fwdActuation(m, d)  # the force there, still with this period's set points
        rows[nstep, :k] = d.qfrc_actuator[self.dofs]
        rows[nstep, k : 2 * k] = d.qpos[self._qpos]
        rows[nstep, 2 * k :] = d.qvel[self.dofs]
        tau, q, v = rows[:, :k], rows[:, k : 2 * k], rows[:, 2 * k :]
        tau += d.qfrc_applied[self.dofs]  # the feed-forward: constant over the period
        b1, b2 = self._b1, self._b2
        smooth = tau - b2 * v - b1 * q
        dq = np.diff(q, axis=0)
        impulse = b2 * dq + 0.5 * h * b1 * (q[1:] + q[:-1]) + 0.5 * h * (smooth[1:] + smooth[:-1])
        mean_v = 0.5 * (v[1:] + v[:-1])
        w = impulse * mean_v  # (nstep, k) per step and joint
        self.work += w.sum(axis=0)
        self.positive_work += np.maximum(w, 0.0).sum(axis=0)
        self.damping_work -= float(np.sum(self._damping * dq * mean_v))
        self.mean_torque = impulse.sum(axis=0) / (nstep * h)
        np.maximum(self.peak_torque, np.max(np.abs(tau), axis=0), out=self.peak_torque)

    def sample(self) -> tuple[float, ...]:
        """The mean torque of the last control period and the work so far, per joint."""
        return (*self.mean_torque.tolist(), *self.work.tolist())

    def info(self, joints: tuple[str, ...], torque_units: tuple[str, ...]) -> dict[str, Any]:
        """The run's ``mechanics`` section of metrics.json (see the module docstring), per
        actuated joint by the names ``joints`` (in the order of ``dofs``)."""
        dT = self.kinetic_energy() - self.T0
        dy = float(self.data.subtree_com[self.base_body, 1]) - self.y0
        w_gravity = -self._mass * self._g * dy
        total = float(np.sum(self.work))
        residual = total + self.damping_work + w_gravity - dT
        scale = max(float(np.sum(self.positive_work)), abs(dT))
        return {
            "units": {
                "work": "J",
                "joint_torque": dict(zip(joints, torque_units, strict=True)),
            },
            "joint_work": dict(zip(joints, self.work.tolist(), strict=True)),
            "joint_positive_work": dict(zip(joints, self.positive_work.tolist(), strict=True)),
            "mechanical_work": total,
            "positive_work": float(np.sum(self.positive_work)),
            "peak_joint_torque": dict(zip(joints, self.peak_torque.tolist(), strict=True)),
            "damping_work": self.damping_work,
            "gravity_work": w_gravity,
            "kinetic_energy_change": dT,
            "energy_balance_residual": residual,
            "relative_energy_balance_residual": abs(residual) / scale
            if scale > 0 and math.isfinite(residual)
            else math.nan,
            "method": "every physics step: the impulse of (qfrc_actuator + qfrc_applied) on "
            "each actuated joint, its velocity feedback exact from the positions, times the "
            "joint's mean speed",
        }


def joint_feedback(model: mujoco.MjModel, dofs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per joint of ``dofs``: b1 and b2 of the force its actuators exert on it, tau = ... + b1 q
    + b2 q_dot (the sums of gear^2 biasprm[1] and gear^2 biasprm[2] over the affine
    actuators on a joint transmission; a velocity servo: b2 = -kv; its integral part: b1 =
    -ki). A joint with any actuator of another kind (not a fixed gain, not an affine or no
    bias, not on a joint) gets zeros: its torque is then integrated as sampled."""
    fixed = int(mujoco.mjtGain.mjGAIN_FIXED)
    affine, no_bias = int(mujoco.mjtBias.mjBIAS_AFFINE), int(mujoco.mjtBias.mjBIAS_NONE)
    joint = int(mujoco.mjtTrn.mjTRN_JOINT)
    rows = {int(dof): r for r, dof in enumerate(dofs)}
    b1, b2 = np.zeros(len(dofs)), np.zeros(len(dofs))
    other = np.zeros(len(dofs), bool)
    for a in range(model.nu):
        kind = int(model.actuator_trntype[a])
        if kind != joint:
            continue  # a tendon or site transmission: not on one of these joints alone
        r = rows.get(int(model.jnt_dofadr[model.actuator_trnid[a, 0]]))
        if r is None:
            continue
        gain, bias = int(model.actuator_gaintype[a]), int(model.actuator_biastype[a])
        if gain != fixed or bias not in (affine, no_bias):
            other[r] = True
            continue
        if bias == affine:
            g2 = float(model.actuator_gear[a, 0]) ** 2
            b1[r] += g2 * float(model.actuator_biasprm[a, 1])
            b2[r] += g2 * float(model.actuator_biasprm[a, 2])
    b1[other] = 0.0
    b2[other] = 0.0
    return b1, b2


__all__ = ["WorkMeter", "joint_feedback"]
