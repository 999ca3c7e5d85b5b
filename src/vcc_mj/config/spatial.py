"""The config of a spatial robot (:attr:`vcc_mj.robots.BaseKind.SPATIAL`): attitudes on SO(3).

A spatial robot's start and target are its hinges' angles and an attitude, given as a unit
quaternion ``[w, x, y, z]``, a rotation vector ``[x, y, z]`` [rad] or ``{axis: [x, y, z],
angle: a}`` [-, rad]; every number may be an expression (``pi/2``). The resolved config holds
the unit quaternion (normalised to a fixed point, so that a resolved config validates to
itself). Its sections:

    initial / target   attitude and every hinge [rad]
    planner            the spatial planner and its re-planning (vcc_mj.core.spatial.planner)
    simulation         T (the longest manoeuvre [s]) and output_dt
    mujoco             timestep, integrator, control_rate, kv of the servos
    plant              spread and seed of the plant's mass and inertia off the model's
    sensors            noise_std [rad] on the measured quaternion and joints, seed
    tolerance          attitude (geodesic error [rad]) and joints [rad]

Every field is checked here and a bad one is a :class:`~vcc_mj.errors.ConfigError` naming it
and its allowed range.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from .. import robots
from ..core.spatial.rotations import attitude_field
from ..errors import ConfigError
from .expressions import parse_number
from .schema import Choice, Num, Text, check_section, refuse_unknown_keys
from .specs import INTEGRATORS, SENSOR_SPEC, VIDEO_SPEC

#: The top-level keys of a spatial config.
SPATIAL_TOP = (
    "scenario",
    "description",
    "system",
    "initial",
    "target",
    "planner",
    "simulation",
    "mujoco",
    "plant",
    "sensors",
    "tolerance",
    "video",
)

#: The velocity servos' set points are clamped by the MJCF's ctrlrange (4 rad/s on the bundled
#: robots); the planner's speed bound stays below it, with room for the tracking term.
PLANNER_SPEC = {
    "u_max": Num("rad/s", gt=0, le=3.5, required=False, default=1.8),
    "accel": Num("rad/s^2", gt=0, le=1e3, required=False, default=20.0),
    "max_plans": Num("", ge=1, le=20, required=False, default=4, integer=True),
    "margin": Num("rad", gt=0, le=0.5, required=False, default=0.05),
    "library": Num("", ge=8, le=4096, required=False, default=256, integer=True),
    "seed": Num("", ge=0, le=2**32 - 1, required=False, default=0, integer=True),
    "settle": Num("s", ge=0, le=10, required=False, default=0.3),
    "k_p": Num("1/s", ge=0, le=1e3, required=False, default=100.0),
}
SIMULATION_SPEC = {
    "T": Num("s", gt=0, le=1e4, required=False, default=120.0),
    "output_dt": Num("s", gt=0, le=1.0, required=False, default=0.01),
}
MUJOCO_SPEC = {
    "timestep": Num("s", gt=0, le=0.01, required=False, default=5e-5),
    "integrator": Choice(INTEGRATORS, required=False, default="RK4"),
    "control_rate": Num("Hz", gt=0, le=1e6, required=False, default=1000.0),
    "kv": Num("N m s/rad", gt=0, le=1e6, required=False, default=200.0),
}
PLANT_SPEC = {
    # every body's mass and principal inertias in MuJoCo times U(1 - spread, 1 + spread)
    "spread": Num("", ge=0, lt=1, required=False, default=0.0),
    "seed": Num("", ge=0, le=2**32 - 1, required=False, default=0, integer=True),
}
TOLERANCE_SPEC = {
    "attitude": Num("rad", gt=0, le=np.pi, required=False, default=1e-4),
    "joints": Num("rad", gt=0, le=1.0, required=False, default=1e-4),
}

_FORMS = (
    "a unit quaternion [w, x, y, z], a rotation vector [x, y, z] (rad) or {axis: [x, y, z], "
    "angle: a} (rad)"
)


def _numbers(value: Any, field: str) -> list[float]:
    if not isinstance(value, list | tuple):
        raise ConfigError(
            f"{field} = {value!r}: expected a list of numbers; allowed: {_FORMS}", fields=[field]
        )
    return [parse_number(v, f"{field}[{i}]") for i, v in enumerate(value)]


def parse_attitude(value: Any, field: str) -> list[float]:
    """The unit quaternion [w, x, y, z] of an attitude field, in any of its three forms.

    A quaternion within 1e-6 of unit norm is normalised (refused otherwise), to a fixed point
    of the normalisation: the resolved value normalises to itself.

    Raises
    ------
    ConfigError
        naming ``field`` (``initial.attitude``, ``target.attitude.axis``, ...) and the forms
        allowed.
    """
    if isinstance(value, Mapping):
        refuse_unknown_keys(value, ("axis", "angle"), field)
        for key in ("axis", "angle"):
            if key not in value:
                raise ConfigError(
                    f"{field}.{key}: required for an axis-angle attitude; allowed: {_FORMS}",
                    fields=[f"{field}.{key}"],
                )
        axis = _numbers(value["axis"], f"{field}.axis")
        if len(axis) != 3:
            raise ConfigError(
                f"{field}.axis = {value['axis']!r}: expected 3 numbers (a direction)",
                fields=[f"{field}.axis"],
            )
        if np.linalg.norm(axis) < 1e-12:
            raise ConfigError(
                f"{field}.axis = {value['axis']!r}: a rotation axis must not be zero (allowed: "
                "any non-zero direction, normalised here)",
                fields=[f"{field}.axis"],
            )
        form: Any = {"axis": axis, "angle": parse_number(value["angle"], f"{field}.angle")}
    else:
        form = _numbers(value, field)
    q = attitude_field(form, field)
    for _ in range(4):  # to a fixed point of q / |q|
        n = float(np.linalg.norm(q))
        if n == 1.0:
            break
        q = q / n
    return [float(x) for x in q]


def _state_spec(robot: robots.Robot, margin: float, target: bool) -> dict[str, Num]:
    """The hinges of ``initial:`` / ``target:``: within the joint ranges (the target also
    ``planner.margin`` inside them: the planner keeps that distance from every limit)."""
    spec = {}
    box = robot.joint_ranges()
    for c, (lo, hi) in zip(robot.coordinates, box, strict=True):
        if target:
            spec[c.name] = Num(
                "rad",
                ge=lo + margin,
                le=hi - margin,
                why=f"the joint's range [{lo:g}, {hi:g}] less planner.margin = {margin:g} rad",
            )
        else:
            spec[c.name] = Num("rad", ge=lo, le=hi, why="the joint's range in the MJCF")
    return spec


def _state(raw: Any, robot: robots.Robot, section: str, margin: float) -> dict[str, Any]:
    if not isinstance(raw, Mapping):
        raise ConfigError(
            f"{section}: required, a mapping {{attitude: ..., "
            f"{', '.join(f'{c}: ...' for c in robot.coordinate_names())}}}",
            fields=[section],
        )
    if "attitude" not in raw:
        raise ConfigError(
            f"{section}.attitude: required field is missing (allowed: {_FORMS})",
            fields=[f"{section}.attitude"],
        )
    rest = {k: v for k, v in raw.items() if k != "attitude"}
    out = {"attitude": parse_attitude(raw["attitude"], f"{section}.attitude")}
    spec = _state_spec(robot, margin, section == "target")
    out.update(check_section(rest, spec, section))
    return out


def resolve_spatial(raw: Mapping[str, Any]) -> dict[str, Any]:
    """The resolved mapping of a spatial robot's config (what
    :class:`~vcc_mj.config.validation.Config` holds).

    Raises
    ------
    ConfigError
        naming the field, the value and the allowed range.
    """
    refuse_unknown_keys(raw, SPATIAL_TOP, "", kind="top-level key for a spatial robot")
    system = raw["system"]
    robot = robots.get(system)
    out: dict[str, Any] = {"system": system}
    out["scenario"] = Text(name=True).check(raw.get("scenario", system), "scenario")
    if "description" in raw:
        out["description"] = Text().check(raw["description"], "description")
    out["planner"] = check_section(raw.get("planner"), PLANNER_SPEC, "planner")
    margin = out["planner"]["margin"]
    out["initial"] = _state(raw.get("initial"), robot, "initial", margin)
    out["target"] = _state(raw.get("target"), robot, "target", margin)
    out["simulation"] = check_section(raw.get("simulation"), SIMULATION_SPEC, "simulation")
    out["mujoco"] = check_section(raw.get("mujoco"), MUJOCO_SPEC, "mujoco")
    out["plant"] = check_section(raw.get("plant"), PLANT_SPEC, "plant")
    out["sensors"] = check_section(raw.get("sensors"), SENSOR_SPEC, "sensors")
    out["tolerance"] = check_section(raw.get("tolerance"), TOLERANCE_SPEC, "tolerance")
    out["video"] = check_section(raw.get("video"), VIDEO_SPEC, "video")
    sim, mj = out["simulation"], out["mujoco"]
    if sim["output_dt"] > sim["T"]:
        raise ConfigError(
            f"simulation.output_dt = {sim['output_dt']:g} s must be <= simulation.T = "
            f"{sim['T']:g} s",
            fields=["simulation.output_dt", "simulation.T"],
        )
    steps = 1.0 / (mj["control_rate"] * mj["timestep"])
    if steps < 1 - 1e-9 or abs(steps - round(steps)) > 1e-6 * steps:
        raise ConfigError(
            f"mujoco.control_rate = {mj['control_rate']:g} Hz: the control period must be a "
            f"whole number (>= 1) of physics steps (mujoco.timestep = {mj['timestep']:g} s), "
            f"got {steps:.6g}; allowed control_rate = 1/(k timestep), e.g. "
            f"{1 / (max(1, round(steps)) * mj['timestep']):g} Hz",
            fields=["mujoco.control_rate", "mujoco.timestep"],
        )
    return out


__all__ = [
    "MUJOCO_SPEC",
    "PLANNER_SPEC",
    "PLANT_SPEC",
    "SIMULATION_SPEC",
    "SPATIAL_TOP",
    "TOLERANCE_SPEC",
    "parse_attitude",
    "resolve_spatial",
]
