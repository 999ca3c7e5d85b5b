"""Reduced models of the paper's three systems, all plugging into :mod:`vcc_mj.core.control`."""

from __future__ import annotations

from .base import ReducedSystem
from .chained import ChainedForm
from .hopping import HoppingRobot
from .space import SpaceRobot

__all__ = [
    "ChainedForm",
    "HoppingRobot",
    "ReducedSystem",
    "SpaceRobot",
]
