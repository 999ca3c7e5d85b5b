"""vcc_mj/HoppingRobotGait-v0: Gymnasium's checker, its spaces named after the MJCF, and the
gait controller as its reference policy hopping without a fall on grounds drawn per seed."""

from __future__ import annotations

import math
import os
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import vcc_mj.envs as envs
from vcc_mj.envs.gait import ACTION, OBSERVATION, HoppingGaitEnv
from vcc_mj.errors import ConfigError

ENV_ID = "vcc_mj/HoppingRobotGait-v0"
#: the checker's notes we accept: the set points are in the actuators' own units (+-50), and
#: joint angles and speeds have no natural bound
ACCEPTED = ("infinity", "symmetric and normalized")


def test_check_env_passes():
    env = gym.make(ENV_ID)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped)
    other = [str(w.message) for w in caught if not any(a in str(w.message) for a in ACCEPTED)]
    assert other == []
    env.close()


def test_the_spaces_are_the_mjcfs_joints_sensors_and_actuators():
    """22 observations with units, 2 actions bounded by the servos' ctrlrange (+-50)."""
    env = gym.make(ENV_ID).unwrapped
    assert env.observation_space.shape == (len(OBSERVATION),) == (22,)
    assert [n for n, _, _ in ACTION] == ["l_dot", "psi_dot"]
    assert np.all(env.action_space.high == 50.0) and np.all(env.action_space.low == -50.0)
    obs, info = env.reset(seed=0)
    by_name = dict(zip(env.observation_names, obs, strict=True))
    # at rest at the first hop's apex: the centre of mass at the command, upright, in flight
    assert by_name["com_y"] == pytest.approx(by_name["apex_height_cmd"]) == pytest.approx(3.6)
    assert by_name["theta"] == 0.0 and by_name["phase"] == 0.0 and by_name["foot_force"] == 0.0
    assert info["ground_seed"] is not None


def test_a_seed_draws_the_ground_and_fixes_the_episode():
    env = gym.make(ENV_ID).unwrapped
    env.reset(seed=3)
    a = env.ground_seed
    env.reset(seed=3)
    assert env.ground_seed == a
    env.reset(seed=4)
    assert env.ground_seed != a
    env.reset(options={"ground_seed": 11})
    assert env.ground_seed == 11
    with pytest.raises(ValueError, match="unknown keys"):
        env.reset(options={"ground": 1})
    with pytest.raises(ConfigError, match="needs a gait: config"):
        HoppingGaitEnv("space_robot")


def _hops(seed: int, hops: int) -> tuple[list[dict], dict, bool]:
    env = gym.make(ENV_ID)
    policy = envs.GaitPolicy(env)
    obs, _ = env.reset(seed=seed)
    touchdowns: list[dict] = []
    while True:
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        assert math.isclose(reward, sum(info["reward_terms"].values()))
        if "touchdown" in info:
            touchdowns.append(info["touchdown"])
        if terminated or truncated or len(touchdowns) >= hops:
            return touchdowns, info, terminated or truncated


def test_the_reference_policy_hops_on_command():
    """Two hops on a ground drawn for seed 0: no fall, every touchdown within 0.1 deg of its
    commanded attitude and leg angle (the gait's own accuracy, measured <= 1e-5 rad)."""
    touchdowns, info, ended = _hops(0, 2)
    assert not info["fell"] and not ended
    assert [t["hop"] for t in touchdowns] == [1, 2]
    for t in touchdowns:
        assert t["touchdown_attitude"] <= 1.75e-3 and t["touchdown_leg_angle"] <= 1.75e-3


@pytest.mark.slow
@pytest.mark.parametrize("seed", [1, 2])
def test_the_reference_policy_hops_the_whole_episode_without_a_fall(seed):
    """All 20 hops (0, then 0.5 m/s) on the grounds of +-5 cm steps drawn for seeds 1 and 2:
    the episode ends in success, no fall, every touchdown within 1 deg of its commands. (On
    seed 0's ground the foot slips in hop 10's stance: a fall; docs/hopping.md counts the falls
    on rough grounds.)"""
    touchdowns, info, ended = _hops(seed, 100)
    assert ended and info["is_success"] and not info["fell"], info.get("failure")
    assert len(touchdowns) == 20
    for t in touchdowns:
        assert t["touchdown_attitude"] <= 1.75e-2 and t["touchdown_leg_angle"] <= 1.75e-2


def test_random_actions_end_in_a_fall_with_its_penalty():
    """Random set points of +-50 m/s, rad/s throw the robot onto the ground: terminated, with
    the fall's penalty in the reward terms and the gait's message."""
    env = gym.make(ENV_ID)
    env.reset(seed=0)
    env.action_space.seed(0)
    for _ in range(20_000):
        _, _, terminated, truncated, info = env.step(env.action_space.sample())
        if terminated or truncated:
            break
    assert terminated and info["fell"] and info["reward_terms"]["fall"] == -10.0
    assert "fell in hop" in info["failure"]


def _rendering(env) -> np.ndarray:
    from vcc_mj.render import RenderUnavailable

    try:
        return env.render()
    except RenderUnavailable as exc:
        if os.environ.get("VCC_MJ_SKIP_GL_TESTS"):
            pytest.skip(f"no OpenGL backend: {exc}")
        raise


def test_rgb_array_frames_follow_the_robot_and_leave_the_episode_as_it_was():
    """render_mode="rgb_array": Gymnasium's metadata (the mode, one frame per 1 ms step), an
    HxWx3 uint8 frame of the scene; 300 steps later (0.3 s: the robot has fallen the 0.4 m
    from its apex to its first touchdown) another image; and the episode is the same as one
    that never renders (rendering works on a copy of the state: the observations equal bit
    for bit)."""
    env = gym.make(ENV_ID, render_mode="rgb_array", width=160, height=120)
    assert env.metadata["render_modes"] == ["rgb_array"] and env.metadata["render_fps"] == 1000
    plain = gym.make(ENV_ID)
    policy, plain_policy = envs.GaitPolicy(env), envs.GaitPolicy(plain)
    obs, _ = env.reset(seed=0)
    ref, _ = plain.reset(seed=0)
    first = _rendering(env)
    assert first.shape == (120, 160, 3) and first.dtype == np.uint8
    assert first.std() > 1.0  # not a blank image
    for i in range(300):
        obs, *_ = env.step(policy(obs))
        ref, *_ = plain.step(plain_policy(ref))
        if i % 100 == 0:
            _rendering(env)
    later = _rendering(env)
    assert np.array_equal(obs, ref)
    assert later.shape == first.shape and np.any(later != first)
    env.reset(seed=1)  # a new ground: the renderer follows the new model
    assert _rendering(env).shape == (120, 160, 3)
    env.close()
    plain.close()


def test_check_env_passes_with_rgb_array_rendering():
    env = gym.make(ENV_ID, render_mode="rgb_array", width=64, height=48)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped)  # renders after a reset too
    other = [str(w.message) for w in caught if not any(a in str(w.message) for a in ACCEPTED)]
    assert other == []
    env.close()


def test_a_human_window_and_oversized_frames_are_refused():
    with pytest.raises(ValueError, match=r"allowed None or 'rgb_array'.*needs a window"):
        HoppingGaitEnv(render_mode="human")
    with pytest.raises(ValueError, match="allowed 1 to 1280 by 1 to 960"):
        HoppingGaitEnv(render_mode="rgb_array", width=2000)
    env = HoppingGaitEnv()
    env.reset(seed=0)
    with pytest.warns(UserWarning, match="without a render_mode"):
        assert env.render() is None
