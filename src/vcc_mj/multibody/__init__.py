"""Full multibody MuJoCo models of the hopping and space robots.

:mod:`.model` builds the models from the config (``build_spec``, ``build_model``) and gives named
access to them (``RobotHandles``); the closed loop on them is the MuJoCo plant of
:mod:`vcc_mj.sim.plants.mujoco`.
"""

from __future__ import annotations

from .model import RobotHandles, build_model, build_spec

__all__ = ["RobotHandles", "build_model", "build_spec"]
