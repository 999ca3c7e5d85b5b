"""The one path from the paper's parameters to the MuJoCo model's physical fields.

The MJCF files in ``assets/robots/`` are the robots as MuJoCo reads them, with the paper's values.
A config (or a parameter sweep) changes exactly the fields that the paper's parameters set --
body masses, inertias, mass positions and joint offsets -- and nothing else:

* :func:`physical_fields` maps the parameters (scalars, or arrays with one value per run) onto
  those fields, keyed ``(kind, name, attr)`` as in ``model.body(name).mass``, through the robot's
  own map (``field_map`` of its module in :mod:`vcc_mj.robots`, the only place that knows which
  parameter sits where in the MJCF; the robots' ``README.md`` tables list it for readers).
* :func:`apply_fields` writes such fields into an :class:`mujoco.MjSpec` (compiled afterwards, as
  :func:`vcc_mj.multibody.model.build_model` does), a compiled :class:`mujoco.MjModel` (then
  ``mj_setConst``) or a :class:`mujoco.batch.Batch` (per-run values, then ``set_const()``), so a
  single model and every run of a batch get their physics from the same function.
* :func:`apply_batch_params` is the batch's entry point: base parameters and per-run overrides.
* :func:`visual_fields` derives the massless visual geometry from the physical fields: capsule
  ends, mass spheres and tip sites sit where the physics puts the joints and masses, and the sizes
  are the MJCF's own, scaled with the robot's lengths. The MJCF is the only table of sizes.
* :func:`read_fields` reads fields back from any of the three targets (tests compare with it).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import Any

import mujoco
import numpy as np
from mujoco.batch import Batch
from numpy.typing import ArrayLike

from .. import robots
from ..core.systems.base import per_run
from ..errors import ConfigError
from ..robots.base import FieldKey, Fields, Multibody

Target = mujoco.MjSpec | mujoco.MjModel | Batch


def shipped_systems() -> tuple[str, ...]:
    """The robots with a shipped, parameterised multibody model (``assets/robots/<robot>/``)."""
    return tuple(r.name for r in robots.REGISTRY.values() if r.multibody is not None)


def check_system(system: str) -> str:
    """``system`` if it has a shipped multibody model, else ConfigError."""
    if system not in robots.REGISTRY or robots.get(system).multibody is None:
        raise ConfigError(
            f"system = {system!r} has no multibody model: choose one of "
            f"{', '.join(shipped_systems())}"
        )
    return system


def multibody_of(system: str) -> Multibody:
    """The MJCF names and field maps of a robot with a shipped multibody model."""
    mb = robots.get(check_system(system)).multibody
    assert mb is not None
    return mb


def physical_fields(system: str, params: Mapping[str, ArrayLike], point_inertia: float) -> Fields:
    """The mass-carrying model fields that the paper's parameters set.

    Parameters
    ----------
    system
        a robot with a shipped multibody model (:func:`shipped_systems`).
    params
        every structural parameter of the robot (:attr:`vcc_mj.robots.Robot.params`), each a
        scalar or an array; arrays broadcast together and give one value per element (per run).
    point_inertia
        rotational inertia of the point-mass bodies [kg m^2] (``mujoco.point_inertia``): the
        paper's point masses have none, MuJoCo needs a positive one.

    Returns
    -------
    Fields
        ``("body", name, attr) -> value`` for attr in mass (shape ``S``), inertia, ipos, pos
        (shape ``S + (3,)``), ``S`` the broadcast shape of the parameters (``()`` for scalars).
        Fields that no parameter changes (the base's CG at its origin, the lower leg's mass at
        its frame's origin, joint axes, frame rotations) are the MJCF's and are not listed.
        Where each parameter sits is the robot module's ``field_map``
        (:mod:`vcc_mj.robots.hopping`, :mod:`vcc_mj.robots.space`).
    """
    robot = robots.get(check_system(system))
    names = robot.param_names
    missing = [k for k in names if k not in params]
    unknown = [k for k in params if k not in names]
    if missing or unknown:
        raise ConfigError(
            f"{system} parameters: missing {missing}, unknown {unknown} (expected {list(names)})"
        )
    return robot.fields(params, point_inertia)


# ----------------------------------------------------------------------------------------------
def _element(target: Any, kind: str, name: str) -> Any:
    element = getattr(target, kind)(name)
    if element is None:  # MjSpec returns None for a missing name
        raise KeyError(f"no {kind} named {name!r}")
    return element


def _write_spec(spec: mujoco.MjSpec, key: FieldKey, value: np.ndarray) -> None:
    kind, name, attr = key
    element = _element(spec, kind, name)
    v = np.asarray(value, float)
    if v.ndim == 0:
        setattr(element, attr, float(v))
    elif attr == "size":  # geom sizes are 3-vectors in the spec; unused entries are 0
        size = np.zeros(3)
        size[: v.size] = v
        element.size = size
    else:
        setattr(element, attr, v)


def _write_model(model: mujoco.MjModel, key: FieldKey, value: np.ndarray) -> None:
    kind, name, attr = key
    view = getattr(_element(model, kind, name), attr)
    v = np.asarray(value, float)
    if v.size != view.size:
        raise ValueError(f"{kind} {name!r} {attr}: expected {view.size} values, got {v.shape}")
    view[...] = v.reshape(view.shape)


def _write_batch(batch: Batch, key: FieldKey, value: np.ndarray) -> None:
    """One value for every run (the field's own shape) or one per run (leading axis nsim)."""
    kind, name, attr = key
    element = getattr(batch, kind)(name)
    shape = np.shape(getattr(element, attr))  # (nsim, ...), read without expanding
    per_sim = int(np.prod(shape[1:]))
    v = np.asarray(value, float)
    if v.size == per_sim:
        v = np.broadcast_to(v.reshape(shape[1:]), shape)
    elif v.size == shape[0] * per_sim and v.shape[:1] == shape[:1]:
        v = v.reshape(shape)
    else:
        raise ValueError(
            f"{kind} {name!r} {attr}: expected {shape[1:]} or {shape}, got {np.shape(value)}"
        )
    setattr(element, attr, v)


def apply_fields(target: Target, fields: Mapping[FieldKey, ArrayLike]) -> None:
    """Write model fields into a spec, a compiled model or a batch.

    Parameters
    ----------
    target
        :class:`mujoco.MjSpec`: the attributes of its elements (``spec.body(name).mass`` ...);
        compiling derives everything else. :class:`mujoco.MjModel`: ``model.body(name).mass``
        ..., then ``mujoco.mj_setConst`` recomputes the constants derived from them (subtree
        masses, inverse weights, actuator ``acc0`` ...). :class:`mujoco.batch.Batch`:
        ``batch.body(name).mass = values`` per run (each value either the field's own shape, the
        same for every run, or with a leading axis of length ``nsim``), then ``set_const()``.
    fields
        ``(kind, name, attr) -> value``, e.g. from :func:`physical_fields`. For an MjSpec also
        geom, site and camera attributes such as :func:`visual_fields` gives (``fromto``, ``size``,
        ``pos``); a compiled model or batch takes only attributes that are model fields.

    Notes
    -----
    ``mj_setConst`` does not recompute what only the compiler computes: ``stat.meaninertia``,
    ``stat.meanmass``, ``stat.meansize``, ``dof_length`` and the visual bounds stay those of the
    model as compiled. None of them enters these unconstrained, contact-free models' dynamics
    (``tests/test_mujoco_model.py`` checks ``mj_step`` against separately compiled models).
    """
    if isinstance(target, mujoco.MjSpec):
        for key, value in fields.items():
            _write_spec(target, key, value)
    elif isinstance(target, mujoco.MjModel):
        for key, value in fields.items():
            _write_model(target, key, value)
        mujoco.mj_setConst(target, mujoco.MjData(target))
    elif isinstance(target, Batch):
        for key, value in fields.items():
            _write_batch(target, key, value)
        target.set_const()
    else:
        raise TypeError(f"apply_fields: expected an MjSpec, MjModel or Batch, got {type(target)}")


def read_fields(source: Target, keys: Iterable[FieldKey]) -> Fields:
    """The current values of ``keys`` in a spec, a compiled model (field shape squeezed: a mass
    is a scalar) or a batch (``(nsim, ...)``)."""
    out: Fields = {}
    for key in keys:
        kind, name, attr = key
        value = np.array(getattr(_element(source, kind, name), attr), float)
        if isinstance(source, mujoco.MjModel) and value.shape == (1,):
            value = value.reshape(())
        elif isinstance(source, Batch) and value.ndim == 2 and value.shape[1] == 1:
            value = value[:, 0]
        out[key] = value
    return out


def apply_batch_params(
    batch: Batch,
    system: str,
    params_per_run: Mapping[str, ArrayLike],
    base_params: Mapping[str, float],
    point_inertia: float,
) -> None:
    """Give each run of ``batch`` its own parameters' physics.

    Parameters
    ----------
    batch
        a :class:`mujoco.batch.Batch` of the model of ``base_params`` (e.g. of
        ``build_model(cfg)``), ``batch.nsim`` runs.
    system
        a robot with a shipped multibody model (:func:`shipped_systems`).
    params_per_run
        the parameters that differ between runs, each a scalar or shape ``(nsim,)``; may be empty.
    base_params
        every structural parameter (``cfg.params``); ``params_per_run`` overrides them.
    point_inertia
        ``cfg.mujoco["point_inertia"]``, the same for every run.

    Writes :func:`physical_fields` of every run through :func:`apply_fields` (so each run's model
    has the masses, inertias and positions that ``build_model`` of its parameters has, and its
    ``mj_setConst`` constants), then ``batch.set_const()``. The visual geometry stays the base
    model's. Raises :class:`~vcc_mj.errors.ConfigError` for a parameter the system does not have,
    and ValueError for an array of the wrong length.
    """
    names = robots.get(check_system(system)).param_names
    n = batch.nsim
    unknown = [k for k in params_per_run if k not in names]
    if unknown:
        raise ConfigError(
            f"{system} has no parameter {', '.join(unknown)} (choose from {list(names)})"
        )
    p = per_run({**base_params, **params_per_run}, n)
    apply_fields(batch, physical_fields(system, p, point_inertia))


# ----------------------------------------------------------------------------------------------
def _norm(v: ArrayLike) -> float:
    return float(np.linalg.norm(np.asarray(v, float)))


def visual_fields(system: str, fields: Mapping[FieldKey, ArrayLike], spec: mujoco.MjSpec) -> Fields:
    """Massless visual geometry that follows single-model physical fields.

    Parameters
    ----------
    system
        a robot with a shipped multibody model (:func:`shipped_systems`).
    fields
        :func:`physical_fields` of scalar parameters (one model).
    spec
        the robot as loaded, before ``fields`` are applied: its own physical fields and geom sizes
        are the reference the sizes scale from.

    Returns
    -------
    Fields
        geom ``fromto``/``pos``/``size``, site ``pos`` and camera ``pos`` for :func:`apply_fields`
        on an MjSpec. Positions are the physical ones: each capsule runs from its joint to the
        point mass or the next joint, each sphere sits on its mass, the tip sites on the tips.
        Sizes are the MJCF's, times the ratio of the robot's length (hopping: d; space: mean arm
        length) to the MJCF's; the base box scales with the joint offset r instead, but not below
        the robot's ``Multibody.box_floor`` of the length. The tracking camera's height scales
        with the length.
    """
    mb = multibody_of(system)
    f = {k: np.asarray(v, float) for k, v in fields.items()}
    ref = read_fields(spec, f)

    def length(g: Mapping[FieldKey, np.ndarray]) -> float:
        return sum(_norm(g[("body", b, "ipos")]) for b in mb.length_bodies) / len(mb.length_bodies)

    def box_reach(g: Mapping[FieldKey, np.ndarray]) -> float:
        return max(_norm(g[("body", mb.joint_body, "pos")]), mb.box_floor * length(g))

    k = length(f) / length(ref)
    k_box = box_reach(f) / box_reach(ref)

    def size(geom: str, scale: float) -> np.ndarray:
        return np.asarray(_element(spec, "geom", geom).size, float) * scale

    out: Fields = {("geom", mb.base_geom, "size"): size(mb.base_geom, k_box)}
    cam = np.asarray(_element(spec, "camera", mb.camera).pos, float)
    out[("camera", mb.camera, "pos")] = np.array([cam[0], cam[1], cam[2] * k])
    out |= mb.visual_map(f, size, k)
    return out


__all__ = [
    "FieldKey",
    "Fields",
    "apply_batch_params",
    "apply_fields",
    "check_system",
    "multibody_of",
    "physical_fields",
    "read_fields",
    "shipped_systems",
    "visual_fields",
]
