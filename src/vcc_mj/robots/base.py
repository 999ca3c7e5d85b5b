"""What a robot is to the package: one :class:`Robot` value per robot, in the registry.

A robot owns its vocabulary -- the coordinates of q (names and kinds), its structural
parameters (meaning, unit, bounds), the names of its MJCF elements, the map from its parameters
to the MuJoCo model's fields and its reduced model -- so that the config, the MuJoCo model, the
studies and the environments read these facts from one place (:mod:`vcc_mj.robots`) instead of
comparing robot names. This module imports nothing of the package but the pure core and
:mod:`vcc_mj.errors`, and nothing (MuJoCo included) runs on import.
"""

from __future__ import annotations

import enum
import functools
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..core.systems.base import ReducedSystem

#: a model field: (element kind, element name, attribute), e.g. ("body", "arm1", "mass")
FieldKey = tuple[str, str, str]
#: field -> value; per run, a leading axis of length nsim
Fields = dict[FieldKey, np.ndarray]


class BaseKind(enum.Enum):
    """How the robot's base moves: in a plane (x, y slides and a hinge theta) or in space (a
    free joint, attitude on SO(3): :attr:`Robot.free_base` names its MJCF elements)."""

    PLANAR = "planar"
    SPATIAL = "spatial"


class CoordinateKind(enum.Enum):
    """What a coordinate of q measures: its unit, and whether its errors wrap."""

    ANGLE = "rad"
    LENGTH = "m"
    #: a coordinate without a physical unit (the chained form's)
    PLAIN = ""

    @property
    def unit(self) -> str:
        return self.value


@dataclass(frozen=True)
class Coordinate:
    """One coordinate of q: its name, kind and (if it has one) physical lower bound."""

    name: str
    kind: CoordinateKind
    #: lowest physical value (a length cannot be negative), None if unbounded
    lower: float | None = None
    #: why the bound exists, for the config's error message
    why: str = ""

    @property
    def unit(self) -> str:
        return self.kind.unit


#: Upper bounds of the structural parameters by unit: far beyond any robot, and low enough that
#: the products of eqs. (34), (50), (52) (up to mass^3 length^2) cannot overflow a double.
PARAM_MAX = {"kg": 1e9, "kg m^2": 1e12, "m": 1e4}


@dataclass(frozen=True)
class Param:
    """A structural parameter (paper notation): meaning, unit and allowed range.

    ``gt`` / ``ge`` is the lower bound (strict or not), ``le`` the upper one (by default
    :data:`PARAM_MAX` of the unit).
    """

    name: str
    meaning: str
    unit: str
    gt: float | None = 0.0
    ge: float | None = None
    le: float | None = None
    why: str = ""

    @property
    def upper(self) -> float:
        return PARAM_MAX[self.unit] if self.le is None else self.le

    @property
    def description(self) -> str:
        """``meaning [unit]``, as the parameter tables print it."""
        return f"{self.meaning} [{self.unit}]"


class Spread(enum.Enum):
    """How :func:`parameter_factors` draws plant-over-model ratios."""

    #: each ratio 1 + level U(-1, 1), independently per parameter and run
    UNIFORM = "uniform"
    #: the corners 1 +- level: sign patterns drawn, each pattern once, in the order drawn
    SIGNS = "signs"


def parameter_factors(
    names: Sequence[str],
    rng: np.random.Generator,
    level: float,
    n: int,
    *,
    spread: Spread = Spread.UNIFORM,
    pool: int = 0,
) -> dict[str, np.ndarray]:
    """Plant-over-model ratios of the parameters ``names``: n draws each, shape (n,).

    Parameters
    ----------
    names
        the parameters, in the order their draws are made (a robot's :attr:`Robot.param_names`).
    rng
        the random stream (seeded by the caller: the same seed gives the same ratios).
    level
        relative size of the deviation (0.1: +-10 %).
    n
        draws per parameter.
    spread
        :attr:`Spread.UNIFORM`: parameter after parameter, ``max(n, pool)`` uniform draws of
        which the first n are kept, so that a study of fewer runs is a prefix of a larger one.
        :attr:`Spread.SIGNS`: up to n distinct sign patterns over all parameters (from at most
        4 * 2**len(names) rows drawn), each ratio 1 + level sign.
    pool
        see ``spread``.
    """
    if spread is Spread.UNIFORM:
        m = max(n, pool)
        return {k: 1.0 + level * rng.uniform(-1.0, 1.0, m)[:n] for k in names}
    seen: list[tuple[float, ...]] = []
    for row in rng.choice([-1.0, 1.0], size=(4 * 2 ** len(names), len(names))):
        if tuple(row) not in seen:
            seen.append(tuple(row))
        if len(seen) == n:
            break
    signs = np.array(seen)
    return {k: 1.0 + level * signs[:, j] for j, k in enumerate(names)}


def vec3(x: ArrayLike, y: ArrayLike, z: ArrayLike) -> np.ndarray:
    """(..., 3) from three components of one shape."""
    return np.stack(np.broadcast_arrays(x, y, z), axis=-1)


def assets_root() -> Path:
    """Folder of the shipped robots (``assets/robots`` of the repository): one folder each."""
    return Path(str(resources.files("vcc_mj.assets_robots")))


#: base joints of a planar robot in qpos order: x slide, y slide, hinge (the body angle theta)
PLANAR_BASE_JOINTS = ("base_x", "base_y", "theta")


@dataclass(frozen=True)
class Multibody:
    """The names of a shipped robot's MJCF elements (``assets/robots/<robot>/``) and how the
    config's parameters set its physics and its visual geometry.

    ``field_map(params, point_inertia)`` maps every structural parameter (scalars or arrays of
    one broadcast shape) to ``(kind, name, attr) -> value`` of the mass-carrying fields;
    ``visual_map(fields, size, length_scale)`` gives the massless geometry's fields for one
    model, ``size(geom, scale)`` being the MJCF's size of a geom times ``scale``.
    """

    #: velocity servos, named after the reduced model's inputs, in input order
    actuators: tuple[str, ...]
    #: bodies that carry a point mass (their tiny rotational inertia is mujoco.point_inertia)
    point_bodies: tuple[str, ...]
    field_map: Callable[[Mapping[str, np.ndarray], float], Fields]
    visual_map: Callable[[Mapping[FieldKey, np.ndarray], Callable[..., np.ndarray], float], Fields]
    #: the body whose pos is the joint offset r (the base box's reach scales with it)
    joint_body: str
    #: bodies whose mass positions give the length the visual sizes scale with (their mean)
    length_bodies: tuple[str, ...]
    #: the base box's half-extent towards the joints never drops below this fraction of the
    #: robot's length, so that it stays visible when r = 0
    box_floor: float
    #: the base (floating) body: the robot's body (M, J) of the paper
    base_body: str = "base"
    base_joints: tuple[str, ...] = PLANAR_BASE_JOINTS
    #: a site a camera can follow (the base CG)
    track_site: str = "base_cg"
    #: the base body's box, whose size follows the joint offset r
    base_geom: str = "base_box"
    #: the camera whose height follows the robot's length
    camera: str = "track"


@dataclass(frozen=True)
class FreeBase:
    """The MJCF names of a spatial robot (:attr:`BaseKind.SPATIAL`), whose base body floats
    on a free joint and whose actuated hinges are in its subtree (its reduced model is fitted
    from MuJoCo: :func:`vcc_mj.multibody.spatial.load_spatial`)."""

    #: the free joint of the base body
    joint: str
    #: the actuated hinges, in the order of phi
    actuated: tuple[str, ...]
    #: the velocity servos, one per hinge in the same order
    actuators: tuple[str, ...]
    #: the subtree angular-momentum sensor of the whole robot
    momentum_sensor: str = "angmom"


@dataclass(frozen=True, eq=False)  # one value per robot: equal means identical
class Robot:
    """A robot: its vocabulary and the constructors of its models.

    Attributes
    ----------
    name
        the config's ``system:`` value.
    summary
        one line for listings.
    title
        how messages name it ("the hopping robot").
    coordinates
        q in the paper's order: the actuated joints first, the body angle last (empty for
        :attr:`from_mjcf` robots, whose joints the config names).
    params
        structural parameters (empty where the physics is the MJCF file's).
    system_class
        the hand-derived reduced model (:mod:`vcc_mj.core.systems`), None if derived from MJCF.
    multibody
        the shipped MJCF's names and field maps, None without a shipped multibody model.
    from_mjcf
        the robot is any MJCF file the config names (``mjcf: {path, base, actuated}``); its
        reduced model is fitted from MuJoCo (:mod:`vcc_mj.multibody.reduce`).
    has_mass
        the robot has masses: angular momentum, gravity in flight, a MuJoCo model and servos
        (the chained form is kinematic).
    singular_curves
        stage 1 has singular curves D(q) = 0 to map (the chained form has none: no P2).
    base_kind
        :class:`BaseKind` of the base.
    free_base
        a spatial robot's MJCF names (:class:`FreeBase`); its coordinates are its hinges (the
        attitude is a unit quaternion, not a coordinate of q).
    signal_units
        units of H, F, N and of the non-angle coordinates in the trajectory file.
    baseline_sizes
        the baselines' loop sizes (size1, size2) [joint units] where the config gives none: about
        the joint ranges the paper's starts span; None: the baselines' own defaults.
    joint_box
        ((lo1, hi1), (lo2, hi2)) of the actuated joints that maps of starts scan (a spatial
        robot's come from its MJCF: :meth:`joint_ranges`).
    """

    name: str
    summary: str
    title: str
    coordinates: tuple[Coordinate, ...] = ()
    params: tuple[Param, ...] = ()
    system_class: type[ReducedSystem] | None = None
    multibody: Multibody | None = None
    from_mjcf: bool = False
    has_mass: bool = True
    singular_curves: bool = True
    base_kind: BaseKind = BaseKind.PLANAR
    free_base: FreeBase | None = None
    signal_units: Mapping[str, str] = field(default_factory=dict)
    baseline_sizes: tuple[float, float] | None = None
    joint_box: tuple[tuple[float, float], ...] | None = None

    # ---- vocabulary ---------------------------------------------------------------------------
    def coordinate_names(self, mjcf: Mapping[str, Any] | None = None) -> tuple[str, ...]:
        """Names of q; for a :attr:`from_mjcf` robot the ``mjcf:`` section's actuated joints and
        ``theta``."""
        if self.from_mjcf:
            if mjcf is None:
                raise ValueError(f"{self.name}: the coordinates are the config's mjcf.actuated")
            return (*mjcf["actuated"], "theta")
        return tuple(c.name for c in self.coordinates)

    @property
    def angles(self) -> tuple[str, ...]:
        """Coordinates that are angles (their errors wrap to (-pi, pi])."""
        return tuple(c.name for c in self.coordinates if c.kind is CoordinateKind.ANGLE)

    @property
    def n_joints(self) -> int | None:
        """Number of actuated joints (q minus the base's coordinates); None where the config's
        MJCF says."""
        if self.from_mjcf:
            return None
        # a spatial robot's attitude is a quaternion beside q, not one of its coordinates
        n_base = 1 if self.base_kind is BaseKind.PLANAR else 0
        return len(self.coordinates) - n_base

    @property
    def param_names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.params)

    @property
    def param_descriptions(self) -> dict[str, str]:
        """name -> ``meaning [unit]`` of every parameter."""
        return {p.name: p.description for p in self.params}

    @property
    def has_multibody(self) -> bool:
        """Whether the robot has a MuJoCo model (a shipped MJCF or the config's)."""
        return self.multibody is not None or self.from_mjcf or self.free_base is not None

    def no_multibody(self) -> str:
        """Why the robot has no MuJoCo model, for an error message."""
        if self.has_mass:
            return f"{self.title} has no multibody model"
        return f"{self.title} is a kinematic test system with no multibody model"

    def assets_dir(self) -> Path:
        """The robot's folder: ``<robot>.xml``, ``scene.xml`` and ``README.md``."""
        return assets_root() / self.name

    def robot_path(self) -> Path:
        """The robot's own MJCF file (bodies, joints, actuators, sensors)."""
        return self.assets_dir() / f"{self.name}.xml"

    def scene_path(self) -> Path:
        """The scene MJCF (includes the robot; options, light, backdrop)."""
        return self.assets_dir() / "scene.xml"

    def joint_ranges(self) -> tuple[tuple[float, float], ...]:
        """(lo, hi) of every actuated joint [rad]: a spatial robot's from its MJCF's joint
        ranges (compiled once per file version; an unlimited hinge spans [-pi, pi]), else
        :attr:`joint_box`."""
        if self.free_base is not None:
            path = self.robot_path()
            return _mjcf_ranges(str(path), path.stat().st_mtime_ns, self.free_base.actuated)
        if self.joint_box is None:
            raise ValueError(f"{self.name} has no joint box")
        return self.joint_box

    # ---- models -------------------------------------------------------------------------------
    def reduced_system(self, params: Mapping[str, Any], qr: ArrayLike) -> ReducedSystem:
        """The hand-derived reduced model with its VCC design for the target q_r."""
        if self.system_class is None:
            raise ValueError(
                f"{self.name}: the reduced model is derived from the MJCF file "
                "(vcc_mj.multibody.reduce.mjcf_system)"
            )
        return self.system_class(dict(params), qr)

    def fields(self, params: Mapping[str, ArrayLike], point_inertia: float) -> Fields:
        """The mass-carrying model fields that the parameters set (:attr:`Multibody.field_map`
        of every parameter broadcast to one shape)."""
        if self.multibody is None:
            raise ValueError(f"{self.name} has no shipped multibody model")
        names = self.param_names
        arrays = np.broadcast_arrays(*(np.asarray(params[k], float) for k in names))
        return self.multibody.field_map(dict(zip(names, arrays, strict=True)), point_inertia)

    def randomise(
        self,
        rng: np.random.Generator,
        level: float,
        n: int,
        *,
        spread: Spread = Spread.UNIFORM,
        pool: int = 0,
    ) -> dict[str, np.ndarray]:
        """Plant-over-model ratios of this robot's parameters (:func:`parameter_factors`)."""
        return parameter_factors(self.param_names, rng, level, n, spread=spread, pool=pool)


@functools.cache
def _mjcf_ranges(path: str, stamp: int, joints: tuple[str, ...]) -> tuple[tuple[float, float], ...]:
    import mujoco  # only a spatial robot's ranges need the compiled model

    model = mujoco.MjModel.from_xml_path(path)
    out = []
    for name in joints:
        j = model.joint(name)
        lo, hi = (float(j.range[0]), float(j.range[1])) if j.limited[0] else (-np.pi, np.pi)
        out.append((lo, hi))
    return tuple(out)


__all__ = [
    "PARAM_MAX",
    "PLANAR_BASE_JOINTS",
    "BaseKind",
    "Coordinate",
    "CoordinateKind",
    "FieldKey",
    "Fields",
    "FreeBase",
    "Multibody",
    "Param",
    "Robot",
    "Spread",
    "assets_root",
    "parameter_factors",
    "vec3",
]
