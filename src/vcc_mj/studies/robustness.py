"""Robustness studies: VCC on plants that are not the controller's model.

Batch runs of the paper, converged and robust configs of both robots, measuring the final state
against ``tolerance`` (1e-3 rad, joints 1e-3) and the status each run reports:

* ``mismatch``: every physical parameter of the plant drawn uniformly within +-p of the model's
  (seed 11, one draw per run, the same draws for every config), p in 0, 2, 5, 10, 20 %; the
  reduced model (vectorised RK4) with ``--draws`` draws and MuJoCo with ``--mj-draws`` (the
  robust space config at 10 % always with ``--draws``: the acceptance test, which asks >= 95 %
  of its runs to converge);
* ``noise``, ``control_rate``, ``servo_gain``, ``joint_damping``, ``angular_momentum``: one
  key at a time on the robust space config in MuJoCo, paper start (noise: ``--mj-draws`` seeds);
* ``agreement``: reduced model against MuJoCo over an n x n grid of the space robot's starts
  (converged config, u_limit 5 rad/s): |theta_mujoco - theta_reduced| at the end.

Each study is written to ``WORK/<study>.json`` and ``.csv`` as soon as it is done (``--work``,
default in a checkout: results/robustness/, not versioned), and a later call skips the studies
already there (``--force`` recomputes): an interrupted call loses nothing it wrote. Then the
figures and the page's summary (summary.json: every number the page shows) are made from those
files into ``--out`` (default in a checkout: docs/studies/robustness/), and the page ``--doc``
(default in a checkout: docs/robustness_study.md) is rendered from that summary, so every number
in the page comes from the runs that wrote them; ``--report-only`` does only this, and
``--page-only`` only renders the page from the summary (no study file needed). MuJoCo runs stop
stepping once they hold their final stage within tolerance (``stop_when_converged``), whose state
is then the final one (stage 2 holds the joints and, without momentum, the body).

Usage::

    vcc-mj study robustness [--draws 200] [--mj-draws 50] [--grid 12] [--only NAME]
    vcc-mj study robustness --page-only
"""

from __future__ import annotations

import argparse
import functools
import json
import math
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
from ..io import atomic_write
from ..progress import iter_bar
from ..sim.results import BatchResult
from ..simulation import simulate_batch_mujoco, simulate_batch_reduced
from .common import (
    add_page_only,
    add_work,
    argument_parser,
    cell_centres,
    docs_path,
    page_from_summary,
    with_progress,
    work_path,
    write_csv,
    write_summary,
)

#: the default --out (figures, the page's summary) and --doc, inside a checkout
OUT = "docs/studies/robustness"
DOC = "docs/robustness_study.md"
#: the page's summary, in --out: every number the page shows, from which it is rendered
SUMMARY = "summary.json"

CONFIGS = {
    robot: (robot, f"{robot}_converged", f"{robot}_robust")
    for robot in ("space_robot", "hopping_robot")
}
LEVELS = (0.0, 0.02, 0.05, 0.10, 0.20)
SEED = 11
#: the acceptance test (>= 95 % of its runs converge): this config in MuJoCo at this level
ACCEPTANCE = ("space_robot_robust", 0.10)


def factors(robot: str, level: float, n: int) -> dict[str, np.ndarray]:
    """Plant-over-model ratios of each parameter: n uniform draws within +-level (seed 11; the
    first n of 200 whatever n, so that a smaller study is a prefix of a larger one)."""
    return robots.get(robot).randomise(np.random.default_rng(SEED), level, n, pool=200)


def tolerances(cfg) -> tuple[float, float]:
    return float(cfg.tolerance["theta"]), float(cfg.tolerance["joints"])


def rows_of(res: BatchResult, **fixed: Any) -> dict[str, list]:
    """Per-run rows: the fixed columns, then what the study reads of each run."""
    B = len(res.theta_error)
    joint_err = np.max(np.abs(res.error[:, :2]), axis=1)
    peak = res.extra.get("peak_joint_speed", np.max(res.peak_u, axis=1))
    cols: dict[str, list] = {k: [v] * B if np.ndim(v) == 0 else list(v) for k, v in fixed.items()}
    cols.update(
        theta_error=list(res.theta_error),
        joint_error=list(joint_err),
        status=list(res.status_names()),
        reason=list(res.reason_names()),
        converged_time=list(res.converged_time),
        peak_joint_speed=list(peak),
        cycles=list(res.cycles),
        wall_time_s=[res.info.get("wall_time_s", np.nan) / B] * B,
    )
    if "relative_momentum_drift" in res.extra:
        cols["relative_momentum_drift"] = list(res.extra["relative_momentum_drift"])
    return cols


def extend(acc: dict[str, list], more: dict[str, list]) -> None:
    for k, v in more.items():
        acc.setdefault(k, []).extend(v)


def run_batch(name: str, model: str, overrides: list[str], **kw: Any) -> BatchResult:
    cfg = load_config(name, overrides)
    if model == "reduced":
        return with_progress(simulate_batch_reduced, cfg, f"{name} [reduced]", **kw)
    return with_progress(
        simulate_batch_mujoco,
        cfg,
        f"{name} [mujoco]",
        nthread=2,
        stop_when_converged=tolerances(cfg),
        **kw,
    )


# ---- the studies ---------------------------------------------------------------------------------
#: MuJoCo mismatch runs per part file: each part is written as soon as it is done, so that an
#: interrupted study (hours at 200 draws) resumes where it stopped
PART_DRAWS = 50


def study_mismatch(args: argparse.Namespace, model: str) -> dict[str, list]:
    rows: dict[str, list] = {}
    parts = args.work / f"mismatch_{model}.parts" if model == "mujoco" else None
    # the robust configs first, the paper's next, the converged ones (the dearest: on a plant
    # off the model they run to T) last: an interrupted MuJoCo study has the telling ones
    for kind in (2, 0, 1):
        for robot, names in CONFIGS.items():
            name = names[kind]
            for level in LEVELS:
                n = args.draws if model == "reduced" else args.mj_draws
                n = 1 if level == 0.0 else n  # every draw is the model itself
                step = PART_DRAWS if parts is not None else n
                for a in range(0, n, step):
                    b = min(n, a + step)
                    extend(rows, mismatch_part(name, robot, model, level, a, b, parts))
    return rows


def mismatch_part(
    name: str, robot: str, model: str, level: float, a: int, b: int, parts: Path | None
) -> dict[str, list]:
    """Draws a..b-1 of config ``name`` at mismatch ``level``: their rows, read from the part
    file of an earlier call when there is one (``parts``, MuJoCo only) and it ran the config as
    it is now (its resolved config's hash: a part of a config since changed, e.g. its servo, is
    run again)."""
    path = None if parts is None else parts / f"{name}-{level:g}-{a}-{b}.json"
    cfg = load_config(name)
    config_hash = _config_hash(name)
    if path is not None and path.exists():
        done = part_rows(path)
        if done is not None:
            return done
        print(f"  {path.name}: made with another {name} config: run again", flush=True)
    acceptance = None if parts is None else parts.parent / "acceptance.json"
    if name == ACCEPTANCE[0] and level == ACCEPTANCE[1] and acceptance and acceptance.exists():
        # the acceptance study ran these very draws (the same factors, config and call)
        done = json.loads(acceptance.read_text())["rows"]
        if len(done["draw"]) >= b:
            keep = [k for k in done if not k.startswith("factor_")]
            rows = {k: done[k][a:b] for k in keep}
            assert path is not None
            path.parent.mkdir(parents=True, exist_ok=True)
            write_summary(path, {"from": acceptance.name, "config_hash": config_hash, "rows": rows})
            return rows
    f = {k: v[a:b] for k, v in factors(robot, level, b).items()}
    p = cfg.params
    t = time.perf_counter()
    res = run_batch(name, model, [], plant_params={k: p[k] * f[k] for k in f})
    if np.any(res.status_names() == "interrupted"):  # Ctrl-C, SIGTERM: no part of unfinished runs
        raise KeyboardInterrupt
    print(
        f"  mismatch {model} {name} {level:.0%} draws {a}-{b - 1}: {res.counts()} "
        f"({time.perf_counter() - t:.0f} s)",
        flush=True,
    )
    rows = rows_of(res, robot=robot, model=model, config=name, level=level, draw=np.arange(a, b))
    if path is not None:
        path.parent.mkdir(parents=True, exist_ok=True)
        wall = time.perf_counter() - t
        write_summary(path, {"wall_time_s": wall, "config_hash": config_hash, "rows": rows})
    return rows


def part_rows(path: Path) -> dict[str, list] | None:
    """The rows of a mismatch part file, or None if it was made with another version of its
    config than the bundled one now (its resolved config's hash): such a part is run again,
    and no page shows it."""
    doc = json.loads(path.read_text())
    rows = doc["rows"]
    return rows if doc.get("config_hash") == _config_hash(rows["config"][0]) else None


@functools.lru_cache(maxsize=16)
def _config_hash(name: str) -> str:
    return load_config(name).hash()


#: one key at a time on the robust space config in MuJoCo (paper start)
SINGLE_KEY = {
    "noise": ("sensors.noise_std", (0.0, 1e-5, 1e-4, 3e-4, 1e-3)),
    "control_rate": ("mujoco.control_rate", (1000, 500, 200, 100)),
    "servo_gain": ("mujoco.kv", (250, 500, 1000, 2000)),
    "joint_damping": ("plant.joint_damping", (0.0, 0.01, 0.1, 1.0)),
    "angular_momentum": ("initial.angular_momentum", (0.0, 1e-4, 1e-3, 3e-3, 1e-2)),
}


def study_single_key(study: str, args: argparse.Namespace) -> dict[str, list]:
    key, values = SINGLE_KEY[study]
    rows: dict[str, list] = {}
    for v in values:
        if study == "noise" and v > 0:
            for seed in range(args.mj_draws):
                res = run_batch(
                    "space_robot_robust", "mujoco", [f"{key}={v}", f"sensors.seed={seed}"]
                )
                extend(rows, rows_of(res, key=key, value=v, seed=seed))
            print(f"  {study} {v}: {args.mj_draws} seeds", flush=True)
            continue
        res = run_batch("space_robot_robust", "mujoco", [f"{key}={v}"])
        print(f"  {study} {v}: {res.counts()} {res.theta_error}", flush=True)
        extend(rows, rows_of(res, key=key, value=v, seed=0))
    return rows


def study_agreement(args: argparse.Namespace) -> dict[str, list]:
    n = args.grid
    x = cell_centres(-np.pi, np.pi, n)
    P1, P2 = np.meshgrid(x, x, indexing="ij")
    cfg = load_config("space_robot_converged")
    q0 = np.stack([P1.ravel(), P2.ravel(), np.full(n * n, cfg.q0()[2])], -1)
    red = with_progress(simulate_batch_reduced, cfg, "agreement [reduced]", q0=q0)
    mj = with_progress(simulate_batch_mujoco, cfg, "agreement [mujoco]", q0=q0, nthread=2)
    rows = rows_of(mj, psi1_0=q0[:, 0], psi2_0=q0[:, 1])
    rows["reduced_theta_error"] = list(red.theta_error)
    rows["reduced_status"] = list(red.status_names())
    dth = np.abs(np.angle(np.exp(1j * (mj.q_final[:, 2] - red.q_final[:, 2]))))
    rows["theta_mujoco_minus_reduced"] = list(dth)
    return rows


def study_acceptance(args: argparse.Namespace) -> dict[str, list]:
    """The acceptance test: the robust space config in MuJoCo, 10 % mismatch, ``--draws``
    draws."""
    name, level = ACCEPTANCE
    robot = "space_robot"
    f = factors(robot, level, args.draws)
    p = load_config(name).params
    res = run_batch(name, "mujoco", [], plant_params={k: p[k] * f[k] for k in f})
    print(f"  acceptance: {res.counts()}", flush=True)
    return rows_of(
        res,
        robot=robot,
        model="mujoco",
        config=name,
        level=0.10,
        draw=np.arange(args.draws),
        **{f"factor_{k}": f[k] for k in f},
    )


STUDIES = ("acceptance", *SINGLE_KEY, "mismatch", "mismatch_mujoco", "agreement")


def compute(study: str, args: argparse.Namespace) -> dict[str, list]:
    if study == "acceptance":
        return study_acceptance(args)
    if study == "mismatch":
        return study_mismatch(args, "reduced")
    if study == "mismatch_mujoco":
        return study_mismatch(args, "mujoco")
    if study == "agreement":
        return study_agreement(args)
    return study_single_key(study, args)


# ---- report --------------------------------------------------------------------------------------
def load(out: Path, study: str) -> dict[str, np.ndarray]:
    """A study's rows. The MuJoCo mismatch study's cells (config x level) that its part files
    cover are taken from those (a call still under way, or interrupted, shows what it has done;
    each cell of the page says how many runs it holds), the others from its last complete file.
    Rows of a config that has changed since they were made (the hash of the resolved config each
    MuJoCo study records) are left out, like such parts: a page never shows another config's
    numbers under a config's name."""
    doc = json.loads((out / f"{study}.json").read_text())
    rows = doc["rows"]
    if "config_hashes" in doc:
        current = {n for n, h in doc["config_hashes"].items() if _config_hash(n) == h}
        keep = [i for i, n in enumerate(rows["config"]) if n in current]
        rows = {k: [v[i] for i in keep] for k, v in rows.items()}
    paths = sorted((out / f"{study}.parts").glob("*.json"))
    parts = [part for part in map(part_rows, paths) if part is not None]
    if study == "mismatch_mujoco" and parts:
        done: dict[str, list] = {}
        for part in parts:
            extend(done, part)
        cells = set(zip(done["config"], done["level"], strict=True))
        keep = [
            i
            for i, cell in enumerate(zip(rows["config"], rows["level"], strict=True))
            if cell not in cells
        ]
        rows = {k: [v[i] for i in keep] + list(done[k]) for k, v in rows.items()}
    return {k: np.asarray(v) for k, v in rows.items()}


def honest(rows: dict[str, np.ndarray], theta_tol: float = 1e-3, joint_tol: float = 1e-3) -> int:
    """Runs that say converged with an error above tolerance (must be 0)."""
    conv = rows["status"] == "converged"
    over = (rows["theta_error"] > theta_tol) | (rows["joint_error"] > joint_tol)
    return int(np.sum(conv & over))


def fmt(v: float) -> str:
    return "-" if not np.isfinite(v) else f"{v:.2g}"


# ---- the page's summary: every number the page shows, from the study files -----------------
def mismatch_summary(work: Path, study: str) -> dict[str, Any]:
    """Per robot, config and level: converged runs, runs, median and 95th percentile of
    |theta - theta_r| [rad] (None: no run)."""
    r = load(work, study)
    cells: dict[str, dict[str, list]] = {}
    for robot, names in CONFIGS.items():
        for name in names:
            row = []
            for lv in LEVELS:
                m = (r["robot"] == robot) & (r["config"] == name)
                m &= np.isclose(r["level"].astype(float), lv)
                e = r["theta_error"][m].astype(float)
                c = int(np.sum(r["status"][m] == "converged"))
                row.append(
                    [c, len(e), float(np.median(e)), float(np.percentile(e, 95))]
                    if len(e)
                    else None
                )
            cells.setdefault(robot, {})[name] = row
    paths = sorted((work / f"{study}.parts").glob("*.json"))
    parts = sum(part_rows(path) is not None for path in paths)
    return {"cells": cells, "parts": parts, "honest": honest(r), "runs": len(r["status"])}


def acceptance_summary(work: Path) -> dict[str, Any]:
    r = load(work, "acceptance")
    e = r["theta_error"].astype(float)
    conv = r["status"] == "converged"
    t = r["converged_time"].astype(float)
    return {
        "converged": int(conv.sum()),
        "runs": len(e),
        "pct": float(100 * conv.mean()),
        "reasons": {k: int(np.sum(r["reason"] == k)) for k in sorted(set(r["reason"]) - {""})},
        "theta_error": [float(np.median(e)), float(np.percentile(e, 95)), float(np.max(e))],
        "converged_time": [
            float(np.nanmedian(t)),
            float(np.nanpercentile(t, 90)),
            float(np.nanmax(t)),
        ],
        "peak_joint_speed": float(np.max(r["peak_joint_speed"].astype(float))),
        "drift": float(np.max(r["relative_momentum_drift"].astype(float))),
        "honest": honest(r),
    }


def single_key_summary(work: Path, study: str) -> dict[str, Any]:
    r = load(work, study)
    rows = []
    for v in sorted(set(r["value"].astype(float))):
        m = np.isclose(r["value"].astype(float), v)
        rows.append(
            {
                "value": v,
                "runs": int(m.sum()),
                "converged": int(np.sum(r["status"][m] == "converged")),
                "reasons": sorted(set(r["reason"][m]) - {""}),
                "theta_error": float(np.max(r["theta_error"][m].astype(float))),
                "joint_error": float(np.max(r["joint_error"][m].astype(float))),
                "peak_joint_speed": float(np.max(r["peak_joint_speed"][m].astype(float))),
            }
        )
    return {"values": rows, "honest": honest(r)}


def agreement_summary(work: Path) -> dict[str, Any]:
    r = load(work, "agreement")
    d = r["theta_mujoco_minus_reduced"].astype(float)
    both = (r["status"] == "converged") & (r["reduced_status"] == "converged")
    return {
        "n": math.isqrt(len(d)),
        "runs": len(d),
        "same_status": int(np.sum(r["status"] == r["reduced_status"])),
        "both_converged": int(both.sum()),
        "within": int(np.sum(d <= 5e-3)),
        "within_pct": float(100 * np.mean(d <= 5e-3)),
        "median": float(np.median(d)),
        "max": float(np.max(d)),
        "max_both": float(np.max(d[both])) if both.any() else None,
    }


def summarise(work: Path) -> dict[str, Any]:
    """The page's summary: per study on disk its wall time, date and section's numbers."""
    studies: dict[str, Any] = {}
    for study in STUDIES:
        if not (work / f"{study}.json").exists():
            continue
        doc = json.loads((work / f"{study}.json").read_text())
        if study in ("mismatch", "mismatch_mujoco"):
            numbers = mismatch_summary(work, study)
        elif study == "acceptance":
            numbers = acceptance_summary(work)
        elif study == "agreement":
            numbers = agreement_summary(work)
        else:
            numbers = single_key_summary(work, study)
        studies[study] = {
            "wall_time_s": doc["wall_time_s"],
            "date": doc["machine"]["date"],
            **numbers,
        }
    return {"studies": studies}


# ---- the page, from the summary ------------------------------------------------------------
def mismatch_section(lines: list[str], study: str, sm: dict[str, Any]) -> None:
    model = "reduced" if study == "mismatch" else "mujoco"
    lines += [
        f"## Model mismatch, {model}",
        "",
        "Every plant parameter uniformly within +-p of the model's (the controller keeps the "
        "model); converged = final |theta - theta_r| <= 1e-3 rad and both joints within 1e-3. "
        "Cells: converged / runs; median, 95th percentile of |theta - theta_r| [rad] (p = 0: the "
        "model itself, one run).",
        "",
    ]
    if model == "mujoco" and sm["parts"]:
        lines += [
            f"The cells its part files cover ({sm['parts']} files in `{study}.parts/` of the "
            f"work folder, up to "
            f"{PART_DRAWS} draws each, written as each is done: the study takes hours on two "
            "cores and resumes from them) hold the draws done so far; the other cells are "
            "from its last complete call (-: none yet with the config as it is now).",
            "",
        ]
    for robot, names in CONFIGS.items():
        lines += [
            f"### {robot}",
            "",
            "| config | " + " | ".join(f"{lv:.0%}" for lv in LEVELS) + " |",
            "|---|" + "---:|" * len(LEVELS),
        ]
        for name in names:
            cells = [
                "-" if c is None else f"{c[0]}/{c[1]}; {fmt(c[2])}, {fmt(c[3])}"
                for c in sm["cells"][robot][name]
            ]
            lines.append(f"| `{name}` | " + " | ".join(cells) + " |")
        lines.append("")
    lines += [
        f"![final error against mismatch, {model}](studies/robustness/{study}.png)",
        "",
        f"Runs reporting `converged` above tolerance: {sm['honest']} of {sm['runs']}.",
        "",
    ]


def acceptance_section(lines: list[str], sm: dict[str, Any]) -> None:
    e, t = sm["theta_error"], sm["converged_time"]
    lines += [
        "## Acceptance: robust space config, MuJoCo, +-10 % on every parameter",
        "",
        f"* converged within 1e-3 (theta and joints): **{sm['converged']} of {sm['runs']}** "
        f"({sm['pct']:.1f} %; the criterion: >= 95 %); others: {sm['reasons'] or 'none'}",
        f"* |theta - theta_r| [rad]: median {fmt(e[0])}, 95 % {fmt(e[1])}, max {fmt(e[2])}",
        f"* converged at [s]: median {fmt(t[0])}, 90 % {fmt(t[1])}, max {fmt(t[2])}; peak joint "
        f"speed {sm['peak_joint_speed']:.3f} rad/s (u_limit 5)",
        f"* relative momentum drift: max {fmt(sm['drift'])}",
        f"* runs reporting `converged` above tolerance: {sm['honest']}",
        "",
    ]


def single_key_section(lines: list[str], study: str, sm: dict[str, Any]) -> None:
    key, _ = SINGLE_KEY[study]
    lines += [
        f"## `{key}` (robust space config, MuJoCo, paper start)",
        "",
        "| value | runs | converged | reasons | max \\|theta - theta_r\\| [rad] | max joint error "
        "| peak joint speed [rad/s] |",
        "|---:|---:|---:|---|---:|---:|---:|",
    ]
    for v in sm["values"]:
        lines.append(
            f"| {v['value']:g} | {v['runs']} | {v['converged']} | "
            f"{', '.join(v['reasons']) or '-'} | {fmt(v['theta_error'])} | "
            f"{fmt(v['joint_error'])} | {v['peak_joint_speed']:.3f} |"
        )
    lines += ["", f"Runs reporting `converged` above tolerance: {sm['honest']}.", ""]


def agreement_section(lines: list[str], sm: dict[str, Any]) -> None:
    n, runs = sm["n"], sm["runs"]
    both = "-" if sm["max_both"] is None else fmt(sm["max_both"])
    lines += [
        f"## Reduced model against MuJoCo over {n} x {n} starts",
        "",
        "`space_robot_converged` (u_limit 5 rad/s) from each (psi1, psi2) start, paper theta0 and "
        "target: final theta of MuJoCo against the reduced model (vectorised RK4 at dt 1e-3 s).",
        "",
        f"* same status: {sm['same_status']} of {runs}; both converged: {sm['both_converged']}",
        f"* |theta_mujoco - theta_reduced| <= 5e-3 rad: {sm['within']} of {runs} "
        f"({sm['within_pct']:.1f} %); median {fmt(sm['median'])}, max {fmt(sm['max'])}",
        f"* on the starts where both converged: max {both}",
        "",
        "![agreement map](studies/robustness/agreement.png)",
        "",
    ]


def figures(work: Path, out: Path) -> None:
    """The figures of the page, from the study files in ``work``, into ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    for study in ("mismatch", "mismatch_mujoco"):
        if not (work / f"{study}.json").exists():
            continue
        r = load(work, study)
        fig, axes = plt.subplots(1, 2, figsize=(10, 4), sharey=True)
        for ax, robot in zip(axes, CONFIGS, strict=True):
            for name in CONFIGS[robot]:
                med, p95 = [], []
                for lv in LEVELS:
                    m = (r["robot"] == robot) & (r["config"] == name)
                    e = r["theta_error"][m & np.isclose(r["level"].astype(float), lv)]
                    e = e.astype(float)
                    med.append(np.median(e) if len(e) else np.nan)
                    p95.append(np.percentile(e, 95) if len(e) else np.nan)
                lv = 100 * np.asarray(LEVELS)
                (line,) = ax.semilogy(lv, np.maximum(med, 1e-9), "o-", label=name)
                ax.semilogy(lv, np.maximum(p95, 1e-9), "--", color=line.get_color())
            ax.axhline(1e-3, color="k", lw=0.8)
            ax.set_title(f"{robot}, {'reduced' if study == 'mismatch' else 'MuJoCo'}")
            ax.set_xlabel("mismatch [%]")
            ax.legend(fontsize=7)
        axes[0].set_ylabel("|theta - theta_r| [rad] (median, 95 % dashed)")
        fig.tight_layout()
        fig.savefig(out / f"{study}.png", dpi=110)
        plt.close(fig)
    if (work / "agreement.json").exists():
        r = load(work, "agreement")
        d = r["theta_mujoco_minus_reduced"].astype(float)
        n = math.isqrt(len(d))
        fig, ax = plt.subplots(figsize=(5.5, 4.5))
        im = ax.imshow(
            np.log10(np.maximum(d, 1e-12)).reshape(n, n).T,
            origin="lower",
            extent=(-np.pi, np.pi, -np.pi, np.pi),
            cmap="viridis",
        )
        fig.colorbar(im, ax=ax, label="log10 |theta_mj - theta_red| [rad]")
        ax.set_xlabel("psi1(0) [rad]")
        ax.set_ylabel("psi2(0) [rad]")
        fig.tight_layout()
        fig.savefig(out / "agreement.png", dpi=110)
        plt.close(fig)


def report(work: Path, out: Path, doc_path: Path) -> None:
    """From the study files in ``work``: the figures and the page's summary into ``out``, and
    the page rendered from that summary."""
    figures(work, out)
    page_from_summary(out / SUMMARY, lambda sm: render(sm, out, doc_path), summarise(work))


def render(summary: dict[str, Any], out: Path, doc_path: Path) -> None:
    """Write the page ``doc_path`` from its summary (:func:`summarise`), its links to the
    figures in ``out`` relative to it."""
    lines = [
        "# Robustness studies",
        "",
        "Generated by `vcc-mj study robustness` from its runs (kept in `results/robustness/`, "
        "not versioned); the numbers below are in `docs/studies/robustness/summary.json`, from "
        "which `vcc-mj study robustness --page-only` rewrites this page (the design these "
        "numbers test: docs/robustness.md). MuJoCo at each config's own physics (RK4, 5e-5 s).",
        "",
    ]
    meta = []
    for study in STUDIES:
        sm = summary["studies"].get(study)
        if sm is None:
            lines += [f"## {study}", "", "Not computed yet.", ""]
            continue
        meta.append(f"`{study}` {sm['wall_time_s']:.0f} s ({sm['date']})")
        if study in ("mismatch", "mismatch_mujoco"):
            mismatch_section(lines, study, sm)
        elif study == "acceptance":
            acceptance_section(lines, sm)
        elif study == "agreement":
            agreement_section(lines, sm)
        else:
            single_key_section(lines, study, sm)
    lines += ["Wall times on a shared 2-core machine: " + ", ".join(meta) + ".", ""]
    # the figures' links, written as studies/robustness/<file>, relative to the page
    links = Path(os.path.relpath(out.resolve(), doc_path.resolve().parent)).as_posix()
    text = "\n".join(lines).replace("](studies/robustness/", f"]({links}/")
    atomic_write(doc_path, lambda f: f.write(text))
    print(f"wrote {doc_path}")


def main(argv: list[str] | None = None) -> int:
    p = argument_parser("robustness", __doc__)
    p.add_argument("--draws", type=int, default=200, help="mismatch draws (reduced)")
    p.add_argument("--mj-draws", type=int, default=50, help="mismatch draws / noise seeds (MuJoCo)")
    p.add_argument("--grid", type=int, default=12, help="agreement grid n x n")
    p.add_argument("--only", choices=STUDIES, action="append", help="these studies only")
    p.add_argument("--force", action="store_true", help="recompute studies already written")
    p.add_argument(
        "--report-only",
        action="store_true",
        help="only the figures, the summary and the page, from the study files in --work",
    )
    add_page_only(p)
    p.add_argument(
        "--out",
        type=Path,
        default=None,
        help=f"folder of the figures and the page's summary (default in a checkout: {OUT})",
    )
    add_work(p, "robustness")
    p.add_argument(
        "--doc", type=Path, default=None, help=f"the page written (default in a checkout: {DOC})"
    )
    args = p.parse_args(argv)
    out = docs_path(args.out, OUT, "--out")
    doc = docs_path(args.doc, DOC, "--doc")
    if args.page_only:
        page_from_summary(out / SUMMARY, lambda sm: render(sm, out, doc))
        return 0
    work = args.work = work_path(args.work, "robustness", args.out)
    work.mkdir(parents=True, exist_ok=True)
    if not args.report_only:
        for study in iter_bar(args.only or STUDIES, "robustness studies", unit="study"):
            path = work / f"{study}.json"
            if path.exists() and not args.force:
                print(f"{study}: kept {path}")
                continue
            t = time.perf_counter()
            print(f"{study} ...", flush=True)
            rows = compute(study, args)
            write_csv(work / f"{study}.csv", rows)
            summary = {"wall_time_s": time.perf_counter() - t, "rows": rows}
            if study == "mismatch_mujoco":  # the configs it ran, which the page checks
                summary["config_hashes"] = {n: _config_hash(n) for n in set(rows["config"])}
            write_summary(path, summary)
    report(work, out, doc)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
