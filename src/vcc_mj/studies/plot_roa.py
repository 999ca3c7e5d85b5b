"""Region-of-attraction map (PNG) of a sweep over the space robot's initial arm angles.

Draws the map from the results.csv of a sweep over the space robot's initial arm angles
(``vcc-mj sweep space_roa``, ``vcc-mj sweep space_roa_reduced``: the bundled specs
specs/space_roa.yaml, specs/space_roa_reduced.yaml); writes no doc page, only the PNG.

log10 of the final |theta - theta_r| per start, the runs the P2 guard stopped in grey, the
singular curves det(R1)/H = 0 of Fig. 5 in red, the paper's start and target.

Usage::

    vcc-mj study plot_roa RESULTS_CSV [--out FIGURE.png] [--config space_robot]
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from ..config import load_config
from ..errors import ConfigError
from ..io import atomic_path
from ..sweep import read_results
from .common import argument_parser
from .space_roa import singular_curves


def plot(results: Path, out: Path, cfg) -> dict[str, float]:
    c = read_results(results)
    p1, p2 = np.array(c["initial.psi1"]), np.array(c["initial.psi2"])
    x, y = np.unique(p1), np.unique(p2)
    if len(x) * len(y) != len(p1):
        raise ConfigError(f"{results}: not a full grid over initial.psi1 x initial.psi2")
    i, j = np.searchsorted(x, p1), np.searchsorted(y, p2)
    status = np.array(c["status"], dtype=object)
    reason = np.array(c["reason"], dtype=object)
    done = np.isin(status, ("converged", "not_converged"))
    err = np.full((len(x), len(y)), np.nan)
    err[i, j] = np.where(done, np.array(c["theta_error"], float), np.nan)
    sing = np.full((len(x), len(y)), np.nan)
    sing[i, j] = np.where(reason == "singular_P2", 1.0, np.nan)
    xs, margin = singular_curves(cfg)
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
    ax.contour(xs, xs, margin.T, levels=[0.0], colors="r", linewidths=1.2)
    ax.plot(*cfg.q0()[:2], "w*", ms=11, mec="k")
    ax.plot(*cfg.qr()[:2], "wo", ms=7, mec="k")
    ax.set_xlim(ext[:2])
    ax.set_ylim(ext[2:])
    ax.set_xlabel("psi1(0) [rad]")
    ax.set_ylabel("psi2(0) [rad]")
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
    ap.add_argument("--config", default="space_robot", help="scenario of the singular curves")
    args = ap.parse_args(argv)
    out = args.out or args.results.with_name("roa.png")
    print(plot(args.results, out, load_config(args.config)), "->", out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
