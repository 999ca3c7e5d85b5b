"""A Gymnasium environment over the MuJoCo plant of a config: reorient the body by the joints.

The episode's robot is the config's MuJoCo model (:func:`vcc_mj.simulation.mujoco_plant`:
the one path from parameters to a model and a plant, :class:`vcc_mj.sim.plants.mujoco.MujocoPlant`
on one ``MjData``), with its read-outs of q, q_dot and the angular momentum about the centre of
mass. An action is the velocity-servo set points of the m actuated joints for one control
period (``1 / mujoco.control_rate``); the plant clamps them to the ctrlrange ``mujoco.u_max``,
as the closed loop does. The sizes are the robot's: n = m + 1 coordinates (the paper's robots:
m = 2; a ``system: mjcf`` robot may have more joints).

Observation (a flat ``Box`` of 3 n float64; 9 for the paper's robots)::

    [q_1 .. q_m, theta, q_1_dot .. q_m_dot, theta_dot, q_1r .. q_mr, theta_r]

in the config's coordinate order (space robot: psi1, psi2, theta [rad]; hopping robot: l [m],
psi, theta [rad]), speeds in [rad/s, m/s]; theta is MuJoCo's hinge angle (not wrapped), the
target the episode's. The reward of a step is ``-dt * (|e_theta| + sum_j |e_j|)`` (e = q - q_r,
angles wrapped to (-pi, pi]) plus ``success_bonus`` on the step that reaches the config's
tolerance (``tolerance.theta`` and ``tolerance.joints``); that step terminates the episode
(``info["is_success"] = True``). A MuJoCo warning (an unstable simulation) terminates it too,
with ``info["failure"]`` naming the warning. ``time_limit`` seconds truncate it.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from .. import robots
from ..config import Config, load_config, validate
from ..errors import ConfigError
from ..scenario import make_system
from ..sim.plants.mujoco import MUJOCO_WARNINGS, MujocoPlant
from ..sim.supervisor import Tolerance
from ..simulation import mujoco_plant, mujoco_timing

#: Largest number of draws for a start and target whose VCC design exists before giving up.
MAX_DRAWS = 100

#: The environments' physics step [s] (RK4): 4e-5 s instead of the configs' 5e-5 s, so that
#: h kv / I_eff = 0.56 on the space robot (docs/envs.md, "Momentum": with the filter, the
#: largest action steps then leave 5.1e-7 of the base's momentum over 25 s instead of 1.5e-6).
TIMESTEP = 4e-5

#: Time constant [s] of the low-pass between an action and the velocity servo
#: (``mujoco.setpoint_filter``): an action is a step of the set point at every control period,
#: and each step starts a transient of the stiff servo (time constant I_eff / kv ~ 0.07 ms) that
#: RK4 resolves with an error, which leaves angular momentum the exact dynamics do not. Through
#: a 2 ms filter the step reaches the servo as a ramp (docs/envs.md, "Momentum": the drift under
#: random actions falls from 2.1e-3 to 1.5e-7 of the base's momentum over 25 s, 100 seeds).
SETPOINT_FILTER = 2e-3


def _as_coordinates(value: Any, coordinates: tuple[str, ...], what: str) -> np.ndarray:
    """A posture given as a mapping by coordinate name or as a sequence of n numbers."""
    if isinstance(value, Mapping):
        unknown = set(value) - set(coordinates)
        if unknown:
            raise ValueError(
                f"reset options {what}: unknown coordinates {sorted(unknown)}; allowed "
                f"{', '.join(coordinates)}"
            )
        missing = [c for c in coordinates if c not in value]
        if missing:
            raise ValueError(f"reset options {what}: missing coordinates {missing}")
        value = [value[c] for c in coordinates]
    arr = np.asarray(value, float)
    n = len(coordinates)
    if arr.shape != (n,) or not np.all(np.isfinite(arr)):
        raise ValueError(
            f"reset options {what} = {value!r}: give {n} finite numbers ({', '.join(coordinates)})"
        )
    return arr


class VCCEnv(gym.Env):
    """Reorient a free-flying robot's body with its joints (see the module docstring).

    Parameters
    ----------
    config
        a YAML config, a bundled scenario name (``vcc-mj list``) of the hopping or the space
        robot. Its ``params`` are the controller's model (what :class:`VCCPolicy` knows),
        ``plant.params`` the simulated robot.
    overrides
        ``KEY=VALUE`` overrides of the config (as ``vcc-mj run --set``).
    control_rate
        steps per simulated second [Hz] (``mujoco.control_rate``); None: the config's.
    timestep
        physics step [s] (``mujoco.timestep``); default :data:`TIMESTEP`; None: the config's.
        ``overrides`` win over it.
    setpoint_filter
        time constant [s] of the low-pass between an action and the servo
        (``mujoco.setpoint_filter``); default :data:`SETPOINT_FILTER` on a plain velocity servo
        (``mujoco.ki`` = 0, ``feedforward: none``, as in the registered environments' configs),
        none on the others; 0: none. ``overrides`` win over it.
    time_limit
        episode length [s] before truncation; None: ``simulation.T``.
    start_spread, target_spread
        half widths [rad or m] of the uniform draws of the start and the target around the
        config's ``initial`` and ``target``, one per coordinate or one for all (0: always the
        config's).
    plant_spread
        relative half width of uniform draws of the simulated robot's parameters around the
        config's (domain randomisation; 0.1: each parameter within +-10 %); the controller's
        model keeps the config's ``params``.
    success_bonus
        reward added on the step that reaches the tolerance.
    render_mode
        None or ``"rgb_array"`` (offscreen through :class:`vcc_mj.render.RobotScene`: EGL, no
        display needed), with a translucent ghost of the target posture.
    width, height
        image size of ``render()`` [px].

    Notes
    -----
    ``reset(seed=..., options=...)`` draws the start, the target and (with ``plant_spread``)
    the plant from ``self.np_random``; ``options`` may fix any of them: ``{"initial": ...,
    "target": ...}`` (a mapping by coordinate or 3 numbers) and ``{"plant_params": {...}}``
    (the simulated robot's parameters, e.g. ``{"m1": 3.3}``). The robot starts at rest (joint
    speeds zero, zero angular momentum unless the config's ``initial.angular_momentum``).
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["rgb_array"], "render_fps": 100}

    def __init__(
        self,
        config: str | Config = "space_robot_robust",
        *,
        overrides: Sequence[str] = (),
        control_rate: float | None = 100.0,
        timestep: float | None = TIMESTEP,
        setpoint_filter: float | None = SETPOINT_FILTER,
        time_limit: float | None = None,
        start_spread: Sequence[float] | float = 0.0,
        target_spread: Sequence[float] | float = 0.0,
        plant_spread: float = 0.0,
        success_bonus: float = 1.0,
        render_mode: str | None = None,
        width: int = 480,
        height: int = 360,
    ) -> None:
        extra = [] if control_rate is None else [f"mujoco.control_rate={float(control_rate)!r}"]

        def load(physics: list[str]) -> Config:
            # the environment's physics first: the caller's overrides win over it
            if isinstance(config, Config):
                return config.with_overrides([*physics, *overrides, *extra])
            return load_config(config, [*physics, *overrides, *extra])

        physics = [] if timestep is None else [f"mujoco.timestep={float(timestep)!r}"]
        cfg = load(physics)
        plain = cfg.sections.mujoco.ki == 0 and cfg.sections.mujoco.feedforward == "none"
        if setpoint_filter is not None and (plain or setpoint_filter != SETPOINT_FILTER):
            physics.append(f"mujoco.setpoint_filter={float(setpoint_filter)!r}")
            cfg = load(physics)
        if not robots.get(cfg.system).has_multibody:
            raise ConfigError(
                f"system = {cfg.system}: the environments need a MuJoCo model "
                f"({robots.with_multibody()})",
                fields=("system",),
            )
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode = {render_mode!r}: allowed None or 'rgb_array'")
        self.config = cfg
        self.robot = robots.get(cfg.system)
        self.coordinates: tuple[str, ...] = cfg.coordinates
        #: sizes from the robot: coordinates (joints, then theta) and inputs (the joints)
        self.n_q = len(self.coordinates)
        self.n_u = self.n_q - 1
        self.timing = mujoco_timing(cfg)
        self.dt = float(self.timing.dt_ctrl)  # [s] one step
        self.time_limit = cfg.sections.simulation.T if time_limit is None else float(time_limit)
        if not self.time_limit >= self.dt:
            raise ValueError(f"time_limit = {time_limit!r} s: allowed >= one step ({self.dt} s)")
        self.start_spread = self._spread(start_spread, "start_spread")
        self.target_spread = self._spread(target_spread, "target_spread")
        if not 0.0 <= plant_spread < 1.0:
            raise ValueError(f"plant_spread = {plant_spread!r}: allowed 0 <= plant_spread < 1")
        self.plant_spread = float(plant_spread)
        self.success_bonus = float(success_bonus)
        self.tolerance = cfg.tolerance
        #: success is the supervisor's "at the target" (:meth:`Tolerance.within`)
        tol = cfg.sections.tolerance
        self._at_target = Tolerance(tol.theta, tol.joints)
        self.u_max = cfg.sections.mujoco.u_max
        self.render_mode = render_mode
        self.width, self.height = int(width), int(height)
        self.metadata = {**self.metadata, "render_fps": max(1, round(1.0 / self.dt))}
        self.action_space = spaces.Box(-self.u_max, self.u_max, (self.n_u,), np.float64)
        self.observation_space = spaces.Box(-np.inf, np.inf, (3 * self.n_q,), np.float64)
        #: number of resets so far (a new episode: :class:`VCCPolicy` starts its schedule again)
        self.episode = 0
        self._plant: MujocoPlant | None = None
        self._plant_key: tuple | None = None
        self._scene: Any = None
        self._ids = np.zeros(1, int)
        self.episode_config = cfg
        self.plant_config = cfg
        self.q_target = np.asarray(cfg.qr(), float)

    def _spread(self, value: Sequence[float] | float, name: str) -> np.ndarray:
        n = self.n_q
        arr = np.asarray(value, float)
        if arr.shape not in ((), (n,)) or not np.all(np.isfinite(arr)) or np.any(arr < 0):
            raise ValueError(f"{name} = {value!r}: allowed 1 or {n} finite half widths >= 0")
        return np.broadcast_to(arr, (n,)).copy()

    # ---- episode ---------------------------------------------------------------------------
    def _episode_raw(
        self, q0: np.ndarray, qr: np.ndarray, plant_params: Mapping[str, float]
    ) -> dict[str, Any]:
        raw = self.config.to_dict()
        raw["initial"].update({c: float(v) for c, v in zip(self.coordinates, q0, strict=True)})
        whole = raw["target"].get("whole_turns")  # how the target is read, kept per episode
        raw["target"] = {c: float(v) for c, v in zip(self.coordinates, qr, strict=True)}
        if whole:
            raw["target"]["whole_turns"] = whole
        raw["plant"]["params"] = {k: float(v) for k, v in plant_params.items()}
        return raw

    def _draw(self, options: Mapping[str, Any]) -> Config:
        cfg, rng = self.config, self.np_random
        unknown = set(options) - {"initial", "target", "plant_params"}
        if unknown:
            raise ValueError(
                f"reset options: unknown keys {sorted(unknown)}; allowed initial, target, "
                "plant_params"
            )
        fixed_q0 = "initial" in options and options["initial"] is not None
        fixed_qr = "target" in options and options["target"] is not None
        drawn = (
            (not fixed_q0 and bool(self.start_spread.any()))
            or (not fixed_qr and bool(self.target_spread.any()))
            or (options.get("plant_params") is None and self.plant_spread > 0)
        )
        last: ConfigError | None = None
        for _ in range(MAX_DRAWS):
            q0 = (
                _as_coordinates(options["initial"], self.coordinates, "initial")
                if fixed_q0
                else np.asarray(cfg.q0(), float) + rng.uniform(-1, 1, self.n_q) * self.start_spread
            )
            qr = (
                _as_coordinates(options["target"], self.coordinates, "target")
                if fixed_qr
                else np.asarray(cfg.qr(), float) + rng.uniform(-1, 1, self.n_q) * self.target_spread
            )
            if options.get("plant_params") is not None:
                pp = {**cfg.plant["params"], **dict(options["plant_params"])}
            elif self.plant_spread > 0:
                f = self.robot.randomise(rng, self.plant_spread, 1)
                pp = {k: v * f[k][0] for k, v in cfg.plant_params.items()}
            else:
                pp = cfg.plant["params"]
            try:
                return validate(self._episode_raw(q0, qr, pp))
            except ConfigError as exc:  # e.g. no VCC design for this target, H(q0) = 0
                if not drawn:
                    raise ConfigError(f"reset options {dict(options)}: {exc}") from None
                last = exc
        raise ConfigError(f"no valid start and target in {MAX_DRAWS} draws: {last}")

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        ep = self._draw(options or {})
        self.episode += 1
        # the controller's view: the config's params, the episode's start and target
        ctrl_raw = ep.to_dict()
        ctrl_raw["plant"]["params"] = {}
        self.episode_config = validate(ctrl_raw)
        self.plant_config = ep
        self.q_target = np.asarray(ep.qr(), float)
        self._system = make_system(self.episode_config)  # errors and tolerance, as a run's
        key = tuple(sorted(ep.plant_params.items()))
        if self._plant is None or key != self._plant_key:
            self._plant = mujoco_plant(ep, self.timing, B=0)  # one MjData
            self._plant_key = key
            if self._scene is not None:
                self._scene.close()
                self._scene = None
        q0 = np.asarray(ep.q0(), float)[None]
        self._plant.reset_to(q0, np.zeros((1, self.n_u)), np.array([ep.angular_momentum]))
        self._fit_camera = True
        obs = self._obs()
        return obs, self._info(obs, success=False)

    def _obs(self) -> np.ndarray:
        assert self._plant is not None
        _, q = self._plant.state()
        return np.concatenate([q[0], self._plant.qdot()[0], self.q_target]).astype(np.float64)

    def _info(self, obs: np.ndarray, *, success: bool) -> dict[str, Any]:
        assert self._plant is not None
        e = self._system.errors(obs[: self.n_q])
        return {
            "is_success": bool(success),
            "time": self.time,
            "theta_error": float(e[-1]),
            "joint_errors": e[:-1].copy(),
            "angular_momentum": float(self._plant.angular_momentum()[0]),
        }

    def base_share(self) -> float:
        """J_eff |theta_dot| now [kg m^2/s]: the angular momentum the base body alone carries
        about the centre of mass, the scale of ``info["angular_momentum"]`` (the denominator of
        the relative momentum drift of ``vcc-mj run``)."""
        if self._plant is None:
            raise RuntimeError("call reset() before base_share()")
        return float(self._plant.base_share()[0])

    @property
    def time(self) -> float:
        """Simulated time of the episode [s]."""
        return 0.0 if self._plant is None else self._plant.k * self.dt

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if self._plant is None:
            raise RuntimeError("call reset() before step()")
        u = np.asarray(action, float).reshape(1, self.n_u)
        if not np.all(np.isfinite(u)):
            raise ValueError(f"action {action!r}: joint speed set points must be finite")
        self._plant.set_points(u)
        warned = self._plant.advance(self._ids)
        obs = self._obs()
        e = np.abs(self._system.errors(obs[: self.n_q]))
        success = bool(self._at_target.within(e))
        failed = bool(warned) or not np.all(np.isfinite(obs))
        reward = -self.dt * float(e.sum()) if math.isfinite(float(e.sum())) else -1.0
        if success and not failed:
            reward += self.success_bonus
        info = self._info(obs, success=success and not failed)
        if failed:
            name = warned.get(0, "non-finite state")
            info["failure"] = f"mjWARN_{name}: {MUJOCO_WARNINGS.get(name, name)}"
            obs = np.nan_to_num(obs, nan=0.0, posinf=0.0, neginf=0.0)
        terminated = success or failed
        truncated = not terminated and self.time >= self.time_limit - 1e-9
        return obs, reward, terminated, truncated, info

    # ---- rendering -------------------------------------------------------------------------
    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            gym.logger.warn("render() without a render_mode: make the env with 'rgb_array'")
            return None
        if self._plant is None:
            raise RuntimeError("call reset() before render()")
        from ..render import RobotScene

        if self._scene is None:
            self._scene = RobotScene(self.plant_config, self.width, self.height)
            self._fit_camera = True
        _, q = self._plant.state()
        if self._fit_camera:
            # every orientation of the start and the target posture fits: the body turns
            turns = [
                (*p[:-1], p[-1] + k * math.pi / 4) for p in (q[0], self.q_target) for k in range(8)
            ]
            self._scene.fit(turns)
            self._fit_camera = False
        c = self._plant.com()[0]
        return self._scene.render(q[0], self.q_target, com=(float(c[0]), float(c[1]), 0.0))

    def close(self) -> None:
        if self._scene is not None:
            self._scene.close()
            self._scene = None


__all__ = ["MAX_DRAWS", "SETPOINT_FILTER", "TIMESTEP", "VCCEnv"]
