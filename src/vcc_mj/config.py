"""Scenario configuration: YAML loading, dotted overrides, validation.

A config is the single source of truth for a scenario: the robot's parameters (read by the reduced
model *and* applied to the MJCF), the initial and target states, the gains, the stage schedule and
the numerical settings. Everything is validated here, before anything runs, so that a mistake is
reported with the field, the value and the allowed range instead of a NaN ten seconds later.
"""

from __future__ import annotations

import ast
import copy
import dataclasses
import functools
import hashlib
import json
import math
import operator
import re
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from . import robots
from .errors import ConfigError, did_you_mean
from .sim.kinds import FEEDFORWARD

SCHEDULES = ("fixed", "event", "cycles", "global")
INTEGRATORS = ("Euler", "RK4", "implicit", "implicitfast")


# --------------------------------------------------------------------------------------------
# numbers that may be written as expressions of pi ("-0.65*pi", "pi/6")
_BINOPS: dict[type, Callable[[float, float], float]] = {
    ast.Add: operator.add,
    ast.Sub: operator.sub,
    ast.Mult: operator.mul,
    ast.Div: operator.truediv,
    ast.Pow: operator.pow,
}


def _eval_expr(node: ast.AST) -> float:
    if isinstance(node, ast.Constant) and isinstance(node.value, int | float):
        return float(node.value)
    if isinstance(node, ast.Name) and node.id == "pi":
        return math.pi
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub | ast.UAdd):
        v = _eval_expr(node.operand)
        return -v if isinstance(node.op, ast.USub) else v
    if isinstance(node, ast.BinOp) and type(node.op) in _BINOPS:
        return _BINOPS[type(node.op)](_eval_expr(node.left), _eval_expr(node.right))
    raise ValueError("only numbers, pi, + - * / ** and parentheses are allowed")


#: Longest accepted number expression: a guard against pathological input, not a style rule.
MAX_EXPRESSION_LENGTH = 200


def parse_number(value: Any, field: str) -> float:
    """A finite float from a YAML number or an expression such as ``-0.65*pi``."""
    if isinstance(value, bool):
        raise ConfigError(f"{field}: expected a number, got the boolean {value!r}", fields=[field])
    if isinstance(value, int | float):
        try:
            out = float(value)
        except OverflowError:
            raise ConfigError(f"{field}: {value!r} is too large", fields=[field]) from None
    elif isinstance(value, str):
        text = value.strip()
        if len(text) > MAX_EXPRESSION_LENGTH:
            raise ConfigError(
                f"{field}: the expression {text[:40]!r}... is longer than "
                f"{MAX_EXPRESSION_LENGTH} characters",
                fields=[field],
            )
        try:
            out = _eval_expr(ast.parse(text, mode="eval").body)
            if not isinstance(out, float):  # e.g. (-1)**0.5 is complex
                raise ValueError("the result is not a real number")
        except (
            SyntaxError,
            ValueError,
            TypeError,
            ZeroDivisionError,
            OverflowError,
            RecursionError,
            MemoryError,
        ) as exc:
            raise ConfigError(
                f"{field}: cannot read {value!r} as a number ({exc}); write a number or an "
                "expression of pi such as '-0.65*pi'",
                fields=[field],
            ) from None
    else:
        raise ConfigError(
            f"{field}: expected a number, got {type(value).__name__} {value!r}", fields=[field]
        )
    if not math.isfinite(out):
        raise ConfigError(f"{field}: must be finite, got {value!r}", fields=[field])
    return out


# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Num:
    """A numeric field with an allowed range (``gt``/``ge``/``lt``/``le``)."""

    unit: str = ""
    gt: float | None = None
    ge: float | None = None
    lt: float | None = None
    le: float | None = None
    required: bool = True
    default: float | None = None
    integer: bool = False
    #: why the range is what it is, appended to an out-of-range message
    why: str = ""

    def describe(self) -> str:
        parts = []
        if self.gt is not None:
            parts.append(f"> {self.gt:g}")
        if self.ge is not None:
            parts.append(f">= {self.ge:g}")
        if self.lt is not None:
            parts.append(f"< {self.lt:g}")
        if self.le is not None:
            parts.append(f"<= {self.le:g}")
        rng = " and ".join(parts) if parts else "any finite number"
        return rng + (f" [{self.unit}]" if self.unit else "")

    def check(self, value: Any, field: str) -> float:
        try:
            v = parse_number(value, field)
        except ConfigError as exc:
            raise ConfigError(f"{exc} (allowed: {self.describe()})", fields=exc.fields) from None
        ok = (
            (self.gt is None or v > self.gt)
            and (self.ge is None or v >= self.ge)
            and (self.lt is None or v < self.lt)
            and (self.le is None or v <= self.le)
        )
        if not ok:
            raise ConfigError(
                f"{field} = {value!r} is out of range: allowed {self.describe()}"
                + (f". {self.why}" if self.why else ""),
                fields=[field],
            )
        if self.integer:
            if v != int(v):
                raise ConfigError(
                    f"{field} = {value!r} must be a whole number ({self.describe()})",
                    fields=[field],
                )
            return int(v)
        return v


@dataclass(frozen=True)
class Choice:
    choices: tuple[str, ...]
    required: bool = True
    default: str | None = None

    def check(self, value: Any, field: str) -> str:
        if not isinstance(value, str) or value not in self.choices:
            hint = did_you_mean(str(value), self.choices)
            raise ConfigError(
                f"{field} = {value!r} is not allowed: choose one of {', '.join(self.choices)}"
                f"{hint}",
                fields=[field],
            )
        return value


@dataclass(frozen=True)
class Text:
    required: bool = True
    default: str | None = None
    #: a name that becomes part of a folder name: letters, digits, '_', '-', '.'
    name: bool = False

    def check(self, value: Any, field: str) -> str:
        if not isinstance(value, str) or not value.strip():
            raise ConfigError(
                f"{field}: expected a non-empty string, got {value!r}", fields=[field]
            )
        if self.name and not _NAME_RE.fullmatch(value):
            raise ConfigError(
                f"{field} = {value!r}: allowed are 1 to 64 letters, digits, '_', '-' and '.', "
                "starting with a letter or digit (it becomes part of the output folder's name)",
                fields=[field],
            )
        return value


_NAME_RE = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.\-]{0,63}")


@dataclass(frozen=True)
class Flag:
    required: bool = False
    default: bool = False

    def check(self, value: Any, field: str) -> bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{field}: expected true or false, got {value!r}", fields=[field])
        return value


@dataclass(frozen=True)
class WholeTurns:
    """``target.whole_turns``: which angle targets are taken literally (q_r + 2 pi k is then
    another target, not the same posture): ``true`` (every angle: theta and the revolute
    joints), ``false``, one angle's name or a list of names. Resolves to the list of names in
    coordinate order (``[]`` for none)."""

    angles: tuple[str, ...]
    coordinates: tuple[str, ...]
    system: str
    required: bool = False
    default: None = None

    def check(self, value: Any, field: str) -> list[str]:
        if isinstance(value, bool):
            if value and not self.angles:
                raise ConfigError(
                    f"{field}: {self.system} has no angle coordinates "
                    f"({', '.join(self.coordinates)}): its targets are always taken literally; "
                    "remove the key",
                    fields=[field],
                )
            return list(self.angles) if value else []
        names = [value] if isinstance(value, str) else value
        if not isinstance(names, list | tuple) or not all(isinstance(n, str) for n in names):
            raise ConfigError(
                f"{field}: expected true, false or a list of angle coordinates (allowed: "
                f"{', '.join(self.angles) or 'none'}), got {value!r}",
                fields=[field],
            )
        for name in names:
            if name not in self.angles:
                what = (
                    "not an angle (a length has no whole turns)"
                    if name in self.coordinates
                    else f"not a coordinate of {self.system}" + did_you_mean(name, self.coordinates)
                )
                raise ConfigError(
                    f"{field}: {name!r} is {what}; allowed: true, false or a list of "
                    f"{', '.join(self.angles) or '(no angles)'}",
                    fields=[field],
                )
        return [c for c in self.angles if c in names]


def _show_key(key: Any) -> str:
    """A key as written in messages: plain if it is a simple name, else quoted (newlines...)."""
    text = str(key)
    return text if re.fullmatch(r"[A-Za-z0-9_]+", text) else repr(key)


def _refuse_unknown_keys(raw: Mapping[Any, Any], allowed: Any, section: str) -> None:
    """A key of ``section`` outside ``allowed`` (names) is refused, with a "did you mean"."""
    for key in raw:
        if key not in allowed:
            raise ConfigError(
                f"{section}.{_show_key(key)}: unknown key{did_you_mean(str(key), allowed)}; "
                f"allowed keys: {', '.join(allowed) or '(none)'}",
                fields=[f"{section}.{key}"],
            )


def _check_section(
    raw: Any, spec: Mapping[str, Any], section: str, *, allow_missing: bool = False
) -> dict[str, Any]:
    if raw is None:
        raw = {}
    if not isinstance(raw, Mapping):
        raise ConfigError(
            f"{section}: expected a mapping of keys to values, got {type(raw).__name__} {raw!r}",
            fields=[section],
        )
    _refuse_unknown_keys(raw, spec, section)
    out: dict[str, Any] = {}
    for key, field_spec in spec.items():
        name = f"{section}.{key}"
        if key in raw:
            out[key] = field_spec.check(raw[key], name)
        elif field_spec.required and not allow_missing:
            extra = f" (allowed {field_spec.describe()})" if isinstance(field_spec, Num) else ""
            raise ConfigError(f"{name}: required field is missing{extra}", fields=[name])
        elif field_spec.default is not None:
            # through check, so that a resolved config validates to itself (30.0 -> 30)
            out[key] = field_spec.check(field_spec.default, name)
    return out


# --------------------------------------------------------------------------------------------
GAIN_SPEC = {
    "lambda1": Num("1/s", gt=0, le=1e4),
    "lambda2": Num("1/s", gt=0, le=1e4),
    "lambda3": Num("1/s", gt=0, le=1e4),
}

SCHEDULE_SPEC = {
    "kind": Choice(SCHEDULES, required=False, default="fixed"),
    # required by kind fixed (checked in _check_consistency), ignored by event and cycles
    "Ts": Num("s", gt=0, required=False),
    # event / cycles schedules (ignored by "fixed")
    "H_tol": Num("same unit as H", gt=0, required=False, default=1e-6),
    "F_tol": Num("rad", gt=0, required=False, default=1e-6),
    "Ts_max": Num("s", gt=0, required=False),
    "theta_tol": Num("rad", gt=0, required=False, default=1e-5),
    "max_cycles": Num("", ge=1, le=100, required=False, default=5, integer=True),
    "departure": Num("same unit as H", gt=0, required=False, default=0.2),
    # stage 0 (departure) first when H(q0) = 0, for any kind (vcc_mj.departure); otherwise
    # such a start is refused
    "depart": Flag(),
    "lambda2_stage1": Num("1/s", gt=0, required=False),
    # cycles: stage 2 of a cycle ends once |H| <= H_tol and |N - N0| <= N_tol
    "N_tol": Num("same unit as N", gt=0, required=False, default=1e-6),
    # any kind: bound on max |u_i| by scaling both inputs by one factor (vcc.scale_to_limit)
    "u_limit": Num("rad/s or m/s", gt=0, required=False),
    # a plant that is not the model (docs/robustness.md), absent: off. Event / cycles: stage 1
    # also ends once |N - N at its start| reaches N_excursion_max, or once |F - F0| (above F_tol)
    # / |H|^(lambda2/lambda1), constant on the model's stage-1 path, has grown F_growth_max times
    # (anti-windup). Cycles: each cycle after the first is a loop in the joints (H out to
    # +-loop_size, N by a planned travel of at most loop_max_travel, H back, N back) whose
    # travel the model's holonomy gives, instead of a departure and stages 1 and 2.
    "N_excursion_max": Num("same unit as N", gt=0, le=1e3, required=False),
    "F_growth_max": Num("", gt=1, le=1e6, required=False),
    "loop_size": Num("same unit as H", gt=0, le=10, required=False),
    "loop_max_travel": Num("same unit as N", gt=0, le=1e3, required=False),
    # ... and |h| = min(loop_size, loop_shrink sqrt(|theta - theta_r|)) for small corrections
    "loop_shrink": Num("unit of H / sqrt(rad)", gt=0, le=1e3, required=False),
    # global (docs/global.md): joint legs planned on the model; a leg ends once both joints are
    # within move_tol of their references; at most max_turns whole turns of a joint in a plan
    "move_tol": Num("rad or m", gt=0, le=0.1, required=False),
    "max_turns": Num("", ge=0, le=10, required=False, integer=True),
}

#: the schedule keys each kind reads (H_tol, F_tol: also the guards'; u_limit: the controller's)
SCHEDULE_KEYS_USED: dict[str, frozenset[str]] = {
    "fixed": frozenset({"kind", "Ts", "H_tol", "F_tol", "depart", "departure", "u_limit"}),
    "event": frozenset(
        {"kind", "H_tol", "F_tol", "Ts_max", "lambda2_stage1", "depart", "departure", "u_limit"}
        | {"N_excursion_max", "F_growth_max"}
    ),
    "cycles": frozenset(SCHEDULE_SPEC) - {"Ts", "depart", "move_tol", "max_turns"},
    # joint legs only (vcc_mj.core.reorient): no stage 1, no departure
    "global": frozenset(
        {"kind", "N_tol", "move_tol", "theta_tol", "max_cycles", "max_turns", "loop_size"}
        | {"u_limit"}
    ),
}


def ignored_schedule_keys(raw_schedule: Any, kind: str) -> list[str]:
    """Keys given in a raw ``schedule:`` section that schedule ``kind`` does not read.

    A key at its default value (as every resolved config holds them) is not reported.
    """
    if not isinstance(raw_schedule, Mapping):
        return []
    used = SCHEDULE_KEYS_USED.get(kind, frozenset(SCHEDULE_SPEC))
    out = []
    for key, value in raw_schedule.items():
        spec = SCHEDULE_SPEC.get(key)
        if spec is None or key in used:
            continue
        if spec.default is not None and value == spec.default:
            continue
        out.append(str(key))
    return out


SIMULATION_SPEC = {
    "T": Num("s", gt=0, le=1e4),
    "rtol": Num("", gt=0, lt=1e-2, required=False, default=1e-10),
    "atol": Num("", gt=0, lt=1e-2, required=False, default=1e-12),
    "output_dt": Num("s", gt=0, required=False, default=0.005),
    # stop when the normalised P2 margin falls below this (vcc_mj.sim.supervisor); mu <= 1 at
    # the start
    "singular_threshold": Num("", gt=0, lt=1, required=False, default=1e-3),
}

MUJOCO_SPEC = {
    "timestep": Num("s", gt=0, le=0.01, required=False, default=1e-4),
    "integrator": Choice(INTEGRATORS, required=False, default="RK4"),
    "control_rate": Num("Hz", gt=0, le=1e6, required=False, default=1000.0),
    "kv": Num("N m s/rad or N s/m", gt=0, required=False, default=200.0),
    # integral action of the servos: force kv (u - q_dot) + ki (integral of u - q), 0: none.
    # A load on the joint (centrifugal, reaction) leaves a velocity servo a steady speed error
    # load / kv; the integral term removes it (docs/physics.md, "Servo fidelity")
    "ki": Num("N m/rad or N/m", ge=0, le=1e9, required=False, default=0.0),
    # the servos' computed-torque feed-forward M_eff u_dot + c_eff (vcc_mj.sim.plants.feedforward,
    # docs/servo_fidelity.md) and how it estimates u_dot; none: a plain velocity servo
    "feedforward": Choice(FEEDFORWARD, required=False, default="none"),
    "u_max": Num("rad/s or m/s", gt=0, required=False, default=50.0),
    # time constant of a first-order low-pass between the set point u and the servo (MuJoCo's
    # filter dynamics), 0: none. A step of u then reaches the stiff servo as a ramp, whose
    # transient RK4 resolves: the Gymnasium environments set it (docs/envs.md, "Momentum")
    "setpoint_filter": Num("s", ge=0, le=1.0, required=False, default=0.0),
    "point_inertia": Num("kg m^2", gt=0, le=1e-3, required=False, default=1e-9),
}

#: the simulated robot where it is not the controller's model (plant.params is checked apart)
PLANT_SPEC: dict[str, Num | None] = {
    "params": None,  # a mapping like params:, checked by _check_plant
    # on the actuated joints: viscous damping, rotor inertia, dry friction (MuJoCo's joint
    # damping, armature, frictionloss)
    "joint_damping": Num("N m s/rad or N s/m", ge=0, le=1e6, required=False, default=0.0),
    "armature": Num("kg m^2 or kg", ge=0, le=1e6, required=False, default=0.0),
    "friction": Num("N m or N", ge=0, le=1e6, required=False, default=0.0),
}

#: what the controller reads: every coordinate plus Gaussian noise
SENSOR_SPEC = {
    "noise_std": Num("rad or m", ge=0, le=1.0, required=False, default=0.0),
    "seed": Num("", ge=0, le=2**32 - 1, required=False, default=0, integer=True),
}

#: which controller closes the loop: VCC (gains, schedule) or a baseline of the literature
#: (vcc_mj.core.baselines: steer the joints to the target, then joint loops re-planned from the
#: measured body angle), all under schedule.u_limit
CONTROLLERS = ("vcc", "sinusoids", "holonomy_loops")
CONTROLLER_SPEC = {
    "kind": Choice(CONTROLLERS, required=False, default="vcc"),
    # baselines only: rate at which the joints return to their path
    "gain": Num("1/s", gt=0, le=1e3, required=False, default=20.0),
    # largest excursion of the first / second actuated joint from its target in one loop
    # (absent: per robot, its baseline_sizes in vcc_mj.robots)
    "size1": Num("unit of the first joint", gt=0, le=100, required=False),
    "size2": Num("unit of the second joint", gt=0, le=100, required=False),
    # a straight-line joint motion has arrived within this; another loop while |theta error| >
    # theta_tol
    "waypoint_tol": Num("rad or m", gt=0, le=0.1, required=False, default=1e-4),
    "theta_tol": Num("rad", gt=0, le=1.0, required=False, default=1e-4),
}

#: what counts as reaching the target: a run that ends outside it says it has not converged
TOLERANCE_SPEC = {
    "theta": Num("rad", gt=0, le=math.pi, required=False, default=1e-3),
    "joints": Num("rad or m", gt=0, le=1e3, required=False, default=1e-3),
}

#: a flight under gravity (optional section; absent: zero gravity, as in orbit): the robot leaves
#: the ground with the vertical centre-of-mass speed g duration / 2 and lands duration s later
FLIGHT_SPEC = {
    "duration": Num("s", gt=0, le=100),
    "gravity": Num("m/s^2", ge=0, le=100, required=False, default=9.81),
    # horizontal centre-of-mass speed at take-off (a hop forward: the path is a parabola in the
    # plane, not only in time); a uniform translation, so the turn is unchanged
    "forward_speed": Num("m/s", ge=-100, le=100, required=False, default=0.0),
}

VIDEO_SPEC = {
    "fps": Num("frames/s", gt=0, le=240, required=False, default=30.0, integer=True),
    "width": Num("px", ge=16, le=4096, required=False, default=640, integer=True),
    "height": Num("px", ge=16, le=4096, required=False, default=480, integer=True),
    "speed": Num("x real time", gt=0, le=100, required=False, default=1.0),
}

TOP_SPEC = (
    "scenario",
    "description",
    "system",
    "params",
    "initial",
    "target",
    "gains",
    "schedule",
    "simulation",
    "mujoco",
    "plant",
    "sensors",
    "tolerance",
    "controller",
    "video",
    "mjcf",
    "flight",
)


@dataclass(frozen=True)
class Config:
    """A validated scenario. ``raw`` is the resolved mapping (numbers, no expressions).

    ``notes`` are warnings about the input that do not stop a run (e.g. a schedule key the
    chosen ``schedule.kind`` ignores), each naming its field.
    """

    raw: dict[str, Any]
    notes: tuple[str, ...] = dataclasses.field(default=(), compare=False)

    @property
    def scenario(self) -> str:
        return self.raw["scenario"]

    @property
    def system(self) -> str:
        return self.raw["system"]

    @property
    def coordinates(self) -> tuple[str, ...]:
        return robots.get(self.system).coordinate_names(self.raw.get("mjcf"))

    @property
    def params(self) -> dict[str, float]:
        return dict(self.raw["params"])

    @property
    def gains(self) -> dict[str, float]:
        return dict(self.raw["gains"])

    @property
    def schedule(self) -> dict[str, Any]:
        return dict(self.raw["schedule"])

    @property
    def simulation(self) -> dict[str, Any]:
        return dict(self.raw["simulation"])

    @property
    def mujoco(self) -> dict[str, Any]:
        return dict(self.raw["mujoco"])

    @property
    def video(self) -> dict[str, Any]:
        return dict(self.raw["video"])

    @property
    def tolerance(self) -> dict[str, float]:
        return dict(self.raw["tolerance"])

    @property
    def controller(self) -> dict[str, Any]:
        """``controller:``: its ``kind`` (``vcc`` unless a baseline is asked for) and the
        baselines' keys."""
        return dict(self.raw["controller"])

    @property
    def plant(self) -> dict[str, Any]:
        """The simulated robot's deviations: ``params`` (only those that differ), joint
        damping, armature, friction."""
        return copy.deepcopy(self.raw["plant"])

    @property
    def plant_params(self) -> dict[str, float]:
        """The simulated robot's parameters: ``params`` with ``plant.params`` on top."""
        return {**self.raw["params"], **self.raw["plant"]["params"]}

    @property
    def sensors(self) -> dict[str, Any]:
        return dict(self.raw["sensors"])

    @property
    def flight(self) -> dict[str, float] | None:
        """``flight:`` (duration [s], gravity [m/s^2]) or None: no gravity."""
        f = self.raw.get("flight")
        return None if f is None else dict(f)

    @property
    def takeoff_velocity(self) -> tuple[float, float]:
        """Centre-of-mass velocity at t = 0 [m/s], (along x, up): ``flight.forward_speed`` and
        the vertical speed g duration / 2 that lands ``flight.duration`` s later at the take-off
        height; (0, 0) without ``flight:``."""
        f = self.flight
        if f is None:
            return 0.0, 0.0
        return float(f["forward_speed"]), 0.5 * float(f["gravity"]) * float(f["duration"])

    @property
    def angular_momentum(self) -> float:
        """``initial.angular_momentum`` [kg m^2/s] about the centre of mass (0 if not given)."""
        return float(self.raw["initial"].get("angular_momentum", 0.0))

    def q0(self) -> list[float]:
        return [self.raw["initial"][c] for c in self.coordinates]

    def qr(self) -> list[float]:
        return [self.raw["target"][c] for c in self.coordinates]

    @property
    def whole_turns(self) -> tuple[str, ...]:
        """Angles whose target is taken literally (``target.whole_turns``); the others' targets
        are orientations, the same at every q_r + 2 pi k."""
        return tuple(self.raw["target"].get("whole_turns", ()))

    def to_dict(self) -> dict[str, Any]:
        return copy.deepcopy(self.raw)

    def hash(self) -> str:
        """SHA-256 of the resolved config (canonical JSON), to tell results apart; for a
        ``system: mjcf`` robot, of the config and the content of its MJCF files (the physics
        is theirs: an edited file is another config)."""
        doc: Any = self.raw
        if robots.get(self.system).from_mjcf:
            from .multibody.mjcf import file_digests

            doc = {"config": self.raw, "mjcf_files": file_digests(self)}
        blob = json.dumps(doc, sort_keys=True, separators=(",", ":")).encode()
        return hashlib.sha256(blob).hexdigest()

    def with_overrides(self, overrides: Iterable[str]) -> Config:
        return validate(apply_overrides(self.to_dict(), overrides))


def _param_spec(system: str) -> dict[str, Num]:
    """The ``params:`` fields of a robot: each parameter's unit and range."""
    return {
        p.name: Num(p.unit, gt=p.gt, ge=p.ge, le=p.upper, why=p.why)
        for p in robots.get(system).params
    }


def _coordinate_spec(system: str) -> dict[str, Num]:
    """The ``initial:`` / ``target:`` fields of a robot: each coordinate's unit and lower
    bound (the hopping robot's leg length l >= 0)."""
    return {c.name: Num(c.unit, ge=c.lower, why=c.why) for c in robots.get(system).coordinates}


#: Largest number of output samples T / output_dt (memory of the trajectory).
MAX_SAMPLES = 10_000_000


def validate(raw: Any) -> Config:
    """Check a raw mapping (from YAML) and return the resolved :class:`Config`.

    Every field is checked against its type and range, unknown keys are refused with a "did you
    mean", and the cross-field rules of the paper are applied (see :func:`_check_consistency`).
    ``validate(cfg.to_dict())`` returns ``cfg`` again (a resolved config is a valid raw config).

    Raises
    ------
    ConfigError
        naming the field, the value and the allowed range.
    """
    if raw is None:
        raise ConfigError("the config is empty: expected a mapping of sections (system, ...)")
    if not isinstance(raw, Mapping):
        raise ConfigError(f"the config must be a mapping of sections, got {type(raw).__name__}")
    for key in raw:
        if key not in TOP_SPEC:
            raise ConfigError(
                f"{_show_key(key)}: unknown top-level key{did_you_mean(str(key), TOP_SPEC)}; "
                f"allowed keys: {', '.join(TOP_SPEC)}",
                fields=[str(key)],
            )
    if "system" not in raw:
        raise ConfigError(
            f"system: required field is missing (choose one of {', '.join(robots.names())})",
            fields=["system"],
        )
    system = Choice(robots.names()).check(raw.get("system"), "system")
    robot = robots.get(system)
    _refuse_missing_fields(raw, robot)
    out: dict[str, Any] = {"system": system}
    out["scenario"] = Text(name=True).check(raw.get("scenario", system), "scenario")
    if "description" in raw:
        out["description"] = Text().check(raw["description"], "description")

    if robot.from_mjcf:
        out["mjcf"], coord_spec = _check_mjcf(raw)
    elif "mjcf" in raw:
        raise ConfigError(
            f"mjcf: this section belongs to system: mjcf (here system: {system})", fields=["mjcf"]
        )
    else:
        coord_spec = _coordinate_spec(system)
    out["params"] = _check_section(raw.get("params"), _param_spec(system), "params")
    initial_spec = dict(coord_spec)
    if robot.has_mass:  # a kinematic test system has no momentum
        initial_spec["angular_momentum"] = Num("kg m^2/s", ge=-1e3, le=1e3, required=False)
    out["initial"] = _check_section(raw.get("initial"), initial_spec, "initial")
    angles = tuple(c for c, f in coord_spec.items() if f.unit == "rad")
    target_spec = {**coord_spec, "whole_turns": WholeTurns(angles, tuple(coord_spec), system)}
    out["target"] = _check_section(raw.get("target"), target_spec, "target")
    if not out["target"].get("whole_turns", True):  # false or []: as if absent
        del out["target"]["whole_turns"]
    out["gains"] = _check_section(raw.get("gains"), GAIN_SPEC, "gains")
    out["schedule"] = _check_section(raw.get("schedule"), SCHEDULE_SPEC, "schedule")
    kind = out["schedule"]["kind"]
    reads = ", ".join(sorted(SCHEDULE_KEYS_USED[kind] - {"kind"}))
    notes = [
        f"schedule.{key} = {raw['schedule'][key]!r} is ignored by schedule.kind: {kind} (it "
        f"reads {reads}); remove it, or choose the kind that uses it"
        for key in ignored_schedule_keys(raw.get("schedule"), kind)
    ]
    out["simulation"] = _check_section(raw.get("simulation"), SIMULATION_SPEC, "simulation")
    out["mujoco"] = _check_section(raw.get("mujoco"), MUJOCO_SPEC, "mujoco")
    out["plant"] = _check_plant(raw.get("plant"), system)
    out["sensors"] = _check_section(raw.get("sensors"), SENSOR_SPEC, "sensors")
    out["tolerance"] = _check_section(raw.get("tolerance"), TOLERANCE_SPEC, "tolerance")
    out["controller"] = _check_section(raw.get("controller"), CONTROLLER_SPEC, "controller")
    out["video"] = _check_section(raw.get("video"), VIDEO_SPEC, "video")
    if raw.get("flight") is not None:  # only when given: other configs resolve as before
        if not robot.has_mass:
            allowed = [r.name for r in robots.REGISTRY.values() if r.has_mass]
            raise ConfigError(
                f"flight: system {system} is kinematic (no mass, no gravity); allowed for "
                f"{', '.join(allowed)}",
                fields=["flight"],
            )
        out["flight"] = _check_section(raw.get("flight"), FLIGHT_SPEC, "flight")
        T, dur = out["simulation"]["T"], out["flight"]["duration"]
        if T > dur * (1 + 1e-12):
            raise ConfigError(
                f"simulation.T = {T:g} s is longer than flight.duration = {dur:g} s: the run is "
                "the flight and ends at touchdown; allowed T <= flight.duration",
                fields=["simulation.T", "flight.duration"],
            )

    _check_consistency(out)
    return Config(out, notes=tuple(notes))


def _refuse_missing_fields(raw: Mapping[str, Any], robot: robots.Robot) -> None:
    """Two or more required fields absent: one error naming them all (one alone gets the
    section's own message), so that a config is completed in one edit."""
    missing: list[str] = []

    def absent(section: str, spec: Mapping[str, Any]) -> None:
        sec = raw.get(section)
        if sec is not None and not isinstance(sec, Mapping):
            return  # the section's own check says what it should be
        sec = sec or {}
        for key, f in spec.items():
            if getattr(f, "required", False) and key not in sec:
                unit = f" (allowed {f.describe()})" if isinstance(f, Num) else ""
                missing.append(f"{section}.{key}{unit}")

    if robot.from_mjcf:
        sec = raw.get("mjcf")
        if sec is None:
            missing.append("mjcf (a mapping {path, base, actuated})")
        elif isinstance(sec, Mapping):
            missing += [f"mjcf.{k}" for k in ("path", "base", "actuated") if k not in sec]
        # its coordinates are the file's joints: checked against the file, which names them
        missing += [
            f"{s} (the start and the target: {{<joint>: ..., theta: ...}})"
            for s in ("initial", "target")
            if s not in raw
        ]
    else:
        absent("params", _param_spec(robot.name))
        for section in ("initial", "target"):
            absent(section, _coordinate_spec(robot.name))
    absent("gains", GAIN_SPEC)
    sch = raw.get("schedule")
    kind = sch.get("kind", "fixed") if isinstance(sch, Mapping) else "fixed"
    if kind == "fixed" and (sch is None or (isinstance(sch, Mapping) and "Ts" not in sch)):
        missing.append(f"schedule.Ts (allowed {SCHEDULE_SPEC['Ts'].describe()}; kind: fixed)")
    for section, spec in (("simulation", SIMULATION_SPEC), ("mujoco", MUJOCO_SPEC)):
        absent(section, spec)
    if len(missing) >= 2:
        raise ConfigError(
            f"{len(missing)} required fields are missing: {'; '.join(missing)} (vcc-mj init "
            "NAME writes a config with every required field)",
            fields=[m.split(" ")[0] for m in missing],
        )


def _check_mjcf(raw: Mapping[str, Any]) -> tuple[dict[str, Any], dict[str, Num]]:
    """``mjcf: {path, base, actuated}`` and the coordinate spec of the file's joints (checked
    by :func:`vcc_mj.multibody.mjcf.inspect_mjcf`: MuJoCo is imported only for such configs)."""
    from .multibody.mjcf import inspect_mjcf

    sec = raw.get("mjcf")
    keys = ("path", "base", "actuated")
    if not isinstance(sec, Mapping):
        raise ConfigError(
            "mjcf: required for system: mjcf, a mapping {path: <robot or scene file>, base: "
            "[<x slide>, <y slide>, <hinge>], actuated: [<joint 1>, <joint 2>]}",
            fields=["mjcf"],
        )
    _refuse_unknown_keys(sec, keys, "mjcf")
    for key in keys:
        if key not in sec:
            raise ConfigError(f"mjcf.{key}: required field is missing", fields=[f"mjcf.{key}"])
    out = {
        "path": Text().check(sec["path"], "mjcf.path"),
        "base": list(sec["base"]) if isinstance(sec["base"], list) else sec["base"],
        "actuated": list(sec["actuated"]) if isinstance(sec["actuated"], list) else sec["actuated"],
    }
    if raw.get("params"):
        raise ConfigError(
            "params: a system: mjcf robot takes its masses, inertias and geometry from its MJCF "
            f"file ({out['path']}); remove the params section",
            fields=["params"],
        )
    robot = inspect_mjcf(out["path"], out["base"], out["actuated"])
    spec: dict[str, Num] = {}
    for name, kind, rng in zip(robot.actuated, robot.kinds, robot.ranges, strict=True):
        unit = "rad" if kind == "hinge" else "m"
        lo, hi = rng if rng is not None else (None, None)
        spec[name] = Num(unit, ge=lo, le=hi, why="the joint's range in the MJCF" if rng else "")
    spec["theta"] = Num("rad")
    return out, spec


def _check_plant(raw: Any, system: str) -> dict[str, Any]:
    """``plant:``: the simulated robot's parameters where they differ from ``params`` (which the
    controller keeps), and the actuated joints' damping, armature and friction."""
    raw = {} if raw is None else raw
    if isinstance(raw, Mapping):
        _refuse_unknown_keys(raw, PLANT_SPEC, "plant")
        given, raw = raw.get("params"), {k: v for k, v in raw.items() if k != "params"}
    else:
        given = None
    out = _check_section(raw, {k: v for k, v in PLANT_SPEC.items() if v is not None}, "plant")
    pspec = {k: dataclasses.replace(v, required=False) for k, v in _param_spec(system).items()}
    out["params"] = _check_section(given, pspec, "plant.params")
    return out


def _check_consistency(cfg: dict[str, Any]) -> None:
    """Cross-field rules: the ones the paper states (P1) and the ones physics needs."""
    g = cfg["gains"]
    if g["lambda2"] <= g["lambda1"]:
        # P1: with lambda2 <= lambda1 the stage-1 input (F - F0)/H does not decay; refuse.
        raise ConfigError(
            f"gains.lambda2 = {g['lambda2']:g} must be greater than gains.lambda1 = "
            f"{g['lambda1']:g} (the paper's condition P1, eq. 29/46: otherwise the stage-1 input "
            "grows like exp((lambda1 - lambda2) t) as H -> 0)",
            fields=["gains.lambda2", "gains.lambda1"],
        )
    sch, sim = cfg["schedule"], cfg["simulation"]
    lam2s = sch.get("lambda2_stage1")
    if lam2s is not None and lam2s <= g["lambda1"]:
        raise ConfigError(
            f"schedule.lambda2_stage1 = {lam2s:g} must be greater than gains.lambda1 = "
            f"{g['lambda1']:g} (P1, eq. 29/46)",
            fields=["schedule.lambda2_stage1", "gains.lambda1"],
        )
    if sch["kind"] == "fixed" and "Ts" not in sch:
        raise ConfigError(
            "schedule.Ts: required field is missing (allowed > 0 [s]): schedule.kind: fixed "
            "switches from stage 1 to stage 2 at Ts",
            fields=["schedule.Ts"],
        )
    if "Ts" in sch and sch["Ts"] > sim["T"]:
        raise ConfigError(
            f"schedule.Ts = {sch['Ts']:g} s is beyond simulation.T = {sim['T']:g} s: allowed "
            f"0 < Ts <= T",
            fields=["schedule.Ts", "simulation.T"],
        )
    _check_robust_schedule(sch)
    if sim["output_dt"] > sim["T"]:
        raise ConfigError(
            f"simulation.output_dt = {sim['output_dt']:g} s must be <= simulation.T = "
            f"{sim['T']:g} s",
            fields=["simulation.output_dt", "simulation.T"],
        )
    if sim["T"] / sim["output_dt"] > MAX_SAMPLES:
        raise ConfigError(
            f"simulation.output_dt = {sim['output_dt']:g} s gives T / output_dt = "
            f"{sim['T'] / sim['output_dt']:.3g} samples: allowed at most {MAX_SAMPLES:.0e}, "
            f"i.e. output_dt >= {sim['T'] / MAX_SAMPLES:g} s for simulation.T = {sim['T']:g} s",
            fields=["simulation.output_dt", "simulation.T"],
        )
    mj = cfg["mujoco"]
    steps = 1.0 / (mj["control_rate"] * mj["timestep"])
    if steps < 1 - 1e-9:
        raise ConfigError(
            f"mujoco.control_rate = {mj['control_rate']:g} Hz is faster than the physics: "
            f"allowed control_rate <= 1/timestep = {1 / mj['timestep']:g} Hz",
            fields=["mujoco.control_rate", "mujoco.timestep"],
        )
    if abs(steps - round(steps)) > 1e-6 * steps:
        raise ConfigError(
            f"mujoco.control_rate = {mj['control_rate']:g} Hz: the control period must be a "
            f"whole number of physics steps (mujoco.timestep = {mj['timestep']:g} s), got "
            f"{steps:.6g}; allowed control_rate = 1/(k timestep), e.g. "
            f"{1 / (max(1, round(steps)) * mj['timestep']):g} Hz",
            fields=["mujoco.control_rate", "mujoco.timestep"],
        )
    if mj["setpoint_filter"] > 0 and (mj["ki"] > 0 or mj["feedforward"] != "none"):
        # the integral part and the feed-forward act on u itself, the filtered servo on a
        # lagged u: together they would pull the joint towards two different set points
        raise ConfigError(
            f"mujoco.setpoint_filter = {mj['setpoint_filter']:g} s with mujoco.ki = "
            f"{mj['ki']:g}, mujoco.feedforward = {mj['feedforward']}: allowed a set-point "
            "filter only on the plain velocity servo (ki: 0, feedforward: none), or "
            "setpoint_filter: 0",
            fields=["mujoco.setpoint_filter", "mujoco.ki", "mujoco.feedforward"],
        )
    _check_design(cfg)


def _check_robust_schedule(sch: dict[str, Any]) -> None:
    """The anti-windup tests need a state-switched stage 1, the loops the cycles schedule and the
    joint-speed bound (their N leg is stage 1 with a very fast lambda2, re-timed to u_limit)."""
    if sch["kind"] == "global" and "u_limit" not in sch:
        raise ConfigError(
            "schedule.kind: global needs schedule.u_limit: the planner times its joint legs "
            "by the joint-speed bound [rad/s or m/s]",
            fields=["schedule.kind", "schedule.u_limit"],
        )
    for key in ("N_excursion_max", "F_growth_max"):
        if key in sch and sch["kind"] == "fixed":
            raise ConfigError(
                f"schedule.{key} needs schedule.kind: event or cycles (the fixed schedule "
                "switches at Ts whatever the state)",
                fields=[f"schedule.{key}", "schedule.kind"],
            )
    loop_keys = [k for k in ("loop_size", "loop_max_travel", "loop_shrink") if k in sch]
    if loop_keys:
        key = loop_keys[0]
        if sch["kind"] not in ("cycles", "global"):
            raise ConfigError(
                f"schedule.{key} needs schedule.kind: cycles or global (loops are the cycles "
                "after the first)",
                fields=[f"schedule.{key}", "schedule.kind"],
            )
        if "loop_size" not in sch and sch["kind"] == "cycles":
            raise ConfigError(
                f"schedule.{key} without schedule.loop_size: give the loops' size too",
                fields=[f"schedule.{key}", "schedule.loop_size"],
            )
        if "u_limit" not in sch:
            raise ConfigError(
                "schedule.loop_size needs schedule.u_limit: a loop moves N with stage 1 at a "
                "very fast lambda2, which only the joint-speed bound keeps at a finite speed",
                fields=["schedule.loop_size", "schedule.u_limit"],
            )


def starts_at_target(system: Any, q0: Any, tolerance: Mapping[str, float]) -> bool:
    """Whether q0 is within ``tolerance`` (theta, joints) of the system's target (angles
    wrapped unless taken literally, ``system.errors``): such a run has nothing to do and is
    converged at t = 0."""
    err = np.asarray(system.errors(np.asarray(q0, float)), float)
    return bool(
        abs(err[-1]) <= tolerance["theta"] and np.all(np.abs(err[:-1]) <= tolerance["joints"])
    )


@functools.lru_cache(maxsize=256)
def _design_system(key: tuple, robot: robots.Robot) -> Any:
    """The reduced system of ``key`` = (name, params items, q_r, whole_turns), built once: a
    sweep's points share their parameters and target far more often than not (3,600 points of
    one design: 0.8 s of building the same system), and systems are immutable, shared values."""
    _, params, qr, whole_turns = key
    return robot.reduced_system(dict(params), list(qr)).with_whole_turns(whole_turns)


def _check_design(cfg: dict[str, Any]) -> None:
    """The reduced model's design must exist for these parameters and this target."""
    robot = robots.get(cfg["system"])

    def make_system(c: Config):
        if robot.from_mjcf:  # the reduced model derived from the MJCF file
            from .multibody.reduce import mjcf_system

            return mjcf_system(c).with_whole_turns(c.whole_turns)
        key = (c.system, tuple(c.params.items()), tuple(c.qr()), c.whole_turns)
        return _design_system(key, robot)

    c = Config(cfg)
    pfields = [f"params.{k}" for k in cfg["params"]]
    tfields = [f"target.{k}" for k in cfg["target"]]
    try:
        with np.errstate(all="ignore"):
            system = make_system(c)
    except ConfigError as exc:  # ClosedFormError: alpha <= |beta|
        if robot.from_mjcf:  # names the file's element already
            raise
        values = ", ".join(f"{k} = {v:g}" for k, v in cfg["params"].items())
        raise ConfigError(
            f"params ({values}) with target {c.qr()}: {exc}",
            fields=exc.fields or (*pfields, *tfields),
        ) from None
    if len(system.inputs) != 2:  # more joints: no VCC design (scenario.make_runs: global only)
        return
    with np.errstate(all="ignore"):
        design = {"F0": float(system.F0), "N0": float(system.N0)}
        q0 = np.asarray(c.q0())
        design["F(q0)"] = float(system.F(q0))
    bad = [k for k, v in design.items() if not math.isfinite(v)]
    if bad:
        values = ", ".join(f"{k} = {v:g}" for k, v in cfg["params"].items())
        raise ConfigError(
            f"params ({values}): the VCC design quantities {', '.join(bad)} are not finite for "
            "these parameters (overflow or underflow in the inertias); choose parameters of "
            "ordinary physical size",
            fields=pfields,
        )
    sch = cfg["schedule"]
    if starts_at_target(system, q0, cfg["tolerance"]):
        return  # nothing to do: a converged run at t = 0, whatever H(q0) is
    H0 = float(system.H(q0))
    starts_anywhere = sch["kind"] in ("cycles", "global")
    if abs(H0) <= sch["H_tol"] and not starts_anywhere and not sch.get("depart", False):
        name = system.constrained
        i = system.coordinates.index(name)
        raise ConfigError(
            f"initial.{name} = {float(q0[i]):g}: H(q0) = {H0:.3g} is already at the control "
            f"constraint (|H| <= schedule.H_tol = {sch['H_tol']:g}, target.{name} = "
            f"{float(system.qr[i]):g}): stage 1 (eq. 16) is singular there, since R1 has a zero "
            f"row when H = 0 (P1). Start with |initial.{name} - target.{name}| > "
            f"{sch['H_tol']:g}, or set schedule.depart: true (or use schedule.kind: cycles) to "
            "make the short departure motion the paper suggests first",
            fields=(f"initial.{name}", f"target.{name}", "schedule.depart"),
        )
    if sch.get("depart") and abs(float(system.H(q0))) <= sch["H_tol"]:
        t_dep = math.log(10) / cfg["gains"]["lambda1"]
        Ts = sch.get("Ts", 0.0) if sch["kind"] == "fixed" else 0.0
        if t_dep + Ts > cfg["simulation"]["T"]:
            raise ConfigError(
                f"simulation.T = {cfg['simulation']['T']:g} s is too short: the departure "
                f"motion (schedule.depart, about ln(10)/lambda1 = {t_dep:.3g} s) plus "
                f"schedule.Ts = {Ts:g} s does not fit; allowed T >= "
                f"{t_dep + Ts:.3g} s",
                fields=["simulation.T", "schedule.Ts", "schedule.depart", "gains.lambda1"],
            )


# --------------------------------------------------------------------------------------------
def apply_overrides(raw: dict[str, Any], overrides: Iterable[str]) -> dict[str, Any]:
    """Apply ``KEY.PATH=VALUE`` overrides (VALUE parsed as YAML) to a raw mapping."""
    out = copy.deepcopy(raw)
    for item in overrides:
        if "=" not in item:
            raise ConfigError(f"--set {item!r}: expected KEY.PATH=VALUE, e.g. gains.lambda2=6")
        key, _, text = item.partition("=")
        path = [p for p in key.strip().split(".") if p]
        if not path:
            raise ConfigError(f"--set {item!r}: empty key path")
        try:
            value = yaml.safe_load(text)
        except yaml.YAMLError as exc:
            raise ConfigError(f"--set {item!r}: value is not valid YAML ({exc})") from None
        node = out
        for i, part in enumerate(path[:-1]):
            child = node.get(part) if isinstance(node, dict) else None
            if child is None:
                child = {}
                node[part] = child
            if not isinstance(child, dict):
                raise ConfigError(
                    f"--set {item!r}: {'.'.join(path[: i + 1])} is a value, not a section"
                )
            node = child
        old = node.get(path[-1]) if isinstance(node, dict) else None
        if isinstance(old, dict) and isinstance(value, dict):
            # --set 'initial={psi1: 0}' changes psi1 and keeps the section's other keys
            node[path[-1]] = _merged(old, value)
        else:
            node[path[-1]] = value
    return out


def _merged(base: dict[str, Any], new: Mapping[str, Any]) -> dict[str, Any]:
    out = dict(base)
    for k, v in new.items():
        out[k] = _merged(out[k], v) if isinstance(out.get(k), dict) and isinstance(v, dict) else v
    return out


def bundled_file(package: str, name: str) -> Path:
    """Path of a YAML file shipped as data of ``package`` (``NAME`` or ``NAME.yaml``); it may
    not exist."""
    fname = name if name.endswith(".yaml") else f"{name}.yaml"
    return Path(str(resources.files(package).joinpath(fname)))


def bundled_names(package: str) -> list[str]:
    """The names of the YAML files shipped as data of ``package``."""
    root = resources.files(package)
    return sorted(p.name[:-5] for p in root.iterdir() if p.name.endswith(".yaml"))


def bundled_config(name: str) -> Path:
    """Path of a config shipped with the package (``space_robot`` or ``space_robot.yaml``)."""
    return bundled_file("vcc_mj.assets_configs", name)


def bundled_config_names() -> list[str]:
    return bundled_names("vcc_mj.assets_configs")


class _UniqueKeyLoader(yaml.SafeLoader):
    """SafeLoader that refuses a key given twice (PyYAML would silently keep the last)."""


def _construct_mapping(loader: yaml.SafeLoader, node: yaml.MappingNode, deep: bool = False):
    seen: dict[Any, Any] = {}
    for key_node, _ in node.value:
        key = loader.construct_object(key_node, deep=deep)
        try:
            dup = key in seen
        except TypeError:  # unhashable key: let the base constructor report it
            break
        if dup:
            raise yaml.constructor.ConstructorError(
                "while reading a mapping",
                node.start_mark,
                f"the key {key!r} is given twice",
                key_node.start_mark,
            )
        seen[key] = True
    return loader.construct_mapping(node, deep=deep)


_UniqueKeyLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)


#: PyYAML's context of a problem inside a bracket or a quote, and what opened it
_UNCLOSED = {
    "while parsing a flow mapping": "the '{'",
    "while parsing a flow sequence": "the '['",
    "while scanning a quoted scalar": "the quote",
}


def _yaml_problem(exc: yaml.YAMLError) -> str:
    """One line: where (line, column) and what, without PyYAML's "<unicode string>"."""
    mark = getattr(exc, "problem_mark", None)
    problem = getattr(exc, "problem", None) or str(exc)
    context = getattr(exc, "context", None)
    opened = getattr(exc, "context_mark", None)
    if opened is not None and mark is not None and context in _UNCLOSED:
        # a bracket or quote left open is reported where the parser gave up, often lines
        # later: point at the line that opened it
        return (
            f"line {opened.line + 1}, column {opened.column + 1}: {_UNCLOSED[context]} opened "
            f"here is not closed ({problem} at line {mark.line + 1}, column {mark.column + 1})"
        )
    where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark is not None else ""
    text = f"{where}{context + ', ' if context else ''}{problem}"
    return " ".join(text.replace('"<unicode string>"', "the file").split())


def _json_no_duplicates(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in pairs:
        if k in out:
            raise ValueError(f"the key {k!r} is given twice")
        out[k] = v
    return out


def read_yaml(text: str, source: str = "config") -> Any:
    """Parse YAML text (JSON if ``source`` ends in .json); a parse problem becomes a
    one-line :class:`ConfigError` naming ``source``, the line and the column."""
    if str(source).lower().endswith(".json"):
        try:
            return json.loads(text, object_pairs_hook=_json_no_duplicates)
        except json.JSONDecodeError as exc:
            raise ConfigError(
                f"{source}: not valid JSON: {exc.msg} (line {exc.lineno}, column {exc.colno})"
            ) from None
        except (ValueError, RecursionError) as exc:
            raise ConfigError(f"{source}: not valid JSON: {exc}") from None
    try:
        return yaml.load(text, Loader=_UniqueKeyLoader)  # a SafeLoader subclass
    except yaml.YAMLError as exc:
        raise ConfigError(f"{source}: not valid YAML: {_yaml_problem(exc)}") from None
    except RecursionError:
        raise ConfigError(f"{source}: not valid YAML: nested too deeply") from None


def is_metrics_document(doc: Any) -> bool:
    """A metrics.json written by :func:`vcc_mj.runner.run` (it carries the resolved config)."""
    return (
        isinstance(doc, Mapping)
        and isinstance(doc.get("config"), Mapping)
        and ("config_hash" in doc or "provenance" in doc)
    )


def read_raw_config(path: str | Path) -> tuple[dict[str, Any] | Any, Path, dict[str, Any] | None]:
    """The raw config mapping of a YAML file, a bundled scenario name or a saved metrics.json.

    Returns
    -------
    raw, path, metrics
        the unvalidated mapping, the file it came from, and the metrics document when the file
        was a metrics.json (so that ``vcc-mj run runs/.../metrics.json`` reruns it), else None.
    """
    p = Path(path)
    if not p.exists():
        alt = bundled_config(str(path))
        if alt.exists():
            p = alt
        else:
            names = bundled_config_names()
            hint = did_you_mean(Path(str(path)).stem, names)
            raise ConfigError(
                f"config {str(path)!r}: no such file, and no bundled scenario of that name{hint}; "
                f"bundled: {', '.join(names)}"
            )
    if p.is_dir():
        raise ConfigError(f"config {str(p)!r} is a folder; give a YAML file or a metrics.json")
    try:
        text = p.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{p}: cannot read: {exc}") from None
    doc = read_yaml(text, str(p))
    if is_metrics_document(doc):
        return copy.deepcopy(dict(doc["config"])), p, dict(doc)
    return doc, p, None


def override_is_about(item: str, fields: Iterable[str]) -> bool:
    """Whether the override ``KEY=VALUE`` is, holds or lies inside one of the config
    ``fields`` (dotted names) that an error is about."""
    key = item.partition("=")[0].strip()
    return any(key == f or f.startswith(key + ".") or key.startswith(f + ".") for f in fields)


def _culprits(exc: ConfigError, overrides: list[str]) -> list[str]:
    """The overrides an error is about (all of them if it names none)."""
    return [item for item in overrides if override_is_about(item, exc.fields)] or overrides


def load_config(path: str | Path, overrides: Iterable[str] = ()) -> Config:
    """Read, override and validate a YAML config.

    ``path`` is a file, the name of a bundled config (``vcc-mj run space_robot``), or a
    metrics.json of an earlier run (its ``config`` is rerun). Errors in overrides name the
    override (``--set gains.lambda2=...``).
    """
    raw, p, metrics = read_raw_config(path)
    overrides = list(overrides)
    if isinstance(raw, Mapping) and "scenario" not in raw and metrics is None:
        # a file without a scenario: named after the file (mine.yaml -> mine), not its system
        name = re.sub(r"[^A-Za-z0-9_.-]", "_", p.stem).lstrip("_.-")
        raw = {"scenario": name or "scenario", **raw}
    try:
        base = validate(raw)  # errors here are errors of the file
    except ConfigError as exc:
        where = f"{p} (the config saved in this metrics.json)" if metrics else str(p)
        raise ConfigError(f"{where}: {exc}", fields=exc.fields) from None
    if not overrides:
        return base
    try:
        return base.with_overrides(overrides)
    except ConfigError as exc:
        if str(exc).startswith("--set "):
            raise
        names = " ".join(f"--set {item}" for item in _culprits(exc, overrides))
        raise ConfigError(f"{names}: {exc}", fields=exc.fields) from None
