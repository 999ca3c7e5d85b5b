"""Shared pieces of the study scripts (scripts/study_*.py): output folder, CSV, grids, notes.

Not a module of the package: the studies are scripts that use the package's batch simulators
(:func:`vcc_mj.simulation.simulate_batch_reduced`,
:func:`vcc_mj.simulation.simulate_batch_mujoco`), whose :class:`vcc_mj.sim.results.BatchResult`
says per run how it ended (``status_names()``, one string per run, e.g. ``singular_P2`` for a
run the P2 guard stopped: the CSVs' status columns hold these strings; ``ok``: reached its end).
"""

from __future__ import annotations

import argparse
import csv
import os
import platform
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from vcc_mj.io import atomic_write, write_json

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_OUT = ROOT / "docs" / "studies"

#: convergence tolerance of the maps: final |theta - theta_r| below this counts as converged
THETA_TOL = 1e-3


def parser(description: str) -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description=description)
    p.add_argument("--out", type=Path, default=DEFAULT_OUT, help="folder for the PNG and CSV")
    p.add_argument("--quick", action="store_true", help="coarse grid (for a smoke test)")
    return p


def write_csv(path: Path, columns: Mapping[str, Sequence[Any] | np.ndarray]) -> Path:
    """One row per run; floats with 10 significant digits."""
    names = list(columns)
    n = len(np.asarray(columns[names[0]]))
    cols = [np.asarray(columns[k]) for k in names]

    def fmt(v: Any) -> str:
        if isinstance(v, float | np.floating):
            return f"{float(v):.10g}"
        return str(v.item() if isinstance(v, np.generic) else v)

    def writer(f) -> None:
        w = csv.writer(f)
        w.writerow(names)
        for i in range(n):
            w.writerow([fmt(c[i]) for c in cols])

    path.parent.mkdir(parents=True, exist_ok=True)
    return atomic_write(path, writer)


def write_summary(path: Path, summary: Mapping[str, Any]) -> Path:
    """The numbers docs/studies.md quotes, with the machine they were measured on."""
    doc = dict(summary)
    doc["machine"] = {
        "nproc": os.cpu_count(),
        "platform": platform.platform(),
        "load_average": list(os.getloadavg()),
        "date": time.strftime("%Y-%m-%d %H:%M:%S"),
    }
    return write_json(path, doc)


def save_study(
    out: Path,
    name: str,
    rows: Mapping[str, Sequence[Any] | np.ndarray],
    summary: dict[str, Any],
    draw: Callable[[Path], None],
    t0: float,
) -> None:
    """Write NAME.csv, NAME.json (with the wall time since ``t0``) and NAME.png into ``out``."""
    summary["total_wall_time_s"] = time.perf_counter() - t0
    write_csv(out / f"{name}.csv", rows)
    write_summary(out / f"{name}.json", summary)
    draw(out / f"{name}.png")
    print(f"wrote {out / name}.png, .csv, .json in {summary['total_wall_time_s']:.0f} s")


def with_progress(simulate: Callable[..., Any], cfg: Any, desc: str, **kwargs: Any) -> Any:
    """``simulate(cfg, **kwargs)`` (a ``simulate_batch_*``) with a progress bar over simulated
    time, shown only on a terminal (vcc_mj.progress)."""
    from vcc_mj.progress import time_bar

    T = kwargs.get("T") or cfg.simulation["T"]
    with time_bar(desc, T) as tick:
        return simulate(cfg, progress=tick, **kwargs)


def cell_centres(lo: float, hi: float, n: int) -> np.ndarray:
    """n cell centres of [lo, hi): no grid point on an interval end."""
    edges = np.linspace(lo, hi, n + 1)
    return 0.5 * (edges[:-1] + edges[1:])


def arm_angle_grid(n: int, theta0: float) -> tuple[np.ndarray, np.ndarray]:
    """The space robot's n x n starts: cell centres x of [-pi, pi) and q0 = (psi1, psi2, theta0)
    of shape (n^2, 3), psi1 the slow index."""
    x = cell_centres(-np.pi, np.pi, n)
    P1, P2 = np.meshgrid(x, x, indexing="ij")
    return x, np.stack([P1.ravel(), P2.ravel(), np.full(n * n, theta0)], -1)


def pct(mask: np.ndarray) -> float:
    """Percentage of True in mask."""
    return float(100.0 * np.mean(np.asarray(mask, bool)))
