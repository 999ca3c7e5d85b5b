"""The response figure of a spatial run: the geodesic error, the joints and their set points
against time (response.png of ``vcc-mj run`` for a spatial robot)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np


def spatial_response_figure(result: Any, path: str | Path) -> Path:
    """Three panels of a :class:`vcc_mj.sim.spatial.SpatialResult`: the geodesic error from
    the target attitude [rad] (log scale, with the tolerance), the joints [rad] (their targets
    dashed) and the joints' speeds [rad/s]; the plans' starts are vertical lines."""
    cols = result.columns()
    t = cols["time"]
    fig, axes = plt.subplots(3, 1, figsize=(9, 8), sharex=True, constrained_layout=True)
    ax = axes[0]
    ax.semilogy(t, np.maximum(cols["geodesic_error"], 1e-16), color="C0")
    tol = result.info["tolerance"]["attitude"]
    ax.axhline(tol, color="0.3", ls="--", lw=0.9, label=f"tolerance {tol:g} rad")
    ax.set_ylabel("geodesic error [rad]")
    ax.legend(loc="upper right", fontsize=8)
    plan = cols["plan"]
    starts = t[1:][np.diff(plan) > 0]
    for j, name in enumerate(result.coordinates):
        axes[1].plot(t, cols[name], color=f"C{j}", label=name)
        axes[1].axhline(result.info["target_state"][name], color=f"C{j}", ls="--", lw=0.8)
        axes[2].plot(t, cols[f"qdot_{name}"], color=f"C{j}", label=name)
    axes[1].set_ylabel("joint [rad]")
    axes[2].set_ylabel("joint speed [rad/s]")
    axes[1].legend(loc="upper right", fontsize=8, ncol=len(result.coordinates))
    axes[2].set_xlabel("t [s]")
    for a in axes:
        for s in starts:
            a.axvline(s, color="0.6", lw=0.7, ls=":")
    fig.suptitle(
        f"{result.scenario} [{result.model}]: {result.status}, geodesic error "
        f"{result.info['geodesic_error']:.2e} rad after {result.info['plans']} plan(s)"
    )
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


__all__ = ["spatial_response_figure"]
