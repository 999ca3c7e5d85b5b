"""The public Python API, re-exported by :mod:`vcc_mj` (``import vcc_mj``).

Each function is a thin, documented door to the one implementation the command line uses:
``vcc-mj run`` is :func:`load` + :func:`run`; ``vcc-mj check`` is :func:`check`; ``vcc-mj
export-mjcf`` is :func:`export_mjcf`. docs/api.md shows them at work (its examples are run by
the tests).
"""

from __future__ import annotations

import json
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .sim.kinds import MODELS

if TYPE_CHECKING:
    from .config import Config
    from .diagnosis import Diagnosis
    from .result import SimulationResult
    from .runner import RunOutput
    from .video import VideoReport

#: the models a scenario runs on


def scenarios() -> list[str]:
    """Names of the bundled scenarios (``vcc-mj list``), e.g. ``"space_robot"``.

    Returns
    -------
    list of str
        names that :func:`load` accepts.
    """
    from .config import bundled_config_names

    return bundled_config_names()


def _override_items(
    overrides: Mapping[str, Any] | Sequence[str] | None,
) -> tuple[list[str], list[str]]:
    """The overrides as ``--set`` strings, and how a Python caller names each one."""
    if overrides is None:
        return [], []
    if isinstance(overrides, str):
        return [overrides], [f"overrides={overrides!r}"]
    if isinstance(overrides, Mapping):
        # JSON is YAML: numbers stay numbers, "-0.6*pi" stays an expression, {..} a mapping
        items = [f"{key}={json.dumps(value)}" for key, value in overrides.items()]
        return items, [f"overrides[{key!r}]" for key in overrides]
    items = [str(item) for item in overrides]
    return items, [f"overrides[{i}] = {item!r}" for i, item in enumerate(items)]


@contextmanager
def _python_words(items: list[str], names: list[str]) -> Iterator[None]:
    """A config error about an override names it as the Python caller gave it
    (``overrides['gains.lamda2']``), not as the ``--set`` flag the config reader names."""
    from .config import override_is_about
    from .errors import ConfigError

    try:
        yield
    except ConfigError as exc:
        msg = str(exc)
        for item, name in zip(items, names, strict=True):
            msg = msg.replace(f"--set {item!r}", name).replace(f"--set {item}", name)
        if msg == str(exc):  # Config.with_overrides names no override: name those it is about
            about = [
                name
                for item, name in zip(items, names, strict=True)
                if override_is_about(item, exc.fields)
            ]
            if not about:
                raise
            msg = f"{' '.join(about)}: {msg}"
        raise type(exc)(msg, fields=exc.fields) from None


def _python_model(model: str) -> str:
    return f"model={model!r}"


def load(source: str | Path, overrides: Mapping[str, Any] | Sequence[str] | None = None) -> Config:
    """Read and validate a scenario.

    Parameters
    ----------
    source
        a bundled scenario name (``"space_robot"``, see :func:`scenarios`), a YAML or JSON
        config file, or the ``metrics.json`` of an earlier run (its saved config).
    overrides
        keys to change by their dotted path, as a mapping (``{"gains.lambda2": 8,
        "initial.psi1": "-0.6*pi"}``) or as ``--set`` strings (``["gains.lambda2=8"]``). A
        mapping value merges into a section (``{"initial": {"psi1": 0}}`` changes psi1 only).

    Returns
    -------
    Config
        the validated scenario: ``cfg.raw`` is the resolved mapping (numbers, defaults filled
        in), ``cfg.notes`` the warnings about the input (keys the schedule ignores).

    Raises
    ------
    vcc_mj.ConfigError
        a mistake in the input, with the field, the value and the allowed range.
    """
    from .config import load_config

    items, names = _override_items(overrides)
    with _python_words(items, names):
        return load_config(source, items)


def override(cfg: Config, overrides: Mapping[str, Any] | Sequence[str]) -> Config:
    """``cfg`` with some keys changed (see :func:`load`), validated again.

    Parameters
    ----------
    cfg
        a validated scenario.
    overrides
        a mapping of dotted keys to values, or ``--set`` strings.

    Returns
    -------
    Config
        a new scenario; ``cfg`` is unchanged.
    """
    items, names = _override_items(overrides)
    with _python_words(items, names):
        return cfg.with_overrides(items)


def simulate(
    cfg: Config, model: str = "reduced", *, progress: Callable[[float], None] | None = None
) -> SimulationResult:
    """One closed-loop run of ``cfg``, written nowhere.

    Parameters
    ----------
    cfg
        the scenario (:func:`load`).
    model
        ``"reduced"`` (the paper's kinematic model on DOP853) or ``"mujoco"`` (the multibody
        robot; hopping and space robots only).
    progress
        called with the simulated time [s] as the run advances.

    Returns
    -------
    SimulationResult
        ``t`` [s], ``q`` (N, 3) [rad, or m for the hopping robot's l], ``u`` (N, 2) [rad/s,
        m/s], ``stage``, ``H``, ``F``, ``N``, ``status`` (``converged``, ``not_converged``,
        ``failed``, ``interrupted``) with ``reason`` and ``message``; ``metrics()`` is the
        summary that metrics.json holds, ``units()`` the unit of every column.
    """
    from .runner import check_model
    from .runner import simulate as _simulate

    check_model(cfg, model, argument=_python_model)
    return _simulate(cfg, model, progress=progress)


def write_outputs(
    cfg: Config,
    result: SimulationResult,
    out: str | Path,
    *,
    force: bool = False,
    figures: bool = True,
    formats: Sequence[str] = ("csv",),
) -> RunOutput:
    """Write a result's trajectory, response.png (``figures``) and, last, metrics.json.

    Parameters
    ----------
    cfg
        the scenario the result was simulated from (saved in metrics.json, to rerun it).
    result
        what :func:`simulate` returned.
    out
        the folder; a non-empty one is refused unless ``force``.
    force
        replace the files of a non-empty folder.
    figures
        draw response.png.
    formats
        the trajectory's formats: ``"csv"`` (trajectory.csv), ``"parquet"``
        (trajectory.parquet, needs the ``parquet`` extra), ``"hdf5"`` (trajectory.h5, the
        ``hdf5`` extra); :func:`vcc_mj.trajectory_formats.read_trajectory` reads each.

    Returns
    -------
    RunOutput
        ``out_dir``, ``files`` and ``metrics`` (the dictionary written to metrics.json).
    """
    from .runner import prepare_out_dir
    from .runner import write_outputs as _write
    from .trajectory_formats import parse_formats

    formats = parse_formats(tuple(formats), "formats")
    out_dir, existing, _ = prepare_out_dir(out, cfg, result.model, force=force)
    return _write(cfg, result, out_dir, figures=figures, replaced=existing, formats=formats)


def run(
    cfg: Config,
    model: str = "reduced",
    out: str | Path | None = None,
    *,
    force: bool = False,
    figures: bool = True,
    progress: Callable[[float], None] | None = None,
    formats: Sequence[str] = ("csv",),
) -> RunOutput:
    """:func:`simulate` and :func:`write_outputs` in one, as ``vcc-mj run`` does (a failed or
    interrupted run writes its partial results too).

    Parameters
    ----------
    cfg, model, progress
        as for :func:`simulate`.
    out
        output folder (default: a new ``runs/<scenario>-<model>-<time>``).
    force, figures, formats
        as for :func:`write_outputs`.

    Returns
    -------
    RunOutput
        ``result`` (the :class:`SimulationResult`), ``metrics``, ``out_dir``, ``files``.
    """
    from .runner import check_model
    from .runner import run as _run

    check_model(cfg, model, argument=_python_model)
    return _run(cfg, model, out, force=force, figures=figures, progress=progress, formats=formats)


def render_video(
    cfg: Config, result: SimulationResult, path: str | Path, *, speed: float | None = None
) -> VideoReport:
    """Render a run of the hopping or the space robot to an MP4, offscreen (EGL).

    Parameters
    ----------
    cfg
        the run's scenario (``video:`` section: fps, width, height, speed).
    result
        a MuJoCo (or reduced-model) run of a robot.
    path
        the MP4 to write.
    speed
        playback speed [x real time], overriding ``video.speed``.

    Returns
    -------
    VideoReport
        ``path`` (None if the video was skipped: no OpenGL, no imageio, nothing to animate),
        ``frames``, ``note`` (one line saying what happened), ``wall_time_s``.
    """
    from .video import make_video

    return make_video(cfg, result, path, speed=speed)


def check(cfg: Config, *, predict: bool = False) -> Diagnosis:
    """The diagnosis ``vcc-mj check`` prints: H(q0), D(q0), the P2 margin and the side of the
    singular curves, the design condition h1 > h2, the first (and with ``predict`` the peak)
    joint speed against ``mujoco.u_max``.

    Parameters
    ----------
    cfg
        the scenario.
    predict
        run the reduced model once to predict the peak joint speed.

    Returns
    -------
    Diagnosis
        the numbers, ``warnings`` (one line per failed condition) and ``lines()`` (the text).
    """
    from .diagnosis import diagnose

    return diagnose(cfg, predict=predict)


def export_mjcf(cfg: Config, path: str | Path) -> Path:
    """Write the MJCF of the MuJoCo model a run of ``cfg`` uses: the robot's scene with the
    config's parameters, ``mujoco:`` settings and plant options applied (through
    :func:`vcc_mj.multibody.model.build_spec`, the same path a run takes), in one file.

    MuJoCo's XML writer keeps 6 significant digits of every number, so the file's model agrees
    with the run's to about 1e-6 (relative); the compiled model itself is
    ``vcc_mj.multibody.model.build_model(cfg)``.

    Parameters
    ----------
    cfg
        a scenario of the hopping or the space robot.
    path
        the XML file to write (atomically).

    Returns
    -------
    Path
        ``path``.
    """
    from .io import write_text
    from .multibody.model import mjcf_text

    return write_text(path, mjcf_text(cfg))


__all__ = [
    "MODELS",
    "check",
    "export_mjcf",
    "load",
    "override",
    "render_video",
    "run",
    "scenarios",
    "simulate",
    "write_outputs",
]
