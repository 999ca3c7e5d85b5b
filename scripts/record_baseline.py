"""Record the metrics every bundled scenario gives, reduced and MuJoCo, into
tests/data/baseline_metrics.json: the numbers tests/test_baseline.py holds later code to.

Run it only on a commit whose behaviour is the reference (it was run on b3dc78a, before the
closed-loop refactor of the architecture issue); rerunning it on later code would make the pin
test unable to fail.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np

from vcc_mj.config import bundled_config_names, load_config
from vcc_mj.runner import simulate

#: numeric metrics pinned (the rest is provenance, timing or free text)
KEYS = (
    "final_time",
    "theta_error",
    "final_F_error",
    "switch_time",
    "max_abs_angular_momentum",
    "relative_momentum_drift",
    "com_drift",
    "saturation_count",
)


def record(name: str, model: str) -> dict:
    res = simulate(load_config(name), model)
    m = res.metrics()
    out = {"status": m["status"], "reason": m["reason"]}
    out.update({k: m.get(k) for k in KEYS if m.get(k) is not None})
    out["final_state"] = m["final_state"]
    out["switch_times"] = m["switch_times"]
    out["peak_input"] = m["peak_input"]
    out["n_samples"] = len(res.t)
    return out


#: batches pinned: (name, config overrides, model, q0 offsets from the config's start)
BATCHES = (
    ("space_robot", ["simulation.T=2"], "reduced"),
    ("space_robot_converged", [], "reduced"),
    ("hopping_robot", ["simulation.T=2"], "reduced"),
    ("space_robot", ["simulation.T=0.6", "schedule.Ts=0.3"], "mujoco"),
    ("space_robot_converged", ["simulation.T=3"], "mujoco"),
)


def batch_starts(name: str) -> np.ndarray:
    cfg = load_config(name)
    q0 = np.array(cfg.q0(), float)
    offsets = np.array([[0, 0], [0.2, -0.1], [-0.15, 0.3], [1.65 * np.pi, -0.25 * np.pi]])
    if cfg.system == "hopping_robot":
        offsets = np.array([[0, 0], [0.1, 0.2], [-0.05, -0.3], [0.2, 1.0]])
    return np.column_stack([q0[:2] + offsets, np.full(len(offsets), q0[2])])


def record_batch(name: str, overrides: list[str], model: str) -> dict:
    cfg = load_config(name, overrides)
    q0 = batch_starts(name)
    if model == "reduced":
        from vcc_mj.batch_reduced import simulate_batch_reduced as sim
    else:
        from vcc_mj.batch_mujoco import simulate_batch_mujoco as sim
    res = sim(cfg, q0=q0)
    out = {
        "q0": q0.tolist(),
        "status": [str(s) for s in res.status_names()],
        "q_final": res.q_final.tolist(),
        "t_final": res.t_final.tolist(),
        "switch_time": res.switch_time.tolist(),
        "peak_u": res.peak_u.tolist(),
        "min_margin": res.min_margin.tolist(),
        "N_excursion": res.N_excursion.tolist(),
        "cycles": res.cycles.tolist(),
    }
    for k in ("relative_momentum_drift", "max_abs_angular_momentum", "peak_joint_speed"):
        if k in res.extra:
            out[k] = np.asarray(res.extra[k]).tolist()
    return out


def main() -> None:
    path = Path(__file__).resolve().parents[1] / "tests" / "data" / "baseline_metrics.json"
    commit = subprocess.run(
        ["git", "rev-parse", "HEAD"], capture_output=True, text=True, check=False
    ).stdout.strip()
    doc: dict = {"commit": commit, "runs": {}}
    for name in bundled_config_names():
        for model in ("reduced", "mujoco"):
            if model == "mujoco" and load_config(name).system == "chained_form":
                continue
            doc["runs"][f"{name}/{model}"] = record(name, model)
            print(name, model, doc["runs"][f"{name}/{model}"]["theta_error"], file=sys.stderr)
    doc["batches"] = {}
    for name, overrides, model in BATCHES:
        key = f"{name}/{model}/{' '.join(overrides)}"
        doc["batches"][key] = record_batch(name, overrides, model)
        print(key, doc["batches"][key]["status"], file=sys.stderr)
    path.write_text(json.dumps(doc, indent=1) + "\n")


if __name__ == "__main__":
    main()
