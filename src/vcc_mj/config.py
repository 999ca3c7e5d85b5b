"""Scenario configuration: YAML loading, dotted overrides, validation.

A config is the single source of truth for a scenario: the robot's parameters (read by the reduced
model *and* applied to the MJCF), the initial and target states, the gains, the stage schedule and
the numerical settings. Everything is validated here, before anything runs, so that a mistake is
reported with the field, the value and the allowed range instead of a NaN ten seconds later.
"""

from __future__ import annotations

import ast
import copy
import difflib
import hashlib
import json
import math
import operator
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import yaml

from .errors import ConfigError

SYSTEMS = ("chained_form", "hopping_robot", "space_robot")

#: Coordinates of q per system, in the order of the paper (actuated first, body angle last).
COORDINATES: dict[str, tuple[str, ...]] = {
    "chained_form": ("q1", "q2", "q3"),
    "hopping_robot": ("l", "psi", "theta"),
    "space_robot": ("psi1", "psi2", "theta"),
}

#: Coordinates that are angles (their errors are wrapped to (-pi, pi]).
ANGLES: dict[str, tuple[str, ...]] = {
    "chained_form": (),
    "hopping_robot": ("psi", "theta"),
    "space_robot": ("psi1", "psi2", "theta"),
}

#: Structural parameters per system with their meaning and unit (paper notation).
PARAMS: dict[str, dict[str, str]] = {
    "chained_form": {},
    "hopping_robot": {
        "M": "body mass [kg]",
        "J": "body moment of inertia about its CG [kg m^2]",
        "r": "waist joint offset from the body CG [m]",
        "m1": "point mass at the lower-leg tip [kg]",
        "m2": "point mass at the upper-leg centre [kg]",
        "d": "half length of the upper leg [m]",
    },
    "space_robot": {
        "M": "body mass [kg]",
        "J": "body moment of inertia about its CG [kg m^2]",
        "r": "arm joint offset from the body CG [m]",
        "m1": "point mass at the tip of arm 1 [kg]",
        "m2": "point mass at the tip of arm 2 [kg]",
        "l1": "length of arm 1 [m]",
        "l2": "length of arm 2 [m]",
    },
}

SCHEDULES = ("fixed", "event", "cycles")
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


def parse_number(value: Any, field: str) -> float:
    """A finite float from a YAML number or an expression such as ``-0.65*pi``."""
    if isinstance(value, bool):
        raise ConfigError(f"{field}: expected a number, got the boolean {value!r}")
    if isinstance(value, int | float):
        out = float(value)
    elif isinstance(value, str):
        try:
            out = _eval_expr(ast.parse(value.strip(), mode="eval").body)
        except (SyntaxError, ValueError, ZeroDivisionError, OverflowError) as exc:
            raise ConfigError(
                f"{field}: cannot read {value!r} as a number ({exc}); write a number or an "
                "expression of pi such as '-0.65*pi'"
            ) from None
    else:
        raise ConfigError(f"{field}: expected a number, got {type(value).__name__} {value!r}")
    if not math.isfinite(out):
        raise ConfigError(f"{field}: must be finite, got {value!r}")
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
        v = parse_number(value, field)
        ok = (
            (self.gt is None or v > self.gt)
            and (self.ge is None or v >= self.ge)
            and (self.lt is None or v < self.lt)
            and (self.le is None or v <= self.le)
        )
        if not ok:
            raise ConfigError(f"{field} = {value!r} is out of range: allowed {self.describe()}")
        if self.integer:
            if v != int(v):
                raise ConfigError(f"{field} = {value!r} must be a whole number")
            return int(v)
        return v


@dataclass(frozen=True)
class Choice:
    choices: tuple[str, ...]
    required: bool = True
    default: str | None = None

    def check(self, value: Any, field: str) -> str:
        if not isinstance(value, str) or value not in self.choices:
            hint = _did_you_mean(str(value), self.choices)
            raise ConfigError(
                f"{field} = {value!r} is not allowed: choose one of {', '.join(self.choices)}{hint}"
            )
        return value


@dataclass(frozen=True)
class Text:
    required: bool = True
    default: str | None = None

    def check(self, value: Any, field: str) -> str:
        if not isinstance(value, str) or not value.strip():
            raise ConfigError(f"{field}: expected a non-empty string, got {value!r}")
        return value


@dataclass(frozen=True)
class Flag:
    required: bool = False
    default: bool = False

    def check(self, value: Any, field: str) -> bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{field}: expected true or false, got {value!r}")
        return value


def _did_you_mean(word: str, options: Iterable[str]) -> str:
    close = difflib.get_close_matches(word, list(options), n=1, cutoff=0.5)
    return f" (did you mean {close[0]!r}?)" if close else ""


def _check_section(
    raw: Any, spec: Mapping[str, Any], section: str, *, allow_missing: bool = False
) -> dict[str, Any]:
    if raw is None:
        raw = {}
    if not isinstance(raw, Mapping):
        raise ConfigError(
            f"{section}: expected a mapping of keys to values, got {type(raw).__name__}"
        )
    for key in raw:
        if key not in spec:
            raise ConfigError(
                f"{section}.{key}: unknown key{_did_you_mean(str(key), spec)}; "
                f"allowed keys: {', '.join(spec) or '(none)'}"
            )
    out: dict[str, Any] = {}
    for key, field_spec in spec.items():
        name = f"{section}.{key}"
        if key in raw:
            out[key] = field_spec.check(raw[key], name)
        elif field_spec.required and not allow_missing:
            extra = f" (allowed {field_spec.describe()})" if isinstance(field_spec, Num) else ""
            raise ConfigError(f"{name}: required field is missing{extra}")
        elif field_spec.default is not None:
            out[key] = field_spec.default
    return out


# --------------------------------------------------------------------------------------------
GAIN_SPEC = {
    "lambda1": Num("1/s", gt=0, le=1e4),
    "lambda2": Num("1/s", gt=0, le=1e4),
    "lambda3": Num("1/s", gt=0, le=1e4),
}

SCHEDULE_SPEC = {
    "kind": Choice(SCHEDULES, required=False, default="fixed"),
    "Ts": Num("s", gt=0),
    # event / cycles schedules (ignored by "fixed")
    "H_tol": Num("same unit as H", gt=0, required=False, default=1e-6),
    "F_tol": Num("rad", gt=0, required=False, default=1e-6),
    "Ts_max": Num("s", gt=0, required=False),
    "theta_tol": Num("rad", gt=0, required=False, default=1e-5),
    "max_cycles": Num("", ge=1, le=100, required=False, default=5, integer=True),
    "departure": Num("same unit as H", gt=0, required=False, default=0.2),
    "lambda2_stage1": Num("1/s", gt=0, required=False),
}

SIMULATION_SPEC = {
    "T": Num("s", gt=0, le=1e4),
    "rtol": Num("", gt=0, lt=1e-2, required=False, default=1e-10),
    "atol": Num("", gt=0, lt=1e-2, required=False, default=1e-12),
    "output_dt": Num("s", gt=0, required=False, default=0.005),
    "singular_threshold": Num("", gt=0, required=False, default=1e-3),
}

MUJOCO_SPEC = {
    "timestep": Num("s", gt=0, le=0.01, required=False, default=1e-4),
    "integrator": Choice(INTEGRATORS, required=False, default="RK4"),
    "control_rate": Num("Hz", gt=0, le=1e6, required=False, default=1000.0),
    "kv": Num("N m s/rad or N s/m", gt=0, required=False, default=200.0),
    "u_max": Num("rad/s or m/s", gt=0, required=False, default=50.0),
    "point_inertia": Num("kg m^2", gt=0, le=1e-3, required=False, default=1e-9),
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
    "video",
)


@dataclass(frozen=True)
class Config:
    """A validated scenario. ``raw`` is the resolved mapping (numbers, no expressions)."""

    raw: dict[str, Any]

    @property
    def scenario(self) -> str:
        return self.raw["scenario"]

    @property
    def system(self) -> str:
        return self.raw["system"]

    @property
    def coordinates(self) -> tuple[str, ...]:
        return COORDINATES[self.system]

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

    def q0(self) -> list[float]:
        return [self.raw["initial"][c] for c in self.coordinates]

    def qr(self) -> list[float]:
        return [self.raw["target"][c] for c in self.coordinates]

    def to_dict(self) -> dict[str, Any]:
        return copy.deepcopy(self.raw)

    def hash(self) -> str:
        """SHA-256 of the resolved config (canonical JSON), to tell results apart."""
        blob = json.dumps(self.raw, sort_keys=True, separators=(",", ":")).encode()
        return hashlib.sha256(blob).hexdigest()

    def with_overrides(self, overrides: Iterable[str]) -> Config:
        return validate(apply_overrides(self.to_dict(), overrides))


def validate(raw: Any) -> Config:
    """Check a raw mapping (from YAML) and return the resolved :class:`Config`.

    Raises
    ------
    ConfigError
        naming the field, the value and the allowed range.
    """
    if not isinstance(raw, Mapping):
        raise ConfigError(f"the config must be a mapping of sections, got {type(raw).__name__}")
    for key in raw:
        if key not in TOP_SPEC:
            raise ConfigError(
                f"{key}: unknown top-level key{_did_you_mean(str(key), TOP_SPEC)}; "
                f"allowed keys: {', '.join(TOP_SPEC)}"
            )
    system = Choice(SYSTEMS).check(raw.get("system"), "system")
    out: dict[str, Any] = {"system": system}
    out["scenario"] = Text().check(raw.get("scenario", system), "scenario")
    if "description" in raw:
        out["description"] = Text().check(raw["description"], "description")

    pspec = {k: Num(unit.split("[")[-1].rstrip("]"), gt=0) for k, unit in PARAMS[system].items()}
    if system == "hopping_robot":
        pspec["r"] = Num("m", ge=0)  # r = 0 is the paper's trivial case h2 = 0
    out["params"] = _check_section(raw.get("params"), pspec, "params")

    coords = COORDINATES[system]
    coord_spec = {c: Num("m" if c == "l" else ("" if c.startswith("q") else "rad")) for c in coords}
    out["initial"] = _check_section(raw.get("initial"), coord_spec, "initial")
    out["target"] = _check_section(raw.get("target"), coord_spec, "target")
    out["gains"] = _check_section(raw.get("gains"), GAIN_SPEC, "gains")
    out["schedule"] = _check_section(raw.get("schedule"), SCHEDULE_SPEC, "schedule")
    out["simulation"] = _check_section(raw.get("simulation"), SIMULATION_SPEC, "simulation")
    out["mujoco"] = _check_section(raw.get("mujoco"), MUJOCO_SPEC, "mujoco")
    out["video"] = _check_section(raw.get("video"), VIDEO_SPEC, "video")

    _check_consistency(out)
    return Config(out)


def _check_consistency(cfg: dict[str, Any]) -> None:
    """Cross-field rules: the ones the paper states (P1) and the ones physics needs."""
    g = cfg["gains"]
    if g["lambda2"] <= g["lambda1"]:
        # P1: with lambda2 <= lambda1 the stage-1 input (F - F0)/H does not decay; refuse.
        raise ConfigError(
            f"gains.lambda2 = {g['lambda2']:g} must be greater than gains.lambda1 = "
            f"{g['lambda1']:g} (the paper's condition P1, eq. 29/46: otherwise the stage-1 input "
            "grows like exp((lambda1 - lambda2) t) as H -> 0)"
        )
    sch, sim = cfg["schedule"], cfg["simulation"]
    if sch["Ts"] > sim["T"]:
        raise ConfigError(
            f"schedule.Ts = {sch['Ts']:g} s is beyond simulation.T = {sim['T']:g} s: allowed "
            f"0 < Ts <= T"
        )
    if sim["output_dt"] > sim["T"]:
        raise ConfigError(
            f"simulation.output_dt = {sim['output_dt']:g} s must be <= simulation.T = "
            f"{sim['T']:g} s"
        )
    mj = cfg["mujoco"]
    if 1.0 / mj["control_rate"] < mj["timestep"] * (1 - 1e-9):
        raise ConfigError(
            f"mujoco.control_rate = {mj['control_rate']:g} Hz is faster than the physics: "
            f"allowed control_rate <= 1/timestep = {1 / mj['timestep']:g} Hz"
        )
    # Physics-level checks (closed form of g, H(q0) != 0, ...) belong to the systems.
    from .systems import make_system  # local import: systems depend on config constants

    make_system(Config(cfg)).check_config(Config(cfg))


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
        node[path[-1]] = value
    return out


def bundled_config(name: str) -> Path:
    """Path of a config shipped with the package (``space_robot`` or ``space_robot.yaml``)."""
    fname = name if name.endswith(".yaml") else f"{name}.yaml"
    return Path(str(resources.files("vcc_mj.assets_configs").joinpath(fname)))


def bundled_config_names() -> list[str]:
    root = resources.files("vcc_mj.assets_configs")
    return sorted(p.name[:-5] for p in root.iterdir() if p.name.endswith(".yaml"))


def load_config(path: str | Path, overrides: Iterable[str] = ()) -> Config:
    """Read, override and validate a YAML config.

    ``path`` is a file, or the name of a bundled config (``vcc-mj run space_robot``).
    Errors in overrides name the override (``--set gains.lambda2=...``).
    """
    p = Path(path)
    if not p.exists():
        alt = bundled_config(str(path))
        if alt.exists():
            p = alt
        else:
            names = bundled_config_names()
            hint = _did_you_mean(Path(str(path)).stem, names)
            raise ConfigError(
                f"config {str(path)!r}: no such file, and no bundled scenario of that name{hint}; "
                f"bundled: {', '.join(names)}"
            )
    try:
        raw = yaml.safe_load(p.read_text())
    except yaml.YAMLError as exc:
        raise ConfigError(f"{p}: not valid YAML: {exc}") from None
    except OSError as exc:
        raise ConfigError(f"{p}: cannot read: {exc}") from None
    overrides = list(overrides)
    base = validate(raw)  # errors here are errors of the file
    if not overrides:
        return base
    try:
        return base.with_overrides(overrides)
    except ConfigError as exc:
        raise ConfigError(f"after --set {' '.join(overrides)}: {exc}") from None
