"""A sweep's files: the manifest, one file per finished chunk, results.csv, summary.json, map.

``out/sweep.json`` (the spec, its hash, the chunk layout, provenance) is written first;
``out/chunks/chunk-NNNNNN.json`` holds one finished chunk's rows and is written atomically, so a
chunk file that exists is complete; results.csv and summary.json are assembled from the chunks
(also when a sweep is interrupted: then summary.json says ``"status": "interrupted"`` and
results.csv holds the finished chunks' rows).
"""

from __future__ import annotations

import csv
import json
import math
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ConfigError
from ..io import atomic_path, atomic_write, json_safe, write_json
from ..provenance import provenance
from ..sim.status import Status
from .plan import Chunk
from .spec import SweepSpec

MANIFEST = "sweep.json"
CHUNKS = "chunks"


def check_out_dir(out: Path, spec: SweepSpec, *, resume: bool) -> None:
    """Refuse a folder that holds something other than this spec's earlier sweep."""
    if out.exists() and not out.is_dir():
        raise ConfigError(f"--out {str(out)!r} is a file, not a folder")
    if not out.exists() or not any(out.iterdir()):
        return
    manifest = out / MANIFEST
    if not resume:
        raise ConfigError(
            f"--out {str(out)!r} is not empty: give --resume to continue the sweep in it, or "
            "another folder"
        )
    if not manifest.exists():
        raise ConfigError(f"--resume: {str(out)!r} holds no {MANIFEST}: it is not a sweep's folder")
    try:
        old = json.loads(manifest.read_text())
    except (OSError, ValueError) as exc:
        raise ConfigError(f"--resume: cannot read {manifest}: {exc}") from None
    if old.get("spec_hash") != spec.hash():
        raise ConfigError(
            f"--resume: {str(out)!r} was written by another spec (or other base config, "
            "overrides or chunk_size): its chunks are not this sweep's; give a new --out"
        )


def write_manifest(
    out: Path, spec: SweepSpec, chunks: list[Chunk], command: list[str] | None = None
) -> None:
    write_json(
        out / MANIFEST,
        {
            "spec": spec.raw,
            "spec_hash": spec.hash(),
            "base": spec.base,
            "model": spec.model,
            "overrides": list(spec.overrides),
            "swept_keys": list(spec.keys),
            "runs": len(spec),
            "chunk_size": spec.chunk_size,
            "chunks": [list(ch.runs) for ch in chunks],
            "provenance": provenance(command),
        },
    )


def _chunk_path(out: Path, index: int) -> Path:
    return out / CHUNKS / f"chunk-{index:06d}.json"


def write_chunk(out: Path, spec: SweepSpec, chunk: Chunk, cols: dict[str, list[Any]]) -> None:
    """One finished chunk, atomically: compact JSON (read by programs only; written by
    json's C encoder, which ``indent`` would replace by its Python one, 5x slower)."""
    doc = {
        "spec_hash": spec.hash(),
        "chunk": chunk.index,
        "runs": list(chunk.runs),
        "columns": {k: _safe_column(v) for k, v in cols.items()},
    }
    atomic_write(_chunk_path(out, chunk.index), lambda f: json.dump(doc, f, allow_nan=False))


def _safe_column(col: list[Any]) -> list[Any]:
    """``col`` as :func:`vcc_mj.io.json_safe` makes it (NaN and inf as strings), looking at
    each value only if a column of numbers holds one that is not finite."""
    try:
        finite = bool(np.isfinite(np.asarray(col, float)).all())
    except (TypeError, ValueError):  # words (status, reason)
        finite = False
    return col if finite else json_safe(col)


def _number(v: Any) -> Any:
    """A float that :func:`vcc_mj.io.json_safe` wrote as a string, back as a float."""
    return float(v) if v in ("nan", "inf", "-inf") else v


def finished_chunks(out: Path, spec: SweepSpec, n: int) -> dict[int, dict[str, list[Any]]]:
    """The chunks of this spec already on disk (a file that does not parse is redone)."""
    found: dict[int, dict[str, list[Any]]] = {}
    for i in range(n):
        p = _chunk_path(out, i)
        if not p.exists():
            continue
        try:
            doc = json.loads(p.read_text())
        except (OSError, ValueError):
            continue
        if doc.get("spec_hash") == spec.hash() and doc.get("chunk") == i:
            found[i] = {k: [_number(v) for v in col] for k, col in doc["columns"].items()}
    return found


def _cell(v: Any) -> str:
    if isinstance(v, float):
        return repr(v)  # shortest text that reads back as the same double
    return str(v)


def write_results(out: Path, columns: dict[str, list[Any]]) -> None:
    """results.csv: one row per finished run, floats to full precision."""
    names = list(columns)
    n = len(columns["run"])

    def writer(f) -> None:
        w = csv.writer(f)
        w.writerow(names)
        for i in range(n):
            w.writerow([_cell(columns[k][i]) for k in names])

    atomic_write(out / "results.csv", writer)


def read_results(path: str | Path) -> dict[str, list[Any]]:
    """results.csv back as columns (numbers as floats, words as strings)."""

    def conv(text: str) -> Any:
        try:
            return float(text)
        except ValueError:
            return text

    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    names, body = rows[0], rows[1:]
    return {k: [conv(r[j]) for r in body] for j, k in enumerate(names)}


def write_summary(
    out: Path, spec: SweepSpec, columns: dict[str, list[Any]], **info: Any
) -> dict[str, Any]:
    """summary.json: how many runs ended with each status (and reason), and how it ran."""
    status = Counter(columns.get("status", []))
    reasons = Counter(r for r in columns.get("reason", []) if r)
    theta = np.array([e for e in columns.get("theta_error", [])], float)
    doc: dict[str, Any] = {
        "status": info.pop("status"),
        "runs": len(spec),
        "runs_done": len(columns["run"]),
        "counts": {str(s): int(status.get(str(s), 0)) for s in Status},
        "reasons": dict(sorted(reasons.items())),
        "theta_error": {
            "min": float(np.nanmin(theta)) if np.isfinite(theta).any() else math.nan,
            "median": float(np.nanmedian(theta)) if np.isfinite(theta).any() else math.nan,
            "max": float(np.nanmax(theta)) if np.isfinite(theta).any() else math.nan,
        },
        "model": spec.model,
        "base": spec.base,
        "swept_keys": list(spec.keys),
        "spec_hash": spec.hash(),
        **info,
    }
    drift = [d for d in columns.get("relative_momentum_drift", []) if not math.isnan(d)]
    if drift:
        doc["max_relative_momentum_drift"] = max(drift)
    write_json(out / "summary.json", doc)
    return doc


def preload_map() -> None:
    """Import what :func:`write_map` draws with (a sweep does it in a thread while its chunks
    run: the import holds the GIL, the compiled chunks do not)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot


def write_map(path: Path, spec: SweepSpec, columns: dict[str, list[Any]]) -> Path | None:
    """log10 |theta - theta_r| over the two swept keys; runs stopped early in grey."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    kx, ky = spec.keys
    try:
        x = np.array(columns[kx], float)
        y = np.array(columns[ky], float)
    except (TypeError, ValueError):
        return None  # a swept word (e.g. schedule.kind): no axis to draw it on
    err = np.array(columns["theta_error"], float)
    ok = np.array(
        [s in (str(Status.CONVERGED), str(Status.NOT_CONVERGED)) for s in columns["status"]]
    )
    with np.errstate(divide="ignore"):
        z = np.where(ok, np.log10(np.maximum(err, 1e-16)), np.nan)
    fig, ax = plt.subplots(figsize=(6.4, 5.2), layout="constrained")
    ux, uy = np.unique(x), np.unique(y)
    if len(ux) * len(uy) == len(x) and len(x) > 1:  # a full grid: cells
        Z = np.full((len(uy), len(ux)), np.nan)
        Z[np.searchsorted(uy, y), np.searchsorted(ux, x)] = z
        bad = np.zeros_like(Z, bool)
        bad[np.searchsorted(uy, y), np.searchsorted(ux, x)] = ~ok
        im = ax.pcolormesh(ux, uy, Z, shading="nearest", cmap="viridis")
        ax.pcolormesh(
            ux, uy, np.where(bad, 1.0, np.nan), shading="nearest", cmap="Greys", vmin=0, vmax=2
        )
    else:
        im = ax.scatter(x[ok], y[ok], c=z[ok], s=18, cmap="viridis")
        ax.scatter(x[~ok], y[~ok], c="0.6", marker="x", s=18, label="stopped early")
        if (~ok).any():
            ax.legend(loc="upper right")
    fig.colorbar(im, ax=ax, label="log10 |theta - theta_r| [rad]")
    counts = Counter(columns["status"])
    ax.set_xlabel(kx)
    ax.set_ylabel(ky)
    # the config's name, not its path: a long path is wider than the figure and is clipped
    base = Path(spec.base).stem if spec.base.endswith((".yaml", ".yml", ".json")) else spec.base
    ax.set_title(
        f"{base} [{spec.model}]\n"
        + ", ".join(f"{counts.get(str(s), 0)} {s}" for s in Status if counts.get(str(s)))
        + (" (grey: stopped early)" if (~ok).any() else ""),
        fontsize=9,
        wrap=True,
    )
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=120)
    plt.close(fig)
    return path


__all__ = [
    "check_out_dir",
    "finished_chunks",
    "preload_map",
    "read_results",
    "write_chunk",
    "write_manifest",
    "write_map",
    "write_results",
    "write_summary",
]
