"""Run a config: one closed loop (:func:`vcc_mj.sim.loop.run`) for every model and batch size.

Each entry point reads the config once (:mod:`vcc_mj.scenario`), builds the runs, a supervisor
and a plant, closes the loop and returns one data object:

=========================  ==============================================  ===================
entry point                plant                                           result
=========================  ==============================================  ===================
simulate_reduced           reduced model, DOP853 + root finding (1 run)    SimulationResult
simulate_batch_reduced     reduced model, vectorised RK4 (B runs)          BatchResult
simulate_mujoco            MuJoCo on MjData (1 run)                        SimulationResult
simulate_batch_mujoco      MuJoCo on mujoco.batch (B runs)                 BatchResult
=========================  ==============================================  ===================

A single MuJoCo run and a MuJoCo batch of one differ only in the stepping backend; every line of
supervision, control and measurement is shared.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from . import robots
from .config import Config
from .core.schedules import DepartureFirst
from .core.stages import Segment
from .core.systems.base import per_run
from .errors import ConfigError
from .result import SimulationResult
from .scenario import batch_size, guard_limits, make_runs, plant_system
from .sim.loop import PROGRESS_EVERY, GaussianSensor, Recorder, run
from .sim.plants.reduced import DT, MAX_DQ, MIN_DT, ReferencePlant, RK4Plant
from .sim.rest import REST_TOL, Settling
from .sim.results import BatchResult
from .sim.supervisor import Runs, Supervisor, Tolerance


def _outcome(sup: Supervisor, i: int = 0) -> dict[str, Any]:
    status, reason, message = sup.outcome(i)
    return {
        "status": status,
        "reason": reason,
        "message": message,
        "events": sup.events[i],
        "switch_times": sup.switch_times[i],
    }


def _starts(
    cfg: Config,
    q0: ArrayLike | None,
    params: Mapping[str, ArrayLike] | None,
    gains: Mapping[str, ArrayLike] | None,
    schedules: Sequence[Mapping[str, Any]] | None,
    plant_params: Mapping[str, ArrayLike] | None,
) -> ArrayLike | None:
    """q0 of a batch whose size only the plant's parameters may give (mismatch draws)."""
    if q0 is not None or not plant_params:
        return q0
    B = batch_size(None, {**(params or {}), **plant_params}, gains, schedules)
    return np.tile(np.asarray(cfg.q0(), float), (B, 1))


def _refuse_noise(cfg: Config, model: str) -> None:
    noise = cfg.sections.sensors.noise_std
    if noise > 0:
        raise ConfigError(
            f"sensors.noise_std = {noise:g} on the {model} model: the reduced "
            "model's controller acts in continuous time, where noisy readings have no meaning; "
            "use --model mujoco (a controller sampled at mujoco.control_rate) or noise_std = 0",
            fields=("sensors.noise_std",),
        )


def _plans(runs: Runs) -> dict[str, Any]:
    """``plans`` of a global schedule's run (each finished plan: when it ended, its family,
    its legs as (joint index, value) moves, the model's rotation and the error then), for the
    joint-path figure and the reader; nothing for the other schedules."""
    log = getattr(runs.schedules[0], "log", None)
    if not log or "plan" not in log[0]:
        return {}
    return {"plans": [dict(entry) for entry in log]}


def _mjcf_info(cfg: Config) -> dict[str, Any]:
    """For ``system: mjcf``: the SHA-256 of each MJCF file of the robot (the physics is the
    file's, so the config's hash alone does not say which robot ran)."""
    if not robots.get(cfg.system).from_mjcf:
        return {}
    from .multibody.mjcf import file_digests

    return {"mjcf_files": file_digests(cfg)}


def sensor(cfg: Config, B: int) -> GaussianSensor | None:
    """The readings the controller gets: the state plus ``sensors.noise_std`` Gaussian noise."""
    sens = cfg.sections.sensors
    return GaussianSensor(sens.noise_std, sens.seed) if sens.noise_std > 0 else None


def supervisor(cfg: Config, runs: Runs, model: str, *, u_cap: float | None = None) -> Supervisor:
    """The supervisor of ``runs`` with the config's guard limits and tolerances."""
    tol = cfg.sections.tolerance
    return Supervisor(runs, guard_limits(cfg, model, u_cap=u_cap), Tolerance(tol.theta, tol.joints))


@dataclass
class Assembly:
    """One run put together from its config, ready for :func:`vcc_mj.sim.loop.run`: the runs
    (controller, schedule, target), their supervisor and the plant. Every single run -- the
    ``simulate_*`` functions, the live viewer, the studies that read a schedule's log -- is
    assembled here, so that none of them builds a run another way (angular momentum, plant
    parameters and guard limits included)."""

    runs: Runs
    sup: Supervisor
    plant: Any
    timing: Any = None  # MuJoCo's control and physics steps (:func:`mujoco_timing`)


def _parts(a: Assembly) -> tuple[Runs, Supervisor, Any, Any]:
    return a.runs, a.sup, a.plant, a.timing


def assemble_reduced(
    cfg: Config, *, rtol: float | None = None, atol: float | None = None
) -> Assembly:
    """One run on the reduced model's reference integrator (DOP853 at the config's ``rtol``,
    ``atol`` unless given), from the plant's parameters and angular momentum."""
    sim = cfg.sections.simulation
    runs = make_runs(cfg)
    plant = ReferencePlant(
        plant_system(cfg),
        runs.T,
        rtol=sim.rtol if rtol is None else rtol,
        atol=sim.atol if atol is None else atol,
        L0=cfg.angular_momentum,
    )
    return Assembly(runs, supervisor(cfg, runs, "reduced"), plant)


def assemble_mujoco(cfg: Config) -> Assembly:
    """One run on the MuJoCo model on ``MjData``."""
    timing = mujoco_timing(cfg)
    runs = make_runs(cfg)
    return Assembly(runs, supervisor(cfg, runs, "mujoco"), mujoco_plant(cfg, timing, B=0), timing)


# ---- reduced model -------------------------------------------------------------------------------
#: metrics.json ``mechanics`` of a reduced-model run: it has no torques to report
NO_TORQUE = (
    "the reduced model takes the joint speeds as its inputs (q_dot = u): it has no joint "
    "torques and no mechanical work; --model mujoco reports them"
)


def simulate_reduced(
    cfg: Config,
    *,
    rtol: float | None = None,
    atol: float | None = None,
    progress: Callable[[float], None] | None = None,
    progress_every: float = 0.1,
) -> SimulationResult:
    """One run of the config's scenario on its reduced model (DOP853, the reference).

    Parameters
    ----------
    cfg
        validated scenario.
    rtol, atol
        override the config's ODE tolerances (``simulation.rtol``/``atol``).
    progress
        called with the simulated time [s] every ``progress_every`` seconds of it (0: after
        every accepted step).

    Returns
    -------
    SimulationResult
        ``status`` ``ok``; or ``failed`` with the partial trajectory and a ``reason``
        (``singular_P2``, ``non_finite``, ``integration_failed``); or ``interrupted`` (Ctrl-C,
        SIGTERM) with the trajectory up to the last accepted step. ``info["guards"]`` holds the
        guards' diagnostics (P2 margins, the side of the start, would-be saturation of MuJoCo's
        servos ``mujoco.u_max``, counted at the accepted steps).
    """
    wall = time.perf_counter()
    sim = cfg.sections.simulation
    rtol = sim.rtol if rtol is None else rtol
    atol = sim.atol if atol is None else atol
    _refuse_noise(cfg, "reduced")
    runs, sup, plant, _ = _parts(assemble_reduced(cfg, rtol=rtol, atol=atol))
    run(plant, sup, progress=progress, progress_every=progress_every)
    ts, qs, us, stages = plant.trajectory(sup, sim.output_dt)
    info: dict[str, Any] = {
        "rtol": rtol,
        "atol": atol,
        "ode_method": "DOP853",
        "tolerance": cfg.tolerance,
        **_mjcf_info(cfg),
        "guards": sup.guard_summary(0),
        "mechanics": {"joint_torque": None, "mechanical_work": None, "note": NO_TORQUE},
        **_plans(runs),
    }
    out = _outcome(sup)
    schedule = runs.schedules[0]
    if isinstance(schedule, DepartureFirst) and schedule.H_ref is not None:
        info["departure_H_ref"] = schedule.H_ref
        out["events"] = [{"kind": "departure", "t": 0.0, "H_ref": schedule.H_ref}, *out["events"]]
    res = SimulationResult.from_states(
        runs.controller,
        scenario=cfg.scenario,
        model="reduced",
        t=ts,
        q=qs,
        u=us,
        stage=stages,
        info=info,
        **out,
    )
    res.wall_time_s = time.perf_counter() - wall
    return res


def simulate_batch_reduced(
    cfg: Config,
    q0: ArrayLike | None = None,
    params: Mapping[str, ArrayLike] | None = None,
    gains: Mapping[str, ArrayLike] | None = None,
    schedules: Sequence[Mapping[str, Any]] | None = None,
    *,
    dt: float = DT,
    max_dq: float = MAX_DQ,
    min_dt: float = MIN_DT,
    u_cap: float = 1e6,
    max_steps: int | None = None,
    stop_when_converged: tuple[float, float] | None = None,
    plant_params: Mapping[str, ArrayLike] | None = None,
    progress: Callable[[float], None] | None = None,
    recorder: Recorder | None = None,
    rest_tol: float | None = REST_TOL,
    compiled: bool | None = None,
) -> BatchResult:
    """B closed-loop runs of ``cfg`` on its reduced model, vectorised RK4.

    Parameters
    ----------
    cfg
        the scenario (schedule, gains, parameters, target, ``simulation.T``).
    q0, params, gains, schedules
        what varies over the batch (:func:`vcc_mj.scenario.make_runs`).
    dt, max_dq, min_dt, max_steps
        the RK4 plant's step control (:class:`vcc_mj.sim.plants.reduced.RK4Plant`).
    u_cap
        a run whose input exceeds this is stopped as diverged (e.g. lambda2 < lambda1, P1): the
        steps it would need (``max_dq / |u|``) would hold up the whole batch.
    stop_when_converged
        ``(theta_tol, joint_tol)``: stop a run once it holds the final stage with the body angle
        within theta_tol and the joints within joint_tol (its time is ``converged_time``).
    plant_params
        per-run parameters of the simulated robot only (model mismatch: the controller keeps
        ``params``), each a scalar or shape (B,).
    progress
        called with the simulated time [s] of the slowest run still going (progress bars).
    recorder
        sees every run at every step (:class:`vcc_mj.sim.loop.Recorder`), e.g. to integrate
        path length and input energy.
    rest_tol
        a run at rest in its final segment -- no coordinate can move by more than this
        [rad or m] before T -- leaves the batch at its state (:mod:`vcc_mj.sim.rest`); None:
        every run is stepped to T.
    compiled
        step the batch on the compiled RK4 (:mod:`vcc_mj.sim.plants.compiled`, the same
        numbers at compiled speed): None where it covers the batch (``info["plant"]`` says
        which plant ran and, if not the compiled one, why), False never, True or a
        ConfigError.
    """
    wall = time.perf_counter()
    runs, sup, system = _reduced_batch(cfg, q0, params, gains, schedules, plant_params, u_cap)
    settling = Settling(runs.B, rest_tol)
    plant = _reduced_plant(
        compiled, runs, sup, system, recorder, stop_when_converged, settling, dt=dt,
        max_dq=max_dq, min_dt=min_dt, max_steps=max_steps,
        report_every=None if progress is None else PROGRESS_EVERY,
    )  # fmt: skip
    run(
        plant,
        sup,
        recorder=recorder,
        stop_when_converged=stop_when_converged,
        progress=progress,
        settling=settling,
    )
    wall = time.perf_counter() - wall
    t, q = plant.state()
    sim_seconds = float(np.sum(np.where(np.isnan(settling.rest_time), t, settling.rest_time)))
    info = {
        "model": "reduced",
        **plant.info(),
        "batch_size": runs.B,
        "wall_time_s": wall,
        "simulated_seconds": sim_seconds,
        "runs_per_wall_second": runs.B / wall if wall > 0 else math.nan,
        "simulated_seconds_per_wall_second": sim_seconds / wall if wall > 0 else math.nan,
        "left_at_rest": int(np.sum(np.isfinite(settling.rest_time))),
        "plant": type(plant).__name__,
        **({"not_compiled": plant.why_not} if hasattr(plant, "why_not") else {}),
    }
    res = BatchResult.from_supervisor(sup, q, t, info)
    res.rest_time = settling.rest_time
    return res


def _reduced_batch(
    cfg: Config,
    q0: ArrayLike | None,
    params: Mapping[str, ArrayLike] | None,
    gains: Mapping[str, ArrayLike] | None,
    schedules: Sequence[Mapping[str, Any]] | None,
    plant_params: Mapping[str, ArrayLike] | None,
    u_cap: float,
) -> tuple[Runs, Supervisor, Any]:
    """The runs, supervisor and simulated system of a reduced batch."""
    _refuse_noise(cfg, "reduced")
    q0 = _starts(cfg, q0, params, gains, schedules, plant_params)
    runs = make_runs(cfg, q0, params, gains, schedules)
    mismatch = {**per_run(params, runs.B), **per_run(plant_params, runs.B)}
    sup = supervisor(cfg, runs, "reduced", u_cap=u_cap)
    system = (
        plant_system(cfg, mismatch)
        if cfg.plant["params"] or plant_params
        else runs.controller.system
    )
    return runs, sup, system


def compiled_reason(
    cfg: Config,
    q0: ArrayLike | None = None,
    params: Mapping[str, ArrayLike] | None = None,
    gains: Mapping[str, ArrayLike] | None = None,
    schedules: Sequence[Mapping[str, Any]] | None = None,
) -> str | None:
    """None if :func:`simulate_batch_reduced` of these arguments (its defaults otherwise) runs
    on the compiled plant, else why not (``info["not_compiled"]`` of the batch); nothing is
    simulated."""
    from .sim.plants import compiled as comp

    runs, sup, system = _reduced_batch(cfg, q0, params, gains, schedules, None, 1e6)
    return comp.covers(runs, sup, system)


def _reduced_plant(
    compiled: bool | None,
    runs: Runs,
    sup: Supervisor,
    system: Any,
    recorder: Recorder | None,
    stop_when_converged: tuple[float, float] | None,
    settling: Settling,
    **steps: Any,
) -> Any:
    """The compiled plant where it covers the batch and is wanted, else RK4Plant (with the
    reason in ``why_not``)."""
    from .sim.plants import compiled as comp

    why = (
        "compiled = False"
        if compiled is False
        else comp.covers(runs, sup, system, recorder=recorder)
    )
    if why is None and stop_when_converged is not None:
        why = "stop_when_converged stops runs at every step"
    report_every = steps.pop("report_every", None)
    if why is None:
        return comp.CompiledPlant(
            system, runs.B, runs.T, settling=settling, report_every=report_every, **steps
        )
    if compiled:
        raise ConfigError(f"the compiled reduced batch does not cover this batch: {why}")
    plant = RK4Plant(system, runs.B, runs.T, L0=runs.L0, **steps)
    plant.why_not = why
    return plant


# ---- MuJoCo --------------------------------------------------------------------------------------
def mujoco_timing(cfg: Config, T: float | None = None):
    """Control and physics clocks of a config; the control period must be a whole number of
    physics steps."""
    from .sim.plants.mujoco import Timing

    mj = cfg.sections.mujoco
    ratio = 1.0 / (mj.control_rate * mj.timestep)
    n = round(ratio)
    if n < 1 or abs(ratio - n) > 1e-6 * ratio:
        raise ConfigError(
            f"mujoco.control_rate = {mj.control_rate:g} Hz and mujoco.timestep = "
            f"{mj.timestep:g} s: the control period 1/control_rate must be a whole number of "
            f"physics steps (now {ratio:.6g}); allowed e.g. control_rate = "
            f"{1 / (max(n, 1) * mj.timestep):g} Hz"
        )
    dt_ctrl = n * mj.timestep
    T = cfg.sections.simulation.T if T is None else float(T)
    return Timing(substeps=n, dt_ctrl=dt_ctrl, n_ctrl=max(1, round(T / dt_ctrl)))


class _MujocoRecorder:
    """Samples of one MuJoCo run every ``every`` control instants (and where it stops), kept
    as rows of plain floats and handed out as named columns (:meth:`columns`)."""

    def __init__(self, every: int) -> None:
        self.every = every
        self.rows: list[tuple[float, ...]] = []
        #: the name of each value of a row (set at the first row, from the system and plant)
        self.names: tuple[str, ...] = ()

    def _row(self, sup: Supervisor, plant: Any, i: int, u: np.ndarray, stage: int) -> None:
        if not self.names:
            q_names = tuple(f"q_{c}" for c in sup.coordinates)
            u_names = tuple(f"u_{c}" for c in sup.inputs_names)
            readouts = plant.sample_names(sup.coordinates, sup.inputs_names)
            self.names = ("t", *q_names, *u_names, "stage", *readouts)
        t, q = plant.state()
        row = (float(t[i]), *q[i].tolist(), *np.asarray(u, float).tolist(), stage)
        self.rows.append(row + plant.sample_of(i))  # read-outs on floats, not one array each

    def columns(self) -> dict[str, np.ndarray]:
        """Every recorded value by name: ``t``, ``q_<coordinate>``, ``u_<input>``, ``stage``
        and the plant's read-outs (:meth:`MujocoPlant.sample_names`), each shape (samples,)."""
        arr = np.array(self.rows, float).reshape(len(self.rows), len(self.names))
        return {name: arr[:, k] for k, name in enumerate(self.names)}

    def switched(self, sup: Supervisor, plant: Any, changes: list[tuple[int, Segment]]) -> None:
        _, q = plant.state()
        for i, old in changes:
            self._row(sup, plant, i, sup.segment_input(i, q[i], old), int(old.stage))

    def sample(
        self, sup: Supervisor, plant: Any, idx: np.ndarray, u: np.ndarray, last: np.ndarray
    ) -> None:
        if plant.k % self.every == 0:
            rows = idx
        elif True in last.tolist():  # runs that stop here, between two sampling instants
            rows = idx[last]
        else:
            return
        for i in rows:
            self._row(sup, plant, i, u[i], int(sup.stage[i]))


def mujoco_plant(
    cfg: Config,
    timing: Any,
    *,
    B: int = 1,
    params: Mapping[str, np.ndarray] | None = None,
    nthread: int = 1,
) -> Any:
    """The MuJoCo plant of ``cfg``: ``B = 0`` one run on MjData; ``B >= 1`` runs on
    ``mujoco.batch`` (per-run ``params`` through
    :func:`vcc_mj.multibody.params.apply_batch_params`)."""
    from .multibody.model import RobotHandles, build_model
    from .sim.plants.mujoco import MujocoPlant

    model = build_model(cfg)
    h = RobotHandles.for_config(model, cfg)
    batch = None
    if B > 0:
        from mujoco.batch import Batch

        from .multibody.params import apply_batch_params

        batch = Batch(model, B, nthread=nthread)
        if params:
            pi = cfg.sections.mujoco.point_inertia
            apply_batch_params(batch, cfg.system, params, cfg.plant_params, pi)
    vx, v0 = cfg.takeoff_velocity  # a hop: lands flight.duration s later
    mj = cfg.sections.mujoco
    return MujocoPlant(
        model,
        h,
        max(B, 1),
        timing,
        u_max=mj.u_max,
        batch=batch,
        takeoff_speed=v0,
        forward_speed=vx,
        feedforward=mj.feedforward,
    )


def _mujoco_info(cfg: Config, plant: Any) -> dict[str, Any]:
    mj = cfg.sections.mujoco
    return {
        "integrator": mj.integrator,
        "timestep": mj.timestep,
        "kv": mj.kv,
        "u_max": mj.u_max,
        "point_inertia": mj.point_inertia,
        "control_rate": mj.control_rate,
        "substeps": plant.timing.substeps,
    }


def simulate_mujoco(
    cfg: Config, *, progress: Callable[[float], None] | None = None
) -> SimulationResult:
    """One run of the config's scenario on the multibody model.

    Parameters
    ----------
    cfg
        validated scenario of the hopping or the space robot.
    progress
        called with the simulated time [s] about every 0.1 s of it (progress bars).

    Returns
    -------
    SimulationResult
        ``model = "mujoco"``, sampled every ``simulation.output_dt`` (rounded to control
        instants); extra columns ``L_z`` (angular momentum about the CG [kg m^2/s]), ``com_x``,
        ``com_y`` [m], ``base_share`` (J_eff |theta_dot|), ``qdot_<coordinate>`` (MuJoCo's joint
        speeds), ``ctrl_<input>`` (the servo set points after the ctrlrange clamp), ``tau_<joint>``
        and ``work_<joint>`` (joint torque and work, :mod:`vcc_mj.sim.plants.work`). ``info``
        holds max_abs_angular_momentum, relative_momentum_drift, com_drift, integrator, timestep,
        kv, control_rate, saturation_count, ``mechanics`` (work, peak torques, the energy
        balance) and the rest. On failure the partial result has
        ``status = "failed"`` and a ``reason``.
    """
    wall = time.perf_counter()
    runs, sup, plant, timing = _parts(assemble_mujoco(cfg))
    work = plant.meter_work()  # joint torques and work on every physics step
    rec = _MujocoRecorder(max(1, round(cfg.sections.simulation.output_dt / timing.dt_ctrl)))
    run(
        plant,
        sup,
        recorder=rec,
        measure=plant.measure,
        sensor=sensor(cfg, 1),
        progress=progress,
    )
    cols = rec.columns()
    system = runs.controller.system
    readouts = plant.sample_names(tuple(system.coordinates), tuple(system.inputs))
    extra = {name: cols[name] for name in readouts}
    com_y, t_rec = cols["com_y"], cols["t"]
    L_max, share_max = float(plant.L_max[0]), float(plant.share_max[0])
    info = {
        "max_abs_angular_momentum": L_max,
        "peak_base_angular_momentum": share_max,
        "relative_momentum_drift": L_max / share_max if share_max > 0 else math.nan,
        "com_drift": float(plant.com_drift[0]),
        **_mujoco_info(cfg, plant),
        "physics_steps": plant.k * timing.substeps,
        "saturation_count": int(sup.n_saturated[0]),
        "saturation_count_per_input": sup.saturated_per_input_of(0),
        "tolerance": cfg.tolerance,
        **_mjcf_info(cfg),
        "guards": sup.guard_summary(0),
        "mechanics": work.info(tuple(system.coordinates[:-1]), plant.torque_units()),
        **_plans(runs),
    }
    if cfg.flight is not None:  # a hop: where the centre of mass is at the end (touchdown)
        info["flight"] = {
            **cfg.flight,
            "takeoff_speed": plant.takeoff_speed,
            "com_height_final": float(com_y[-1] - com_y[0]),
            "com_height_max": float(np.max(com_y - com_y[0])),
            "t_final": float(t_rec[-1]),
        }
    res = SimulationResult.from_states(
        runs.controller,
        scenario=cfg.scenario,
        model="mujoco",
        t=t_rec,
        q=np.stack([cols[f"q_{c}"] for c in system.coordinates], axis=-1),
        u=np.stack([cols[f"u_{c}"] for c in system.inputs], axis=-1),
        stage=cols["stage"].astype(int),
        extra=extra,
        info=info,
        **_outcome(sup),
    )
    res.wall_time_s = time.perf_counter() - wall
    return res


def simulate_batch_mujoco(
    cfg: Config,
    q0: ArrayLike | None = None,
    params: Mapping[str, ArrayLike] | None = None,
    gains: Mapping[str, ArrayLike] | None = None,
    schedules: Sequence[Mapping[str, Any]] | None = None,
    *,
    nthread: int = 0,
    stop_when_converged: tuple[float, float] | None = None,
    T: float | None = None,
    plant_params: Mapping[str, ArrayLike] | None = None,
    progress: Callable[[float], None] | None = None,
    recorder: Recorder | None = None,
    rest_tol: float | None = REST_TOL,
) -> BatchResult:
    """B closed-loop runs of ``cfg`` on its MuJoCo model (``mujoco.batch``).

    Parameters
    ----------
    cfg
        the scenario (hopping or space robot).
    q0, params, gains, schedules
        what varies over the batch (:func:`vcc_mj.scenario.make_runs`); parameters reach each
        run's model fields through :func:`vcc_mj.multibody.params.apply_batch_params`.
    nthread
        threads of the batch (0: all CPUs).
    stop_when_converged
        ``(theta_tol, joint_tol)``: stop stepping a run once it holds the final stage with the
        body angle and the joints within these tolerances (``converged_time``).
    T
        length of the runs [s] (default ``simulation.T``).
    plant_params
        per-run parameters of the simulated robot only (model mismatch: the controller keeps
        ``params``), each a scalar or shape (B,).
    progress
        called with the simulated time [s] of the slowest run still going (progress bars).
    recorder
        sees every run at every control instant (:class:`vcc_mj.sim.loop.Recorder`).
    rest_tol
        a run at rest in its final segment (inputs and every velocity, ``qvel``, that move
        nothing by more than this [rad or m] before T) stops stepping
        (:mod:`vcc_mj.sim.rest`); None: every run is stepped to T.

    Returns
    -------
    BatchResult
        with ``extra``: ``relative_momentum_drift`` (max |L_z| / max J_eff |theta_dot|),
        ``max_abs_angular_momentum``, ``peak_joint_speed`` (max |q1_dot| of the actuated
        joints, from ``qvel``) and ``com_drift`` -- the read-outs of a single run, for each run.
    """
    wall = time.perf_counter()
    q0 = _starts(cfg, q0, params, gains, schedules, plant_params)
    runs = make_runs(cfg, q0, params, gains, schedules, T=T)
    timing = mujoco_timing(cfg, runs.T)
    sup = supervisor(cfg, runs, "mujoco")
    # a batch of one is stepped on mujoco.batch too: the batch API has one backend
    model_params = {**per_run(params, runs.B), **per_run(plant_params, runs.B)}
    plant = mujoco_plant(cfg, timing, B=runs.B, params=model_params, nthread=nthread)
    settling = Settling(runs.B, rest_tol)
    run(
        plant,
        sup,
        recorder=recorder,
        measure=plant.measure,
        sensor=sensor(cfg, runs.B),
        stop_when_converged=stop_when_converged,
        progress=progress,
        settling=settling,
    )
    wall = time.perf_counter() - wall
    _, q = plant.state()
    rested = np.isfinite(settling.rest_time)
    sim_seconds = float(np.sum(np.where(rested, settling.rest_time, plant.t_final)))
    info: dict[str, Any] = {
        "model": "mujoco",
        "batch_size": runs.B,
        **_mujoco_info(cfg, plant),
        **plant.info(),
        "physics_steps_per_run": timing.n_ctrl * timing.substeps,
        "wall_time_s": wall,
        "simulated_seconds": sim_seconds,
        "runs_per_wall_second": runs.B / wall,
        "simulated_seconds_per_wall_second": sim_seconds / wall,
        "left_at_rest": int(np.sum(rested)),
    }
    res = BatchResult.from_supervisor(sup, q, plant.t_final, info)
    res.rest_time = settling.rest_time
    with np.errstate(all="ignore"):
        res.extra = {
            "relative_momentum_drift": np.where(
                plant.share_max > 0, plant.L_max / plant.share_max, np.nan
            ),
            "max_abs_angular_momentum": plant.L_max.copy(),
            "peak_joint_speed": plant.joint_speed_max.copy(),
            "com_drift": plant.com_drift.copy(),
        }
    return res


def bare_batch_stepping(
    cfg: Config, nsim: int, *, nthread: int = 0, T: float | None = None
) -> dict[str, float]:
    """Wall time of stepping the same batch for the same simulated time with no controller
    (:func:`vcc_mj.sim.plants.mujoco.bare_stepping`)."""
    from .multibody.model import build_model
    from .sim.plants.mujoco import bare_stepping

    return bare_stepping(build_model(cfg), nsim, mujoco_timing(cfg, T), nthread=nthread)


__all__ = [
    "bare_batch_stepping",
    "compiled_reason",
    "mujoco_plant",
    "mujoco_timing",
    "simulate_batch_mujoco",
    "simulate_batch_reduced",
    "simulate_mujoco",
    "simulate_reduced",
]
