"""The closed loop of a spatial free-floating robot (a free-joint base, attitude on SO(3)).

The planar loop (:mod:`vcc_mj.sim.supervisor`, :mod:`vcc_mj.sim.loop`, the MuJoCo plant) reads
a planar state -- joints and one body angle theta -- and switches VCC stages; a spatial robot's
state is a unit quaternion and its hinges, and its controller is the spatial planner
(:mod:`vcc_mj.core.spatial.planner`): plan on the reduced model, execute, measure the
attitude, re-plan until the geodesic error is within tolerance (``manoeuvre``). That loop
lives here, in one place, and shares with the planar runs:

* the statuses and reasons (:mod:`vcc_mj.sim.status`), and the one success definition
  :meth:`vcc_mj.sim.supervisor.Tolerance.within`, with the geodesic error as the last
  coordinate (the body's);
* the sensor (:class:`vcc_mj.sim.loop.GaussianSensor`) on the joints and, as a rotation
  vector of the same size, on the attitude;
* the one randomiser of plant-over-model ratios (:func:`vcc_mj.robots.parameter_factors`);
* the integrators by their config names (:mod:`vcc_mj.multibody.servo`), the MJCF loading;
* and through :mod:`vcc_mj.runner`, the output folder, the trajectory writers and
  metrics.json with the config, its hash and the provenance.

Each plan is executed on the plant along its timeline (:class:`SpeedProfile`: every segment
from rest to rest within ``planner.u_max`` and ``planner.accel``), at the control rate:

* ``mujoco``: the MJCF on its free joint, velocity servos of gain ``mujoco.kv`` commanded
  u = phi_ref_dot + k_p (phi_ref - phi) [rad/s], then ``planner.settle`` s held at the target
  joints; the attitude and joints are measured from MuJoCo (plus sensor noise);
* ``reduced``: the reduced model's own integration of the executed path (Magnus, about
  :data:`~vcc_mj.core.spatial.planner.CHECK_STEPS` steps per segment), the joints exactly on it.

:func:`servo_check` is the servos' stiffness kv h / I_eff against the step, its worst over the
postures a plan visits (and over the joint box), warned above :data:`STIFFNESS_WARN` of the
integrator's stability limit and refused above it (naming the joint and the posture).
"""

from __future__ import annotations

import math
import operator
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import mujoco
import numpy as np

from .. import robots
from ..core.spatial.connection import holonomy
from ..core.spatial.planner import CHECK_STEPS, Plan, SpatialPlanner
from ..core.spatial.rotations import geodesic, qexp, qlog, qmul
from ..errors import ConfigError
from ..multibody.mjcf import compile_spec, load_spec, resolve_path
from ..multibody.servo import INTEGRATORS
from ..multibody.spatial import load_spatial, servo_stiffness
from .loop import GaussianSensor
from .status import Reason, Status
from .supervisor import Tolerance

#: The largest kv h / I_eff at which the explicit integrators are stable on a velocity servo's
#: relaxation rate (the real-axis stability limits: RK4 2.785, Euler 2). The implicit ones
#: integrate the actuators' damping implicitly: no limit.
STABILITY_LIMIT = {"RK4": 2.785, "Euler": 2.0}
#: Warn above this fraction of the limit (the plant's inertia may be off the model's, and the
#: re-plans visit postures the first plan does not).
STIFFNESS_WARN = 0.5
#: Points per segment at which the postures of a plan are sampled for the stiffness check.
_POSTURES_PER_SEGMENT = 17
#: The joints faster than this many times the servos' set-point range mean a blow-up.
_UNSTABLE_FACTOR = 5.0


class PlantStop(Exception):
    """Stops a manoeuvre inside a plan's execution (time budget, a plant fault)."""

    def __init__(self, status: Status, reason: Reason, message: str) -> None:
        super().__init__(message)
        self.status, self.reason, self.message = status, reason, message


@dataclass(frozen=True)
class SpatialScenario:
    """A spatial config's numbers, as the loop reads them (units: :mod:`vcc_mj.config.spatial`)."""

    scenario: str
    system: str
    scene: str
    base: str
    actuated: tuple[str, ...]
    q0: np.ndarray
    phi0: np.ndarray
    q_target: np.ndarray
    phi_target: np.ndarray
    planner: dict[str, Any]
    T: float
    output_dt: float
    mujoco: dict[str, Any]
    spread: float
    plant_seed: int
    noise_std: float
    noise_seed: int
    tolerance: Tolerance

    @classmethod
    def of(cls, cfg: Any) -> SpatialScenario:
        """From a validated spatial :class:`~vcc_mj.config.Config`."""
        robot = robots.get(cfg.system)
        fb = robot.free_base
        if fb is None:
            raise ConfigError(f"system = {cfg.system!r}: not a spatial robot", fields=["system"])
        r = cfg.raw
        joints = fb.actuated
        return cls(
            scenario=cfg.scenario,
            system=cfg.system,
            scene=str(robot.scene_path()),
            base=fb.joint,
            actuated=joints,
            q0=np.asarray(r["initial"]["attitude"], float),
            phi0=np.array([r["initial"][j] for j in joints], float),
            q_target=np.asarray(r["target"]["attitude"], float),
            phi_target=np.array([r["target"][j] for j in joints], float),
            planner=dict(r["planner"]),
            T=float(r["simulation"]["T"]),
            output_dt=float(r["simulation"]["output_dt"]),
            mujoco=dict(r["mujoco"]),
            spread=float(r["plant"]["spread"]),
            plant_seed=int(r["plant"]["seed"]),
            noise_std=float(r["sensors"]["noise_std"]),
            noise_seed=int(r["sensors"]["seed"]),
            tolerance=Tolerance(
                theta=float(r["tolerance"]["attitude"]), joints=float(r["tolerance"]["joints"])
            ),
        )

    def planner_of(self, smap: Any) -> SpatialPlanner:
        p = self.planner
        return SpatialPlanner(smap, margin=p["margin"], library=p["library"], seed=p["seed"])

    def servo_check(self, model: mujoco.MjModel, srobot: Any, plan: Plan) -> ServoCheck:
        """:func:`servo_check` of ``plan`` on ``model`` at this config's servos (``mujoco.kv``,
        ``mujoco.timestep``, ``mujoco.integrator``) from its start joints ``phi0``: the one
        place the run and ``vcc-mj check`` read those settings for it."""
        m = self.mujoco
        return servo_check(
            model,
            srobot,
            plan,
            float(m["kv"]),
            float(m["timestep"]),
            str(m["integrator"]),
            self.phi0,
        )


# ---- the servos' stiffness against the step ---------------------------------------------------
@dataclass(frozen=True)
class ServoCheck:
    """kv h / I_eff over a plan's postures and over the joint box.

    Attributes
    ----------
    ratio, joint, posture, inertia
        the worst kv h / I_eff [-] over the postures the plan visits, the joint with the
        largest share of that softest mode, the posture [rad] and I_eff there [kg m^2].
    box_ratio, box_posture
        the same over a grid of the whole joint box (re-plans may go anywhere in it).
    limit
        the integrator's stability limit (None: an implicit integrator, no limit).
    warnings
        one line per condition, naming the joint and the posture.
    """

    ratio: float
    joint: str
    posture: tuple[float, ...]
    inertia: float
    box_ratio: float
    box_posture: tuple[float, ...]
    limit: float | None
    kv: float
    timestep: float
    integrator: str
    warnings: tuple[str, ...] = ()

    def refusal(self) -> ConfigError | None:
        """The error a run above the stability limit is refused with (None if below)."""
        if self.limit is None or self.ratio <= self.limit:
            return None
        kv_max = self.limit * self.inertia / self.timestep
        return ConfigError(
            f"mujoco.kv = {self.kv:g} N m s/rad at mujoco.timestep = {self.timestep:g} s: the "
            f"velocity servos' stiffness kv h / I_eff = {self.ratio:.3g} exceeds "
            f"{self.integrator}'s stability limit {self.limit:g} at the posture "
            f"{_posture(self.posture)} the run visits (its start or its first plan; I_eff = "
            f"{self.inertia:.3g} kg m^2, the softest mode, mostly {self.joint}); the servos "
            "would blow up there. Allowed: kv "
            f"<= {kv_max:.4g} at this timestep, or a smaller mujoco.timestep, or an implicit "
            "mujoco.integrator",
            fields=("mujoco.kv", "mujoco.timestep"),
        )


def _posture(phi: tuple[float, ...]) -> str:
    return "(" + ", ".join(f"{v:.3f}" for v in phi) + ") rad"


def plan_postures(plan: Plan, points: int = _POSTURES_PER_SEGMENT) -> np.ndarray:
    """The joint postures (k, n) [rad] along every segment of ``plan``."""
    s = np.linspace(0.0, 1.0, points)
    return np.concatenate([np.asarray(seg(s)[0]) for seg in plan.segments], axis=0)


def servo_check(
    model: mujoco.MjModel,
    srobot: Any,
    plan: Plan,
    kv: float,
    timestep: float,
    integrator: str,
    start: np.ndarray | None = None,
) -> ServoCheck:
    """The servos' stiffness against the step over ``plan``'s postures and the plant's
    ``start`` posture (the plan starts inside the planner's margin, the robot where it is)
    (see :class:`ServoCheck`), with its warnings: above :data:`STIFFNESS_WARN` of the limit
    there, and above the limit anywhere in the joint box (its limits and centre: the softest
    postures are at the limits)."""
    postures = plan_postures(plan)
    if start is not None:
        postures = np.concatenate([np.asarray(start, float)[None], postures])
    on_plan = servo_stiffness(model, srobot, kv, timestep, postures=postures)
    box = servo_stiffness(model, srobot, kv, timestep, points=3)
    limit = STABILITY_LIMIT.get(integrator)
    warnings = []
    if limit is not None and STIFFNESS_WARN * limit < on_plan.ratio <= limit:
        warnings.append(
            f"servo stiffness kv h / I_eff = {on_plan.ratio:.3g} at the posture "
            f"{_posture(on_plan.posture)} (mostly {on_plan.joint}) is above "
            f"{STIFFNESS_WARN:g} x {integrator}'s stability limit {limit:g}: little margin "
            "for a plant heavier or lighter than the model; lower mujoco.kv or mujoco.timestep"
        )
    if limit is not None and on_plan.ratio <= limit < box.ratio:
        warnings.append(
            f"servo stiffness kv h / I_eff = {box.ratio:.3g} exceeds {integrator}'s stability "
            f"limit {limit:g} at the posture {_posture(box.posture)} of the joint box (mostly "
            f"{box.joint}), which this plan does not visit but a re-plan may"
        )
    return ServoCheck(
        on_plan.ratio,
        on_plan.joint,
        on_plan.posture,
        on_plan.inertia,
        box.ratio,
        box.posture,
        limit,
        kv,
        timestep,
        integrator,
        tuple(warnings),
    )


# ---- the plants ---------------------------------------------------------------------------------
class _Recorder:
    """Samples of a run (every ``output_dt``, rounded to control instants) and its
    statistics.

    The rows (:func:`_columns`' order) are filled in place in a buffer that doubles when full;
    the geodesic error column is computed from the rows' quaternions in one batch when the
    table is read (:meth:`table`), not per sample."""

    def __init__(self, n: int) -> None:
        self.n = n
        self.buf = np.empty((256, 13 + 3 * n))
        self.size = 0
        self.max_speed = 0.0
        self.max_L = 0.0

    def row(self) -> np.ndarray:
        """The next row (a view into the buffer) for the caller to fill."""
        if self.size == len(self.buf):
            self.buf = np.concatenate([self.buf, np.empty_like(self.buf)])
        self.size += 1
        return self.buf[self.size - 1]

    def add(self, t, q, phi, dphi, omega, ctrl, L, plan) -> None:
        self.row()[:] = np.concatenate([[t], q, phi, dphi, omega, ctrl, L, [np.nan, plan]])

    def table(self, q_target: np.ndarray) -> np.ndarray:
        """The samples (rows, columns), their geodesic error from ``q_target`` filled in."""
        data = self.buf[: self.size].copy()
        data[:, -2] = geodesic(data[:, 1:5], q_target)
        return data


class _Plant:
    """What both plants share: the timeline of a plan, the budget, the sensor, the record."""

    model_name = ""

    def __init__(self, sc: SpatialScenario, smap: Any, progress: Callable | None) -> None:
        self.sc, self.smap, self.progress = sc, smap, progress
        # called after the physics of every control instant (the live viewer): None here
        self.watch: Callable[[float], None] | None = None
        self.dt = 1.0 / float(sc.mujoco["control_rate"])
        self.every = max(1, round(sc.output_dt / self.dt))
        self.t = 0.0
        self.k = 0
        self.plans = 0
        self.rec = _Recorder(len(sc.actuated))
        self.joint_sensor = GaussianSensor(sc.noise_std, sc.noise_seed)
        self.attitude_sensor = GaussianSensor(sc.noise_std, sc.noise_seed + 1)
        self.q = np.asarray(sc.q0, float)
        self.phi = np.asarray(sc.phi0, float)

    def measured(self) -> tuple[np.ndarray, np.ndarray]:
        """The attitude and joints as the sensors read them: the attitude turned by a
        rotation vector of Gaussian components (std ``sensors.noise_std`` rad each)."""
        q, phi = self.true_state()
        if self.sc.noise_std == 0:
            return q, phi
        dq = qexp(self.attitude_sensor(np.zeros(3)))
        return qmul(q, dq), self.joint_sensor(phi)

    def true_state(self) -> tuple[np.ndarray, np.ndarray]:
        return self.q.copy(), self.phi.copy()

    def sample_start(self) -> None:
        """The sample at t = 0 (at rest, zero momentum)."""
        n = len(self.sc.actuated)
        q, phi = self.true_state()
        self.rec.add(0.0, q, phi, np.zeros(n), np.zeros(3), np.zeros(n), np.zeros(3), 0)

    def _tick(self) -> None:
        self.k += 1
        self.t = self.k * self.dt
        if self.t > self.sc.T + 1e-9:
            raise PlantStop(
                Status.NOT_CONVERGED,
                Reason.RUN_ENDED,
                f"the manoeuvre reached simulation.T = {self.sc.T:g} s before the attitude was "
                f"within tolerance (plan {self.plans})",
            )
        if self.progress is not None and self.k % 100 == 0:
            self.progress(self.t)
        if self.watch is not None:
            self.watch(self.t)

    def __call__(self, q: np.ndarray, plan: Plan) -> tuple[np.ndarray, np.ndarray]:
        self.plans += 1
        self.execute(plan)
        return self.measured()


class ReducedPlant(_Plant):
    """The reduced model: the joints follow the plan exactly, the attitude is the Magnus
    integration of the executed path between control instants."""

    model_name = "reduced"

    def execute(self, plan: Plan) -> None:
        n = len(self.sc.actuated)
        timing = plan.profiles(self.sc.planner["u_max"], self.sc.planner["accel"])
        for seg, prof in zip(plan.segments, timing, strict=True):
            steps = max(1, int(np.ceil(prof.duration / self.dt)))
            # the control instants that are samples, and the segment's end
            ks = np.arange(1, steps + 1)
            due = ks[((self.k + ks) % self.every == 0) | (ks == steps)]
            at = [prof.at(min(i * self.dt, prof.duration)) for i in due]
            s = np.array([0.0] + [a[0] for a in at])
            # the rotation between consecutive instants, as one batch of sub-paths
            k = max(2, int(np.ceil(CHECK_STEPS * float(np.max(np.diff(s))))))
            turns = holonomy(self.smap, _SubPath(seg, s[:-1], s[1:]), k)
            phis, dphis = seg(s[1:])
            rates = dphis * np.array([a[1] for a in at])[:, None]
            omegas = (self.smap.connection(phis) @ rates[..., None])[..., 0]
            j = 0
            for i in ks:
                self._tick()
                if i == due[j]:
                    self.q = qmul(self.q, turns[j])
                    self.phi = phis[j]
                    if self.k % self.every == 0:
                        self._sample(rates[j], omegas[j])
                    j += 1
        for _ in range(round(self.sc.planner["settle"] / self.dt)):
            self._tick()
            if self.k % self.every == 0:
                self._sample(np.zeros(n), np.zeros(3))

    def _sample(self, rate: np.ndarray, omega: np.ndarray) -> None:
        self.rec.max_speed = max(self.rec.max_speed, float(np.max(np.abs(rate))))
        self.rec.add(self.t, self.q, self.phi, rate, omega, rate, np.zeros(3), self.plans)


@dataclass(frozen=True)
class _SubPath:
    """The parts s in [a_k, b_k] (K,) of a joint path, each re-parametrised on [0, 1]: a
    batch of K paths."""

    path: Any
    a: np.ndarray
    b: np.ndarray

    def __call__(self, s):
        """(phi, dphi/ds) (len(s), K, n) of the K sub-paths [a_k, b_k]."""
        a, b = np.asarray(self.a, float), np.asarray(self.b, float)
        phi, dphi = self.path(a + (b - a) * np.asarray(s, float)[:, None])
        return phi, dphi * (b - a)[:, None]


class MujocoPlant(_Plant):
    """The MJCF on its free joint, its velocity servos tracking the plan's timeline."""

    model_name = "mujoco"

    def __init__(self, sc: SpatialScenario, smap: Any, progress: Callable | None) -> None:
        super().__init__(sc, smap, progress)
        self.model = plant_model(sc)
        m = self.model
        self.data = mujoco.MjData(m)
        jb = m.joint(sc.base)
        self.qa = int(jb.qposadr[0])
        self.va = int(jb.dofadr[0])
        self.jq = np.array([int(m.joint(j).qposadr[0]) for j in sc.actuated])
        self.jv = np.array([int(m.joint(j).dofadr[0]) for j in sc.actuated])
        self.sensor = robots.get(sc.system).free_base.momentum_sensor
        #: MuJoCo's warning counters, a view (no accessor call per instant)
        self.warnings = self.data.warning.number
        #: where the momentum sensor's three values are in sensordata
        self.L_adr = int(m.sensor_adr[m.sensor(self.sensor).id])
        self.u_range = float(np.max(np.abs(m.actuator_ctrlrange)))
        d = self.data
        d.qpos[self.qa + 3 : self.qa + 7] = sc.q0
        d.qpos[self.jq] = sc.phi0
        mujoco.mj_forward(m, d)
        self.sub = round(self.dt / m.opt.timestep)
        self.kp = float(sc.planner["k_p"])
        # what every control instant reads and writes, fixed here: a hinge block contiguous
        # in qpos / qvel is a slice (a view, no copy per read); the per-instant checks read
        # the few numbers they need as Python floats (one tolist, then scalar arithmetic:
        # cheaper than a numpy call per check on arrays of ten)
        self._phi = _contiguous(self.jq)
        self._dphi = _contiguous(self.jv)
        self._ctrl = d.ctrl
        self._take_q = operator.itemgetter(*(int(i) for i in self.jq))
        self._take_v = operator.itemgetter(*(int(i) for i in self.jv))
        self._speed_limit = _UNSTABLE_FACTOR * self.u_range

    def true_state(self) -> tuple[np.ndarray, np.ndarray]:
        d = self.data
        return d.qpos[self.qa + 3 : self.qa + 7].copy(), d.qpos[self.jq].copy()

    def reset_to(self, q: np.ndarray, phi: np.ndarray) -> None:
        """At rest at the attitude q and the joints phi, t = 0, the record cleared."""
        d, m = self.data, self.model
        mujoco.mj_resetData(m, d)
        d.qpos[self.qa + 3 : self.qa + 7] = q
        d.qpos[self.jq] = phi
        mujoco.mj_forward(m, d)
        self.t, self.k, self.plans = 0.0, 0, 0
        self.rec = _Recorder(len(self.sc.actuated))

    def joint_speeds(self) -> np.ndarray:
        """The hinges' speeds [rad/s]."""
        return self.data.qvel[self.jv].copy()

    def _track(self, phi_ref: list[float], dphi_ref: list[float]) -> None:
        # u = dphi_ref + k_p (phi_ref - phi), in float64 as numpy would (the same operations)
        kp = self.kp
        phi = self._take_q(self.data.qpos.tolist())
        self._ctrl[:] = [v + kp * (r - x) for r, v, x in zip(phi_ref, dphi_ref, phi, strict=True)]
        self._advance()

    def command(self, u: np.ndarray) -> None:
        """The servos' set points u (n,) [rad/s] (clamped to their ctrlrange by MuJoCo) for
        one control period, with the plant's fault checks and its record.

        Every instant pays for these besides the physics, so they are few numpy calls on
        views fixed at construction (the hinges' qvel, the momentum sensor's slice).

        Raises
        ------
        PlantStop
            on a non-finite state, a MuJoCo warning, a blow-up, or past ``simulation.T``.
        """
        self._ctrl[:] = u
        self._advance()

    def _advance(self) -> None:
        """One control period at the set points in ``ctrl``: the physics, the checks, the
        record (:meth:`command`)."""
        d = self.data
        mujoco.mj_step(self.model, d, nstep=self.sub)
        self._tick()
        qvel = d.qvel.tolist()
        # a sum is finite only if every term is (a NaN or an infinity propagates)
        if not math.isfinite(sum(d.qpos.tolist()) + sum(qvel)):
            raise PlantStop(
                Status.FAILED,
                Reason.NON_FINITE,
                f"MuJoCo's state is not finite at t = {self.t:g} s",
            )
        speed = max(map(abs, self._take_v(qvel)))
        if speed > self._speed_limit:
            raise PlantStop(
                Status.FAILED,
                Reason.UNSTABLE,
                f"a joint moves at {speed:.3g} rad/s at t = {self.t:g} s, {_UNSTABLE_FACTOR:g} "
                f"times the servos' set-point range {self.u_range:g} rad/s: the servos are "
                "numerically unstable (mujoco.kv h / I_eff too large)",
            )
        rec = self.rec
        a = self.L_adr
        Lx, Ly, Lz = d.sensordata[a : a + 3].tolist()
        L2 = Lx * Lx + Ly * Ly + Lz * Lz
        if L2 > rec.max_L * rec.max_L:
            rec.max_L = L2**0.5
        if speed > rec.max_speed:
            rec.max_speed = speed
        if any(self.warnings.tolist()):
            names = [mujoco.mjtWarning(i).name for i, w in enumerate(self.warnings) if w]
            raise PlantStop(
                Status.FAILED,
                Reason.MUJOCO_WARNING,
                f"MuJoCo warned ({', '.join(names)}) at t = {self.t:g} s",
            )
        if self.k % self.every == 0:
            n, qa, va = len(self.jq), self.qa, self.va
            r = rec.row()
            r[0] = self.t
            r[1:5] = d.qpos[qa + 3 : qa + 7]
            r[5 : 5 + n] = d.qpos[self._phi]
            r[5 + n : 5 + 2 * n] = d.qvel[self._dphi]
            r[5 + 2 * n : 8 + 2 * n] = d.qvel[va + 3 : va + 6]
            r[8 + 2 * n : 8 + 3 * n] = self._ctrl
            r[8 + 3 * n : 11 + 3 * n] = d.sensordata[a : a + 3]
            r[12 + 3 * n] = self.plans

    def execute(self, plan: Plan) -> None:
        timing = plan.profiles(self.sc.planner["u_max"], self.sc.planner["accel"])
        for seg, prof in zip(plan.segments, timing, strict=True):
            # the set points of every control instant of the segment, in one pass
            sk, sdot = prof.timeline(np.arange(self.dt, prof.duration + self.dt / 2, self.dt))
            phi, dphi = seg(sk)
            dphi = dphi * sdot[:, None]
            for phi_k, dphi_k in zip(phi.tolist(), dphi.tolist(), strict=True):
                self._track(phi_k, dphi_k)
        end = np.asarray(plan.segments[-1].end, float).tolist()
        rest = [0.0] * len(end)
        for _ in range(round(self.sc.planner["settle"] / self.dt)):
            self._track(end, rest)


def _contiguous(index: np.ndarray) -> slice | np.ndarray:
    """``index`` as a slice if it is a run of consecutive integers (indexing by it is then a
    view), else itself."""
    i = np.asarray(index, int)
    if len(i) and np.array_equal(i, np.arange(i[0], i[0] + len(i))):
        return slice(int(i[0]), int(i[0]) + len(i))
    return i


#: names of the randomised quantities of each body: its mass and principal inertias
_BODY_FIELDS = ("mass", "inertia_x", "inertia_y", "inertia_z")


def plant_model(sc: SpatialScenario) -> mujoco.MjModel:
    """The MJCF with the config's physics settings (timestep, integrator, the servos' kv) and,
    with ``plant.spread`` > 0, every robot body's mass and principal inertias times the ratios
    of :func:`vcc_mj.robots.parameter_factors` (seeded by ``plant.seed``)."""
    path = resolve_path(sc.scene)
    spec = load_spec(path)
    spec.option.timestep = float(sc.mujoco["timestep"])
    spec.option.integrator = INTEGRATORS[sc.mujoco["integrator"]]
    for act in spec.actuators:
        lo_hi = np.array(act.ctrlrange, float)
        act.set_to_velocity(kv=float(sc.mujoco["kv"]))
        act.ctrlrange = lo_hi
    model = compile_spec(spec, path)
    if sc.spread > 0:
        bodies = [model.body(b).name for b in range(1, model.nbody)]
        names = [f"{b}.{f}" for b in bodies for f in _BODY_FIELDS]
        rng = np.random.default_rng(sc.plant_seed)
        ratio = robots.parameter_factors(names, rng, sc.spread, 1)
        for i, b in enumerate(bodies, start=1):
            model.body_mass[i] *= ratio[f"{b}.mass"][0]
            for a, f in enumerate(_BODY_FIELDS[1:]):
                model.body_inertia[i, a] *= ratio[f"{b}.{f}"][0]
        d = mujoco.MjData(model)
        mujoco.mj_setConst(model, d)
    return model


# ---- the result ---------------------------------------------------------------------------------
@dataclass
class SpatialResult:
    """A spatial run: its trajectory columns and its metrics (the runner writes both as for a
    planar run: :func:`vcc_mj.runner.write_outputs`)."""

    scenario: str
    model: str
    system: str
    coordinates: tuple[str, ...]
    t: np.ndarray
    data: np.ndarray
    names: tuple[str, ...]
    unit_of: dict[str, str]
    status: str
    reason: str | None
    message: str | None
    info: dict[str, Any] = field(default_factory=dict)
    wall_time_s: float = float("nan")

    def columns(self) -> dict[str, np.ndarray]:
        return {n: self.data[:, i] for i, n in enumerate(self.names)}

    def units(self) -> dict[str, str]:
        return dict(self.unit_of)

    def write_csv(self, path: Any) -> Any:
        """trajectory.csv, in the planar runs' format (a header of ``name [unit]``)."""
        from ..result import SimulationResult

        return SimulationResult.write_csv(self, path)  # type: ignore[arg-type]

    def metrics(self) -> dict[str, Any]:
        out = {
            "scenario": self.scenario,
            "model": self.model,
            "system": self.system,
            "status": str(self.status),
            "reason": None if self.reason is None else str(self.reason),
            "message": self.message,
            "final_time": float(self.t[-1]) if len(self.t) else 0.0,
        }
        out.update(self.info)
        out["wall_time_s"] = self.wall_time_s
        return out


def _columns(joints: tuple[str, ...]) -> tuple[tuple[str, ...], dict[str, str]]:
    names = ["time", "q_w", "q_x", "q_y", "q_z", *joints]
    names += [f"qdot_{j}" for j in joints] + ["omega_x", "omega_y", "omega_z"]
    names += [f"ctrl_{j}_dot" for j in joints] + ["L_x", "L_y", "L_z", "geodesic_error", "plan"]
    units = {n: "" for n in names}
    units |= {"time": "s", "geodesic_error": "rad"}
    units |= {j: "rad" for j in joints}
    units |= {f"qdot_{j}": "rad/s" for j in joints} | {f"ctrl_{j}_dot": "rad/s" for j in joints}
    units |= {f"omega_{a}": "rad/s" for a in "xyz"} | {f"L_{a}": "kg m^2/s" for a in "xyz"}
    return tuple(names), units


def axis_angle(q: np.ndarray) -> dict[str, Any]:
    """``{axis: [x, y, z], angle: a}`` of a unit quaternion (angle in [0, pi] [rad]; the axis
    is (1, 0, 0) for the identity)."""
    v = qlog(q)
    a = float(np.linalg.norm(v))
    axis = v / a if a > 0 else np.array([1.0, 0.0, 0.0])
    return {"axis": [float(x) for x in axis], "angle": a}


def simulate_spatial(
    cfg: Any,
    model: str,
    *,
    progress: Callable[[float], None] | None = None,
    first: Plan | None = None,
    watch: Callable[[Any], Callable[[float], None]] | None = None,
) -> SpatialResult:
    """One manoeuvre of a spatial config on ``model`` (``"reduced"`` or ``"mujoco"``):
    planned, executed, measured and re-planned (``planner.max_plans`` plans at most).

    The status is :attr:`Status.CONVERGED` only if the true final state (not the sensors'
    reading) has its geodesic error within ``tolerance.attitude`` and every joint within
    ``tolerance.joints`` (:meth:`Tolerance.within`). ``first``: the first plan, if the
    caller has made it already (the same planner on the same config makes the same plan).
    ``watch``: on ``mujoco``, called once with the :class:`MujocoPlant` before the manoeuvre
    starts (its ``model`` and ``data``), and what it returns is called with the time [s] after
    the physics of every control instant (:func:`vcc_mj.viewer.view_spatial`); raising
    ``KeyboardInterrupt`` there ends the run ``interrupted``.

    Raises
    ------
    ConfigError
        on the MuJoCo model, if the servos' stiffness over the first plan's postures exceeds
        the integrator's stability limit (:func:`servo_check`).
    """
    wall = time.perf_counter()
    sc = SpatialScenario.of(cfg)
    _, srobot, smap = load_spatial(sc.scene, sc.base, sc.actuated)
    planner = sc.planner_of(smap)
    if first is None:
        first = planner.plan(sc.q0, sc.phi0, sc.q_target, sc.phi_target)
    check = None
    if model == "mujoco":
        plant: _Plant = MujocoPlant(sc, smap, progress)
        if first is not None:
            check = sc.servo_check(plant.model, srobot, first)
            refused = check.refusal()
            if refused is not None:
                raise refused
        if watch is not None:
            plant.watch = watch(plant)
    else:
        if watch is not None:
            raise ValueError("watch: the reduced model has no MuJoCo data to watch")
        plant = ReducedPlant(sc, smap, progress)
    p = sc.planner
    status, reason, message = Status.NOT_CONVERGED, None, None
    out = None
    plant.sample_start()
    try:
        out = planner.manoeuvre(
            sc.q0,
            sc.phi0,
            sc.q_target,
            sc.phi_target,
            u_max=p["u_max"],
            tol=sc.tolerance.theta,
            accel=p["accel"],
            max_plans=p["max_plans"],
            plant=plant,
            first=first,
        )
    except PlantStop as stop:
        status, reason, message = stop.status, stop.reason, stop.message
    except KeyboardInterrupt as exc:
        from ..errors import interruption_name

        status, reason = Status.INTERRUPTED, Reason.INTERRUPTED
        message = f"interrupted by {interruption_name(exc)} at t = {plant.t:g} s"
    q, phi = plant.true_state()
    err_att = float(geodesic(q, sc.q_target))
    err_joints = phi - sc.phi_target
    within = bool(sc.tolerance.within(np.concatenate([err_joints, [err_att]])))
    if status is Status.NOT_CONVERGED and reason is None:
        if within:
            status = Status.CONVERGED
        elif out is not None and not out.plans:
            reason, message = Reason.STALLED, f"no plan: {out.reason}"
        elif out is not None and out.error <= sc.tolerance.theta:
            # the measurement said within tolerance: the sensors' noise hid the true error
            reason = Reason.STALLED
            message = (
                f"the measured attitude was {out.error:.3g} rad from the target, within "
                f"tolerance.attitude = {sc.tolerance.theta:g}, the true one is {err_att:.3g} "
                "rad (sensor noise): no further plan was made"
            )
        else:
            reason = Reason.CYCLES_EXHAUSTED
            message = (
                f"planner.max_plans = {p['max_plans']} plans and still {err_att:.3g} rad "
                "from the target attitude"
            )
    if status is Status.CONVERGED:
        reason, message = None, None
    if status is Status.NOT_CONVERGED and within:  # stopped on time, yet at the target
        status, reason, message = Status.CONVERGED, None, None
    names, units = _columns(sc.actuated)
    data = plant.rec.table(sc.q_target)
    # the drift's scale: the base's share of the momentum |I_lock omega| at its largest over
    # the samples (a smooth quantity: the model evaluated on them in one batch)
    n = len(sc.actuated)
    if len(data):
        inertia, _ = smap.inertia_and_coupling(data[:, 5 : 5 + n])
        omega = data[:, 5 + 2 * n : 8 + 2 * n]
        share = float(np.max(np.linalg.norm((inertia @ omega[..., None])[..., 0], axis=-1)))
    else:
        share = 0.0
    drift = plant.rec.max_L / share if share > 0 else None
    info: dict[str, Any] = {
        "final_state": {j: float(v) for j, v in zip(sc.actuated, phi, strict=True)},
        "target_state": {j: float(v) for j, v in zip(sc.actuated, sc.phi_target, strict=True)},
        "final_error": {j: float(v) for j, v in zip(sc.actuated, err_joints, strict=True)},
        "geodesic_error": err_att,
        "joint_error": float(np.max(np.abs(err_joints))),
        "final_quaternion": [float(x) for x in q],
        "final_axis_angle": axis_angle(q),
        "target_quaternion": [float(x) for x in sc.q_target],
        "initial_quaternion": [float(x) for x in sc.q0],
        "rotation_angle": float(geodesic(sc.q0, sc.q_target)),
        "tolerance": {"attitude": sc.tolerance.theta, "joints": sc.tolerance.joints},
        "manoeuvre_time": plant.t,
        "plans": plant.plans,
        "errors_after_plans": [] if out is None else [float(e) for e in out.errors],
        "max_joint_speed": plant.rec.max_speed,
        "relative_momentum_drift": drift if model == "mujoco" else None,
        "max_abs_angular_momentum": plant.rec.max_L if model == "mujoco" else None,
        "servo_stiffness": None
        if check is None
        else {
            "ratio": check.ratio,
            "joint": check.joint,
            "posture": list(check.posture),
            "box_ratio": check.box_ratio,
            "limit": check.limit,
            "warnings": list(check.warnings),
        },
        "integrator": sc.mujoco["integrator"] if model == "mujoco" else "magnus4",
        "timestep": sc.mujoco["timestep"] if model == "mujoco" else None,
        "kv": sc.mujoco["kv"] if model == "mujoco" else None,
        "events": [],
    }
    return SpatialResult(
        scenario=sc.scenario,
        model=model,
        system=sc.system,
        coordinates=sc.actuated,
        t=data[:, 0] if len(data) else np.zeros(0),
        data=data,
        names=names,
        unit_of=units,
        status=status,
        reason=reason,
        message=message,
        info=info,
        wall_time_s=time.perf_counter() - wall,
    )


# ---- the diagnosis (vcc-mj check) ----------------------------------------------------------------
@dataclass
class SpatialDiagnosis:
    """What ``vcc-mj check`` prints for a spatial config: the plan and the servo check."""

    scenario: str
    lines_: list[str]
    warnings: list[str]
    prediction: dict[str, Any] = field(default_factory=dict)
    predicted_run: Any = None

    @property
    def predicted_to_converge(self) -> bool | None:
        if not self.prediction:
            return None
        return self.prediction["status"] == "converged"

    def lines(self) -> list[str]:
        return list(self.lines_)


def diagnose_spatial(cfg: Any, *, predict: bool = False) -> SpatialDiagnosis:
    """The first plan on the reduced model and the servos' stiffness over its postures
    (:func:`servo_check`); with ``predict`` the whole manoeuvre on the reduced model.

    Raises
    ------
    ConfigError
        if the servos' stiffness exceeds the integrator's stability limit on the plan.
    """
    sc = SpatialScenario.of(cfg)
    _, srobot, smap = load_spatial(sc.scene, sc.base, sc.actuated)
    planner = sc.planner_of(smap)
    plan = planner.plan(sc.q0, sc.phi0, sc.q_target, sc.phi_target)
    lines = [
        f"{sc.scenario}: spatial robot {sc.system}, {len(sc.actuated)} hinges "
        f"({', '.join(sc.actuated)}), rotation {float(geodesic(sc.q0, sc.q_target)):.4f} rad "
        "from the start attitude to the target",
    ]
    warnings: list[str] = []
    if plan is None:
        warnings.append("the planner found no first plan (no library loop converged)")
        return SpatialDiagnosis(sc.scenario, lines, warnings)
    p = sc.planner
    lines.append(
        f"first plan: {len(plan.segments)} segments ({plan.loops} loops), residual "
        f"{plan.residual:.2g} rad on the model, {plan.duration(p['u_max'], p['accel']):.1f} s "
        f"at planner.u_max = {p['u_max']:g} rad/s, planner.accel = {p['accel']:g} rad/s^2"
    )
    check = sc.servo_check(plant_model(sc), srobot, plan)
    limit = "no limit (implicit)" if check.limit is None else f"limit {check.limit:g}"
    lines.append(
        f"servo stiffness kv h / I_eff: {check.ratio:.3g} worst on the plan at "
        f"{_posture(check.posture)} (mostly {check.joint}, I_eff = {check.inertia:.3g} kg m^2), "
        f"{check.box_ratio:.3g} worst over the joint box; {check.integrator} {limit}"
    )
    refused = check.refusal()
    if refused is not None:
        raise refused
    warnings += list(check.warnings)
    d = SpatialDiagnosis(sc.scenario, lines, warnings)
    if predict:
        res = simulate_spatial(cfg, "reduced", first=plan)
        m = res.metrics()
        d.prediction = {"status": m["status"], "geodesic_error": m["geodesic_error"]}
        d.lines_.append(
            f"predicted by the reduced model: {m['status']}, geodesic error "
            f"{m['geodesic_error']:.3g} rad after {m['plans']} plan(s), "
            f"{m['manoeuvre_time']:.1f} s"
        )
    return d


__all__ = [
    "STABILITY_LIMIT",
    "STIFFNESS_WARN",
    "MujocoPlant",
    "PlantStop",
    "ReducedPlant",
    "ServoCheck",
    "SpatialDiagnosis",
    "SpatialResult",
    "SpatialScenario",
    "axis_angle",
    "diagnose_spatial",
    "plan_postures",
    "plant_model",
    "servo_check",
    "simulate_spatial",
]
