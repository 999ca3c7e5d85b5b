"""vcc_mj/HoppingRobotGait-v0: Gymnasium's checker, its spaces named after the MJCF, and the
gait controller as its reference policy hopping without a fall on grounds drawn per seed."""

from __future__ import annotations

import math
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
