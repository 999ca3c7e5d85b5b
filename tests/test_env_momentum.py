"""The environments' physics conserves the angular momentum under any actions (docs/envs.md,
"Momentum"): the set-point filter (``mujoco.setpoint_filter``) and the environments' timestep.

The exact dynamics keep the momentum about the centre of mass at zero whatever the joints do;
what is left is RK4's error on the stiff servo's transients. The default tests check the filter
itself (MuJoCo's low-pass, started at the joints' speeds), the refusals and, on 2 s of random
actions, that the filter is what brings the drift down; the slow ones the bound of docs/envs.md
over whole episodes.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

import vcc_mj.envs as envs
from vcc_mj.config import load_config
from vcc_mj.envs.env import SETPOINT_FILTER, TIMESTEP
from vcc_mj.envs.momentum import random_action_drift
from vcc_mj.errors import ConfigError
from vcc_mj.multibody.model import RobotHandles, build_model

IDS = list(envs.ENVS)
#: the bound docs/envs.md states: max |L_z| / max J_eff |theta_dot| over an episode
BOUND = 1e-6


def test_setpoint_filter_is_a_first_order_low_pass_started_at_the_joint_speeds():
    tau = 2e-3
    cfg = load_config("space_robot_robust", [f"mujoco.setpoint_filter={tau}"])
    model = build_model(cfg)
    h = RobotHandles.for_config(model, cfg)
    ids = h.actuator_ids
    assert list(model.actuator_dyntype[ids]) == [mujoco.mjtDyn.mjDYN_FILTER] * 2
    np.testing.assert_array_equal(model.actuator_dynprm[ids, 0], tau)
    data = mujoco.MjData(model)
    a0 = np.array([1.0, -2.0])
    h.set_state(model, data, cfg.q0(), a0)
    # the filter starts where the joints move: a run started at speed has no transient
    np.testing.assert_array_equal(data.act[model.actuator_actadr[ids]], a0)
    u = np.array([-4.0, 3.0])
    h.write_u(data, u)
    n = 100  # 5 ms: 2.5 time constants
    mujoco.mj_step(model, data, n)
    t = n * model.opt.timestep
    expected = u + (a0 - u) * math.exp(-t / tau)
    # tau a_dot = u - a is linear: RK4's error per step is (h / tau)^5 / 120 = 3e-11 of the
    # decaying part (h / tau = 0.025), 3e-9 over the 100 steps; a wrong tau (or no filter) is off
    # by > 1e-2
    np.testing.assert_allclose(data.act[model.actuator_actadr[ids]], expected, atol=1e-7)


def test_setpoint_filter_is_refused_on_a_pi_servo_or_with_feedforward():
    with pytest.raises(ConfigError, match=r"mujoco.setpoint_filter = 0.002 s .* plain velocity"):
        load_config("space_robot", ["mujoco.setpoint_filter=0.002"])  # ki > 0, feed-forward
    with pytest.raises(ConfigError, match="setpoint_filter"):
        load_config("space_robot_robust", ["mujoco.setpoint_filter=-1"])


def test_environments_use_their_physics_and_overrides_win():
    env = envs.VCCEnv("space_robot_robust", time_limit=0.05)
    assert env.config.mujoco["setpoint_filter"] == SETPOINT_FILTER
    assert env.config.mujoco["timestep"] == TIMESTEP
    assert env.timing.substeps == round(0.01 / TIMESTEP)  # one step: one control period
    mine = envs.VCCEnv("space_robot_robust", overrides=["mujoco.setpoint_filter=0"])
    assert mine.config.mujoco["setpoint_filter"] == 0.0
    own = envs.VCCEnv("space_robot_robust", timestep=None, setpoint_filter=0)
    assert own.config.mujoco["timestep"] == 5e-5  # the config's
    assert own.config.mujoco["setpoint_filter"] == 0.0
    # a PI servo with feed-forward (the paper config): no filter unless asked for
    pi = envs.VCCEnv("space_robot", time_limit=0.05)
    assert pi.config.mujoco["setpoint_filter"] == 0.0


def test_the_filter_is_what_keeps_the_momentum():
    """2 s of uniform random actions on the space robot. The drift grows about linearly in time
    (measured with the filter: 6.4e-9 at 2 s, 1.1e-7 at 25 s); 1e-7 at 2 s is the episode's
    bound 1e-6 over 25 s prorated and rounded up. Without the filter, at the configs' physics
    (5e-5 s), the same actions leave 4e-5 to 1e-4 (measured): more than 1e-5."""
    with_filter = random_action_drift(IDS[0], 0, 2.0)["rel_2"]
    without = random_action_drift(IDS[0], 0, 2.0, make={"setpoint_filter": 0.0, "timestep": None})[
        "rel_2"
    ]
    assert with_filter <= 1e-7
    assert without >= 1e-5


@pytest.mark.slow
@pytest.mark.parametrize("env_id", IDS)
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_random_action_episodes_keep_the_momentum_within_the_bound(env_id, seed):
    """Whole episodes (25 s space robot, 40 s hopping robot) of uniform random actions, a new
    draw every step: max |L_z| / max J_eff |theta_dot| <= 1e-6, docs/envs.md's bound (measured:
    1.5e-7 at most over 100 seeds of the space robot, 5.0e-9 over 20 of the hopping robot)."""
    limit = float(envs.VCCEnv(envs.ENVS[env_id]["config"]).time_limit)  # the registered one
    out = random_action_drift(env_id, seed, limit)
    assert out["steps"] == round(limit / 0.01)  # the whole episode, no early end
    assert out[f"rel_{limit:g}"] <= BOUND


@pytest.mark.slow
def test_the_largest_steps_keep_the_momentum_within_the_bound():
    """The worst actions for the servo: every step a jump from -u_max to +u_max and back, for
    the 25 s of a space-robot episode (measured 5.1e-7)."""
    out = random_action_drift(IDS[0], 0, 25.0, pattern="alternate")
    assert out["rel_25"] <= BOUND
