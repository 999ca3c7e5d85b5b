"""The floor of a MuJoCo sweep (vcc_mj.sweep.floor): each chunk's simulated seconds at the bare
stepping rate its worker measured after it, summed per worker in summary.json.

No test here times anything against a bound: the wall times are only checked to be positive
and to add up; what is checked exactly is the bookkeeping (simulated seconds, chunks, workers).
"""

from __future__ import annotations

import math

import numpy as np

from vcc_mj.sweep import parse_spec, run_sweep
from vcc_mj.sweep.floor import FLOOR_MAX_STEPS, FLOOR_MIN_STEPS, FLOOR_SHARE, floor_steps

SPEC = {
    "base": "space_robot",
    "model": "mujoco",
    "overrides": ["simulation.T=0.15", "schedule.Ts=0.1"],
    "grid": {"initial.psi1": {"linspace": [-0.6, 0.6, 3]}, "initial.psi2": [-2.9, 0.4]},
    "chunk_size": 3,
}


def test_the_floor_measurement_steps_a_share_of_the_chunk_within_bounds():
    assert floor_steps(1e3) == FLOOR_MIN_STEPS
    assert floor_steps(1e12) == FLOOR_MAX_STEPS
    mid = 0.5 * (FLOOR_MIN_STEPS + FLOOR_MAX_STEPS) / FLOOR_SHARE
    assert floor_steps(mid) == int(FLOOR_SHARE * mid)
    assert floor_steps(math.nan) == FLOOR_MIN_STEPS


def test_a_mujoco_sweep_has_its_floor_and_split_by_worker(tmp_path):
    res = run_sweep(parse_spec(SPEC), tmp_path / "o", scheduler="inprocess", progress=False)
    cols, fl = res.columns, res.summary["floor"]
    assert len(set(cols["chunk"])) == 2
    # each chunk's simulated seconds are its rows' (to the rest time where a run left at
    # rest, else t_final): the same sum, to rounding
    t_final, rest = np.array(cols["t_final"]), np.array(cols["rest_time"], float)
    per_run = np.where(np.isfinite(rest), rest, t_final)
    for c in set(cols["chunk"]):
        rows = np.array(cols["chunk"]) == c
        chunk_sim = np.array(cols["chunk_simulated_s"])[rows]
        assert np.all(chunk_sim == chunk_sim[0])
        assert abs(chunk_sim[0] - per_run[rows].sum()) <= 1e-9
    # one process ran both chunks: one worker, whose sums are the chunks'
    assert fl["workers"] == 1 and len(fl["per_worker"]) == 1
    (w,) = fl["per_worker"].values()
    assert w["chunks"] == 2
    assert abs(w["simulated_s"] - per_run.sum()) <= 1e-9
    floors = {c: f for c, f in zip(cols["chunk"], cols["chunk_floor_s"], strict=True)}
    assert all(f > 0 for f in floors.values())
    assert abs(w["floor_s"] - sum(floors.values())) <= 1e-12
    assert fl["floor_wall_s"] == w["floor_s"]  # one worker
    # its ratio to the sweep's wall time (not bounded here: a timing on a shared machine)
    assert fl["floor_to_wall"] == fl["floor_wall_s"] / res.summary["wall_time_s"] > 0
    tm = res.summary["timing"]
    assert tm["chunks_floor_s"] == w["floor_s"] and tm["chunks_cpu_s"] > 0


def test_a_reduced_sweep_has_no_floor(tmp_path):
    spec = parse_spec({**SPEC, "model": "reduced"})
    res = run_sweep(spec, tmp_path / "o", scheduler="inprocess", progress=False)
    assert res.summary["floor"] is None
    assert all(math.isnan(f) for f in res.columns["chunk_floor_s"])
