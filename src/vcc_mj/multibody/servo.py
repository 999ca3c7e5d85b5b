"""The actuated joints' servos, one path for the shipped robots and for ``system: mjcf``: a
velocity servo with its set-point range and, with ``mujoco.ki`` > 0, its integral part; and the
integrators by their config names."""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np

from ..sections import MujocoSettings

INTEGRATORS = {
    "Euler": mujoco.mjtIntegrator.mjINT_EULER,
    "RK4": mujoco.mjtIntegrator.mjINT_RK4,
    "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
    "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
}


#: suffix of the integral part of a servo (``mujoco.ki``): ``<input name>_integral``
INTEGRAL_SUFFIX = "_integral"


def set_servo(spec: mujoco.MjSpec, act: Any, mj: MujocoSettings) -> None:
    """Make ``act`` the servo of its joint as ``mujoco:`` says: a velocity servo of gain
    ``kv``, set points clamped to +-``u_max``, with ``setpoint_filter`` > 0 the set point
    low-passed before the servo (force kv (a - q_dot), tau a_dot = u - a: MuJoCo's filter
    dynamics, a the activation), and with ``ki`` > 0 its integral part (one path for the
    paper's robots and for ``system: mjcf``)."""
    act.set_to_velocity(kv=mj.kv)
    act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
    act.ctrlrange = np.array([-mj.u_max, mj.u_max])
    if mj.setpoint_filter > 0:
        act.dyntype = mujoco.mjtDyn.mjDYN_FILTER
        prm = np.zeros(len(act.dynprm))
        prm[0] = mj.setpoint_filter
        act.dynprm = prm
    if mj.ki > 0:
        _add_integral_servo(spec, act, mj.ki, mj.u_max)


def _add_integral_servo(spec: mujoco.MjSpec, velocity: Any, ki: float, u_max: float) -> None:
    """The integral part of the servo on ``velocity``'s joint: an actuator whose activation
    integrates the same set point u (act_dot = u) and whose force is ki (act - q). With act
    started at the joint's position it is ki times the integral of (u - q_dot): the servo is a
    PI velocity controller, kv (u - q_dot) + ki (integral of u - q)."""
    act = spec.add_actuator()
    act.name = velocity.name + INTEGRAL_SUFFIX
    act.trntype = mujoco.mjtTrn.mjTRN_JOINT
    act.target = velocity.target
    act.dyntype = mujoco.mjtDyn.mjDYN_INTEGRATOR
    act.gaintype = mujoco.mjtGain.mjGAIN_FIXED
    act.biastype = mujoco.mjtBias.mjBIAS_AFFINE
    gain = np.zeros(len(act.gainprm))
    gain[0] = ki
    bias = np.zeros(len(act.biasprm))
    bias[1] = -ki
    act.gainprm, act.biasprm = gain, bias
    act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
    act.ctrlrange = np.array([-u_max, u_max])


__all__ = ["INTEGRAL_SUFFIX", "INTEGRATORS", "set_servo"]
