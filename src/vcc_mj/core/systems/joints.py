"""A reduced model of a planar free-floating robot with any number n >= 2 of actuated joints.

With zero linear momentum the angular momentum about the centre of mass is

    L = a(phi) theta_dot + sum_j b_j(phi) phi_j_dot               [kg m^2/s]

(theta is cyclic), so with L = 0 the Pfaffian row of eq. (1) is A = (b_1, ..., b_n, a) in
q = (phi_1, ..., phi_n, theta) and the body angle turns at

    theta_dot = sum_j B[theta, j] phi_j_dot,    B[theta, j] = -b_j / a.

:class:`JointMomentumMap` holds a and every b_j as coefficients on the tensor basis of the
joints -- per hinge (1, cos, sin), per slide (1, x, x^2), 3^n products (27 for n = 3) -- which is
exact for a planar tree of rigid bodies (:mod:`vcc_mj.multibody.reduce` fits it to MuJoCo's
momentum matrix and checks it off its samples). No MuJoCo here: the map is plain arrays.

:class:`JointsSystem` is the model the global schedule (:mod:`vcc_mj.core.reorient`) plans on:
legs that move one joint along a straight line, whose body rotation is the integral of
B[theta, j] along it. It has no VCC design for n > 2: the paper's law has two inputs (n = 3,
m = 2 in its notation), so H and N are only the first two joints' errors (what the supervisor
reports) and the first integral F is not defined (NaN): such a robot runs the global schedule
and its joint controller (:class:`vcc_mj.core.reorient.JointController`), never stage 1.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .base import ReducedSystem, full_like
from .tabulated import HINGE, SLIDE


def basis(kind: str, x: Any) -> np.ndarray:
    """Basis functions of one joint at x (floats or arrays), shape (..., 3): hinge
    (1, cos x, sin x) [-], slide (1, x, x^2) [1, m, m^2]."""
    x = np.asarray(x, float)
    if kind == HINGE:
        return np.stack([np.ones_like(x), np.cos(x), np.sin(x)], axis=-1)
    return np.stack([np.ones_like(x), x, x * x], axis=-1)


def tensor_basis(kinds: tuple[str, ...], phi: ArrayLike) -> np.ndarray:
    """The products of the joints' basis functions at phi (..., n), shape (..., 3^n), the first
    joint's index slowest (C order of a (3, ..., 3) array)."""
    phi = np.asarray(phi, float)
    out = basis(kinds[0], phi[..., 0])
    for j in range(1, len(kinds)):
        v = basis(kinds[j], phi[..., j])
        out = (out[..., :, None] * v[..., None, :]).reshape(*out.shape[:-1], -1)
    return out


@dataclass(frozen=True, eq=False)  # compared and hashed by identity (cached per file)
class JointMomentumMap:
    """a and b_1..b_n of L = a theta_dot + sum_j b_j phi_j_dot on the tensor basis.

    Attributes
    ----------
    joints
        names of the actuated joints, in the order of q.
    kinds
        ``"hinge"`` or ``"slide"`` per joint.
    coef
        shape (n + 1, 3, ..., 3) (n axes of 3): ``coef[0]`` the coefficients of a, ``coef[j]``
        those of b_j, on the products of the joints' bases [kg m^2 per unit of the basis].
    ranges
        per joint, its range (lo, hi) [rad or m], or None.
    source
        where the map came from (file name), for messages.
    """

    joints: tuple[str, ...]
    kinds: tuple[str, ...]
    coef: np.ndarray
    ranges: tuple[tuple[float, float] | None, ...] = ()
    source: str = ""

    def __post_init__(self) -> None:
        n = len(self.joints)
        c = np.asarray(self.coef, float)
        if n < 2 or len(self.kinds) != n or c.shape != (n + 1, *(3,) * n):
            raise ValueError(
                f"JointMomentumMap: {n} joints, {len(self.kinds)} kinds and coef of shape "
                f"{c.shape}; expected n >= 2 joints, n kinds and ({n + 1}, {', '.join('3' * n)})"
            )
        if not np.all(np.isfinite(c)):
            raise ValueError("JointMomentumMap.coef: not finite")
        for k in self.kinds:
            if k not in (HINGE, SLIDE):
                raise ValueError(f"JointMomentumMap.kinds: {k!r}: neither {HINGE!r} nor {SLIDE!r}")
        object.__setattr__(self, "coef", c)
        object.__setattr__(self, "ranges", tuple(self.ranges) or (None,) * n)
        object.__setattr__(self, "_flat", c.reshape(n + 1, -1).T.copy())

    def values(self, phi: ArrayLike) -> np.ndarray:
        """(a, b_1, ..., b_n) at joint values phi (..., n), shape (..., n + 1) [kg m^2]."""
        return tensor_basis(self.kinds, phi) @ self._flat  # type: ignore[attr-defined]


class JointsSystem(ReducedSystem):
    """The reduced model of a :class:`JointMomentumMap` (see the module docstring).

    Parameters
    ----------
    mmap
        the momentum map.
    qr
        the target (phi_1r, ..., phi_nr, theta_r) [rad or m; rad].
    """

    name = "mjcf"
    # per instance (the joints' names); the class values only satisfy the interface
    coordinates = ("phi1", "phi2", "phi3", "theta")
    inputs = ("phi1_dot", "phi2_dot", "phi3_dot")
    constrained = "phi1"
    zero_dynamics = "phi2"

    def __init__(self, mmap: JointMomentumMap, qr: ArrayLike) -> None:
        self.map = mmap
        joints = tuple(mmap.joints)
        if len(np.asarray(qr)) != len(joints) + 1:
            raise ValueError(f"qr: {len(np.asarray(qr))} values for {len(joints)} joints + theta")
        self.coordinates = (*joints, "theta")  # type: ignore[misc]
        self.inputs = tuple(f"{j}_dot" for j in joints)  # type: ignore[misc]
        hinges = tuple(j for j, k in zip(joints, mmap.kinds, strict=True) if k == HINGE)
        self.angles = (*hinges, "theta")  # type: ignore[misc]
        self.constrained, self.zero_dynamics = joints[0], joints[1]  # type: ignore[misc]
        super().__init__({}, qr)

    def _A(self, x: tuple) -> tuple:
        """(b_1, ..., b_n, a) at coordinates x (floats or arrays)."""
        n = len(self.inputs)
        phi = np.stack(np.broadcast_arrays(*(np.asarray(v, float) for v in x[:n])), axis=-1)
        v = self.map.values(phi)
        if v.ndim == 1:
            return (*(float(b) for b in v[1:]), float(v[0]))
        return (*(v[..., j] for j in range(1, n + 1)), v[..., 0])

    def _F(self, x: tuple) -> Any:
        """No first integral: VCC's stage 1 needs two inputs (module docstring)."""
        return full_like(math.nan, x[0])

    def _dF(self, x: tuple) -> tuple:
        return tuple(full_like(math.nan, x[0]) for _ in x)

    def body_rate(self, q: ArrayLike) -> np.ndarray:
        """B[theta, j] = -b_j / a of every joint at states q (..., n + 1), shape (..., n)
        [rad per rad or per m]."""
        v = self.map.values(np.asarray(q, float)[..., :-1])
        return -v[..., 1:] / v[..., :1]


__all__ = ["HINGE", "SLIDE", "JointMomentumMap", "JointsSystem", "basis", "tensor_basis"]
