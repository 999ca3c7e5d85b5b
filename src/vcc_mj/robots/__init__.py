"""The robots: one module per robot, each a :class:`~vcc_mj.robots.base.Robot` in this registry.

``get(name)`` is the robot of a config's ``system:``; ``names()`` lists them. The rest of the
package looks robots up here and reads their facts (coordinates, parameters, MJCF names, field
maps, reduced models) instead of comparing robot names. Importing this package imports the pure
core only: no MuJoCo, no config, no side effect.

A new robot is a module here (its ``ROBOT``, found without any list to edit), a folder
``assets/robots/<name>/`` and a config (docs/architecture.md, "How to add a robot").
"""

from __future__ import annotations

import importlib
import pkgutil

from ..errors import ConfigError
from .base import BaseKind, Coordinate, CoordinateKind, Param, Robot, Spread, parameter_factors


def _robot_modules() -> list[Robot]:
    """The ``ROBOT`` of every module of this package but ``base``: a new robot's module is
    registered by being here. Hand-derived robots first, by module name, then the MJCF robot."""
    found = []
    for info in pkgutil.iter_modules(__path__):
        if info.name != "base":
            found.append(importlib.import_module(f"{__name__}.{info.name}").ROBOT)
    return sorted(found, key=lambda r: (r.from_mjcf, r.name))


#: name -> robot, in the order listings show them
REGISTRY: dict[str, Robot] = {r.name: r for r in _robot_modules()}


def names() -> tuple[str, ...]:
    """The registered robots' names (the values of a config's ``system:``)."""
    return tuple(REGISTRY)


def get(name: str) -> Robot:
    """The robot called ``name``.

    Raises
    ------
    ConfigError
        for a name that is not registered, listing those that are.
    """
    try:
        return REGISTRY[name]
    except (KeyError, TypeError):
        raise ConfigError(
            f"system = {name!r}: unknown robot; choose one of {', '.join(REGISTRY)}",
            fields=["system"],
        ) from None


def with_multibody() -> str:
    """The robots that have a MuJoCo model, for an error message (``a, b or c``)."""
    names = [r.name for r in REGISTRY.values() if r.has_multibody]
    return " or ".join([", ".join(names[:-1]), names[-1]]) if len(names) > 1 else names[0]


__all__ = [
    "REGISTRY",
    "BaseKind",
    "Coordinate",
    "CoordinateKind",
    "Param",
    "Robot",
    "Spread",
    "get",
    "names",
    "parameter_factors",
    "with_multibody",
]
