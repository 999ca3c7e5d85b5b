"""The interface every system plugs into the generic VCC core.

A system is a reduced (kinematic) model of eq. (3), :math:`\\dot q = B(q)u`, derived from the
Pfaffian constraint :math:`A(q)\\dot q = 0` of eq. (1), together with the VCC design for a target
:math:`q_r`: the control constraint :math:`H` (eq. 4), the first integral :math:`F` of the
constrained system (eqs. 6-7) and the zero dynamics :math:`N` of stage 1, each with its gradient.

Every method takes ``q`` of shape ``(..., n)`` (n = 3 for the paper's systems) and broadcasts
over the leading axes, and the parameters may themselves be arrays broadcastable to those axes:
one code path serves a single run, a batch of initial states and a sweep over robot parameters.
"""

from __future__ import annotations

import copy
from abc import ABC, abstractmethod
from collections.abc import Mapping
from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike

from ..angles import wrap_angle, wraps
from ..floatmath import div, plain

#: A state is evaluated on plain floats only while every coordinate is below this in size: then
#: no intermediate of the formulas can raise (math.cos(inf) does, numpy returns NaN).
_FLOAT_BOUND = 1e300


def as_params(params: dict[str, Any]) -> dict[str, float | np.ndarray]:
    """Scalars as plain floats (numpy's 0-d arrays cost ~1 us per operation on the control
    loop's hot path), arrays (parameter sweeps) as float arrays."""
    return {k: float(v) if np.ndim(v) == 0 else np.asarray(v, float) for k, v in params.items()}


def per_run(values: Mapping[str, ArrayLike] | None, B: int) -> dict[str, np.ndarray]:
    """Values that vary over B runs as float arrays of shape (B,): a scalar is repeated."""
    out: dict[str, np.ndarray] = {}
    for k, v in (values or {}).items():
        a = np.asarray(v, float)
        if a.ndim == 0:
            a = np.full(B, float(a))
        if a.shape != (B,):
            raise ValueError(f"{k}: expected a scalar or shape ({B},), got {a.shape}")
        out[k] = a
    return out


def coords(q: ArrayLike) -> tuple[Any, ...]:
    """The coordinates of q (..., n), what the formulas of the systems are written on.

    One finite state of shape (n,) gives n Python floats: the formulas then run on plain
    floats, with the IEEE results numpy gives on arrays (:mod:`vcc_mj.core.first_integral`),
    at a fraction of the cost of 0-d arrays. Anything else -- a batch, a non-finite state --
    gives the arrays ``q[..., i]`` (numpy's semantics, NaN and inf included).
    """
    q = np.asarray(q, float)
    if q.shape == (3,):  # the paper's systems: written out, the single run's hot path
        x0, x1, x2 = q.tolist()
        b = _FLOAT_BOUND
        if -b < x0 < b and -b < x1 < b and -b < x2 < b:
            return x0, x1, x2
        return q[..., 0], q[..., 1], q[..., 2]
    if q.ndim == 1:
        x = q.tolist()
        if all(-_FLOAT_BOUND < v < _FLOAT_BOUND for v in x):
            return tuple(x)
    return tuple(q[..., i] for i in range(q.shape[-1]))


def scalar(v: Any) -> Any:
    """A formula's value at one state as numpy returns it (np.float64), arrays as they are."""
    return np.float64(v) if type(v) is float else v


def vector(parts: tuple[Any, ...]) -> np.ndarray:
    """Components of a vector, shape (..., len(parts))."""
    if all(type(p) is float for p in parts):
        return np.array(parts)
    return np.stack(parts, axis=-1)


def full_like(value: float, x: Any) -> Any:
    """``value`` where x is a float, else an array of x's shape (np.full_like)."""
    return value if type(x) is float else np.full_like(x, value)


class ReducedSystem(ABC):
    """Base class of the three reduced models (n = 3, m = 2, l = 1: eqs. 12-13).

    Each formula is written once, on the coordinates ``x = coords(q)`` (methods with a leading
    underscore: ``_A``, ``_F``, ``_dF``, ...), and serves both a batch (arrays) and one state
    (floats, the single run's closed loop); the public methods take q and return arrays.
    """

    #: config name of the system
    name: ClassVar[str]
    #: names of q in order (actuated coordinates q1 first, body angle last: eq. 2)
    coordinates: ClassVar[tuple[str, ...]]
    #: names of the inputs u = dq1/dt (eq. 3)
    inputs: ClassVar[tuple[str, ...]]
    #: coordinates that are angles
    angles: ClassVar[tuple[str, ...]] = ()
    #: physical lower bounds of coordinates (a length cannot be negative): the planners keep
    #: the joints above them
    lower_bounds: ClassVar[dict[str, float]] = {}
    #: the coordinate the control constraint H fixes
    constrained: ClassVar[str]
    #: the coordinate that is the zero dynamics N of stage 1
    zero_dynamics: ClassVar[str]
    #: angles whose target is taken literally (``target.whole_turns``): q_r + 2 pi k is then
    #: another target, and their errors are not wrapped; the other angles' are
    whole_turns: tuple[str, ...] = ()

    def __init__(self, params: dict[str, Any], qr: ArrayLike) -> None:
        self.params = as_params(params)
        self.qr = np.asarray(qr, float)
        self._iH = self.coordinates.index(self.constrained)
        self._iN = self.coordinates.index(self.zero_dynamics)
        self._qr = tuple(float(v) for v in self.qr)
        #: unit gradients dH/dq and dN/dq
        n = len(self.coordinates)
        self._eH = tuple(1.0 if j == self._iH else 0.0 for j in range(n))
        self._eN = tuple(1.0 if j == self._iN else 0.0 for j in range(n))
        #: integral constants of eq. (11)
        self.F0 = plain(self.F(self.qr))
        self.N0 = plain(self.N(self.qr))

    def with_whole_turns(self, names: tuple[str, ...] | list[str]) -> ReducedSystem:
        """This system with the targets of the angles ``names`` taken literally (a shallow
        copy: systems may be shared, e.g. the cached models of MJCF robots).

        Raises
        ------
        ValueError
            a name that is not one of the system's angles.
        """
        bad = sorted(set(names) - set(self.angles))
        if bad:
            raise ValueError(f"whole turns of {bad}: not angles of {self.name} {self.angles}")
        names = tuple(c for c in self.coordinates if c in set(names))
        if names == self.whole_turns:
            return self
        out = copy.copy(self)
        out.whole_turns = names
        return out

    def wraps(self, coordinate: str) -> bool:
        """Whether ``coordinate``'s target is an orientation, the same at every q_r + 2 pi k
        (an angle not in :attr:`whole_turns`): its error is wrapped to (-pi, pi]."""
        return wraps(coordinate, self.angles, self.whole_turns)

    def errors(self, q: ArrayLike) -> np.ndarray:
        """q - q_r with the errors of angles wrapped to (-pi, pi] (not those of
        :attr:`whole_turns`), shape (..., 3) [rad or m]: what ``tolerance.theta`` and
        ``tolerance.joints`` are compared with."""
        e = np.asarray(q, float) - self.qr
        for j, c in enumerate(self.coordinates):
            if self.wraps(c):
                e[..., j] = wrap_angle(e[..., j])
        return e

    # ---- the Pfaffian model (eqs. 1-3) ------------------------------------------------------
    @abstractmethod
    def _A(self, x: tuple) -> tuple:
        """Components of the Pfaffian row at coordinates x."""

    def A(self, q: ArrayLike) -> np.ndarray:
        """Row of the Pfaffian constraint A(q) q_dot = 0, shape (..., n)."""
        return vector(self._A(coords(q)))

    def _B(self, x: tuple) -> tuple:
        """Rows of B at coordinates x: the identity rows of the m actuated coordinates, then
        -A_2^{-1} A_1 (for m = 2: ((1, 0), (0, 1), -A_2^{-1} A_1))."""
        A = self._A(x)
        if len(A) == 3:
            a0, a1, a2 = A
            return (1.0, 0.0), (0.0, 1.0), (div(-a0, a2), div(-a1, a2))
        m, last = len(A) - 1, A[-1]
        rows = tuple(tuple(1.0 if j == i else 0.0 for j in range(m)) for i in range(m))
        return (*rows, tuple(div(-a, last) for a in A[:-1]))

    def B(self, q: ArrayLike) -> np.ndarray:
        """Input matrix of eq. (3): [I_m; -A_2^{-1} A_1], shape (..., n, m), m = n - 1."""
        rows = self._B(coords(q))
        if len(rows) == 3:  # the paper's systems (m = 2), written out
            _, _, (b0, b1) = rows
            if type(b0) is float and type(b1) is float:
                return np.array([[1.0, 0.0], [0.0, 1.0], [b0, b1]])
            out = np.zeros((*np.shape(b0), 3, 2))
            out[..., 0, 0] = 1.0
            out[..., 1, 1] = 1.0
            out[..., 2, 0] = b0
            out[..., 2, 1] = b1
            return out
        last = rows[-1]
        m = len(last)
        if all(type(b) is float for b in last):
            return np.array([*rows[:-1], last])
        out = np.zeros((*np.shape(np.broadcast_arrays(*last)[0]), m + 1, m))
        for i in range(m):
            out[..., i, i] = 1.0
            out[..., m, i] = last[i]
        return out

    def dynamics(self, t: float, q: ArrayLike, u: ArrayLike) -> np.ndarray:
        """Pure right-hand side q_dot = B(q) u (python-control convention f(t, x, u))."""
        return np.einsum("...ij,...j->...i", self.B(q), np.asarray(u, float))

    def momentum_drift(self, q: ArrayLike, L: ArrayLike) -> np.ndarray:
        """What an angular momentum L [kg m^2/s] adds to q_dot: with A(q) q_dot = s L
        (s = :meth:`momentum_scale`), the body angle turns at s L / A_3(q) on top of B(q) u.
        Shape (..., 3)."""
        A = self.A(q)
        out = np.zeros(A.shape)
        out[..., -1] = self.momentum_scale() * np.asarray(L, float) / A[..., -1]
        return out

    # ---- the VCC design (eqs. 4-11) ------------------------------------------------------------
    # In all three systems of the paper H fixes one actuated coordinate at its target
    # (eqs. 22, 36, 51) and N is the other actuated coordinate (eqs. 30, 48, 55); only F differs.
    def _unit(self, q: ArrayLike, e: tuple[float, ...]) -> np.ndarray:
        e = np.array(e)
        if np.ndim(q) == 1:  # one state (the MuJoCo loop): skip the broadcast, ~10 us a call
            return e
        return np.broadcast_to(e, np.shape(q)).copy()

    def _H(self, x: tuple) -> Any:
        return x[self._iH] - self._qr[self._iH]

    def H(self, q: ArrayLike) -> np.ndarray:
        """Control constraint H(q) = q_c - q_c,r of the constrained coordinate (eq. 4)."""
        return scalar(self._H(coords(q)))

    def _dH(self, x: tuple) -> tuple[float, float, float]:
        return self._eH

    def dH(self, q: ArrayLike) -> np.ndarray:
        """Gradient dH/dq, shape (..., 3)."""
        return self._unit(q, self._eH)

    @abstractmethod
    def _F(self, x: tuple) -> Any:
        """First integral at coordinates x."""

    def F(self, q: ArrayLike) -> np.ndarray:
        """First integral of the constrained system (eq. 7)."""
        return scalar(self._F(coords(q)))

    @abstractmethod
    def _dF(self, x: tuple) -> tuple:
        """Components of dF/dq at coordinates x."""

    def dF(self, q: ArrayLike) -> np.ndarray:
        """Gradient dF/dq, equal to the constrained Pfaffian row A_hat (eq. 6), shape (..., 3)."""
        return vector(self._dF(coords(q)))

    def _N(self, x: tuple) -> Any:
        return x[self._iN]

    def N(self, q: ArrayLike) -> np.ndarray:
        """Zero dynamics of stage 1: the free actuated coordinate, which stage 2 steers."""
        return scalar(self._N(coords(q)))

    def _dN(self, x: tuple) -> tuple[float, float, float]:
        return self._eN

    def dN(self, q: ArrayLike) -> np.ndarray:
        """Gradient dN/dq, shape (..., 3)."""
        return self._unit(q, self._eN)

    # ---- checks ------------------------------------------------------------------------------
    def momentum_scale(self) -> float | np.ndarray:
        """Factor s with L = A(q) q_dot / s for the physical angular momentum (1 if none)."""
        return 1.0
