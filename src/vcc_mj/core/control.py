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

from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike

from .stages import Segment, Stage
from .systems.base import ReducedSystem

#: Relative displacement of H used to evaluate the P1 limit of det(R1)/H at the target: the
#: margin is smooth in H, so the one-sided value differs from the limit by O(1e-6) relative.
_LIMIT_STEP = 1e-6


class Controller(Protocol):
    """What the closed loop needs of a controller; :class:`VCCController` is one.

    A controller is designed on a reduced model (``system``: coordinates, inputs, target); the
    loop, the supervisor and the plants know nothing else of it.
    """

    system: ReducedSystem

    def command(self, q: np.ndarray, segment: Segment) -> tuple[np.ndarray, np.ndarray]:
        """Input u of shape (..., 2) at states q (..., 3) in a schedule segment, and the
        determinant of the decoupling matrix the law inverts there, shape (...)."""
        ...

    def singularity_margin(self, q: np.ndarray, det: np.ndarray) -> np.ndarray:
        """A signed margin that crosses zero on a singularity the law cannot pass (the P2
        guard watches it in stage 1), from the ``det`` that :meth:`command` returned."""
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


def _rows_times_B(rows: tuple[np.ndarray, np.ndarray], B: np.ndarray) -> np.ndarray:
    """[row0; row1] @ B for stacked rows of shape (..., 3) and B of shape (..., 3, 2)."""
    R = np.empty((*B.shape[:-2], 2, 2))
    R[..., 0, :] = np.einsum("...i,...ij->...j", rows[0], B)
    R[..., 1, :] = np.einsum("...i,...ij->...j", rows[1], B)
    return R


def det2(R: np.ndarray) -> np.ndarray:
    """Determinants of stacked 2x2 matrices, shape (...)."""
    return R[..., 0, 0] * R[..., 1, 1] - R[..., 0, 1] * R[..., 1, 0]


def solve2(R: np.ndarray, rhs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Solve the 2x2 systems R u = rhs (Cramer's rule, vectorised). Returns (u, det R)."""
    det = det2(R)
    with np.errstate(divide="ignore", invalid="ignore"):
        u0 = (R[..., 1, 1] * rhs[..., 0] - R[..., 0, 1] * rhs[..., 1]) / det
        u1 = (R[..., 0, 0] * rhs[..., 1] - R[..., 1, 0] * rhs[..., 0]) / det
    return np.stack([u0, u1], axis=-1), det


def scale_to_limit(u: np.ndarray, u_limit: float) -> np.ndarray:
    """u times min(1, u_limit / max_i |u_i|): the same direction of q_dot, at most u_limit fast.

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
        factor = np.where(peak > u_limit, u_limit / peak, 1.0)
        return u * factor


def limit_second_row(u_H: np.ndarray, u_N: np.ndarray, u_limit: float) -> np.ndarray:
    """u_H + sigma u_N with the largest sigma in [0, 1] that keeps max_i |u_i| <= u_limit.

    For stages 0 and 2, where u = R2^{-1} [rate of H, rate of N] is split into the part that
    drives H (u_H) and the part that steers N (u_N): a fast N is slowed first, and the decay of
    H -- on whose zero F = F0 is invariant -- keeps its rate lambda1. Only if u_H alone is too
    fast is it scaled as :func:`scale_to_limit` does.
    """
    u_H, u_N = np.asarray(u_H, float), np.asarray(u_N, float)
    with np.errstate(divide="ignore", invalid="ignore"):
        # per input: the sigma at which |u_H + sigma u_N| reaches u_limit (inf where u_N = 0)
        bound = np.where(u_N > 0, (u_limit - u_H) / u_N, (-u_limit - u_H) / u_N)
        bound = np.where(u_N == 0, np.inf, bound)
    sigma = np.clip(np.min(bound, axis=-1, keepdims=True), 0.0, 1.0)
    sigma = np.where(np.isnan(sigma), 1.0, sigma)  # non-finite inputs stay non-finite below
    return scale_to_limit(u_H + sigma * u_N, u_limit)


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

    def R1(self, q: ArrayLike) -> np.ndarray:
        """Stage-1 decoupling matrix of eq. (15)."""
        s = self.system
        return _rows_times_B((s.dH(q), s.dF(q)), s.B(q))

    def R2(self, q: ArrayLike) -> np.ndarray:
        """Stage-2 decoupling matrix of eq. (19)."""
        s = self.system
        return _rows_times_B((s.dH(q), s.dN(q)), s.B(q))

    def command(self, q: np.ndarray, segment: Segment) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`input` in a schedule segment (the :class:`Controller` interface)."""
        return self.input(q, segment.stage, lambda2=segment.lambda2, H_ref=segment.H_ref)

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

        Returns
        -------
        u, det
            input of shape (..., 2), limited to ``u_limit`` if one is set; det(R1) or det(R2)
            of shape (...).
        """
        s, g = self.system, self.gains
        q = np.asarray(q, float)
        H = s.H(q)
        rhs = np.empty((*H.shape, 2))
        if stage == Stage.STAGE1:
            lam2 = g.lambda2 if lambda2 is None else lambda2
            rhs[..., 0] = -g.lambda1 * H
            rhs[..., 1] = -lam2 * (s.F(q) - s.F0)
            u, det = solve2(self.R1(q), rhs)
            if self.u_limit is not None:
                u = scale_to_limit(u, self.u_limit)
            return u, det
        if stage == Stage.STAGE2:
            rhs[..., 0] = -g.lambda1 * H
            rhs[..., 1] = -g.lambda3 * (s.N(q) - s.N0)
        elif stage == Stage.DEPARTURE:
            rhs[..., 0] = -g.lambda1 * (H - H_ref)
            rhs[..., 1] = 0.0
        else:
            raise ValueError(f"stage must be 0, 1 or 2, got {stage!r}")
        R2 = self.R2(q)
        u, det = solve2(R2, rhs)
        if self.u_limit is not None:
            only_H = rhs.copy()
            only_H[..., 1] = 0.0
            u_H, _ = solve2(R2, only_H)
            u = limit_second_row(u_H, u - u_H, self.u_limit)
        return u, det

    def p2_margin(self, q: ArrayLike) -> np.ndarray:
        """det(R1) / H: the part of det(R1) that is *not* the expected P1 zero at H = 0.

        For the chained form it is -1; for the hopping robot D/(l a a_hat) -> -m1 (h1 + h2 cos
        psi)/(a a_hat) (eq. 44-45); for the space robot D/((psi1 - psi1r) a a_hat). It crossing zero
        is the singularity of P2 (the D = 0 curves of Fig. 5).
        """
        return self.p2_margin_from_det(q, det2(self.R1(q)))

    def p2_margin_from_det(self, q: ArrayLike, det_R1: ArrayLike) -> np.ndarray:
        """:meth:`p2_margin` from a det(R1) already at hand (``input(q, 1)`` returns it)."""
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.asarray(det_R1, float) / self.system.H(q)


def reference_margin(controller: VCCController) -> float:
    """det(R1)/H at the target, in the limit H -> 0 (the paper's L of eq. 45, normalised).

    Evaluated one small step off the control constraint, along the gradient of H.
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
