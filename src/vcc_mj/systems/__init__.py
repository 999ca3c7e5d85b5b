"""Reduced models of the paper's three systems, all plugging into :mod:`vcc_mj.vcc`."""

from __future__ import annotations

from typing import TYPE_CHECKING

from .base import ReducedSystem
from .chained import ChainedForm
from .hopping import HoppingRobot
from .space import SpaceRobot

if TYPE_CHECKING:
    from ..config import Config

SYSTEM_CLASSES: dict[str, type[ReducedSystem]] = {
    cls.name: cls for cls in (ChainedForm, HoppingRobot, SpaceRobot)
}


def make_system(cfg: Config) -> ReducedSystem:
    """The reduced model of a config, with its VCC design for the config's target."""
    return SYSTEM_CLASSES[cfg.system](cfg.params, cfg.qr())


__all__ = [
    "SYSTEM_CLASSES",
    "ChainedForm",
    "HoppingRobot",
    "ReducedSystem",
    "SpaceRobot",
    "make_system",
]
