"""Record the metrics every bundled scenario gives, reduced and MuJoCo, into
tests/data/baseline_metrics.json: the numbers tests/test_baseline.py holds later code to.

Run it only on a commit whose behaviour is the reference (it was run on b3dc78a, before the
closed loop was rebuilt around one Supervisor and one set of plants); rerunning it on later code
would make the pin test unable to fail. The numbers are compared at the tolerances of
tests/pins.py (docs/testing.md); a new entry must pass the slow suite's perturbed-start check on
the machine that records it.

A deliberate change of a scenario's behaviour (a config's new default servo, say) re-records only
the entries it changes::

    python scripts/record_baseline.py --rerecord space_robot/mujoco ... --was mujoco.ki=0 ...

Each entry named is recorded anew from the current code, and its previous values move, with the
commit that recorded them, to ``superseded`` together with the overrides (``--was``) under which
the current code must still give them: tests/test_baseline.py holds the current code to both.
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
    from vcc_mj.simulation import simulate_batch_mujoco, simulate_batch_reduced

    sim = simulate_batch_reduced if model == "reduced" else simulate_batch_mujoco
    res = sim(cfg, q0=q0)
    out = {
        "q0": q0.tolist(),
        "status": [str(s) for s in res.status_names()],
        "reason": [str(r) for r in res.reason_names()],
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


PATH = Path(__file__).resolve().parents[1] / "tests" / "data" / "baseline_metrics.json"


def _commit() -> str:
    return subprocess.run(
        ["git", "rev-parse", "HEAD"], capture_output=True, text=True, check=False
    ).stdout.strip()


def rerecord(keys: list[str], was: list[str], why: str) -> None:
    """Record ``keys`` (``name/model`` runs, ``name/model/overrides`` batches) anew; their old
    values go to ``superseded`` with the overrides ``was`` that must still reproduce them."""
    doc = json.loads(PATH.read_text())
    commit = _commit()
    sup = doc.setdefault("superseded", [])
    old: dict = {"runs": {}, "batches": {}}
    for key in keys:
        parts = key.split("/")
        group = "runs" if len(parts) == 2 else "batches"
        if key not in doc[group]:
            raise SystemExit(f"{key}: not in {PATH.name} ({group})")
        entry = doc[group][key]
        old[group][key] = entry
        if group == "runs":
            new = record(parts[0], parts[1])
        else:
            new = record_batch(parts[0], parts[2].split() if parts[2] else [], parts[1])
        new["recorded"] = commit
        doc[group][key] = new
        print(key, "re-recorded", file=sys.stderr)
    recorded_by = {k: v.get("recorded", doc["commit"]) for g in old.values() for k, v in g.items()}
    sup.append({"why": why, "overrides": was, "recorded": recorded_by, **old})
    PATH.write_text(json.dumps(doc, indent=1) + "\n")


def main() -> None:
    import argparse

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rerecord", nargs="+", metavar="KEY", help="re-record only these entries")
    ap.add_argument("--was", nargs="*", default=[], metavar="KEY=VALUE")
    ap.add_argument("--why", default="", help="why their behaviour changed")
    args = ap.parse_args()
    if args.rerecord:
        rerecord(args.rerecord, args.was, args.why)
        return
    path = PATH
    doc: dict = {"commit": _commit(), "runs": {}}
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
