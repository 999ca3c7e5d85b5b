"""vcc-mj: Variable Constraint Control of underactuated free-flying robots, on reduced models and
on full MuJoCo multibody models."""

from __future__ import annotations

__version__ = "0.1.0"
