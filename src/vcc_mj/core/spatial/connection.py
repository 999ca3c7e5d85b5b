"""The mechanical connection of a spatial free-floating robot and the attitude it moves.

With zero angular momentum about the centre of mass, in the body frame,

    L = I_lock(phi) omega + Sigma(phi) phi_dot = 0   =>   omega = A(phi) phi_dot,
    A(phi) = -I_lock(phi)^-1 Sigma(phi)                               [rad/s per rad/s]

(I_lock the locked inertia about the centre of mass [kg m^2], Sigma its coupling to the joints
[kg m^2], omega the body's angular velocity in its own frame, the free joint's ``qvel[3:6]``).
The attitude q moves by q_dot = q * (0, omega) / 2, so a joint path turns the body by its
holonomy, the path-ordered exponential of A along it. A small loop turns it by the curvature

    F_ij = d_i A_j - d_j A_i + A_i x A_j                               [rad per rad^2]

times the loop's signed area in the (phi_i, phi_j) plane (first along +phi_i, then +phi_j),
the Lie bracket of the joint directions: for a generic robot with n >= 2 joints the F_ij span
all three axes (tests/test_spatial.py checks both against loops integrated on the model).

:class:`SpatialMap` holds I_lock's six entries and Sigma's 3 n entries on the tensor basis of
the joints -- per hinge (1, cos x, sin x, cos 2x, sin 2x), 5^n products -- which is exact for a
tree of rigid bodies whose actuated joints are hinges (every entry is of degree two in each
joint's rotation). :mod:`vcc_mj.multibody.spatial` fits it to MuJoCo's momentum matrix and
checks it off its samples; here it is plain arrays.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from .rotations import qexp, qmul

#: Basis functions per hinge (1, cos x, sin x, cos 2x, sin 2x).
N_BASIS = 5
#: The order of I_lock's entries in :attr:`SpatialMap.coef`.
INERTIA_ENTRIES = ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2))
#: A product of the hinges' bases whose coefficients are all at most this fraction of the
#: largest coefficient is left out of the evaluation (:attr:`SpatialMap.support`): it is the
#: fit's roundoff on a product the tree's kinematics makes zero. Measured on the bundled robots:
#: the dropped ones at most 1.3e-16 of the largest, the kept ones at least 2e-3 of it; 545 of
#: the two-arm satellite's 625 products are dropped, so the map costs an eighth to evaluate.
SUPPORT_CUT = 1e-12


def hinge_basis(x: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """The basis of one hinge at x (...) [rad] and its derivative, each of shape (..., 5)."""
    x = np.asarray(x, float)
    c1, s1, c2, s2 = np.cos(x), np.sin(x), np.cos(2 * x), np.sin(2 * x)
    one, zero = np.ones_like(x), np.zeros_like(x)
    return (
        np.stack([one, c1, s1, c2, s2], axis=-1),
        np.stack([zero, -s1, c1, -2 * s2, 2 * c2], axis=-1),
    )


def tensor_basis(phi: ArrayLike, derivatives: bool = False) -> np.ndarray:
    """The products of the hinges' bases at phi (..., n), shape (..., 5^n) (the first joint's
    index slowest); with ``derivatives`` shape (..., 1 + n, 5^n): the products, then their
    derivatives by each joint."""
    phi = np.asarray(phi, float)
    n = phi.shape[-1]
    b, db = hinge_basis(phi)  # (..., n, 5)
    if not derivatives:
        out = b[..., 0, :]
        for j in range(1, n):
            out = (out[..., :, None] * b[..., j, None, :]).reshape(*out.shape[:-1], -1)
        return out
    # row 0 the values, row 1 + k the derivative by joint k: joint k's factor is its derivative
    rows = []
    for k in range(-1, n):
        out = db[..., 0, :] if k == 0 else b[..., 0, :]
        for j in range(1, n):
            f = db[..., j, :] if j == k else b[..., j, :]
            out = (out[..., :, None] * f[..., None, :]).reshape(*out.shape[:-1], -1)
        rows.append(out)
    return np.stack(rows, axis=-2)


@dataclass(frozen=True, eq=False)  # compared and hashed by identity (cached per file)
class SpatialMap:
    """I_lock and Sigma of a spatial robot on the hinges' tensor basis (module docstring).

    Attributes
    ----------
    joints
        names of the actuated joints (hinges), in the order of phi.
    coef
        shape (5^n, 6 + 3 n): columns 0-5 I_lock's entries in :data:`INERTIA_ENTRIES` order,
        then Sigma row-major (Sigma[r, j] at column 6 + n r + j), on the products of the
        hinges' bases [kg m^2].
    lower, upper
        the joints' ranges [rad] (-inf, inf where a joint has none).
    source
        where the map came from (file name), for messages.
    support
        (derived) the indices of the products the map is evaluated on: those with a
        coefficient above :data:`SUPPORT_CUT` of the largest (:meth:`basis`).
    """

    joints: tuple[str, ...]
    coef: np.ndarray
    lower: tuple[float, ...] = ()
    upper: tuple[float, ...] = ()
    source: str = ""

    def __post_init__(self) -> None:
        n = len(self.joints)
        c = np.asarray(self.coef, float)
        if n < 2 or c.shape != (N_BASIS**n, 6 + 3 * n):
            raise ValueError(
                f"SpatialMap: {n} joints and coef of shape {c.shape}; expected n >= 2 joints "
                f"and ({N_BASIS}^n, 6 + 3 n)"
            )
        if not np.all(np.isfinite(c)):
            raise ValueError("SpatialMap.coef: not finite")
        object.__setattr__(self, "coef", c)
        object.__setattr__(self, "lower", tuple(self.lower) or (-np.inf,) * n)
        object.__setattr__(self, "upper", tuple(self.upper) or (np.inf,) * n)
        big = np.max(np.abs(c), axis=1)
        rows = np.flatnonzero(big > SUPPORT_CUT * np.max(big, initial=0.0))
        object.__setattr__(self, "support", rows)
        # each kept product's factor per hinge: its base-5 digits, the first joint slowest
        digits = (rows[:, None] // N_BASIS ** np.arange(n - 1, -1, -1)) % N_BASIS
        object.__setattr__(self, "_digits", digits)
        object.__setattr__(self, "_coef", np.ascontiguousarray(c[rows]))

    @property
    def support_digits(self) -> np.ndarray:
        """(len(support), n) int: each supported product's factor per hinge (0-4 in the
        order of :func:`hinge_basis`), the first joint first."""
        return self._digits  # type: ignore[attr-defined]

    @property
    def support_coef(self) -> np.ndarray:
        """(len(support), 6 + 3 n): :attr:`coef`'s rows on the :attr:`support` [kg m^2]."""
        return self._coef  # type: ignore[attr-defined]

    @property
    def n(self) -> int:
        """The number of actuated joints."""
        return len(self.joints)

    def _split(self, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        n = self.n
        inertia = np.empty((*v.shape[:-1], 3, 3))
        for c, (r, s) in enumerate(INERTIA_ENTRIES):
            inertia[..., r, s] = inertia[..., s, r] = v[..., c]
        return inertia, v[..., 6:].reshape(*v.shape[:-1], 3, n)

    def basis(self, phi: ArrayLike, derivatives: bool = False) -> np.ndarray:
        """:func:`tensor_basis` at phi (..., n) on the :attr:`support` only: shape
        (..., len(support)), with ``derivatives`` (..., 1 + n, len(support)) (the products,
        then their derivatives by each joint). ``basis(phi) @ coef[support]`` is the map."""
        phi = np.asarray(phi, float)
        n = self.n
        dig = self._digits  # type: ignore[attr-defined]
        if not derivatives:  # the values alone (the holonomy's case): no derivative basis
            x = phi
            c1, s1, c2, s2 = np.cos(x), np.sin(x), np.cos(2 * x), np.sin(2 * x)
            b = np.stack([np.ones_like(x), c1, s1, c2, s2], axis=-1)  # hinge_basis' values
            out = b[..., 0, dig[:, 0]]
            for j in range(1, n):
                out = out * b[..., j, dig[:, j]]
            return out
        b, db = hinge_basis(phi)  # (..., n, 5)
        f = [b[..., j, dig[:, j]] for j in range(n)]
        df = [db[..., j, dig[:, j]] for j in range(n)]
        rows = []
        for k in range(-1, n):
            out = df[0] if k == 0 else f[0]
            for j in range(1, n):
                out = out * (df[j] if j == k else f[j])
            rows.append(out)
        return np.stack(rows, axis=-2)

    def inertia_and_coupling(self, phi: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """I_lock (..., 3, 3) and Sigma (..., 3, n) at joint values phi (..., n) [kg m^2], in
        the body frame about the centre of mass."""
        return self._split(self.basis(phi) @ self._coef)  # type: ignore[attr-defined]

    def connection(self, phi: ArrayLike) -> np.ndarray:
        """A = -I_lock^-1 Sigma (..., 3, n) at phi (..., n): omega = A phi_dot [rad/s per rad/s]."""
        inertia, coupling = self.inertia_and_coupling(phi)
        return -(inverse_symmetric3(inertia) @ coupling)

    def connection_derivatives(self, phi: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """A (..., 3, n) and its derivatives dA (..., n, 3, n), dA[..., k, :, j] = d A_j / d phi_k,
        at phi (..., n): d A = -I^-1 (d Sigma + d I A), exact on the basis."""
        v = self.basis(phi, derivatives=True) @ self._coef  # type: ignore[attr-defined]
        inertia, coupling = self._split(v)
        inv = inverse_symmetric3(inertia[..., 0, :, :])
        A = -(inv @ coupling[..., 0, :, :])
        rhs = coupling[..., 1:, :, :] + inertia[..., 1:, :, :] @ A[..., None, :, :]
        return A, -(inv[..., None, :, :] @ rhs)

    def curvature(self, phi: ArrayLike) -> np.ndarray:
        """F (..., n, n, 3) at phi (..., n): F[..., i, j] = d_i A_j - d_j A_i + A_i x A_j
        [rad per rad^2], the body's rotation per unit signed area of a small loop in the
        (phi_i, phi_j) plane."""
        A, dA = self.connection_derivatives(phi)
        cols = np.swapaxes(A, -1, -2)  # (..., n, 3): A_j
        d = np.swapaxes(dA, -1, -2)  # (..., n_k, n_j, 3): d_k A_j
        cross = np.cross(cols[..., :, None, :], cols[..., None, :, :])
        return d - np.swapaxes(d, -2, -3) + cross


def inverse_symmetric3(m: ArrayLike) -> np.ndarray:
    """The inverse of symmetric 3 x 3 matrices (..., 3, 3) by their adjugate over the
    determinant (a few elementwise operations on the whole batch: a batched LU solve costs
    several times more on 3 x 3 blocks). For I_lock, positive definite and well conditioned,
    it equals ``np.linalg.inv`` to rounding (tests/test_spatial_fast.py)."""
    m = np.asarray(m, float)
    a, b, c = m[..., 0, 0], m[..., 0, 1], m[..., 0, 2]
    d, e, f = m[..., 1, 1], m[..., 1, 2], m[..., 2, 2]
    A, B, C = d * f - e * e, c * e - b * f, b * e - c * d
    D, E, F = a * f - c * c, b * c - a * e, a * d - b * b
    det = a * A + b * B + c * C
    adj = np.stack([A, B, C, B, D, E, C, E, F], axis=-1).reshape(m.shape)
    return adj / det[..., None, None]


#: A joint path: s (...) in [0, 1] -> (phi, dphi/ds), each (..., n) [rad, rad per unit s].
JointPath = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]

#: The two Gauss points of a step, as fractions of it (the Magnus integrator of :func:`holonomy`).
GAUSS_POINTS = (0.5 - np.sqrt(3.0) / 6.0, 0.5 + np.sqrt(3.0) / 6.0)

#: A compiled holonomy (smap, path, steps) -> (..., 4) from the identity, or None where it does
#: not cover the path; registered from outside the core (:func:`use_compiled`), since the core
#: is numpy only.
_compiled: Callable[[SpatialMap, JointPath, int], np.ndarray | None] | None = None


def use_compiled(fn: Callable[[SpatialMap, JointPath, int], np.ndarray | None] | None) -> None:
    """Register ``fn`` as :func:`holonomy`'s fast path (None: the numpy path only).

    :func:`vcc_mj.multibody.spatial_compiled.install` registers the numba kernel (the
    ``fast`` extra): the same integration in the same order of products, equal to the numpy
    path to rounding (~1e-15 rad; tests/test_spatial_compiled.py)."""
    global _compiled
    _compiled = fn


def compiled() -> Callable[[SpatialMap, JointPath, int], np.ndarray | None] | None:
    """The registered fast path of :func:`holonomy` (None: numpy only)."""
    return _compiled


def holonomy(
    smap: SpatialMap, path: JointPath, steps: int, q0: ArrayLike | None = None
) -> np.ndarray:
    """The attitude (..., 4) at the end of the joint path (s from 0 to 1) from q0 (identity if
    None): the product of exp(Omega_k) over ``steps`` equal steps of the fourth-order Magnus
    integrator of q_dot = q (0, omega) / 2 with omega = A(phi) dphi/ds,

        Omega_k = h (w1 + w2) / 2 + sqrt(3) h^2 (w1 x w2) / 12

    (w1, w2 at the Gauss points of the step). Each step is an exact rotation, so the result
    stays a unit quaternion; the error is O(h^4) (tests/test_spatial.py measures the order).
    The path may carry batch dimensions (...): every path of a batch in one pass. The path does
    not depend on the attitude, so omega is evaluated at every Gauss point at once and the
    steps' rotations are multiplied pairwise in order (a tree: log2(steps) products).

    A registered compiled path (:func:`use_compiled`) integrates the loops and legs it covers
    the same way in one kernel (equal to rounding); any other path, or without it, runs here.
    """
    if _compiled is not None:
        got = _compiled(smap, path, steps)
        if got is not None:
            return got if q0 is None else qmul(np.asarray(q0, float), got)
    h = 1.0 / steps
    # chunks of steps keep the basis array (points x 5^n) to a few tens of MB
    k = np.arange(steps)
    out = None
    per_chunk = max(1, 4096 // max(1, _batch_size(path)))
    for c0 in range(0, steps, per_chunk):
        kk = k[c0 : c0 + per_chunk]
        s = np.stack([(kk + GAUSS_POINTS[0]) * h, (kk + GAUSS_POINTS[1]) * h], axis=1).ravel()
        phi, dphi = path(s)  # (2 K, ..., n)
        w = (smap.connection(phi) @ dphi[..., None])[..., 0]
        w = w.reshape(len(kk), 2, *w.shape[1:])
        w1, w2 = w[:, 0], w[:, 1]
        # w1 x w2 by components (np.cross's own arithmetic, without its axis handling)
        a, b = w1, w2
        cross = np.empty_like(a)
        cross[..., 0] = a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1]
        cross[..., 1] = a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2]
        cross[..., 2] = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
        q = qexp(0.5 * h * (w1 + w2) + (np.sqrt(3.0) / 12.0) * h * h * cross)
        while q.shape[0] > 1:  # ordered pairwise products: (q0 q1)(q2 q3)...
            if q.shape[0] % 2:
                q = np.concatenate([qmul(q[:-1:2], q[1::2]), q[-1:]], axis=0)
            else:
                q = qmul(q[0::2], q[1::2])
        out = q[0] if out is None else qmul(out, q[0])
    return out if q0 is None else qmul(np.asarray(q0, float), out)


def _batch_size(path: JointPath) -> int:
    """How many paths a (batched) path holds: its output's size per s over n."""
    phi, _ = path(np.zeros(1))
    return max(1, phi[0].size // phi.shape[-1])


__all__ = [
    "GAUSS_POINTS",
    "INERTIA_ENTRIES",
    "N_BASIS",
    "SUPPORT_CUT",
    "JointPath",
    "SpatialMap",
    "compiled",
    "hinge_basis",
    "holonomy",
    "inverse_symmetric3",
    "tensor_basis",
    "use_compiled",
]
