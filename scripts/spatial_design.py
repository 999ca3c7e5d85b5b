"""What the two-arm satellite's design does to its reach: arm length and arm mass, reduced model.

Each design scales both arms' links (the capsule from the pitch hinge, the tip sphere and its
site) by ``length`` along the link and the links' and tips' masses by ``mass`` (MjSpec edits of
assets/robots/two_arm_satellite/scene.xml; the body, the hubs and the joint ranges stay; the
ranges keep the arms clear of the body and of each other at every length: each arm stays on its
own side, |yaw| <= 1.4 rad). The reduced model is fitted from each edited model as for the
shipped one (:func:`vcc_mj.multibody.spatial.spatial_map`, checked off its grid), and the same
Haar-uniform pairs (joints uniform in the box less the planner's margin) are planned on it by
:class:`vcc_mj.core.spatial.planner.SpatialPlanner` and checked by a fine integration of the
executed path, at 2 rad/s and 1e-4 rad, as scripts/spatial_reach.py does.

    nice -n 10 python scripts/spatial_design.py --pairs 40 --seed 7 \
        --summary docs/spatial_design.json --write docs/spatial.md

Per design: how strongly joint motion turns the body (the connection's and the curvature's size
over the box), converged pairs, the manoeuvre time at the speed bound (median, max, within 60
s), the joints' Euclidean path length (median) and the CPU per pair. Rows go to ``--rows`` (one
JSON line per pair, flushed; a rerun skips the rows already there).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import mujoco
import numpy as np

from vcc_mj.core.spatial.paths import joint_path_length
from vcc_mj.core.spatial.planner import SpatialPlanner, Status
from vcc_mj.core.spatial.rotations import geodesic, haar_quaternions
from vcc_mj.io import write_section
from vcc_mj.multibody.mjcf import resolve_path
from vcc_mj.multibody.spatial import inspect_spatial, spatial_map

SCENE = "assets/robots/two_arm_satellite/scene.xml"
JOINTS = ("yaw1", "pitch1", "yaw2", "pitch2")
#: the shipped link: a capsule from 0.04 m to 0.7 m past the pitch hinge, the tip at 0.7 m
LINK_START, LINK_END = 0.04, 0.7
LENGTHS = (0.5, 1.0, 1.5)
MASSES = (0.5, 1.0, 2.0)
SECTION = "spatial-design"


def design_model(length: float, mass: float) -> mujoco.MjModel:
    """The two-arm satellite with both arms' links ``length`` x as long and their link and
    tip masses ``mass`` x the shipped ones."""
    spec = mujoco.MjSpec.from_file(str(resolve_path(SCENE)))
    end = LINK_START + (LINK_END - LINK_START) * length
    for k in (1, 2):
        link = spec.geom(f"link{k}_capsule")
        link.fromto = [LINK_START, 0, 0, end, 0, 0]
        link.mass *= mass
        tip = spec.geom(f"tip{k}_sphere")
        tip.pos = [end, 0, 0]
        tip.mass *= mass
        spec.site(f"tip{k}").pos = [end, 0, 0]
    return spec.compile()


def turning(smap, samples: int = 64, seed: int = 3) -> dict:
    """How strongly joint motion turns the body, averaged over postures uniform in the box:
    the connection's largest singular value [rad per rad] (a leg's turn per unit joint motion)
    and the curvature's largest |F_ij| [rad per rad^2] (a small loop's turn per unit area)."""
    rng = np.random.default_rng(seed)
    lo, hi = np.asarray(smap.lower), np.asarray(smap.upper)
    phi = rng.uniform(lo, hi, (samples, len(JOINTS)))
    A = smap.connection(phi)
    F = np.linalg.norm(smap.curvature(phi), axis=-1)
    return {
        "connection_rad_per_rad": float(np.mean(np.linalg.svd(A, compute_uv=False)[:, 0])),
        "curvature_rad_per_rad2": float(np.mean(F.max(axis=(-1, -2)))),
    }


def run_design(length, mass, pairs, rows_f, done, args) -> None:
    model = design_model(length, mass)
    robot = inspect_spatial(model, resolve_path(SCENE), "base", JOINTS)
    smap = spatial_map(model, robot)
    planner = SpatialPlanner(smap)
    power = turning(smap)
    for i, (q0, u0, qt, ut) in enumerate(pairs):
        if (length, mass, i) in done:
            continue
        lo, hi = planner.lo, planner.hi
        p0, pt = lo + u0 * (hi - lo), lo + ut * (hi - lo)
        t0 = time.process_time()
        out = planner.manoeuvre(q0, p0, qt, pt, u_max=args.u_max, tol=args.tol)
        row = {
            "length": length,
            "mass": mass,
            "i": i,
            "angle": float(geodesic(q0, qt)),
            "status": out.status.value,
            "reason": out.reason,
            "error": out.error,
            "time": out.time,
            "path_length": sum(joint_path_length(g) for p in out.plans for g in p.segments),
            "plans": len(out.plans),
            "cpu": time.process_time() - t0,
            "robot_mass": float(model.body_subtreemass[1]),
            **power,
        }
        rows_f.write(json.dumps(row) + "\n")
        rows_f.flush()
        print(
            f"L x{length:g} m x{mass:g} {i} {row['angle']:.3f} {row['status']} "
            f"{out.error:.1e} T={out.time:.1f}s",
            flush=True,
        )


def summarise(rows: list[dict], args) -> dict:
    out = []
    for length in LENGTHS:
        for mass in MASSES:
            sel = [r for r in rows if (r["length"], r["mass"]) == (length, mass)]
            if not sel:
                continue
            ok = [r for r in sel if r["status"] == Status.CONVERGED.value]
            out.append(
                {
                    "length": length,
                    "mass": mass,
                    "robot_mass_kg": sel[0]["robot_mass"],
                    "connection_rad_per_rad": sel[0]["connection_rad_per_rad"],
                    "curvature_rad_per_rad2": sel[0]["curvature_rad_per_rad2"],
                    "pairs": len(sel),
                    "converged": len(ok),
                    "converged_above_tol": sum(r["error"] > args.tol for r in ok),
                    "time_median_s": float(np.median([r["time"] for r in ok])) if ok else None,
                    "time_max_s": max((r["time"] for r in ok), default=None),
                    "within_60s": sum(r["time"] <= 60.0 for r in ok),
                    "path_length_median_rad": (
                        float(np.median([r["path_length"] for r in ok])) if ok else None
                    ),
                    "plans_most": max(r["plans"] for r in sel),
                    "cpu_median_s": float(np.median([r["cpu"] for r in sel])),
                }
            )
    return {
        "pairs": args.pairs,
        "seed": args.seed,
        "tol_rad": args.tol,
        "u_max_rad_s": args.u_max,
        "designs": out,
    }


def section(doc: dict) -> str:
    lines = [
        "## What the design does to the reach",
        "",
        f"`python scripts/spatial_design.py --pairs {doc['pairs']} --seed {doc['seed']} "
        "--write docs/spatial.md` ([spatial_design.json](spatial_design.json)): both arms' "
        "links scaled in length (the capsule past the pitch hinge and the tip) and in mass (link "
        "and tip), the body and hubs as shipped; the reduced model fitted from each edited MJCF; "
        f"the same {doc['pairs']} Haar-uniform pairs on each, planned at "
        f"{doc['u_max_rad_s']:g} rad/s to {doc['tol_rad']:g} rad (reduced model, fine "
        "integration of the executed path).",
        "",
        "| link length | link + tip mass | robot mass [kg] | mean largest turn rate [rad/rad] | "
        "mean largest curvature [rad/rad^2] | converged | median time [s] | max time [s] | "
        "within 60 s | median joint path [rad] | most plans |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for d in doc["designs"]:

        def fmt(v, f=".1f"):
            return "-" if v is None else format(v, f)

        lines.append(
            f"| x{d['length']:g} | x{d['mass']:g} | {d['robot_mass_kg']:.1f} | "
            f"{d['connection_rad_per_rad']:.3f} | {d['curvature_rad_per_rad2']:.3f} | "
            f"{d['converged']} of {d['pairs']} | {fmt(d['time_median_s'])} | "
            f"{fmt(d['time_max_s'])} | {d['within_60s']} | "
            f"{fmt(d['path_length_median_rad'])} | {d['plans_most']} |"
        )
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pairs", type=int, default=40)
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--tol", type=float, default=1e-4, help="geodesic tolerance [rad]")
    ap.add_argument("--u-max", type=float, default=2.0, help="joint-speed bound [rad/s]")
    ap.add_argument("--rows", type=Path, default=Path("results/spatial_design.jsonl"))
    ap.add_argument("--summary", type=Path, default=Path("docs/spatial_design.json"))
    ap.add_argument("--write", type=Path, default=None, help="write the section into this page")
    ap.add_argument("--page-only", action="store_true", help="the section from --summary alone")
    args = ap.parse_args(argv)
    if args.page_only:
        doc = json.loads(args.summary.read_text())
    else:
        rng = np.random.default_rng(args.seed)
        # joints as fractions of the box: the same postures relative to every design's box
        pairs = []
        for _ in range(args.pairs):
            q0, qt = haar_quaternions(rng, 2)
            pairs.append((q0, rng.uniform(0, 1, 4), qt, rng.uniform(0, 1, 4)))
        args.rows.parent.mkdir(parents=True, exist_ok=True)
        done = set()
        if args.rows.exists():
            for line in args.rows.read_text().splitlines():
                if line.strip():
                    r = json.loads(line)
                    done.add((r["length"], r["mass"], r["i"]))
        with args.rows.open("a") as f:
            for length in LENGTHS:
                for mass in MASSES:
                    run_design(length, mass, pairs, f, done, args)
        rows = [json.loads(x) for x in args.rows.read_text().splitlines() if x.strip()]
        doc = summarise([r for r in rows if r["i"] < args.pairs], args)
        args.summary.write_text(json.dumps(doc, separators=(",", ":")) + "\n")
    text = section(doc)
    print(text)
    if args.write:
        write_section(args.write, SECTION, text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
