"""Any planar free-floating robot given by its own MJCF file (``system: mjcf``, docs/any_robot.md).

The config names the file and its joints (``mjcf: {path, base, actuated}``); the masses, inertias
and geometry are the file's, so the robot has no parameters. Its file is checked by
:func:`vcc_mj.multibody.mjcf.inspect_mjcf` and its reduced model fitted from MuJoCo by
:func:`vcc_mj.multibody.reduce.mjcf_system` (the shipped capsule robot,
``assets/robots/capsule_space_robot/``, is such a robot: configs/capsule_space_robot.yaml).
"""

from __future__ import annotations

from .base import Robot

ROBOT = Robot(
    name="mjcf",
    summary="any planar free-floating robot of an MJCF file, its reduced model fitted by MuJoCo",
    title="the MJCF robot",
    from_mjcf=True,
)
