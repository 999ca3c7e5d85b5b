"""The command line: one paragraph and exit code 2 for user mistakes, 1 for failed runs, 0 ok."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
import yaml

from vcc_mj.cli import EXIT_FAILED, EXIT_NOT_CONVERGED, EXIT_OK, EXIT_USAGE, main
from vcc_mj.config import read_raw_config

# (scenario, overrides, fragments the message must contain: field, value, allowed range)
BAD_OVERRIDES = {
    "unknown key": ("space_robot", ["gains.lamda2=6"], ["gains.lamda2", "did you mean 'lambda2'"]),
    "wrong type": (
        "space_robot",
        ["gains.lambda1=fast"],
        ["gains.lambda1", "'fast'", "allowed: > 0 and <= 10000 [1/s]"],
    ),
    "mass": ("space_robot", ["params.m1=0"], ["params.m1 = 0", "allowed > 0 and <= 1e+09 [kg]"]),
    "inertia": (
        "space_robot",
        ["params.J=-1"],
        ["params.J = -1", "allowed > 0 and <= 1e+12 [kg m^2]"],
    ),
    "length": ("hopping_robot", ["params.d=0"], ["params.d = 0", "allowed > 0 and <= 10000 [m]"]),
    "gain": ("chained_form", ["gains.lambda3=0"], ["gains.lambda3 = 0", "allowed > 0"]),
    "Ts": ("chained_form", ["schedule.Ts=-2"], ["schedule.Ts = -2", "allowed > 0 [s]"]),
    "T": ("chained_form", ["simulation.T=0"], ["simulation.T = 0", "allowed > 0 and <= 10000"]),
    "timestep": (
        "space_robot",
        ["mujoco.timestep=0"],
        ["mujoco.timestep = 0", "allowed > 0 and <= 0.01 [s]"],
    ),
    "lambda2 <= lambda1 (P1)": (
        "space_robot",
        ["gains.lambda2=3"],
        ["gains.lambda2 = 3 must be greater than gains.lambda1 = 3", "P1"],
    ),
    "closed form of g (alpha <= |beta|)": (
        "hopping_robot",
        ["params.J=0"],
        ["params.J = 0", "allowed > 0", "alpha > |beta|"],
    ),
    "H(q0) = 0": (
        "space_robot",
        ["initial.psi1=-0.45*pi"],
        ["initial.psi1", "H(q0) = 0", "singular", "schedule.depart: true"],
    ),
    "override syntax": ("space_robot", ["gains.lambda2"], ["--set 'gains.lambda2'", "KEY.PATH"]),
}


def check_user_error(capsys, argv, fragments, out=None) -> str:
    code = main(argv)
    err = capsys.readouterr().err
    assert code == EXIT_USAGE, err
    assert err.startswith("vcc-mj: error: ")
    assert err.count("\n") == 1, err  # one paragraph
    assert "Traceback" not in err
    for frag in fragments:
        assert frag in err, f"{frag!r} not in {err!r}"
    if out is not None:
        assert not out.exists()  # refused before anything ran
    return err


@pytest.mark.parametrize("what", list(BAD_OVERRIDES))
def test_bad_override_is_a_one_paragraph_error_with_exit_2(what, capsys, tmp_path):
    scenario, overrides, fragments = BAD_OVERRIDES[what]
    out = tmp_path / "out"
    argv = ["run", scenario, "--out", str(out)]
    for o in overrides:
        argv += ["--set", o]
    err = check_user_error(capsys, argv, fragments, out)
    assert f"--set {overrides[0]}" in err or f"--set '{overrides[0]}'" in err


@pytest.mark.parametrize(
    "section, key, fragments",
    [
        ("params", "M", ["params.M: required field is missing", "allowed > 0 and <= 1e+09 [kg]"]),
        ("schedule", "Ts", ["schedule.Ts: required field is missing", "allowed > 0 [s]"]),
    ],
)
def test_missing_field_in_a_file(section, key, fragments, capsys, tmp_path):
    raw = read_raw_config("space_robot")[0]
    del raw[section][key]
    path = tmp_path / "c.yaml"
    path.write_text(yaml.safe_dump(raw))
    err = check_user_error(capsys, ["run", str(path), "--out", str(tmp_path / "o")], fragments)
    assert str(path) in err


@pytest.mark.parametrize(
    "argv, fragments",
    [
        (["run", "space_robt"], ["no such file", "did you mean 'space_robot'"]),
        (["run", "chained_form", "--model", "mujoco"], ["no multibody model"]),
        (["run", "space_robot", "--video"], ["--video renders the MuJoCo model"]),
        (["run", "space_robot", "--model", "mujoco", "--speed", "0"], ["--speed 0: allowed > 0"]),
        (["run"], ["give a CONFIG"]),
        (["run", "space_robot", "--from", "x.json"], ["either CONFIG or --from"]),
        (["check", "space_robot", "--set", "video.fps=1000"], ["video.fps = 1000", "<= 240"]),
    ],
)
def test_other_user_mistakes(argv, fragments, capsys):
    check_user_error(capsys, argv, fragments)


def test_unknown_option_is_exit_2_without_traceback(capsys):
    with pytest.raises(SystemExit) as info:
        main(["run", "space_robot", "--frobnicate"])
    assert info.value.code == EXIT_USAGE
    err = capsys.readouterr().err
    assert "unrecognized arguments: --frobnicate" in err and "Traceback" not in err


def test_a_converged_run_exits_0_and_reports(tmp_path, capsys):
    out = tmp_path / "ok"
    assert main(["run", "space_robot_converged", "--out", str(out), "--no-figures"]) == EXIT_OK
    text = capsys.readouterr().out
    assert "converged, |theta - theta_r| = " in text and "not_converged" not in text
    m = json.loads((out / "metrics.json").read_text())
    assert m["status"] == "converged" and m["reason"] is None
    assert m["theta_error"] <= m["tolerance"]["theta"] == 1e-3


def test_a_run_that_misses_its_target_exits_3_and_says_why(tmp_path, capsys):
    """The chained form of Fig. 1 ends 1.5e-3 from q3_r: beyond tolerance.theta = 1e-3."""
    out = tmp_path / "nc"
    argv = ["run", "chained_form", "--out", str(out), "--no-figures"]
    assert main(argv) == EXIT_NOT_CONVERGED
    io = capsys.readouterr()
    assert "not_converged, |q3 - q3_r| = 1.498e-03 at" in io.out  # no "rad": q3 is no angle
    assert "reason: run_ended" in io.err and "schedule.Ts" in io.err
    m = json.loads((out / "metrics.json").read_text())
    assert m["status"] == "not_converged" and m["reason"] == "run_ended"
    # the same run with a looser tolerance converges, and exits 0
    capsys.readouterr()
    argv = ["run", "chained_form", "--out", str(tmp_path / "c"), "--no-figures"]
    assert main([*argv, "--set", "tolerance.theta=2e-3"]) == EXIT_OK


def test_a_failed_run_exits_1(tmp_path, capsys):
    argv = ["run", "space_robot", "--out", str(tmp_path / "f"), "--no-figures"]
    argv += ["--set", "initial.psi1=0.3*pi", "--set", "initial.psi2=0.5*pi"]
    assert main(argv) == EXIT_FAILED
    err = capsys.readouterr().err
    assert "singular_P2" in err and "t = " in err and "Traceback" not in err


def test_check_accepts_a_metrics_json(tmp_path, capsys):
    out = tmp_path / "a"
    main(["run", "chained_form", "--out", str(out), "--no-figures"])
    capsys.readouterr()
    assert main(["check", str(out / "metrics.json"), "--no-predict"]) == EXIT_OK
    assert "# valid; config hash" in capsys.readouterr().out


def test_saturation_note_on_stderr(tmp_path, capsys):
    argv = ["run", "space_robot", "--out", str(tmp_path / "s"), "--no-figures"]
    assert main([*argv, "--set", "mujoco.u_max=20"]) == EXIT_NOT_CONVERGED
    err = capsys.readouterr().err
    assert "exceeds mujoco.u_max = 20" in err and "would saturate" in err


# ---- the real executable: no traceback unless --debug --------------------------------------
def cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "vcc_mj", *args], capture_output=True, text=True, timeout=120
    )


def test_the_executable_exits_2_without_traceback_and_debug_shows_it():
    plain = cli("check", "space_robot", "--set", "gains.lambda2=1")
    assert plain.returncode == 2
    assert "Traceback" not in plain.stderr and "gains.lambda2 = 1" in plain.stderr
    debug = cli("--debug", "check", "space_robot", "--set", "gains.lambda2=1")
    assert debug.returncode == 2
    assert "Traceback" in debug.stderr and "ConfigError" in debug.stderr
    sub = cli("check", "space_robot", "--debug", "--set", "gains.lambda2=1")
    assert "Traceback" in sub.stderr
