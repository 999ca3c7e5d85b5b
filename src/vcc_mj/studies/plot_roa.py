"""Region-of-attraction map (PNG) of a sweep over two keys, e.g. a robot's initial joint angles.

Draws the map from the results.csv of any sweep with two swept keys (``vcc-mj sweep SPEC``; the
bundled specs/space_roa.yaml and specs/space_roa_reduced.yaml sweep the space robot's initial
arm angles); writes no doc page, only the PNG. The keys are the sweep's own (its summary.json
beside the CSV names them), or ``--keys X Y``.

log10 of the final |theta - theta_r| per point, the runs the P2 guard stopped in grey and, when
the keys are the initial values of the config's two joints, the singular curves det(R1)/H = 0 of
Fig. 5 in red with the config's start and target. The config is the sweep's base with its
overrides (its sweep.json), or ``--config``.

Usage::

    vcc-mj study plot_roa RESULTS_CSV [--out FIGURE.png] [--keys X Y] [--config CONFIG]
"""

from __future__ import annotations

import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from ..config import Config, load_config
from ..errors import ConfigError
from ..io import atomic_path
from ..sweep import read_results
from .common import argument_parser
from .space_roa import singular_curves


def swept_keys(results: Path, columns: dict[str, list]) -> list[str]:
    """The keys a sweep varied: its summary.json's, else the config keys (dotted) of the CSV."""
    try:
        keys = json.loads((results.parent / "summary.json").read_text())["swept_keys"]
        if all(k in columns for k in keys):
            return list(keys)
    except (OSError, ValueError, KeyError, TypeError):
        pass
    return [k for k in columns if "." in k]


def sweep_config(results: Path) -> Config | None:
    """The sweep's base config with its overrides (from its sweep.json), if it can be read."""
    try:
        m = json.loads((results.parent / "sweep.json").read_text())
        return load_config(m["base"], list(m.get("overrides") or []))
    except (OSError, ValueError, KeyError, TypeError, ConfigError):
        return None


def plot(
    results: Path, out: Path, cfg: Config | None, keys: list[str] | None = None
) -> dict[str, float]:
    """Draw the map of ``results`` over ``keys`` (default: the sweep's two swept keys).

    Returns the shares [%] of runs stopped by the P2 guard and within 1e-2 / 1e-3 rad."""
    c = read_results(results)
    if keys is None:
        keys = swept_keys(results, c)
        if len(keys) != 2:
            raise ConfigError(
                f"{results}: plot_roa draws a map over two swept keys; this sweep swept "
                f"{len(keys)} ({', '.join(keys) or 'none'}): give --keys X Y"
            )
    absent = [k for k in keys if k not in c]
    if absent:
        raise ConfigError(
            f"--keys: {', '.join(absent)} not among the columns of {results}; its swept keys: "
            + (", ".join(swept_keys(results, c)) or "none")
        )
    kx, ky = keys
    try:
        p1, p2 = np.array(c[kx], float), np.array(c[ky], float)
    except (TypeError, ValueError):
        raise ConfigError(f"{results}: {kx} and {ky} must be numbers to draw a map") from None
    x, y = np.unique(p1), np.unique(p2)
    if len(x) * len(y) != len(p1) or len(x) < 2 or len(y) < 2:
        raise ConfigError(f"{results}: not a full grid over {kx} x {ky}")
    i, j = np.searchsorted(x, p1), np.searchsorted(y, p2)
    status = np.array(c["status"], dtype=object)
    reason = np.array(c["reason"], dtype=object)
    done = np.isin(status, ("converged", "not_converged"))
    err = np.full((len(x), len(y)), np.nan)
    err[i, j] = np.where(done, np.array(c["theta_error"], float), np.nan)
    sing = np.full((len(x), len(y)), np.nan)
    sing[i, j] = np.where(reason == "singular_P2", 1.0, np.nan)
    fig, ax = plt.subplots(figsize=(6.4, 5.4), layout="constrained")
    hx, hy = (x[1] - x[0]) / 2, (y[1] - y[0]) / 2
    ext = [x[0] - hx, x[-1] + hx, y[0] - hy, y[-1] + hy]
    im = ax.imshow(
        np.log10(np.clip(err, 1e-12, None)).T,
        origin="lower",
        extent=ext,
        cmap="viridis_r",
        vmin=-7,
        vmax=0,
        aspect="auto",
    )
    ax.imshow(sing.T, origin="lower", extent=ext, cmap="Greys", vmin=0, vmax=1.5, aspect="auto")
    joints = [f"initial.{n}" for n in cfg.coordinates[:2]] if cfg is not None else []
    if cfg is not None and joints == keys:
        # the map is the joint plane at theta = 0 of Fig. 5: its singular curves and q0, q_r
        xs, margin = singular_curves(cfg)
        ax.contour(xs, xs, margin.T, levels=[0.0], colors="r", linewidths=1.2)
        ax.plot(*cfg.q0()[:2], "w*", ms=11, mec="k")
        ax.plot(*cfg.qr()[:2], "wo", ms=7, mec="k")
    ax.set_xlim(ext[:2])
    ax.set_ylim(ext[2:])
    ax.set_xlabel(kx)
    ax.set_ylabel(ky)
    fig.colorbar(im, ax=ax, label="log10 final |theta - theta_r| [rad]; grey: P2 guard")
    shares = {
        "pct_singular": float(100 * np.mean(reason == "singular_P2")),
        "pct_within_1e-2": float(100 * np.mean(done & (np.array(c["theta_error"]) <= 1e-2))),
        "pct_within_1e-3": float(100 * np.mean(done & (np.array(c["theta_error"]) <= 1e-3))),
    }
    ax.set_title(
        f"{results.parent.name}: {len(p1)} runs; stopped at D = 0: {shares['pct_singular']:.1f} "
        f"%, within 1e-2 rad: {shares['pct_within_1e-2']:.1f} %",
        fontsize=9,
    )
    with atomic_path(out) as tmp:
        fig.savefig(tmp, dpi=110)
    plt.close(fig)
    return shares


def main(argv: list[str] | None = None) -> int:
    ap = argument_parser("plot_roa", __doc__)
    ap.add_argument("results", type=Path)
    ap.add_argument("--out", type=Path, default=None, help="default: roa.png beside the CSV")
    ap.add_argument(
        "--keys", nargs=2, default=None, metavar=("X", "Y"), help="default: the swept keys"
    )
    ap.add_argument(
        "--config",
        default=None,
        help="scenario of the singular curves (default: the sweep's base and overrides)",
    )
    args = ap.parse_args(argv)
    out = args.out or args.results.with_name("roa.png")
    cfg = load_config(args.config) if args.config else sweep_config(args.results)
    print(plot(args.results, out, cfg, args.keys), "->", out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
