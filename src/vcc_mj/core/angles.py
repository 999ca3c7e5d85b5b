"""Angles: errors of angular coordinates are taken modulo a full turn."""

from __future__ import annotations

import numpy as np


def wrap_angle(x: np.ndarray | float) -> np.ndarray | float:
    """Wrap to (-pi, pi] [rad]."""
    y = np.pi - np.mod(np.pi - np.asarray(x, float), 2 * np.pi)
    return float(y) if np.ndim(y) == 0 else y


__all__ = ["wrap_angle"]
