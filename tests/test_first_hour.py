"""A new user's first hour with `vcc-mj run`: what it prints, refuses and writes."""

from __future__ import annotations

import io
import json
import math
import os
import re
import subprocess
import sys
import time
from pathlib import Path

import mujoco
import numpy as np
import pytest

import vcc_mj.plotting as plotting
from vcc_mj import robots
from vcc_mj.cli import EXIT_NOT_CONVERGED, EXIT_OK, EXIT_USAGE, main
from vcc_mj.config import bundled_config_names, load_config, read_raw_config
from vcc_mj.result import SimulationResult, read_trajectory_csv
from vcc_mj.runner import simulate

#: the space robot's target (configs/space_robot.yaml) as a start: nothing to do
AT_TARGET = ["initial.psi1=-0.45*pi", "initial.psi2=0.45*pi", "initial.theta=0"]
SHORT = ["--set", "simulation.T=0.3", "--set", "schedule.Ts=0.1", "--no-figures"]


def _sets(items: list[str]) -> list[str]:
    return [a for item in items for a in ("--set", item)]


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


# ---- progress and wall time ---------------------------------------------------------------------
def test_progress_bar_only_on_a_terminal(tmp_path, capsys, monkeypatch):
    argv = ["run", "space_robot", "--out", str(tmp_path / "a"), *SHORT]
    main(argv)
    assert "simulated" not in capsys.readouterr().err  # a pipe or a log gets no bar
    term = _Terminal()
    monkeypatch.setattr(sys, "stderr", term)
    main(["run", "space_robot", "--out", str(tmp_path / "b"), *SHORT])
    assert "s simulated" in term.getvalue() and "space_robot [reduced]" in term.getvalue()


def test_printed_wall_time_includes_the_figure(tmp_path, capsys, monkeypatch):
    real = plotting.response_figure

    def slow_figure(*args, **kwargs):
        time.sleep(0.3)
        return real(*args, **kwargs)

    monkeypatch.setattr(plotting, "response_figure", slow_figure)
    out = tmp_path / "w"
    t0 = time.perf_counter()
    main(["run", "space_robot", "--out", str(out), "--set", "simulation.T=0.6"])
    elapsed = time.perf_counter() - t0
    line = capsys.readouterr().out
    wall = float(re.search(r"\(wall ([0-9.]+) s", line).group(1))
    m = json.loads((out / "metrics.json").read_text())
    assert m["outputs_wall_time_s"] >= 0.3  # the figure's time is counted ...
    assert m["wall_time_s"] + m["outputs_wall_time_s"] <= wall + 0.01 <= elapsed + 0.02  # ... here
    assert f"outputs {m['outputs_wall_time_s']:.2f} s" in line


# ---- small CLI mistakes ------------------------------------------------------------------------
def test_list_into_a_closed_pipe_is_no_error():
    """`vcc-mj list | head -1`: the reader has gone; no "Broken pipe" error, exit 0."""
    r, w = os.pipe()
    os.close(r)  # the reader is gone before the first write: deterministic EPIPE
    try:
        proc = subprocess.run(
            [sys.executable, "-m", "vcc_mj", "list"],
            stdout=w,
            stderr=subprocess.PIPE,
            text=True,
            timeout=120,
        )
    finally:
        os.close(w)
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ""


def test_speed_without_video_is_refused(tmp_path, capsys):
    out = tmp_path / "s"
    assert main(["run", "space_robot", "--speed", "4", "--out", str(out)]) == EXIT_USAGE
    err = capsys.readouterr().err
    assert "--speed 4" in err and "--video" in err and err.count("\n") == 1
    assert not out.exists()


def test_set_a_section_merges_into_it():
    cfg = load_config("space_robot", ["initial={psi1: -0.6*pi}"])
    base = load_config("space_robot")
    assert cfg.raw["initial"]["psi1"] == pytest.approx(-0.6 * math.pi)
    assert cfg.raw["initial"]["psi2"] == base.raw["initial"]["psi2"]
    assert cfg.raw["initial"]["theta"] == base.raw["initial"]["theta"]


def test_a_json_config_that_does_not_parse_names_the_file(tmp_path, capsys):
    bad = tmp_path / "scenario.json"
    bad.write_text('{"system": "space_robot",\n "params": {"M": 5,}}')
    assert main(["check", str(bad)]) == EXIT_USAGE
    err = capsys.readouterr().err
    assert str(bad) in err and "not valid JSON" in err and "line 2" in err
    assert "YAML" not in err and "<unicode string>" not in err and err.count("\n") == 1


def test_a_yaml_config_that_does_not_parse_is_one_line_naming_the_file(tmp_path, capsys):
    bad = tmp_path / "scenario.yaml"
    bad.write_text("system: space_robot\nparams: {M: 5\n")
    assert main(["check", str(bad)]) == EXIT_USAGE
    err = capsys.readouterr().err
    assert str(bad) in err and "not valid YAML" in err and "line " in err
    assert "<unicode string>" not in err and err.count("\n") == 1


@pytest.mark.parametrize(
    "scenario, key, value, kind",
    [
        ("space_robot", "max_cycles", "3", "fixed"),
        ("space_robot", "theta_tol", "1e-4", "fixed"),
        ("space_robot_converged", "Ts", "0.5", "cycles"),
    ],
)
def test_a_key_the_schedule_ignores_is_warned_with_its_name(
    scenario, key, value, kind, tmp_path, capsys
):
    argv = ["run", scenario, "--out", str(tmp_path / "k"), "--set", f"schedule.{key}={value}"]
    main([*argv, "--set", "simulation.T=0.3", "--set", "schedule.Ts=0.1", "--no-figures"])
    err = capsys.readouterr().err
    assert f"warning: schedule.{key} = " in err and f"ignored by schedule.kind: {kind}" in err
    assert main(["check", scenario, "--set", f"schedule.{key}={value}", "--no-predict"]) == EXIT_OK
    assert f"schedule.{key}" in capsys.readouterr().err


def test_bundled_configs_and_resolved_configs_have_no_ignored_keys():
    for name in bundled_config_names():
        cfg = load_config(name)
        assert cfg.notes == (), name
        assert load_config(name).with_overrides([]).notes == ()  # a rerun's resolved config


def test_ts_is_required_by_the_fixed_schedule_only():
    from vcc_mj.config import validate
    from vcc_mj.errors import ConfigError

    raw = read_raw_config("space_robot")[0]
    del raw["schedule"]["Ts"]
    with pytest.raises(ConfigError, match=r"schedule.Ts: required field is missing"):
        validate(raw)
    raw["schedule"]["kind"] = "event"
    assert validate(raw).notes == ()


# ---- what a run reports --------------------------------------------------------------------------
@pytest.mark.parametrize("model, depart", [("reduced", False), ("reduced", True), ("mujoco", True)])
def test_a_start_at_the_target_is_a_converged_run_at_t0(model, depart, tmp_path, capsys):
    out = tmp_path / "z"
    argv = ["run", "space_robot", "--model", model, "--out", str(out), *_sets(AT_TARGET)]
    argv += ["--no-figures", "--set", f"schedule.depart={str(depart).lower()}"]
    assert main(argv) == EXIT_OK, capsys.readouterr().err
    m = json.loads((out / "metrics.json").read_text())
    assert m["status"] == "converged" and m["final_time"] == 0.0
    assert m["theta_error"] == 0.0 and m["events"][0]["kind"] == "at_target"
    traj = read_trajectory_csv(out / "trajectory.csv")
    assert len(traj["time"]) == 1 and np.all(traj["psi1_dot"] == 0)


def test_the_net_winding_of_each_joint_is_reported_beside_the_wrapped_error(capsys, tmp_path):
    n = 5
    turn = 2 * math.pi
    q = np.zeros((n, 3))
    q[:, 1] = np.linspace(0.0, 2 * turn + 1e-6, n)  # psi2 winds two turns (and 1e-6 rad)
    res = SimulationResult(
        scenario="w",
        model="reduced",
        system="space_robot",
        coordinates=("psi1", "psi2", "theta"),
        inputs=("psi1_dot", "psi2_dot"),
        angles=("psi1", "psi2", "theta"),
        q_target=np.zeros(3),
        t=np.linspace(0, 1, n),
        q=q,
        u=np.zeros((n, 2)),
        stage=np.full(n, 2),
        H=np.zeros(n),
        F=np.zeros(n),
        N=np.zeros(n),
        F0=0.0,
        p2_margin=np.ones(n),
    )
    m = res.metrics()
    assert m["final_error"]["psi2"] == pytest.approx(1e-6, abs=1e-12)  # wrapped: hides the turns
    assert m["turns_from_target"] == {"psi1": 0, "psi2": 2, "theta": 0}
    assert m["net_winding_turns"]["psi2"] == pytest.approx(2 + 1e-6 / turn)
    from vcc_mj.cli import _winding_notes

    (note,) = _winding_notes(m)
    assert "psi2 ends +2 full turn(s) from its target" in note


def test_the_p2_message_prints_the_margin_below_the_threshold(tmp_path, capsys):
    argv = ["run", "space_robot", "--out", str(tmp_path / "p"), "--no-figures"]
    main([*argv, "--set", "initial.psi1=0.3*pi", "--set", "initial.psi2=0.5*pi"])
    err = capsys.readouterr().err
    found = re.search(r"fell to ([-0-9.e]+) < simulation.singular_threshold = ([0-9.e-]+)", err)
    assert found, err
    assert float(found.group(1)) < float(found.group(2))


def test_trajectory_csv_has_units_and_short_times(tmp_path):
    out = tmp_path / "c"
    main(["run", "hopping_robot", "--out", str(out), *SHORT])
    lines = (out / "trajectory.csv").read_text().splitlines()
    header = lines[0].split(",")
    assert header[:4] == ["time [s]", "l [m]", "psi [rad]", "theta [rad]"]
    assert header[4:6] == ["l_dot [m/s]", "psi_dot [rad/s]"]
    assert "H [m]" in header and "stage" in header
    assert [row.split(",")[0] for row in lines[1:4]] == ["0.0", "0.005", "0.01"]
    cols = read_trajectory_csv(out / "trajectory.csv")  # names without units, values exact
    res = simulate(load_config("hopping_robot", ["simulation.T=0.3", "schedule.Ts=0.1"]), "reduced")
    assert np.array_equal(cols["time"], res.t) and np.array_equal(cols["theta"], res.q[:, 2])


def test_mujoco_columns_have_units(tmp_path):
    from vcc_mj.simulation import simulate_mujoco

    res = simulate_mujoco(load_config("space_robot", ["simulation.T=0.01", "schedule.Ts=0.005"]))
    units = res.units()
    assert units["L_z"] == "kg m^2/s" and units["com_x"] == "m"
    assert units["qdot_theta"] == "rad/s" and units["ctrl_psi2_dot"] == "rad/s"
    chained = simulate(
        load_config("chained_form", ["simulation.T=0.1", "schedule.Ts=0.05"]), "reduced"
    )
    assert chained.units()["q3"] == "" and chained.units()["u1"] == "1/s"


def test_the_log_axis_of_the_response_ignores_an_exact_zero(tmp_path, monkeypatch):
    n = 50
    t = np.linspace(0, 1, n)
    H = np.exp(-5 * t)
    H[-10:] = 0.0  # |H| reaches exactly 0
    res = SimulationResult(
        scenario="z",
        model="reduced",
        system="space_robot",
        coordinates=("psi1", "psi2", "theta"),
        inputs=("psi1_dot", "psi2_dot"),
        angles=("psi1", "psi2", "theta"),
        q_target=np.zeros(3),
        t=t,
        q=np.zeros((n, 3)),
        u=np.zeros((n, 2)),
        stage=np.full(n, 1),
        H=H,
        F=0.1 * np.exp(-8 * t),
        N=np.zeros(n),
        F0=0.0,
        p2_margin=np.ones(n),
    )
    captured = {}
    real_save = plotting._save

    def keep(fig, path):
        captured["ylim"] = fig.axes[5].get_ylim()
        return real_save(fig, path)

    monkeypatch.setattr(plotting, "_save", keep)
    plotting.response_figure(res, tmp_path / "r.png")
    lo, hi = captured["ylim"]
    smallest = min(H[H > 0].min(), 0.1 * np.exp(-8.0))
    assert smallest / 10 <= lo <= smallest and 0.1 <= hi <= 10  # the data's decades, no more


# ---- the MJCF files ---------------------------------------------------------------------------
@pytest.mark.parametrize("robot", ["space_robot", "hopping_robot"])
def test_robot_files_say_they_need_their_scene(robot):
    folder = Path(__file__).parents[1] / "assets" / "robots" / robot
    head = (folder / f"{robot}.xml").read_text()[:800]
    assert "Open scene.xml, not this file" in head and "Euler at 2 ms" in head
    alone = mujoco.MjModel.from_xml_path(str(folder / f"{robot}.xml"))
    scene = mujoco.MjModel.from_xml_path(str(folder / "scene.xml"))
    # what the comment says is what MuJoCo does
    assert alone.opt.timestep == 0.002 and alone.opt.integrator == mujoco.mjtIntegrator.mjINT_EULER
    assert alone.opt.gravity[2] == -9.81 and np.all(scene.opt.gravity == 0)
    d = mujoco.MjData(alone)
    d.ctrl[:] = 2.0
    for _ in range(20):
        mujoco.mj_step(alone, d)
    assert d.warning[mujoco.mjtWarning.mjWARN_BADQACC].number > 0


# ---- vcc-mj check: the diagnosis before a run -------------------------------------------------
@pytest.mark.parametrize("name", bundled_config_names())
def test_check_prints_the_diagnosis_of_every_bundled_config(name, capsys):
    assert main(["check", name, "--no-predict"]) == EXIT_OK
    out = capsys.readouterr().out
    assert "# valid" in out
    if load_config(name).gait is not None:  # a hopping gait: no VCC stages to diagnose
        assert "no VCC stages to diagnose" in out
        return
    if robots.get(load_config(name).system).base_kind is robots.BaseKind.SPATIAL:
        # a spatial robot: its first plan and the servos' stiffness over it (sim/spatial.py)
        assert "first plan: " in out and "servo stiffness kv h / I_eff: " in out
        return
    if load_config(name).schedule["kind"] == "global":  # joint legs only: no stage 1 to diagnose
        assert "no stage 1" in out and "P2 margin" not in out
        return
    assert "H(q0) = " in out and "P2 margin det(R1)/H" in out
    if name != "chained_form":
        assert "D(q0) = " in out and "mujoco.u_max" in out
    if name.startswith("hopping"):
        assert "design condition h1 > h2" in out and ": holds" in out


def test_check_predicts_the_peak_joint_speed_against_u_max(capsys):
    # the paper's fixed Ts ends 3.8e-3 rad off: the prediction does not converge (exit 3)
    assert main(["check", "space_robot", "--set", "mujoco.u_max=20"]) == EXIT_NOT_CONVERGED
    io_ = capsys.readouterr()
    line = "predicted by the reduced model (schedule.kind: fixed): peak |psi1_dot| = 1.88, "
    assert line + "|psi2_dot| = 65.7" in io_.out
    assert "warning: peak joint speed > mujoco.u_max" in io_.err
    assert "warning: first joint speed > mujoco.u_max" in io_.err


@pytest.mark.parametrize(
    "scenario, overrides, condition",
    [
        ("space_robot", ["initial.psi1=0.3*pi", "initial.psi2=0.5*pi"], "across a singular curve"),
        ("hopping_robot", ["params.r=3.5"], "design condition h1 > h2 (eq. 47) fails"),
    ],
)
def test_check_and_run_warn_before_anything_runs(scenario, overrides, condition, tmp_path, capsys):
    plot = tmp_path / "map.png"
    argv = ["check", scenario, *_sets(overrides), "--no-predict", "--plot", str(plot)]
    assert main(argv) == EXIT_OK
    err = capsys.readouterr().err
    assert f"vcc-mj: warning: {condition}" in err or f"warning: start {condition}" in err
    assert plot.stat().st_size > 10_000
    # `run` says it too, before the run's own outcome
    main(["run", scenario, *_sets(overrides), "--out", str(tmp_path / "r"), "--no-figures"])
    err = capsys.readouterr().err
    assert condition in err.splitlines()[0]


def test_studies_show_a_progress_bar_over_simulated_time(monkeypatch):
    from vcc_mj.simulation import simulate_batch_reduced
    from vcc_mj.studies.common import with_progress

    cfg = load_config("space_robot", ["simulation.T=0.5", "schedule.Ts=0.2"])
    seen: list[float] = []
    res = simulate_batch_reduced(cfg, q0=np.tile(cfg.q0(), (2, 1)), progress=seen.append)
    assert len(res.status) == 2 and len(seen) >= 3
    assert seen == sorted(seen) and seen[-1] >= 0.4
    term = _Terminal()
    monkeypatch.setattr(sys, "stderr", term)
    with_progress(simulate_batch_reduced, cfg, "roa", q0=np.tile(cfg.q0(), (2, 1)))
    assert "roa" in term.getvalue() and "s simulated" in term.getvalue()
