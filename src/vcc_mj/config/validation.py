"""Validation of a raw config into a :class:`Config`, with the physics checks that refuse a
scenario before it runs (design conditions, the schedule's consistency)."""

from __future__ import annotations

import copy
import dataclasses
import functools
import hashlib
import json
import math
from collections.abc import Container, Iterable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from .. import robots
from ..errors import ConfigError
from ..sections import Sections
from .gait import check_gait_config
from .overrides import apply_overrides
from .schema import Choice, Num, Text, WholeTurns, check_section, refuse_unknown_keys
from .specs import (
    CONTROLLER_SPEC,
    FLIGHT_SPEC,
    GAIN_SPEC,
    MUJOCO_SPEC,
    PLANT_SPEC,
    SCHEDULE_KEYS_USED,
    SCHEDULE_SPEC,
    SENSOR_SPEC,
    SIMULATION_SPEC,
    TOLERANCE_SPEC,
    TOP_SPEC,
    VIDEO_SPEC,
    ignored_schedule_keys,
)


@dataclass(frozen=True)
class Config:
    """A validated scenario. ``raw`` is the resolved mapping (numbers, no expressions).

    ``notes`` are warnings about the input that do not stop a run (e.g. a schedule key the
    chosen ``schedule.kind`` ignores), each naming its field.
    """

    raw: dict[str, Any]
    notes: tuple[str, ...] = dataclasses.field(default=(), compare=False)

    @functools.cached_property
    def sections(self) -> Sections:
        """The typed sections (simulation, mujoco, tolerance, plant, sensors, flight), made once
        from the validated mapping: what the layers below the config read."""
        return Sections.of(self.raw)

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
    def gait(self) -> dict[str, Any] | None:
        """``gait:`` (hops, per-hop commands, ground, gravity) or None: a VCC posture run."""
        g = self.raw.get("gait")
        return None if g is None else copy.deepcopy(g)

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
            from ..multibody.mjcf import file_digests

            doc = {"config": self.raw, "mjcf_files": file_digests(self)}
        blob = json.dumps(doc, sort_keys=True, separators=(",", ":")).encode()
        return hashlib.sha256(blob).hexdigest()

    def with_overrides(self, overrides: Iterable[str]) -> Config:
        return validate(apply_overrides(self.to_dict(), overrides))


def _param_spec(system: str) -> dict[str, Num]:
    """The ``params:`` fields of a robot: each parameter's unit and range (not to be edited:
    the dict is the robot's, made once)."""
    return _param_spec_of(robots.get(system))


def _coordinate_spec(system: str) -> dict[str, Num]:
    """The ``initial:`` / ``target:`` fields of a robot: each coordinate's unit and lower
    bound (the hopping robot's leg length l >= 0; not to be edited, as :func:`_param_spec`)."""
    return _coordinate_spec_of(robots.get(system))


# by the robot itself (robots compare by identity): a robot put in the registry in place of
# another gets specs of its own
@functools.lru_cache(maxsize=64)
def _param_spec_of(robot: robots.Robot) -> dict[str, Num]:
    return {p.name: Num(p.unit, gt=p.gt, ge=p.ge, le=p.upper, why=p.why) for p in robot.params}


@functools.lru_cache(maxsize=64)
def _coordinate_spec_of(robot: robots.Robot) -> dict[str, Num]:
    return {c.name: Num(c.unit, ge=c.lower, why=c.why) for c in robot.coordinates}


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
    return _resolve(raw, None)


#: top-level keys that change how every section is read (the robot, its joints): a variant
#: that changes one of them is validated from scratch
_WHOLE_CONFIG_KEYS = frozenset({"system", "mjcf"})


def validate_variant(base: Config, raw: Any, changed: Iterable[str]) -> Config:
    """``validate(raw)`` -- the same :class:`Config`, or the same :class:`ConfigError` -- for a
    raw config equal to the one ``base`` was validated from except in the top-level sections
    ``changed``.

    The sections not in ``changed`` are taken from ``base`` as it resolved them (their checks
    read only their own section and the robot, which are the same); the changed sections, the
    top-level keys, the missing fields and every cross-field rule (:func:`_check_consistency`,
    the design at the point's start) are checked as :func:`validate` checks them. A sweep's
    points differ from its base in a key or two: its 3,600 points took 1.1 s to validate in
    full, most of it re-checking sections no point changes.

    Parameters
    ----------
    base
        the validated config of the raw mapping the variant was made from.
    raw
        the variant (the caller's promise: equal to ``base``'s raw mapping outside ``changed``).
    changed
        the top-level keys in which ``raw`` may differ (e.g. ``{"initial"}``).
    """
    changed = set(changed)
    if (
        not isinstance(raw, Mapping)
        or changed & _WHOLE_CONFIG_KEYS
        or raw.get("system") != base.system
        or robots.get(base.system).from_mjcf
    ):
        return validate(raw)
    reuse = {k: v for k, v in base.raw.items() if k not in changed}
    return _resolve(raw, (reuse, base.notes))


def _resolve(raw: Any, reuse: tuple[dict[str, Any], tuple[str, ...]] | None) -> Config:
    """:func:`validate`, taking the sections in ``reuse[0]`` as resolved already (and the
    schedule's notes from ``reuse[1]`` with the schedule): see :func:`validate_variant`."""
    done, done_notes = reuse if reuse is not None else ({}, ())

    def section(name: str, check: Any) -> Any:
        return done[name] if name in done else check()

    if raw is None:
        raise ConfigError("the config is empty: expected a mapping of sections (system, ...)")
    if not isinstance(raw, Mapping):
        raise ConfigError(f"the config must be a mapping of sections, got {type(raw).__name__}")
    if _is_spatial(raw.get("system")):  # attitudes on SO(3): sections of their own
        from .spatial import resolve_spatial

        return Config(resolve_spatial(raw))
    refuse_unknown_keys(raw, TOP_SPEC, "", kind="top-level key")
    if "system" not in raw:
        raise ConfigError(
            f"system: required field is missing (choose one of {', '.join(robots.names())})",
            fields=["system"],
        )
    system = Choice(robots.names()).check(raw.get("system"), "system")
    if "gait" in raw:  # a hopping gait: its own sections (vcc_mj.config.gait)
        return Config(check_gait_config(raw, system, _param_spec(system)))
    robot = robots.get(system)
    _refuse_missing_fields(raw, robot, done)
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
    out["params"] = section(
        "params", lambda: check_section(raw.get("params"), _param_spec(system), "params")
    )

    def initial() -> dict[str, Any]:
        initial_spec = dict(coord_spec)
        if robot.has_mass:  # a kinematic test system has no momentum
            initial_spec["angular_momentum"] = Num("kg m^2/s", ge=-1e3, le=1e3, required=False)
        return check_section(raw.get("initial"), initial_spec, "initial")

    def target() -> dict[str, Any]:
        angles = tuple(c for c, f in coord_spec.items() if f.unit == "rad")
        target_spec = {**coord_spec, "whole_turns": WholeTurns(angles, tuple(coord_spec), system)}
        out = check_section(raw.get("target"), target_spec, "target")
        if not out.get("whole_turns", True):  # false or []: as if absent
            del out["whole_turns"]
        return out

    out["initial"] = section("initial", initial)
    out["target"] = section("target", target)
    out["gains"] = section("gains", lambda: check_section(raw.get("gains"), GAIN_SPEC, "gains"))
    out["schedule"] = section(
        "schedule", lambda: check_section(raw.get("schedule"), SCHEDULE_SPEC, "schedule")
    )
    kind = out["schedule"]["kind"]
    reads = ", ".join(sorted(SCHEDULE_KEYS_USED[kind] - {"kind"}))
    notes = (
        list(done_notes)
        if "schedule" in done
        else [
            f"schedule.{key} = {raw['schedule'][key]!r} is ignored by schedule.kind: {kind} (it "
            f"reads {reads}); remove it, or choose the kind that uses it"
            for key in ignored_schedule_keys(raw.get("schedule"), kind)
        ]
    )
    for name, spec in (
        ("simulation", SIMULATION_SPEC),
        ("mujoco", MUJOCO_SPEC),
        ("plant", None),
        ("sensors", SENSOR_SPEC),
        ("tolerance", TOLERANCE_SPEC),
        ("controller", CONTROLLER_SPEC),
        ("video", VIDEO_SPEC),
    ):
        if spec is None:
            out[name] = section(name, lambda: _check_plant(raw.get("plant"), system))
        else:
            out[name] = section(name, lambda n=name, s=spec: check_section(raw.get(n), s, n))
    if raw.get("flight") is not None:  # only when given: other configs resolve as before
        if not robot.has_mass:
            allowed = [r.name for r in robots.REGISTRY.values() if r.has_mass]
            raise ConfigError(
                f"flight: system {system} is kinematic (no mass, no gravity); allowed for "
                f"{', '.join(allowed)}",
                fields=["flight"],
            )
        out["flight"] = section(
            "flight", lambda: check_section(raw.get("flight"), FLIGHT_SPEC, "flight")
        )
        T, dur = out["simulation"]["T"], out["flight"]["duration"]
        if T > dur * (1 + 1e-12):
            raise ConfigError(
                f"simulation.T = {T:g} s is longer than flight.duration = {dur:g} s: the run is "
                "the flight and ends at touchdown; allowed T <= flight.duration",
                fields=["simulation.T", "flight.duration"],
            )

    _check_consistency(out)
    return Config(out, notes=tuple(notes))


def _is_spatial(system: Any) -> bool:
    """Whether ``system`` names a registered robot with a spatial base (a free joint)."""
    return (
        isinstance(system, str)
        and system in robots.REGISTRY
        and robots.get(system).base_kind is robots.BaseKind.SPATIAL
    )


def _refuse_missing_fields(
    raw: Mapping[str, Any], robot: robots.Robot, resolved: Container[str] = ()
) -> None:
    """Two or more required fields absent: one error naming them all (one alone gets the
    section's own message), so that a config is completed in one edit. The sections in
    ``resolved`` are a validated base's (:func:`validate_variant`): none of their fields is
    missing."""
    missing: list[str] = []

    def absent(section: str, spec: Mapping[str, Any]) -> None:
        if section in resolved:
            return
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
    no_Ts = sch is None or (isinstance(sch, Mapping) and "Ts" not in sch)
    if "schedule" not in resolved and kind == "fixed" and no_Ts:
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
    from ..multibody.mjcf import inspect_mjcf

    sec = raw.get("mjcf")
    keys = ("path", "base", "actuated")
    if not isinstance(sec, Mapping):
        raise ConfigError(
            "mjcf: required for system: mjcf, a mapping {path: <robot or scene file>, base: "
            "[<x slide>, <y slide>, <hinge>], actuated: [<joint 1>, <joint 2>]}",
            fields=["mjcf"],
        )
    refuse_unknown_keys(sec, keys, "mjcf")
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
        refuse_unknown_keys(raw, PLANT_SPEC, "plant")
        given, raw = raw.get("params"), {k: v for k, v in raw.items() if k != "params"}
    else:
        given = None
    out = check_section(raw, {k: v for k, v in PLANT_SPEC.items() if v is not None}, "plant")
    pspec = {k: dataclasses.replace(v, required=False) for k, v in _param_spec(system).items()}
    out["params"] = check_section(given, pspec, "plant.params")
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
            from ..multibody.reduce import mjcf_system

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
