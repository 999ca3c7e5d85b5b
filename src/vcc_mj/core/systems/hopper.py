"""The hopping robot with a foot (``vcc_mj.robots.hopper``) in flight, with zero momentum.

Its foot spring rests on its stop in flight, so the robot in the air is the paper's hopping
robot with m1 at the lower leg's tip (eqs. 33-49, :class:`HoppingRobot`): the same reduced model
and VCC design under another name. Flight with non-zero angular momentum (the drift term) is
:mod:`vcc_mj.core.hopper_flight`.
"""

from __future__ import annotations

from .hopping import HoppingRobot


class Hopper(HoppingRobot):
    """:class:`HoppingRobot` of the hopper (q = (l, psi, theta), inputs (l_dot, psi_dot))."""

    name = "hopping_robot_foot"


__all__ = ["Hopper"]
