"""vcc_mj/SatelliteReorient3D-v0: the two-arm satellite on SO(3) as a Gymnasium environment.

Gymnasium's own checker, the observation's layout, the reward's terms, and (slow) the reference
policy -- the spatial planner re-planned from the observation -- reaching the tolerance from
Haar-uniform starts and targets.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import vcc_mj.envs  # noqa: F401 - registers the environments
from vcc_mj.core.spatial.rotations import geodesic
from vcc_mj.envs import SatellitePolicy

ID = "vcc_mj/SatelliteReorient3D-v0"


@pytest.fixture(scope="module")
def env():
    e = gym.make(ID)
    yield e
    e.close()


def test_gymnasiums_checker_passes(env):
    check_env(env.unwrapped, skip_render_check=True)


def test_the_observation_is_the_quaternion_joints_speeds_and_target(env):
    obs, info = env.reset(seed=3)
    u = env.unwrapped
    names = u.observation_names()
    assert names[:4] == ["q_w", "q_x", "q_y", "q_z"] and names[4:8] == list(u.joints)
    assert len(names) == obs.shape[0] == 20
    q, qt = obs[:4], obs[12:16]
    assert np.linalg.norm(q) == pytest.approx(1.0, abs=1e-12)
    # the reported error is the geodesic distance between the observed attitudes
    assert info["geodesic_error"] == pytest.approx(float(geodesic(q, qt)), abs=1e-15)
    again, _ = env.reset(seed=3)
    np.testing.assert_array_equal(obs, again)  # seeded draws


def test_the_reward_is_the_sum_of_its_terms(env):
    env.reset(seed=1)
    _, r, term, trunc, info = env.step(np.zeros(4))
    terms = info["reward_attitude"] + info["reward_joints"] + info["reward_bonus"]
    assert r == terms and not term and not trunc
    dt = env.unwrapped.dt
    assert info["reward_attitude"] == pytest.approx(-dt * info["geodesic_error"], rel=1e-12)


@pytest.mark.slow
def test_the_planner_as_reference_policy_succeeds_on_haar_draws(env):
    """Three seeds of Haar-uniform start and target attitudes and uniform joints: every
    episode ends within the config's tolerance (1e-4 rad geodesic, 1e-4 rad joints)."""
    pol = SatellitePolicy(env)
    for seed in (0, 1, 2):
        obs, _ = env.reset(seed=seed)
        pol.reset()
        while True:
            obs, _, term, trunc, info = env.step(pol(obs))
            if term or trunc:
                break
        assert info["is_success"], (seed, info)
        assert info["geodesic_error"] <= 1e-4 and info["joint_error"] <= 1e-4
