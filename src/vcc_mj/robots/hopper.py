"""The hopping robot with a foot: the paper's hopping robot on the ground
(``assets/robots/hopping_robot_foot/``).

The same body (M, J), waist hinge psi at (0, -r) and leg (m2 at d, the prismatic lower leg l)
as :mod:`vcc_mj.robots.hopping`, with a foot at the leg's tip on a spring slide (stiffness,
damping, preload and stop in the MJCF), the paper's m1 split between the lower leg's tip and the
foot, and a ground (the plane y = 0 of ``scene.xml``, or the steps of ``scene_rough.xml``) under
gravity along -y. In flight the foot rests on its stop and the robot is the paper's (reduced
model :class:`~vcc_mj.core.systems.hopper.Hopper`); the gait (:mod:`vcc_mj.sim.gait`) reads
the contact geometry and the phases from here.
"""

from __future__ import annotations

import enum
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np

from ..core.systems.hopper import Hopper
from .base import Coordinate, CoordinateKind, FieldKey, Fields, Multibody, Robot, vec3
from .hopping import ROBOT as PAPER_HOPPER

ANGLE, LENGTH = CoordinateKind.ANGLE, CoordinateKind.LENGTH


class Phase(enum.IntEnum):
    """The phases of a hop, in the order they follow each other (an int for trajectories)."""

    #: the foot off the ground: the centre of mass is ballistic, the posture is set by the
    #: joints alone under the angular momentum the stance left
    FLIGHT = 0
    #: the foot on the ground, the spring shortening (from touchdown to its largest compression)
    COMPRESSION = 1
    #: the foot on the ground, the spring lengthening and the leg thrusting, until lift-off
    THRUST = 2


@dataclass(frozen=True)
class Contact:
    """The hopper's contact geometry (names in ``hopping_robot_foot.xml`` and the scenes) and
    its values, which tests/test_hopper.py holds equal to the MJCF's."""

    #: the foot sphere, the only geom meant to touch the ground
    foot_geom: str = "foot"
    #: the foot's body and its spring slide (s <= 0: compression)
    foot_body: str = "foot"
    spring_joint: str = "spring"
    foot_radius: float = 0.05  # [m]
    #: the foot's share of the paper's m1 [kg]; the lower leg's tip carries m1 - m_foot
    m_foot: float = 0.05
    spring_stiffness: float = 1200.0  # [N/m]
    spring_damping: float = 1.0  # [N s/m]
    #: spring rest length beyond the stop [m]: a preload of stiffness x this presses the foot on
    #: its stop in flight
    spring_preload: float = 0.02
    spring_travel: float = 0.5  # [m] largest compression
    friction: float = 1.0
    #: lift-off needs the spring within this of its stop [m] as well as no contact force
    liftoff_spring: float = 2e-3
    #: the geom group that touching the ground means a fall (body box, upper leg)
    fall_contype: int = 2
    #: scenes: flat ground, rough ground (steps of +-5 cm, unknown to the controller)
    scenes: tuple[str, ...] = ("scene.xml", "scene_rough.xml")


CONTACT = Contact()


def field_map(p: Mapping[str, np.ndarray], point_inertia: float) -> Fields:
    """The paper robot's fields (:func:`vcc_mj.robots.hopping.field_map`) with m1 split: the
    lower leg's tip m1 - m_foot, the foot m_foot, both at the tip when the spring rests."""
    fields = PAPER_HOPPER.multibody.field_map(p, point_inertia)
    m1 = p["m1"]
    pi3 = vec3(*(np.full_like(m1, float(point_inertia)),) * 3)
    fields[("body", "lower_leg", "mass")] = m1 - CONTACT.m_foot
    fields[("body", "foot", "mass")] = np.full_like(m1, CONTACT.m_foot)
    fields[("body", "foot", "inertia")] = pi3
    return fields


def visual_map(
    f: Mapping[FieldKey, np.ndarray], size: Callable[[str, float], np.ndarray], k: float
) -> Fields:
    """The paper robot's visual geometry (:func:`vcc_mj.robots.hopping.visual_map`) but the
    foot sphere: it is contact geometry here and keeps its size."""
    visuals = PAPER_HOPPER.multibody.visual_map(f, size, k)
    return {key: v for key, v in visuals.items() if key[1] != "foot_sphere"}


ROBOT = Robot(
    name="hopping_robot_foot",
    summary="hopping robot with a foot, a spring leg and the ground: l, psi, theta",
    title="the hopper",
    coordinates=(
        Coordinate("l", LENGTH, lower=Hopper.lower_bounds["l"], why="l is a length"),
        Coordinate("psi", ANGLE),
        Coordinate("theta", ANGLE),
    ),
    params=PAPER_HOPPER.params,
    system_class=Hopper,
    multibody=Multibody(
        actuators=("l_dot", "psi_dot"),
        point_bodies=("upper_leg", "lower_leg", "foot"),
        field_map=field_map,
        visual_map=visual_map,
        joint_body="upper_leg",
        length_bodies=("upper_leg",),
        box_floor=0.25,
    ),
    signal_units={"l": "m", "H": "m", "F": "rad", "N": "rad"},
    baseline_sizes=(1.0, 2.0),
    joint_box=((0.0, 1.5), (-np.pi, np.pi)),
)

__all__ = ["CONTACT", "ROBOT", "Contact", "Phase"]
