"""The two-arm satellite (``assets/robots/two_arm_satellite/``): a spatial free-floating robot.

A 20 kg cube on a free joint with two arms of a yaw and a pitch hinge each (32.6 kg in all,
distributed-mass capsule links, velocity servos, zero gravity; the README has the parameter
table). The physics is the MJCF file's, so the robot has no parameters; its reduced model (the
mechanical connection omega = -I_lock^-1 Sigma phi_dot) is fitted from MuJoCo's
``mj_angmomMat`` (:mod:`vcc_mj.multibody.spatial`) and its attitude is a unit quaternion
(configs/two_arm_satellite.yaml, docs/spatial.md).
"""

from __future__ import annotations

from .base import BaseKind, Coordinate, CoordinateKind, FreeBase, Robot

_JOINTS = ("yaw1", "pitch1", "yaw2", "pitch2")

ROBOT = Robot(
    name="two_arm_satellite",
    summary="a cube on a free joint with two yaw-pitch arms: any attitude on SO(3)",
    title="the two-arm satellite",
    coordinates=tuple(Coordinate(j, CoordinateKind.ANGLE) for j in _JOINTS),
    base_kind=BaseKind.SPATIAL,
    free_base=FreeBase(
        joint="base", actuated=_JOINTS, actuators=tuple(f"{j}_dot" for j in _JOINTS)
    ),
    singular_curves=False,
)
