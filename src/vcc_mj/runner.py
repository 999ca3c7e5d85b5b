"""Run one scenario on one model and write its outputs (metrics.json, trajectory.csv, figures).

Nothing is lost:

* the output folder is new (``runs/<scenario>-<model>-<timestamp>``), or an empty folder, or a
  non-empty one only with ``force=True`` (``--force``);
* every file is written atomically (:mod:`vcc_mj.io`), trajectory.csv first and metrics.json
  last, so a folder with a metrics.json is a complete run;
* a run that fails (P2 singularity, NaN, MuJoCo warning) or is interrupted still writes its
  partial trajectory and its metrics, with ``status`` and ``reason``;
* metrics.json holds the resolved config, its hash and the provenance (package, MuJoCo and
  Python versions, git commit, command line), and ``vcc-mj run metrics.json`` reruns it.
"""

from __future__ import annotations

import datetime as _dt
import os
import time
import traceback
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from . import robots
from .config import Config
from .errors import ConfigError
from .io import refuse_nonempty_folder, write_json
from .provenance import provenance
from .result import SimulationResult
from .sim.kinds import MODELS


def cli_model_argument(model: str) -> str:
    """How the command line names a model in its messages: ``--model mujoco``, ``--model
    'mujuco'`` (an unknown name quoted)."""
    return f"--model {model}" if model in MODELS else f"--model {model!r}"


def check_model(
    cfg: Config, model: str, *, argument: Callable[[str], str] = cli_model_argument
) -> None:
    """Refuse a model the config cannot run on, before any folder is made.

    ``argument`` names the model as the caller's user gave it (``--model mujoco`` on the
    command line, ``model='mujoco'`` in Python)."""
    if model not in MODELS:
        raise ConfigError(f"{argument(model)}: choose one of {', '.join(MODELS)}")
    if cfg.gait is not None and model != "mujoco":  # contacts: there is no reduced gait
        raise ConfigError(
            f"{argument(model)}: a gait config runs in MuJoCo (the ground's contacts); use "
            f"{argument('mujoco')}"
        )
    robot = robots.get(cfg.system)
    if model == "mujoco" and not robot.has_multibody:
        raise ConfigError(
            f"{argument(model)}: {robot.no_multibody()}; use {argument('reduced')}, or a "
            f"{robots.with_multibody()} config"
        )


def simulate(
    cfg: Config, model: str, *, progress: Callable[[float], None] | None = None
) -> SimulationResult:
    """Closed-loop run of ``cfg`` on the reduced model or on the MuJoCo multibody model.

    ``progress`` is called with the simulated time [s] as the run advances.
    """
    check_model(cfg, model)
    if cfg.gait is not None:  # a hopping gait (vcc_mj.config.gait)
        from .gait_simulation import simulate_gait

        return simulate_gait(cfg, progress=progress)
    if robots.get(cfg.system).base_kind is robots.BaseKind.SPATIAL:  # attitudes on SO(3)
        from .sim.spatial import simulate_spatial

        return simulate_spatial(cfg, model, progress=progress)
    if model == "reduced":
        from .simulation import simulate_reduced

        return simulate_reduced(cfg, progress=progress)
    from .simulation import simulate_mujoco

    return simulate_mujoco(cfg, progress=progress)


def default_out_dir(cfg: Config, model: str, root: str | Path = "runs") -> Path:
    stamp = _dt.datetime.now().strftime("%Y%m%d-%H%M%S-%f")
    return Path(root) / f"{cfg.scenario}-{model}-{stamp}"


def prepare_out_dir(
    out: str | Path | None, cfg: Config, model: str, *, force: bool
) -> tuple[Path, list[str], bool]:
    """The folder to write into.

    Returns
    -------
    path, existing, created
        the folder; the names of the files already in it (non-empty only with ``force``); and
        whether this call created it.

    Raises
    ------
    ConfigError
        if the folder is not empty and ``force`` is false, or cannot be created or written.
    """
    if out is None:
        base = default_out_dir(cfg, model)
        for i in range(1000):  # mkdir is the atomic claim: two runs never share a folder
            path = base if i == 0 else base.with_name(f"{base.name}-{i}")
            try:
                path.mkdir(parents=True, exist_ok=False)
            except FileExistsError:
                continue
            except OSError as exc:
                raise ConfigError(f"cannot create the output folder {str(path)!r}: {exc}") from None
            return path, [], True
        raise ConfigError(f"cannot find a free output folder name beside {str(base)!r}")
    path = Path(out)
    existing = refuse_nonempty_folder(path, force, "omit --out for a new timestamped folder")
    created = not path.exists()
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f"--out {str(path)!r}: cannot create the folder: {exc}") from None
    if not os.access(path, os.W_OK | os.X_OK):
        raise ConfigError(f"--out {str(path)!r}: the folder is not writable")
    return path, existing, created


@dataclass
class RunOutput:
    result: SimulationResult
    metrics: dict[str, Any]
    out_dir: Path
    files: list[Path] = field(default_factory=list)
    #: files of an earlier run that were in the folder (``--force``)
    replaced: list[str] = field(default_factory=list)


def metrics_document(
    cfg: Config, result: SimulationResult, *, command: Sequence[str] | None = None
) -> dict[str, Any]:
    """metrics.json: the run's numbers, the resolved config and what is needed to rerun it."""
    doc = result.metrics()
    doc["config"] = cfg.to_dict()
    doc["config_hash"] = cfg.hash()
    doc["provenance"] = provenance(command, mjcf_files=mjcf_files(cfg))
    return doc


def mjcf_files(cfg: Config) -> dict[str, str] | None:
    """The SHA-256 of a ``system: mjcf`` robot's files (None for the other systems)."""
    if not robots.get(cfg.system).from_mjcf:
        return None
    from .multibody.mjcf import file_digests

    return file_digests(cfg)


def write_outputs(
    cfg: Config,
    result: SimulationResult,
    out_dir: Path,
    *,
    figures: bool = True,
    command: Sequence[str] | None = None,
    replaced: Sequence[str] = (),
    formats: Sequence[str] = ("csv",),
) -> RunOutput:
    """Write the trajectory (``formats``: csv, parquet, hdf5;
    :mod:`vcc_mj.trajectory_formats`), the figures (optional: response.png and, for a robot
    with a singular-curve map, path.png: :mod:`vcc_mj.path_figure`) and, last, metrics.json.

    ``outputs_wall_time_s`` in metrics.json is the wall time [s] these outputs took (the
    figure's included), beside the simulation's ``wall_time_s``.
    """
    from .trajectory_formats import write_trajectory

    t_wall = time.perf_counter()
    files = write_trajectory(result, out_dir, formats)
    notes: dict[str, Any] = {}
    planar = robots.get(cfg.system).base_kind is robots.BaseKind.PLANAR
    if figures and len(result.t) > 1 and cfg.gait is None:  # (a gait has no VCC figures)
        try:
            if planar:
                from .plotting import response_figure

                files.append(response_figure(result, out_dir / "response.png"))
            else:  # a spatial run: the geodesic error, the joints
                from .spatial_plot import spatial_response_figure

                files.append(spatial_response_figure(result, out_dir / "response.png"))
        except Exception as exc:  # a figure must never cost the run its metrics
            notes["figure_error"] = f"{type(exc).__name__}: {exc}"
        from .path_figure import applies, joint_path_figure

        # the joint path on the singular-curve map (a planar robot's)
        if planar and applies(cfg) is None:
            try:
                files.append(joint_path_figure(cfg, [result], out_dir / "path.png"))
            except Exception as exc:
                notes["path_figure_error"] = f"{type(exc).__name__}: {exc}"
    doc = metrics_document(cfg, result, command=command)
    doc.update(notes)
    doc["files"] = [p.name for p in files] + ["metrics.json"]
    doc["outputs_wall_time_s"] = time.perf_counter() - t_wall
    if replaced:
        doc["replaced_files"] = list(replaced)
    files.append(write_json(out_dir / "metrics.json", doc))
    return RunOutput(result, doc, out_dir, files, list(replaced))


def write_internal_error(cfg: Config, model: str, out_dir: Path, exc: BaseException) -> Path:
    """metrics.json for a run that crashed (a bug): the config, so that it can be rerun."""
    doc = {
        "scenario": cfg.scenario,
        "model": model,
        "system": cfg.system,
        "status": "failed",
        "reason": "internal_error",
        "message": f"{type(exc).__name__}: {exc}",
        "traceback": traceback.format_exception(exc),
        "config": cfg.to_dict(),
        "config_hash": cfg.hash(),
        "provenance": provenance(),
    }
    return write_json(out_dir / "metrics.json", doc)


def run(
    cfg: Config,
    model: str = "reduced",
    out: str | Path | None = None,
    *,
    force: bool = False,
    figures: bool = True,
    command: Sequence[str] | None = None,
    progress: Callable[[float], None] | None = None,
    formats: Sequence[str] = ("csv",),
) -> RunOutput:
    """Simulate and write every output; the returned metrics are those written to disk
    (the trajectory in each of ``formats``, checked before anything runs).

    A failed or interrupted simulation is written like a successful one (its ``status`` says
    which); a crash of the simulator itself writes a metrics.json with ``reason =
    "internal_error"`` and re-raises.
    """
    from .trajectory_formats import parse_formats

    check_model(cfg, model)
    formats = parse_formats(tuple(formats), "formats")  # a missing library before the run
    out_dir, existing, created = prepare_out_dir(out, cfg, model, force=force)
    try:
        result = simulate(cfg, model, progress=progress)
    except ConfigError:
        if created and not any(out_dir.iterdir()):
            out_dir.rmdir()  # a config problem found late leaves no empty folder behind
        raise
    except KeyboardInterrupt:
        if created and not any(out_dir.iterdir()):
            out_dir.rmdir()
        raise
    except Exception as exc:
        write_internal_error(cfg, model, out_dir, exc)
        raise
    return write_outputs(
        cfg,
        result,
        out_dir,
        figures=figures,
        command=command,
        replaced=existing,
        formats=formats,
    )
