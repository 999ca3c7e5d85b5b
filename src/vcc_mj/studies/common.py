"""Shared pieces of the studies (vcc_mj.studies.*): arguments, output paths, CSV, grids, notes.

The studies use the package's batch simulators
(:func:`vcc_mj.simulation.simulate_batch_reduced`,
:func:`vcc_mj.simulation.simulate_batch_mujoco`), whose :class:`vcc_mj.sim.results.BatchResult`
says per run how it ended (``status_names()``, one string per run, e.g. ``singular_P2`` for a
run the P2 guard stopped: the CSVs' status columns hold these strings; ``ok``: reached its end).

Where a study writes by default into the checkout's docs/ (docs/studies/, docs/global.md, ...),
that default holds only when the current folder is a vcc-mj checkout (the rule of
``vcc-mj reproduce --update-docs``, :func:`vcc_mj.reproduce.is_checkout`); elsewhere the path
must be given (:func:`docs_path`), so that an installed package never writes into itself.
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

from ..errors import ConfigError
from ..io import atomic_write, write_json
from ..reproduce import is_checkout

#: the default --out of the map studies, inside a checkout
DEFAULT_OUT = "docs/studies"

#: convergence tolerance of the maps: final |theta - theta_r| below this counts as converged
THETA_TOL = 1e-3


def checkout_root() -> Path | None:
    """The current folder if it is a vcc-mj checkout, else None."""
    cwd = Path.cwd()
    return cwd if is_checkout(cwd) else None


def docs_path(given: str | Path | None, default: str, option: str) -> Path:
    """``given``, or ``default`` (a path relative to the checkout, e.g. ``docs/studies``) when
    run in a checkout; outside one the option is required (:class:`ConfigError`)."""
    if given is not None:
        return Path(given)
    root = checkout_root()
    if root is None:
        raise ConfigError(
            f"{option}: required outside a vcc-mj checkout (its default, {default}, is a path "
            f"of the repository's docs/ and this folder, {str(Path.cwd())!r}, is not a "
            f"checkout); give {option} PATH, or run from the repository's top folder"
        )
    return root / default


def argument_parser(name: str, doc: str | None) -> argparse.ArgumentParser:
    """The parser of ``vcc-mj study NAME``; its description is the first paragraph of ``doc``."""
    first = (doc or "").strip().split("\n\n")[0]
    return argparse.ArgumentParser(prog=f"vcc-mj study {name}", description=" ".join(first.split()))


def parser(name: str, doc: str | None) -> argparse.ArgumentParser:
    """The map studies' parser: ``--out`` (default docs/studies in a checkout) and ``--quick``."""
    p = argument_parser(name, doc)
    p.add_argument(
        "--out",
        type=Path,
        default=None,
        help=f"folder for the PNG and CSV (default in a checkout: {DEFAULT_OUT})",
    )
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
    from ..progress import time_bar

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
