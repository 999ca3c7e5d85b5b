"""A Gymnasium environment over a spatial robot in MuJoCo: turn the body on SO(3) by its joints.

The episode's robot is the spatial config's MuJoCo model on its free joint (the plant of the
run path, :class:`vcc_mj.sim.spatial.MujocoPlant`), its velocity servos of gain
``mujoco.kv`` at ``mujoco.timestep``. An action is the servos' set points of the n hinges
[rad/s] for one control period (``1 / mujoco.control_rate``; MuJoCo clamps them to the
actuators' ctrlrange). At reset the start and the target attitudes are drawn uniformly on SO(3)
(Haar) and the joints uniformly in the joint box less ``planner.margin`` (or given by the reset
options ``attitude``, ``joints``, ``target_attitude``, ``target_joints``).

Observation (a flat ``Box`` of 2 (4 + n) + n float64; 20 for the two-arm satellite):

=====================  ==========================================  ======================
entries                what (MJCF element)                         unit
=====================  ==========================================  ======================
q_w, q_x, q_y, q_z     the body's attitude (``base`` free joint's   -
                       qpos[3:7], body to world), sign as MuJoCo's
phi_1 .. phi_n         the hinges (``yaw1``, ``pitch1``, ...)       rad
phi_1_dot .. n_dot     their speeds                                 rad/s
qr_w .. qr_z           the target attitude                          -
phi_1r .. phi_nr       the target joints                            rad
=====================  ==========================================  ======================

Action: ``Box(-u, u, (n,))``, u the servos' ctrlrange [rad/s], to the actuators
``<joint>_dot`` in joint order.

The reward of a step is ``-dt (e_att + sum_j |e_j|)`` (e_att the geodesic distance to the target
attitude [rad], e_j the joint errors [rad]) plus ``success_bonus`` on the step that reaches the
config's tolerance -- :meth:`vcc_mj.sim.supervisor.Tolerance.within` with the geodesic error as
the last coordinate, the one success definition of the runs. That step terminates the episode
(``info["is_success"] = True``); a plant fault (MuJoCo warning, non-finite state, a blow-up)
terminates it with ``info["failure"]``; ``time_limit`` seconds truncate it. ``info`` holds the
reward's terms (``reward_attitude``, ``reward_joints``, ``reward_bonus``), the geodesic error and
the joint error. :class:`SatellitePolicy` is the reference policy: the spatial planner on the
reduced model, re-planned from the observation.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from .. import robots
from ..config import load_config
from ..core.spatial.paths import SpeedProfile
from ..core.spatial.rotations import attitude_from, geodesic, haar_quaternions
from ..errors import ConfigError
from ..multibody.spatial import load_spatial
from ..sim.spatial import MujocoPlant, PlantStop, SpatialScenario

#: The observation's entries: (name pattern, unit, what); ``{j}`` is each hinge.
OBSERVATION = (
    ("q_w, q_x, q_y, q_z", "", "attitude of the base body (free joint qpos[3:7])"),
    ("{j}", "rad", "hinge angle"),
    ("{j}_dot", "rad/s", "hinge speed"),
    ("qr_w, qr_x, qr_y, qr_z", "", "target attitude"),
    ("{j}_r", "rad", "target hinge angle"),
)
#: The action's entries: the velocity servos' set points.
ACTION = (("{j}_dot", "rad/s", "set point of the actuator <joint>_dot"),)


class SatelliteEnv(gym.Env):
    """Reorient a spatial free-floating robot with its joints (see the module docstring).

    Parameters
    ----------
    config
        a spatial config (a bundled name or a YAML file).
    overrides
        ``KEY=VALUE`` overrides of the config.
    time_limit
        episode length [s] before truncation.
    success_bonus
        reward added on the step that reaches the tolerance.
    """

    metadata: dict[str, Any] = {"render_modes": []}  # noqa: RUF012 - gymnasium's convention

    def __init__(
        self,
        config: str = "two_arm_satellite",
        overrides: Sequence[str] = (),
        time_limit: float = 120.0,
        success_bonus: float = 10.0,
    ) -> None:
        cfg = load_config(config, list(overrides))
        robot = robots.get(cfg.system)
        if robot.base_kind is not robots.BaseKind.SPATIAL:
            raise ConfigError(
                f"{config}: SatelliteEnv needs a spatial robot (system {cfg.system} is planar)",
                fields=["system"],
            )
        self.cfg = cfg
        self.sc = SpatialScenario.of(cfg)
        # the plant never stops on simulation.T: the episode truncates at time_limit
        self.sc = _replace_T(self.sc, np.inf)
        self.joints = self.sc.actuated
        self.model_, self.srobot, self.smap = load_spatial(
            self.sc.scene, self.sc.base, self.sc.actuated
        )
        self.plant = MujocoPlant(self.sc, self.smap, None)
        self.dt = self.plant.dt
        self.time_limit = float(time_limit)
        self.success_bonus = float(success_bonus)
        self.tolerance = self.sc.tolerance
        n = len(self.joints)
        u = self.plant.u_range
        self.action_space = spaces.Box(-u, u, (n,), np.float64)
        self.observation_space = spaces.Box(-np.inf, np.inf, (8 + 3 * n,), np.float64)
        box = np.array(robot.joint_ranges())  # the MJCF's joint ranges
        lo = box[:, 0] + self.sc.planner["margin"]
        hi = box[:, 1] - self.sc.planner["margin"]
        self.box = (lo, hi)
        self.q_target = self.sc.q_target
        self.phi_target = self.sc.phi_target

    def observation_names(self) -> list[str]:
        """The observation's entries by name, in order (units: :data:`OBSERVATION`)."""
        j = self.joints
        return [
            *("q_w", "q_x", "q_y", "q_z"),
            *j,
            *(f"{x}_dot" for x in j),
            *("qr_w", "qr_x", "qr_y", "qr_z"),
            *(f"{x}_r" for x in j),
        ]

    def _obs(self) -> np.ndarray:
        q, phi = self.plant.true_state()
        dphi = self.plant.joint_speeds()
        return np.concatenate([q, phi, dphi, self.q_target, self.phi_target])

    def _errors(self) -> tuple[float, np.ndarray]:
        q, phi = self.plant.true_state()
        return float(geodesic(q, self.q_target)), phi - self.phi_target

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        o = dict(options or {})
        rng = self.np_random
        q0, qt = haar_quaternions(rng, 2)
        lo, hi = self.box
        phi0, phit = rng.uniform(lo, hi), rng.uniform(lo, hi)
        if "attitude" in o:
            q0 = attitude_from(o.pop("attitude"))
        if "target_attitude" in o:
            qt = attitude_from(o.pop("target_attitude"))
        if "joints" in o:
            phi0 = np.asarray(o.pop("joints"), float)
        if "target_joints" in o:
            phit = np.asarray(o.pop("target_joints"), float)
        if o:
            raise ValueError(
                f"reset options {sorted(o)}: allowed attitude, joints, target_attitude, "
                "target_joints"
            )
        self.q_target, self.phi_target = np.asarray(qt, float), np.asarray(phit, float)
        self.plant.reset_to(np.asarray(q0, float), phi0)
        self.t = 0.0
        err, ej = self._errors()
        return self._obs(), {"geodesic_error": err, "joint_error": float(np.max(np.abs(ej)))}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        u = np.clip(np.asarray(action, float), self.action_space.low, self.action_space.high)
        info: dict[str, Any] = {}
        failed = False
        try:
            self.plant.command(u)
        except PlantStop as stop:
            failed = True
            info["failure"] = f"{stop.reason}: {stop.message}"
        self.t = self.plant.t
        err, ej = self._errors()
        success = (not failed) and bool(self.tolerance.within(np.concatenate([ej, [err]])))
        terms = {
            "reward_attitude": -self.dt * err,
            "reward_joints": -self.dt * float(np.sum(np.abs(ej))),
            "reward_bonus": self.success_bonus if success else 0.0,
        }
        info |= terms
        info |= {
            "geodesic_error": err,
            "joint_error": float(np.max(np.abs(ej))),
            "is_success": success,
        }
        truncated = (not success) and (not failed) and self.t >= self.time_limit - 1e-9
        obs = self._obs()
        if failed:
            obs = np.nan_to_num(obs, nan=0.0, posinf=0.0, neginf=0.0)
        return obs, float(sum(terms.values())), success or failed, truncated, info


def _replace_T(sc: SpatialScenario, T: float) -> SpatialScenario:
    import dataclasses

    return dataclasses.replace(sc, T=T)


class SatellitePolicy:
    """The reference policy of :class:`SatelliteEnv`: the spatial planner (the run path's,
    :mod:`vcc_mj.core.spatial.planner`) plans from the observed attitude and joints to the
    target, the joints track the plan's timeline (set point u = phi_ref_dot + k_p (phi_ref -
    phi), each segment from rest to rest within ``planner.u_max`` and ``planner.accel``), hold
    ``planner.settle`` s, and it re-plans (a correction) from the observation.

    Parameters
    ----------
    env
        the environment (its config and reduced model; the policy reads only observations
        otherwise).
    """

    def __init__(self, env: SatelliteEnv) -> None:
        base = env.unwrapped if hasattr(env, "unwrapped") else env
        self.env = base
        self.planner = base.sc.planner_of(base.smap)
        self.p = base.sc.planner
        self.n = len(base.joints)
        self.reset()

    def reset(self) -> None:
        """Forget the plan (call at every episode's reset)."""
        self.timeline: list[tuple[Any, SpeedProfile, float]] = []
        self.t_end = -1.0
        self.t = 0.0
        self.plans = 0
        self.hold: np.ndarray | None = None

    def _plan(self, obs: np.ndarray) -> None:
        n = self.n
        q, phi = obs[:4], obs[4 : 4 + n]
        qt, phit = obs[4 + 2 * n : 8 + 2 * n], obs[8 + 2 * n :]
        plan = self.planner.plan(q, phi, qt, phit, correction=self.plans > 0)
        self.plans += 1
        self.timeline = []
        t0 = self.t
        if plan is None:  # hold the joints where they are
            self.hold, self.t_end = phi.copy(), np.inf
            return
        for seg in plan.segments:
            prof = SpeedProfile(seg, self.p["u_max"], self.p["accel"])
            self.timeline.append((seg, prof, t0))
            t0 += prof.duration
        self.hold = np.asarray(plan.segments[-1].end, float)
        self.t_end = t0 + self.p["settle"]

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        """The action (set points [rad/s]) for this observation."""
        if self.t >= self.t_end - 1e-12:
            self._plan(obs)
        phi = obs[4 : 4 + self.n]
        tk = self.t + self.env.dt  # the reference at the end of the coming period
        self.t = tk
        for seg, prof, t0 in self.timeline:
            if tk <= t0 + prof.duration:
                s, sdot = prof.at(tk - t0)
                ref, dref = seg(np.array([s]))
                return dref[0] * sdot + self.p["k_p"] * (ref[0] - phi)
        return self.p["k_p"] * (self.hold - phi)


__all__ = ["ACTION", "OBSERVATION", "SatelliteEnv", "SatellitePolicy"]
