"""The generic Variable Constraint Control law (Section 2.2), shared by every system and model.

Stage 1 (eqs. 14-16) imposes the decay models H_dot = -lambda1 H and F_dot = -lambda2 (F - F0):
    u = -R1^{-1} [lambda1 H, lambda2 (F - F0)],   R1 = [dH/dq; dF/dq] B(q).
Stage 2 (eqs. 17-19) keeps H_dot = -lambda1 H and steers the zero dynamics,
N_dot = -lambda3 (N - N0):
    u = -R2^{-1} [lambda1 H, lambda3 (N - N0)],   R2 = [dH/dq; dN/dq] B(q).
Stage 0 is the departure motion the paper asks for when H(q0) = 0 (Section 2.3): it moves H to a
small offset with N held, so that stage 1 starts where R1 is regular.

The closed forms (27), (42) and (53) are not coded anywhere: they come out of this one law, and
tests/test_vcc_core.py checks that they do.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
from numpy.typing import ArrayLike

from .floatmath import div_quiet
from .stages import Segment, Stage
from .systems.base import ReducedSystem, coords, vector

#: Relative displacement of H used to evaluate the P1 limit of det(R1)/H at the target: the
#: margin is smooth in H, so the one-sided value differs from the limit by O(1e-6) relative.
_LIMIT_STEP = 1e-6

# plain ints: comparing with an IntEnum member costs a lookup and a call per input
_DEPARTURE, _STAGE1, _STAGE2 = int(Stage.DEPARTURE), int(Stage.STAGE1), int(Stage.STAGE2)


class Controller(Protocol):
    """What the closed loop needs of a controller; :class:`VCCController` is one.

    A controller is designed on a reduced model (``system``: coordinates, inputs, target); the
    loop, the supervisor and the plants know nothing else of it.
    """

    system: ReducedSystem

    def command(self, q: np.ndarray, segment: Segment) -> tuple[np.ndarray, np.ndarray]:
        """Input u of shape (..., 2) at states q (..., 3) in a schedule segment, and the
        determinant of the decoupling matrix the law inverts there, shape (...). u is a new
        array at every call (the supervisor hands a single run's on without copying it)."""
        ...

    def singularity_margin(self, q: np.ndarray, det: np.ndarray) -> np.ndarray:
        """A signed margin that crosses zero on a singularity the law cannot pass (the P2
        guard watches it in stage 1), from the ``det`` that :meth:`command` returned."""
        ...

    def p2_margin(self, q: np.ndarray) -> np.ndarray:
        """The same margin at states q alone (trajectories, the guard's reference values at a
        stage-1 start and at the target); NaN for a controller without one (the baselines of
        :mod:`vcc_mj.core.baselines`, which invert no decoupling matrix)."""
        ...


@dataclass(frozen=True)
class Gains:
    """Decay rates of the VCC decay models [1/s]: eq. (8) and eq. (10)."""

    lambda1: float
    lambda2: float
    lambda3: float

    @classmethod
    def from_dict(cls, d: dict[str, float]) -> Gains:
        """From a mapping with keys lambda1, lambda2, lambda3 (values may be (B,) arrays)."""
        return cls(*(v if np.ndim(v) else float(v) for v in (d[k] for k in cls._KEYS)))

    _KEYS = ("lambda1", "lambda2", "lambda3")


def _rows_times_B(rows: tuple[tuple, tuple], B: tuple) -> tuple[tuple, tuple]:
    """[row0; row1] @ B, component by component: rows of three components, B as three rows of
    two (floats for one state, arrays for a batch). Each entry is the sum over i in order."""
    (r00, r01, r02), (r10, r11, r12) = rows
    (b00, b01), (b10, b11), (b20, b21) = B
    return (
        (r00 * b00 + r01 * b10 + r02 * b20, r00 * b01 + r01 * b11 + r02 * b21),
        (r10 * b00 + r11 * b10 + r12 * b20, r10 * b01 + r11 * b11 + r12 * b21),
    )


def _det(R: tuple[tuple, tuple]):
    (a, b), (c, d) = R
    return a * d - b * c


def _cramer(R: tuple[tuple, tuple], r0, r1):
    """u0, u1 of R u = (r0, r1) and det R (Cramer's rule); NaN and inf where det R = 0."""
    (a, b), (c, d) = R
    det = _det(R)
    return div_quiet(d * r0 - b * r1, det), div_quiet(a * r1 - c * r0, det), det


def _solve(R: tuple[tuple, tuple], r0, r1):
    """:func:`_cramer` with numpy's warnings off for arrays (floats warn of nothing: no
    context to enter, which costs three calls on the single run's path)."""
    if type(r0) is float and type(r1) is float and type(R[0][0]) is float:
        return _cramer(R, r0, r1)
    with np.errstate(divide="ignore", invalid="ignore"):
        return _cramer(R, r0, r1)


def _entries(R: np.ndarray) -> tuple[tuple, tuple]:
    return (R[..., 0, 0], R[..., 0, 1]), (R[..., 1, 0], R[..., 1, 1])


def _matrix(R: tuple[tuple, tuple]) -> np.ndarray:
    return np.stack([vector(R[0]), vector(R[1])], axis=-2)


def det2(R: np.ndarray) -> np.ndarray:
    """Determinants of stacked 2x2 matrices, shape (...)."""
    return _det(_entries(R))


def solve2(R: np.ndarray, rhs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Solve the 2x2 systems R u = rhs (Cramer's rule, vectorised). Returns (u, det R)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        u0, u1, det = _cramer(_entries(R), rhs[..., 0], rhs[..., 1])
    return np.stack([u0, u1], axis=-1), det


def _nan_max(a, b):
    """max(a, b), NaN if either is (np.maximum; for floats as well)."""
    if type(a) is float and type(b) is float:
        return a if (a >= b or a != a) else b
    return np.maximum(a, b)


def _nan_min(a, b):
    """min(a, b), NaN if either is (np.minimum; for floats as well)."""
    if type(a) is float and type(b) is float:
        return a if (a <= b or a != a) else b
    return np.minimum(a, b)


def _limit_factor(peak, u_limit: float):
    """min(1, u_limit / peak): 1 where peak <= u_limit or is NaN."""
    if type(peak) is float:
        return div_quiet(u_limit, peak) if peak > u_limit else 1.0
    return np.where(peak > u_limit, u_limit / peak, 1.0)


def _sigma_bound(u_H, u_N, u_limit: float):
    """Per input: the sigma at which |u_H + sigma u_N| reaches u_limit (inf where u_N = 0)."""
    if type(u_H) is float and type(u_N) is float:
        if u_N > 0:
            return (u_limit - u_H) / u_N
        if u_N == 0:
            return math.inf
        return (-u_limit - u_H) / u_N
    bound = np.where(u_N > 0, (u_limit - u_H) / u_N, (-u_limit - u_H) / u_N)
    return np.where(u_N == 0, np.inf, bound)


def _sigma(bound):
    """The smallest bound clipped to [0, 1]; 1 where it is NaN (non-finite inputs stay so)."""
    if type(bound) is float:
        if bound != bound:
            return 1.0
        return 0.0 if bound <= 0.0 else (1.0 if bound >= 1.0 else bound)
    sigma = np.clip(bound, 0.0, 1.0)
    return np.where(np.isnan(sigma), 1.0, sigma)


def scale_to_limit(u: np.ndarray, u_limit: float | np.ndarray) -> np.ndarray:
    """u times min(1, u_limit / max_i |u_i|): the same direction of q_dot, at most u_limit fast
    (``u_limit`` one number, or one per row of u with shape (..., 1)).

    The closed loop q_dot = B(q) u(q) is autonomous, so multiplying u by a positive function of
    q only re-times it: the path through q is the law's own, and a stage that ends on a state
    condition (an event, not a fixed time) ends at the same state, while the speed stays within
    the actuators' range (clipping each input separately would turn q_dot off the path).
    Equivalently, all decay rates lambda1..3 are scaled by one factor wherever the law is too
    fast. Non-finite inputs stay non-finite, so the run's guards still see a singularity.
    """
    u = np.asarray(u, float)
    peak = np.max(np.abs(u), axis=-1, keepdims=True)
    with np.errstate(divide="ignore", invalid="ignore"):
        return u * _limit_factor(peak, u_limit)


def _scale_to_limit(u0, u1, u_limit: float):
    """:func:`scale_to_limit` of two inputs given as components."""
    with _quiet(type(u0) is float and type(u1) is float):
        f = _limit_factor(_nan_max(abs(u0), abs(u1)), u_limit)
        return u0 * f, u1 * f


def limit_second_row(u_H: np.ndarray, u_N: np.ndarray, u_limit: float) -> np.ndarray:
    """u_H + sigma u_N with the largest sigma in [0, 1] that keeps max_i |u_i| <= u_limit.

    For stages 0 and 2, where u = R2^{-1} [rate of H, rate of N] is split into the part that
    drives H (u_H) and the part that steers N (u_N): a fast N is slowed first, and the decay of
    H -- on whose zero F = F0 is invariant -- keeps its rate lambda1. Only if u_H alone is too
    fast is it scaled as :func:`scale_to_limit` does.
    """
    u_H, u_N = np.asarray(u_H, float), np.asarray(u_N, float)
    with np.errstate(divide="ignore", invalid="ignore"):
        bound = _sigma_bound(u_H, u_N, u_limit)
    sigma = _sigma(np.min(bound, axis=-1, keepdims=True))
    return scale_to_limit(u_H + sigma * u_N, u_limit)


def _limit_second_row(uH0, uH1, uN0, uN1, u_limit: float):
    """:func:`limit_second_row` of two inputs given as components."""
    with _quiet(type(uH0) is float and type(uH1) is float and type(uN0) is float):
        bound = _nan_min(_sigma_bound(uH0, uN0, u_limit), _sigma_bound(uH1, uN1, u_limit))
    sigma = _sigma(bound)
    return _scale_to_limit(uH0 + sigma * uN0, uH1 + sigma * uN1, u_limit)


class _NoWarnings:
    """Nothing to switch off: float arithmetic warns of nothing (np.errstate costs ~2 us)."""

    def __enter__(self) -> None:
        return None

    def __exit__(self, *exc: object) -> None:
        return None


_NO_WARNINGS = _NoWarnings()


def _quiet(floats: bool) -> Any:
    """np.errstate(divide, invalid ignored) for arrays; nothing for floats."""
    return _NO_WARNINGS if floats else np.errstate(divide="ignore", invalid="ignore")


class VCCController:
    """VCC for one reduced system and one set of gains.

    ``controller(q, stage)`` returns the input u of shape (..., 2); ``q`` may be a batch.

    Parameters
    ----------
    system
        the reduced model with its design (H, F, N) for the target.
    gains
        lambda1, lambda2, lambda3 [1/s].
    u_limit
        optional bound on max_i |u_i| [the inputs' units]: stage 1 scales both inputs by one
        factor (:func:`scale_to_limit`, the path is kept), stages 0 and 2 slow the steering of N
        first (:func:`limit_second_row`, H keeps its decay). ``None``: the paper's law unchanged.
    """

    def __init__(
        self, system: ReducedSystem, gains: Gains, *, u_limit: float | None = None
    ) -> None:
        self.system = system
        self.gains = gains
        self.u_limit = u_limit

    def _R(self, x: tuple, second: tuple) -> tuple[tuple, tuple]:
        """[dH/dq; second] B at coordinates x, as components."""
        s = self.system
        B = s._B(x)
        if type(B[2][0]) is float:
            return _rows_times_B((s._dH(x), second), B)
        with np.errstate(invalid="ignore", over="ignore"):  # as einsum: 0 * inf is NaN, quietly
            return _rows_times_B((s._dH(x), second), B)

    def R1(self, q: ArrayLike) -> np.ndarray:
        """Stage-1 decoupling matrix of eq. (15)."""
        x = coords(q)
        return _matrix(self._R(x, self.system._dF(x)))

    def R2(self, q: ArrayLike) -> np.ndarray:
        """Stage-2 decoupling matrix of eq. (19)."""
        x = coords(q)
        return _matrix(self._R(x, self.system._dN(x)))

    def command(self, q: np.ndarray, segment: Segment) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`input` in a schedule segment (the :class:`Controller` interface)."""
        return self.input(
            q, segment.stage, lambda2=segment.lambda2, H_ref=segment.H_ref, N_ref=segment.N_ref
        )

    def singularity_margin(self, q: np.ndarray, det: np.ndarray) -> np.ndarray:
        """The P2 margin det(R1)/H from det(R1) (:meth:`p2_margin_from_det`)."""
        return self.p2_margin_from_det(q, det)

    def input(
        self,
        q: ArrayLike,
        stage: int,
        *,
        lambda2: float | None = None,
        H_ref: float = 0.0,
        N_ref: float | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """The VCC input of a stage and the determinant of its decoupling matrix.

        Parameters
        ----------
        q
            state(s), shape (..., 3).
        stage
            0 (departure), 1 (eq. 16) or 2 (eq. 18).
        lambda2
            overrides the stage-1 gain lambda2 (schedules with stage-specific gains).
        H_ref
            target value of H in the departure stage.
        N_ref
            target value of N in the departure stage (None: N held, r = 0 in its row); the
            departure then moves both joints as stage 2 does, N_dot = -lambda3 (N - N_ref).

        Returns
        -------
        u, det
            input of shape (..., 2), limited to ``u_limit`` if one is set; det(R1) or det(R2)
            of shape (...).
        """
        u0, u1, det = self._law(coords(q), stage, lambda2, H_ref, N_ref)
        if type(u0) is float and type(u1) is float:  # one state, evaluated on floats
            return np.array([u0, u1]), np.float64(det)
        return np.stack([u0, u1], axis=-1), det

    def _law(
        self, x: tuple, stage: int, lambda2: float | None, H_ref: float, N_ref: float | None = None
    ) -> tuple[Any, Any, Any]:
        """:meth:`input` at coordinates x (floats or arrays): u0, u1, det."""
        s, g = self.system, self.gains
        H = s._H(x)
        if stage == _STAGE1:
            lam2 = g.lambda2 if lambda2 is None else lambda2
            r0 = -g.lambda1 * H
            r1 = -lam2 * (s._F(x) - s.F0)
            R = self._R(x, s._dF(x))
            u0, u1, det = _solve(R, r0, r1)
            if self.u_limit is not None:
                u0, u1 = _scale_to_limit(u0, u1, self.u_limit)
            return u0, u1, det
        if stage == _STAGE2:
            r0 = -g.lambda1 * H
            r1 = -g.lambda3 * (s._N(x) - s.N0)
        elif stage == _DEPARTURE:
            r0 = -g.lambda1 * (H - H_ref)
            r1 = 0.0 if N_ref is None else -g.lambda3 * (s._N(x) - N_ref)
        else:
            raise ValueError(f"stage must be 0, 1 or 2, got {stage!r}")
        R = self._R(x, s._dN(x))
        u0, u1, det = _solve(R, r0, r1)
        if self.u_limit is None:
            return u0, u1, det
        uH0, uH1, _ = _solve(R, r0, 0.0)
        u0, u1 = _limit_second_row(uH0, uH1, u0 - uH0, u1 - uH1, self.u_limit)
        return u0, u1, det

    def p2_margin(self, q: ArrayLike) -> np.ndarray:
        """det(R1) / H: the part of det(R1) that is *not* the expected P1 zero at H = 0.

        For the chained form it is -1; for the hopping robot D/(l a a_hat) -> -m1 (h1 + h2 cos
        psi)/(a a_hat) (eq. 44-45); for the space robot D/((psi1 - psi1r) a a_hat). It crossing zero
        is the singularity of P2 (the D = 0 curves of Fig. 5).
        """
        x = coords(q)
        return self._margin(x, _det(self._R(x, self.system._dF(x))))

    def p2_margin_from_det(self, q: ArrayLike, det_R1: ArrayLike) -> np.ndarray:
        """:meth:`p2_margin` from a det(R1) already at hand (``input(q, 1)`` returns it)."""
        return self._margin(coords(q), det_R1)

    def _margin(self, x: tuple, det_R1: Any) -> Any:
        H = self.system._H(x)
        if type(H) is float and isinstance(det_R1, float):
            return np.float64(div_quiet(float(det_R1), H))
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.asarray(det_R1, float) / H


def reference_margin(controller: Controller) -> float:
    """det(R1)/H at the target, in the limit H -> 0 (the paper's L of eq. 45, normalised).

    Evaluated one small step off the control constraint, along the gradient of H; NaN for a
    controller without a P2 margin (:meth:`Controller.p2_margin`).
    """
    s = controller.system
    qr = np.asarray(s.qr, float)
    g = np.asarray(s.dH(qr), float)
    step = _LIMIT_STEP * max(1.0, float(np.max(np.abs(qr))))
    with np.errstate(all="ignore"):
        return float(controller.p2_margin(qr + step * g / float(g @ g)))


__all__ = [
    "Controller",
    "Gains",
    "VCCController",
    "det2",
    "limit_second_row",
    "reference_margin",
    "scale_to_limit",
    "solve2",
]
