"""The three-appendage satellite (``assets/robots/three_appendage_satellite/``): the smallest
spatial example, a 10 kg cube on a free joint with three single-hinge appendages on
non-parallel axes (18.4 kg in all). As for the two-arm satellite the physics is the MJCF
file's and the reduced model is fitted from MuJoCo (:mod:`vcc_mj.multibody.spatial`).
"""

from __future__ import annotations

from .base import BaseKind, Coordinate, CoordinateKind, FreeBase, Robot

_JOINTS = ("hinge1", "hinge2", "hinge3")

ROBOT = Robot(
    name="three_appendage_satellite",
    summary="a cube on a free joint with three single-hinge appendages: any attitude on SO(3)",
    title="the three-appendage satellite",
    coordinates=tuple(Coordinate(j, CoordinateKind.ANGLE) for j in _JOINTS),
    base_kind=BaseKind.SPATIAL,
    free_base=FreeBase(
        joint="base", actuated=_JOINTS, actuators=tuple(f"{j}_dot" for j in _JOINTS)
    ),
    singular_curves=False,
)
