"""A Gymnasium environment of the hopping robot with a foot: hop after hop on a ground, with
the gait controller (:class:`vcc_mj.sim.gait.GaitRun`) as its reference policy.

The episode is one gait run of a ``gait:`` config (:mod:`vcc_mj.config.gait`; the registered
``vcc_mj/HoppingRobotGait-v0``: ``hopping_robot_gait`` on a rough ground drawn at every reset):
the hopper's MuJoCo scene, its contact-driven phases (touchdown and lift-off from the foot's
contact force, compression and thrust from the spring's rate) and its falls are the gait's own,
detected at every physics step. One step is one control period (1 ms, the gait's 1 kHz); the
action is the two velocity servos' set points, held for that period.

Observation (a flat ``Box`` of 22 float64, :data:`OBSERVATION`: name, unit, what it is) and
action (:data:`ACTION`) name the MJCF's joints, sensors and actuators
(``assets/robots/hopping_robot_foot/hopping_robot_foot.xml``).

Reward of a step, the sum of ``info["reward_terms"]``: ``alive`` = dt [s] on every step;
on the step of a touchdown, ``touchdown_attitude`` = -|theta - theta_cmd| [rad],
``touchdown_leg_angle`` = -|phi - phi_cmd| [rad] (phi = theta + psi, phi_cmd the gait's
foot-placement angle for the commanded speed), ``apex`` = -|apex - apex_cmd| / apex_cmd of the
flight just ended and ``speed`` = -|v - v_cmd| [m/s] of its forward speed; ``fall`` =
-:data:`FALL_PENALTY` on a fall. The episode terminates at a fall (``info["fell"]``, the gait's
message in ``info["failure"]``) or at the last hop's touchdown (``info["is_success"]``), and is
truncated at ``time_limit``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from ..config import Config, load_config
from ..errors import ConfigError
from ..gait_simulation import commands_of, gains_of
from ..sim.gait import TRAJECTORY_JOINTS, GaitOptions, GaitRun, Steps
from ..sim.status import Status

#: the observation's entries: (name, unit, what), in order
OBSERVATION: tuple[tuple[str, str, str], ...] = (
    ("base_x", "m", "slide base_x: the body's CG along the ground"),
    ("base_y", "m", "slide base_y: the body's CG height"),
    ("theta", "rad", "hinge theta: the body's attitude (0 upright)"),
    ("psi", "rad", "hinge psi: the waist"),
    ("l", "m", "slide l: the lower leg"),
    ("spring", "m", "slide spring: the foot spring (<= 0: compressed)"),
    ("base_x_dot", "m/s", "rate of base_x"),
    ("base_y_dot", "m/s", "rate of base_y"),
    ("theta_dot", "rad/s", "rate of theta"),
    ("psi_dot", "rad/s", "rate of psi"),
    ("l_dot", "m/s", "rate of l"),
    ("spring_dot", "m/s", "rate of spring"),
    ("com_x", "m", "sensor com: the centre of mass along the ground"),
    ("com_y", "m", "sensor com: its height"),
    ("com_vx", "m/s", "sensor com_vel: its horizontal speed"),
    ("com_vy", "m/s", "sensor com_vel: its vertical speed"),
    ("L_z", "kg m^2/s", "sensor angmom: the angular momentum about the centre of mass"),
    ("foot_force", "N", "the foot's normal contact force on the ground (0 in flight)"),
    ("phase", "", "0 flight, 1 compression, 2 thrust (from the contacts)"),
    ("apex_height_cmd", "m", "the hop's commanded apex of the centre of mass"),
    ("forward_speed_cmd", "m/s", "the hop's commanded forward speed"),
    ("body_attitude_cmd", "rad", "the hop's commanded theta at touchdown"),
)
#: the action's entries: (actuator, unit, what)
ACTION: tuple[tuple[str, str, str], ...] = (
    ("l_dot", "m/s", "velocity servo of slide l: the leg's rate set point (the thrust)"),
    ("psi_dot", "rad/s", "velocity servo of hinge psi: the waist's rate set point"),
)
#: the largest image of render() [px]: the scene's offscreen buffer (scene.xml's offwidth,
#: offheight)
MAX_SIZE = (1280, 960)
#: the reward's penalty for a fall
FALL_PENALTY = 10.0
#: what the registered environment changes in ``hopping_robot_gait``: 20 hops at a 3.6 m apex,
#: upright, 0 then 0.5 m/s, on a rough ground whose steps (+-5 cm) each reset draws
GAIT_OVERRIDES = (
    "gait.hops=20",
    "gait.apex_height=3.6",
    "gait.forward_speed=[0, 0, 0, 0, 0.5]",
    "gait.body_attitude=0",
    "gait.ground=rough",
)


class HoppingGaitEnv(gym.Env):
    """Hop the hopper with a foot hop after hop (see the module docstring).

    Parameters
    ----------
    config
        a ``gait:`` config (a file or a bundled name).
    overrides
        ``KEY=VALUE`` overrides of it (as ``vcc-mj run --set``).
    time_limit
        episode length [s] before truncation; None: the gait's own bound (20 s per hop).
    draw_ground
        on a rough ground, draw the steps' seed at every reset from ``self.np_random`` (False:
        the config's ``gait.seed``); ``reset(options={"ground_seed": k})`` fixes it.
    render_mode
        None or ``"rgb_array"``: :meth:`render` returns the scene now as a (height, width, 3)
        uint8 image, offscreen (EGL, no display needed), the camera beside the plane of
        motion following the centre of mass (as ``vcc-mj run --video``). ``"human"`` (a
        window) is refused: it needs a display, which the project's machines do not have.
    width, height
        image size of :meth:`render` [px], at most the scene's offscreen buffer (1280 x 960).

    Notes
    -----
    The robot starts at rest at the first hop's apex, the leg vertical (as ``vcc-mj run``).
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["rgb_array"], "render_fps": 1000}

    def __init__(
        self,
        config: str | Config = "hopping_robot_gait",
        *,
        overrides: Sequence[str] = (),
        time_limit: float | None = None,
        draw_ground: bool = True,
        render_mode: str | None = None,
        width: int = 640,
        height: int = 480,
    ) -> None:
        #: (model, a copy's data, renderer, camera) once render() has made them
        self._renderer: Any = None
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode = {render_mode!r}: allowed None or 'rgb_array' ('human' needs a "
                "window on a display; render 'rgb_array' frames, or `vcc-mj run --video`)"
            )
        if not (1 <= int(width) <= MAX_SIZE[0] and 1 <= int(height) <= MAX_SIZE[1]):
            raise ValueError(
                f"width, height = {width}, {height}: allowed 1 to {MAX_SIZE[0]} by 1 to "
                f"{MAX_SIZE[1]} [px] (the scene's offscreen buffer)"
            )
        cfg = (
            config.with_overrides(list(overrides))
            if isinstance(config, Config)
            else load_config(config, list(overrides))
        )
        if cfg.gait is None:
            raise ConfigError(
                f"config {cfg.scenario}: HoppingGaitEnv needs a gait: config (e.g. "
                "hopping_robot_gait)",
                fields=("gait",),
            )
        self.config = cfg
        self.draw_ground = bool(draw_ground)
        self.time_limit = None if time_limit is None else float(time_limit)
        self.observation_names = tuple(n for n, _, _ in OBSERVATION)
        self.action_names = tuple(n for n, _, _ in ACTION)
        self.run: GaitRun | None = None
        self.ground_seed: int | None = None
        probe = self._make_run(None)
        lo, hi = (probe.m.actuator_ctrlrange[probe.h.act[n]] for n in ("l_dot", "psi_dot"))
        self.action_space = spaces.Box(
            np.array([lo[0], hi[0]]), np.array([lo[1], hi[1]]), (2,), np.float64
        )
        self.observation_space = spaces.Box(-np.inf, np.inf, (len(OBSERVATION),), np.float64)
        self.dt = probe.dt_c
        self.render_mode = render_mode
        self.width, self.height = int(width), int(height)
        # one frame per step at real time (Gymnasium's convention)
        self.metadata = {**self.metadata, "render_fps": max(1, round(1.0 / self.dt))}

    def _make_run(self, ground_seed: int | None) -> GaitRun:
        g = self.config.gait
        steps = None
        if g["ground"] == "rough":
            seed = g["seed"] if ground_seed is None else int(ground_seed)
            steps = Steps(g["step_height"], seed)
        options = GaitOptions(
            gravity=float(g["gravity"]),
            gains=gains_of(self.config),
            params=self.config.params,
            steps=steps,
        )
        return GaitRun(commands_of(self.config), int(g["hops"]), options)

    # ---- episode ---------------------------------------------------------------------------
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        options = options or {}
        unknown = set(options) - {"ground_seed"}
        if unknown:
            raise ValueError(f"reset options: unknown keys {sorted(unknown)}; allowed ground_seed")
        ground = options.get("ground_seed")
        rough = self.config.gait["ground"] == "rough"
        if ground is None and rough and self.draw_ground:
            ground = int(self.np_random.integers(0, 2**31 - 1))
        self.ground_seed = ground if rough else None
        self.run = self._make_run(ground)
        self._landed = 0
        obs = self._obs()
        return obs, {"hop": 1, "time": 0.0, "ground_seed": self.ground_seed, "is_success": False}

    def _obs(self) -> np.ndarray:
        run = self.run
        assert run is not None
        d, h = run.d, run.h
        pos, vel = run.com()
        cmd = run.command
        return np.array(
            [
                *(float(d.qpos[h.qpos[n]]) for n in TRAJECTORY_JOINTS),
                *(float(d.qvel[h.dof[n]]) for n in TRAJECTORY_JOINTS),
                *(float(v) for v in pos),
                *(float(v) for v in vel),
                run.momentum(),
                run.force,
                float(run.phase),
                cmd.apex_height,
                cmd.forward_speed,
                cmd.body_attitude,
            ],
            dtype=np.float64,
        )

    @property
    def time(self) -> float:
        """Simulated time of the episode [s]."""
        return 0.0 if self.run is None else float(self.run.d.time)

    def reference_action(self) -> np.ndarray:
        """The gait controller's set points now (advances its memory: once per step)."""
        if self.run is None:
            raise RuntimeError("call reset() before reference_action()")
        return np.array(self.run.control(), dtype=np.float64)

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        run = self.run
        if run is None:
            raise RuntimeError("call reset() before step()")
        u = np.asarray(action, float).reshape(2)
        if not np.all(np.isfinite(u)):
            raise ValueError(f"action {action!r}: the servos' set points must be finite")
        run.advance(u)
        terms = {"alive": self.dt}
        info: dict[str, Any] = {"hop": run.hop + 1, "time": self.time}
        landed = sum(not math.isnan(r.t_touchdown) for r in run.records)
        if landed > self._landed:  # a touchdown in this step
            rec = next(r for r in reversed(run.records) if not math.isnan(r.t_touchdown))
            cmd = rec.command
            terms["touchdown_attitude"] = -abs(rec.theta_error)
            terms["touchdown_leg_angle"] = -abs(rec.leg_angle_error)
            terms["apex"] = -abs(rec.apex - cmd["apex_height"]) / cmd["apex_height"]
            terms["speed"] = -abs(rec.speed - cmd["forward_speed"])
            info["touchdown"] = {
                "hop": rec.hop,
                **{k: -v for k, v in terms.items() if k != "alive"},
            }
            self._landed = landed
        fell = run.done and run.status is Status.FAILED
        if fell:
            terms["fall"] = -FALL_PENALTY
            info["failure"] = run.message
        success = run.done and run.status is Status.CONVERGED
        info.update(
            {"is_success": success, "fell": fell, "phase": int(run.phase), "reward_terms": terms}
        )
        terminated = fell or success
        truncated = not terminated and (
            run.done or (self.time_limit is not None and self.time >= self.time_limit - 1e-9)
        )
        return self._obs(), float(sum(terms.values())), terminated, truncated, info

    # ---- rendering -------------------------------------------------------------------------
    def render(self) -> np.ndarray | None:
        """The scene now, (height, width, 3) uint8 (``render_mode="rgb_array"``), from a copy
        of the state: rendering does not change the episode.

        Raises
        ------
        RenderUnavailable
            no OpenGL backend.
        """
        if self.render_mode is None:
            gym.logger.warn("render() without a render_mode: make the env with 'rgb_array'")
            return None
        run = self.run
        if run is None:
            raise RuntimeError("call reset() before render()")
        import mujoco

        from ..gait_video import follow_camera
        from ..gl_backend import gl_note, prepare_rendering
        from ..render import RenderUnavailable

        if self._renderer is None or self._renderer[0] is not run.m:  # a new ground: a model
            self.close()
            prepare_rendering()
            if gl_note():
                raise RenderUnavailable(gl_note())
            try:
                renderer = mujoco.Renderer(run.m, self.height, self.width)
            except Exception as exc:  # no context: EGL missing
                raise RenderUnavailable(f"no OpenGL context: {exc}") from None
            cam = mujoco.MjvCamera()
            cam.type = mujoco.mjtCamera.mjCAMERA_FREE
            self._renderer = (run.m, mujoco.MjData(run.m), renderer, cam)
        m, d, renderer, cam = self._renderer
        d.qpos[:], d.qvel[:], d.time = run.d.qpos, run.d.qvel, run.d.time
        mujoco.mj_forward(m, d)
        follow_camera(cam, d)
        renderer.update_scene(d, camera=cam)
        return renderer.render().copy()

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer[2].close()
            self._renderer = None


class GaitPolicy:
    """The gait controller as the policy of a :class:`HoppingGaitEnv` (possibly wrapped):
    ``policy(obs) -> action``, the controller of ``vcc-mj run hopping_robot_gait`` cut open
    at the servos. It reads the environment's MuJoCo state (as the gait does) and keeps its
    memory there; call it once per step."""

    def __init__(self, env: gym.Env) -> None:
        base = env.unwrapped
        if not isinstance(base, HoppingGaitEnv):
            raise TypeError(f"GaitPolicy needs a HoppingGaitEnv, got {type(base).__name__}")
        self.env = base

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        return self.env.reference_action()


__all__ = [
    "ACTION",
    "FALL_PENALTY",
    "GAIT_OVERRIDES",
    "OBSERVATION",
    "GaitPolicy",
    "HoppingGaitEnv",
]
