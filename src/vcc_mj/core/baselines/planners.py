"""How big a joint loop must be to turn the body by a given angle: the two baselines' plans.

Both start and end every loop at the target joints phi_r, so that a finished loop leaves the
joints where they must end and the body angle changed by the loop's holonomy
(:mod:`.curvature`). The outer loop (:class:`.schedule.BaselineSchedule`) re-plans from the
measured body angle after every loop.

Sinusoids (Murray & Sastry 1993; Murray, Li & Sastry 1994, ch. 8)
    u1 = a sin(omega t), u2 = b cos(omega t) for one period 2 pi / omega moves the joints around
    the ellipse phi_r + (a/omega (1 - cos omega t), b/omega sin omega t) and back. On the chained
    form (q3_dot = q2 u1: kappa = -1) the period changes q3 by exactly pi a b / omega^2 (checked
    against integration in tests/test_baselines.py). On the robots the method uses the same
    first-order (Lie bracket) estimate, delta theta ~ kappa(centre) x signed area =
    -kappa(c) pi a b / omega^2, and leaves its error to the next period.
Holonomy loops (Reyhanoglu & McClamroch 1992)
    a rectangle from phi_r -- phi1 out by h1 with phi2 held, phi2 by h2, phi1 back, phi2 back --
    whose h2 solves iint kappa dA = delta theta exactly on the model (Gauss-Legendre area
    integral of the curvature, root by brentq).

Loops are bounded by ``size1``, ``size2`` (the largest excursion of each joint from its target)
and may not cross a coordinate's lower bound (the hopping robot's leg l >= 0).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..systems.base import ReducedSystem
from .curvature import curvature, ellipse_area, rectangle_holonomy

#: h2 grid on which a rectangle's holonomy is bracketed before brentq refines it
_GRID = 65


@dataclass(frozen=True)
class SinusoidPlan:
    """One period: signed semi-axes a1, a2 [joint units], omega [rad/s], the centre, and the
    body-angle change the first-order estimate predicts [rad]."""

    c1: float
    c2: float
    a1: float
    a2: float
    omega: float
    predicted: float

    @property
    def amplitudes(self) -> tuple[float, float]:
        """(a, b) of u1 = a sin(omega t), u2 = b cos(omega t) [joint units / s]."""
        return self.omega * self.a1, self.omega * self.a2


@dataclass(frozen=True)
class RectanglePlan:
    """One rectangular loop from ``corner``: h1, h2 [joint units] and its exact holonomy on the
    model [rad]."""

    corner: tuple[float, float]
    h1: float
    h2: float
    predicted: float


def chained_form_period(a: float, b: float, omega: float) -> float:
    """Delta q3 of one period of u1 = a sin(omega t), u2 = b cos(omega t) on the chained form
    q3_dot = q2 u1: the integral of (q2(0) + b/omega sin) a sin over 2 pi / omega is
    pi a b / omega^2 (the q2(0) term integrates to zero)."""
    return math.pi * a * b / omega**2


def _sides(system: ReducedSystem, corner: tuple[float, float], reach: float, bounds) -> list[float]:
    """The signs of the first joint's excursion that keep it above its lower bound."""
    name = system.coordinates[0]
    lo = bounds.get(system.name, {}).get(name)
    return [s for s in (1.0, -1.0) if lo is None or corner[0] + s * reach >= lo - 1e-12]


def plan_sinusoid(
    system: ReducedSystem,
    corner: tuple[float, float],
    error: float,
    *,
    size1: float,
    size2: float,
    u_limit: float,
    bounds: dict[str, dict[str, float]],
) -> SinusoidPlan | None:
    """The period that turns the body by ``error`` [rad] by the first-order estimate, at most
    (size1, size2) in excursion (phi1 travels 2 |a1|, phi2 |a2| each way). The frequency is the
    one of the full-size loop at the speed bound, omega = u_limit / max(size1 / 2, size2); a
    smaller correction lowers the amplitudes a, b, not the period (as in Murray and Sastry,
    where omega is chosen and a b solves the displacement). None if the curvature vanishes at
    every allowed centre.

    The side of phi1 (sign of a1) is the one with the larger |kappa| at the centre; the sign of
    a2 makes the estimate's sign that of ``error``; the size is the smaller of the full loop and
    the one whose estimate is ``error`` (three fixed-point passes: the centre moves with it).
    """
    best: SinusoidPlan | None = None
    for side in _sides(system, corner, size1, bounds):
        rho = 1.0
        for _ in range(3):
            a1 = side * rho * 0.5 * size1
            k = float(curvature(system, corner[0] + a1, corner[1]))
            if k == 0.0 or not math.isfinite(k):
                break
            full = abs(k) * math.pi * (0.5 * size1) * size2
            rho = min(1.0, math.sqrt(abs(error) / full))
        else:
            a1 = side * rho * 0.5 * size1
            c1 = corner[0] + a1
            k = float(curvature(system, c1, corner[1]))
            # kappa * (-pi a1 a2) has the sign of error where a2 = -sign(error kappa a1) |a2|
            a2 = math.copysign(rho * size2, -error * k * a1)
            omega = u_limit / max(0.5 * size1, size2)
            plan = SinusoidPlan(c1, corner[1], a1, a2, omega, k * float(ellipse_area(a1, a2)))
            if best is None or abs(plan.predicted - error) < abs(best.predicted - error):
                best = plan
    return best


def plan_rectangle(
    system: ReducedSystem,
    corner: tuple[float, float],
    error: float,
    *,
    size1: float,
    size2: float,
    bounds: dict[str, dict[str, float]],
) -> RectanglePlan | None:
    """The rectangle from ``corner`` whose holonomy on the model is ``error`` [rad], or the one
    that comes closest within |h1| <= size1, |h2| <= size2. None if none turns the body.

    h1 = +-min(size1, sqrt(|error| / |kappa(corner)|)) (a near-square loop for a small error);
    for each allowed sign, h2 is the root of the holonomy minus ``error`` of smallest |h2|
    (bracketed on a grid, refined by brentq), else the grid's closest; of the two signs the one
    with an exact root and the shorter loop wins.
    """
    from scipy.optimize import brentq  # here, not at import: scipy.optimize takes 0.6 s

    k0 = abs(float(curvature(system, *corner)))
    reach = size1 if k0 == 0.0 else min(size1, math.sqrt(abs(error) / k0))
    grid = np.linspace(-size2, size2, _GRID)
    best: tuple[tuple[int, float], RectanglePlan] | None = None
    for side in _sides(system, corner, reach, bounds):
        h1 = side * reach
        g = rectangle_holonomy(system, corner, h1, grid) - error
        plan = None
        order = np.argsort(np.abs(grid))
        for j in order:  # the smallest |h2| first: look for a sign change next to it
            for jj in (j - 1, j + 1):
                if 0 <= jj < len(grid) and g[j] * g[jj] <= 0 and grid[j] * grid[jj] >= 0:
                    lo, hi = sorted((grid[j], grid[jj]))
                    h2 = brentq(
                        lambda h, h1=h1: float(rectangle_holonomy(system, corner, h1, h)) - error,
                        lo,
                        hi,
                        xtol=1e-12,
                    )
                    plan = RectanglePlan(corner, h1, h2, error)
                    break
            if plan is not None:
                break
        exact = plan is not None
        if plan is None:
            j = int(np.argmin(np.abs(g)))
            if grid[j] == 0.0:
                continue
            plan = RectanglePlan(corner, h1, float(grid[j]), float(g[j] + error))
        score = (0 if exact else 1, abs(plan.h2) if exact else abs(plan.predicted - error))
        if best is None or score < best[0]:
            best = (score, plan)
    return None if best is None else best[1]


__all__ = [
    "RectanglePlan",
    "SinusoidPlan",
    "chained_form_period",
    "plan_rectangle",
    "plan_sinusoid",
]
