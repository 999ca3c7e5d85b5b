"""vcc-mj: Variable Constraint Control of underactuated free-flying robots, on reduced models and
on full MuJoCo multibody models.

The public API (documented in docs/api.md)::

    import vcc_mj

    cfg = vcc_mj.load("space_robot", {"gains.lambda2": 8})   # a bundled scenario, overridden
    res = vcc_mj.simulate(cfg, "reduced")                     # or "mujoco"
    res.status, res.metrics()["theta_error"]                  # converged / not_converged ...
    vcc_mj.write_outputs(cfg, res, "out/space")               # metrics.json, trajectory.csv, PNG

=====================  ======================================================================
:func:`scenarios`      bundled scenario names
:func:`load`           read and validate a scenario, with overrides (:class:`Config`)
:func:`override`       a scenario with some keys changed
:func:`check`          the diagnosis before a run (:class:`Diagnosis`)
:func:`simulate`       one run on the reduced or the MuJoCo model (:class:`SimulationResult`)
:func:`write_outputs`  a result's files (:class:`RunOutput`)
:func:`run`            simulate and write, as ``vcc-mj run`` does
:func:`render_video`   an MP4 of a run, offscreen (:class:`VideoReport`)
:func:`export_mjcf`    the MJCF of the MuJoCo model a run uses
:func:`read_trajectory` a run's trajectory.csv, .parquet or .h5: columns and units
=====================  ======================================================================

Names are imported on first use, so ``import vcc_mj`` stays cheap (the command line's start).
"""

from __future__ import annotations

# Importing the package has no side effect: MuJoCo's OpenGL backend (MUJOCO_GL) is chosen where
# something renders (gl_backend.py).
__version__ = "0.1.0"

#: public name -> module that defines it (imported on first access, PEP 562)
_EXPORTS = {
    "scenarios": "api",
    "load": "api",
    "override": "api",
    "check": "api",
    "simulate": "api",
    "write_outputs": "api",
    "run": "api",
    "render_video": "api",
    "export_mjcf": "api",
    "MODELS": "api",
    "read_trajectory": "trajectory_formats",
    "Config": "config",
    "SimulationResult": "result",
    "RunOutput": "runner",
    "Diagnosis": "diagnosis",
    "VideoReport": "video",
    "ConfigError": "errors",
    "RunFailure": "errors",
}

__all__ = ["__version__", *_EXPORTS]


def __getattr__(name: str) -> object:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'vcc_mj' has no attribute {name!r}")
    import importlib

    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value  # later accesses skip this function
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *_EXPORTS})
