"""Another processor's rounding on this one: transcendental functions that round differently.

numpy's SIMD kernels (AVX2 against AVX-512) and another libm differ by an ulp or so in sin, cos,
exp and the like; that is how a number recorded on one machine moves on another. Switching
numpy's AVX-512 kernels off shows it only on a machine that has them. With
``VCC_MJ_ROUNDING_NOISE=<seed>`` set, tests/conftest.py installs this module before anything is
imported: the functions below then return their result moved by one ulp, up or down, at random
per element -- on any processor. The pinned-number tests (tests/test_baseline.py) must pass under
it; tests that hold two code paths bit for bit cannot, and are not run with it.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

_NUMPY = ("sin", "cos", "tan", "arcsin", "arccos", "arctan", "arctan2", "exp", "log", "hypot")
_MATH = ("sin", "cos", "tan", "asin", "acos", "atan", "atan2", "exp", "log", "hypot")


class _Noisy:
    """A ufunc whose float64 results move by one ulp at random; all else is the ufunc's."""

    def __init__(self, ufunc: np.ufunc, rng: np.random.Generator) -> None:
        self._ufunc, self._rng = ufunc, rng

    def __getattr__(self, name: str) -> Any:
        return getattr(self._ufunc, name)

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        out = self._ufunc(*args, **kwargs)
        if isinstance(out, np.ndarray) and out.dtype == np.float64:
            if out.ndim == 0:
                return type(out)(_nudge(out, self._rng))
            nudged = _nudge(out, self._rng)
            if "out" in kwargs:
                out[...] = nudged
                return out
            return nudged
        if isinstance(out, np.float64):
            return np.float64(_nudge(np.asarray(out), self._rng))
        return out


def _nudge(y: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """y moved by one ulp towards +inf or -inf at random where it is finite and non-zero."""
    step = rng.integers(-1, 2, size=y.shape)  # -1, 0 or +1 ulp
    moved = np.where(step > 0, np.nextafter(y, np.inf), np.nextafter(y, -np.inf))
    keep = (step == 0) | ~np.isfinite(y) | (y == 0)
    return np.where(keep, y, moved)


def _noisy_math(f: Any, rng: np.random.Generator) -> Any:
    def g(*args: float) -> float:
        y = f(*args)
        step = int(rng.integers(-1, 2))
        if step == 0 or y == 0 or not math.isfinite(y):
            return y
        return math.nextafter(y, math.inf if step > 0 else -math.inf)

    g.__name__ = f.__name__
    return g


def install(seed: int) -> None:
    """Replace numpy's and math's transcendental functions by their one-ulp-noisy twins."""
    rng = np.random.default_rng(seed)
    for name in _NUMPY:
        setattr(np, name, _Noisy(getattr(np, name), rng))
    for name in _MATH:
        setattr(math, name, _noisy_math(getattr(math, name), rng))
