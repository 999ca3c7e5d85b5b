"""The holonomy of a spatial robot's loops and legs at compiled speed (numba).

:func:`vcc_mj.core.spatial.connection.holonomy` integrates a joint path's attitude by the
fourth-order Magnus integrator on numpy arrays: at its planner's batches (1-33 loops, 64 or 1024
steps) each call costs numpy's overhead of some hundred operations on small arrays (the basis'
gathers, the 3 x 3 solves, the tree of quaternion products). :func:`holonomy` here is the same
integration in one numba kernel, path by path, Gauss point by Gauss point -- the loop's phi and
dphi/ds (:class:`~vcc_mj.core.spatial.paths.Loop`, tanh of a Fourier series) or a straight
:class:`~vcc_mj.core.spatial.paths.Leg`, the map's supported basis products, I_lock and Sigma
from their coefficients, the adjugate solve for omega, the Magnus step's rotation vector and its
quaternion -- and the steps' quaternions multiplied in the numpy path's order (the same chunks of
steps, in each the same ordered pairwise tree). The formulas are the numpy path's; what
differs is rounding: libm's sin, cos and tanh for numpy's, cos 2x and sin 2x and the second
harmonic by their angle identities, each supported product as the product of two tables (the
first n // 2 hinges' products times the others'), and its dot product with the coefficients
reassociated and fused (numpy's BLAS sums in an order of its own too). The attitudes agree
within ~2e-15 rad at the planner's 64 and 1024 steps (tests/test_spatial_compiled.py bounds
them by 1e-14).

The core is pure (numpy only), so the kernel lives here and :func:`install` registers it with
the core (:func:`vcc_mj.core.spatial.connection.use_compiled`); :func:`vcc_mj.multibody.spatial.
load_spatial` installs it whenever it loads a map. Without numba (the ``fast`` extra) nothing is
registered and the numpy path runs, unchanged. The kernel is compiled at its first call and
cached on disk (numba's ``cache=True``): a new process loads it.
"""

from __future__ import annotations

import math
import weakref
from typing import Any

import numpy as np

from ..core.spatial import connection
from ..core.spatial.connection import INERTIA_ENTRIES, SpatialMap
from ..core.spatial.paths import HARMONICS, Leg, Loop

try:  # the compiled path is optional: without numba the holonomy is numpy's
    import numba
except ImportError:  # pragma: no cover - the fallback is tested by forcing it
    numba = None

_FLAGS = {"reassoc", "contract"}
#: path kinds, as the kernel reads them
KIND_LOOP, KIND_LEG = 0, 1
_G0, _G1 = connection.GAUSS_POINTS
_SQRT3_12 = math.sqrt(3.0) / 12.0
# I_lock's entries by (row, column): the column of the coefficients each is in
_ENTRY = np.zeros((3, 3), np.int64)
for _c, (_r, _s) in enumerate(INERTIA_ENTRIES):
    _ENTRY[_r, _s] = _ENTRY[_s, _r] = _c


def available() -> bool:
    """Whether numba is installed (the compiled holonomy can run)."""
    return numba is not None


def _jit(fn: Any) -> Any:
    # the kernel, one cached function: its helpers are inlined into it (_inline), so a new
    # process loads one object from numba's cache. ``reassoc`` lets LLVM sum in vector
    # lanes, ``contract`` fuse a multiply and an add (each changes rounding only: no
    # assumption about infinities or NaNs)
    if numba is None:
        return fn
    return numba.njit(cache=True, nogil=True, error_model="numpy", fastmath=_FLAGS)(fn)


def _inline(fn: Any) -> Any:
    if numba is None:
        return fn
    return numba.njit(inline="always", error_model="numpy", fastmath=_FLAGS)(fn)


@_inline
def _qmul_into(out, i, p0, p1, p2, p3, q0, q1, q2, q3):
    # rotations.qmul's arithmetic, term by term in its order
    out[i, 0] = p0 * q0 - p1 * q1 - p2 * q2 - p3 * q3
    out[i, 1] = p0 * q1 + p1 * q0 + p2 * q3 - p3 * q2
    out[i, 2] = p0 * q2 - p1 * q3 + p2 * q0 + p3 * q1
    out[i, 3] = p0 * q3 + p1 * q2 - p2 * q1 + p3 * q0


@_inline
def _omega(kind, coef, b, center, half, beta, start, d, s, left, right, split, CT, entry, w, work,
           tabs):  # fmt: skip
    """omega = A(phi(s)) dphi/ds (3,) into w, of path b at s (work: scratch rows)."""
    n = center.shape[0]
    phi = work[0]
    dphi = work[1]
    v = work[2]
    if kind == 0:  # Loop.__call__
        om = 2 * np.pi * s
        H = coef.shape[1] // 2
        # cos(k om), sin(k om) once per point for every joint, by the angle-sum recurrence
        # (numpy's cos(k w) to rounding: each step adds ~1 ulp, at most HARMONICS steps)
        cs = work[3 + n + 3]
        sn = work[3 + n + 4]
        c1, s1 = math.cos(om), math.sin(om)
        cs[0], sn[0] = c1, s1
        for k in range(1, H):
            cs[k] = cs[k - 1] * c1 - sn[k - 1] * s1
            sn[k] = sn[k - 1] * c1 + cs[k - 1] * s1
        for j in range(n):
            x = 0.0
            dx = 0.0
            for k in range(1, H + 1):
                a = coef[b, 2 * k - 2, j]
                bb = coef[b, 2 * k - 1, j]
                ck = cs[k - 1]
                sk = sn[k - 1]
                x += a * (1 - ck) + bb * sk
                dx += 2 * np.pi * k * (a * sk + bb * ck)
            t = math.tanh(beta[j] + x / half[j])
            phi[j] = center[j] + half[j] * t
            dphi[j] = (1 - t * t) * dx
    else:  # Leg.__call__
        for j in range(n):
            phi[j] = start[j] + s * d[j]
            dphi[j] = d[j]
    # the hinges' bases (1, cos x, sin x, cos 2x, sin 2x) (SpatialMap.basis), the double
    # angles by their identities (to rounding of numpy's cos 2x, sin 2x: |value| <= 1)
    bas = work[3 : 3 + n, :5]
    for j in range(n):
        x = phi[j]
        c = math.cos(x)
        sx = math.sin(x)
        bas[j, 0] = 1.0
        bas[j, 1] = c
        bas[j, 2] = sx
        bas[j, 3] = 2.0 * c * c - 1.0
        bas[j, 4] = 2.0 * sx * c
    # the supported products, then the map's entries as their dot products with the
    # coefficients' columns (CT, one row per entry)
    # (each product is a left half's factors times a right half's: the tables of all the
    # halves' products, 5^(n/2) each, then one product per supported row)
    prod = work[8 + n]
    for side in range(2):
        j0, j1 = (0, split) if side == 0 else (split, n)
        tab = tabs[side]
        tab[0] = 1.0
        size = 1
        for j in range(j0, j1):  # the first joint slowest
            for i in range(size - 1, -1, -1):
                t0 = tab[i]
                for k in range(4, -1, -1):
                    tab[5 * i + k] = t0 * bas[j, k]
            size *= 5
    for r in range(left.shape[0]):
        prod[r] = tabs[0, left[r]] * tabs[1, right[r]]
    for c in range(CT.shape[0]):
        acc = 0.0
        for r in range(left.shape[0]):
            acc += prod[r] * CT[c, r]
        v[c] = acc
    # omega = -I^-1 Sigma dphi, I^-1 by its adjugate over the determinant (inverse_symmetric3)
    a_, b_, c_ = v[entry[0, 0]], v[entry[0, 1]], v[entry[0, 2]]
    d_, e_, f_ = v[entry[1, 1]], v[entry[1, 2]], v[entry[2, 2]]
    A_, B_, C_ = d_ * f_ - e_ * e_, c_ * e_ - b_ * f_, b_ * e_ - c_ * d_
    D_, E_, F_ = a_ * f_ - c_ * c_, b_ * c_ - a_ * e_, a_ * d_ - b_ * b_
    det = a_ * A_ + b_ * B_ + c_ * C_
    # A = -(inv @ Sigma), then w = A @ dphi (the numpy path's two products)
    inv = work[3 + n : 6 + n, :3]
    inv[0, 0], inv[0, 1], inv[0, 2] = A_ / det, B_ / det, C_ / det
    inv[1, 0], inv[1, 1], inv[1, 2] = B_ / det, D_ / det, E_ / det
    inv[2, 0], inv[2, 1], inv[2, 2] = C_ / det, E_ / det, F_ / det
    for r in range(3):
        acc = 0.0
        for j in range(n):
            conn = -(inv[r, 0] * v[6 + j] + inv[r, 1] * v[6 + n + j] + inv[r, 2] * v[6 + 2 * n + j])
            acc += conn * dphi[j]
        w[r] = acc


@_jit
def _holonomy(kind, coef, center, half, beta, start, d, left, right, split, CT, entry, steps,
              per_chunk):  # fmt: skip
    """The holonomy (B, 4) of B paths (connection.holonomy's integration, its order)."""
    B = coef.shape[0] if kind == 0 else 1
    h = 1.0 / steps
    out = np.empty((B, 4))
    q = np.empty((per_chunk, 4))
    w1 = np.empty(3)
    w2 = np.empty(3)
    n = center.shape[0]
    work = np.empty((9 + n, max(5, CT.shape[0], CT.shape[1], n, coef.shape[1])))
    tabs = np.empty((2, 5 ** max(split, n - split)))
    for b in range(B):
        first = True
        r0 = r1 = r2 = r3 = 0.0
        for c0 in range(0, steps, per_chunk):
            K = min(per_chunk, steps - c0)
            for i in range(K):
                kk = c0 + i
                _omega(kind, coef, b, center, half, beta, start, d, (kk + _G0) * h, left, right,
                       split, CT, entry, w1, work, tabs)  # fmt: skip
                _omega(kind, coef, b, center, half, beta, start, d, (kk + _G1) * h, left, right,
                       split, CT, entry, w2, work, tabs)  # fmt: skip
                # the Magnus step's rotation vector, then qexp
                v0 = 0.5 * h * (w1[0] + w2[0]) + _SQRT3_12 * h * h * (w1[1] * w2[2] - w1[2] * w2[1])
                v1 = 0.5 * h * (w1[1] + w2[1]) + _SQRT3_12 * h * h * (w1[2] * w2[0] - w1[0] * w2[2])
                v2 = 0.5 * h * (w1[2] + w2[2]) + _SQRT3_12 * h * h * (w1[0] * w2[1] - w1[1] * w2[0])
                a = math.sqrt(v0 * v0 + v1 * v1 + v2 * v2)
                half_a = 0.5 * a
                if a < 1e-4:
                    sc = 0.5 - a * a / 48.0
                else:
                    sc = math.sin(half_a) / a
                q[i, 0] = math.cos(half_a)
                q[i, 1], q[i, 2], q[i, 3] = sc * v0, sc * v1, sc * v2
            m = K
            while m > 1:  # ordered pairwise products, in place: (q0 q1)(q2 q3)...
                for i in range(m // 2):
                    _qmul_into(q, i, q[2 * i, 0], q[2 * i, 1], q[2 * i, 2], q[2 * i, 3],
                               q[2 * i + 1, 0], q[2 * i + 1, 1], q[2 * i + 1, 2],
                               q[2 * i + 1, 3])  # fmt: skip
                if m % 2:
                    q[m // 2, :] = q[m - 1, :]
                m = (m + 1) // 2
            if first:
                r0, r1, r2, r3 = q[0, 0], q[0, 1], q[0, 2], q[0, 3]
                first = False
            else:
                tmp = np.empty((1, 4))
                _qmul_into(tmp, 0, r0, r1, r2, r3, q[0, 0], q[0, 1], q[0, 2], q[0, 3])
                r0, r1, r2, r3 = tmp[0, 0], tmp[0, 1], tmp[0, 2], tmp[0, 3]
        out[b, 0], out[b, 1], out[b, 2], out[b, 3] = r0, r1, r2, r3
    return out


_TABLES: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _tables(smap: SpatialMap) -> tuple[np.ndarray, np.ndarray, int, np.ndarray]:
    """The kernel's view of a map (cached per map): each supported product's index in the
    tables of the left joints' (the first n // 2) and the right joints' products, n // 2, and
    the supported coefficients transposed (one row per entry)."""
    got = _TABLES.get(smap)
    if got is None:
        n, dig = smap.n, smap.support_digits
        split = n // 2
        left = np.zeros(len(dig), np.int64)
        right = np.zeros(len(dig), np.int64)
        for j in range(n):
            if j < split:
                left = left * 5 + dig[:, j]
            else:
                right = right * 5 + dig[:, j]
        got = (left, right, split, np.ascontiguousarray(smap.support_coef.T))
        _TABLES[smap] = got
    return got


_EMPTY3 = np.zeros((1, 4, 1))
_EMPTY1 = np.zeros(1)


def holonomy(smap: SpatialMap, path: Any, steps: int) -> np.ndarray | None:
    """The attitude (..., 4) at the end of ``path`` from the identity, as
    :func:`vcc_mj.core.spatial.connection.holonomy` integrates it, by the compiled kernel; None
    where the kernel does not cover the path (a path other than a :class:`Loop` or an unbatched
    :class:`Leg` of the map's joints), or numba is not installed: the caller integrates it."""
    if numba is None or steps < 1:
        return None
    n = smap.n
    left, right, split, CT = _tables(smap)
    if type(path) is Loop:
        coef = np.asarray(path.coef, float)
        center = np.asarray(path.center, float)
        half = np.asarray(path.half, float)
        if (
            coef.ndim < 2
            or coef.shape[-2:] != (2 * HARMONICS, n)
            or center.shape != (n,)
            or half.shape != (n,)
        ):
            return None
        batch = coef.shape[:-2]
        beta = (
            np.zeros(n)
            if path.base is None
            else np.arctanh((path.base - center) / half)  # Loop.__call__'s beta
        )
        if np.shape(beta) != (n,):
            return None
        flat = np.ascontiguousarray(coef.reshape(-1, *coef.shape[-2:]))
        per_chunk = max(1, 4096 // max(1, flat.shape[0]))
        got = _holonomy(
            KIND_LOOP, flat, center, half, np.asarray(beta, float), _EMPTY1, _EMPTY1,
            left, right, split, CT, _ENTRY, int(steps), per_chunk,
        )  # fmt: skip
        return got.reshape(*batch, 4)
    if type(path) is Leg:
        start = np.asarray(path.start, float)
        end = np.asarray(path.end, float)
        if start.shape != (n,) or end.shape != (n,):
            return None
        d = end - start
        # (a leg reads start and d only: the loop's arrays are placeholders of the right type)
        got = _holonomy(
            KIND_LEG, _EMPTY3, start, start, start, start, d, left, right, split, CT, _ENTRY,
            int(steps), 4096,
        )  # fmt: skip
        return got[0]
    return None


def install() -> bool:
    """Register :func:`holonomy` with the core's holonomy (idempotent); False (and nothing
    registered) without numba."""
    if numba is None:
        return False
    connection.use_compiled(holonomy)
    return True


__all__ = ["KIND_LEG", "KIND_LOOP", "available", "holonomy", "install"]
