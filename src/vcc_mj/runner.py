"""Run one scenario on one model and write its outputs (metrics.json, trajectory.csv, figures)."""

from __future__ import annotations

import datetime as _dt
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .config import Config
from .errors import ConfigError
from .io import write_json
from .provenance import provenance
from .result import SimulationResult

MODELS = ("reduced", "mujoco")


def simulate(cfg: Config, model: str) -> SimulationResult:
    """Closed-loop run of ``cfg`` on the reduced model or on the MuJoCo multibody model."""
    if model == "reduced":
        from .reduced_sim import simulate_reduced

        return simulate_reduced(cfg)
    if model == "mujoco":
        if cfg.system == "chained_form":
            raise ConfigError(
                "--model mujoco: the chained form is a kinematic test system with no multibody "
                "model; use --model reduced, or a hopping_robot / space_robot config"
            )
        from .multibody.sim import simulate_mujoco

        return simulate_mujoco(cfg)
    raise ConfigError(f"--model {model!r}: choose one of {', '.join(MODELS)}")


def default_out_dir(cfg: Config, model: str, root: str | Path = "runs") -> Path:
    stamp = _dt.datetime.now().strftime("%Y%m%d-%H%M%S-%f")
    return Path(root) / f"{cfg.scenario}-{model}-{stamp}"


def prepare_out_dir(out: str | Path | None, cfg: Config, model: str, *, force: bool) -> Path:
    """The folder to write into; an existing non-empty folder is refused unless ``force``."""
    path = default_out_dir(cfg, model) if out is None else Path(out)
    if path.exists() and not path.is_dir():
        raise ConfigError(f"--out {str(path)!r}: exists and is not a folder")
    if path.is_dir() and any(path.iterdir()) and not force:
        raise ConfigError(
            f"--out {str(path)!r}: the folder exists and is not empty; nothing was overwritten. "
            "Pass --force to replace its files, or omit --out for a new timestamped folder"
        )
    path.mkdir(parents=True, exist_ok=True)
    return path


@dataclass
class RunOutput:
    result: SimulationResult
    metrics: dict[str, Any]
    out_dir: Path
    files: list[Path] = field(default_factory=list)


def metrics_document(cfg: Config, result: SimulationResult) -> dict[str, Any]:
    """metrics.json: the run's numbers, the resolved config and what is needed to rerun it."""
    doc = result.metrics()
    doc["config"] = cfg.to_dict()
    doc["config_hash"] = cfg.hash()
    doc["provenance"] = provenance()
    return doc


def write_outputs(
    cfg: Config, result: SimulationResult, out_dir: Path, *, figures: bool = True
) -> RunOutput:
    """Write trajectory.csv, metrics.json and (optionally) the response figure into out_dir."""
    files = [result.write_csv(out_dir / "trajectory.csv")]
    doc = metrics_document(cfg, result)
    files.append(write_json(out_dir / "metrics.json", doc))
    if figures and len(result.t) > 1:
        from .plotting import response_figure

        files.append(response_figure(result, out_dir / "response.png"))
    return RunOutput(result, doc, out_dir, files)


def run(
    cfg: Config,
    model: str = "reduced",
    out: str | Path | None = None,
    *,
    force: bool = False,
    figures: bool = True,
) -> RunOutput:
    """Simulate and write every output; the returned metrics are those written to disk."""
    if model not in MODELS:
        raise ConfigError(f"--model {model!r}: choose one of {', '.join(MODELS)}")
    out_dir = prepare_out_dir(out, cfg, model, force=force)
    result = simulate(cfg, model)
    return write_outputs(cfg, result, out_dir, figures=figures)
