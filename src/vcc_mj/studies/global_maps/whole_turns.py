"""The ``target.whole_turns`` examples: a target as written, or up to whole turns."""

from __future__ import annotations

import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import numpy as np

from ...config import load_config
from ...progress import iter_bar
from ...simulation import simulate_reduced

# ---- target.whole_turns -------------------------------------------------------------------------
WHOLE_TURNS_JSON = "whole_turns.json"  # in --out
HOP_TURN = ["target.theta=pi/2+2*pi"]  # the paper's target and a whole turn more
SPACE_TURN = ["target.theta=2*pi"]
#: (config, overrides, models): without the key, theta only, everything literal
WHOLE_TURNS_CASES = [
    ("hopping_robot_global", HOP_TURN, ("reduced", "mujoco")),
    ("hopping_robot_global", [*HOP_TURN, "target.whole_turns=[theta]"], ("reduced", "mujoco")),
    ("hopping_robot_global", [*HOP_TURN, "target.whole_turns=true"], ("reduced", "mujoco")),
    ("space_robot_global", SPACE_TURN, ("reduced", "mujoco")),
    ("space_robot_global", [*SPACE_TURN, "target.whole_turns=[theta]"], ("reduced", "mujoco")),
    ("space_robot_global", [*SPACE_TURN, "target.whole_turns=true"], ("reduced",)),
    (
        "space_robot_global",
        [*SPACE_TURN, "target.whole_turns=true", "simulation.T=60"],
        ("reduced",),
    ),
    ("hopping_robot_converged", HOP_TURN, ("reduced",)),
    ("hopping_robot_converged", [*HOP_TURN, "target.whole_turns=[theta]"], ("reduced",)),
    (
        "hopping_robot_global",
        [
            *HOP_TURN,
            "target.whole_turns=[theta]",
            "controller.kind=holonomy_loops",
            "simulation.T=60",
        ],
        ("reduced",),
    ),
]


def whole_turns_study(out: Path) -> None:
    """Each case of WHOLE_TURNS_CASES on its models: status, the unwrapped final theta, the
    error as judged, the net windings and the joint travel (from the trajectory)."""
    from ..simulation import simulate_mujoco

    rows = []
    for name, sets, models in iter_bar(WHOLE_TURNS_CASES, "whole turns", unit="case"):
        cfg = load_config(name, sets)
        for model in models:
            res = simulate_reduced(cfg) if model == "reduced" else simulate_mujoco(cfg)
            m = res.metrics()
            rows.append(
                {
                    "config": name,
                    "sets": [x for x in sets if not x.startswith("target.theta=")],
                    "theta_r": sets[0].split("=", 1)[1],
                    "model": model,
                    "status": m["status"],
                    "reason": m["reason"] or "",
                    "theta_final": m["final_state"]["theta"],
                    "theta_error": m["theta_error"],
                    "whole_turns": m["whole_turns"],
                    "winding": m["net_winding_turns"],
                    "travel": float(np.sum(np.abs(np.diff(res.q[:, :2], axis=0)))),
                    "T": float(res.t[-1]),
                }
            )
            print(rows[-1])
            (out / WHOLE_TURNS_JSON).write_text(json.dumps(rows, indent=1))


def whole_turns_text(rows: list[dict] | None) -> str:
    if rows is None:
        return "(not run: `vcc-mj study global --whole-turns`)"
    lines = [
        "| config | theta_r | other keys | model | status | theta(T) [rad] | error as judged "
        "[rad] | net winding: theta, joints [turns] | joint travel [rad, m] |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        st = r["status"] + (f" ({r['reason']})" if r["reason"] else "")
        w = r["winding"]
        joints = ", ".join(f"{c} {v:+.3f}" for c, v in w.items() if c != "theta")
        lines.append(
            f"| {r['config']} | {r['theta_r']} | {' '.join(r['sets']) or '–'} | {r['model']} | "
            f"{st} | {r['theta_final']:.6f} | {r['theta_error']:.2g} | {w['theta']:+.4f}; "
            f"{joints} | {r['travel']:.3g} |"
        )
    return "\n".join(lines)
