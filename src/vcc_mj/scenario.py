"""The edge between a validated config and the pure core: typed values from a :class:`Config`.

This is the one place that reads a config to build what the simulators run: the reduced system,
the controller, one schedule per run, the guards' limits and the MuJoCo clocks. A batch is the
same scenario with some initial states, parameters, gains or schedule keys varied per run.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from . import robots
from .config import Config
from .core.baselines import BaselineSpec, make_baseline
from .core.control import Gains, VCCController
from .core.reorient import JointController
from .core.schedule_factory import make_schedule
from .core.schedules import Schedule, ScheduleSpec
from .core.systems.base import ReducedSystem, per_run
from .errors import ConfigError
from .sim.supervisor import GuardLimits, Runs

#: A MuJoCo joint moving faster than this many times u_max between two checks is an instability.
JUMP_FACTOR = 2.0

_SPEC_FIELDS = {f.name for f in dataclasses.fields(ScheduleSpec)}


def make_system(cfg: Config, params: Mapping[str, Any] | None = None) -> ReducedSystem:
    """The reduced model of a config (parameters overridden by ``params``), with its VCC
    design for the config's target."""
    robot = robots.get(cfg.system)
    if robot.from_mjcf:
        system = _mjcf_system(cfg, params)
    else:
        system = robot.reduced_system({**cfg.params, **(params or {})}, cfg.qr())
    return system.with_whole_turns(cfg.whole_turns)


def _mjcf_system(cfg: Config, params: Mapping[str, Any] | None) -> ReducedSystem:
    """The reduced model derived from the config's MJCF file (its physics has no parameters)."""
    if params:
        raise ConfigError(
            f"system: mjcf has no parameters to vary ({', '.join(params)}): the physics is the "
            "MJCF file's; vary initial states, gains or schedules instead",
            fields=[f"params.{k}" for k in params],
        )
    from .multibody.reduce import mjcf_system  # MuJoCo, only for such configs

    return mjcf_system(cfg)


def plant_system(cfg: Config, params: Mapping[str, Any] | None = None) -> ReducedSystem:
    """The reduced model of the simulated robot: ``plant.params`` on top of ``params`` (and of
    the per-run ``params``), which the controller does not know."""
    robot = robots.get(cfg.system)
    if robot.from_mjcf:  # plant faults of an MJCF robot are MuJoCo's (plant: joint_damping)
        return _mjcf_system(cfg, params)
    try:
        return robot.reduced_system({**cfg.plant_params, **(params or {})}, cfg.qr())
    except ConfigError as exc:
        raise ConfigError(f"plant.params {cfg.plant['params']}: {exc}", fields=exc.fields) from None


def schedule_spec(schedule: Mapping[str, Any]) -> ScheduleSpec:
    """The typed schedule of a config's ``schedule:`` section (``u_limit`` belongs to the
    controller)."""
    values = {k: v for k, v in schedule.items() if k in _SPEC_FIELDS}
    for key in ("max_cycles", "max_turns"):
        if key in values:
            values[key] = int(values[key])
    return ScheduleSpec(**values)


def guard_limits(cfg: Config, model: str, *, u_cap: float | None = None) -> GuardLimits:
    """Thresholds of the guards for a config on ``model`` (``reduced`` or ``mujoco``).

    The reduced model has no actuator limit: its saturation count says where MuJoCo's servos
    (``mujoco.u_max``) would saturate. On MuJoCo the actuated joints may not move faster than
    ``JUMP_FACTOR * mujoco.u_max`` between two checks.
    """
    sch, sim, mj = cfg.schedule, cfg.sections.simulation, cfg.sections.mujoco
    u_max = mj.u_max if robots.get(cfg.system).has_multibody else None
    jump = JUMP_FACTOR * mj.u_max if model == "mujoco" else None
    return GuardLimits(
        singular_threshold=sim.singular_threshold,
        H_tol=float(sch["H_tol"]),
        F_tol=float(sch["F_tol"]),
        u_max=u_max,
        joint_speed_limit=jump,
        u_cap=u_cap,
    )


def batch_size(
    q0: ArrayLike | None,
    params: Mapping[str, ArrayLike] | None,
    gains: Mapping[str, ArrayLike] | None,
    schedules: Sequence[Mapping[str, Any]] | None = None,
) -> int:
    """B from whichever of q0 (B, n_q), params or gains ((B,) arrays), schedules is given."""
    sizes = set()
    if q0 is not None:
        sizes.add(np.atleast_2d(np.asarray(q0, float)).shape[0])
    if schedules is not None:
        sizes.add(len(schedules))
    for d in (params or {}), (gains or {}):
        for v in d.values():
            if np.ndim(v):
                sizes.add(len(np.asarray(v)))
    if len(sizes) > 1:
        raise ValueError(f"inconsistent batch sizes {sorted(sizes)}")
    return sizes.pop() if sizes else 1


def make_runs(
    cfg: Config,
    q0: ArrayLike | None = None,
    params: Mapping[str, ArrayLike] | None = None,
    gains: Mapping[str, ArrayLike] | None = None,
    schedules: Sequence[Mapping[str, Any]] | None = None,
    *,
    T: float | None = None,
) -> Runs:
    """B runs of ``cfg``: what varies is given per run, the rest is the config's.

    Parameters
    ----------
    cfg
        the scenario.
    q0
        initial states (B, n_q); None: the config's.
    params, gains
        per-run values of some parameters / gains, each a scalar or shape (B,).
    schedules
        per-run overrides of the config's ``schedule`` section (e.g. ``[{"Ts": 0.1}, ...]``);
        ``u_limit`` must be the same for every run.
    T
        length of the runs [s] (default ``simulation.T``).
    """
    B = batch_size(q0, params, gains, schedules)
    T = cfg.sections.simulation.T if T is None else float(T)
    q0 = np.asarray(cfg.q0(), float) if q0 is None else np.asarray(q0, float)
    q0 = np.array(np.broadcast_to(q0, (B, q0.shape[-1])), float)
    p_var, g_var = per_run(params, B), per_run(gains, B)
    sch_runs = (
        [cfg.schedule] * B if schedules is None else [{**cfg.schedule, **o} for o in schedules]
    )
    u_limit = sch_runs[0].get("u_limit")
    if any(o.get("u_limit") != u_limit for o in sch_runs):
        raise ValueError("schedule overrides: u_limit must be the same for every run")
    for o in sch_runs:
        lam2 = o.get("lambda2_stage1")
        lam1 = cfg.gains["lambda1"]
        if lam2 is not None and lam2 <= lam1:
            raise ConfigError(
                f"schedule.lambda2_stage1 = {lam2:g} must be greater than gains.lambda1 = "
                f"{lam1:g} (P1: otherwise the stage-1 input grows like exp((lambda1 - "
                "lambda2) t) as H -> 0)",
                fields=("schedule.lambda2_stage1", "gains.lambda1"),
            )
    u_limit = None if u_limit is None else float(u_limit)
    L = cfg.angular_momentum
    L0 = np.full(B, L) if L != 0 else None
    if cfg.controller["kind"] != "vcc":
        return _baseline_runs(cfg, q0, p_var, u_limit, T, L0)
    system = make_system(cfg, p_var)
    g_all = {**cfg.gains, **g_var}
    law = _law(cfg, system, sch_runs)
    controller = law(system, Gains.from_dict(g_all), u_limit=u_limit)
    varied = bool(p_var or g_var)
    if varied:  # one scalar controller per run: the schedules read single states
        controllers = []
        for i in range(B):
            pi = {k: float(v[i]) for k, v in p_var.items()}
            gi = {k: float(np.broadcast_to(v, (B,))[i]) for k, v in g_all.items()}
            controllers.append(law(make_system(cfg, pi), Gains.from_dict(gi), u_limit=u_limit))
    else:
        controllers = [controller] * B
    runs_schedules = [
        make_schedule(schedule_spec(o), T, c) for o, c in zip(sch_runs, controllers, strict=True)
    ]
    return Runs(controller, controllers, runs_schedules, q0, T, varied, L0)


def _law(cfg: Config, system: ReducedSystem, sch_runs: list[Mapping[str, Any]]) -> Any:
    """The controller class of a system: VCC for two inputs (the paper's law, n = 3, m = 2);
    for more actuated joints the global schedule's joint law, the only schedule they run."""
    m = len(system.inputs)
    if m == 2:
        return VCCController
    kinds = sorted({str(o.get("kind")) for o in sch_runs})
    if kinds != ["global"]:
        raise ConfigError(
            f"schedule.kind = {', '.join(kinds)}: {cfg.system} has {m} actuated joints "
            f"({', '.join(system.coordinates[:-1])}); VCC's stages 1 and 2 are the paper's "
            "two-input law, so a robot with more joints runs schedule.kind: global (joint legs "
            "planned on its model)",
            fields=("schedule.kind",),
        )
    return JointController


def baseline_spec(cfg: Config) -> BaselineSpec:
    """The typed baseline of a config's ``controller:`` section (sizes per system if absent)."""
    c = cfg.controller
    # a robot of its own MJCF (system: mjcf) gets the BaselineSpec defaults unless it says
    default = BaselineSpec("")
    size1, size2 = robots.get(cfg.system).baseline_sizes or (default.size1, default.size2)
    return BaselineSpec(
        kind=c["kind"],
        gain=float(c["gain"]),
        size1=float(c.get("size1", size1)),
        size2=float(c.get("size2", size2)),
        waypoint_tol=float(c["waypoint_tol"]),
        theta_tol=float(c["theta_tol"]),
    )


def _baseline_runs(
    cfg: Config,
    q0: np.ndarray,
    p_var: dict[str, np.ndarray],
    u_limit: float | None,
    T: float,
    L0: np.ndarray | None,
) -> Runs:
    """B runs of a baseline controller (``controller.kind`` sinusoids or holonomy_loops): the
    same speed bound as VCC, one controller and schedule per run, planned on the controller's
    model (``params``, per run where they vary)."""
    kind = cfg.controller["kind"]
    if u_limit is None:
        raise ConfigError(
            f"controller.kind = {kind} needs schedule.u_limit (the joint-speed bound every "
            "controller gets) [rad/s or m/s]: the baselines move at that speed",
            fields=("controller.kind", "schedule.u_limit"),
        )
    spec = baseline_spec(cfg)
    B = len(q0)
    controller, _ = make_baseline(spec, make_system(cfg, p_var), u_limit, T)
    controllers, schedules = [], []
    for i in range(B):
        pi = {k: float(v[i]) for k, v in p_var.items()}
        c, sch = make_baseline(spec, make_system(cfg, pi) if pi else controller.system, u_limit, T)
        controllers.append(c)
        schedules.append(sch)
    return Runs(controller, controllers, schedules, q0, T, bool(p_var), L0)


def build(cfg: Config) -> tuple[VCCController, Schedule]:
    """The controller and the schedule of a config's single run."""
    runs = make_runs(cfg)
    return runs.controller, runs.schedules[0]


__all__ = [
    "JUMP_FACTOR",
    "baseline_spec",
    "batch_size",
    "build",
    "guard_limits",
    "make_runs",
    "make_system",
    "schedule_spec",
]
