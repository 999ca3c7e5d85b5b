"""The hopping robot in flight (paper Section 3, Fig. 2; ``assets/robots/hopping_robot/``).

q = (l, psi, theta): the lower-leg extension l [m] (prismatic), the waist angle psi [rad] between
body and upper leg, the body angle theta [rad]. Reduced model:
:class:`vcc_mj.core.systems.HoppingRobot` (eqs. 33-49).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

import numpy as np

from ..core.systems.hopping import HoppingRobot
from .base import (
    Coordinate,
    CoordinateKind,
    FieldKey,
    Fields,
    Multibody,
    Param,
    Robot,
    vec3,
)

ANGLE, LENGTH = CoordinateKind.ANGLE, CoordinateKind.LENGTH


def field_map(p: Mapping[str, np.ndarray], point_inertia: float) -> Fields:
    """The body (M, J) at the base origin, the waist at (0, -r, 0), m2 at the centre (d, 0, 0)
    of the upper leg, whose end (2d, 0, 0) is the lower leg's frame, with m1 at its origin
    (eqs. 33-34)."""
    M, J, r, m1, m2, d = (p[k] for k in ("M", "J", "r", "m1", "m2", "d"))
    zero = np.zeros_like(M)
    pi3 = vec3(*(np.full_like(zero, float(point_inertia)),) * 3)
    return {
        ("body", "base", "mass"): M,
        ("body", "base", "inertia"): vec3(J, J, J),
        ("body", "upper_leg", "pos"): vec3(zero, -r, zero),
        ("body", "upper_leg", "mass"): m2,
        ("body", "upper_leg", "inertia"): pi3,
        ("body", "upper_leg", "ipos"): vec3(d, zero, zero),
        ("body", "lower_leg", "pos"): vec3(2 * d, zero, zero),
        ("body", "lower_leg", "mass"): m1,
        ("body", "lower_leg", "inertia"): pi3,
    }


def visual_map(
    f: Mapping[FieldKey, np.ndarray], size: Callable[[str, float], np.ndarray], k: float
) -> Fields:
    """The leg capsules from joint to joint, the m2 sphere on its mass; sizes times k."""
    origin = np.zeros(3)
    knee = f[("body", "lower_leg", "pos")]
    return {
        ("geom", "upper_leg_capsule", "fromto"): np.concatenate([origin, knee]),
        ("geom", "upper_leg_capsule", "size"): size("upper_leg_capsule", k),
        ("geom", "m2_sphere", "pos"): f[("body", "upper_leg", "ipos")],
        ("geom", "m2_sphere", "size"): size("m2_sphere", k),
        # the lower leg's fixed part reaches back to the waist (its frame is at the knee)
        ("geom", "lower_leg_capsule", "fromto"): np.concatenate([0.0 - knee, origin]),
        ("geom", "lower_leg_capsule", "size"): size("lower_leg_capsule", k),
        ("geom", "foot_sphere", "size"): size("foot_sphere", k),
    }


ROBOT = Robot(
    name="hopping_robot",
    summary="hopping robot in flight: leg extension l, waist psi, body angle theta",
    title="the hopping robot",
    coordinates=(
        Coordinate(
            "l",
            LENGTH,
            lower=HoppingRobot.lower_bounds["l"],
            why="l is the length of the lower leg",
        ),
        Coordinate("psi", ANGLE),
        Coordinate("theta", ANGLE),
    ),
    params=(
        Param("M", "body mass", "kg"),
        Param(
            "J",
            "body moment of inertia about its CG",
            "kg m^2",
            why=(
                "The closed form of g (eq. 40) exists only if alpha > |beta|; since "
                "alpha + beta cos(psi) is m0 times the robot's moment of inertia at l = l_r, "
                "alpha - |beta| >= m0 J, so J > 0 guarantees it"
            ),
        ),
        # r = 0 puts the joint on the body CG: the paper's trivial case h2 = 0 (eq. 47)
        Param("r", "waist joint offset from the body CG", "m", gt=None, ge=0.0),
        Param("m1", "point mass at the lower-leg tip", "kg"),
        Param("m2", "point mass at the upper-leg centre", "kg"),
        Param("d", "half length of the upper leg", "m"),
    ),
    system_class=HoppingRobot,
    multibody=Multibody(
        actuators=("l_dot", "psi_dot"),
        point_bodies=("upper_leg", "lower_leg"),
        field_map=field_map,
        visual_map=visual_map,
        joint_body="upper_leg",
        length_bodies=("upper_leg",),
        box_floor=0.25,
    ),
    signal_units={"l": "m", "H": "m", "F": "rad", "N": "rad"},
    # the hopping leg's 1 m is its start's pi/3 m, rounded
    baseline_sizes=(1.0, 2.0),
    joint_box=((0.0, 2.0), (-np.pi, np.pi)),
)
