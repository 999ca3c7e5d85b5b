"""Many closed-loop MuJoCo runs of one scenario at once, on :class:`mujoco.batch.Batch`.

The multibody model is :func:`vcc_mj.multibody.model.build_model` of the config; the batch steps
B copies of it on a thread pool (``nthread``; 0: every CPU). Parameter sweeps give each run its
own model fields -- the per-body mass, inertia and positions of
:func:`vcc_mj.multibody.model.layout` -- through ``Batch.body(name).mass = ...`` and
``set_const()``, so one compiled model serves every parameter set. The VCC controller runs
vectorised over the batch (:class:`vcc_mj.batch_reduced.BatchLoop`, the same one core and the
same per-run schedule objects as every other simulator) at ``mujoco.control_rate``, reading q
from ``qpos`` and writing the servo set points, clamped to the ctrlrange, into ``ctrl`` --
exactly what :func:`vcc_mj.multibody.sim.simulate_mujoco` does for one run (``tests/test_batch.py``
pins the agreement).

:func:`bare_batch_stepping` times the same batch with the controller left out: the ratio of the
two is the price of the Python/numpy controller on top of MuJoCo's own stepping.
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from typing import Any

import mujoco
import numpy as np
from mujoco.batch import Batch
from numpy.typing import ArrayLike

from .batch_reduced import NON_FINITE, BatchLoop, BatchResult, _as_batch
from .config import Config
from .multibody.model import RobotHandles, build_model
from .multibody.params import apply_batch_params
from .multibody.sim import substeps

#: status code of a run stopped by a MuJoCo warning (see vcc_mj.batch_reduced for the others)
MUJOCO_WARNING = 4


def _apply_params(batch: Batch, cfg: Config, params: Mapping[str, np.ndarray], B: int) -> None:
    """Per-run body masses, inertias and positions from each run's parameters (physics only).

    The same :func:`vcc_mj.multibody.params.physical_fields` that ``build_model`` applies, written
    per run through :func:`vcc_mj.multibody.params.apply_fields`, then ``set_const()``.
    """
    apply_batch_params(batch, cfg.system, params, cfg.params, cfg.mujoco["point_inertia"])


def _initial_state(
    batch: Batch, h: RobotHandles, q0: np.ndarray, u0: np.ndarray, u_max: float
) -> None:
    """Every run at q0[i], servos at steady state u0[i], zero linear and angular momentum."""
    qpos, qvel, ctrl = batch.bind("qpos"), batch.bind("qvel"), batch.bind("ctrl")
    data = None
    for i in range(batch.nsim):
        model_i = batch.get_model(i)
        if data is None:
            data = mujoco.MjData(model_i)
        h.set_state(model_i, data, q0[i], np.clip(u0[i], -u_max, u_max))
        qpos[i], qvel[i], ctrl[i] = data.qpos, data.qvel, data.ctrl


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
) -> BatchResult:
    """B closed-loop runs of ``cfg`` on its MuJoCo model.

    Parameters
    ----------
    cfg
        the scenario (hopping or space robot).
    q0, params, gains, schedules
        what varies over the batch (see :class:`vcc_mj.batch_reduced.BatchLoop`).
    nthread
        threads of the batch (0: all CPUs).
    stop_when_converged
        ``(theta_tol, joint_tol)``: stop stepping a run once it holds the final stage with the
        body angle and the joints within these tolerances (``converged_time``).
    T
        length of the runs [s] (default ``simulation.T``).

    Returns
    -------
    BatchResult
        with ``extra``: ``relative_momentum_drift`` (max |L_z| / max J_eff |theta_dot|, as
        :func:`vcc_mj.multibody.sim.simulate_mujoco` reports it), ``max_abs_angular_momentum``,
        ``peak_joint_speed`` (max |q1_dot| of the actuated joints, from ``qvel``) and
        ``saturation_count`` (control instants with |u| > u_max).
    """
    wall0 = time.perf_counter()
    if T is not None:
        cfg = cfg.with_overrides([f"simulation.T={T}"])
    loop = BatchLoop(cfg, q0, params, gains, schedules)
    B, T = loop.B, loop.T
    mj = cfg.mujoco
    n_sub = substeps(cfg)
    dt_ctrl = n_sub * mj["timestep"]
    n_ctrl = max(1, round(T / dt_ctrl))
    u_max = float(mj["u_max"])

    model = build_model(cfg)
    h = RobotHandles.from_model(model, cfg.system)
    batch = Batch(model, B, nthread=nthread)
    p_var = _as_batch(params, B)
    if p_var:
        _apply_params(batch, cfg, p_var, B)
    u0 = loop.inputs(loop.q0)
    # a start where the input is not finite (on a singular curve) fails before the first step
    loop.observe(np.zeros(B), loop.q0, u0, np.arange(B))
    u0 = np.where(np.isfinite(u0), u0, 0.0)
    _initial_state(batch, h, loop.q0, u0, u_max)
    batch.forward()

    qpos, qvel, ctrl = batch.bind("qpos"), batch.bind("qvel"), batch.bind("ctrl")
    sensordata = batch.bind("sensordata")
    xipos, subtree_com = batch.bind("xipos"), batch.bind("subtree_com")
    angmom_adr = int(model.sensor("angmom").adr[0])
    base, th_dof = h.base_body, int(h.base_dofs[2])
    mass = batch.body(base).mass[:, 0] if p_var else np.full(B, model.body_mass[base])
    inertia_z = batch.body(base).inertia[:, 2] if p_var else np.full(B, model.body_inertia[base, 2])
    act_dofs = h.dof_index[:2]

    L_max = np.zeros(B)
    share_max = np.zeros(B)
    speed_max = np.zeros(B)
    n_sat = np.zeros(B, int)
    warn0 = batch.warning[:, :, 1].sum(axis=1).copy()
    t_final = np.zeros(B)
    wall_ctl = 0.0
    for k in range(n_ctrl + 1):
        t = k * dt_ctrl
        act = loop.active.copy()
        idx = np.flatnonzero(act)
        if not len(idx):
            break
        c0 = time.perf_counter()
        q = qpos[:, h.qpos_index].copy()
        L = sensordata[:, angmom_adr + 2]
        rel = xipos[:, base, :2] - subtree_com[:, base, :2]
        share = (inertia_z + mass * np.sum(rel**2, axis=1)) * np.abs(qvel[:, th_dof])
        L_max[idx] = np.maximum(L_max[idx], np.abs(L[idx]))
        share_max[idx] = np.maximum(share_max[idx], share[idx])
        speed_max[idx] = np.maximum(speed_max[idx], np.max(np.abs(qvel[idx][:, act_dofs]), axis=1))
        t_final[idx] = t
        loop.update(t, q)
        u = loop.inputs(q)
        loop.observe(np.full(B, t), q, u, idx)
        if stop_when_converged is not None:
            live = np.flatnonzero(loop.active)
            done = live[loop.converged_mask(q, live, *stop_when_converged)]
            loop.converged_time[done] = t
            loop.finish(done)
        if k == n_ctrl:
            loop.finish(np.flatnonzero(loop.active))
            wall_ctl += time.perf_counter() - c0
            break
        n_sat += (np.max(np.abs(u), axis=1) > u_max) & loop.active
        ctrl[:, h.actuator_ids] = np.clip(np.nan_to_num(u), -u_max, u_max)
        ids = np.flatnonzero(loop.active)
        wall_ctl += time.perf_counter() - c0
        if not len(ids):
            break
        batch.step(ids=ids.astype(np.int32), nstep=n_sub, stage=mujoco.mjtStage.mjSTAGE_VEL)
        warn = batch.warning[:, :, 1].sum(axis=1)
        bad = ids[warn[ids] > warn0[ids]]
        loop.fail(bad, MUJOCO_WARNING)
        nonfinite = ids[~np.all(np.isfinite(qpos[ids]), axis=1)]
        loop.fail(nonfinite, NON_FINITE)
    wall = time.perf_counter() - wall0
    q = qpos[:, h.qpos_index].copy()
    sim_seconds = float(np.sum(t_final))
    info: dict[str, Any] = {
        "model": "mujoco",
        "batch_size": B,
        "nthread": batch.nthread,
        "timestep": mj["timestep"],
        "integrator": mj["integrator"],
        "control_rate": mj["control_rate"],
        "kv": mj["kv"],
        "u_max": u_max,
        "control_instants": n_ctrl,
        "physics_steps_per_run": n_ctrl * n_sub,
        "wall_time_s": wall,
        "controller_wall_time_s": wall_ctl,
        "simulated_seconds": sim_seconds,
        "runs_per_wall_second": B / wall,
        "simulated_seconds_per_wall_second": sim_seconds / wall,
    }
    res = loop.result(q, t_final, info)
    with np.errstate(all="ignore"):
        res.extra = {
            "relative_momentum_drift": np.where(share_max > 0, L_max / share_max, np.nan),
            "max_abs_angular_momentum": L_max,
            "peak_joint_speed": speed_max,
            "saturation_count": n_sat,
        }
    return res


def bare_batch_stepping(
    cfg: Config, nsim: int, *, nthread: int = 0, T: float | None = None
) -> dict[str, float]:
    """Wall time of stepping the same batch for the same simulated time with no controller.

    The ctrl stays at zero and the step calls are the closed loop's (``nstep`` = physics steps
    per control period, positions and velocities computed after each call, as in
    :func:`simulate_batch_mujoco`).
    """
    T = float(cfg.simulation["T"] if T is None else T)
    n_sub = substeps(cfg)
    n_ctrl = max(1, round(T / (n_sub * cfg.mujoco["timestep"])))
    model = build_model(cfg)
    batch = Batch(model, nsim, nthread=nthread)
    batch.forward()
    wall = time.perf_counter()
    for _ in range(n_ctrl):
        batch.step(nstep=n_sub, stage=mujoco.mjtStage.mjSTAGE_VEL)
    wall = time.perf_counter() - wall
    return {
        "batch_size": nsim,
        "nthread": batch.nthread,
        "wall_time_s": wall,
        "simulated_seconds": nsim * T,
        "simulated_seconds_per_wall_second": nsim * T / wall,
        "physics_steps_per_wall_second": nsim * n_ctrl * n_sub / wall,
    }


__all__ = ["MUJOCO_WARNING", "bare_batch_stepping", "simulate_batch_mujoco"]
