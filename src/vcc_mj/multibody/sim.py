"""VCC closed on MuJoCo's velocity servos, under MuJoCo's own conservation of angular momentum.

The controller runs at ``mujoco.control_rate`` with ``1 / (control_rate * timestep)`` physics
steps between its instants. At each instant it reads q from MjData (joint positions of the
actuated joints and of the base hinge theta, never from the reduced model), lets the schedule
end the segment (``Segment.t_end`` or ``Segment.event``), computes u with the one VCC core
(:class:`vcc_mj.vcc.VCCController`, the same as the reduced model's) and writes it to ``ctrl``.

Every control instant also measures the robot's angular momentum about its centre of mass and the
centre of mass itself; the run fails (partial result, ``status = "failed"``) on a MuJoCo warning,
a non-finite state or input, or Ctrl-C.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

import mujoco
import numpy as np

from ..config import Config
from ..errors import ConfigError
from ..guards import RunGuard, interrupted_fields
from ..reduced_sim import build
from ..result import SimulationResult
from ..schedule import Segment
from .model import RobotHandles, build_model


def substeps(cfg: Config) -> int:
    """Physics steps per control period; the control period must be a whole number of steps."""
    mj = cfg.mujoco
    ratio = 1.0 / (mj["control_rate"] * mj["timestep"])
    n = round(ratio)
    if n < 1 or abs(ratio - n) > 1e-6 * ratio:
        raise ConfigError(
            f"mujoco.control_rate = {mj['control_rate']:g} Hz and mujoco.timestep = "
            f"{mj['timestep']:g} s: the control period 1/control_rate must be a whole number of "
            f"physics steps (now {ratio:.6g}); allowed e.g. control_rate = "
            f"{1 / (max(n, 1) * mj['timestep']):g} Hz"
        )
    return n


def _warning_text(data: mujoco.MjData) -> str | None:
    counts = data.warning.number
    if not counts.any():
        return None
    return ", ".join(
        f"{mujoco.mjtWarning(int(i)).name} (x{counts[i]})" for i in np.flatnonzero(counts)
    )


def simulate_mujoco(
    cfg: Config, *, progress: Callable[[float], None] | None = None
) -> SimulationResult:
    """Run the config's scenario on the multibody model.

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
        speeds) and ``ctrl_<input>`` (the servo set points after the ctrlrange clamp). ``info``
        holds max_abs_angular_momentum, relative_momentum_drift, com_drift, integrator, timestep,
        kv, control_rate, saturation_count and the rest. On failure the partial result has
        ``status = "failed"`` and a ``reason``: ``mujoco_warning``, ``non_finite`` or
        ``interrupted``.
    """
    t_wall = time.perf_counter()
    mj, sim = cfg.mujoco, cfg.simulation
    n_sub = substeps(cfg)
    dt_ctrl = n_sub * mj["timestep"]
    T = sim["T"]
    n_ctrl = max(1, round(T / dt_ctrl))
    log_every = max(1, round(sim["output_dt"] / dt_ctrl))
    progress_every = max(1, round(0.1 / dt_ctrl))
    u_max = mj["u_max"]

    model = build_model(cfg)
    data = mujoco.MjData(model)
    h = RobotHandles.from_model(model, cfg.system)
    ctl, schedule = build(cfg)
    system = ctl.system
    # P2 margin, NaN/Inf, jumps beyond the servo range, saturation (vcc_mj.guards)
    guard = RunGuard.from_config(cfg, ctl, model="mujoco")
    events: list[dict] = []

    q = np.asarray(cfg.q0(), float)
    seg: Segment = schedule.start(0.0, q)
    trip = guard.begin_segment(0.0, q, seg.stage)
    u0, _ = ctl.input(q, seg.stage, lambda2=seg.lambda2, H_ref=seg.H_ref)
    # start on the servo's steady state: joint speeds = the first input, zero momentum
    h.set_state(model, data, q, np.clip(u0, -u_max, u_max))
    com0 = h.com(data)

    rows: list[tuple] = []
    switch_times: list[float] = []
    L_max = share_max = com_drift = 0.0
    status, reason, message = "ok", None, None
    holding = False  # the schedule returned None: keep the last segment to the end
    ev_prev = seg.event(q) if seg.event is not None else None

    def record(t: float, q: np.ndarray, u: np.ndarray, stage: int, L: float, share: float) -> None:
        c = data.subtree_com[h.base_body]
        rows.append(
            (
                t,
                *q,
                *u,
                stage,
                L,
                c[0],
                c[1],
                share,
                *data.qvel[h.dof_index],
                *data.ctrl[h.actuator_ids],
            )
        )

    k = 0
    try:
        while True:
            t = k * dt_ctrl
            q = h.read_q(data)
            L = h.angular_momentum(model, data)
            share = h.base_share(model, data)
            L_max = max(L_max, abs(L))
            share_max = max(share_max, share)
            com_drift = max(com_drift, float(np.hypot(*(h.com(data)[:2] - com0[:2]))))
            if not np.all(np.isfinite(q)):
                status, reason = "failed", "non_finite"
                message = f"the MuJoCo state stopped being finite at t = {t:.4g} s"
                break
            # the schedule decides at control instants, as the reduced model does between them
            if not holding:
                ended = t >= seg.t_end - 1e-9 * max(1.0, T)
                if seg.event is not None:
                    ev = seg.event(q)
                    ended = ended or (ev_prev is not None and ev_prev > 0 >= ev)
                    ev_prev = ev
                if ended and k < n_ctrl:
                    nxt = schedule.advance(t, q, seg)
                    if nxt is None:
                        holding = True
                    else:
                        if nxt.stage != seg.stage:
                            u_old, _ = ctl.input(q, seg.stage, lambda2=seg.lambda2, H_ref=seg.H_ref)
                            record(t, q, u_old, seg.stage, L, share)
                            switch_times.append(t)
                        seg = nxt
                        ev_prev = seg.event(q) if seg.event is not None else None
                        trip = trip or guard.begin_segment(t, q, seg.stage)
            u, det = ctl.input(q, seg.stage, lambda2=seg.lambda2, H_ref=seg.H_ref)
            trip = trip or guard.check(t, q, u, seg.stage, det)
            if trip is not None:  # P2 singularity before convergence, or a NaN
                record(t, q, u, seg.stage, L, share)
                status, reason, message = trip.result_fields()
                events.append(trip.event())
                break
            guard.count_saturation(t, u)
            if not np.all(np.isfinite(u)):
                status, reason = "failed", "non_finite"
                message = (
                    f"the VCC input is not finite at t = {t:.4g} s in stage {seg.stage} "
                    f"(det of the decoupling matrix = {float(det):.3g}: singular)"
                )
                break
            # clamp here as MuJoCo would (it clamps internally, leaving ctrl as written), so that
            # ctrl holds the set point the servo really follows
            h.write_u(data, np.clip(u, -u_max, u_max))
            if k % log_every == 0 or k == n_ctrl:
                record(t, q, u, seg.stage, L, share)
            if k == n_ctrl:
                break
            if progress is not None and k % progress_every == 0:
                progress(t)
            mujoco.mj_step(model, data, nstep=n_sub)
            k += 1
            warn = _warning_text(data)
            if warn is not None:
                status, reason = "failed", "mujoco_warning"
                message = f"MuJoCo warned during the step to t = {k * dt_ctrl:.4g} s: {warn}"
                break
    except KeyboardInterrupt as exc:  # Ctrl-C, or SIGTERM (errors.Terminated)
        status, reason, message = interrupted_fields(exc, k * dt_ctrl)
        events.append({"kind": "interrupted", "t": k * dt_ctrl, "message": message})

    arr = np.array(rows, float).reshape(-1, 16)
    ts, qs, us, stages = arr[:, 0], arr[:, 1:4], arr[:, 4:6], arr[:, 6].astype(int)
    extra = {"L_z": arr[:, 7], "com_x": arr[:, 8], "com_y": arr[:, 9], "base_share": arr[:, 10]}
    for i, c in enumerate(system.coordinates):
        extra[f"qdot_{c}"] = arr[:, 11 + i]
    for j, name in enumerate(system.inputs):
        extra[f"ctrl_{name}"] = arr[:, 14 + j]
    info = {
        "max_abs_angular_momentum": L_max,
        "peak_base_angular_momentum": share_max,
        "relative_momentum_drift": L_max / share_max if share_max > 0 else math.nan,
        "com_drift": com_drift,
        "integrator": mj["integrator"],
        "timestep": mj["timestep"],
        "kv": mj["kv"],
        "u_max": u_max,
        "point_inertia": mj["point_inertia"],
        "control_rate": mj["control_rate"],
        "substeps": n_sub,
        "physics_steps": k * n_sub,
        "saturation_count": guard.saturated_instants,
        "saturation_count_per_input": guard.saturated_per_input,
        "guards": guard.summary(),
    }
    res = SimulationResult.from_states(
        ctl,
        scenario=cfg.scenario,
        model="mujoco",
        t=ts,
        q=qs,
        u=us,
        stage=stages,
        switch_times=switch_times,
        extra=extra,
        info=info,
        events=events,
        status=status,
        reason=reason,
        message=message,
    )
    res.wall_time_s = time.perf_counter() - t_wall
    return res


__all__ = ["simulate_mujoco", "substeps"]
