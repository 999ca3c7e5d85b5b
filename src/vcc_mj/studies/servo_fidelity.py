"""Servo fidelity: MuJoCo against the reduced model on starts that need fast joints.

The reduced model takes q1_dot = u exactly; MuJoCo's velocity servos follow u through a lag
I_eff / kv and, under a load (the reaction of the other arm, centrifugal forces), with a steady
speed error load / kv. Which servo makes MuJoCo's final theta agree with the reduced model's?

The starts: the paper's space-robot schedule (fixed Ts, no speed bound) over a grid of arm
angles, those whose peak joint speed is between 150 and 300 rad/s on the reduced model (RK4
batch, which agrees with DOP853 to 1e-8 here); ``mujoco.u_max`` raised to 1000 so that nothing
saturates. For each servo setting: |theta_mujoco - theta_reduced| at the end of the run, the
saturation count and the relative momentum drift.

Then the hopping design maps' MuJoCo check (vcc_mj.studies.hopping_design, ``mujoco_check``:
the converged schedule on an 8 x 8 grid of r x m1 and r x J) with the velocity servo, its
integral part and its computed-torque feed-forward (``mujoco.feedforward``,
vcc_mj.sim.plants.feedforward): on how many designs MuJoCo and the reduced model agree on
convergence, and for the designs where they do not, both models' final theta errors.
Writes the page ``--doc`` (default in a checkout: docs/servo_fidelity.md) and
``servo_fidelity.json`` into ``--out`` (default in a checkout: docs/studies/).

Usage::

    vcc-mj study servo_fidelity [--grid 30] [--starts 12] [--out DIR --doc PAGE.md]
                                [--physics docs/physics.md]

It also writes the section "servo-fidelity" of ``--physics`` (default in a checkout:
docs/physics.md): what a velocity servo can and cannot do, from these numbers.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from ..config import load_config
from ..io import atomic_write, write_section
from ..simulation import simulate_batch_mujoco, simulate_batch_reduced
from .common import (
    DEFAULT_OUT,
    add_page_only,
    argument_parser,
    arm_angle_grid,
    docs_path,
    machine,
    page_from_summary,
    with_progress,
)
from .hopping_design import PAIRS, mujoco_check

#: every setting below starts from this plain velocity servo, so that each row is the servo it
#: names whatever the configs' own servo is (the paper and converged configs now use the last)
PLAIN = ["mujoco.ki=0", "mujoco.feedforward=none"]
#: servo settings compared: name -> overrides of the paper config (RK4, 5e-5 s, kv 500)
SERVOS = {
    "velocity, kv 500": [],
    "PI, kv 500, ki 3e5": ["mujoco.ki=3e5"],
    "velocity, kv 2000": ["mujoco.kv=2000"],
    "PI, kv 2000, ki 2e6": ["mujoco.kv=2000", "mujoco.ki=2e6"],
    "velocity + feed-forward (backward), kv 500": ["mujoco.feedforward=backward"],
    "velocity + feed-forward (predict), kv 500": ["mujoco.feedforward=predict"],
    "PI + feed-forward (backward), kv 500, ki 3e5": [
        "mujoco.feedforward=backward",
        "mujoco.ki=3e5",
    ],
}
#: the servo's acceptance criteria: |theta_mujoco - theta_reduced| [rad] on the fast starts,
#: and the share of the hopping designs where MuJoCo and the reduced model agree on
#: convergence [%]
AGREE = 5e-3
AGREE_MAPS = 95.0
#: hopping servo settings compared on the design maps (configs/hopping_robot_converged.yaml:
#: kv 1000): ki ~ kv^2 / (4 I_eff) damps the slide critically for I_eff ~ 0.8 kg
HOPPING_SERVOS = {
    "velocity, kv 1000": [],
    "PI, kv 1000, ki 3e5": ["mujoco.ki=3e5"],
    "velocity + feed-forward (backward), kv 1000": ["mujoco.feedforward=backward"],
    "PI + feed-forward (backward), kv 1000, ki 3e5": [
        "mujoco.feedforward=backward",
        "mujoco.ki=3e5",
    ],
}


def disagreements(chk: dict, pair: str) -> list[dict]:
    """The designs of a MuJoCo check where MuJoCo and the reduced model disagree on convergence:
    the design, both final theta errors [rad] and both cycle counts."""
    out = []
    bad = np.flatnonzero(chk["converged_mujoco"] != chk["converged_reduced"])
    for i in bad.tolist():
        out.append(
            {
                "r": float(chk["r"][i]),
                pair: float(chk[pair][i]),
                "theta_error_reduced": float(chk["theta_error_reduced"][i]),
                "theta_error_mujoco": float(chk["theta_error_mujoco"][i]),
                "cycles_reduced": int(chk["cycles_reduced"][i]),
                "cycles_mujoco": int(chk["cycles_mujoco"][i]),
            }
        )
    return out


def one_cycle(bad: list[dict], pair: str, overrides: list[str]) -> None:
    """Add to each disagreeing design MuJoCo's and the reduced model's |theta - theta_r| [rad]
    at the end of a run of one VCC cycle (``schedule.max_cycles = 1``): how close the first
    cycle came, before the schedule's re-check decides on another."""
    if not bad:
        return
    cfg = load_config("hopping_robot_converged", [*overrides, "schedule.max_cycles=1"])
    params = {k: np.array([b[k] for b in bad]) for k in ("r", pair)}
    mj = simulate_batch_mujoco(cfg, params=params)
    red = simulate_batch_reduced(cfg, params=params)
    for b, em, er in zip(bad, mj.theta_error.tolist(), red.theta_error.tolist(), strict=True):
        b["one_cycle_theta_error_mujoco"], b["one_cycle_theta_error_reduced"] = em, er


def main(argv: list[str] | None = None) -> int:
    p = argument_parser("servo_fidelity", __doc__)
    p.add_argument("--grid", type=int, default=30, help="n x n arm-angle grid searched")
    p.add_argument("--starts", type=int, default=12, help="starts compared (spread over peaks)")
    p.add_argument("--mujoco-n", type=int, default=8, help="hopping design grid per axis (0: skip)")
    p.add_argument(
        "--out",
        type=Path,
        default=None,
        help=f"folder of servo_fidelity.json (default in a checkout: {DEFAULT_OUT})",
    )
    p.add_argument(
        "--doc",
        type=Path,
        default=None,
        help="the page written (default in a checkout: docs/servo_fidelity.md)",
    )
    p.add_argument(
        "--physics",
        type=Path,
        default=None,
        help="the page whose section servo-fidelity is written (default: docs/physics.md)",
    )
    p.add_argument(
        "--only",
        default=None,
        metavar="TEXT",
        help="run only the settings whose name contains TEXT (e.g. feed-forward); the others "
        "are kept from servo_fidelity.json, which must hold them for the same starts",
    )
    p.add_argument(
        "--report-only",
        action="store_true",
        help="the same as --page-only: rewrite the pages from servo_fidelity.json",
    )
    add_page_only(p)
    args = p.parse_args(argv)
    out = docs_path(args.out, DEFAULT_OUT, "--out")
    doc = docs_path(args.doc, "docs/servo_fidelity.md", "--doc")
    physics = docs_path(args.physics, "docs/physics.md", "--physics")
    summary = out / "servo_fidelity.json"
    if args.report_only or args.page_only:
        return page_from_summary(summary, lambda data: report(data, doc, physics))
    t0 = time.perf_counter()
    base = ["mujoco.u_max=1000"]
    cfg = load_config("space_robot", base)
    _, grid = arm_angle_grid(args.grid, cfg.q0()[2])
    scan = with_progress(simulate_batch_reduced, cfg, "scan [reduced]", q0=grid)
    peak = np.max(scan.peak_u, axis=1)
    pick = np.flatnonzero(scan.ok & (peak > 150) & (peak < 300))
    pick = pick[np.argsort(peak[pick])[::-1]]
    pick = pick[np.linspace(0, len(pick) - 1, min(args.starts, len(pick))).round().astype(int)]
    q0 = grid[pick]
    red = with_progress(simulate_batch_reduced, cfg, "starts [reduced]", q0=q0)
    earlier = _earlier(out / "servo_fidelity.json", q0, args) if args.only else None
    kept = []
    rows: dict[str, dict] = {}
    for name, ov in SERVOS.items():
        if earlier is not None and args.only not in name:
            rows[name] = earlier["servos"][name]
            kept.append(name)
            continue
        mj = with_progress(
            simulate_batch_mujoco,
            load_config("space_robot", base + PLAIN + ov),
            f"{name} [mujoco]",
            q0=q0,
            nthread=2,
        )
        d = np.abs(np.angle(np.exp(1j * (mj.q_final[:, 2] - red.q_final[:, 2]))))
        rows[name] = {
            "overrides": PLAIN + ov,
            "dtheta": d.tolist(),
            "saturated_instants": int(np.sum(mj.saturation_count)),
            "drift": float(np.max(mj.extra["relative_momentum_drift"])),
            "status": mj.status_names().tolist(),
        }
        print(f"{name}: max {d.max():.3g}, {int(np.sum(d <= AGREE))}/{len(d)} within {AGREE:g}")
    hopping: dict[str, dict] = {}
    if args.mujoco_n:
        paper = load_config("hopping_robot")
        for name, ov in HOPPING_SERVOS.items():
            if earlier is not None and args.only not in name:
                hopping[name] = earlier["hopping_design"][name]
                kept.append(f"{name} (design maps)")
                continue
            cycles = load_config("hopping_robot_converged", PLAIN + ov)
            hopping[name] = {}
            for pair, rng in PAIRS:
                chk = mujoco_check(pair, rng, args.mujoco_n, paper, cycles)
                bad = disagreements(chk, pair)
                one_cycle(bad, pair, PLAIN + ov)
                hopping[name][pair] = {**chk["summary"], "disagree": bad}
            print(name, {k: v["pct_agree"] for k, v in hopping[name].items()}, flush=True)
    data = {
        "grid": args.grid,
        "completed_starts": int(np.sum(scan.ok)),
        "mujoco_n": args.mujoco_n,
        "q0": q0.tolist(),
        "peak_u": peak[pick].tolist(),
        "servos": rows,
        "hopping_overrides": {n: PLAIN + ov for n, ov in HOPPING_SERVOS.items()},
        "hopping_design": hopping,
        "kept_from_earlier_call": kept,
        "wall_time_s": time.perf_counter() - t0,
    }
    data["machine"] = machine()
    return page_from_summary(summary, lambda data: report(data, doc, physics), data)


def _earlier(path: Path, q0: np.ndarray, args: argparse.Namespace) -> dict:
    """The earlier call's numbers that ``--only`` keeps: the same starts and grids, or none."""
    if not path.exists():
        raise SystemExit(f"--only: {path} does not exist (run the whole study first)")
    doc = json.loads(path.read_text())
    same = (
        np.array_equal(np.asarray(doc["q0"]), q0)
        and doc.get("grid") == args.grid
        and doc.get("mujoco_n") == args.mujoco_n
    )
    if not same:
        raise SystemExit(f"--only: {path} holds other starts or grids (run the whole study)")
    if set(doc["servos"]) != set(SERVOS) or set(doc["hopping_design"]) != set(HOPPING_SERVOS):
        raise SystemExit(f"--only: {path} holds other settings (run the whole study)")
    return doc


def _servo_of(name: str, overrides: list[str], kind: str) -> str:
    """``name``, marked where its setting is the servo of a bundled config."""
    ref = "space_robot" if kind == "space" else "hopping_robot_converged"
    keys = ("kv", "ki", "feedforward")
    mine = {k: load_config(ref, overrides).mujoco[k] for k in keys}
    users = [
        c
        for c in (
            ("space_robot", "space_robot_converged")
            if kind == "space"
            else ("hopping_robot", "hopping_robot_converged")
        )
        if {k: load_config(c).mujoco[k] for k in keys} == mine
    ]
    return f"{name} ({', '.join(users)})" if users else name


def report(data: dict, doc: Path, physics: Path) -> int:
    """Write docs/servo_fidelity.md and the section of docs/physics.md from the study's
    numbers (``vcc-mj study servo_fidelity --report-only`` rewrites them from its JSON)."""
    q0 = np.asarray(data["q0"])
    peak = np.asarray(data["peak_u"])
    wall = data["wall_time_s"]
    rows = {_servo_of(n, r["overrides"], "space"): r for n, r in data["servos"].items()}
    hopping = {
        _servo_of(n, data["hopping_overrides"][n], "hopping"): m
        for n, m in data["hopping_design"].items()
    }
    lines = [
        "# Servo fidelity",
        "",
        "Generated by `vcc-mj study servo_fidelity` (the numbers of the run that wrote it).",
        "",
        f"{len(q0)} starts of the paper's space-robot schedule (fixed Ts = 0.5 s, T = 4 s) whose "
        f"peak joint speed on the reduced model is {peak.min():.0f}-{peak.max():.0f} rad/s (of "
        f"{data['completed_starts']} completed starts on a {data['grid']} x {data['grid']} grid "
        "of arm angles), `mujoco.u_max` = 1000 so that nothing saturates, RK4 at 5e-5 s, 1 kHz "
        "control. |theta_mujoco - theta_reduced| at the end of the run [rad]:",
        "",
        f"| servo | max | median | within {AGREE:g} | saturated instants | relative momentum "
        "drift |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    for name, r in rows.items():
        d = np.asarray(r["dtheta"])
        lines.append(
            f"| {name} | {d.max():.2g} | {np.median(d):.2g} | {int(np.sum(d <= AGREE))}/{len(d)} "
            f"| {r['saturated_instants']} | {r['drift']:.2g} |"
        )
    lines += [
        "",
        "A velocity servo kv (u - q_dot) leaves each joint a speed error of (load + I_eff u_dot) "
        "/ kv, and its integral -- a position error along the path -- accumulates over the "
        "run: the joints trace a different path in the (psi1, psi2) plane, and theta, the "
        "holonomy of that path, differs. A stiffer servo shrinks the error only as 1/kv and "
        "costs momentum drift (an explicit integrator needs h kv / I_eff small). The integral "
        "part `mujoco.ki` (a PI servo: kv (u - q_dot) + ki (integral of u - q)) keeps the "
        "joints on the integral of the commanded speeds, so the path error does not accumulate.",
        "",
        "The computed-torque feed-forward `mujoco.feedforward` (vcc_mj.sim.plants.feedforward) "
        "adds, beside the velocity servo, the force the joint needs to follow u: M_eff u_dot + "
        "c_eff, with M_eff = M_aa - M_ab M_bb^-1 M_ba and c_eff = c_a - M_ab M_bb^-1 c_b the "
        "actuated joints' effective inertia and bias force under the free base (the Schur "
        "complement of MuJoCo's mass matrix `M` over the base dofs, c = `qfrc_bias`), written "
        "into `qfrc_applied` at each control instant. The speed error then decays as M_eff "
        "e_dot = -kv e instead of being held at (load + M_eff u_dot) / kv. `backward` estimates "
        "u_dot from the last two set points; `predict` evaluates the controller one period "
        "ahead at the state extrapolated with MuJoCo's joint speeds (plus the part of this "
        "set point the last prediction missed). Neither takes a slope across a switch of "
        'segment, where the set point steps (docs/physics.md, "Servo fidelity").',
        "",
    ]
    if hopping:
        lines += [
            "## Hopping design maps",
            "",
            f"The MuJoCo check of docs/studies.md ({data['mujoco_n']} x {data['mujoco_n']} designs "
            "per map, `configs/hopping_robot_converged.yaml`, designs where the first integral "
            "exists): converged = |theta - theta_r| <= 1e-3 at the end; agree = MuJoCo and the "
            "reduced model both converge or both do not.",
            "",
            "| servo | map | designs | converged, reduced | converged, MuJoCo | agree | max "
            "relative momentum drift |",
            "|---|---|---:|---:|---:|---:|---:|",
        ]
        for name, maps in hopping.items():
            for pair, m in maps.items():
                lines.append(
                    f"| {name} | r x {pair} | {m['runs']} | {m['pct_converged_reduced']:.1f} % | "
                    f"{m['pct_converged_mujoco']:.1f} % | {m['pct_agree']:.1f} % | "
                    f"{m['max_relative_momentum_drift']:.2g} |"
                )
        lines += [
            "",
            "Where they disagree: the designs, both models' final |theta - theta_r| [rad] and the "
            "VCC cycles each ran (the converged schedule starts another cycle while |theta - "
            "theta_r| > schedule.theta_tol = "
            f"{load_config('hopping_robot_converged').schedule['theta_tol']:g} rad):",
            "",
            "| servo | map | disagree | theta error, reduced | theta error, MuJoCo | cycles, "
            "reduced | cycles, MuJoCo | after one cycle, reduced | after one cycle, MuJoCo |",
            "|---|---|---:|---|---|---|---|---|---|",
        ]
        for name, maps in hopping.items():
            for pair, m in maps.items():
                bad = m["disagree"]
                if not bad:
                    lines.append(f"| {name} | r x {pair} | 0 | | | | | | |")
                    continue
                cr = sorted({b["cycles_reduced"] for b in bad})
                cm = sorted({b["cycles_mujoco"] for b in bad})
                lines.append(
                    f"| {name} | r x {pair} | {len(bad)} | {_span(bad, 'theta_error_reduced')} | "
                    f"{_span(bad, 'theta_error_mujoco')} | {', '.join(map(str, cr))} | "
                    f"{', '.join(map(str, cm))} | {_span(bad, 'one_cycle_theta_error_reduced')} | "
                    f"{_span(bad, 'one_cycle_theta_error_mujoco')} |"
                )
        lines.append("")
    kept = data.get("kept_from_earlier_call") or []
    lines += [
        f"Wall time {wall:.0f} s on a shared 2-core machine"
        + (
            f"; kept from the call before (`--only`: settings no change since has touched): "
            f"{'; '.join(kept)}."
            if kept
            else "."
        ),
        "",
    ]
    text = "\n".join(lines)
    atomic_write(doc, lambda f: f.write(text))
    write_section(physics, "servo-fidelity", physics_section(rows, hopping))
    print(f"wrote {doc} and the section servo-fidelity of {physics}")
    return 0


def _span(bad: list[dict], key: str) -> str:
    v = [b[key] for b in bad if key in b]
    return f"{min(v):.2g} - {max(v):.2g}" if v else ""


def _why_maps_disagree(hopping: dict[str, dict], tol: float) -> str:
    """What the designs where MuJoCo and the reduced model disagree have in common, from the
    numbers (each clause only where every such design bears it out)."""
    bad = [b for maps in hopping.values() for m in maps.values() for b in m["disagree"]]
    if not bad:
        return "Every setting agrees with the reduced model on every design."
    err = np.array([b["theta_error_reduced"] for b in bad])
    final = np.array([b["theta_error_mujoco"] for b in bad])
    near = int(np.sum((err > 1e-4) & (err < 1e-2)))
    one = np.array([b["cycles_reduced"] == 1 for b in bad])
    more = np.array([b["cycles_mujoco"] > 1 for b in bad])
    first = np.array([b.get("one_cycle_theta_error_mujoco", np.nan) for b in bad])
    text = (
        f"Over all settings {len(bad)} design runs disagree. The reduced model ends them "
        f"{err.min():.2g} - {err.max():.2g} rad off ({near} within a decade of the 1e-3 "
        f"threshold), in one cycle on {int(one.sum())}. MuJoCo's first cycle ends "
        f"{np.nanmin(first):.2g} - {np.nanmax(first):.2g} rad off, above schedule.theta_tol = "
        f"{tol:g} rad on {int(np.sum(first > tol))}: the converged schedule then starts another "
        f"cycle from a posture near the target (on {int(more.sum())}), and MuJoCo ends "
        f"{final[more].min() if more.any() else np.nan:.2g} - "
        f"{final[more].max() if more.any() else np.nan:.2g} rad off after it."
    )
    if near == 0 and np.all(err <= 1e-3) and np.all(first > tol) and more.sum() >= len(bad) - 1:
        text += (
            " So no disagreement is decided at the 1e-3 convergence threshold: the reduced "
            "model converges on every one, and what decides is whether MuJoCo's first cycle "
            "lands within schedule.theta_tol (each setting's first-cycle errors: the table "
            "above), because the second cycle, started near the target, converged on none of "
            "these designs within simulation.T."
        )
    return text


def physics_section(rows: dict[str, dict], hopping: dict[str, dict]) -> str:
    """The section of docs/physics.md: what a velocity servo can and cannot do, with the
    numbers of this run (the servo settings, their fast-start and design-map agreement, and
    why the settings that fall short do)."""
    tol = load_config("hopping_robot_converged").schedule["theta_tol"]
    lines = [
        "## Servo fidelity: what a velocity servo can and cannot do",
        "",
        "Written by `vcc-mj study servo_fidelity` (the tables behind these numbers: "
        "[servo_fidelity.md](servo_fidelity.md)).",
        "",
        "The reduced model takes q1_dot = u. A velocity servo kv (u - q_dot) exerts a force "
        "only through a speed error: to accelerate its joint at u_dot against the load c_eff "
        "(the reaction of the other joint, centrifugal and Coriolis forces) it needs e = (M_eff "
        "u_dot + c_eff) / kv, with M_eff = M_aa - M_ab M_bb^-1 M_ba the joint's inertia under "
        "the free base. The integral of e is a position error along the path; theta is the "
        "holonomy of the joints' path, so it inherits that error. A stiffer servo shrinks e "
        "only as 1/kv, and an explicit integrator bounds kv (h kv / M_eff small). Two additions "
        "remove e instead of shrinking it: the integral part `mujoco.ki` (a PI servo) pulls "
        "the joint back onto the integral of u, and the computed-torque feed-forward "
        "`mujoco.feedforward` exerts M_eff u_dot + c_eff itself (MuJoCo's own M and qfrc_bias "
        "of the simulated robot, not the controller's model), leaving the servo only the decay "
        "M_eff e_dot = -kv e. Where a segment switches (the paper schedule's Ts) the set "
        "point steps by du; a slope is no estimate across a step, so the feed-forward takes "
        "none there (its impulse M_eff du / dt would come on top of the servo's and overshoot "
        "the new set point), and the servo closes the step alone, lagging the joint angle by "
        "about du M_eff / kv. On the fast starts, whose steps at Ts are hundreds of rad/s, "
        "that lag is most of what the plain servo misses: the feed-forward alone changes "
        "little there, and the integral part, which recovers the lag by passing the new set "
        "point for a moment, closes it. The acceptance criteria: on the fast starts (nothing "
        f"saturating) |theta_mujoco - theta_reduced| <= {AGREE:g} rad on every start; on the "
        f"hopping design maps agreement on convergence on >= {AGREE_MAPS:g} % of the designs.",
        "",
        "| servo (space robot, fast starts) | max abs(theta_mj - theta_red) [rad] | within "
        f"{AGREE:g} | relative momentum drift |",
        "|---|---:|---:|---:|",
    ]
    for name, r in rows.items():
        d = np.asarray(r["dtheta"])
        lines.append(
            f"| {name} | {d.max():.2g} | {int(np.sum(d <= AGREE))}/{len(d)} | {r['drift']:.2g} |"
        )
    if hopping:
        lines += [
            "",
            "| servo (hopping robot, design maps) | agree, r x m1 | agree, r x J | max relative "
            "momentum drift | designs where they disagree: MuJoCo after one cycle [rad] |",
            "|---|---:|---:|---:|---|",
        ]
        for name, maps in hopping.items():
            agree = " | ".join(f"{maps[p]['pct_agree']:.1f} %" for p, _ in PAIRS if p in maps)
            drift = max(m["max_relative_momentum_drift"] for m in maps.values())
            bad = [b for m in maps.values() for b in m["disagree"]]
            one = f"{len(bad)}: {_span(bad, 'one_cycle_theta_error_mujoco')}" if bad else "none"
            lines.append(f"| {name} | {agree} | {drift:.2g} | {one} |")
        lines += ["", _why_maps_disagree(hopping, tol)]
        space = {n: np.max(r["dtheta"]) <= AGREE for n, r in rows.items()}
        maps_ok = {
            n: all(m["pct_agree"] >= AGREE_MAPS for m in maps.values())
            for n, maps in hopping.items()
        }
        met = [n for n, ok in maps_ok.items() if ok]
        fast = [n for n, ok in space.items() if ok]
        lines += [
            "",
            "Settings that meet the map criterion: "
            + ("; ".join(f"'{n}'" for n in met) if met else "none")
            + ". Settings that meet the fast-start criterion: "
            + ("; ".join(f"'{n}'" for n in fast) if fast else "none")
            + ".",
        ]
    servos = {
        name: load_config(name).mujoco
        for name in (
            "space_robot",
            "space_robot_converged",
            "hopping_robot",
            "hopping_robot_converged",
            "space_robot_robust",
            "hopping_robot_robust",
        )
    }
    lines += [
        "",
        "The bundled configs' servos: "
        + "; ".join(
            f"{n}: kv {m['kv']:g}, ki {m['ki']:g}, feedforward {m['feedforward']}"
            for n, m in servos.items()
        )
        + ". The robust configs keep the plain velocity servo they were designed and accepted "
        "with (docs/robustness.md); space_robot_converged keeps its stiffer kv 2000 with the "
        "same ratio ki / kv = 600 1/s as the others.",
        "",
    ]
    return "\n".join(lines)


if __name__ == "__main__":
    raise SystemExit(main())
