"""Reduced models of the paper's three systems, all plugging into :mod:`vcc_mj.core.control`."""

from __future__ import annotations

from .base import ReducedSystem
from .chained import ChainedForm
from .hopping import HoppingRobot
from .space import SpaceRobot

SYSTEM_CLASSES: dict[str, type[ReducedSystem]] = {
    cls.name: cls for cls in (ChainedForm, HoppingRobot, SpaceRobot)
}


__all__ = [
    "SYSTEM_CLASSES",
    "ChainedForm",
    "HoppingRobot",
    "ReducedSystem",
    "SpaceRobot",
]
