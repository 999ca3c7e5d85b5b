"""Baselines: VCC against sinusoids and holonomy loops on the same plants (docs/comparison.md).

VCC against the controllers a researcher would pick instead, on the same plants: writes
docs/comparison.md, docs/comparison/comparison.json and the figures in docs/comparison/.

Every controller -- VCC as configured (``*_converged``, the paper's chained form), the robust VCC
variant (``*_robust``), Murray-Sastry sinusoids and Reyhanoglu-McClamroch holonomy loops
(``controller.kind``) -- runs through the same closed loop (vcc_mj.sim.loop), from the same
start to the same target under the same joint-speed bound ``schedule.u_limit`` and is judged by
the same tolerance. Three sets of runs:

* the paper's start: MuJoCo for the two robots, the reduced model for the chained form, one run
  each for ``--T`` seconds (every sample kept: the figures);
* a sample of the global start grid: n x n joint starts (cell centres), the paper's body angle,
  reduced model (vectorised RK4), each run stopped once it holds its target within tolerance;
* plant-parameter mismatch: every parameter of the simulated robot uniformly +-10 % (seed 11,
  the draws of tests/test_robust.py), the controller on the nominal model, reduced model.

Usage::

    nice vcc-mj study compare [--n 4] [--draws 8] [--T 30] [--quick] [--doc PAGE --out DIR]

The page (``--doc``, default in a checkout: docs/comparison.md) and its folder of figures and
comparison.json (``--out``, default in a checkout: docs/comparison/), the numbers from which the
page is rendered; ``--page-only`` rewrites the page from that file alone.
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from .. import robots
from ..config import load_config
from ..io import atomic_path, write_text
from ..robots import CoordinateKind
from ..scenario import make_system
from ..sim.effort import EffortRecorder
from ..simulation import simulate_batch_mujoco, simulate_batch_reduced
from .common import (
    add_page_only,
    argument_parser,
    docs_path,
    machine,
    page_from_summary,
    with_progress,
)

#: the page's numbers, in --out: the page is rendered from this file
SUMMARY = "comparison.json"
#: RK4 step of the reduced batches [s] (at u_limit = 5 the plant's max_dq = 0.02 allows 4 ms)
DT = 4e-3
#: the mismatch draws of tests/test_robust.py and docs/robustness.md
SEED = 11
#: (label, config, overrides) per robot; the baselines take the converged config's start,
#: target, parameters, bound and tolerance
CONTROLLERS: dict[str, list[tuple[str, str, list[str]]]] = {
    "chained_form": [
        ("vcc (paper, fixed Ts)", "chained_form", []),
        ("vcc event", "chained_form", ["schedule.kind=event", "schedule.Ts_max=20"]),
        ("sinusoids", "chained_form", ["controller.kind=sinusoids"]),
        ("holonomy loops", "chained_form", ["controller.kind=holonomy_loops"]),
    ],
    "hopping_robot": [
        ("vcc converged", "hopping_robot_converged", []),
        ("vcc robust", "hopping_robot_robust", []),
        ("sinusoids", "hopping_robot_converged", ["controller.kind=sinusoids"]),
        ("holonomy loops", "hopping_robot_converged", ["controller.kind=holonomy_loops"]),
    ],
    "space_robot": [
        ("vcc converged", "space_robot_converged", []),
        ("vcc robust", "space_robot_robust", []),
        ("sinusoids", "space_robot_converged", ["controller.kind=sinusoids"]),
        ("holonomy loops", "space_robot_converged", ["controller.kind=holonomy_loops"]),
    ],
}
#: the chained form's config has no speed bound: every controller gets this one [units/s]
CHAINED_U_LIMIT = 5.0
#: values within this fraction of each other are a tie in the verdicts
TIE = 0.02
METRICS = (
    ("theta_error", "final abs(θ − θr) [rad]", "lower"),
    ("time", "time to converge [s]", "lower"),
    ("peak_speed", "peak joint speed", "lower"),
    ("path", "joint path ∫‖φ̇‖dt", "lower"),
    ("energy", "input energy ∫‖u‖²dt", "lower"),
)


def config(label: str, name: str, overrides: list[str], T: float):
    unbounded = "u_limit" not in load_config(name, overrides).schedule
    extra = [f"schedule.u_limit={CHAINED_U_LIMIT}"] if unbounded else []
    return load_config(name, [*overrides, *extra, f"simulation.T={T}"])


def run_batch(cfg, model: str, q0=None, plant_params=None, *, keep=False, stop=True):
    """One batch through the closed loop with an EffortRecorder: (BatchResult, recorder)."""
    tol = cfg.tolerance
    B = 1 if q0 is None and not plant_params else None
    if q0 is None and plant_params:
        B = len(next(iter(plant_params.values())))
    if q0 is not None:
        B = len(q0)
    rec = EffortRecorder(B, tol["theta"], tol["joints"], keep=keep)
    stop_at = (tol["theta"], tol["joints"]) if stop else None
    if model == "mujoco":
        q0 = np.array([cfg.q0()]) if q0 is None else q0
        res = with_progress(
            simulate_batch_mujoco,
            cfg,
            f"{cfg.scenario} [mujoco]",
            q0=q0,
            plant_params=plant_params,
            recorder=rec,
            stop_when_converged=stop_at,
        )
        peak = res.extra["peak_joint_speed"]
    else:
        res = with_progress(
            simulate_batch_reduced,
            cfg,
            f"{cfg.scenario} [reduced]",
            q0=q0,
            plant_params=plant_params,
            dt=DT,
            recorder=rec,
            stop_when_converged=stop_at,
        )
        peak = np.max(res.peak_u, axis=1)
    # a run stopped once converged is not sampled at that instant: it entered there
    time_in = rec.time_to_converge
    time_in = np.where(np.isnan(time_in), res.converged_time, time_in)
    rows = {
        "status": [str(s) for s in res.status],
        "reason": [str(r) if r is not None else "" for r in res.reason],
        "converged": np.asarray(res.converged, bool),
        "theta_error": res.theta_error,
        "time": time_in,
        "peak_speed": np.asarray(peak, float),
        "path": rec.path_length,
        "energy": rec.energy,
        "wall_s": float(res.info["wall_time_s"]),
    }
    return rows, rec


def summarise(rows: dict[str, Any]) -> dict[str, Any]:
    """Fraction converged, and medians (max for the error) over the runs that converged (of a
    single run, its numbers whatever its outcome)."""
    ok = rows["converged"]
    out: dict[str, Any] = {"runs": len(ok), "converged": int(np.sum(ok))}
    out["fraction"] = out["converged"] / out["runs"]
    out["theta_error_median"] = float(np.median(rows["theta_error"]))
    out["theta_error_max"] = float(np.max(rows["theta_error"]))
    # one run (the paper's start): its effort whatever its outcome
    pick = ok if len(ok) > 1 else np.ones(1, bool)
    for k in ("time", "peak_speed", "path", "energy"):
        v = np.asarray(rows[k], float)[pick]
        out[k] = float(np.median(v)) if len(v) else float("nan")
    statuses: dict[str, int] = {}
    for s, r in zip(rows["status"], rows["reason"], strict=True):
        key = s if not r else f"{s} ({r})"
        statuses[key] = statuses.get(key, 0) + 1
    out["statuses"] = statuses
    out["wall_s"] = rows["wall_s"]
    return out


def grid_starts(robot: str, n: int, theta0: float) -> np.ndarray:
    """n x n joint starts at cell centres: chained (q1, q2) in [-3, 3)^2, hopping l in (0, 2),
    psi in [-pi, pi), space (psi1, psi2) in [-pi, pi)^2; the paper's body angle."""

    def centres(lo: float, hi: float) -> np.ndarray:
        e = np.linspace(lo, hi, n + 1)
        return 0.5 * (e[:-1] + e[1:])

    ranges = robots.get(robot).joint_box
    a, b = np.meshgrid(centres(*ranges[0]), centres(*ranges[1]), indexing="ij")
    return np.stack([a.ravel(), b.ravel(), np.full(n * n, theta0)], -1)


def mismatch_draws(robot: str, cfg, draws: int) -> dict[str, np.ndarray]:
    """Plant parameters, each the model's times 1 + 0.1 U(-1, 1), the first ``draws`` of 200
    (the robot's randomiser, as the robustness study's)."""
    rng = np.random.default_rng(SEED)
    factors = robots.get(robot).randomise(rng, 0.1, draws, pool=200)
    return {k: cfg.params[k] * f for k, f in factors.items()}


# ---- figures --------------------------------------------------------------------------------
#: one line style per controller (VCC's two variants share their first cycle's path)
STYLES = ("-", "--", "-.", ":")


def plot_theta(path: Path, robot: str, runs: dict[str, dict[str, np.ndarray]], qr) -> None:
    last = robots.get(robot).coordinates[-1]  # the body angle (the chained form's q3)
    fig, (ax0, ax1) = plt.subplots(2, 1, figsize=(8, 6.5), sharex=True)
    for (label, tr), ls in zip(runs.items(), STYLES, strict=False):
        e = tr["q"][:, 2] - qr[2]
        if last.kind is CoordinateKind.ANGLE:
            e = (e + np.pi) % (2 * np.pi) - np.pi
        ax0.plot(tr["t"], tr["q"][:, 2], ls=ls, label=label)
        ax1.semilogy(tr["t"], np.maximum(np.abs(e), 1e-9), ls=ls, label=label)
    ax0.axhline(qr[2], color="k", lw=0.8, ls=":")
    ax1.axhline(1e-3, color="k", lw=0.8, ls=":", label="tolerance")
    name = "θ [rad]" if last.kind is CoordinateKind.ANGLE else last.name
    ax0.set_ylabel(name)
    ax1.set_ylabel(f"|{name.split()[0]} − target|")
    ax1.set_xlabel("t [s]")
    ax0.legend(fontsize=8)
    ax1.legend(fontsize=8)
    ax0.set_title(f"{robot}: the paper's start, every controller at the same speed bound")
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110)
    plt.close(fig)


def plot_joints(path: Path, robot: str, runs: dict[str, dict[str, np.ndarray]], cfg) -> None:
    fig, ax = plt.subplots(figsize=(6.5, 6))
    for (label, tr), ls in zip(runs.items(), STYLES, strict=False):
        ax.plot(tr["q"][:, 0], tr["q"][:, 1], lw=1.0, ls=ls, label=label)
    q0, qr = cfg.q0(), cfg.qr()
    ax.plot(*q0[:2], "ko", label="start")
    ax.plot(*qr[:2], "k*", ms=12, label="target")
    c = cfg.coordinates
    ax.set_xlabel(c[0])
    ax.set_ylabel(c[1])
    ax.set_title(f"{robot}: joint paths from the paper's start")
    ax.legend(fontsize=8)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110)
    plt.close(fig)


# ---- the document ---------------------------------------------------------------------------
def fmt(v: Any) -> str:
    if isinstance(v, float):
        if v != v:
            return "–"
        return f"{v:.3g}"
    return str(v)


def table(summaries: dict[str, dict[str, Any]], single: bool) -> list[str]:
    head = (
        "| controller | status | final abs(θ − θr) [rad] | time to converge [s] | "
        "peak joint speed | joint path ∫‖φ̇‖dt | input energy ∫‖u‖²dt |"
        if single
        else "| controller | converged | median / max final abs(θ − θr) [rad] | time to converge "
        "[s] | peak joint speed | joint path ∫‖φ̇‖dt | input energy ∫‖u‖²dt | how the rest ended |"
    )
    lines = [head, "|" + "---|" * (head.count("|") - 1)]
    for label, s in summaries.items():
        if single:
            st = next(iter(s["statuses"]))
            lines.append(
                f"| {label} | {st} | {fmt(s['theta_error_max'])} | {fmt(s['time'])} | "
                f"{fmt(s['peak_speed'])} | {fmt(s['path'])} | {fmt(s['energy'])} |"
            )
        else:
            rest = ", ".join(f"{k}: {v}" for k, v in s["statuses"].items() if k != "converged")
            lines.append(
                f"| {label} | {s['converged']}/{s['runs']} | {fmt(s['theta_error_median'])} / "
                f"{fmt(s['theta_error_max'])} | {fmt(s['time'])} | {fmt(s['peak_speed'])} | "
                f"{fmt(s['path'])} | {fmt(s['energy'])} | {rest or '–'} |"
            )
    return lines


def verdicts(summaries: dict[str, dict[str, Any]]) -> list[str]:
    """Where the best VCC variant loses to the best baseline, and where it wins (computed)."""
    vcc = {k: v for k, v in summaries.items() if k.startswith("vcc")}
    base = {k: v for k, v in summaries.items() if not k.startswith("vcc")}
    out = []

    def best(group: dict[str, dict[str, Any]], key: str, higher: bool):
        vals = [(v[key], k) for k, v in group.items() if v[key] == v[key]]
        if not vals:
            return None
        return max(vals) if higher else min(vals)

    checks = [("fraction", "fraction converged", True)] + [
        ("theta_error_max" if k == "theta_error" else k, name, False) for k, name, _ in METRICS
    ]
    for key, name, higher in checks:
        bv, bb = best(vcc, key, higher), best(base, key, higher)
        if bv is None or bb is None:
            continue
        if abs(bb[0] - bv[0]) <= TIE * max(abs(bb[0]), abs(bv[0])):
            out.append(
                f"- a tie on {name} (within {TIE:.0%}): {bv[1]} {fmt(float(bv[0]))}, "
                f"{bb[1]} {fmt(float(bb[0]))}."
            )
        elif (bb[0] > bv[0]) if higher else (bb[0] < bv[0]):
            out.append(
                f"- **VCC loses** on {name}: {bb[1]} {fmt(float(bb[0]))} against the best VCC "
                f"({bv[1]}) {fmt(float(bv[0]))}."
            )
        else:
            out.append(
                f"- VCC wins on {name}: {bv[1]} {fmt(float(bv[0]))} against the best baseline "
                f"({bb[1]}) {fmt(float(bb[0]))}."
            )
    return out


def main(argv: list[str] | None = None) -> int:
    p = argument_parser("compare", __doc__)
    p.add_argument("--n", type=int, default=3, help="grid starts per joint axis")
    p.add_argument("--draws", type=int, default=6, help="mismatched plants per robot")
    p.add_argument("--T", type=float, default=30.0, help="simulation.T of the batches [s]")
    p.add_argument("--T-paper", type=float, default=20.0, help="simulation.T, paper's start [s]")
    p.add_argument(
        "--doc",
        type=Path,
        default=None,
        help="the page (default in a checkout: docs/comparison.md)",
    )
    p.add_argument(
        "--out",
        type=Path,
        default=None,
        help="folder of the figures and comparison.json (default in a checkout: docs/comparison)",
    )
    p.add_argument("--quick", action="store_true", help="tiny sets (smoke test)")
    add_page_only(p)
    args = p.parse_args(argv)
    args.doc = docs_path(args.doc, "docs/comparison.md", "--doc")
    args.out = docs_path(args.out, "docs/comparison", "--out")

    def page(doc: dict[str, Any]) -> None:
        # the links, written as comparison/<file>, relative to the page wherever both are
        figures = Path(os.path.relpath(args.out.resolve(), args.doc.resolve().parent)).as_posix()
        write_text(args.doc, render(doc).replace("](comparison/", f"]({figures}/"))

    if args.page_only:
        page_from_summary(args.out / SUMMARY, page)
        return 0
    if args.quick:
        args.n, args.draws, args.T, args.T_paper = 2, 2, 12.0, 8.0
    doc = measure(args)
    page_from_summary(args.out / SUMMARY, page, doc)
    print(f"wrote {args.doc} and {args.out} in {doc['wall_time_s']:.0f} s")
    return 0


def measure(args: argparse.Namespace) -> dict[str, Any]:
    """Every run of the comparison: the page's numbers (comparison.json) and its figures."""
    t0, cpu0 = time.perf_counter(), time.process_time()
    args.out.mkdir(parents=True, exist_ok=True)
    doc: dict[str, Any] = {
        "T": args.T,
        "T_paper": args.T_paper,
        "n": args.n,
        "draws": args.draws,
        "dt_reduced": DT,
    }
    for robot, ctrls in CONTROLLERS.items():
        model = "mujoco" if robots.get(robot).has_multibody else "reduced"
        doc[robot] = {}
        # 1. the paper's start, whole run kept
        paper, traj = {}, {}
        for label, name, ov in ctrls:
            cfg = config(label, name, ov, args.T_paper)
            rows, rec = run_batch(cfg, model, keep=True, stop=False)
            paper[label] = summarise(rows)
            traj[label] = rec.trajectory(0)
            print(f"{robot} paper start {label}: {paper[label]['statuses']}", flush=True)
        base_cfg = config(*ctrls[0], args.T_paper)
        plot_theta(args.out / f"theta_{robot}.png", robot, traj, base_cfg.qr())
        plot_joints(args.out / f"joints_{robot}.png", robot, traj, base_cfg)
        doc[robot]["paper_start"] = paper
        # 2. the start grid
        grid = {}
        for label, name, ov in ctrls:
            cfg = config(label, name, ov, args.T)
            q0 = grid_starts(robot, args.n, cfg.q0()[2])
            rows, _ = run_batch(cfg, "reduced", q0=q0)
            grid[label] = summarise(rows)
            print(f"{robot} grid {label}: {grid[label]['statuses']}", flush=True)
        doc[robot]["grid"] = grid
        doc[robot]["grid_on_H0"] = starts_on_H0(robot, args.n, base_cfg)
        # 3. plant mismatch
        if robots.get(robot).params:
            mis = {}
            for label, name, ov in ctrls:
                cfg = config(label, name, ov, args.T)
                rows, _ = run_batch(
                    cfg, "reduced", plant_params=mismatch_draws(robot, cfg, args.draws)
                )
                mis[label] = summarise(rows)
                print(f"{robot} mismatch {label}: {mis[label]['statuses']}", flush=True)
            doc[robot]["mismatch"] = mis
    doc["wall_time_s"] = time.perf_counter() - t0
    doc["cpu_time_s"] = time.process_time() - cpu0
    doc["machine"] = machine()
    return doc


def starts_on_H0(robot: str, n: int, cfg) -> int:
    """How many of the n x n grid starts lie on the control constraint H = 0."""
    q0 = grid_starts(robot, n, cfg.q0()[2])
    return int(np.sum(np.asarray(make_system(cfg).H(q0)) == 0.0))


def render(doc: dict[str, Any]) -> str:
    """The page, from comparison.json (:func:`measure`)."""
    T, T_paper, n, draws = doc["T"], doc["T_paper"], doc["n"], doc["draws"]
    md = [
        "# VCC against the controllers of the literature, side by side",
        "",
        "Generated by `vcc-mj study compare` "
        f"(`--n {n} --draws {draws} --T {T:g} --T-paper {T_paper:g}`); every "
        "number below is from "
        "that run (also in [comparison/comparison.json](comparison/comparison.json), from which "
        "`vcc-mj study compare --page-only` rewrites this page).",
        "",
        "Every controller runs through the same closed loop (`vcc_mj.sim.loop`, the one "
        "`Supervisor`, the same plants), from the same start to the same target, under the same "
        "joint-speed bound `schedule.u_limit` (5 rad/s and 5 m/s; the chained form's config has "
        f"none, every controller there gets {CHAINED_U_LIMIT:g}), and is judged by the same "
        "tolerance: converged only if abs(θ − θr) and every joint are within 1e-3 at the end.",
        "",
        "* **vcc converged / vcc robust**: `configs/*_converged.yaml` and `configs/*_robust.yaml`"
        " (event-switched VCC cycles; the robust one adds stage-1 anti-windup and holonomy loops "
        "planned on the model after the first cycle, docs/robustness.md). The chained form: the "
        "paper's fixed Ts = 2 s and the event schedule.",
        "* **sinusoids** (`controller.kind: sinusoids`, Murray & Sastry 1993): the joints on a "
        "straight line to their target, then periods of u1 = a sin ωt, u2 = b cos ωt sized by the "
        "first-order estimate Δθ ≈ −κ(centre) π a b / ω² (exact on the chained form, where one "
        "period gives Δq3 = π a b / ω², as tests/test_baselines.py integrates), re-planned from "
        "the measured θ after every period.",
        "* **holonomy loops** (`controller.kind: holonomy_loops`, Reyhanoglu & McClamroch 1992):"
        " the joints to their target, then rectangular joint loops whose area integral of the "
        "curvature κ = ∂J2/∂φ1 − ∂J1/∂φ2 is the measured error, re-planned after every loop.",
        "",
        "Metrics: the body angle's final error; the time from which the run stays within "
        "tolerance; the peak joint speed (MuJoCo: measured `qvel`; reduced: |u|, which is q̇ "
        "there); the joint path length ∫‖φ̇‖dt (Euclidean in the joint plane: the hopping robot "
        "adds metres and radians) and the input energy ∫‖u‖²dt of the commanded speeds.",
        "",
    ]
    must: list[str] = []
    for robot in CONTROLLERS:
        model = "mujoco" if robots.get(robot).has_multibody else "reduced"
        md += [f"## {robot.replace('_', ' ')}", ""]
        paper = doc[robot]["paper_start"]
        if model == "mujoco":
            for label, sm in paper.items():
                if label.startswith("vcc"):
                    continue
                ok = sm["converged"] == 1 and sm["theta_error_max"] <= 1e-3
                must.append(
                    f"- {robot.replace('_', ' ')}, {label}: {next(iter(sm['statuses']))}, final "
                    f"abs(θ − θr) = {fmt(sm['theta_error_max'])} rad after {T_paper:g} s "
                    f"(MuJoCo) -- {'within' if ok else 'NOT within'} 1e-3."
                )
        md += [
            f"### The paper's start ({'reduced model' if model == 'reduced' else 'MuJoCo'}, "
            f"simulation.T = {T_paper:g} s, the whole run)",
            "",
            *table(paper, single=True),
            "",
            *verdicts(paper),
            "",
            f"![θ(t)](comparison/theta_{robot}.png)",
            f"![joint paths](comparison/joints_{robot}.png)",
            "",
        ]
        grid, on_H0 = doc[robot]["grid"], doc[robot]["grid_on_H0"]
        note = (
            [
                f"{on_H0} of the {n * n} starts lie on the control constraint H = 0, where "
                "VCC's stage 1 is singular (R1 has a zero row): the supervisor stops them at "
                "t = 0 (`failed (singular_P2)`); `schedule.depart: true` would leave H = 0 first.",
                "",
            ]
            if on_H0
            else []
        )
        md += [
            f"### A {n} x {n} start grid (reduced model, RK4 {doc['dt_reduced']:g} s, "
            f"simulation.T = {T:g} s)",
            "",
            "Medians over the runs that converged; a run stops once it holds its target "
            "within tolerance (so a converged run's final error is the error at that instant).",
            "",
            *table(grid, single=False),
            "",
            *note,
            *verdicts(grid),
            "",
        ]
        if "mismatch" in doc[robot]:
            mis = doc[robot]["mismatch"]
            md += [
                f"### {draws} plants 10 % off the model (reduced model, the paper's start, "
                f"simulation.T = {T:g} s)",
                "",
                *table(mis, single=False),
                "",
                *verdicts(mis),
                "",
            ]
    md += [
        "## What the methods say about these numbers",
        "",
        "* The baselines invert no decoupling matrix, so they have no singular curves: a start "
        "from which VCC's stage 1 meets det(R1) = 0 (the D = 0 curves of Fig. 5, `failed "
        "(singular_P2)` above) is just another start to them.",
        "* Their cost is the loops: every loop returns the joints to the target, so a large "
        "body-angle error costs joint travel and time in proportion to its size (loops are "
        "bounded by `controller.size1`, `size2`), and a run that needs more loops than "
        "`simulation.T` allows ends `not_converged (run_ended)`. VCC turns the body along one "
        "path through the joint space with no return trips where its decay models hold.",
        "* Sinusoids size each period with the first-order estimate κ(centre) × area; its error "
        "grows with the loop (tests/test_baselines.py), and the outer loop re-plans it away in "
        "further periods. Holonomy loops use the model's exact area integral, so on the model a "
        "loop that fits within the size bounds removes the whole error, and on a plant 10 % off "
        "it each loop leaves the model's error in the enclosed curvature.",
        "* The baselines leave every path's start on a ramp (up from gain × waypoint_tol at "
        "gain × u_limit), not with a step to the bound: that only re-times their joint paths, "
        "and the PI servo of the paper and converged configs would pass a step's new set point "
        "(docs/physics.md). VCC's stage switch is such a step.",
        "* VCC's converged configs re-run VCC cycles when the body angle is off; on a plant that "
        "is not the model their stage 1 may not converge (`stage_timed_out`), which the robust "
        "variant's anti-windup and model-planned loops address (docs/robustness.md).",
        "",
    ]
    intro_end = md.index("## chained form")
    md[intro_end:intro_end] = [
        "## Each baseline from the paper's start in MuJoCo",
        "",
        *must,
        "",
    ]
    m = doc["machine"]
    md += [
        f"Wall time of the whole comparison: {doc['wall_time_s']:.0f} s on {m['nproc']} cores "
        f"(load average {m['load_average'][0]:.1f}), of which this process computed "
        f"{doc['cpu_time_s']:.0f} s (CPU time).",
        "",
    ]
    return "\n".join(md)


if __name__ == "__main__":
    raise SystemExit(main())
