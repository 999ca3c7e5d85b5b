"""Elementary functions of a float or an array, with numpy's IEEE results on both.

The formulas of the core are written once and evaluated either on arrays (a batch) or on plain
Python floats (one state of a single run's closed loop, where numpy's per-call overhead on 0-d
arrays costs ~50x the arithmetic). On floats they give the same IEEE results as numpy's loops:
+, -, *, / and sqrt are correctly rounded in both, numpy's float64 cos and sin are libm's (as
math's are), floor is exact. arctan2 is not: numpy's SIMD loop rounds differently from libm's
atan2, so floats go through the numpy ufunc too. Squares of states are x * x (numpy computes
x**2 of an array as x * x, while pow(x, 2) of a float may round differently).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np


def cos(x: Any) -> Any:
    """cos of a float (math) or an array (numpy)."""
    return math.cos(x) if type(x) is float else np.cos(x)


def sin(x: Any) -> Any:
    """sin of a float (math) or an array (numpy)."""
    return math.sin(x) if type(x) is float else np.sin(x)


def atan2(y: Any, x: Any) -> Any:
    """numpy's arctan2 (also of floats: its rounding, not libm's)."""
    if type(y) is float and type(x) is float:
        return float(np.arctan2(y, x))
    return np.arctan2(y, x)


def floor(x: Any) -> Any:
    """floor of a float (as a float) or an array."""
    return float(math.floor(x)) if type(x) is float else np.floor(x)


def sq(x: Any) -> Any:
    """x * x of a float state, x**2 otherwise (the square numpy takes of an array)."""
    return x * x if type(x) is float else x**2


def _ieee_quotient(a: float, b: float) -> float:
    """a / b for b == 0 as IEEE 754 (and numpy) has it: +-inf, or NaN for 0/0 and NaN/0."""
    if a != a or a == 0.0:
        return math.nan
    return math.copysign(math.inf, a) * math.copysign(1.0, b)


def div(a: Any, b: Any) -> Any:
    """a / b; a float divided by zero gives numpy's +-inf or NaN (and its warning), not an
    exception."""
    try:
        return a / b
    except ZeroDivisionError:
        return float(np.float64(a) / b)


def div_quiet(a: Any, b: Any) -> Any:
    """:func:`div` where numpy's warnings are off (the law's divisions by det)."""
    try:
        return a / b
    except ZeroDivisionError:
        return _ieee_quotient(a, b)


def plain(v: Any) -> Any:
    """A 0-d value as a Python float, an array as it is."""
    return float(v) if np.ndim(v) == 0 else v


__all__ = ["atan2", "cos", "div", "div_quiet", "floor", "plain", "sin", "sq"]
