"""Choose MuJoCo's OpenGL backend when something renders.

MuJoCo reads ``MUJOCO_GL`` when ``mujoco`` is first imported. Importing ``vcc_mj`` leaves it
alone; the choice is made where rendering needs it: the command line makes it before a command
runs (a run may simulate, which imports MuJoCo, and then render its video), and the renderer
(:mod:`vcc_mj.render`) through :func:`prepare_rendering`, which also brings a MuJoCo imported
before the choice to the chosen backend. It imports nothing but the standard library.

- ``MUJOCO_GL`` unset or empty: use ``egl``, which works headless (servers, CI, ssh) and, with
  Mesa's software EGL, without a GPU. MuJoCo's own default (GLFW) needs a display.
- a value the user chose is kept, with two exceptions that would make ``import mujoco`` itself
  fail (MuJoCo 3/4 raise at import time, not when a renderer is created), which would take the
  simulation down with the video: a value MuJoCo does not know, and ``osmesa`` without libOSMesa.
  Then rendering is switched off (``MUJOCO_GL=disable``) so that the simulation still runs, and
  :func:`gl_note` says why the video will be skipped.
"""

from __future__ import annotations

import ctypes.util
import importlib
import os
import platform
import sys

#: Values of MUJOCO_GL that MuJoCo accepts, per OS (mujoco/rendering/classic/gl_context.py).
_OFF = ("disable", "disabled", "off", "false", "0")
_COMMON = ("enable", "enabled", "on", "true", "1", "glfw")
_BY_OS = {"Linux": ("egl", "osmesa", "glx"), "Windows": ("wgl",), "Darwin": ("cgl",)}

DEFAULT = "egl"

_note: str | None = None
_requested: str | None = None


def valid_values(system: str | None = None) -> tuple[str, ...]:
    """Values of ``MUJOCO_GL`` that MuJoCo accepts on ``system`` (default: this OS)."""
    system = platform.system() if system is None else system
    return (*_BY_OS.get(system, ()), *_COMMON, *_OFF)


def select_gl_backend() -> str:
    """Set ``MUJOCO_GL`` (if needed) and return the value MuJoCo will see.

    Idempotent. Has no effect on a MuJoCo that is already imported (see :func:`gl_note`).
    """
    global _note, _requested
    raw = os.environ.get("MUJOCO_GL")
    if _requested is None:
        _requested = raw
    value = (raw or "").strip().lower()
    if not value:
        os.environ["MUJOCO_GL"] = DEFAULT
        return DEFAULT
    if value in _OFF:
        if _note is None:  # else: switched off by an earlier call, which said why
            _note = f"MUJOCO_GL={raw!r} switches MuJoCo rendering off"
        return value
    if value not in valid_values():
        _note = (
            f"MUJOCO_GL={raw!r} is not a backend MuJoCo knows (on {platform.system()}: "
            f"{', '.join((*_BY_OS.get(platform.system(), ()), 'glfw'))}); rendering was switched "
            "off so that the simulation could run. Unset MUJOCO_GL to use EGL"
        )
        os.environ["MUJOCO_GL"] = "disable"
        return "disable"
    if value == "osmesa" and ctypes.util.find_library("OSMesa") is None:
        _note = (
            "MUJOCO_GL='osmesa' but libOSMesa is not installed; rendering was switched off so "
            "that the simulation could run. Install libosmesa6, or unset MUJOCO_GL to use EGL"
        )
        os.environ["MUJOCO_GL"] = "disable"
        return "disable"
    return value


def prepare_rendering() -> str:
    """Choose the backend (:func:`select_gl_backend`) just before a renderer is made.

    If MuJoCo was imported before the choice (a simulation ran first, with ``MUJOCO_GL``
    unset: MuJoCo then picked GLFW, which needs a display), its OpenGL context module is read
    again so that the renderer uses the chosen backend. Nothing else of MuJoCo depends on it.
    """
    value = select_gl_backend()
    ctx = sys.modules.get("mujoco.rendering.classic.gl_context")
    if _note is None and ctx is not None and getattr(ctx, "_MUJOCO_GL", value) != value:
        importlib.reload(ctx)
    return value


def gl_note() -> str | None:
    """Why rendering is known to be unavailable before trying, or None."""
    return _note


def requested_backend() -> str | None:
    """``MUJOCO_GL`` as the user set it (None if unset) before :func:`select_gl_backend`."""
    return _requested


__all__ = [
    "DEFAULT",
    "gl_note",
    "prepare_rendering",
    "requested_backend",
    "select_gl_backend",
    "valid_values",
]
