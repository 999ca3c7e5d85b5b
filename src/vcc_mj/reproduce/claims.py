"""The claim framework: a paper's statement, its measured numbers, criteria and a verdict
computed from them (never written by hand)."""

from __future__ import annotations

import math
import operator
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from enum import StrEnum
from typing import Any


# ---------------------------------------------------------------------------------------------
# claims, criteria, verdicts: pure
class Verdict(StrEnum):
    """Whether a claim reproduces: computed by :func:`verdict_of`, never written by hand."""

    YES = "yes"
    PARTLY = "partly"
    NO = "no"
    #: the reproduction was interrupted before this claim was measured: no finding either way
    INTERRUPTED = "interrupted"


_OPS: dict[str, Callable[[float, float], bool]] = {
    "<": operator.lt,
    "<=": operator.le,
    ">": operator.gt,
    ">=": operator.ge,
}


@dataclass(frozen=True)
class Criterion:
    """``quantity op bound``, e.g. ``Criterion("|θ − θr| at T [rad]", "<", 1e-4)``.

    A NaN value (a quantity the run could not measure) never satisfies a criterion.
    """

    quantity: str
    op: str
    bound: float

    def __post_init__(self) -> None:
        if self.op not in _OPS:
            raise ValueError(f"op must be one of {', '.join(_OPS)}, got {self.op!r}")

    def holds(self, value: float) -> bool:
        value = float(value)
        return not math.isnan(value) and bool(_OPS[self.op](value, float(self.bound)))

    def text(self) -> str:
        return f"{self.quantity} {self.op} {number_text(self.bound)}"


@dataclass(frozen=True)
class Check:
    """A criterion and the measured value it is applied to."""

    criterion: Criterion
    value: float

    @property
    def holds(self) -> bool:
        return self.criterion.holds(self.value)

    def text(self) -> str:
        c = self.criterion
        mark = "✓" if self.holds else "✗"
        return f"{c.quantity} = {number_text(self.value)} {c.op} {number_text(c.bound)} {mark}"

    def to_dict(self) -> dict[str, Any]:
        c = self.criterion
        return {
            "quantity": c.quantity,
            "op": c.op,
            "bound": c.bound,
            "value": self.value,
            "holds": self.holds,
        }


def verdict_of(checks: Sequence[Check]) -> Verdict:
    """YES if every check holds, NO if none does, PARTLY otherwise."""
    if not checks:
        raise ValueError("a claim needs at least one criterion to have a verdict")
    n = sum(c.holds for c in checks)
    if n == len(checks):
        return Verdict.YES
    return Verdict.NO if n == 0 else Verdict.PARTLY


@dataclass(frozen=True)
class Claim:
    """One line of the reproduction table. It has no verdict field: see :attr:`verdict`."""

    key: str
    topic: str
    paper: str
    measured: str
    checks: tuple[Check, ...]
    why: str = ""
    #: why the claim was not measured (an interruption); then the verdict is INTERRUPTED
    interrupted: str = ""

    @property
    def verdict(self) -> Verdict:
        if self.interrupted:
            return Verdict.INTERRUPTED
        return verdict_of(self.checks)

    def criterion_text(self) -> str:
        return "; ".join(c.text() for c in self.checks)

    def to_dict(self) -> dict[str, Any]:
        return {
            "key": self.key,
            "topic": self.topic,
            "paper": self.paper,
            "measured": self.measured,
            "criteria": [c.to_dict() for c in self.checks],
            "verdict": self.verdict.value,
            "why": self.why,
        }


def number_text(x: float) -> str:
    """3 significant digits; powers of ten as 1e-4 rather than 0.0001 or 1e-04."""
    x = float(x)
    if x == 0 or not math.isfinite(x) or 1e-2 <= abs(x) < 1e4:
        return f"{x:.3g}"
    mantissa, exponent = f"{x:.2e}".split("e")
    mantissa = mantissa.rstrip("0").rstrip(".")
    return f"{mantissa}e{int(exponent)}"
