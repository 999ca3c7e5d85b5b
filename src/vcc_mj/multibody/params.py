"""The one path from the paper's parameters to the MuJoCo model's physical fields.

The MJCF files in ``assets/robots/`` are the robots as MuJoCo reads them, with the paper's values.
A config (or a parameter sweep) changes exactly the fields that the paper's parameters set --
body masses, inertias, mass positions and joint offsets -- and nothing else:

* :func:`physical_fields` maps the parameters (scalars, or arrays with one value per run) onto
  those fields, keyed ``(kind, name, attr)`` as in ``model.body(name).mass``. It is the only place
  in the package that knows which parameter sits where in the MJCF; the robots' ``README.md``
  tables list the same mapping for readers.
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

from ..config import PARAMS
from ..core.systems.base import per_run
from ..errors import ConfigError

#: a model field: (element kind, element name, attribute), e.g. ("body", "arm1", "mass")
FieldKey = tuple[str, str, str]
#: field -> value; per run, a leading axis of length nsim
Fields = dict[FieldKey, np.ndarray]

#: systems with a multibody model
SYSTEMS = ("hopping_robot", "space_robot")

#: the base box's half-extent towards the joint(s) never drops below this fraction of the robot's
#: length (space robot: mean arm length; hopping robot: d), so that it stays visible when r = 0.
BASE_BOX_FLOOR = {"hopping_robot": 0.25, "space_robot": 0.2}

#: per system: the body whose pos is the joint offset r, and the bodies whose mass positions give
#: the robot's length (hopping: d; space: the mean arm length) that the visual sizes scale with
_VISUAL_SCALE = {
    "hopping_robot": ("upper_leg", ("upper_leg",)),
    "space_robot": ("arm1", ("arm1", "arm2")),
}

Target = mujoco.MjSpec | mujoco.MjModel | Batch


def check_system(system: str) -> str:
    """``system`` if it has a multibody model, else ConfigError."""
    if system not in SYSTEMS:
        raise ConfigError(
            f"system = {system!r} has no multibody model: choose one of {', '.join(SYSTEMS)}"
        )
    return system


def _vec(x: np.ndarray, y: np.ndarray, z: np.ndarray) -> np.ndarray:
    """(..., 3) from three components of one shape."""
    return np.stack(np.broadcast_arrays(x, y, z), axis=-1)


def physical_fields(system: str, params: Mapping[str, ArrayLike], point_inertia: float) -> Fields:
    """The mass-carrying model fields that the paper's parameters set.

    Parameters
    ----------
    system
        ``hopping_robot`` or ``space_robot``.
    params
        every structural parameter of the system (:data:`vcc_mj.config.PARAMS`), each a scalar
        or an array; arrays broadcast together and give one value per element (per run).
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

    Hopping robot (paper Section 3, Fig. 2, eqs. 33-34): the body (M, J) at the base origin, the
    waist at (0, -r, 0), m2 at the centre (d, 0, 0) of the upper leg, whose end (2d, 0, 0) is
    the lower leg's frame, with m1 at its origin. Space robot (Section 4, Fig. 4, eq. 50): the
    body (M, J) at the base origin, the hinges at (+r, 0, 0) and (-r, 0, 0), m1 and m2 at
    (l1, 0, 0) and (l2, 0, 0) of their arm frames.
    """
    check_system(system)
    names = tuple(PARAMS[system])
    missing = [k for k in names if k not in params]
    unknown = [k for k in params if k not in names]
    if missing or unknown:
        raise ConfigError(
            f"{system} parameters: missing {missing}, unknown {unknown} (expected {list(names)})"
        )
    arrays = [np.asarray(params[k], float) for k in names]
    arrays = np.broadcast_arrays(*arrays)
    p = dict(zip(names, arrays, strict=True))
    zero = np.zeros_like(arrays[0])
    pi3 = _vec(*(np.full_like(zero, float(point_inertia)),) * 3)
    M, J, r, m1, m2 = (p[k] for k in ("M", "J", "r", "m1", "m2"))
    out: Fields = {
        ("body", "base", "mass"): M,
        ("body", "base", "inertia"): _vec(J, J, J),
    }
    if system == "hopping_robot":
        d = p["d"]
        out |= {
            ("body", "upper_leg", "pos"): _vec(zero, -r, zero),
            ("body", "upper_leg", "mass"): m2,
            ("body", "upper_leg", "inertia"): pi3,
            ("body", "upper_leg", "ipos"): _vec(d, zero, zero),
            ("body", "lower_leg", "pos"): _vec(2 * d, zero, zero),
            ("body", "lower_leg", "mass"): m1,
            ("body", "lower_leg", "inertia"): pi3,
        }
    else:
        l1, l2 = p["l1"], p["l2"]
        out |= {
            ("body", "arm1", "pos"): _vec(r, zero, zero),
            ("body", "arm1", "mass"): m1,
            ("body", "arm1", "inertia"): pi3,
            ("body", "arm1", "ipos"): _vec(l1, zero, zero),
            ("body", "arm2", "pos"): _vec(-r, zero, zero),
            ("body", "arm2", "mass"): m2,
            ("body", "arm2", "inertia"): pi3,
            ("body", "arm2", "ipos"): _vec(l2, zero, zero),
        }
    return out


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
        ``hopping_robot`` or ``space_robot``.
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
    check_system(system)
    n = batch.nsim
    unknown = [k for k in params_per_run if k not in PARAMS[system]]
    if unknown:
        raise ConfigError(
            f"{system} has no parameter {', '.join(unknown)} (choose from {list(PARAMS[system])})"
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
        ``hopping_robot`` or ``space_robot``.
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
        :data:`BASE_BOX_FLOOR` of the length. The tracking camera's height scales with the length.
    """
    check_system(system)
    f = {k: np.asarray(v, float) for k, v in fields.items()}
    ref = read_fields(spec, f)
    joint_body, length_bodies = _VISUAL_SCALE[system]

    def length(g: Mapping[FieldKey, np.ndarray]) -> float:
        return sum(_norm(g[("body", b, "ipos")]) for b in length_bodies) / len(length_bodies)

    def box_reach(g: Mapping[FieldKey, np.ndarray]) -> float:
        return max(_norm(g[("body", joint_body, "pos")]), BASE_BOX_FLOOR[system] * length(g))

    k = length(f) / length(ref)
    k_box = box_reach(f) / box_reach(ref)

    def size(geom: str, scale: float) -> np.ndarray:
        return np.asarray(_element(spec, "geom", geom).size, float) * scale

    out: Fields = {("geom", "base_box", "size"): size("base_box", k_box)}
    cam = np.asarray(_element(spec, "camera", "track").pos, float)
    out[("camera", "track", "pos")] = np.array([cam[0], cam[1], cam[2] * k])
    origin = np.zeros(3)
    if system == "hopping_robot":
        knee = f[("body", "lower_leg", "pos")]
        out |= {
            ("geom", "upper_leg_capsule", "fromto"): np.concatenate([origin, knee]),
            ("geom", "upper_leg_capsule", "size"): size("upper_leg_capsule", k),
            ("geom", "m2_sphere", "pos"): f[("body", "upper_leg", "ipos")],
            ("geom", "m2_sphere", "size"): size("m2_sphere", k),
            # the lower leg's fixed part reaches back to the waist (its frame is at the knee)
            ("geom", "lower_leg_capsule", "fromto"): np.concatenate([0.0 - knee, origin]),
            ("geom", "lower_leg_capsule", "size"): size("lower_leg_capsule", k),
            ("geom", "foot_sphere", "size"): size("foot_sphere", k),
        }
    else:
        for i in (1, 2):
            tip = f[("body", f"arm{i}", "ipos")]
            out |= {
                ("geom", f"arm{i}_capsule", "fromto"): np.concatenate([origin, tip]),
                ("geom", f"arm{i}_capsule", "size"): size(f"arm{i}_capsule", k),
                ("geom", f"tip{i}_sphere", "pos"): tip,
                ("geom", f"tip{i}_sphere", "size"): size(f"tip{i}_sphere", k),
                ("site", f"tip{i}", "pos"): tip,
            }
    return out


__all__ = [
    "BASE_BOX_FLOOR",
    "SYSTEMS",
    "FieldKey",
    "Fields",
    "apply_batch_params",
    "apply_fields",
    "check_system",
    "physical_fields",
    "read_fields",
    "visual_fields",
]
