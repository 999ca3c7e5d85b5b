"""Angles: errors of angular coordinates are taken modulo a full turn."""

from __future__ import annotations

from collections.abc import Collection

import numpy as np


def wrap_angle(x: np.ndarray | float) -> np.ndarray | float:
    """Wrap to (-pi, pi] [rad]."""
    y = np.pi - np.mod(np.pi - np.asarray(x, float), 2 * np.pi)
    return float(y) if np.ndim(y) == 0 else y


def wraps(coordinate: str, angles: Collection[str], whole_turns: Collection[str] = ()) -> bool:
    """Whether ``coordinate``'s target is an orientation, the same at every q_r + 2 pi k: an
    angle whose target is not taken literally (``target.whole_turns``). Its error is wrapped."""
    return coordinate in angles and coordinate not in whole_turns


__all__ = ["wrap_angle", "wraps"]
