"""Small operations on per-run arrays that the supervisor, its guards and the plants share:
cheaper than numpy's for the few runs of a single run or a small batch."""

from __future__ import annotations

import numpy as np

from ..core.stages import Stage

NAN = float("nan")
STAGE1 = int(Stage.STAGE1)  # a plain int: comparing an int array with an IntEnum is slow

#: Up to this many runs, a bool array is reduced in Python (``b.any()`` costs ~1 us, most of a
#: single run's guard)
FEW = 8


def per_run_times(t: np.ndarray | float, B: int) -> np.ndarray:
    """t as a (B,) array (plants hand over one already; broadcast_to costs ~10 us)."""
    if isinstance(t, np.ndarray) and t.shape == (B,):
        return t
    return np.broadcast_to(np.asarray(t, float), (B,))


def any_true(b: np.ndarray) -> bool:
    """b.any() of a bool array over runs, cheaper for a few runs."""
    return True in b.tolist() if len(b) <= FEW else bool(b.any())


def all_true(b: np.ndarray) -> bool:
    """b.all() of a bool array over runs, cheaper for a few runs."""
    return False not in b.tolist() if len(b) <= FEW else bool(b.all())


def row_max(x: np.ndarray) -> np.ndarray:
    """Largest entry of each row of x (runs, columns); NaN if any is (np.maximum of the columns,
    folded in order: the same numbers for two columns as the paper robots' pairwise maximum)."""
    out = x[:, 0]
    for j in range(1, x.shape[1]):
        out = np.maximum(out, x[:, j])
    return out


def row_any(b: np.ndarray) -> np.ndarray:
    """Whether any entry of each row of the bool array b (runs, columns) is set."""
    out = b[:, 0]
    for j in range(1, b.shape[1]):
        out = out | b[:, j]
    return out


def nonzero(b: np.ndarray) -> np.ndarray:
    """np.flatnonzero(b) of a bool array (an empty int array without a call when none is set)."""
    return np.flatnonzero(b) if any_true(b) else NO_RUNS


NO_RUNS = np.zeros(0, int)
NO_RUNS.flags.writeable = False
ONE_RUN = np.zeros(1, int)  # the one run of a batch of one
ONE_RUN.flags.writeable = False


__all__ = [
    "FEW",
    "NAN",
    "NO_RUNS",
    "ONE_RUN",
    "STAGE1",
    "all_true",
    "any_true",
    "nonzero",
    "per_run_times",
    "row_any",
    "row_max",
]
