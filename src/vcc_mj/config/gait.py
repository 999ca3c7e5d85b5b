"""The ``gait:`` config: a hopping gait in MuJoCo (:func:`vcc_mj.sim.gait.run_gait`) instead of
a VCC posture run.

A gait config has its own top-level keys (``scenario``, ``description``, ``system``,
``params``, ``gait``, ``video``); the VCC sections (``initial``, ``target``, ``gains``,
``schedule``, ...) do not apply and are refused. The per-hop commands ``gait.apex_height`` [m],
``gait.forward_speed`` [m/s] and ``gait.body_attitude`` [rad] are each a number (every hop) or
a list of numbers, one per hop (shorter than ``gait.hops``: the last one repeats).
``gait.gains`` holds the gait controller's gains (:data:`GAIT_GAINS`), each defaulting to
:class:`vcc_mj.core.gait.GaitGains`'s.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from .. import robots
from ..core.gait import GaitGains
from ..errors import ConfigError
from ..robots import hopper
from .schema import Choice, Num, Text, check_section, refuse_unknown_keys
from .specs import VIDEO_SPEC

#: the centre of mass is 3.2 m above the ground at touchdown (paper robot, leg at 1 m): the
#: apex must be above it for a flight
GAIT_COMMANDS = {
    "apex_height": Num(
        "m",
        ge=3.3,
        le=10.0,
        why="The centre of mass is 3.2 m above the ground at touchdown; an apex of 4.2 m or "
        "more lands 90 deg attitude changes between hops",
    ),
    "forward_speed": Num("m/s", ge=-2.0, le=2.0, why="Measured: steps of 1 m/s"),
    "body_attitude": Num("rad", ge=-math.pi, le=math.pi, why="theta at touchdown"),
}
COMMAND_DEFAULTS = {"forward_speed": 0.0, "body_attitude": 0.0}

GAIT_SPEC = {
    "hops": Num("", ge=1, le=10_000, integer=True),
    "ground": Choice(("flat", "rough"), required=False, default="flat"),
    # rough ground: steps of heights uniform in [-step_height, step_height], drawn from seed
    "step_height": Num("m", gt=0.0, le=0.1, required=False),
    "seed": Num("", ge=0, le=2**32 - 1, integer=True, required=False),
    "gravity": Num("m/s^2", gt=0.0, le=30.0, required=False, default=9.81),
}

_G = GaitGains()


def _gain(unit: str, key: str, **rng: Any) -> Num:
    return Num(unit, required=False, default=getattr(_G, key), **rng)


#: ``gait.gains``: the gait controller's gains (:class:`vcc_mj.core.gait.GaitGains`, whose
#: defaults they are); ``touchdown_leg`` is not one: the apex range assumes the leg at 1 m
GAIT_GAINS = {
    "k_speed": _gain("s", "k_speed", ge=0.0, le=1.0),
    "k_speed_i": _gain("s", "k_speed_i", ge=0.0, le=0.2),
    "stance_time0": _gain("s", "stance_time0", gt=0.0, le=2.0),
    "k_height": _gain(
        "m/m",
        "k_height",
        ge=0.0,
        lt=2.0,
        why="The apex follows its bias about one for one: at 2 or more the hop-to-hop height "
        "law diverges",
    ),
    "k_thrust": _gain("1/s", "k_thrust", gt=0.0, le=1000.0),
    "thrust_speed": _gain(
        "m/s", "thrust_speed", gt=0.0, le=50.0, why="The leg servo's ctrlrange is +-50 m/s"
    ),
    "stroke0": _gain("m", "stroke0", ge=-1.0, le=1.0),
    "stroke_max": _gain("m", "stroke_max", ge=0.0, le=1.0),
    "stance_law": Choice(("momentum", "attitude"), required=False, default=_G.stance_law),
    "k_momentum": _gain("1/s^2", "k_momentum", ge=0.0, le=10_000.0),
    "k_momentum_p": _gain("1/s", "k_momentum_p", ge=0.0, le=1000.0),
    "k_attitude": _gain("1/s", "k_attitude", ge=0.0, le=1000.0),
    "retract": _gain(
        "m",
        "retract",
        ge=0.0,
        le=0.9,
        why="The leg is 1 m long at touchdown and its path stays above l_min",
    ),
    "l_min": _gain(
        "m", "l_min", ge=0.0, lt=1.0, why="The leg's joint stop is at 0 and it lands at 1 m"
    ),
    "replan_until": _gain("s", "replan_until", ge=0.0, le=0.5),
    "hold": _gain("s", "hold", ge=0.0, le=1.0),
    "hold_fraction": _gain(
        "", "hold_fraction", ge=0.0, le=0.5, why="The hold is at most half of the flight"
    ),
    "loop_max": _gain("rad", "loop_max", gt=0.0, le=10.0),
    "edge_tilt": _gain(
        "rad", "edge_tilt", gt=0.0, le=math.pi / 2, why="At pi/2 no contact is an edge"
    ),
    "edge_margin": _gain(
        "m", "edge_margin", ge=0.0, le=0.3, why="Half a step of the rough ground (0.6 m wide)"
    ),
}

#: the keys a gait config may have at its top level
GAIT_TOP = ("scenario", "description", "system", "params", "gait", "video")
#: rough ground's defaults: the steps of scene_rough.xml
ROUGH_DEFAULTS = {"step_height": 0.05, "seed": 2026}


def _command(value: Any, spec: Num, field: str, hops: int) -> float | list[float]:
    """A per-hop command: one number, or a list of 1 to ``hops`` numbers."""
    if isinstance(value, list | tuple):
        if not 1 <= len(value) <= hops:
            raise ConfigError(
                f"{field}: {len(value)} values for gait.hops = {hops}: allowed 1 to {hops} "
                "(one per hop; the last one repeats)",
                fields=[field],
            )
        return [spec.check(v, f"{field}[{i}]") for i, v in enumerate(value)]
    return spec.check(value, field)


def check_gait_config(
    raw: Mapping[str, Any], system: str, param_spec: Mapping[str, Num]
) -> dict[str, Any]:
    """The resolved gait config of ``raw`` (its ``system`` already checked).

    Raises
    ------
    ConfigError
        naming the field, its value and the allowed range.
    """
    if robots.get(system) is not hopper.ROBOT:
        raise ConfigError(
            f"gait: the gait drives {hopper.ROBOT.title} (system: {hopper.ROBOT.name}), not "
            f"system: {system}",
            fields=["gait", "system"],
        )
    for key in raw:
        if key not in GAIT_TOP:
            raise ConfigError(
                f"{key}: not a key of a gait config (a MuJoCo hopping gait, not a VCC posture "
                f"run); allowed keys: {', '.join(GAIT_TOP)}",
                fields=[str(key)],
            )
    out: dict[str, Any] = {"system": system}
    out["scenario"] = Text(name=True).check(raw.get("scenario", system), "scenario")
    if "description" in raw:
        out["description"] = Text().check(raw["description"], "description")
    out["params"] = check_section(raw.get("params"), param_spec, "params")
    sec = raw.get("gait")
    if not isinstance(sec, Mapping):
        raise ConfigError(
            f"gait: expected a mapping (hops, apex_height, ...), got {sec!r}", fields=["gait"]
        )
    refuse_unknown_keys(sec, (*GAIT_SPEC, *GAIT_COMMANDS, "gains"), "gait")
    if "apex_height" not in sec:
        raise ConfigError(
            f"gait.apex_height: required field is missing (allowed "
            f"{GAIT_COMMANDS['apex_height'].describe()}, or a list of them, one per hop)",
            fields=["gait.apex_height"],
        )
    gait = check_section({k: v for k, v in sec.items() if k in GAIT_SPEC}, GAIT_SPEC, "gait")
    for key, spec in GAIT_COMMANDS.items():
        value = sec.get(key, COMMAND_DEFAULTS.get(key))
        gait[key] = _command(value, spec, f"gait.{key}", gait["hops"])
    if gait["ground"] == "rough":
        for key, default in ROUGH_DEFAULTS.items():
            gait.setdefault(key, default)
    else:
        for key in ROUGH_DEFAULTS:
            if key in gait:
                raise ConfigError(
                    f"gait.{key}: only with gait.ground: rough (here flat)",
                    fields=[f"gait.{key}", "gait.ground"],
                )
    gait["gains"] = gains = check_section(sec.get("gains"), GAIT_GAINS, "gait.gains")
    if abs(gains["stroke0"]) > gains["stroke_max"]:
        raise ConfigError(
            f"gait.gains.stroke0 = {gains['stroke0']:g}: allowed within +-gait.gains.stroke_max "
            f"= {gains['stroke_max']:g} [m] (the apex bias is kept within its bound)",
            fields=["gait.gains.stroke0", "gait.gains.stroke_max"],
        )
    out["gait"] = gait
    out["video"] = check_section(raw.get("video"), VIDEO_SPEC, "video")
    return out


def hop_commands(gait: Mapping[str, Any]) -> list[dict[str, float]]:
    """The resolved ``gait:`` section's commands, one mapping (apex_height, forward_speed,
    body_attitude) per hop."""
    n = int(gait["hops"])

    def at(key: str, i: int) -> float:
        v = gait[key]
        return float(v[min(i, len(v) - 1)]) if isinstance(v, list) else float(v)

    return [{k: at(k, i) for k in GAIT_COMMANDS} for i in range(n)]


__all__ = [
    "GAIT_COMMANDS",
    "GAIT_GAINS",
    "GAIT_SPEC",
    "GAIT_TOP",
    "check_gait_config",
    "hop_commands",
]
