"""A researcher's second hour: the start a schedule cannot handle, a run that gives up, the
figures, the files and the errors they meet after the first runs."""

from __future__ import annotations

import pytest

from vcc_mj.cli import EXIT_FAILED, EXIT_OK, EXIT_USAGE, main
from vcc_mj.errors import ConfigError

#: a start the cycles schedule's stage 1 carries onto a D = 0 curve (singular_P2 at t = 0.21 s)
#: and the global schedule turns to its target (|theta error| ~1e-7 on the reduced model)
FAR = ["initial.psi1=1.1", "initial.psi2=-2.3", "initial.theta=0", "target.theta=2.5"]
#: a start across a singular curve from the paper's target
ACROSS = ["initial.psi1=0.3*pi", "initial.psi2=0.5*pi"]


def _sets(items: list[str]) -> list[str]:
    return [a for item in items for a in ("--set", item)]


# ---- check: the prediction of the schedule the config names -------------------------------------
def test_check_says_when_the_prediction_fails_and_names_the_config_that_handles_it(capsys):
    code = main(["check", "space_robot_robust", *_sets(FAR)])
    out, err = capsys.readouterr()
    assert code == EXIT_FAILED, (out, err)
    assert "failed (singular_P2)" in out and "# valid" in out
    assert "warning: the reduced model predicts that this run does not reach its target" in err
    assert "vcc-mj run space_robot_global " + " ".join(_sets(FAR)) in err
    # the named command does what the warning says
    assert main(["check", "space_robot_global", *_sets(FAR)]) == EXIT_OK
    assert "converged, |theta error|" in capsys.readouterr().out


def test_global_schedule_gets_no_stage1_diagnosis(tmp_path, capsys):
    assert main(["check", "space_robot_global", *_sets(ACROSS)]) == EXIT_OK
    out, err = capsys.readouterr()
    assert "P2 margin" not in out and "stage 1 cannot" not in err and "warning" not in err
    assert "no stage 1" in out
    # the same start under the cycles schedule is still diagnosed
    main(["check", "space_robot_robust", *_sets(ACROSS), "--no-predict"])
    assert "stage 1 cannot reach the target" in capsys.readouterr().err
    argv = ["run", "space_robot_global", *_sets(ACROSS), "--out", str(tmp_path / "g")]
    assert main([*argv, "--no-figures"]) == EXIT_OK
    assert "singular" not in capsys.readouterr().err


# ---- the Python API speaks Python --------------------------------------------------------------
def test_api_errors_name_the_argument_and_the_cli_names_the_flag(capsys):
    import vcc_mj

    with pytest.raises(ConfigError) as exc:
        vcc_mj.load("space_robot", {"gains.lamda2": 8})
    assert str(exc.value).startswith("overrides['gains.lamda2']: gains.lamda2: unknown key")
    assert "--set" not in str(exc.value) and "did you mean 'lambda2'" in str(exc.value)
    with pytest.raises(ConfigError, match=r"^overrides\[0\] = 'gains.lambda2=1': "):
        vcc_mj.load("space_robot", ["gains.lambda2=1"])
    cfg = vcc_mj.load("space_robot")
    with pytest.raises(ConfigError, match=r"^overrides\['gains.lambda2'\]: gains.lambda2 = 1 "):
        vcc_mj.override(cfg, {"gains.lambda2": 1})
    with pytest.raises(ConfigError, match=r"^model='mujuco': choose one of reduced, mujoco$"):
        vcc_mj.simulate(cfg, "mujuco")
    with pytest.raises(ConfigError, match=r"^model='mujoco': .* use model='reduced'"):
        vcc_mj.run(vcc_mj.load("chained_form"), "mujoco")
    # the command line keeps its own words
    assert main(["check", "space_robot", "--set", "gains.lamda2=8"]) == EXIT_USAGE
    assert "error: --set gains.lamda2=8: gains.lamda2: unknown key" in capsys.readouterr().err
    assert main(["run", "chained_form", "--model", "mujoco"]) == EXIT_USAGE
    assert "error: --model mujoco: the chained form" in capsys.readouterr().err
