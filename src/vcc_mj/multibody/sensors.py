"""The sensors every compiled robot carries for its joints' torques and work
(:mod:`vcc_mj.sim.plants.work`): per actuated joint, in input order, the actuator force on the
joint (``jointactuatorfrc``, N m or N), the joint's position (``jointpos``) and speed
(``jointvel``), as adjacent blocks of ``sensordata``. MuJoCo evaluates sensors at the start of
each step (RK4's stages skip them), so after ``mj_step`` they hold the step's start: one read
per physics step and no evaluation of its own."""

from __future__ import annotations

from collections.abc import Sequence

import mujoco

#: name prefix of the torque sensor of a joint: ``vcc_torque_<joint>``
WORK_TORQUE = "vcc_torque_"
#: name prefix of the position sensor of a joint: ``vcc_position_<joint>``
WORK_POSITION = "vcc_position_"
#: name prefix of the speed sensor of a joint: ``vcc_speed_<joint>``
WORK_SPEED = "vcc_speed_"


def add_work_sensors(spec: mujoco.MjSpec, joints: Sequence[str]) -> None:
    """Add the torque sensors of ``joints``, then their position sensors, then their speed
    sensors (the order :func:`work_sensor_block` reads)."""
    for prefix, kind in (
        (WORK_TORQUE, mujoco.mjtSensor.mjSENS_JOINTACTFRC),
        (WORK_POSITION, mujoco.mjtSensor.mjSENS_JOINTPOS),
        (WORK_SPEED, mujoco.mjtSensor.mjSENS_JOINTVEL),
    ):
        for joint in joints:
            s = spec.add_sensor()
            s.name = prefix + joint
            s.type = kind
            s.objtype = mujoco.mjtObj.mjOBJ_JOINT
            s.objname = joint


def work_sensor_block(model: mujoco.MjModel, joints: Sequence[str]) -> slice:
    """Where in ``sensordata`` the n torques, then the n positions, then the n speeds of
    ``joints`` are: one slice of 3 n (:func:`add_work_sensors` adds them one after the
    other)."""
    n = len(joints)
    adr = [
        int(model.sensor(prefix + j).adr[0])
        for prefix in (WORK_TORQUE, WORK_POSITION, WORK_SPEED)
        for j in joints
    ]
    if adr != list(range(adr[0], adr[0] + 3 * n)):
        raise ValueError("the joints' torque, position and speed sensors are not one block")
    return slice(adr[0], adr[0] + 3 * n)


__all__ = ["WORK_POSITION", "WORK_SPEED", "WORK_TORQUE", "add_work_sensors", "work_sensor_block"]
