"""Departure motion before stage 1 when the run starts on the control constraint, H(q0) = 0.

Stage 1 (eq. 16) divides by det(R1), which has the factor H (problem P1), so it cannot start at
H = 0. The paper (Section 2.3, after eq. 28) asks for "an additional control before VCC so as to
leave q2 from q_r2". With ``schedule.depart: true`` the schedule begins with stage 0 of
:mod:`vcc_mj.vcc` -- H_dot = -lambda1 (H - H_ref) with the zero dynamics N held -- and hands
over to the configured schedule once |H| has reached ``DEPART_FRACTION`` of |H_ref|
(ln(10)/lambda1 seconds in the reduced model). |H_ref| is ``schedule.departure``; its sign is the
side of the control constraint where stage 1 starts farthest from a P2 singular curve. The
departure time counts against ``simulation.T``; the configured schedule's times (Ts, ...) are
measured from the end of the departure.

Without ``schedule.depart`` a start with H(q0) = 0 is refused when the config is loaded.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from .schedule import Schedule, Segment
from .vcc import STAGE_DEPARTURE, VCCController

#: Stage 0 ends when |H| reaches this fraction of |H_ref| (exponential approach never ends).
DEPART_FRACTION = 0.9
#: Stage 0 lasts at most this many time constants 1/lambda1 (reached after ln 10 = 2.3).
DEPART_MAX_TIME_CONSTANTS = 10.0

#: Lower bounds of coordinates that the departure must respect (the hopping leg length l >= 0).
COORDINATE_LOWER_BOUNDS: dict[str, dict[str, float]] = {"hopping_robot": {"l": 0.0}}


def departure_direction(controller: VCCController, q0: np.ndarray, size: float) -> float:
    """+1 or -1: the sign of H_ref giving the larger P2 margin on the target's side."""
    s = controller.system
    g = np.asarray(s.dH(q0), float)
    e = g / float(g @ g)
    from .guards import reference_margin

    m_target = reference_margin(controller)
    bounds = COORDINATE_LOWER_BOUNDS.get(s.name, {})
    best, best_score = 1.0, -math.inf
    for sign in (1.0, -1.0):
        qc = np.asarray(q0, float) + sign * size * e
        if any(qc[s.coordinates.index(c)] < lo for c, lo in bounds.items()):
            continue
        with np.errstate(all="ignore"):
            m = float(controller.p2_margin(qc))
        if not math.isfinite(m):
            continue
        score = abs(m) if np.sign(m) == np.sign(m_target) else -1.0 / (abs(m) + 1e-300)
        if score > best_score:
            best, best_score = sign, score
    return best


class DepartureSchedule(Schedule):
    """Wraps a schedule: stage 0 first if |H(q0)| <= H_tol, then the wrapped schedule, shifted.

    Parameters
    ----------
    inner
        the configured schedule (fixed, event, ...).
    controller
        the run's controller (its system gives H; its lambda1 the departure rate).
    size
        |H_ref| of the departure (``schedule.departure``).
    H_tol
        |H(q0)| at or below this counts as on the constraint (``schedule.H_tol``).
    """

    def __init__(
        self, inner: Schedule, controller: VCCController, *, size: float, H_tol: float
    ) -> None:
        self.inner = inner
        self.controller = controller
        self.size, self.H_tol = float(size), float(H_tol)
        self.offset = 0.0
        self.H_ref: float | None = None
        self._departure: Segment | None = None
        self._inner_seg: Segment | None = None

    def _shift(self, seg: Segment | None) -> Segment | None:
        self._inner_seg = seg
        if seg is None or self.offset == 0.0:
            return seg
        return dataclasses.replace(seg, t_end=seg.t_end + self.offset)

    def start(self, t0: float, q0: np.ndarray) -> Segment:
        s = self.controller.system
        if abs(float(s.H(q0))) > self.H_tol:
            return self._shift(self.inner.start(t0, q0))
        H_ref = departure_direction(self.controller, np.asarray(q0, float), self.size) * self.size
        self.H_ref = H_ref
        level = DEPART_FRACTION * abs(H_ref)

        def reached(q: np.ndarray) -> float:
            return level - abs(float(s.H(q)))

        lam1 = self.controller.gains.lambda1
        self._t0 = float(t0)
        self._departure = Segment(
            STAGE_DEPARTURE, t0 + DEPART_MAX_TIME_CONSTANTS / lam1, reached, H_ref=H_ref
        )
        return self._departure

    def advance(self, t: float, q: np.ndarray, seg: Segment) -> Segment | None:
        if self._departure is not None and seg is self._departure:
            self._departure = None
            self.offset = float(t) - self._t0
            return self._shift(self.inner.start(self._t0, q))
        inner_seg = self._inner_seg if self._inner_seg is not None else seg
        return self._shift(self.inner.advance(t - self.offset, q, inner_seg))


__all__ = ["COORDINATE_LOWER_BOUNDS", "DEPART_FRACTION", "DepartureSchedule", "departure_direction"]
