"""vcc-mj: Variable Constraint Control of underactuated free-flying robots, on reduced models and
on full MuJoCo multibody models."""

from __future__ import annotations

# MuJoCo reads MUJOCO_GL when it is first imported: choose a headless backend (EGL) before any
# module of this package can import mujoco. A user's own MUJOCO_GL is kept (see gl_backend.py).
from .gl_backend import select_gl_backend as _select_gl_backend

__version__ = "0.1.0"

_select_gl_backend()
