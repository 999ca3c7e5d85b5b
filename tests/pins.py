"""The tolerance policy of every pinned number (docs/testing.md states it and its evidence).

A pinned number was recorded on one machine and is compared on another, whose processor, BLAS
or library release rounds differently. It is compared at

    |actual - expected| <= max(floor, rel * |expected|)

with ``floor`` and ``rel`` of the quantity's kind below. Each floor is at least 100 times the
largest change that a start perturbed by +-1e-13 (relative) or another processor's rounding
made to any pinned quantity of its kind, and at least 1e4 times below the scale at which the
project claims anything of that quantity, so that rounding cannot break a pin and a change of
behaviour does. The suite proves both on the machine it runs on: every pinned scenario rerun
from perturbed starts moves each quantity by less than a tenth of its tolerance, and a change
of lambda1 by 1e-5 relative breaks at least one pin of every scenario
(tests/test_baseline.py).

Statuses, reasons, cycle counts, saturation counts and sample counts are compared exactly.
Bit-for-bit comparisons stay where two code paths run in one process (single run = batch, one
run = three copies, the fast path = the array path): those tests say so themselves.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum

import numpy as np


class Kind(Enum):
    """What a pinned quantity measures, which sets its tolerance."""

    ANGLE = "angle"  # rad: coordinates, theta and F errors, N excursions
    LENGTH = "length"  # m: the hopping robot's leg extension l
    RATE = "rate"  # rad/s or m/s: peak inputs and joint speeds
    TIME = "time"  # s: final times and switch times located by the reduced model's roots
    MOMENTUM = "momentum"  # kg m^2/s: the largest |L| about the centre of mass
    DRIFT = "drift"  # 1: angular momentum relative to the body's share
    COM = "com"  # m: centre-of-mass drift
    MARGIN = "margin"  # 1: the normalised P2 margin det(R1)/H
    COUNT = "count"  # exact: saturation counts, samples, cycles


@dataclass(frozen=True)
class Tolerance:
    """``|actual - expected| <= max(floor, rel |expected|)``; the floor in the kind's unit."""

    floor: float
    rel: float
    reason: str

    def bound(self, expected: float) -> float:
        return max(self.floor, self.rel * abs(expected))


#: The bound max(floor, rel |x|) of every pinned value is >= 100 x the largest change measured
#: (starts moved by +-1e-13; an AVX-512 machine's recording against an AVX2 machine's run) and
#: >= 1e4 x below the scale of the claims made of the quantity (docs/testing.md).
POLICY: dict[Kind, Tolerance] = {
    Kind.ANGLE: Tolerance(1e-9, 1e-9, "moved <= 1.1e-11 rad; theta is claimed to 1e-5 .. 1e-4 rad"),
    Kind.LENGTH: Tolerance(1e-9, 1e-9, "moved <= 4e-16 m; l is claimed to 1e-6 m"),
    Kind.RATE: Tolerance(
        1e-6, 1e-9, "moved <= 5.7e-9 rad/s (a peak set by a switch time); bounds are 5 rad/s"
    ),
    Kind.TIME: Tolerance(
        1e-5, 0.0, "event roots moved <= 4.8e-8 s; a MuJoCo switch by one control period"
    ),
    Kind.MOMENTUM: Tolerance(
        1e-11, 2e-3, "set by integration error: rounding moved it by <= 1.2e-5 of itself"
    ),
    Kind.DRIFT: Tolerance(1e-11, 2e-3, "as the momentum it divides; claimed to 1e-6 .. 1e-5"),
    Kind.COM: Tolerance(1e-10, 1e-5, "moved <= 7.3e-8 of itself; claimed to 1e-5 m"),
    Kind.MARGIN: Tolerance(
        1.2e-7, 0.0, "a minimum over control instants: 1.1e-9 under the noise; trips at 1e-3"
    ),
    Kind.COUNT: Tolerance(0.0, 0.0, "an integer: equal or a different behaviour"),
}

#: pinned metrics of a single run (metrics.json) and of a batch (BatchResult fields) -> kind
RUN_KINDS: dict[str, Kind] = {
    "final_time": Kind.TIME,
    "theta_error": Kind.ANGLE,
    "final_F_error": Kind.ANGLE,
    "switch_time": Kind.TIME,
    "switch_times": Kind.TIME,
    "max_abs_angular_momentum": Kind.MOMENTUM,
    "relative_momentum_drift": Kind.DRIFT,
    "com_drift": Kind.COM,
    "saturation_count": Kind.COUNT,
    "n_samples": Kind.COUNT,
    "peak_input": Kind.RATE,
}
BATCH_KINDS: dict[str, Kind] = {
    "t_final": Kind.TIME,
    "switch_time": Kind.TIME,
    "peak_u": Kind.RATE,
    "N_excursion": Kind.ANGLE,
    "min_margin": Kind.MARGIN,
    "peak_joint_speed": Kind.RATE,
    "max_abs_angular_momentum": Kind.MOMENTUM,
    "relative_momentum_drift": Kind.DRIFT,
    "cycles": Kind.COUNT,
}
#: coordinates measured in metres (every other coordinate is an angle or a dimensionless
#: chained-form coordinate of the same scale)
LENGTH_COORDINATES = frozenset({"l"})


def coordinate_kind(name: str) -> Kind:
    return Kind.LENGTH if name in LENGTH_COORDINATES else Kind.ANGLE


def tolerance(kind: Kind, expected: float, control_period: float | None = None) -> float:
    """The bound on |actual - expected|; a MuJoCo run's times get one control period."""
    if kind is Kind.TIME and control_period is not None:
        return max(POLICY[kind].bound(expected), control_period)
    return POLICY[kind].bound(expected)


@dataclass
class Comparison:
    """Every pinned quantity of one comparison: how far it is off, as a share of its bound."""

    rows: list[tuple[str, float, float, float]]  # (what, actual, expected, bound)

    def add(
        self, what: str, kind: Kind, actual, expected, control_period: float | None = None
    ) -> None:
        a = np.atleast_1d(np.asarray(actual, float))
        e = np.atleast_1d(np.asarray(expected, float))
        if a.shape != e.shape:
            self.rows.append((f"{what} (shape {a.shape} != {e.shape})", math.nan, math.nan, 0.0))
            return
        for i, (x, y) in enumerate(zip(a.ravel(), e.ravel(), strict=True)):
            name = what if a.size == 1 else f"{what}[{i}]"
            if math.isnan(x) and math.isnan(y):
                continue
            self.rows.append((name, float(x), float(y), tolerance(kind, y, control_period)))

    def worst(self) -> float:
        """The largest |actual - expected| / bound (inf where a bound of 0 is not met)."""
        out = 0.0
        for _, x, y, b in self.rows:
            d = abs(x - y)
            if math.isnan(d):
                return math.inf
            out = max(out, d / b if b > 0 else (0.0 if d == 0 else math.inf))
        return out

    def failures(self, share: float = 1.0) -> list[str]:
        """The rows off by more than ``share`` of their bound, as readable lines."""
        bad = []
        for what, x, y, b in self.rows:
            d = abs(x - y)
            if not d <= share * b:
                bad.append(f"{what}: {x!r} vs {y!r} (|diff| {d:.3g} > {share:g} x {b:.3g})")
        return bad
