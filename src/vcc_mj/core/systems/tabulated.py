"""A reduced model from a numerically derived momentum map: any planar free-floating robot.

For a planar robot with a floating base (x, y, theta) and two actuated joints phi1, phi2 (hinges
or slides) in free flight with zero linear momentum, the angular momentum about the centre of
mass is

    L = a(phi) theta_dot + b(phi) phi1_dot + c(phi) phi2_dot           [kg m^2/s]

(theta is cyclic: a, b, c do not depend on it). With L = 0 this is the Pfaffian row of eq. (1),
A = (b, c, a) in q = (phi1, phi2, theta), and the VCC design of the paper's two robots applies
unchanged: H = phi1 - phi1r (eqs. 36, 51), F = theta + G(phi2) with G' = c_hat / a_hat, the
hats at phi1 = phi1r (eqs. 39, 52), N = phi2.

:class:`MomentumMap` holds a, b, c as coefficients on a tensor basis -- per hinge (1, cos, sin),
per slide (1, x, x^2): the kinetic energy of a planar tree of rigid bodies is of that form, so
the basis is exact, not an approximation (:mod:`vcc_mj.multibody.reduce` fits the coefficients
to MuJoCo's momentum matrix and checks the fit off its samples). No MuJoCo here: the map is plain
arrays, and :class:`TabulatedSystem` builds G from it by Gauss-Legendre quadrature, tabulated as
a cubic Hermite spline (exact slopes at the nodes) -- over one period with its secular term
kappa phi2 for a hinge, over the joint's range for a slide -- refined until it is within
:data:`F_TOL` of the quadrature everywhere between the nodes.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ...errors import ConfigError
from ..floatmath import cos, div, sin
from .base import ReducedSystem, coords, full_like, scalar

HINGE, SLIDE = "hinge", "slide"

#: Largest error of the tabulated G between its nodes [rad]: well below the 1e-9 rad that the
#: body angle of the reduced model must be accurate to.
F_TOL = 1e-11
#: Gauss-Legendre nodes per interval of the table (exact for polynomials of degree 15).
_GL_X, _GL_W = np.polynomial.legendre.leggauss(8)
_N_START, _N_MAX = 64, 2**16
_TWO_PI = 2 * math.pi


def _basis(kind: str, x: Any) -> tuple[Any, Any, Any]:
    """Basis functions of one coordinate: hinge (1, cos x, sin x), slide (1, x, x^2)."""
    if kind == HINGE:
        return 1.0, cos(x), sin(x)
    return 1.0, x, x * x


def _dbasis(kind: str, x: Any) -> tuple[Any, Any, Any]:
    if kind == HINGE:
        return 0.0, -sin(x), cos(x)
    return 0.0, 1.0, 2.0 * x


def _contract(C: tuple, u: tuple, v: tuple) -> Any:
    """sum_ij C[i][j] u_i v_j (floats or arrays)."""
    out = 0.0
    for i in range(3):
        row = C[i]
        out = out + u[i] * (row[0] * v[0] + row[1] * v[1] + row[2] * v[2])
    return out


@dataclass(frozen=True, eq=False)  # compared and hashed by identity (cached per file)
class MomentumMap:
    """a, b, c of L = a theta_dot + b phi1_dot + c phi2_dot on the tensor basis.

    Attributes
    ----------
    joints
        names of the actuated coordinates (phi1: the one H fixes; phi2: the zero dynamics N).
    kinds
        ``"hinge"`` or ``"slide"`` per joint.
    coef
        shape (3, 3, 3): ``coef[k, i, j]`` multiplies basis i of phi1 and j of phi2 in a (k = 0),
        b (k = 1), c (k = 2) [kg m^2, per unit of the basis].
    ranges
        per joint, its range (lo, hi) [rad or m], or None; the table of G over a slide phi2
        needs one.
    source
        where the map came from (file name), for messages.
    """

    joints: tuple[str, str]
    kinds: tuple[str, str]
    coef: np.ndarray
    ranges: tuple[tuple[float, float] | None, tuple[float, float] | None] = (None, None)
    source: str = ""

    def __post_init__(self) -> None:
        c = np.asarray(self.coef, float)
        if c.shape != (3, 3, 3) or not np.all(np.isfinite(c)):
            raise ValueError(f"MomentumMap.coef: expected finite (3, 3, 3), got {c.shape}")
        for k in self.kinds:
            if k not in (HINGE, SLIDE):
                raise ValueError(f"MomentumMap.kinds: {k!r} is neither {HINGE!r} nor {SLIDE!r}")
        object.__setattr__(self, "coef", c)
        object.__setattr__(self, "_C", tuple(tuple(tuple(r) for r in m) for m in c.tolist()))

    def abc(self, x1: Any, x2: Any) -> tuple[Any, Any, Any]:
        """a, b, c at phi = (x1, x2) (floats or arrays)."""
        u, v = _basis(self.kinds[0], x1), _basis(self.kinds[1], x2)
        Ca, Cb, Cc = self._C  # type: ignore[attr-defined]
        return _contract(Ca, u, v), _contract(Cb, u, v), _contract(Cc, u, v)

    def abc_gradient(self, x1: Any, x2: Any) -> tuple[tuple[Any, Any], ...]:
        """(da/dphi1, da/dphi2), (db/...), (dc/...) at (x1, x2)."""
        u, v = _basis(self.kinds[0], x1), _basis(self.kinds[1], x2)
        du, dv = _dbasis(self.kinds[0], x1), _dbasis(self.kinds[1], x2)
        return tuple(
            (_contract(C, du, v), _contract(C, u, dv))
            for C in self._C  # type: ignore[attr-defined]
        )

    def section(self, x1: float) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
        """Coefficients of a_hat and c_hat on phi2's basis at phi1 = x1 (the hats of eq. 52)."""
        u = _basis(self.kinds[0], float(x1))
        a = tuple(float(sum(u[i] * self.coef[0, i, j] for i in range(3))) for j in range(3))
        c = tuple(float(sum(u[i] * self.coef[2, i, j] for i in range(3))) for j in range(3))
        return a, c


class HermiteTable:
    """G(x) = kappa x + P(x) with P a cubic Hermite spline on uniform nodes.

    Periodic (hinge): P has period 2 pi, kappa is the mean slope (the secular term). Otherwise
    (slide): kappa = 0, P covers [lo, hi], and outside it G is NaN (a run that leaves the table
    stops on the non-finite guard instead of extrapolating).
    """

    def __init__(
        self, lo: float, h: float, P: np.ndarray, dP: np.ndarray, kappa: float, periodic: bool
    ) -> None:
        self.lo, self.h, self.kappa, self.periodic = float(lo), float(h), float(kappa), periodic
        self.n = len(P) - 1
        self.P, self.dP = np.asarray(P, float), np.asarray(dP, float)
        self._P, self._dP = self.P.tolist(), self.dP.tolist()
        self.span = self.h * self.n
        #: largest difference from the quadrature found between the nodes [rad]
        self.error = math.nan

    def __call__(self, x: Any) -> Any:
        if type(x) is float:
            return self._one(x)
        x = np.asarray(x, float)
        y = x - self.lo
        if self.periodic:
            y = np.mod(y, self.span)
            outside = ~np.isfinite(x)
        else:
            outside = ~((y >= 0) & (y <= self.span))
        s = np.where(outside, 0.0, y) / self.h
        k = np.clip(np.floor(s).astype(np.intp), 0, self.n - 1)
        t = s - k
        P = _hermite(t, self.P[k], self.P[k + 1], self.dP[k] * self.h, self.dP[k + 1] * self.h)
        return np.where(outside, np.nan, self.kappa * x + P)

    def _one(self, x: float) -> float:
        y = x - self.lo
        if self.periodic:
            if not math.isfinite(x):
                return math.nan
            y = y % self.span
        elif not (0.0 <= y <= self.span):
            return math.nan
        s = y / self.h
        k = min(int(s), self.n - 1)
        t = s - k
        h = self.h
        P = _hermite(t, self._P[k], self._P[k + 1], self._dP[k] * h, self._dP[k + 1] * h)
        return self.kappa * x + P


def _hermite(t: Any, p0: Any, p1: Any, m0: Any, m1: Any) -> Any:
    t2 = t * t
    t3 = t2 * t
    h00, h10 = 2 * t3 - 3 * t2 + 1, t3 - 2 * t2 + t
    h01, h11 = 3 * t2 - 2 * t3, t3 - t2
    return h00 * p0 + h10 * m0 + h01 * p1 + h11 * m1


def tabulate_integral(
    g: Callable[[np.ndarray], np.ndarray],
    lo: float,
    hi: float,
    *,
    periodic: bool,
    tol: float = F_TOL,
    where: str = "",
) -> HermiteTable:
    """The antiderivative G of g with G(lo) = 0, tabulated to within ``tol`` between nodes.

    Node values come from 8-point Gauss-Legendre quadrature on each interval (cumulated); the
    slopes at the nodes are g itself. The node count doubles until the spline differs from the
    quadrature by at most ``tol`` at every interval's midpoint and quarter points.

    Raises
    ------
    ConfigError
        if g is not finite on [lo, hi] or the table does not reach ``tol`` with 2^16 intervals.
    """
    n = _N_START
    while True:
        x = np.linspace(lo, hi, n + 1)
        h = (hi - lo) / n
        mid = 0.5 * (x[:-1] + x[1:])
        I = 0.5 * h * (g(mid[:, None] + 0.5 * h * _GL_X[None, :]) @ _GL_W)
        G = np.concatenate([[0.0], np.cumsum(I)])
        dG = g(x)
        if not (np.all(np.isfinite(G)) and np.all(np.isfinite(dG))):
            raise ConfigError(
                f"{where}: the integrand c_hat / a_hat of the first integral is not finite on "
                f"[{lo:g}, {hi:g}] (a_hat = 0: the robot's moment of inertia vanishes)"
            )
        kappa = G[-1] / (hi - lo) if periodic else 0.0
        P, dP = G - kappa * x, dG - kappa
        if periodic:
            P[-1], dP[-1] = P[0], dP[0]  # exactly periodic
        table = HermiteTable(lo, h, P, dP, kappa, periodic)
        # check against the quadrature from each node to points inside its interval
        err = 0.0
        for f in (0.25, 0.5, 0.75):
            xs = x[:-1] + f * h
            part = 0.5 * f * h * (g(x[:-1, None] + 0.5 * f * h * (_GL_X[None, :] + 1)) @ _GL_W)
            err = max(err, float(np.max(np.abs(table(xs) - (G[:-1] + part)))))
        scale = max(1.0, float(np.max(np.abs(G))))
        if err <= tol * scale:
            table.error = err
            return table
        if n >= _N_MAX:
            raise ConfigError(
                f"{where}: the first integral could not be tabulated to {tol:g} rad "
                f"({n} intervals leave {err:.2g}): c_hat / a_hat varies too sharply"
            )
        n *= 2


class TabulatedSystem(ReducedSystem):
    """The reduced model of a :class:`MomentumMap` with the paper's VCC design.

    q = (phi1, phi2, theta); A = (b, c, a) (physical units: ``momentum_scale`` is 1, so A q_dot
    is the angular momentum about the centre of mass [kg m^2/s]); H = phi1 - phi1r;
    F = theta + G(phi2), G' = c_hat / a_hat at phi1 = phi1r; N = phi2; D = a c_hat - a_hat c
    (det R1 = D / (a a_hat), the sign convention of eq. 43).

    The paper's hand-derived systems carry A m0 times larger (their a, b, c are m0 times the
    inertias) and the space robot measures its arm angles the other way round; each of A, F - F0,
    N and D / momentum_scale**2 is the same function of q.
    """

    name = "mjcf"
    # per instance (the joints' names); the class values only satisfy the interface
    coordinates = ("phi1", "phi2", "theta")
    inputs = ("phi1_dot", "phi2_dot")
    constrained = "phi1"
    zero_dynamics = "phi2"

    def __init__(self, mmap: MomentumMap, qr: ArrayLike, *, tol: float = F_TOL) -> None:
        self.map = mmap
        j1, j2 = mmap.joints
        self.coordinates = (j1, j2, "theta")  # type: ignore[misc]
        self.inputs = (f"{j1}_dot", f"{j2}_dot")  # type: ignore[misc]
        hinges = [j for j, k in zip(mmap.joints, mmap.kinds, strict=True) if k == HINGE]
        self.angles = (*hinges, "theta")  # type: ignore[misc]
        self.constrained, self.zero_dynamics = j1, j2  # type: ignore[misc]
        qr = np.asarray(qr, float)
        self._ahat, self._chat = mmap.section(float(qr[0]))
        self._k2 = mmap.kinds[1]
        where = f"{mmap.source or 'mjcf'} at {j1} = {float(qr[0]):g}"
        if self._k2 == HINGE:
            lo, hi, periodic = 0.0, _TWO_PI, True
        else:
            rng = mmap.ranges[1]
            if rng is None:
                raise ConfigError(
                    f"{where}: the slide {j2!r} is the zero dynamics N, and its first integral "
                    "is tabulated over the joint's range: give the joint a range "
                    '(range="lo hi" in the MJCF)',
                    fields=("mjcf.actuated",),
                )
            lo, hi, periodic = float(rng[0]), float(rng[1]), False
        self.G = tabulate_integral(self.slope, lo, hi, periodic=periodic, tol=tol, where=where)
        super().__init__({}, qr)

    # ---- the momentum map ---------------------------------------------------------------------
    def _abc(self, x: tuple) -> tuple:
        return self.map.abc(x[0], x[1])

    def abc(self, q: ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """a, b, c of L = a theta_dot + b phi1_dot + c phi2_dot [kg m^2]."""
        return tuple(scalar(v) for v in self._abc(coords(q)))

    def abc_gradient(self, q: ArrayLike) -> np.ndarray:
        """d(a, b, c)/d(phi1, phi2), shape (..., 3, 2)."""
        x = coords(q)
        g = self.map.abc_gradient(x[0], x[1])
        return np.stack([np.stack(np.broadcast_arrays(*row), axis=-1) for row in g], axis=-2)

    def _A(self, x: tuple) -> tuple:
        a, b, c = self._abc(x)
        return b, c, a

    def a_hat(self, x2: Any) -> Any:
        return _dot(self._ahat, _basis(self._k2, x2))

    def c_hat(self, x2: Any) -> Any:
        return _dot(self._chat, _basis(self._k2, x2))

    def slope(self, x2: Any) -> Any:
        """G'(phi2) = c_hat / a_hat."""
        v = _basis(self._k2, x2)
        return div(_dot(self._chat, v), _dot(self._ahat, v))

    # ---- the VCC design -------------------------------------------------------------------------
    def _F(self, x: tuple) -> Any:
        return x[2] + self.G(x[1])

    def _dF(self, x: tuple) -> tuple:
        x2 = x[1]
        return full_like(0.0, x2), self.slope(x2), full_like(1.0, x2)

    def _D(self, x: tuple) -> Any:
        a, _, c = self._abc(x)
        v = _basis(self._k2, x[1])
        return a * _dot(self._chat, v) - _dot(self._ahat, v) * c

    def D(self, q: ArrayLike) -> np.ndarray:
        """D = a c_hat - a_hat c [kg^2 m^4]: det R1 = D / (a a_hat); zero on the singular curves
        (and, trivially, on phi1 = phi1r: P1)."""
        return scalar(self._D(coords(q)))


def _dot(w: tuple[float, float, float], v: tuple) -> Any:
    return w[0] * v[0] + w[1] * v[1] + w[2] * v[2]


__all__ = [
    "F_TOL",
    "HINGE",
    "SLIDE",
    "HermiteTable",
    "MomentumMap",
    "TabulatedSystem",
    "tabulate_integral",
]
