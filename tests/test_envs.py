"""The Gymnasium environments over the MuJoCo plants (vcc_mj.envs) and the live viewer command.

Cheap by design: short episodes (a time limit of a few steps) except one VCC episode of the
hopping robot (~0.4 s of wall time); the success rates over 100 seeds are measured by
`vcc-mj study envs_success` into docs/envs.md.
"""

from __future__ import annotations

import re
import warnings
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import vcc_mj.envs as envs
from vcc_mj.cli import main

ROOT = Path(__file__).resolve().parents[1]
IDS = list(envs.ENVS)
#: check_env's recommendations that these environments do not follow, on purpose: the action is
#: a joint speed in the actuator's own units, joint angles and speeds have no natural bound
ACCEPTED = ("infinity", "symmetric and normalized")


@pytest.mark.parametrize("env_id", IDS)
def test_check_env_passes(env_id):
    env = gym.make(env_id, time_limit=0.05)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped)  # renders an rgb_array too (through the spec)
    other = [str(w.message) for w in caught if not any(a in str(w.message) for a in ACCEPTED)]
    assert other == []
    env.close()


def _rollout(env_id: str, seed: int, n: int, policy: str = "random") -> np.ndarray:
    env = gym.make(env_id, time_limit=n * 0.01)
    obs, _ = env.reset(seed=seed)
    env.action_space.seed(seed)
    vcc = envs.VCCPolicy(env)
    rows = [obs]
    for _ in range(n):
        a = env.action_space.sample() if policy == "random" else vcc(obs)
        obs, reward, terminated, truncated, info = env.step(a)
        rows.append(np.r_[obs, reward, info["angular_momentum"]])
        if terminated or truncated:
            break
    env.close()
    return np.array(rows[1:])


@pytest.mark.parametrize("policy", ["random", "vcc"])
def test_same_seed_same_trajectory(policy):
    a = _rollout(IDS[0], 3, 15, policy)
    b = _rollout(IDS[0], 3, 15, policy)
    c = _rollout(IDS[0], 4, 15, policy)
    assert a.shape == (15, 11)
    np.testing.assert_array_equal(a, b)  # bit for bit
    assert np.abs(a[:, 6:9] - c[:, 6:9]).max() > 1e-3  # another seed: another target


def test_random_actions_conserve_momentum_and_respect_the_actuator_range():
    env = gym.make(IDS[0], time_limit=0.2)
    env.reset(seed=1)
    big = np.array([1e3, -1e3])  # beyond the ctrlrange: the servo set point is clamped
    obs, *_, info = env.step(big)
    u_max = env.unwrapped.u_max
    # the servos follow u_max, not 1e3 (through the 2 ms set-point filter: 1 - e^-5 of it
    # after one 10 ms step, measured 0.993 u_max)
    assert abs(obs[3]) <= 1.05 * u_max and abs(obs[4]) <= 1.05 * u_max
    assert abs(obs[3]) > 0.5 * u_max
    # zero angular momentum at the start: the jump from rest to u_max in a few ms leaves RK4 an
    # error below 1e-6 of the base's share (measured 6.8e-7 without the set-point filter,
    # 4.8e-11 through it), conserved from then on
    L1 = info["angular_momentum"]
    assert abs(L1) <= 2e-6 * float(env.unwrapped._plant.base_share()[0])
    for _ in range(3):
        *_, info = env.step(big)
        assert abs(info["angular_momentum"] - L1) < 1e-12


def test_reset_options_fix_start_target_and_plant():
    env = gym.make(IDS[0], time_limit=0.05)
    base = env.unwrapped
    start = {"psi1": -2.0, "psi2": 0.8, "theta": 0.1}
    obs, info = env.reset(seed=0, options={"initial": start, "target": [-1.4, 1.4, 0.3]})
    np.testing.assert_allclose(obs[:3], [-2.0, 0.8, 0.1], atol=1e-12)
    np.testing.assert_allclose(obs[3:6], 0.0, atol=1e-12)  # starts at rest
    np.testing.assert_allclose(obs[6:], [-1.4, 1.4, 0.3])
    assert info["theta_error"] == pytest.approx(-0.2)
    m1 = float(base._plant.model.body("arm1").mass[0])
    env.reset(seed=0, options={"plant_params": {"m1": 3.3}})
    assert float(base._plant.model.body("arm1").mass[0]) == pytest.approx(3.3)
    assert m1 == pytest.approx(3.0)
    assert base.episode_config.params["m1"] == pytest.approx(3.0)  # the controller's model
    with pytest.raises(ValueError, match="unknown keys"):
        env.reset(options={"start": start})
    with pytest.raises(ValueError, match="3 finite numbers"):
        env.reset(options={"initial": [1.0, 2.0]})
    env.close()


def test_plant_randomisation_draws_parameters_per_episode():
    env = gym.make(IDS[1], time_limit=0.05, plant_spread=0.1)
    masses = set()
    for seed in range(3):
        env.reset(seed=seed)
        p = env.unwrapped.plant_config.plant_params
        assert all(0.9 * v <= p[k] <= 1.1 * v for k, v in env.unwrapped.config.params.items())
        masses.add(round(p["m1"], 12))
    assert len(masses) == 3


def test_vcc_policy_reaches_the_target_and_is_rewarded():
    """One hopping episode (seed 2: the VCC cycle and no loop, ~3.9 s simulated)."""
    env = gym.make(IDS[1])
    policy = envs.VCCPolicy(env)
    obs, _ = env.reset(seed=2)
    tol = env.unwrapped.tolerance
    for _ in range(1000):
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        if terminated or truncated:
            break
    assert terminated and not truncated and info["is_success"]
    assert abs(info["theta_error"]) <= tol["theta"]
    assert np.all(np.abs(info["joint_errors"]) <= tol["joints"])
    assert reward > 0.99  # the success bonus (1) less this step's shaped cost
    assert policy.status["active"] and policy.status["reason"] is None
    assert policy.verdict(obs) == ("converged", None, None)
    env.close()


def test_vcc_policy_starts_again_after_a_reset():
    # the paper's fixed schedule switching to stage 2 after 0.02 s, episodes of 0.03 s
    base = gym.make(IDS[0], config="space_robot", overrides=["schedule.Ts=0.02"], time_limit=0.03)
    env = gym.wrappers.Autoreset(base)
    policy = envs.VCCPolicy(env)
    obs, _ = env.reset(seed=5)
    for _ in range(4):  # 3 steps to the truncation, the 4th resets
        assert policy.status["stage"] in (None, 1, 2)
        obs, *_ = env.step(policy(obs))
    assert policy.status["stage"] == 2
    assert env.unwrapped.episode == 2 and env.unwrapped.time == 0.0
    # the old policy on the new episode acts as a policy that never saw the old one
    np.testing.assert_array_equal(policy(obs), envs.VCCPolicy(env)(obs))
    assert policy.status["stage"] == 1
    env.close()


def test_truncation_at_the_time_limit():
    env = gym.make(IDS[0], time_limit=0.03)
    env.reset(seed=0)
    flags = [env.step(np.zeros(2))[2:4] for _ in range(3)]
    assert flags == [(False, False), (False, False), (False, True)]
    env.close()


def test_vcc_verdict_of_a_truncated_episode_is_the_runs():
    env = gym.make(IDS[0], time_limit=0.05)
    policy = envs.VCCPolicy(env)
    obs, _ = env.reset(seed=0)
    for _ in range(5):
        obs, *_ = env.step(policy(obs))
    status, reason, message = policy.verdict(obs)
    assert (status, reason) == ("not_converged", "run_ended")
    assert "tolerance.theta" in message
    env.close()


def test_vector_env_runs_and_autoresets():
    venv = gym.make_vec(IDS[0], num_envs=2, vectorization_mode="sync", time_limit=0.02)
    obs, infos = venv.reset(seed=0)
    assert obs.shape == (2, 9) and not np.array_equal(obs[0], obs[1])
    ended = []
    for _ in range(4):  # 2 steps per episode: the copies are truncated and reset (next step)
        obs, reward, terminated, truncated, infos = venv.step(venv.action_space.sample())
        assert obs.shape == (2, 9) and reward.shape == (2,)
        assert np.all(np.isfinite(obs))
        ended.append(bool(np.all(truncated)) and not np.any(terminated))
    assert ended == [False, True, False, False]
    assert "is_success" in infos
    venv.close()


def test_render_rgb_array_shows_the_robot_and_its_ghost():
    env = gym.make(IDS[0], render_mode="rgb_array", width=96, height=72, time_limit=0.05)
    env.reset(seed=0)
    img = env.render()
    assert img.shape == (72, 96, 3) and img.dtype == np.uint8
    ghost = (img[..., 2] > img[..., 0] + 40) & (img[..., 1] > img[..., 0] + 20)  # cyan pixels
    assert ghost.sum() > 20
    assert img.std() > 10  # not a blank frame
    env.close()


def test_readme_training_loop_example_runs():
    text = (ROOT / "README.md").read_text()
    block = re.search(r"<!-- envs example -->\s*```python\n(.*?)```", text, re.S)
    assert block is not None, "README has no training-loop example"
    code = block.group(1)
    assert len(code.strip().splitlines()) == 5
    namespace: dict = {}
    exec(compile(code, "README.md", "exec"), namespace)  # as a user would paste it
    assert namespace["obs"].shape == (9,)


def test_view_without_a_display_says_so_and_exits_2(monkeypatch, capsys):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert main(["view", "space_robot_robust"]) == 2
    err = capsys.readouterr().err
    assert "no display" in err and "--video" in err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1


def test_view_with_an_unreachable_display_says_so_and_exits_2(monkeypatch, capsys):
    monkeypatch.setenv("DISPLAY", ":97531")  # no X server there
    assert main(["view", "hopping_robot_robust"]) == 2
    err = capsys.readouterr().err
    # GLFW fails to connect (or, on a machine without its X11 libraries, to start)
    assert ("':97531'" in err or "GLFW" in err) and "--video" in err
    assert len(err.strip().splitlines()) == 1


def test_the_live_view_of_a_planar_run_paces_shows_the_ghost_and_stops_when_closed(
    stand_in_viewer,
):
    from vcc_mj import viewer
    from vcc_mj.config import load_config

    cfg = load_config("space_robot_converged")
    made = stand_in_viewer(None)
    status, _ = viewer.view(cfg, speed=1e3, keep_open=False)
    assert status == "converged" and made[0].user_scn.ngeom > 0 and made[0].syncs >= 1
    made = stand_in_viewer(2)
    status, message = viewer.view(cfg, speed=1e3, keep_open=False)
    assert status == "interrupted" and made[0].syncs == 2
    assert "closing the viewer's window" in (message or "")


def test_view_refuses_the_chained_form(capsys):
    assert main(["view", "chained_form"]) == 2
    assert "no MuJoCo model" in capsys.readouterr().err


@pytest.mark.slow
def test_success_script_writes_its_table_and_the_docs_block(tmp_path):
    import json
    import subprocess
    import sys

    doc = tmp_path / "envs.md"
    doc.write_text(
        "# x\n\n<!-- BEGIN measured by vcc-mj study envs_success -->\nold\n"
        "<!-- END measured -->\ntail\n"
    )
    out = tmp_path / "envs"
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "vcc_mj",
            "study",
            "envs_success",
            "--seeds",
            "2",
            "--out",
            str(out),
            "--doc",
            str(doc),
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    summary = json.loads((out / "success.json").read_text())
    assert [s["episodes"] for s in summary["environments"]] == [2, 2]
    text = doc.read_text()
    assert "old" not in text and text.endswith("tail\n") and "/ 2**" in text
    assert len((out / "success.csv").read_text().splitlines()) == 1 + 4
