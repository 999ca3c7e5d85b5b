"""A researcher's second hour: the start a schedule cannot handle, a run that gives up, the
figures, the files and the errors they meet after the first runs."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np
import pytest
import yaml
from scipy.ndimage import binary_dilation, binary_erosion

from vcc_mj.cli import EXIT_FAILED, EXIT_INTERRUPTED, EXIT_OK, EXIT_USAGE, main
from vcc_mj.config import load_config
from vcc_mj.errors import ConfigError, Terminated

#: a start the cycles schedule's stage 1 carries onto a D = 0 curve (singular_P2 at t = 0.21 s)
#: and the global schedule turns to its target (|theta error| ~1e-7 on the reduced model)
FAR = ["initial.psi1=1.1", "initial.psi2=-2.3", "initial.theta=0", "target.theta=2.5"]
#: a start across a singular curve from the paper's target
ACROSS = ["initial.psi1=0.3*pi", "initial.psi2=0.5*pi"]


def _sets(items: list[str]) -> list[str]:
    return [a for item in items for a in ("--set", item)]


def _figure_of(monkeypatch, draw):
    """The matplotlib figure ``draw()`` saves."""
    from matplotlib.figure import Figure

    saved: list[Figure] = []
    real = Figure.savefig

    def keep(fig, *args, **kwargs):
        saved.append(fig)
        return real(fig, *args, **kwargs)

    monkeypatch.setattr(Figure, "savefig", keep)
    draw()
    return saved[-1]


# ---- check: the prediction of the schedule the config names --------------------------------------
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


# ---- the Python API speaks Python ----------------------------------------------------------------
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


# ---- sweeps and single runs: what their messages and maps say ------------------------------------
def _two_key_spec(tmp_path, base: str) -> Path:
    spec = {
        "base": base,
        "model": "reduced",
        "overrides": ["simulation.T=0.2", "schedule.Ts=0.1"],
        "grid": {"initial.psi1": [-2.0, -1.9], "initial.psi2": [0.7, 0.8]},
        "chunk_size": 1,
    }
    path = tmp_path / "spec.yaml"
    path.write_text(yaml.safe_dump(spec))
    return path


def test_sweep_map_title_fits_and_names_grey_only_when_there_is_grey(tmp_path, monkeypatch):
    from vcc_mj.sweep import load_spec, run_sweep

    base = tmp_path / "deep" / "folder" / "my_robot.yaml"
    base.parent.mkdir(parents=True)
    base.write_text(yaml.safe_dump(load_config("space_robot").to_dict()))
    spec = load_spec(str(_two_key_spec(tmp_path, str(base))))
    out: list = []

    def sweep() -> None:
        out.append(run_sweep(spec, tmp_path / "o", scheduler="inprocess", progress=False))

    fig = _figure_of(monkeypatch, sweep)
    assert out[0].summary["counts"]["failed"] == 0  # nothing stopped early: nothing grey
    title = fig.axes[0].get_title()
    assert title.startswith("my_robot [reduced]") and "grey" not in title
    fig.canvas.draw()
    box = fig.axes[0].title.get_window_extent()
    width = fig.bbox.width
    assert box.x0 >= 0 and box.x1 <= width, (box, width)  # not clipped at either side


def test_sweep_spec_key_typo_gets_a_did_you_mean():
    from vcc_mj.sweep import parse_spec

    with pytest.raises(ConfigError, match=r"'gird': unknown key \(did you mean 'grid'\?\)"):
        parse_spec({"base": "space_robot", "model": "reduced", "gird": {}})


def test_an_interrupted_sweep_says_how_to_resume(tmp_path, monkeypatch, capsys):
    import vcc_mj.sweep as sweep

    real = sweep.run_sweep

    def stopped(*args, **kwargs):
        def stop(index: int, done: int) -> None:
            if done == 2:
                raise Terminated()

        return real(*args, on_chunk=stop, **kwargs)

    monkeypatch.setattr(sweep, "run_sweep", stopped)
    spec, out = _two_key_spec(tmp_path, "space_robot"), tmp_path / "o"
    argv = ["sweep", str(spec), "--out", str(out), "--scheduler", "inprocess", "--no-progress"]
    assert main(argv) == EXIT_INTERRUPTED
    err = capsys.readouterr().err
    assert "2 of 4 runs (2 of 4 chunks) are saved" in err
    assert f"vcc-mj sweep {spec} --out {out} --resume --scheduler inprocess" in err
    monkeypatch.setattr(sweep, "run_sweep", real)
    assert main([*argv, "--resume"]) == EXIT_OK


@pytest.mark.parametrize("model", ["reduced", "mujoco"])
def test_an_interrupted_run_ends_its_trajectory_at_the_instant_its_message_names(model):
    from vcc_mj.runner import simulate

    cfg = load_config("space_robot_robust", ["simulation.output_dt=0.05"])

    def stop(t: float) -> None:
        if t > 1.01:
            raise KeyboardInterrupt

    m = simulate(cfg, model, progress=stop).metrics()
    assert m["status"] == "interrupted"
    said = float(re.search(r"at t = ([0-9.]+) s", m["message"]).group(1))
    assert said == pytest.approx(m["final_time"], abs=1e-5)  # the message prints 6 digits
    assert m["final_time"] % 0.05 > 1e-9  # between two output samples: the interruption's own


# ---- a config to start from ----------------------------------------------------------------------
def test_every_missing_required_field_is_reported_at_once(tmp_path, capsys):
    path = tmp_path / "minimal.yaml"
    path.write_text(
        "system: mjcf\n"
        "mjcf:\n"
        "  path: assets/robots/capsule_space_robot/scene.xml\n"
        "  base: [base_x, base_y, yaw]\n"
        "  actuated: [shoulder1, shoulder2]\n"
        "initial: {shoulder1: 0.6*pi, shoulder2: 0.0, theta: -0.1*pi}\n"
        "target: {shoulder1: 0.5*pi, shoulder2: -0.5*pi, theta: 0.0}\n"
    )
    assert main(["check", str(path)]) == EXIT_USAGE
    err = capsys.readouterr().err
    assert "5 required fields are missing" in err and len(err.strip().splitlines()) == 1
    for name in ("gains.lambda1", "gains.lambda2", "gains.lambda3", "simulation.T", "schedule.Ts"):
        assert name in err, name
    assert "vcc-mj init" in err


def _init_and_edit(tmp_path, capsys) -> Path:
    """`vcc-mj init` for the capsule robot's MJCF, then the two EDIT lines: start and target."""
    out = tmp_path / "mine.yaml"
    mjcf = "assets/robots/capsule_space_robot/scene.xml"
    assert main(["init", "mine", "--robot", "mjcf", "--mjcf", mjcf, "--out", str(out)]) == 0
    assert "edit its initial: and target:" in capsys.readouterr().out
    lines = out.read_text().splitlines()
    edits = [i for i, line in enumerate(lines) if "# EDIT" in line]
    assert [lines[i].split(":")[0] for i in edits] == ["initial", "target"]
    lines[edits[0]] = "initial: {shoulder1: 0.6*pi, shoulder2: 0.0, theta: -0.1*pi}"
    lines[edits[1]] = "target: {shoulder1: 0.5*pi, shoulder2: -0.5*pi, theta: 2.0}"
    out.write_text("\n".join(lines) + "\n")
    return out


def test_init_writes_a_config_that_runs_after_editing_two_lines(tmp_path, capsys):
    path = _init_and_edit(tmp_path, capsys)
    assert main(["check", str(path)]) == EXIT_OK  # the reduced model's prediction converges
    argv = ["run", str(path), "--out", str(tmp_path / "r"), "--no-figures"]
    assert main(argv) == EXIT_OK
    assert "mine [reduced]: converged" in capsys.readouterr().out
    # an existing file is kept; the paper's robots get their bundled global config
    assert main(["init", "mine", "--robot", "mjcf", "--mjcf", "x.xml", "--out", str(path)]) == 2
    assert "the file exists" in capsys.readouterr().err
    assert main(["init", "hop", "--robot", "hopping_robot", "--out", str(tmp_path / "h.yaml")]) == 0
    assert load_config(tmp_path / "h.yaml").scenario == "hop"


@pytest.mark.slow
def test_init_edit_two_lines_run_on_mujoco(tmp_path, capsys):
    """The same on the MuJoCo plant (30 s simulated at 2e-5 s: ~20 s of wall time)."""
    path = _init_and_edit(tmp_path, capsys)
    argv = ["run", str(path), "--model", "mujoco", "--out", str(tmp_path / "m"), "--no-figures"]
    assert main(argv) == EXIT_OK  # measured: |theta error| 1.4e-5 rad (tolerance 1e-4)


def test_the_template_in_docs_is_the_one_init_writes():
    from vcc_mj.template import config_template

    doc = (Path(__file__).resolve().parents[1] / "docs" / "any_robot.md").read_text()
    text = config_template("my_robot", "mjcf", "assets/robots/capsule_space_robot/scene.xml")
    assert f"```yaml\n{text}```" in doc


# ---- plot_roa on any sweep -----------------------------------------------------------------------
def test_plot_roa_draws_a_sweep_of_a_users_own_robot(tmp_path, capsys):
    spec = {
        "base": "capsule_space_robot",
        "model": "reduced",
        "overrides": ["simulation.T=0.5", "schedule.Ts_max=0.4"],
        "grid": {"initial.shoulder1": [1.6, 1.9, 2.2], "initial.shoulder2": [-0.3, 0.3]},
    }
    path = tmp_path / "mine.yaml"
    path.write_text(yaml.safe_dump(spec))
    out = tmp_path / "sw"
    argv = ["sweep", str(path), "--out", str(out), "--scheduler", "inprocess", "--no-progress"]
    assert main(argv) == EXIT_OK
    png = tmp_path / "roa.png"
    assert main(["study", "plot_roa", str(out / "results.csv"), "--out", str(png)]) == EXIT_OK
    assert png.stat().st_size > 10_000
    # a sweep over one key: it says which keys it needs
    spec["grid"] = {"initial.shoulder1": [1.6, 1.9]}
    path.write_text(yaml.safe_dump(spec))
    one = tmp_path / "one"
    argv = ["sweep", str(path), "--out", str(one), "--scheduler", "inprocess", "--no-progress"]
    assert main(argv) == EXIT_OK
    capsys.readouterr()
    assert main(["study", "plot_roa", str(one / "results.csv")]) == EXIT_USAGE
    err = capsys.readouterr().err
    assert "two swept keys" in err and "initial.shoulder1" in err and "--keys" in err


# ---- errors that point at the cause --------------------------------------------------------------
FREE_BASE = """<mujoco>
  <option gravity="0 0 0"/>
  <worldbody>
    <body name="base">
      <freejoint/>
      <geom type="box" size="0.2 0.2 0.05" mass="5"/>
      <body name="arm1" pos="0.2 0 0">
        <joint name="j1" type="hinge" axis="0 0 1"/>
        <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.02" mass="1"/>
      </body>
      <body name="arm2" pos="-0.2 0 0">
        <joint name="j2" type="hinge" axis="0 0 1"/>
        <geom type="capsule" fromto="0 0 0 -0.3 0 0" size="0.02" mass="1"/>
      </body>
    </body>
  </worldbody>
</mujoco>
"""


def test_a_free_joint_base_is_named_as_such(tmp_path, capsys):
    (tmp_path / "free.xml").write_text(FREE_BASE)
    cfg = tmp_path / "free.yaml"
    cfg.write_text(
        f"system: mjcf\nmjcf: {{path: {tmp_path / 'free.xml'}, base: [bx, by, yaw], "
        "actuated: [j1, j2]}\ninitial: {j1: 0.5, j2: 0.0, theta: 0.0}\n"
        "target: {j1: 0.0, j2: 0.0, theta: 0.0}\ngains: {lambda1: 10, lambda2: 20, lambda3: 6}\n"
        "schedule: {kind: fixed, Ts: 1}\nsimulation: {T: 2}\n"
    )
    assert main(["check", str(cfg)]) == EXIT_USAGE
    err = capsys.readouterr().err
    assert "the file's base is a free joint (body 'base': spatial" in err
    assert 'type="slide" axis="1 0 0"' in err and "did you mean" not in err
    argv = ["init", "x", "--robot", "mjcf", "--mjcf", str(tmp_path / "free.xml")]
    assert main([*argv, "--out", str(tmp_path / "x.yaml")]) == EXIT_USAGE
    assert "the base is a free joint" in capsys.readouterr().err


def test_an_unclosed_brace_is_reported_on_its_own_line(tmp_path, capsys):
    lines = load_config("space_robot").to_dict()
    text = "\n".join(
        [
            "system: space_robot",
            f"params: {json.dumps(lines['params'])}",
            "gains: {lambda1: 10, lambda2: 20, lambda3: 6}",
            "schedule: {kind: fixed, Ts: 1}",
            "simulation: {T: 2}",
            "scenario: s",
            "initial: {psi1: 1.0, psi2: 0.3, theta: 0.0",  # line 7: the '}' is missing
            "target: {psi1: -1.4, psi2: 1.4, theta: 0.0}",
        ]
    )
    (tmp_path / "c.yaml").write_text(text + "\n")
    assert main(["check", str(tmp_path / "c.yaml")]) == EXIT_USAGE
    err = capsys.readouterr().err
    assert "not valid YAML: line 7, column 10: the '{' opened here is not closed" in err


# ---- provenance: the MJCF files and the commit ---------------------------------------------------
def _robot_copy(tmp_path) -> Path:
    """The capsule robot's files and config in tmp_path (a robot the user may edit)."""
    import shutil

    root = Path(__file__).resolve().parents[1]
    shutil.copytree(root / "assets" / "robots" / "capsule_space_robot", tmp_path / "robot")
    raw = yaml.safe_load((root / "configs" / "capsule_space_robot.yaml").read_text())
    raw["mjcf"]["path"] = str(tmp_path / "robot" / "scene.xml")
    raw["simulation"]["T"] = 0.2
    path = tmp_path / "mine.yaml"
    path.write_text(yaml.safe_dump(raw))
    return path


def test_an_edited_mjcf_changes_the_config_hash_and_the_rerun_says_so(tmp_path, capsys):
    cfg_path = _robot_copy(tmp_path)
    assert main(["run", str(cfg_path), "--out", str(tmp_path / "a"), "--no-figures"]) == 3
    first = json.loads((tmp_path / "a" / "metrics.json").read_text())
    files = first["provenance"]["mjcf_files"]
    assert sorted(files) == ["capsule_space_robot.xml", "scene.xml"]  # the include too
    assert all(len(v) == 64 for v in files.values())
    # the payload 0.5 kg heavier: same config text, another robot
    robot = tmp_path / "robot" / "capsule_space_robot.xml"
    text = robot.read_text()
    assert text.count('size="0.07 0.05 0.04" mass="2"') == 1
    robot.write_text(
        text.replace('size="0.07 0.05 0.04" mass="2"', 'size="0.07 0.05 0.04" mass="2.5"')
    )
    capsys.readouterr()
    argv = ["run", str(tmp_path / "a" / "metrics.json"), "--out", str(tmp_path / "b")]
    main([*argv, "--no-figures"])
    err = capsys.readouterr().err
    assert "MJCF files changed since that run: capsule_space_robot.xml (content differs)" in err
    second = json.loads((tmp_path / "b" / "metrics.json").read_text())
    assert second["config"] == first["config"]
    assert second["config_hash"] != first["config_hash"]
    assert second["provenance"]["mjcf_files"]["scene.xml"] == files["scene.xml"]


def test_the_commit_a_package_was_built_from_is_recorded(tmp_path):
    import subprocess

    from vcc_mj.provenance import build_commit, provenance, write_build_info

    root = Path(__file__).resolve().parents[1]
    head = subprocess.run(
        ["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True
    ).stdout.strip()
    if not head:
        pytest.skip("not a git checkout")
    pkg = tmp_path / "site" / "vcc_mj"
    info = write_build_info(root, pkg)
    assert info["git_commit"].startswith(head)
    assert build_commit(pkg) == (info["git_commit"], "build")
    # built where there is no git checkout: null, and why
    outside = tmp_path / "sdist"
    outside.mkdir()
    write_build_info(outside, pkg)
    commit, why = build_commit(pkg)
    assert commit is None and "outside a git checkout" in why
    assert build_commit(tmp_path / "nothing")[0] is None
    prov = provenance([])
    assert prov["git_commit_source"] in ("checkout", "build") or prov["git_commit"] is None


@pytest.mark.slow
def test_a_built_wheel_carries_its_commit(tmp_path):
    """`pip wheel .` (setup.py's build_py) writes vcc_mj/build_info.json into the wheel."""
    import subprocess
    import sys
    import zipfile

    root = Path(__file__).resolve().parents[1]
    cmd = [sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "-w", str(tmp_path), str(root)]
    subprocess.run(cmd, check=True, capture_output=True)
    (wheel,) = tmp_path.glob("*.whl")
    info = json.loads(zipfile.ZipFile(wheel).read("vcc_mj/build_info.json"))
    head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True)
    assert info["git_commit"].startswith(head.stdout.strip())


# ---- a run that stops making progress ------------------------------------------------------------
#: the start of the robust config that its first VCC cycle leaves 1.88 rad off (stage 1 cut at
#: a full turn of psi2 by the anti-windup), on a plant 10 % off the model
GIVES_UP = [
    "initial.psi1=-2.5",
    "initial.psi2=0.3",
    "initial.theta=0",
    "target.theta=2.5",
    "plant.params.m1=3.3",
    "plant.params.J=0.9",
]


def test_a_schedule_that_could_try_again_does_and_says_why_it_stops():
    from vcc_mj.runner import simulate

    m = simulate(load_config("space_robot_robust", GIVES_UP), "reduced").metrics()
    # the first cycle leaves 1.88 rad; no loop within loop_max_travel = 30 rad removes all of
    # it, so a loop of 30 rad removes part (0.93 rad) instead of the run holding for 20 s
    assert len(m["switch_times"]) > 1 and m["theta_error"] < 1.0
    assert m["reason"] == "no_time_left" and m["reason"] != "run_ended"
    said = re.search(
        r"at t = ([0-9.]+) s \(\|theta - theta_r\| = ([0-9.]+) rad then\)", m["message"]
    )
    assert said and 15.0 < float(said.group(1)) < 25.0 and float(said.group(2)) < 1.0


def test_a_run_that_gives_up_early_is_stalled_with_the_time_and_the_error():
    from vcc_mj.runner import simulate
    from vcc_mj.sim.status import Reason

    # loops shorter than the planner's grid step: none can reduce the error
    cfg = load_config("space_robot_robust", [*GIVES_UP, "schedule.loop_max_travel=0.001"])
    m = simulate(cfg, "reduced").metrics()
    assert m["status"] == "not_converged" and m["reason"] == Reason.STALLED == "stalled"
    t, err = re.search(
        r"stalled at t = ([0-9.]+) s with \|theta - theta_r\| = ([0-9.]+) rad", m["message"]
    ).groups()
    assert 3.0 < float(t) < 6.0 and abs(float(err) - m["theta_error"]) < 0.01  # it held that
    assert "no loop of the joints fits" in m["message"] and "schedule.kind: global" in m["message"]
    # the batch integrator's step collapse is a reason of its own
    assert Reason.STEP_COLLAPSED == "step_collapsed" and Reason.STEP_COLLAPSED != Reason.STALLED


# ---- response.png: the targets the run aims for --------------------------------------------------
def _target_line(ax) -> float:
    (line,) = [ln for ln in ax.get_lines() if str(ln.get_label()).startswith("target")]
    return float(line.get_ydata()[0])


def test_response_draws_each_target_at_the_equivalent_the_run_reaches(tmp_path, monkeypatch):
    from vcc_mj.plotting import response_figure
    from vcc_mj.runner import simulate

    cfg = load_config("space_robot_global", ["initial.psi1=1.1", "initial.psi2=-2.3"])
    res = simulate(cfg.with_overrides(["target.theta=2.5"]), "reduced")
    assert res.status == "converged"
    fig = _figure_of(monkeypatch, lambda: response_figure(res, tmp_path / "r.png"))
    top = fig.axes[:3]
    for i, ax in enumerate(top):  # every coordinate ends on its target line (within tolerance)
        assert abs(_target_line(ax) - res.q[-1, i]) <= 1e-4, (i, _target_line(ax), res.q[-1, i])
    # psi2 ends 3 turns and theta 1 turn below the targets as given, and the figure says so
    assert res.q_target[1] - _target_line(top[1]) == pytest.approx(6 * math.pi, abs=1e-9)
    assert res.q_target[2] - _target_line(top[2]) == pytest.approx(2 * math.pi, abs=1e-9)
    texts = [t.get_text() for ax in top for t in ax.texts]
    assert any("-3 × 2π" in t for t in texts) and any("-1 × 2π" in t for t in texts)
    # no stage 1: no |F - F0| panel, the errors to the target instead
    labels = [ln.get_label() for ln in fig.axes[5].get_lines()]
    assert not any("F - F0" in lb for lb in labels) and "|theta - theta_r| (reduced)" in labels


def test_an_mjcf_robot_figure_has_units_and_its_file_name(tmp_path, monkeypatch, capsys):
    path = _init_and_edit(tmp_path, capsys)  # a config without a scenario: line
    text = path.read_text().replace("scenario: mine\n", "")
    (tmp_path / "my_arm.yaml").write_text(text)
    cfg = load_config(tmp_path / "my_arm.yaml", ["simulation.T=0.5"])
    assert cfg.scenario == "my_arm"

    from vcc_mj.plotting import response_figure
    from vcc_mj.runner import simulate

    res = simulate(cfg, "reduced")
    fig = _figure_of(monkeypatch, lambda: response_figure(res, tmp_path / "r.png"))
    ylabels = [ax.get_ylabel() for ax in fig.axes]
    assert ylabels[:2] == ["shoulder1 [rad]", "shoulder2 [rad]"]
    assert ylabels[3:5] == ["shoulder1_dot [rad/s]", "shoulder2_dot [rad/s]"]
    assert fig.get_suptitle().startswith("my_arm")


# ---- the video: stage names and the ghost --------------------------------------------------------
def test_overlay_names_the_stages_the_schedule_has():
    from vcc_mj.video import stage_label

    space = ("psi1", "psi2", "theta")
    at_rest, psi1_moves = np.zeros(2), np.array([4.9, 0.0])
    # the global schedule: planned legs named by the joint that moves, rest at the target
    assert stage_label(space, "global", 0, psi1_moves, 1.0, False) == "planned leg: ψ1 moves"
    assert stage_label(space, "global", 0, at_rest, 0.0, True) == "at rest at the target"
    assert "departure" not in stage_label(space, "global", 0, np.array([0.0, -3.0]), 0.0, False)
    # the paper's stages, and a loop's H leg back to the constraint
    assert stage_label(space, "cycles", 0, psi1_moves, 0.3, False) == "departure: ψ1 leaves ψ1r"
    assert stage_label(space, "cycles", 0, psi1_moves, -0.3, False) == "loop: ψ1 → ψ1r"
    assert stage_label(space, "cycles", 2, np.array([0.0, 1.0]), 0.0, False) == "stage 2: ψ2 → ψ2r"
    # an MJCF robot's joints by their own names
    mine = ("shoulder1", "shoulder2", "theta")
    label = stage_label(mine, "cycles", 0, psi1_moves, 0.3, False)
    assert label == "departure: shoulder1 leaves shoulder1_r"


def _converged_global_run():
    from vcc_mj.runner import simulate

    cfg = load_config(
        "space_robot_global", ["initial.psi1=1.1", "initial.psi2=-2.3", "target.theta=2.5"]
    )
    res = simulate(cfg, "reduced")
    assert res.status == "converged"  # psi2 3 turns, theta 1 turn from the targets as given
    return cfg, res


def test_the_ghost_covers_the_robot_at_a_converged_final_frame():
    """Geometry: every ghost geom, projected through the camera, lands on its robot geom with the
    same apparent size (the ghost sits behind the robot, pushed back along the camera's rays)."""
    pytest.importorskip("imageio.v2")
    from vcc_mj.render import RenderUnavailable, RobotScene

    cfg, res = _converged_global_run()
    try:
        scene = RobotScene(cfg, 320, 240)
    except RenderUnavailable as exc:
        pytest.skip(str(exc))
    with scene:
        scene.fit([res.q[0], res.q[-1], res.q_target])
        scene.render(res.q[-1])
        n_robot = scene.renderer.scene.ngeom
        scene.render(res.q[-1], res.q_target)
        geoms = [scene.renderer.scene.geoms[i] for i in range(scene.renderer.scene.ngeom)]
        cam = scene.renderer.scene.camera[0]
        eye, fwd, up = (np.array(v, float) for v in (cam.pos, cam.forward, cam.up))
        right = np.cross(fwd, up)

        def screen(g) -> tuple[np.ndarray, float]:
            v = np.asarray(g.pos, float) - eye
            depth = float(v @ fwd)
            return np.array([v @ right, v @ up]) / depth, float(np.max(g.size)) / depth

        robot = {int(g.objid): g for g in geoms[:n_robot] if int(g.objid) in scene._limb_geoms
                 or int(g.objid) in set(scene._robot_geoms.tolist())}  # fmt: skip
        ghost = geoms[n_robot:]
        assert len(ghost) == len(robot) >= 5
        view = scene._view_height / float(scene.camera.distance)  # the view's size on screen
        for g in ghost:
            r = robot[int(g.objid)]
            (xy_g, s_g), (xy_r, s_r) = screen(g), screen(r)
            # the run ends 5.8e-6 rad from the target (reduced model): ~1e-6 of the view
            assert np.max(np.abs(xy_g - xy_r)) <= 1e-5 * view, (g.objid, xy_g, xy_r)
            assert abs(s_g - s_r) <= 1e-6 * s_r  # the same apparent size
            assert float((np.asarray(g.pos) - eye) @ fwd) > float((np.asarray(r.pos) - eye) @ fwd)


def test_the_ghost_is_hidden_behind_a_robot_at_its_target(tmp_path):
    """Pixels: at the converged final frame the frames with and without the ghost differ only on
    the robot's anti-aliased rims (3 px): the ghost is drawn where the robot is, behind it."""
    pytest.importorskip("imageio.v2")
    from vcc_mj.render import RenderUnavailable
    from vcc_mj.video import VideoSettings, render_frames

    cfg, res = _converged_global_run()
    settings = VideoSettings.from_config(cfg)
    t = np.array([res.t[-1]])
    try:
        with_ghost = next(render_frames(cfg, res, settings, times=t, overlay=False))
    except RenderUnavailable as exc:
        pytest.skip(str(exc))
    without = next(render_frames(cfg, res, settings, times=t, overlay=False, ghost=False))
    differs = np.abs(with_ghost.astype(int) - without.astype(int)).max(axis=2) > 20
    # the robot's pixels: coloured, where the backdrop is grey (r = g = b)
    robot = np.ptp(without.astype(int), axis=2) > 30
    rim = binary_dilation(robot, iterations=3) & ~binary_erosion(robot, iterations=3)
    # before, the ghost's arms showed beside the robot's: 2,786 pixels outside that rim
    assert differs.any() and not (differs & ~rim).any(), int((differs & ~rim).sum())
