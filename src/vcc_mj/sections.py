"""Typed sections of a validated config: what the layers below the config read, with units.

The config (:mod:`vcc_mj.config`) checks every section against its schema once, at the edge;
:attr:`vcc_mj.config.Config.sections` then gives these frozen values, so that the model
builder, the plants and the environments read ``sections.mujoco.kv`` (a float in known units)
rather than looking a string up in a mapping. Each field's meaning and unit is its comment.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, TypeVar

_S = TypeVar("_S", bound="Section")
#: the field types of the sections, by their annotation
_CASTS = {"float": float, "int": int, "str": str}


class Section:
    """A typed section: made from its validated mapping (every field present by then)."""

    @classmethod
    def of(cls: type[_S], section: Mapping[str, Any]) -> _S:
        fields = dataclasses.fields(cls)  # type: ignore[arg-type]
        return cls(**{f.name: _CASTS[str(f.type)](section[f.name]) for f in fields})


@dataclass(frozen=True)
class SimulationSettings(Section):
    """``simulation:`` -- the run's length and the reference integrator."""

    T: float  # the run's length [s]
    rtol: float  # DOP853's relative tolerance (reference plant)
    atol: float  # DOP853's absolute tolerance (reference plant)
    output_dt: float  # sampling period of the trajectory [s]
    singular_threshold: float  # stop when the normalised P2 margin falls below this (<= 1)


@dataclass(frozen=True)
class MujocoSettings(Section):
    """``mujoco:`` -- the multibody simulation and the joints' velocity servos."""

    timestep: float  # physics step [s]
    integrator: str  # MuJoCo's integrator by name (RK4, implicitfast, Euler, ...)
    control_rate: float  # control instants per second [Hz]
    kv: float  # velocity-servo gain [N m s/rad or N s/m]
    ki: float  # the servos' integral gain [N m/rad or N/m]; 0: none
    feedforward: str  # the servos' computed-torque feed-forward: none, backward, predict
    u_max: float  # bound of the servos' set points (actuator ctrlrange) [rad/s or m/s]
    setpoint_filter: float  # time constant of a low-pass before the plain servo [s]; 0: none
    point_inertia: float  # rotational inertia of a point-mass body [kg m^2]


@dataclass(frozen=True)
class ToleranceSettings(Section):
    """``tolerance:`` -- what counts as reaching the target."""

    theta: float  # body angle [rad]
    joints: float  # every actuated joint [rad or m]


@dataclass(frozen=True)
class PlantDeviations(Section):
    """``plant:`` without its ``params`` -- the simulated robot's joints beyond the model."""

    joint_damping: float  # viscous damping on the actuated joints [N m s/rad or N s/m]
    armature: float  # rotor inertia on the actuated joints [kg m^2 or kg]
    friction: float  # dry friction on the actuated joints [N m or N]


@dataclass(frozen=True)
class SensorSettings(Section):
    """``sensors:`` -- what the controller reads: every coordinate plus Gaussian noise."""

    noise_std: float  # standard deviation of the noise [rad or m]; 0: exact read-outs
    seed: int  # seed of the noise's generator


@dataclass(frozen=True)
class FlightSettings(Section):
    """``flight:`` -- a flight under gravity from take-off to touchdown."""

    duration: float  # from take-off to touchdown [s]
    gravity: float  # [m/s^2]
    forward_speed: float  # horizontal centre-of-mass speed at take-off [m/s]


@dataclass(frozen=True)
class Sections:
    """Every typed section of one validated config."""

    simulation: SimulationSettings
    mujoco: MujocoSettings
    tolerance: ToleranceSettings
    plant: PlantDeviations
    sensors: SensorSettings
    flight: FlightSettings | None  # None: no gravity (in orbit)

    @classmethod
    def of(cls, raw: Mapping[str, Any]) -> Sections:
        """From the validated sections of a config (``Config.raw``)."""
        flight = raw.get("flight")
        return cls(
            simulation=SimulationSettings.of(raw["simulation"]),
            mujoco=MujocoSettings.of(raw["mujoco"]),
            tolerance=ToleranceSettings.of(raw["tolerance"]),
            plant=PlantDeviations.of(raw["plant"]),
            sensors=SensorSettings.of(raw["sensors"]),
            flight=None if flight is None else FlightSettings.of(flight),
        )


__all__ = [
    "FlightSettings",
    "MujocoSettings",
    "PlantDeviations",
    "Section",
    "Sections",
    "SensorSettings",
    "SimulationSettings",
    "ToleranceSettings",
]
