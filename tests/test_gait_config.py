"""The hopping gait from a config: the ``gait:`` section's validation (Python API and command
line), a short run through the one run/outputs machinery (metrics.json with the per-hop
metrics and the run's status, the trajectory), the rough ground's steps, the video."""

from __future__ import annotations

import json
import math
from dataclasses import asdict

import numpy as np
import pytest

from vcc_mj.cli import EXIT_OK, EXIT_USAGE, main
from vcc_mj.config import load_config, read_raw_config, validate
from vcc_mj.config.gait import GAIT_GAINS, hop_commands
from vcc_mj.errors import ConfigError
from vcc_mj.result import read_trajectory_csv
from vcc_mj.runner import run
from vcc_mj.sim.gait import Steps, build_hopper
from vcc_mj.sim.status import Reason, Status

NAME = "hopping_robot_gait"
#: two hops: upright, then a 90 deg turn (about 1.5 s of MuJoCo, ~2 s of wall time)
SHORT = ["gait.hops=2", "gait.forward_speed=0", "gait.body_attitude=[0, pi/2]"]


def raw(**gait) -> dict:
    cfg = read_raw_config(NAME)[0]
    cfg["gait"] = {"hops": 2, "apex_height": 4.2, **gait}
    return cfg


def refused(cfg: dict, *parts: str) -> ConfigError:
    with pytest.raises(ConfigError) as info:
        validate(cfg)
    for p in parts:
        assert p in str(info.value), str(info.value)
    return info.value


def test_the_bundled_gait_config_resolves_to_itself_with_one_command_per_hop():
    cfg = load_config(NAME)
    assert validate(cfg.to_dict()).raw == cfg.raw
    cmds = hop_commands(cfg.gait)
    assert len(cmds) == cfg.gait["hops"] == 16
    assert [c["body_attitude"] for c in cmds[:4]] == [0.0, math.pi / 2, 0.0, -math.pi / 2]
    assert cmds[-1] == {"apex_height": 4.2, "forward_speed": 0.5, "body_attitude": 0.0}


@pytest.mark.parametrize(
    ("gait", "parts"),
    [
        ({"apex_height": 3.0}, ("gait.apex_height = 3.0 is out of range", ">= 3.3", "[m]")),
        ({"forward_speed": 5}, ("gait.forward_speed = 5 is out of range", "<= 2 [m/s]")),
        ({"body_attitude": [0, 4]}, ("gait.body_attitude[1] = 4", "<= 3.14159 [rad]")),
        ({"forward_speed": [0, 0, 1]}, ("gait.forward_speed: 3 values for gait.hops = 2",)),
        ({"hops": 0}, ("gait.hops = 0 is out of range", ">= 1")),
        ({"hops": 2.5}, ("gait.hops = 2.5 must be a whole number",)),
        ({"ground": "bumpy"}, ("gait.ground = 'bumpy'", "choose one of flat, rough")),
        ({"step_height": 0.05}, ("gait.step_height: only with gait.ground: rough",)),
        ({"ground": "rough", "step_height": 0.5}, ("gait.step_height = 0.5", "<= 0.1 [m]")),
        ({"apex": 4.0}, ("gait.apex: unknown key", "did you mean 'apex_height'")),
        ({"gravity": 0}, ("gait.gravity = 0 is out of range", "> 0")),
    ],
)
def test_a_bad_gait_field_is_a_config_error_naming_it_and_its_range(gait, parts):
    refused(raw(**gait), *parts)


def test_a_gait_config_refuses_the_vcc_sections_and_other_robots():
    cfg = raw()
    cfg["gains"] = {"lambda1": 1.0}
    refused(cfg, "gains: not a key of a gait config", "allowed keys: scenario")
    cfg = raw()
    cfg["system"] = "hopping_robot"
    refused(cfg, "gait: the gait drives the hopper (system: hopping_robot_foot)")
    cfg = raw()
    del cfg["gait"]["apex_height"]
    refused(cfg, "gait.apex_height: required field is missing", ">= 3.3")


def test_the_command_line_refuses_a_bad_gait_field_with_exit_2_and_no_traceback(tmp_path, capsys):
    out = tmp_path / "run"
    code = main(["run", NAME, "--set", "gait.apex_height=2", "--out", str(out)])
    assert code == EXIT_USAGE
    err = capsys.readouterr().err
    assert "gait.apex_height = 2 is out of range: allowed >= 3.3" in err
    assert "Traceback" not in err and not out.exists()
    assert main(["run", NAME, "--model", "reduced", "--out", str(out)]) == EXIT_USAGE
    assert "a gait config runs in MuJoCo" in capsys.readouterr().err
    assert main(["check", NAME]) == EXIT_OK
    assert "is a gait of 16 hops" in capsys.readouterr().out


def test_the_gains_default_to_the_controllers_and_a_set_gain_reaches_the_run():
    """gait.gains absent: every gain is GaitGains()'s (the same run as run_gait's default);
    a gain set in the config or by --set is the one the gait's options carry."""
    from vcc_mj.core.gait import GaitGains
    from vcc_mj.gait_simulation import gains_of

    cfg = load_config(NAME)
    assert gains_of(cfg) == GaitGains()
    assert set(cfg.gait["gains"]) == set(GAIT_GAINS) == set(asdict(GaitGains())) - {"touchdown_leg"}
    tuned = load_config(NAME, ["gait.gains.k_speed=0.3", "gait.gains.stance_law=attitude"])
    assert gains_of(tuned) == GaitGains(k_speed=0.3, stance_law="attitude")
    assert validate(tuned.to_dict()).raw == tuned.raw


@pytest.mark.parametrize(
    ("gains", "parts"),
    [
        ({"k_height": 2}, ("gait.gains.k_height = 2 is out of range", "< 2 [m/m]", "diverges")),
        ({"thrust_speed": 60}, ("gait.gains.thrust_speed = 60", "<= 50 [m/s]", "ctrlrange")),
        ({"k_speed": -0.1}, ("gait.gains.k_speed = -0.1 is out of range", ">= 0", "[s]")),
        ({"edge_tilt": 0}, ("gait.gains.edge_tilt = 0 is out of range", "> 0", "[rad]")),
        ({"stance_law": "pd"}, ("gait.gains.stance_law = 'pd'", "momentum, attitude")),
        ({"k_sped": 0.2}, ("gait.gains.k_sped: unknown key", "did you mean 'k_speed'")),
        ({"touchdown_leg": 0.9}, ("gait.gains.touchdown_leg: unknown key",)),
        ({"stroke0": 0.5}, ("gait.gains.stroke0 = 0.5", "+-gait.gains.stroke_max = 0.3")),
    ],
)
def test_a_bad_gain_is_a_config_error_naming_it_and_its_range(gains, parts):
    refused(raw(gains=gains), *parts)


def test_the_command_line_refuses_a_bad_gain_with_exit_2_and_no_traceback(tmp_path, capsys):
    out = tmp_path / "run"
    code = main(["run", NAME, "--set", "gait.gains.k_thrust=0", "--out", str(out)])
    assert code == EXIT_USAGE
    err = capsys.readouterr().err
    assert "gait.gains.k_thrust = 0 is out of range: allowed > 0 and <= 1000 [1/s]" in err
    assert "Traceback" not in err and not out.exists()


@pytest.fixture(scope="module")
def short_run(tmp_path_factory):
    """Two hops of the bundled config through the runner (writes a run folder)."""
    cfg = load_config(NAME).with_overrides(SHORT)
    return cfg, run(cfg, "mujoco", tmp_path_factory.mktemp("gait") / "run")


def test_a_gait_run_writes_per_hop_metrics_and_its_status(short_run):
    """metrics.json: converged, and per hop the apex, speed, lift-off momentum, touchdown
    errors and foot slip; the turn's touchdown within 0.1 deg of its commands (measured
    1.9e-7 rad)."""
    cfg, out = short_run
    m = json.loads((out.out_dir / "metrics.json").read_text())
    assert m["status"] == "converged" and m["reason"] is None, m["message"]
    assert m["model"] == "mujoco" and m["config"] == cfg.raw
    hops = m["gait"]["hops"]
    assert [h["hop"] for h in hops] == [1, 2]
    turn = hops[1]
    assert turn["command"]["body_attitude"] == pytest.approx(math.pi / 2)
    assert abs(turn["touchdown_attitude_error_rad"]) <= 1.75e-3
    assert abs(turn["touchdown_leg_angle_error_rad"]) <= 1.75e-3
    # the first flight starts at rest at the apex: its measured apex is the command
    assert hops[0]["apex_height_m"] == pytest.approx(4.2, abs=1e-9)
    assert 0.0 <= hops[0]["foot_slip_m"] <= 0.05
    for key in ("forward_speed_m_s", "liftoff_momentum_kg_m2_s", "apex_height_m"):
        assert math.isfinite(turn[key])
    assert m["gait"]["summary"]["hops_landed"] == 2


def test_a_gait_runs_trajectory_has_the_joints_the_base_and_the_phases(short_run):
    """The trajectory: every 2 ms from 0 to the last touchdown, the robot's joints, its
    floating base and spring with their units, the phase (flight 0, compression 1, thrust
    2), and the centre of mass falling to the touchdown height 3.2 m."""
    _, out = short_run
    path = out.out_dir / "trajectory.csv"
    header = path.read_text().splitlines()[0]
    assert "base_x [m]" in header and "spring [m]" in header and "qdot_base_y [m/s]" in header
    tr = read_trajectory_csv(path)
    assert np.all(np.diff(tr["time"]) > 0)
    assert set(np.unique(tr["phase"])) == {0.0, 1.0, 2.0}
    assert tr["com_y"][0] == pytest.approx(4.2) and tr["com_y"].min() < 3.2


@pytest.mark.slow
def test_a_fall_from_a_config_is_failed_with_reason_fell_and_its_hop():
    """Landed upside down (a 180 deg turn in one flight, apex 3.6 m), the stance cannot hold
    the robot on its head: the foot slips beyond 5 cm in hop 2's stance. The run fails with
    reason fell and the hop's number, and the hop's record says so."""
    from vcc_mj.gait_simulation import simulate_gait

    overrides = ["gait.hops=3", "gait.apex_height=3.6", "gait.forward_speed=0"]
    cfg = load_config(NAME).with_overrides([*overrides, "gait.body_attitude=[0, pi]"])
    res = simulate_gait(cfg)
    assert res.status == Status.FAILED and res.reason == Reason.FELL
    assert "fell in hop 2" in res.message and "slipped" in res.message
    hops = res.info["gait"]["hops"]
    assert len(hops) == 2 and hops[-1]["reason"] == "fell" and hops[0]["reason"] is None


def test_the_generated_steps_are_the_rough_scenes():
    """Steps(0.05, 2026) is scene_rough.xml's ground: the same 180 tops and centres (the
    file's 4 decimals: 5e-5 m)."""

    def steps(m):
        ids = [g for g in range(m.ngeom) if m.geom(g).name.startswith("step")]
        return np.array([[m.geom_pos[g][0], m.geom_pos[g][1] + m.geom_size[g][1]] for g in ids])

    a, b = steps(build_hopper(rough=True)), steps(build_hopper(steps=Steps(0.05, 2026)))
    assert a.shape == b.shape == (180, 2)
    assert np.max(np.abs(a - b)) <= 5e-5
    other = steps(build_hopper(steps=Steps(0.03, 7)))
    assert np.max(np.abs(other[:, 1])) <= 0.03 and np.max(np.abs(other - b)) > 1e-3


def test_the_gait_video_renders_frames_of_the_run(short_run):
    """A few frames of the run (10 fps, 160 x 120): distinct images, the robot moving."""
    from vcc_mj.gait_video import gait_frames
    from vcc_mj.render import RenderUnavailable
    from vcc_mj.video import VideoSettings

    cfg, out = short_run
    settings = VideoSettings(fps=4, width=160, height=120)
    try:
        frames = list(gait_frames(cfg, out.result, settings))
    except RenderUnavailable as exc:
        pytest.skip(str(exc))
    assert len(frames) == len(settings.frame_times(0.0, float(out.result.t[-1])))
    assert frames[0].shape == (120, 160, 3)
    assert np.any(frames[0] != frames[len(frames) // 2])


def test_the_python_api_runs_a_gait_config_in_mujoco_only():
    """vcc_mj.api: the default model (reduced) is refused naming the argument; a diagnosis
    (VCC's) says a gait config has none."""
    from vcc_mj import api

    cfg = api.load(NAME)
    with pytest.raises(ConfigError, match=r"model='reduced': a gait config runs in MuJoCo"):
        api.simulate(cfg)
    with pytest.raises(ConfigError, match="no VCC stages to diagnose"):
        api.check(cfg)
