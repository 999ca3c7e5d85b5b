"""The controllers a researcher would pick instead of VCC, on the same reduced models.

Both baselines first steer the actuated joints to their target on a straight line, then turn
the body with closed joint loops -- the body's rotation at zero momentum is the holonomy of the
loop (:mod:`.curvature`) -- re-planned from the measured body angle after every loop:

``sinusoids``
    Murray & Sastry (IEEE TAC 38(5), 1993): one period of u1 = a sin(omega t),
    u2 = b cos(omega t), sized by the first-order estimate delta theta ~ -kappa pi a b / omega^2
    (exact on the chained form).
``holonomy_loops``
    Reyhanoglu & McClamroch (J. Guidance, Control & Dynamics 15(6), 1992): rectangular joint
    loops sized from the area integral of the curvature kappa = dJ2/dphi1 - dJ1/dphi2.

Each is a :class:`~vcc_mj.core.control.Controller` (:class:`.paths.JointPathController`) with its
schedule (:class:`.schedule.BaselineSchedule`), run by the same closed loop, supervisor and plants
as VCC, under the same joint-speed bound; every departure from a path's start ramps up to it
rather than stepping (a servo passes a step's new set point: docs/physics.md).
"""

from __future__ import annotations

from ..systems.base import ReducedSystem
from .curvature import connection, curvature, ellipse_area, rectangle_holonomy
from .paths import Ellipse, JointPathController, Line, PathSegment
from .planners import chained_form_period, plan_rectangle, plan_sinusoid
from .schedule import KINDS, BaselineSchedule, BaselineSpec


def make_baseline(
    spec: BaselineSpec, system: ReducedSystem, u_limit: float, T: float
) -> tuple[JointPathController, BaselineSchedule]:
    """The controller and a fresh schedule of one baseline run: its departures ramp up at
    gain u_limit, the largest deceleration of a :class:`Line`'s approach u = gain (w - phi),
    from gain waypoint_tol, the speed at which a line arrives at its point
    (:class:`JointPathController`)."""
    controller = JointPathController(
        system,
        spec.gain,
        u_limit,
        accel=spec.gain * u_limit,
        start_speed=spec.gain * spec.waypoint_tol,
    )
    return controller, BaselineSchedule(spec, controller, T)


__all__ = [
    "KINDS",
    "BaselineSchedule",
    "BaselineSpec",
    "Ellipse",
    "JointPathController",
    "Line",
    "PathSegment",
    "chained_form_period",
    "connection",
    "curvature",
    "ellipse_area",
    "make_baseline",
    "plan_rectangle",
    "plan_sinusoid",
    "rectangle_holonomy",
]
