"""Unit quaternions for attitudes on SO(3), in MuJoCo's convention.

A quaternion is (w, x, y, z) with w the scalar part, the body-to-world rotation of the free
joint's ``qpos[3:7]``; the body's angular velocity omega is in the body frame (the free joint's
``qvel[3:6]``), so q_dot = q * (0, omega) / 2 (right multiplication). Every function takes
arrays of shape (..., 4) or (..., 3) and broadcasts. No Euler angles anywhere: they are singular.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ...errors import ConfigError


def qmul(p: ArrayLike, q: ArrayLike) -> np.ndarray:
    """Hamilton product p * q of quaternions (..., 4) [-]."""
    p, q = np.asarray(p, float), np.asarray(q, float)
    pw, px, py, pz = p[..., 0], p[..., 1], p[..., 2], p[..., 3]
    qw, qx, qy, qz = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    # written into one array (no stack of four temporaries; the products called often, in
    # the holonomy's tree of pairwise products)
    w = pw * qw - px * qx - py * qy - pz * qz
    out = np.empty((*w.shape, 4))
    out[..., 0] = w
    out[..., 1] = pw * qx + px * qw + py * qz - pz * qy
    out[..., 2] = pw * qy - px * qz + py * qw + pz * qx
    out[..., 3] = pw * qz + px * qy - py * qx + pz * qw
    return out


def qconj(q: ArrayLike) -> np.ndarray:
    """The conjugate (the inverse of a unit quaternion) (..., 4)."""
    q = np.array(q, float)
    q[..., 1:] *= -1.0
    return q


def qnormalize(q: ArrayLike) -> np.ndarray:
    """q / |q| (..., 4)."""
    q = np.asarray(q, float)
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def qexp(v: ArrayLike) -> np.ndarray:
    """The unit quaternion of the rotation vector v (..., 3) [rad]: rotation by |v| about v/|v|."""
    v = np.asarray(v, float)
    a = np.linalg.norm(v, axis=-1, keepdims=True)
    half = 0.5 * a
    # sin(a/2)/a without 0/0: its series below 1e-4 rad (error < 1e-18 relative)
    small = a < 1e-4
    s = np.where(small, 0.5 - a * a / 48.0, np.sin(half) / np.where(small, 1.0, a))
    return np.concatenate([np.cos(half), s * v], axis=-1)


def qlog(q: ArrayLike) -> np.ndarray:
    """The rotation vector (..., 3) [rad] of the unit quaternion q, its angle in [0, pi]: the
    shorter of q and -q (the same rotation)."""
    q = np.asarray(q, float)
    q = np.where(q[..., :1] < 0, -q, q)
    w = np.clip(q[..., :1], -1.0, 1.0)
    v = q[..., 1:]
    s = np.linalg.norm(v, axis=-1, keepdims=True)
    # angle = 2 atan2(|v|, w) is accurate at both ends (acos(w) is not near w = 1)
    ang = 2.0 * np.arctan2(s, w)
    small = s < 1e-12
    return np.where(small, 2.0 * v / np.where(small, w, 1.0), v * ang / np.where(small, 1.0, s))


def geodesic(p: ArrayLike, q: ArrayLike) -> np.ndarray:
    """The geodesic distance on SO(3) between the attitudes p and q (...,) [rad], in [0, pi]:
    the angle of the rotation p^-1 q."""
    return np.linalg.norm(qlog(qmul(qconj(p), q)), axis=-1)


def hat(v: ArrayLike) -> np.ndarray:
    """The skew matrix (..., 3, 3) of v (..., 3): hat(v) @ x = v x x."""
    v = np.asarray(v, float)
    z = np.zeros(v.shape[:-1])
    x, y, w = np.moveaxis(v, -1, 0)
    return np.stack(
        [np.stack([z, -w, y], -1), np.stack([w, z, -x], -1), np.stack([-y, x, z], -1)], -2
    )


def qmat(q: ArrayLike) -> np.ndarray:
    """The rotation matrix (..., 3, 3) of the unit quaternion q (body to world)."""
    w, x, y, z = np.moveaxis(np.asarray(q, float), -1, 0)
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
            np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
            np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1),
        ],
        -2,
    )


def haar_quaternions(rng: np.random.Generator, size: int) -> np.ndarray:
    """size unit quaternions (size, 4) drawn uniformly on SO(3) (the Haar measure): normalised
    Gaussian 4-vectors are uniform on the 3-sphere, which covers SO(3) twice, evenly."""
    return qnormalize(rng.standard_normal((size, 4)))


def attitude_from(value: ArrayLike | dict) -> np.ndarray:
    """A unit quaternion (4,) from a quaternion (w, x, y, z) (4 values, unit norm within 1e-6),
    a rotation vector (3 values) [rad], or ``{"axis": [x, y, z], "angle": a}`` [-, rad].

    Raises
    ------
    ValueError
        naming what is wrong: not finite, a quaternion of norm other than 1, a zero axis, a
        length other than 3 or 4.
    """
    if isinstance(value, dict):
        if set(value) != {"axis", "angle"}:
            raise ValueError(
                f"an axis-angle needs exactly the keys axis and angle, got {sorted(value)}"
            )
        axis = np.asarray(value["axis"], float)
        angle = float(value["angle"])
        if axis.shape != (3,) or not np.all(np.isfinite(axis)) or not np.isfinite(angle):
            raise ValueError("axis: three finite numbers; angle: a finite number [rad]")
        n = float(np.linalg.norm(axis))
        if n < 1e-12:
            raise ValueError("axis: must not be zero")
        return qexp(axis / n * angle)
    v = np.asarray(value, float)
    if v.ndim != 1 or v.shape[0] not in (3, 4):
        raise ValueError(
            f"{v.shape[0] if v.ndim == 1 else v.shape} values: give a quaternion (w, x, y, z), "
            "a rotation vector (3 values, rad) or {axis: [x, y, z], angle: a}"
        )
    if not np.all(np.isfinite(v)):
        raise ValueError("not finite")
    if v.shape[0] == 3:
        return qexp(v)
    n = float(np.linalg.norm(v))
    if abs(n - 1.0) > 1e-6:
        raise ValueError(f"a quaternion must have unit norm (within 1e-6), this one has {n:.9g}")
    return v / n


def attitude_field(value: ArrayLike | dict, field: str) -> np.ndarray:
    """:func:`attitude_from` for a config field (``initial.attitude``, ``target.attitude``):
    its error becomes a :class:`~vcc_mj.errors.ConfigError` naming the field, the value and the
    forms allowed."""
    try:
        return attitude_from(value)
    except (ValueError, TypeError, KeyError) as exc:
        raise ConfigError(
            f"{field} = {value!r}: {exc}; allowed: a unit quaternion [w, x, y, z], a rotation "
            "vector [x, y, z] (rad) or {axis: [x, y, z], angle: a} (rad)",
            fields=(field,),
        ) from None


__all__ = [
    "attitude_field",
    "attitude_from",
    "geodesic",
    "haar_quaternions",
    "hat",
    "qconj",
    "qexp",
    "qlog",
    "qmat",
    "qmul",
    "qnormalize",
]
