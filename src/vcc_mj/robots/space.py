"""The two-arm space robot (paper Section 4, Fig. 4; ``assets/robots/space_robot/``).

q = (psi1, psi2, theta) [rad]: the arm hinges at +-r from the body CG and the body angle.
Reduced model: :class:`vcc_mj.core.systems.SpaceRobot` (eqs. 50-55).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

import numpy as np

from ..core.systems.space import SpaceRobot
from .base import Coordinate, CoordinateKind, FieldKey, Fields, Multibody, Param, Robot, vec3

ANGLE = CoordinateKind.ANGLE


def field_map(p: Mapping[str, np.ndarray], point_inertia: float) -> Fields:
    """The body (M, J) at the base origin, the hinges at (+r, 0, 0) and (-r, 0, 0), m1 and m2 at
    (l1, 0, 0) and (l2, 0, 0) of their arm frames (eq. 50)."""
    M, J, r, m1, m2, l1, l2 = (p[k] for k in ("M", "J", "r", "m1", "m2", "l1", "l2"))
    zero = np.zeros_like(M)
    pi3 = vec3(*(np.full_like(zero, float(point_inertia)),) * 3)
    return {
        ("body", "base", "mass"): M,
        ("body", "base", "inertia"): vec3(J, J, J),
        ("body", "arm1", "pos"): vec3(r, zero, zero),
        ("body", "arm1", "mass"): m1,
        ("body", "arm1", "inertia"): pi3,
        ("body", "arm1", "ipos"): vec3(l1, zero, zero),
        ("body", "arm2", "pos"): vec3(-r, zero, zero),
        ("body", "arm2", "mass"): m2,
        ("body", "arm2", "inertia"): pi3,
        ("body", "arm2", "ipos"): vec3(l2, zero, zero),
    }


def visual_map(
    f: Mapping[FieldKey, np.ndarray], size: Callable[[str, float], np.ndarray], k: float
) -> Fields:
    """Each arm capsule from its hinge to its tip mass, the tip spheres and sites on the tips;
    sizes times k."""
    origin = np.zeros(3)
    out: Fields = {}
    for i in (1, 2):
        tip = f[("body", f"arm{i}", "ipos")]
        out |= {
            ("geom", f"arm{i}_capsule", "fromto"): np.concatenate([origin, tip]),
            ("geom", f"arm{i}_capsule", "size"): size(f"arm{i}_capsule", k),
            ("geom", f"tip{i}_sphere", "pos"): tip,
            ("geom", f"tip{i}_sphere", "size"): size(f"tip{i}_sphere", k),
            ("site", f"tip{i}", "pos"): tip,
        }
    return out


ROBOT = Robot(
    name="space_robot",
    summary="two-arm space robot: arm hinges psi1, psi2, body angle theta",
    title="the space robot",
    coordinates=(
        Coordinate("psi1", ANGLE),
        Coordinate("psi2", ANGLE),
        Coordinate("theta", ANGLE),
    ),
    params=(
        Param("M", "body mass", "kg"),
        Param("J", "body moment of inertia about its CG", "kg m^2"),
        # r = 0 puts the joints on the body CG: the paper's trivial case h2 = 0 (eq. 47)
        Param("r", "arm joint offset from the body CG", "m", gt=None, ge=0.0),
        Param("m1", "point mass at the tip of arm 1", "kg"),
        Param("m2", "point mass at the tip of arm 2", "kg"),
        Param("l1", "length of arm 1", "m"),
        Param("l2", "length of arm 2", "m"),
    ),
    system_class=SpaceRobot,
    multibody=Multibody(
        actuators=("psi1_dot", "psi2_dot"),
        point_bodies=("arm1", "arm2"),
        field_map=field_map,
        visual_map=visual_map,
        joint_body="arm1",
        length_bodies=("arm1", "arm2"),
        box_floor=0.2,
    ),
    signal_units={"H": "rad", "F": "rad", "N": "rad"},
    baseline_sizes=(0.6, 2.0),
    joint_box=((-np.pi, np.pi), (-np.pi, np.pi)),
)
