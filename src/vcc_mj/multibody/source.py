"""What the multibody layer reads of a scenario: the interface a validated config provides.

The model builder and the reduced-model fit take any object with these read-outs;
:class:`vcc_mj.config.Config` is the one the package passes. Declaring them here, instead of
importing the config, keeps ``multibody`` below ``config`` (the config imports this package to
check an MJCF file).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Protocol

from ..sections import Sections


class ModelSource(Protocol):
    """A scenario as the multibody layer sees it (sections as validated mappings)."""

    @property
    def system(self) -> str:
        """The robot's registry name."""

    @property
    def scenario(self) -> str:
        """The scenario's name (the model's name)."""

    @property
    def raw(self) -> Mapping[str, Any]:
        """Every validated section (``mjcf``: path, base, actuated of a file's robot)."""

    @property
    def sections(self) -> Sections:
        """The typed sections: MuJoCo's settings, the plant's joints, the flight."""

    @property
    def params(self) -> Mapping[str, float]:
        """The model's structural parameters (the robot's units)."""

    @property
    def plant_params(self) -> Mapping[str, float]:
        """The simulated robot's parameters: ``params`` with ``plant.params`` on top."""

    @property
    def plant(self) -> Mapping[str, Any]:
        """The simulated robot's deviations (joint damping, armature, friction, ...)."""

    @property
    def mujoco(self) -> Mapping[str, Any]:
        """MuJoCo's settings: integrator, timestep [s], servo gains, ..."""

    @property
    def flight(self) -> Mapping[str, float] | None:
        """``flight:`` (duration [s], gravity [m/s^2]) or None: no gravity."""

    def qr(self) -> list[float]:
        """The target posture, one value per coordinate (rad or m)."""
