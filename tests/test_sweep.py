"""`vcc-mj sweep` without Dask (scheduler inprocess): rows = single runs, spec errors, resume.

The Dask paths (LocalCluster, a killed worker) are in tests/test_sweep_dask.py.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from vcc_mj.cli import EXIT_OK, EXIT_USAGE, main
from vcc_mj.errors import Terminated
from vcc_mj.simulation import simulate_batch_reduced, simulate_mujoco, simulate_reduced
from vcc_mj.sweep import parse_spec, plan_chunks, read_results, run_sweep
from vcc_mj.sweep import runner as sweep_runner

#: short runs; output_dt = one control period, so that a single run's peak input (over its
#: samples) is over every control instant, as a batch's is
SHORT = ["simulation.T=0.3", "schedule.Ts=0.2", "simulation.output_dt=0.001"]


def _single_metrics(cfg) -> dict:
    m = simulate_mujoco(cfg).metrics()
    return {
        "status": m["status"],
        "reason": m["reason"] or "",
        "theta_error": m["theta_error"],
        **{f"error_{k}": v for k, v in m["final_error"].items()},
        **{f"final_{k}": v for k, v in m["final_state"].items()},
        **{f"peak_{k}": v for k, v in m["peak_input"].items()},
        "switch_time": m["switch_time"],
        "relative_momentum_drift": m["relative_momentum_drift"],
        "com_drift": m["com_drift"],
    }


def _assert_row_equals(cols: dict, i: int, ref: dict, tol: float = 1e-12) -> None:
    for key, v in ref.items():
        got = cols[key][i]
        if isinstance(v, str):
            assert got == v, (key, got, v)
        else:
            assert abs(got - v) <= tol * max(1.0, abs(v)), (key, got, v)


def test_every_mujoco_row_equals_the_single_run_of_its_point(tmp_path, capsys):
    """Initial states, gains and switch times vary inside one batch, masses make chunks of
    their own: each row equals `vcc-mj run --set ...` of its point to 1e-12 (measured: 0)."""
    spec_path = tmp_path / "s.yaml"
    spec_path.write_text(
        json.dumps(
            {
                "base": "space_robot",
                "model": "mujoco",
                "overrides": SHORT,
                "grid": {
                    "initial.psi2": [-0.2, 0.3],
                    "gains.lambda2": [4.0, 7.5],
                    "params.m2": [2.0, 2.5],
                },
                "random": {"n": 1, "seed": 3, "schedule.Ts": {"uniform": [0.1, 0.25]}},
            }
        )
    )
    out = tmp_path / "out"
    argv = ["sweep", str(spec_path), "--out", str(out), "--scheduler", "inprocess"]
    assert main([*argv, "--no-progress"]) == EXIT_OK
    assert "8 not_converged" in capsys.readouterr().out
    cols = read_results(out / "results.csv")
    spec = parse_spec(json.loads(spec_path.read_text()), str(spec_path))
    cfgs = spec.configs()
    assert len(plan_chunks(cfgs, "mujoco", 100)) == 2  # one per mass
    assert cols["run"] == list(range(8))
    for i in (0, 3, 6):
        _assert_row_equals(cols, i, _single_metrics(cfgs[i]))
    # and one of them through the command line itself
    sets = [f"--set={k}={spec.points[5][k]!r}" for k in spec.keys]
    run_dir = tmp_path / "single"
    main(["run", "space_robot", "--model", "mujoco", *[f"--set={s}" for s in SHORT], *sets,
          "--out", str(run_dir), "--no-figures"])  # fmt: skip
    m = json.loads((run_dir / "metrics.json").read_text())
    assert cols["status"][5] == m["status"]
    for c, v in m["final_error"].items():
        assert abs(cols[f"error_{c}"][5] - v) <= 1e-12
    assert abs(cols["relative_momentum_drift"][5] - m["relative_momentum_drift"]) <= 1e-12 * abs(
        m["relative_momentum_drift"]
    )
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "complete" and summary["counts"]["not_converged"] == 8
    assert (out / "sweep.json").exists() and not (out / "map.png").exists()  # 4 swept keys
    # where the time went: the chunks' MuJoCo stepping is part of their wall time, which is
    # part of the sweep's
    tm = summary["timing"]
    assert 0 < tm["chunks_physics_s"] < tm["chunks_wall_s"] < summary["wall_time_s"]
    assert tm["validate_s"] > 0 and tm["plan_s"] > 0 and tm["cluster_start_s"] >= 0
    walls = {(c, w) for c, w in zip(cols["chunk"], cols["chunk_wall_time_s"], strict=True)}
    assert len(walls) == 2 and abs(sum(w for _, w in walls) - tm["chunks_wall_s"]) < 1e-9


def test_reduced_rows_equal_a_batch_of_one_and_the_reference_run(tmp_path):
    """On the reduced model a chunk is a vectorised RK4 batch: each row equals the batch of
    that point alone to 1e-12; `vcc-mj run --model reduced` integrates with DOP853 instead,
    whose final state agrees to 1e-8 (tests/test_batch.py)."""
    spec = parse_spec(
        {
            "base": "hopping_robot",
            "model": "reduced",
            "overrides": ["simulation.T=0.5"],
            "grid": {"params.r": [0.5, 1.0], "initial.psi": {"linspace": [-0.5, 0.5, 2]}},
        }
    )
    res = run_sweep(spec, tmp_path / "o", scheduler="inprocess", progress=False)
    assert (tmp_path / "o" / "map.png").stat().st_size > 1000
    assert math.isnan(res.columns["relative_momentum_drift"][0])  # no momentum to measure
    for i, cfg in enumerate(spec.configs()):
        one = simulate_batch_reduced(cfg)
        for j, c in enumerate(cfg.coordinates):
            assert abs(res.columns[f"error_{c}"][i] - one.error[0, j]) <= 1e-12
        assert res.columns["status"][i] == one.status_names()[0]
        if i == 0:
            ref = simulate_reduced(cfg)
            assert abs(res.columns["final_theta"][i] - ref.q[-1, 2]) <= 1e-8


def test_interrupted_sweep_keeps_finished_chunks_and_resume_does_not_recompute(
    tmp_path, monkeypatch
):
    """An interruption after the second chunk (deterministic: raised when it is on disk)
    leaves two chunk files, a partial results.csv and summary 'interrupted'; --resume computes
    only the other chunks and gives the rows of an uninterrupted sweep."""
    spec = parse_spec(
        {
            "base": "space_robot",
            "model": "reduced",
            "overrides": ["simulation.T=0.2", "schedule.Ts=0.1"],
            "grid": {"initial.psi1": {"linspace": [-0.6, 0.6, 8]}},  # one key: no map to draw
            "chunk_size": 2,
        }
    )
    computed: list[int] = []
    real = sweep_runner.run_chunk

    def counting(chunk, model, nthread=1):
        computed.append(chunk.index)
        return real(chunk, model, nthread)

    monkeypatch.setattr(sweep_runner, "run_chunk", counting)

    def stop_after_two(index: int, done: int) -> None:
        if done == 2:
            raise Terminated()  # what SIGTERM raises in `vcc-mj sweep`

    out = tmp_path / "o"
    with pytest.raises(KeyboardInterrupt):
        run_sweep(spec, out, scheduler="inprocess", progress=False, on_chunk=stop_after_two)
    assert computed == [0, 1]
    assert sorted(p.name for p in (out / "chunks").iterdir()) == [
        "chunk-000000.json",
        "chunk-000001.json",
    ]
    assert json.loads((out / "summary.json").read_text())["status"] == "interrupted"
    # chunks deal the runs round robin: chunk 0 holds runs 0 and 4, chunk 1 runs 1 and 5
    assert read_results(out / "results.csv")["run"] == [0.0, 1.0, 4.0, 5.0]
    with pytest.raises(Exception, match="--resume"):
        run_sweep(spec, out, scheduler="inprocess", progress=False)  # not without --resume
    computed.clear()
    res = run_sweep(spec, out, scheduler="inprocess", progress=False, resume=True)
    assert computed == [2, 3] and res.resumed == [0, 1] and res.computed == [2, 3]
    assert res.summary["status"] == "complete" and res.summary["runs_done"] == 8
    fresh = run_sweep(spec, tmp_path / "fresh", scheduler="inprocess", progress=False)
    for key in ("status", "theta_error", "final_psi2", "switch_time"):
        np.testing.assert_array_equal(res.columns[key], fresh.columns[key])
    # a changed spec does not resume another's chunks
    other = parse_spec({**spec.raw, "overrides": ["simulation.T=0.3", "schedule.Ts=0.1"]})
    with pytest.raises(Exception, match="another spec"):
        run_sweep(other, out, scheduler="inprocess", progress=False, resume=True)


@pytest.mark.parametrize(
    ("spec", "fragments"),
    [
        ({"base": "space_robot", "grid": {"initial.psi1": [0.1]}, "modle": "x"}, ["'modle'"]),
        ({"base": "space_robot", "model": "bullet", "grid": {"a.b": [1]}}, ["model", "bullet"]),
        ({"base": "nope", "grid": {"initial.psi1": [0.1]}}, ["'nope'", "bundled"]),
        ({"base": "space_robot", "grid": {"initial.psi1": {"linspace": [0, 1]}}}, ["linspace"]),
        ({"base": "space_robot", "grid": {"initial.psi1": {"linspace": [0, 1, 2.5]}}}, ["[2]"]),
        ({"base": "space_robot", "grid": {"gains.lambda2": [6, 0.5]}}, ["gains.lambda2", "P1"]),
        ({"base": "space_robot", "grid": {"gains.lambdaX": [6]}}, ["gains.lambdaX", "unknown"]),
        ({"base": "space_robot", "grid": {"initial.psi1": []}}, ["grid.initial.psi1", "empty"]),
        ({"base": "space_robot", "random": {"n": 2, "x.y": {"normal": [0, 1]}}}, ["random.x.y"]),
        (
            {"base": "space_robot", "random": {"seed": 1, "gains.lambda1": {"uniform": [1, 2]}}},
            ["random.n"],
        ),
        ({"base": "space_robot"}, ["grid", "nothing is swept"]),
        ({"base": "space_robot", "grid": {"initial.psi1": [0.1]}, "chunk_size": 0}, ["chunk_size"]),
    ],
)
def test_a_bad_spec_is_exit_2_naming_the_field(spec, fragments, tmp_path, capsys):
    path = tmp_path / "bad.yaml"
    path.write_text(json.dumps(spec))
    code = main(["sweep", str(path), "--out", str(tmp_path / "o"), "--scheduler", "inprocess"])
    err = capsys.readouterr().err
    assert code == EXIT_USAGE
    assert "Traceback" not in err and err.startswith("vcc-mj: error:")
    for f in fragments:
        assert f in err, (f, err)
    assert not (tmp_path / "o").exists()  # nothing ran, nothing written


def test_a_nonempty_out_without_resume_is_refused(tmp_path, capsys):
    path = tmp_path / "s.yaml"
    path.write_text("base: chained_form\ngrid:\n  gains.lambda2: [5, 6]\n")
    (tmp_path / "o").mkdir()
    (tmp_path / "o" / "x").write_text("")
    assert main(["sweep", str(path), "--out", str(tmp_path / "o")]) == EXIT_USAGE
    assert "--resume" in capsys.readouterr().err


def test_chunks_deal_a_group_round_robin():
    """Every chunk samples the whole group (similar cost per chunk): run j of a group of n goes
    to chunk j mod ceil(n / chunk_size); sizes differ by at most one."""
    spec = parse_spec(
        {"base": "chained_form", "grid": {"gains.lambda2": list(range(6, 16))}, "chunk_size": 4}
    )
    chunks = plan_chunks(spec.configs(), spec.model, spec.chunk_size)
    assert [c.runs for c in chunks] == [(0, 3, 6, 9), (1, 4, 7), (2, 5, 8)]
    np.testing.assert_array_equal(chunks[1].gains["lambda2"], [7, 10, 13])


def test_plan_groups_what_a_batch_cannot_vary():
    """Schedule kinds and timesteps make their own chunks; initial states share one batch."""
    spec = parse_spec(
        {
            "base": "space_robot",
            "model": "mujoco",
            "grid": {
                "schedule.kind": ["fixed", "event"],
                "mujoco.timestep": [5e-5, 1e-4],
                "initial.psi1": [0.1, 0.2, 0.3],
            },
            "chunk_size": 2,
        }
    )
    chunks = plan_chunks(spec.configs(), spec.model, spec.chunk_size)
    assert [len(c.runs) for c in chunks] == [2, 1] * 4
    for c in chunks:
        pts = [spec.points[r] for r in c.runs]
        assert len({(p["schedule.kind"], p["mujoco.timestep"]) for p in pts}) == 1
        np.testing.assert_array_equal(c.q0[:, 0], [p["initial.psi1"] for p in pts])


def test_a_bad_scheduler_is_refused_before_anything_is_written(tmp_path, capsys):
    path = tmp_path / "s.yaml"
    path.write_text("base: chained_form\ngrid:\n  gains.lambda2: [5, 6]\n")
    argv = ["sweep", str(path), "--out", str(tmp_path / "o"), "--scheduler", "lcoal"]
    assert main(argv) == EXIT_USAGE
    assert "inprocess" in capsys.readouterr().err and not (tmp_path / "o").exists()


def test_the_bundled_specs_read():
    from pathlib import Path

    from vcc_mj.sweep import load_spec

    for path in sorted((Path(__file__).parents[1] / "specs").glob("*.yaml")):
        spec = load_spec(path)
        assert len(spec) == 3600 and spec.keys == ("initial.psi1", "initial.psi2")
        assert abs(spec.points[0]["initial.psi1"] + np.pi * 59 / 60) < 1e-12  # a cell centre
