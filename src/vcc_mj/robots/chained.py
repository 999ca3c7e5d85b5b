"""The 3-state chained form (paper Section 2.3): a kinematic test bench, no masses and no
MuJoCo model. Reduced model: :class:`vcc_mj.core.systems.ChainedForm` (eqs. 20-32)."""

from __future__ import annotations

from ..core.systems.chained import ChainedForm
from .base import Coordinate, CoordinateKind, Robot

PLAIN = CoordinateKind.PLAIN

ROBOT = Robot(
    name="chained_form",
    summary="3-state chained form, kinematic (no masses, no multibody model)",
    title="the chained form",
    coordinates=(Coordinate("q1", PLAIN), Coordinate("q2", PLAIN), Coordinate("q3", PLAIN)),
    system_class=ChainedForm,
    has_mass=False,
    singular_curves=False,
    baseline_sizes=(2.0, 2.0),
    joint_box=((-3.0, 3.0), (-3.0, 3.0)),
)
