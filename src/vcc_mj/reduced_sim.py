"""Closed-loop simulation of a reduced model, q_dot = B(q) u_VCC(q), with scipy's DOP853.

Each schedule segment is integrated on its own (the input jumps at a switch), ends on the
segment's event by root finding, and is sampled on the common output grid plus its end points.
"""

from __future__ import annotations

import time

import numpy as np
from scipy.integrate import solve_ivp

from .config import Config
from .errors import RunFailure
from .result import SimulationResult
from .schedule import Schedule, Segment, make_schedule
from .systems import make_system
from .vcc import Gains, VCCController


def build(cfg: Config) -> tuple[VCCController, Schedule]:
    """Reduced model, controller and schedule of a config."""
    system = make_system(cfg)
    ctl = VCCController(system, Gains.from_dict(cfg.gains))
    return ctl, make_schedule(cfg.schedule, cfg.simulation["T"], ctl)


def closed_loop_rhs(ctl: VCCController, seg: Segment):
    """f(t, q) of the closed loop in one segment."""
    system = ctl.system

    def rhs(t: float, q: np.ndarray) -> np.ndarray:
        u, _ = ctl.input(q, seg.stage, lambda2=seg.lambda2, H_ref=seg.H_ref)
        return system.B(q) @ u

    return rhs


def simulate_reduced(
    cfg: Config, *, rtol: float | None = None, atol: float | None = None
) -> SimulationResult:
    """Run the config's scenario on its reduced model.

    Parameters
    ----------
    cfg
        validated scenario.
    rtol, atol
        override the config's ODE tolerances (``simulation.rtol``/``atol``).

    Returns
    -------
    SimulationResult
        with ``status = "failed"`` and the partial trajectory if the state or input stopped being
        finite (for example at a P2 singularity).
    """
    t_wall = time.perf_counter()
    sim = cfg.simulation
    rtol = sim["rtol"] if rtol is None else rtol
    atol = sim["atol"] if atol is None else atol
    T, dt_out = sim["T"], sim["output_dt"]
    ctl, schedule = build(cfg)
    system = ctl.system

    t_all: list[np.ndarray] = []
    q_all: list[np.ndarray] = []
    st_all: list[np.ndarray] = []
    seg_of: list[Segment] = []
    switch_times: list[float] = []
    status, reason, message = "ok", None, None

    t, q = 0.0, np.asarray(cfg.q0(), float)
    seg: Segment | None = schedule.start(t, q)
    while seg is not None and t < T:
        t_end = min(seg.t_end, T)
        events = None
        if seg.event is not None:
            ev = seg.event

            def event(_t, y, ev=ev):
                return ev(y)

            event.terminal = True
            event.direction = -1
            events = [event]
        rhs = closed_loop_rhs(ctl, seg)
        with np.errstate(all="ignore"):
            sol = solve_ivp(
                rhs,
                (t, t_end),
                q,
                method="DOP853",
                rtol=rtol,
                atol=atol,
                dense_output=True,
                events=events,
            )
        t_stop = float(sol.t[-1])
        grid = np.arange(np.ceil(t / dt_out - 1e-9) * dt_out, t_stop, dt_out)
        grid = grid[(grid > t + 1e-12) & (grid < t_stop - 1e-12)]
        ts = np.concatenate([[t], grid, [t_stop]])
        qs = sol.sol(ts).T if sol.sol is not None else sol.y.T[[0, -1]]
        t_all.append(ts)
        q_all.append(qs)
        st_all.append(np.full(len(ts), seg.stage))
        seg_of.extend([seg] * len(ts))
        if not sol.success or not np.all(np.isfinite(qs)):
            status, reason = "failed", "non_finite"
            message = (
                f"the integration stopped at t = {t_stop:.4g} s in stage {seg.stage}: {sol.message}"
            )
            break
        t, q = t_stop, qs[-1]
        if t >= T - 1e-12:
            break
        nxt = schedule.advance(t, q, seg)
        if nxt is not None and nxt.stage != seg.stage:
            switch_times.append(t)
        seg = nxt

    ts = np.concatenate(t_all)
    qs = np.concatenate(q_all)
    stages = np.concatenate(st_all)
    us = np.empty((len(ts), 2))
    with np.errstate(all="ignore"):
        for k, sg in enumerate(seg_of):
            us[k], _ = ctl.input(qs[k], sg.stage, lambda2=sg.lambda2, H_ref=sg.H_ref)
        margin = ctl.p2_margin(qs)
    res = SimulationResult(
        scenario=cfg.scenario,
        model="reduced",
        system=system.name,
        coordinates=system.coordinates,
        inputs=system.inputs,
        angles=system.angles,
        q_target=system.qr.copy(),
        t=ts,
        q=qs,
        u=us,
        stage=stages,
        H=system.H(qs),
        F=system.F(qs),
        N=system.N(qs),
        F0=float(system.F0),
        p2_margin=margin,
        switch_times=switch_times,
        status=status,
        reason=reason,
        message=message,
        info={"rtol": rtol, "atol": atol, "ode_method": "DOP853"},
    )
    res.wall_time_s = time.perf_counter() - t_wall
    return res


__all__ = ["RunFailure", "build", "closed_loop_rhs", "simulate_reduced"]
