"""Figures in the style of the paper (Figs. 1, 3, 5, 6, 7), with units and the switch time marked.

Every function takes results or a system and a path, writes a PNG through matplotlib's Agg
backend (no display needed) and returns the path.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from .core.angles import wrap_angle, wraps
from .core.control import Gains, VCCController
from .core.systems.base import ReducedSystem
from .io import atomic_write
from .result import SimulationResult

#: axis labels with units, by coordinate / input name
LABELS = {
    "q1": "$q_1$",
    "q2": "$q_2$",
    "q3": "$q_3$",
    "u1": "$u_1$",
    "u2": "$u_2$",
    "l": "$l$ [m]",
    "psi": r"$\psi$ [rad]",
    "theta": r"$\theta$ [rad]",
    "psi1": r"$\psi_1$ [rad]",
    "psi2": r"$\psi_2$ [rad]",
    "l_dot": r"$u_1 = \dot l$ [m/s]",
    "psi_dot": r"$u_2 = \dot\psi$ [rad/s]",
    "psi1_dot": r"$u_1 = \dot\psi_1$ [rad/s]",
    "psi2_dot": r"$u_2 = \dot\psi_2$ [rad/s]",
}

_STYLES = {"reduced": {"ls": "-", "lw": 2.2}, "mujoco": {"ls": "--", "lw": 1.2}}
# MuJoCo runs are drawn dashed black over the reduced model's coloured line: where they agree,
# the black dashes sit on the colour; where they differ, both stay readable.
_MODEL_COLOR = {"mujoco": "k"}


def _style(model: str, color: str) -> dict:
    return {"color": _MODEL_COLOR.get(model, color), **_STYLES[model]}


_COLORS = plt.rcParams["axes.prop_cycle"].by_key()["color"]


def _save(fig: plt.Figure, path: str | Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write(path, lambda f: fig.savefig(f, format="png", dpi=130), binary=True)
    plt.close(fig)
    return path


def _mark_switches(ax: plt.Axes, res: SimulationResult) -> None:
    for k, ts in enumerate(res.switch_times):
        ax.axvline(ts, color="0.5", lw=0.8, ls=":", label="switch $T_s$" if k == 0 else None)


#: the smallest value the log axis of |H|, |F - F0| shows, relative to the largest
LOG_SPAN = 1e-12


def _positive(values: np.ndarray) -> np.ndarray:
    """|values| with exact zeros (and non-finite values) as NaN: a log axis cannot show 0, and a
    0 must not stretch the axis to 1e-300 (a run whose H reaches 0 exactly)."""
    mag = np.abs(np.asarray(values, float))
    return np.where(np.isfinite(mag) & (mag > 0), mag, np.nan)


def _log_limits(mag: np.ndarray) -> tuple[float, float]:
    """Limits of a log axis from the positive values: a factor 2 around them, no lower than
    LOG_SPAN times the largest."""
    pos = mag[np.isfinite(mag)]
    if not pos.size:
        return 1e-12, 1.0
    hi = float(pos.max())
    lo = max(float(pos.min()), hi * LOG_SPAN)
    return lo / 2, hi * 2


def response_figure(
    results: SimulationResult | Sequence[SimulationResult],
    path: str | Path,
    *,
    title: str | None = None,
) -> Path:
    """States, inputs and the VCC quantities H, |F - F0| against time (paper Figs. 1, 3, 6).

    Several results (e.g. reduced and MuJoCo runs of one scenario) are overlaid: solid for the
    reduced model, dashed for MuJoCo. Targets are dashed grey lines.
    """
    runs = [results] if isinstance(results, SimulationResult) else list(results)
    ref = runs[0]
    units = ref.units()
    fig, axes = plt.subplots(2, 3, figsize=(13, 6.5), sharex=True, constrained_layout=True)
    for i, c in enumerate(ref.coordinates):
        ax = axes[0, i]
        for res in runs:
            ax.plot(res.t, res.coord(c), label=res.model, **_style(res.model, _COLORS[i]))
        target, turns = aimed_target(ref, i)
        mark = f" ({turns:+d} turn{'s' if abs(turns) != 1 else ''})" if turns else ""
        ax.axhline(target, color="0.3", ls="--", lw=0.9, label=f"target{mark}")
        if turns:  # the equivalent the run aims for, and the whole turns to the target as given
            ax.annotate(
                f"{c}$_r$ {turns:+d} × 2π",
                (1.0, target),
                xycoords=("axes fraction", "data"),
                xytext=(-4, 3),
                textcoords="offset points",
                ha="right",
                fontsize=7,
                color="0.3",
            )
        _mark_switches(ax, ref)
        ax.set_ylabel(_label(c, units))
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=8, loc="best")
    for j, name in enumerate(ref.inputs):
        ax = axes[1, j]
        for res in runs:
            ax.plot(res.t, res.u[:, j], label=res.model, **_style(res.model, _COLORS[3 + j]))
        _mark_switches(ax, ref)
        ax.set_ylabel(_label(name, units))
        ax.set_xlabel("time $t$ [s]")
        ax.grid(alpha=0.3)
    ax = axes[1, 2]
    shown: list[np.ndarray] = []
    # F - F0 is stage 1's quantity (eqs. 20-21); a run without stage 1 (schedule.kind: global)
    # shows the distance of each coordinate to the target it aims for instead
    with_stage1 = bool(np.any(np.asarray(ref.stage) == 1))
    for res in runs:
        st = _STYLES[res.model]
        if with_stage1:
            curves = ((res.H, "C7", "|H|"), (res.F - res.F0, "C8", "|F - F0|"))
        else:
            curves = tuple(
                (res.q[:, i] - aimed_target(res, i)[0], _COLORS[i], f"|{c} - {c}_r|")
                for i, c in enumerate(res.coordinates)
            )
        for values, color, name in curves:
            mag = _positive(values)
            shown.append(mag)
            ax.semilogy(res.t, mag, color=color, label=f"{name} ({res.model})", **st)
    _mark_switches(ax, ref)
    ax.set_ylabel("constraint and first-integral error" if with_stage1 else "error to the target")
    ax.set_xlabel("time $t$ [s]")
    ax.set_ylim(*_log_limits(np.concatenate(shown)))
    ax.legend(fontsize=7, loc="best")
    ax.grid(alpha=0.3, which="both")
    fig.suptitle(title or f"{ref.scenario}: VCC response")
    return _save(fig, path)


def _label(name: str, units: dict[str, str]) -> str:
    """An axis label with its unit: the paper's symbol where it has one, else the name."""
    if name in LABELS:
        return LABELS[name]
    unit = units.get(name, "")
    return f"{name} [{unit}]" if unit else name


def aimed_target(res: SimulationResult, i: int) -> tuple[float, int]:
    """(value, whole turns): coordinate i's target as the run aims for it, and how many whole
    turns that is from the target as given.

    An angle whose error is wrapped (every angle but those of ``target.whole_turns``) reaches
    its target at any equivalent q_r + 2 pi k: the run is judged at the one nearest its end.
    """
    c = res.coordinates[i]
    target = float(res.q_target[i])
    if not wraps(c, res.angles, res.whole_turns) or not len(res.q):
        return target, 0
    end = float(res.q[-1, i])
    if not np.isfinite(end):
        return target, 0
    turns = round((end - target - float(wrap_angle(end - target))) / (2 * np.pi))
    return target + 2 * np.pi * turns, int(turns)


def overlay_figure(results: Sequence[SimulationResult], path: str | Path) -> Path:
    """MuJoCo over reduced-model response of one scenario (same axes as :func:`response_figure`)."""
    runs = list(results)
    models = " vs ".join(r.model for r in runs)
    return response_figure(runs, path, title=f"{runs[0].scenario}: {models}")


def singular_curves(
    system: ReducedSystem,
    n: int = 361,
    span1: tuple[float, float] = (-np.pi, np.pi),
    span2: tuple[float, float] = (-np.pi, np.pi),
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Grid (psi1, psi2), D on it and the P2 margin det(R1)/H; their zero sets are Fig. 5.

    D = a_hat c - c_hat a vanishes trivially on psi1 = psi1r (that is P1, handled by lambda2 >
    lambda1); dividing by H = psi1 - psi1r leaves the curves that interrupt convergence (P2).
    """
    ctl = VCCController(system, Gains(1.0, 2.0, 1.0))
    p1, p2 = np.meshgrid(np.linspace(*span1, n), np.linspace(*span2, n), indexing="ij")
    q = np.stack([p1, p2, np.zeros_like(p1)], axis=-1)
    return p1, p2, system.D(q), ctl.p2_margin(q)


def singular_curve_figure(
    system: ReducedSystem,
    path: str | Path,
    *,
    q0: Sequence[float] | None = None,
    trajectories: Sequence[SimulationResult] = (),
) -> Path:
    """Fig. 5 (singular curves D = 0 in the (psi1, psi2) plane) and Fig. 7 (with trajectories).

    The window is [-pi, pi]^2, widened to hold the trajectories (psi2 may leave it in stage 1).
    """
    qr = system.qr
    return singular_map_figure(
        system,
        path,
        q0=q0,
        trajectories=trajectories,
        spans=((-np.pi, np.pi), (-np.pi, np.pi)),
        title=rf"space robot: singular curves for $\psi_{{1r}}$ = {qr[0] / np.pi:.2f}$\pi$, "
        rf"$\psi_{{2r}}$ = {qr[1] / np.pi:.2f}$\pi$",
    )


def singular_map_figure(
    system: ReducedSystem,
    path: str | Path,
    *,
    q0: Sequence[float] | None = None,
    trajectories: Sequence[SimulationResult] = (),
    spans: Sequence[tuple[float, float]] | None = None,
    title: str | None = None,
    marks: Callable[[plt.Axes], None] | None = None,
    labels: Sequence[str] | None = None,
) -> Path:
    """The singular-curve map of any system in its own joint names (Fig. 5 for one robot).

    The plane of the two actuated coordinates (phi1 the one H fixes, phi2 the zero dynamics),
    shaded by the sign of D; red: the P2 curves det(R1)/H = 0 that stage 1 must not cross;
    dotted: phi1 = phi1r, where D = 0 is the expected P1 zero. ``spans``: the window per
    coordinate (default: [-pi, pi] for an angle, [0, ...] for the hopping robot's l, each
    widened to hold the target and the start), widened to hold the trajectories
    (``vcc-mj check --plot``, Fig. 5 and 7, docs/any_robot.md). ``labels``: the legend of
    each trajectory (default ``trajectory (<model>)``); ``marks(ax)`` draws more on the map
    before the legend (:mod:`vcc_mj.path_figure`: switches, legs and loops).
    """
    c1, c2 = system.coordinates[:2]
    if spans is None:
        pts = [np.asarray(system.qr, float)]
        if q0 is not None:
            pts.append(np.asarray(q0, float))

        def span(j: int, name: str) -> tuple[float, float]:
            if name in system.angles:
                lo = min(-np.pi, *(p[j] - 0.3 for p in pts))
                return lo, max(np.pi, *(p[j] + 0.3 for p in pts))
            top = max(1.0, *(1.5 * abs(p[j]) for p in pts))
            return (0.0, top) if name == "l" else (-top, top)

        spans = (span(0, c1), span(1, c2))
    (lo1, hi1), (lo2, hi2) = spans
    for res in trajectories:
        # a margin of 3 % of the path's extent: its ends are not drawn on the frame
        x, y = res.coord(c1), res.coord(c2)
        mx, my = 0.03 * float(np.ptp(x)), 0.03 * float(np.ptp(y))
        lo1, hi1 = min(lo1, x.min() - mx), max(hi1, x.max() + mx)
        lo2, hi2 = min(lo2, y.min() - my), max(hi2, y.max() + my)
    p1, p2, D, margin = singular_curves(system, span1=(lo1, hi1), span2=(lo2, hi2))
    fig, ax = plt.subplots(figsize=(6.4, 5.6), constrained_layout=True)
    ax.contourf(p1, p2, np.sign(D), levels=[-2, 0, 2], colors=["#fbeeee", "#eef3fb"])
    with np.errstate(all="ignore"):
        ax.contour(p1, p2, margin, levels=[0.0], colors="C3", linewidths=1.8)
    ax.plot([], [], color="C3", lw=1.8, label="singular curve $D = 0$, $H \\neq 0$ (P2)")
    qr = system.qr
    ax.axvline(qr[0], color="0.4", ls=":", lw=1.2, label=f"$D = 0$ on {c1} = {c1}$_r$ (P1)")
    ax.fill_between([], [], color="#eef3fb", label="$D > 0$")
    ax.fill_between([], [], color="#fbeeee", label="$D < 0$")
    ax.plot(qr[0], qr[1], marker="*", ms=14, color="k", ls="none", label="target $q_r$")
    if q0 is not None:
        ax.plot(q0[0], q0[1], marker="o", ms=8, color="C0", ls="none", label="initial $q(0)$")
    for k, res in enumerate(trajectories):
        ax.plot(
            res.coord(c1),
            res.coord(c2),
            label=labels[k] if labels is not None else f"trajectory ({res.model})",
            **_style(res.model, _COLORS[k % len(_COLORS)]),
        )
    if marks is not None:
        marks(ax)
    unit = {c: "rad" if c in system.angles else "m" for c in (c1, c2)}
    ax.set_xlabel(f"{c1} [{unit[c1]}]  (H = {c1} - {c1}$_r$)")
    ax.set_ylabel(f"{c2} [{unit[c2]}]  (zero dynamics N)")
    ax.set_xlim(p1.min(), p1.max())
    ax.set_ylim(p2.min(), p2.max())
    ax.set_title(
        title or f"singular curves for {c1}$_r$ = {qr[0]:.4g}, {c2}$_r$ = {qr[1]:.4g}", fontsize=10
    )
    # with a path drawn, the legend goes where it hides least of it
    ax.legend(fontsize=7, loc="best" if trajectories else "lower left", framealpha=0.85)
    ax.grid(alpha=0.3)
    return _save(fig, path)
