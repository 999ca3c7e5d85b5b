"""Full multibody MuJoCo models of the hopping and space robots, with VCC on velocity servos.

:mod:`.model` builds the models from the config (``build_spec``, ``build_model``) and gives named
access to them (``RobotHandles``); :mod:`.sim` closes the VCC loop under MuJoCo's own
conservation of angular momentum (``simulate_mujoco``).
"""

from __future__ import annotations

from .model import RobotHandles, build_model, build_spec

__all__ = ["RobotHandles", "build_model", "build_spec", "simulate_mujoco"]


def __getattr__(name: str) -> object:  # the simulator pulls in the controller; load it on first use
    if name == "simulate_mujoco":
        from .sim import simulate_mujoco

        return simulate_mujoco
    raise AttributeError(name)
