"""Bring your own MJCF: check a planar free-floating robot file and build its MuJoCo plant.

A ``system: mjcf`` config names a robot or scene file and its joints::

    mjcf: {path: robot.xml, base: [x slide, y slide, hinge], actuated: [joint 1, joint 2]}

:func:`inspect_mjcf` checks that the file is a robot VCC can turn -- a planar floating base of
two slides and a hinge on one body, two actuated hinges or slides in its subtree, nothing else
that moves, nothing that exerts an external force or torque (gravity, fluid, contacts with the
world, base damping, limits, actuators on the base, equality constraints) -- and says in one
paragraph which element breaks which rule (:class:`MjcfError`, a :class:`ConfigError`: exit 2,
no traceback). :func:`build_spec` is the plant: the file as it is, with the config's numerical
settings (timestep, integrator), its velocity servos set to ``mujoco.kv`` and ``mujoco.u_max``
(a joint without an actuator gets one, named ``<joint>_dot``), the plant faults of ``plant:``
on the actuated joints, and a ``subtreeangmom`` sensor ``angmom`` on the base if the file has
none. The reduced model is derived from the same file (:mod:`vcc_mj.multibody.reduce`).
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from ..errors import ConfigError, did_you_mean
from ..robots.base import assets_root
from .servo import INTEGRATORS, set_servo
from .source import ModelSource

#: the key of the base hinge among the coordinates, whatever the joint's name
THETA = "theta"
#: tolerance of the planarity checks (axes, positions out of the plane) [1, m]
_PLANAR_TOL = 1e-9

_JOINT_KIND = {
    int(mujoco.mjtJoint.mjJNT_FREE): "free",
    int(mujoco.mjtJoint.mjJNT_BALL): "ball",
    int(mujoco.mjtJoint.mjJNT_SLIDE): "slide",
    int(mujoco.mjtJoint.mjJNT_HINGE): "hinge",
}


class MjcfError(ConfigError):
    """The MJCF is not a robot VCC can turn; the message names the element and the rule."""


@dataclass(frozen=True)
class MjcfRobot:
    """What the package needs to know of a checked robot file.

    Attributes
    ----------
    path
        the file (resolved).
    base
        joint names of the planar base: x slide, y slide, hinge (theta).
    actuated
        names of the actuated joints, two or more (phi1: H fixes it; phi2: the zero dynamics
        N; VCC's stage 1 needs exactly two, the global schedule takes any number).
    kinds
        ``"hinge"`` or ``"slide"`` of each actuated joint.
    ranges
        each actuated joint's range (lo, hi) if it is limited, else None.
    base_body
        the body that carries the base joints (its subtree is the robot).
    actuators
        name of the velocity actuator on each actuated joint, None where one is added.
    has_angmom
        whether the file has a ``subtreeangmom`` sensor ``angmom`` on the base body.
    """

    path: Path
    base: tuple[str, str, str]
    actuated: tuple[str, ...]
    kinds: tuple[str, ...]
    ranges: tuple[tuple[float, float] | None, ...]
    base_body: str
    actuators: tuple[str | None, ...]
    has_angmom: bool
    #: the files' versions the checks were made on (a cache of the reduction is keyed on it)
    stamp: tuple = ()

    @property
    def coordinates(self) -> tuple[str, ...]:
        return (*self.actuated, THETA)

    def actuator_name(self, i: int) -> str:
        """The servo of actuated joint i: the file's, or ``<joint>_dot`` if it is added."""
        return self.actuators[i] or f"{self.actuated[i]}_dot"


# ---- the file -----------------------------------------------------------------------------------
def resolve_path(path: str | Path) -> Path:
    """An existing MJCF file: absolute, relative to the working directory, or a shipped robot
    (``assets/robots/<robot>/...`` also when the package is installed)."""
    try:
        p = Path(path).expanduser()
    except (TypeError, RuntimeError):
        raise MjcfError(
            f"mjcf.path = {path!r}: expected the path of an MJCF file", fields=("mjcf.path",)
        ) from None
    candidates = [p] if p.is_absolute() else [Path.cwd() / p]
    parts = p.parts
    if not p.is_absolute() and len(parts) > 2 and parts[:2] == ("assets", "robots"):
        candidates.append(assets_root().joinpath(*parts[2:]))
    for c in candidates:
        try:
            if c.is_file():
                return c.resolve()
        except (OSError, ValueError):  # a name the file system cannot hold (NUL, too long)
            break
    looked = ", ".join(str(c) for c in candidates)
    raise MjcfError(
        f"mjcf.path = {str(path)!r}: no such file (looked for {looked}); give the robot or scene "
        "MJCF, absolute or relative to the working directory",
        fields=("mjcf.path",),
    )


def load_spec(path: Path) -> mujoco.MjSpec:
    """The MJCF file as an :class:`mujoco.MjSpec`; a parse error is an :class:`MjcfError`
    naming ``mjcf.path``."""
    try:
        return mujoco.MjSpec.from_file(str(path))
    except Exception as exc:  # MuJoCo's parser raises ValueError with the XML position
        text = " ".join(str(exc).split())
        raise MjcfError(
            f"mjcf.path = {str(path)!r}: MuJoCo cannot read the file: {text}", fields=("mjcf.path",)
        ) from None


def compile_spec(spec: mujoco.MjSpec, path: Path) -> mujoco.MjModel:
    """``spec`` compiled; a compiler error is an :class:`MjcfError` naming ``mjcf.path`` (the
    file ``path`` the spec was read from)."""
    try:
        return spec.compile()
    except Exception as exc:
        text = " ".join(str(exc).split())
        raise MjcfError(
            f"mjcf.path = {str(path)!r}: MuJoCo cannot compile the model: {text}",
            fields=("mjcf.path",),
        ) from None


def _name(model: mujoco.MjModel, obj: Any, i: int) -> str:
    return mujoco.mj_id2name(model, obj, i) or f"#{i}"


# ---- the checks ---------------------------------------------------------------------------
def _fail(path: Path, text: str, field: str = "mjcf.path") -> MjcfError:
    return MjcfError(f"{path.name}: {text}", fields=(field,))


def _joint_ids(model: mujoco.MjModel, path: Path, names: Any, key: str, n: int) -> list[int]:
    if not isinstance(names, Sequence) or isinstance(names, str) or len(names) != n:
        raise MjcfError(
            f"mjcf.{key} = {names!r}: expected a list of {n} joint names", fields=(f"mjcf.{key}",)
        )
    joints = [_name(model, mujoco.mjtObj.mjOBJ_JOINT, j) for j in range(model.njnt)]
    free = [j for j in range(model.njnt) if _kind(model, j) == "free"]
    ids = []
    for name in names:
        if key == "base" and free and (not isinstance(name, str) or name not in joints):
            body = _name(model, mujoco.mjtObj.mjOBJ_BODY, int(model.jnt_bodyid[free[0]]))
            raise _fail(
                path,
                f"mjcf.base = {list(names)}: the file's base is a free joint (body {body!r}: "
                "spatial, 6 degrees of freedom), not a planar base; a planar robot's base is "
                'three joints of that body: <joint type="slide" axis="1 0 0"/>, <joint '
                'type="slide" axis="0 1 0"/> and <joint type="hinge" axis="0 0 1"/> in place of '
                "the <freejoint/>, named in mjcf.base",
                "mjcf.base",
            )
        if not isinstance(name, str) or name not in joints:
            raise _fail(
                path,
                f"mjcf.{key} names the joint {name!r}, which the file does not have"
                f"{did_you_mean(str(name), joints)}; its joints: {', '.join(joints) or 'none'}",
                f"mjcf.{key}",
            )
        ids.append(model.joint(name).id)
    if len(set(ids)) != n:
        raise _fail(path, f"mjcf.{key} = {list(names)} names a joint twice", f"mjcf.{key}")
    return ids


def _kind(model: mujoco.MjModel, j: int) -> str:
    return _JOINT_KIND[int(model.jnt_type[j])]


def _check_base(model: mujoco.MjModel, path: Path, base: list[int]) -> int:
    """The base: slide, slide, hinge on one body, a child of the world; returns the body."""
    names = [_name(model, mujoco.mjtObj.mjOBJ_JOINT, j) for j in base]
    roles = (("slide", "x slide"), ("slide", "y slide"), ("hinge", "hinge"))
    for j, (want, what) in zip(base, roles, strict=True):
        if _kind(model, j) != want:
            raise _fail(
                path,
                f"mjcf.base: the joint {names[base.index(j)]!r} is a {_kind(model, j)} joint, but "
                f"the base's {what} must be a {want}: a planar base is [x slide, y slide, hinge] "
                "(a free joint is not a planar base)",
                "mjcf.base",
            )
    bodies = {int(model.jnt_bodyid[j]) for j in base}
    if len(bodies) != 1:
        raise _fail(
            path,
            f"mjcf.base: the joints {names} sit on different bodies; the planar base's two "
            "slides and hinge must all be on the robot's root body",
            "mjcf.base",
        )
    body = bodies.pop()
    if int(model.body_parentid[body]) != 0:
        raise _fail(
            path,
            f"mjcf.base: the body {_name(model, mujoco.mjtObj.mjOBJ_BODY, body)!r} of the base "
            "joints is not a child of the worldbody; the floating base must be the root body",
            "mjcf.base",
        )
    for j, name in zip(base, names, strict=True):
        dof = int(model.jnt_dofadr[j])
        props = {
            "damping": float(model.dof_damping[dof]),
            "armature": float(model.dof_armature[dof]),
            "frictionloss": float(model.dof_frictionloss[dof]),
            "stiffness": float(model.jnt_stiffness[j]),
        }
        bad = {k: v for k, v in props.items() if v != 0.0}
        if bad or model.jnt_limited[j]:
            what = ", ".join(f"{k}={v:g}" for k, v in bad.items()) or (
                f"limited range {model.jnt_range[j].tolist()}"
            )
            raise _fail(
                path,
                f"the base joint {name!r} has {what}: that is a force from the world on the "
                "floating base, which breaks the conservation of angular momentum VCC relies "
                "on; give the base joints no damping, armature, friction, stiffness or limits",
                "mjcf.base",
            )
    return body


def _in_subtree(model: mujoco.MjModel, body: int, root: int) -> bool:
    while body > 0:
        if body == root:
            return True
        body = int(model.body_parentid[body])
    return False


def _check_joints(model: mujoco.MjModel, path: Path, base: list[int], act: list[int], root: int):
    names = [_name(model, mujoco.mjtObj.mjOBJ_JOINT, j) for j in act]
    for j, name in zip(act, names, strict=True):
        if j in base:
            raise _fail(path, f"mjcf.actuated: {name!r} is also a base joint", "mjcf.actuated")
        if _kind(model, j) not in ("hinge", "slide"):
            raise _fail(
                path,
                f"mjcf.actuated: the joint {name!r} is a {_kind(model, j)} joint; an actuated "
                "joint must be a hinge or a slide",
                "mjcf.actuated",
            )
        if not _in_subtree(model, int(model.jnt_bodyid[j]), root):
            raise _fail(
                path,
                f"mjcf.actuated: the joint {name!r} is not in the subtree of the base body "
                f"{_name(model, mujoco.mjtObj.mjOBJ_BODY, root)!r}",
                "mjcf.actuated",
            )
        if name == THETA:
            raise _fail(
                path,
                f"mjcf.actuated: an actuated joint may not be named {THETA!r}: that is the "
                "config's key of the base hinge",
                "mjcf.actuated",
            )
    for j in range(model.njnt):
        if j in base or j in act:
            continue
        name = _name(model, mujoco.mjtObj.mjOBJ_JOINT, j)
        raise _fail(
            path,
            f"the {_kind(model, j)} joint {name!r} is neither a base joint (mjcf.base) nor one "
            f"of the actuated joints (mjcf.actuated = {names}): every joint is either the "
            "base's or actuated, so that no free motion is left; fix the joint (remove it) or "
            "add it to mjcf.actuated",
            "mjcf.actuated",
        )


def _check_world(model: mujoco.MjModel, path: Path, root: int) -> None:
    """Nothing outside the robot may push it: gravity, fluid, world contacts, constraints."""
    g = np.asarray(model.opt.gravity, float)
    if np.any(g != 0.0):
        raise _fail(
            path,
            f"option/@gravity = {' '.join(f'{v:g}' for v in g)}: gravity is on. VCC turns a "
            "robot in free flight, where only the joints change its posture; set "
            '<option gravity="0 0 0"/> in the scene',
        )
    if model.opt.density > 0 or model.opt.viscosity > 0 or np.any(model.opt.wind != 0):
        raise _fail(
            path,
            f"option/@density = {model.opt.density:g}, @viscosity = {model.opt.viscosity:g}, "
            f"@wind = {model.opt.wind.tolist()}: fluid forces act on the robot from outside; "
            "set them to 0",
        )
    if model.neq:
        raise _fail(
            path,
            f"the equality constraint {_name(model, mujoco.mjtObj.mjOBJ_EQUALITY, 0)!r}: "
            "equality constraints are not supported (they couple the robot to the world or "
            "remove its freedom); remove the <equality> section",
        )
    if model.ntendon:
        raise _fail(
            path,
            f"the tendon {_name(model, mujoco.mjtObj.mjOBJ_TENDON, 0)!r}: tendons are not "
            "supported by the reduction; remove the <tendon> section",
        )
    if model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_CONTACT:
        return
    robot = [g for g in range(model.ngeom) if _in_subtree(model, int(model.geom_bodyid[g]), root)]
    other = [g for g in range(model.ngeom) if g not in set(robot)]
    for gr in robot:
        for go in other:
            if (model.geom_contype[gr] & model.geom_conaffinity[go]) or (
                model.geom_contype[go] & model.geom_conaffinity[gr]
            ):
                a = _name(model, mujoco.mjtObj.mjOBJ_GEOM, gr)
                b = _name(model, mujoco.mjtObj.mjOBJ_GEOM, go)
                raise _fail(
                    path,
                    f"the robot's geom {a!r} can collide with the geom {b!r}, which is not part "
                    "of the robot: a contact with the world breaks the conservation of angular "
                    'momentum; give one of them contype="0" conaffinity="0"',
                )


def _check_planar(model: mujoco.MjModel, path: Path, base: list[int], act: list[int]) -> None:
    """Hinge axes along +-z, slide axes in the x-y plane, the base slides independent, at a few
    random postures; bodies stay in their plane."""
    data = mujoco.MjData(model)
    rng = np.random.default_rng(0)
    z0 = None
    for _ in range(4):
        data.qpos[:] = model.qpos0
        for j in (*base, *act):
            data.qpos[model.jnt_qposadr[j]] += rng.uniform(-1.0, 1.0)
        mujoco.mj_kinematics(model, data)
        for j in (*base, *act):
            axis = data.xaxis[j]
            name = _name(model, mujoco.mjtObj.mjOBJ_JOINT, j)
            bad = (
                abs(abs(axis[2]) - 1.0) > _PLANAR_TOL
                if _kind(model, j) == "hinge"
                else abs(axis[2]) > _PLANAR_TOL
            )
            if bad:
                want = "along z" if _kind(model, j) == "hinge" else "in the x-y plane"
                raise _fail(
                    path,
                    f"the {_kind(model, j)} joint {name!r} has the axis "
                    f"{np.round(axis, 6).tolist()} in the world: the robot must move in the x-y "
                    f"plane (hinge axes along z, slide axes in the plane); this axis is not {want}",
                    "mjcf.base" if j in base else "mjcf.actuated",
                )
        for j, want in zip(base[:2], ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0)), strict=True):
            if np.max(np.abs(data.xaxis[j] - want)) > _PLANAR_TOL:
                name = _name(model, mujoco.mjtObj.mjOBJ_JOINT, j)
                raise _fail(
                    path,
                    f"mjcf.base: the base slide {name!r} has the axis "
                    f"{np.round(data.xaxis[j], 6).tolist()}; the base's x slide must move along "
                    "the world's +x axis and its y slide along +y "
                    f'(axis="{" ".join(f"{v:g}" for v in want)}")',
                    "mjcf.base",
                )
        z = data.xipos[1:, 2].copy()
        if z0 is None:
            z0 = z
        elif np.max(np.abs(z - z0)) > 1e-7:
            raise _fail(path, "the bodies leave their planes as the joints move", "mjcf.actuated")


def _check_actuators(
    model: mujoco.MjModel, path: Path, base: list[int], act: list[int]
) -> list[str | None]:
    """Each actuated joint: no actuator (one is added) or one velocity servo; nothing else."""
    found: list[str | None] = [None] * len(act)
    for a in range(model.nu):
        name = _name(model, mujoco.mjtObj.mjOBJ_ACTUATOR, a)
        j = int(model.actuator_trnid[a, 0])
        if int(model.actuator_trntype[a]) != int(mujoco.mjtTrn.mjTRN_JOINT) or j not in act:
            target = (
                f"the joint {_name(model, mujoco.mjtObj.mjOBJ_JOINT, j)!r}"
                if int(model.actuator_trntype[a]) == int(mujoco.mjtTrn.mjTRN_JOINT)
                else "something other than a joint"
            )
            where = "a base joint: a thruster on the floating base" if j in base else target
            raise _fail(
                path,
                f"the actuator {name!r} drives {where}; only the two actuated joints may carry "
                "actuators (one velocity servo each); remove it",
                "mjcf.actuated",
            )
        i = act.index(j)
        jname = _name(model, mujoco.mjtObj.mjOBJ_JOINT, j)
        if found[i] is not None:
            raise _fail(
                path,
                f"the joint {jname!r} has two actuators, {found[i]!r} and {name!r}; give it one "
                "velocity servo (or none: one is added)",
                "mjcf.actuated",
            )
        gain, bias = model.actuator_gainprm[a], model.actuator_biasprm[a]
        velocity = (
            int(model.actuator_gaintype[a]) == int(mujoco.mjtGain.mjGAIN_FIXED)
            and int(model.actuator_biastype[a]) == int(mujoco.mjtBias.mjBIAS_AFFINE)
            and int(model.actuator_dyntype[a]) == int(mujoco.mjtDyn.mjDYN_NONE)
            and bias[0] == 0.0
            and bias[1] == 0.0
            and bias[2] == -gain[0]
            and model.actuator_gear[a, 0] == 1.0
        )
        if not velocity:
            raise _fail(
                path,
                f"the actuator {name!r} on the joint {jname!r} is not a velocity servo "
                "(<velocity joint=... kv=.../> with gear 1): VCC commands joint speeds; make it "
                "a <velocity> actuator, or remove it and one is added",
                "mjcf.actuated",
            )
        found[i] = name
    return found


def _check_angmom(model: mujoco.MjModel, path: Path, root: int) -> bool:
    sid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, "angmom")
    if sid < 0:
        return False
    ok = (
        int(model.sensor_type[sid]) == int(mujoco.mjtSensor.mjSENS_SUBTREEANGMOM)
        and int(model.sensor_objid[sid]) == root
    )
    if not ok:
        raise _fail(
            path,
            "the sensor 'angmom' is not a subtreeangmom sensor of the base body; the package "
            "reads the robot's angular momentum from a sensor of that name: rename yours",
        )
    return True


@functools.lru_cache(maxsize=16)
def _inspect(path: Path, stamp: tuple, base: tuple, actuated: tuple) -> MjcfRobot:
    spec = load_spec(path)
    model = compile_spec(spec, path)
    b = _joint_ids(model, path, list(base), "base", 3)
    a = _joint_ids(model, path, list(actuated), "actuated", len(actuated))
    root = _check_base(model, path, b)
    _check_joints(model, path, b, a, root)
    _check_world(model, path, root)
    _check_planar(model, path, b, a)
    actuators = _check_actuators(model, path, b, a)
    has_angmom = _check_angmom(model, path, root)
    if model.body_subtreemass[root] <= 0:
        raise _fail(path, "the robot has no mass")
    ranges = tuple(
        (float(model.jnt_range[j, 0]), float(model.jnt_range[j, 1]))
        if model.jnt_limited[j]
        else None
        for j in a
    )
    return MjcfRobot(
        path=path,
        base=tuple(base),
        actuated=tuple(actuated),
        kinds=tuple(_kind(model, j) for j in a),  # type: ignore[arg-type]
        ranges=ranges,  # type: ignore[arg-type]
        base_body=_name(model, mujoco.mjtObj.mjOBJ_BODY, root),
        actuators=tuple(actuators),  # type: ignore[arg-type]
        has_angmom=has_angmom,
        stamp=stamp,
    )


def inspect_mjcf(path: str | Path, base: Sequence[str], actuated: Sequence[str]) -> MjcfRobot:
    """Check a robot file against the rules of the module docstring.

    Raises
    ------
    MjcfError
        naming the element (joint, actuator, geom, option) and what is wrong with it.
    """
    p = resolve_path(path)
    for key, names, n in (("base", base, 3), ("actuated", actuated, 2)):
        if (
            not isinstance(names, Sequence)
            or isinstance(names, str)
            or len(names) < n
            or (key == "base" and len(names) != n)
            or not all(isinstance(x, str) for x in names)
        ):
            many = f"{n}" if key == "base" else f"at least {n}"
            raise MjcfError(
                f"mjcf.{key} = {names!r}: expected a list of {many} joint names",
                fields=(f"mjcf.{key}",),
            )
    return _inspect(p, _stamp(p), tuple(base), tuple(actuated))


def _stamp(path: Path) -> tuple:
    """What the cached checks depend on: every MJCF file beside the file or below its folder
    (a scene includes the robot file), by name, modification time and size."""
    files = sorted({path, *path.parent.rglob("*.xml")})
    out = []
    for f in files:
        try:
            st = f.stat()
        except OSError:
            continue
        out.append((str(f), st.st_mtime_ns, st.st_size))
    return tuple(out)


def robot_of(cfg: ModelSource) -> MjcfRobot:
    """The checked robot of a ``system: mjcf`` config."""
    m = cfg.raw["mjcf"]
    return inspect_mjcf(m["path"], m["base"], m["actuated"])


def file_digests(cfg: ModelSource) -> dict[str, str]:
    """SHA-256 of the MJCF file of a ``system: mjcf`` config, of every file it includes and of
    every asset file it names, by path relative to its folder
    (:func:`vcc_mj.provenance.mjcf_digests`)."""
    from ..provenance import mjcf_digests

    return mjcf_digests(resolve_path(cfg.raw["mjcf"]["path"]))


# ---- the plant ----------------------------------------------------------------------------
def build_spec(cfg: ModelSource) -> mujoco.MjSpec:
    """The plant of a ``system: mjcf`` config: the file with the config's numerical settings.

    Timestep and integrator from ``mujoco:``; every actuated joint's velocity servo (the file's,
    or one added as ``<joint>_dot``) with gain ``mujoco.kv``, ctrlrange +-``mujoco.u_max`` and
    integral part ``mujoco.ki``;
    ``plant.joint_damping``, ``armature``, ``friction`` added to the actuated joints' own; an
    ``angmom`` sensor if the file has none. Masses, inertias and geometry are the file's.
    """
    robot = robot_of(cfg)
    mj, plant = cfg.sections.mujoco, cfg.sections.plant
    spec = load_spec(robot.path)
    spec.modelname = cfg.scenario
    spec.option.timestep = mj.timestep
    spec.option.integrator = INTEGRATORS[mj.integrator]
    for i, joint in enumerate(robot.actuated):
        if robot.actuators[i] is None:
            act = spec.add_actuator(name=robot.actuator_name(i), target=joint)
            act.trntype = mujoco.mjtTrn.mjTRN_JOINT
        else:
            act = spec.actuator(robot.actuators[i])
        set_servo(spec, act, mj)
        # the plant faults add to the file's own joint properties
        j = spec.joint(joint)
        damping = np.array(j.damping, float).reshape(-1)
        damping[0] += plant.joint_damping
        j.damping = damping
        j.armature = float(j.armature) + plant.armature
        j.frictionloss = float(j.frictionloss) + plant.friction
    if not robot.has_angmom:
        spec.add_sensor(
            name="angmom",
            type=mujoco.mjtSensor.mjSENS_SUBTREEANGMOM,
            objtype=mujoco.mjtObj.mjOBJ_BODY,
            objname=robot.base_body,
        )
    return spec


def build_model(cfg: ModelSource) -> mujoco.MjModel:
    """Compiled plant of a ``system: mjcf`` config (:func:`build_spec`)."""
    robot = robot_of(cfg)
    return compile_spec(build_spec(cfg), robot.path)


__all__ = [
    "THETA",
    "MjcfError",
    "MjcfRobot",
    "build_model",
    "build_spec",
    "compile_spec",
    "file_digests",
    "inspect_mjcf",
    "load_spec",
    "resolve_path",
    "robot_of",
]
