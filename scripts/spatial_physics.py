"""Choose the spatial robot's MuJoCo setting (integrator, timestep, servo gain) by measurement.

Every setting of a grid runs the same manoeuvres through the package's run path
(:func:`vcc_mj.runner.simulate`, what ``vcc-mj run two_arm_satellite --model mujoco`` does):
the config's own half turn and ``--pairs`` Haar-uniform pairs (scripts/spatial_runs.py's
draws). A setting the servo check refuses (kv h / I_eff above the integrator's stability limit
on the run's postures) is recorded as refused with its ratio, not run. Per setting: how many
converged within the tolerance, the largest geodesic error, the first plan's error (the servos'
tracking: the executed path against the planned one), the most plans, the largest relative
angular-momentum drift and the wall time per simulated second.

The choice: the cheapest setting (fewest physics steps per simulated second, then the smallest
wall time) whose every run converged with a relative drift at least 100x under the 1e-6 the
MuJoCo runs must hold, whose servo stiffness is at most half the integrator's limit over the
whole joint box (a re-plan may go anywhere in it; a heavier or lighter plant moves I_eff), and
whose servos' lag costs at most one re-plan (the others are kept for a plant off the model: with
+-10 % on the masses and inertias the first plan misses by up to 0.3 rad and the draws use up
to 4 plans at the shipped setting).

    nice -n 10 python scripts/spatial_physics.py --pairs 2 --seed 31 \
        --rows results/spatial_physics.jsonl --summary docs/spatial_physics.json \
        --write docs/physics.md

Rows are flushed as each run ends and a rerun skips the (setting, run) pairs already in
``--rows``; ``--page-only`` rewrites the page's section from ``--summary`` alone.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from spatial_runs import draw_pairs, run_pair

from vcc_mj import robots
from vcc_mj.config import apply_overrides, read_raw_config, validate
from vcc_mj.errors import ConfigError
from vcc_mj.io import write_section
from vcc_mj.runner import simulate

#: (integrator, timestep [s], kv [N m s/rad]); RK4 over a grid, the first-order integrators
#: at the gain the file ships
GRID = [
    *(("RK4", h, kv) for h in (2e-4, 1e-4, 5e-5, 2.5e-5) for kv in (50.0, 200.0, 800.0)),
    *((i, h, 200.0) for i in ("Euler", "implicitfast") for h in (1e-4, 5e-5)),
]
#: the drift the MuJoCo runs must hold [-], and the margin the choice keeps under it
DRIFT_REQUIRED, DRIFT_MARGIN = 1e-6, 100.0
#: the share of the stability limit the choice allows over the joint box
STIFFNESS_SHARE = 0.5
#: the most plans the choice allows a nominal run (the first and one re-plan)
PLANS_MOST = 2
SECTION = "spatial-physics"


def key(setting) -> str:
    return f"{setting[0]}/{setting[1]:g}/{setting[2]:g}"


def run_setting(raw, robot, setting, pairs, done, f, command):
    integrator, h, kv = setting
    raw = apply_overrides(
        raw, [f"mujoco.integrator={integrator}", f"mujoco.timestep={h}", f"mujoco.kv={kv}"]
    )
    for j, pair in enumerate(pairs):
        if (key(setting), j) in done:
            continue
        t0 = time.perf_counter()
        try:
            if pair is None:  # the config's own manoeuvre
                m = simulate(validate(raw), "mujoco").metrics()
                row = {
                    k: m[k]
                    for k in (
                        "status",
                        "reason",
                        "geodesic_error",
                        "joint_error",
                        "errors_after_plans",
                        "plans",
                        "manoeuvre_time",
                        "relative_momentum_drift",
                        "tolerance",
                    )
                }
                row["servo_stiffness"] = m.get("servo_stiffness")
                row["wall_s"] = time.perf_counter() - t0
            else:
                row = run_pair(raw, robot, j, *pair, "mujoco")
        except ConfigError as exc:
            row = {"status": "refused", "reason": str(exc), "wall_s": time.perf_counter() - t0}
        row |= {"setting": key(setting), "run": j, "command": command}
        f.write(json.dumps(row) + "\n")
        f.flush()
        print(
            json.dumps({k: row.get(k) for k in ("setting", "run", "status", "geodesic_error")}),
            flush=True,
        )
        if row["status"] == "refused":  # the same check refuses every run of the setting
            return


def stiffness(raw, setting) -> dict:
    """kv h / I_eff over the joint box at a setting (the servo check's box ratio)."""
    from vcc_mj.multibody.spatial import load_spatial, servo_stiffness
    from vcc_mj.sim.spatial import STABILITY_LIMIT, SpatialScenario

    integrator, h, kv = setting
    sc = SpatialScenario.of(validate(raw))
    model, srobot, _ = load_spatial(sc.scene, sc.base, sc.actuated)
    box = servo_stiffness(model, srobot, kv, h, points=3)
    return {"box_ratio": float(box.ratio), "limit": STABILITY_LIMIT.get(integrator)}


def summarise(rows: list[dict], raw) -> dict:
    out = []
    for setting in GRID:
        sel = [r for r in rows if r["setting"] == key(setting)]
        if not sel:
            continue
        integrator, h, kv = setting
        entry = {"integrator": integrator, "timestep": h, "kv": kv, "runs": len(sel)}
        entry |= stiffness(raw, setting)
        if sel[0]["status"] == "refused":
            entry["refused"] = sel[0]["reason"]
            out.append(entry)
            continue
        sim = sum(r["manoeuvre_time"] for r in sel)
        drift = [
            r["relative_momentum_drift"] for r in sel if r["relative_momentum_drift"] is not None
        ]
        entry |= {
            "converged": sum(r["status"] == "converged" for r in sel),
            "statuses": sorted({f"{r['status']}/{r['reason']}" for r in sel}),
            "largest_geodesic_error": max(r["geodesic_error"] for r in sel),
            "largest_first_plan_error": max(r["errors_after_plans"][0] for r in sel),
            "plans_most": max(r["plans"] for r in sel),
            "largest_relative_drift": max(drift) if drift else None,
            "simulated_s": sim,
            "wall_s_per_simulated_s": sum(r["wall_s"] for r in sel) / sim,
        }
        out.append(entry)

    def eligible(e):
        return (
            "refused" not in e
            and e["converged"] == e["runs"]
            and e["largest_relative_drift"] is not None
            and e["largest_relative_drift"] <= DRIFT_REQUIRED / DRIFT_MARGIN
            and (e["limit"] is None or e["box_ratio"] <= STIFFNESS_SHARE * e["limit"])
            and e["plans_most"] <= PLANS_MOST
        )

    ok = [e for e in out if eligible(e)]
    choice = min(ok, key=lambda e: (1 / e["timestep"], e["wall_s_per_simulated_s"]), default=None)
    return {"settings": out, "choice": choice}


def section(doc: dict) -> str:
    lines = [
        "## The spatial robot's setting: two_arm_satellite (free joint)",
        "",
        "Written by `python scripts/spatial_physics.py --pairs 2 --seed 31 --write "
        "docs/physics.md` (numbers in [spatial_physics.json](spatial_physics.json)): per "
        "setting, the config's half turn about z and 2 Haar-uniform pairs through "
        "`vcc-mj run`'s path (plan on the fitted model, execute on MuJoCo's free joint, "
        "re-plan from the measured attitude; tolerance 1e-4 rad). kv h / I_eff is the servo "
        "check's worst over the joint box; a setting above the integrator's stability limit on "
        "a run's postures is refused before it starts. Wall times: one process on a shared "
        "2-core machine, comparable within the table only.",
        "",
        "| integrator | timestep [s] | kv | kv h / I_eff (box) | converged | largest error "
        "[rad] | first plan's error [rad] | plans | relative drift | wall s / simulated s |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for e in doc["settings"]:
        head = f"| {e['integrator']} | {e['timestep']:g} | {e['kv']:g} | {e['box_ratio']:.3g} |"
        if "refused" in e:
            lines.append(head + " refused by the servo check | - | - | - | - | - |")
            continue
        drift = e["largest_relative_drift"]
        lines.append(
            head + f" {e['converged']} of {e['runs']} | {e['largest_geodesic_error']:.2g} | "
            f"{e['largest_first_plan_error']:.2g} | {e['plans_most']} | "
            f"{'-' if drift is None else f'{drift:.1e}'} | {e['wall_s_per_simulated_s']:.3f} |"
        )
    c = doc["choice"]
    lines.append("")
    if c is None:
        lines.append("**No setting of the grid meets the choice's rule** (below).")
    else:
        lines.append(
            f"**The choice: {c['integrator']} at {c['timestep']:g} s, kv = {c['kv']:g}** -- the "
            "cheapest setting (fewest physics steps per simulated second) whose every run "
            f"converged, whose relative drift stayed {DRIFT_MARGIN:g}x under the "
            f"{DRIFT_REQUIRED:g} the MuJoCo runs must hold, whose servo stiffness over the "
            f"whole joint box is at most {STIFFNESS_SHARE:g} of the integrator's limit (a "
            "re-plan may go anywhere in the box; a plant heavier or lighter than the model "
            f"moves I_eff), and whose servos' lag costs at most {PLANS_MOST - 1} re-plan (the "
            "others are kept for a plant off the model: with +-10 % on the masses and inertias "
            "the first plan misses by up to 0.3 rad, docs/spatial.md)."
        )
    lines += [
        "",
        "What the rows say. The servo gain sets the tracking: the first plan's error is the "
        "executed path's departure from the planned one, about 1.7e-3 rad at kv 50, 4.4e-4 at"
        " kv 200 and 1.5e-4 at kv 800, whatever the step, and a softer servo needs one re-"
        "plan more. The step sets the drift (RK4 is fourth order: 18-27x less per halving at "
        "kv 200, 16x in the limit) and, with the gain, the servos' stiffness kv h / I_eff, "
        "whose worst is at an arm pitched onto its yaw axis (I_eff nearly vanishes): kv 800 "
        "is refused at 1e-4 s and above, and at 5e-5 s its box ratio is over RK4's limit "
        "2.785 (a re-plan there would blow up). A coarser RK4 step at kv 50 (2e-4 s, 4x fewer"
        " steps) converges on these runs with a drift of 6e-10, but spends a re-plan on the "
        "servos' lag. Euler and implicitfast, first order in the momentum, drift by 1e-4 of "
        "it and leave 2 of 3 runs off target after 4 plans.",
    ]
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", default="two_arm_satellite")
    ap.add_argument("--pairs", type=int, default=2)
    ap.add_argument("--seed", type=int, default=31)
    ap.add_argument("--rows", default="results/spatial_physics.jsonl")
    ap.add_argument("--summary", default="docs/spatial_physics.json")
    ap.add_argument("--write", default=None, help="write the section into this page")
    ap.add_argument("--page-only", action="store_true", help="the section from --summary alone")
    args = ap.parse_args(argv)
    if args.page_only:
        doc = json.loads(Path(args.summary).read_text())
    else:
        raw = read_raw_config(args.config)[0]
        robot = robots.get(validate(raw).system)
        rng = np.random.default_rng(args.seed)
        margin = raw["planner"]["margin"]
        pairs = [None, *draw_pairs(rng, args.pairs, robot.joint_ranges(), margin)]
        rows_path = Path(args.rows)
        rows_path.parent.mkdir(parents=True, exist_ok=True)
        done = set()
        if rows_path.exists():
            for line in rows_path.read_text().splitlines():
                if line.strip():
                    r = json.loads(line)
                    done.add((r["setting"], r["run"]))
        command = " ".join(["python", *sys.argv])
        with rows_path.open("a") as f:
            for setting in GRID:
                run_setting(raw, robot, setting, pairs, done, f, command)
        rows = [json.loads(x) for x in rows_path.read_text().splitlines() if x.strip()]
        doc = {"rows": args.rows, "pairs": args.pairs, "seed": args.seed}
        doc |= summarise(rows, raw)
        Path(args.summary).write_text(json.dumps(doc, separators=(",", ":")) + "\n")
    text = section(doc)
    print(text)
    if args.write:
        write_section(args.write, SECTION, text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
