"""Closed-loop simulation of a reduced model, q_dot = B(q) u_VCC(q), with scipy's DOP853.

Each schedule segment is integrated on its own (the input jumps at a switch) and ends on the
segment's event by root finding. The integrator is stepped here rather than inside
``solve_ivp`` -- the same DOP853 steps and the same root finding, so the numbers are the same --
so that every accepted step is kept: a run stopped by the P2 guard, a non-finite value or Ctrl-C
returns its trajectory up to the last accepted step. Samples are taken on the common output grid
plus each segment's end points.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import DOP853, OdeSolution
from scipy.optimize import brentq

from .config import Config
from .errors import RunFailure
from .guards import (
    REASON_INTEGRATION,
    REASON_NON_FINITE,
    STATUS_OK,
    GuardTrip,
    RunGuard,
    interrupted_fields,
)
from .result import SimulationResult
from .schedule import Schedule, Segment, make_schedule
from .systems import make_system
from .vcc import STAGE_1, Gains, VCCController

#: brentq tolerance of the event roots (the one solve_ivp uses)
_EPS = np.finfo(float).eps


def build(cfg: Config) -> tuple[VCCController, Schedule]:
    """Reduced model, controller and schedule of a config."""
    system = make_system(cfg)
    ctl = VCCController(system, Gains.from_dict(cfg.gains))
    return ctl, make_schedule(cfg.schedule, cfg.simulation["T"], ctl)


def closed_loop_rhs(ctl: VCCController, seg: Segment) -> Callable[[float, np.ndarray], np.ndarray]:
    """f(t, q) of the closed loop in one segment."""
    system = ctl.system

    def rhs(t: float, q: np.ndarray) -> np.ndarray:
        u, _ = ctl.input(q, seg.stage, lambda2=seg.lambda2, H_ref=seg.H_ref)
        return system.B(q) @ u

    return rhs


@dataclass
class _Piece:
    """The accepted steps of one segment so far (kept up to date step by step)."""

    seg: Segment
    t0: float
    q0: np.ndarray
    ts: list[float] = field(default_factory=list)
    interpolants: list = field(default_factory=list)

    @property
    def t_stop(self) -> float:
        return self.ts[-1] if self.ts else self.t0

    def sample(self, dt_out: float) -> tuple[np.ndarray, np.ndarray]:
        """States on the output grid inside the piece plus both of its end points."""
        t0, t1 = self.t0, self.t_stop
        if not self.interpolants:
            return np.array([t0]), self.q0[None, :].copy()
        grid = np.arange(np.ceil(t0 / dt_out - 1e-9) * dt_out, t1, dt_out)
        grid = grid[(grid > t0 + 1e-12) & (grid < t1 - 1e-12)]
        ts = np.concatenate([[t0], grid, [t1]])
        sol = OdeSolution([t0, *self.ts], self.interpolants)
        qs = sol(ts).T
        qs[0] = self.q0  # exact end points, not interpolated ones
        return ts, qs


def _integrate(
    piece: _Piece,
    rhs: Callable[[float, np.ndarray], np.ndarray],
    t_end: float,
    rtol: float,
    atol: float,
    events: list[tuple[str, Callable[[float, np.ndarray], float]]],
    on_step: Callable[[float, np.ndarray], None] | None,
) -> tuple[str, str | None, np.ndarray]:
    """Step DOP853 from piece.t0 to t_end, appending each accepted step to ``piece``.

    Events decrease through zero (``direction = -1``, terminal), located by brentq on the step's
    dense output, as in ``solve_ivp``.

    Returns
    -------
    outcome, detail, q_end
        ``("done", None, q)``, ``("event", name, q)``, or ``("failed", message, q_last_good)``
        / ``("non_finite", message, q_last_good)`` when the step size collapsed, the latter if the
        vector field was not finite in the failed step.
    """
    bad: list[float] = []  # times where the vector field was not finite since the last step

    def watched(t: float, y: np.ndarray) -> np.ndarray:
        f = rhs(t, y)
        if not np.all(np.isfinite(f)):
            bad.append(float(t))
        return f

    solver = DOP853(watched, piece.t0, piece.q0, t_end, rtol=rtol, atol=atol)
    g = [fn(piece.t0, piece.q0) for _, fn in events]
    q = piece.q0
    while solver.status == "running":
        bad.clear()
        message = solver.step()
        if solver.status == "failed":
            if bad:
                message = (
                    f"{message} The closed-loop vector field B(q) u was not finite at "
                    f"t = {bad[-1]:.6g} s"
                )
                return "non_finite", message, q
            return "failed", str(message), q
        t_new, y_new = solver.t, solver.y.copy()
        if not (np.all(np.isfinite(y_new)) and np.all(np.isfinite(solver.f))):
            return "failed", "the state or its derivative is not finite", q
        interp = solver.dense_output()
        g_new = [fn(t_new, y_new) for _, fn in events]
        hits = [i for i in range(len(events)) if g[i] >= 0 and g_new[i] <= 0]
        if hits:
            roots = {}
            for i in hits:
                fn = events[i][1]
                roots[i] = brentq(
                    lambda s, fn=fn, interp=interp: fn(s, interp(s)),
                    solver.t_old,
                    t_new,
                    xtol=4 * _EPS,
                    rtol=4 * _EPS,
                )
            first = min(roots, key=roots.get)
            piece.ts.append(float(roots[first]))
            piece.interpolants.append(interp)
            return "event", events[first][0], interp(roots[first])
        piece.ts.append(float(t_new))
        piece.interpolants.append(interp)
        q, g = y_new, g_new
        if on_step is not None:
            on_step(float(t_new), y_new)
    return "done", None, q


def simulate_reduced(
    cfg: Config,
    *,
    rtol: float | None = None,
    atol: float | None = None,
    on_step: Callable[[float, np.ndarray], None] | None = None,
) -> SimulationResult:
    """Run the config's scenario on its reduced model.

    Parameters
    ----------
    cfg
        validated scenario.
    rtol, atol
        override the config's ODE tolerances (``simulation.rtol``/``atol``).
    on_step
        called as ``on_step(t, q)`` after every accepted integrator step (progress display;
        tests use it to slow a run down).

    Returns
    -------
    SimulationResult
        ``status = "ok"``; or ``"failed"`` with the partial trajectory and a ``reason``:
        ``singular_P2`` (the guard of :mod:`vcc_mj.guards` stopped stage 1 at its threshold),
        ``non_finite`` or ``integration_failed``; or ``"interrupted"`` (Ctrl-C, SIGTERM), with the
        trajectory up to the last accepted step. ``info["guards"]`` holds the guard's diagnostics
        (P2 margins, the side of the start, would-be actuator saturation against
        ``mujoco.u_max``).
    """
    t_wall = time.perf_counter()
    sim = cfg.simulation
    rtol = sim["rtol"] if rtol is None else rtol
    atol = sim["atol"] if atol is None else atol
    T, dt_out = sim["T"], sim["output_dt"]
    ctl, schedule = build(cfg)
    guard = RunGuard.from_config(cfg, ctl)

    pieces: list[_Piece] = []
    switch_times: list[float] = []
    events_log: list[dict] = []
    status, reason, message = STATUS_OK, None, None
    trip: GuardTrip | None = None

    t, q = 0.0, np.asarray(cfg.q0(), float)
    try:
        seg: Segment | None = schedule.start(t, q)
        while seg is not None and t < T:
            piece = _Piece(seg, t, q.copy())
            pieces.append(piece)
            trip = guard.begin_segment(t, q, seg.stage)
            if trip is not None:
                break
            events = []
            if seg.event is not None:
                ev = seg.event
                events.append(("schedule", lambda _t, y, ev=ev: ev(y)))
            if seg.stage == STAGE_1:
                events.append(("P2", guard.p2_event()))
            outcome, detail, q_end = _integrate(
                piece, closed_loop_rhs(ctl, seg), min(seg.t_end, T), rtol, atol, events, on_step
            )
            t_stop = piece.t_stop
            if outcome in ("failed", "non_finite"):
                trip = _integration_trip(
                    ctl, guard, seg, t_stop, q_end, detail, non_finite=outcome == "non_finite"
                )
                break
            if outcome == "event" and detail == "P2":
                trip = guard.p2_trip(t_stop, q_end, seg.stage)
                break
            t, q = t_stop, np.asarray(q_end, float)
            if t >= T - 1e-12:
                break
            nxt = schedule.advance(t, q, seg)
            if nxt is not None and nxt.stage != seg.stage:
                switch_times.append(t)
            seg = nxt
    except KeyboardInterrupt as exc:  # Ctrl-C / SIGTERM: keep every accepted step
        t_last = pieces[-1].t_stop if pieces else 0.0
        status, reason, message = interrupted_fields(exc, t_last)
        events_log.append({"kind": "interrupted", "t": t_last, "message": message})
    if trip is not None:
        status, reason, message = trip.result_fields()
        events_log.append(trip.event())

    ts_l, qs_l, st_l, seg_of = [], [], [], []
    for piece in pieces:
        ts_p, qs_p = piece.sample(dt_out)
        ts_l.append(ts_p)
        qs_l.append(qs_p)
        st_l.append(np.full(len(ts_p), piece.seg.stage))
        seg_of.extend([piece.seg] * len(ts_p))
    if not pieces:  # interrupted before the first segment began
        ts_l, qs_l, st_l = [np.array([0.0])], [np.asarray(cfg.q0(), float)[None]], [np.array([1])]
        seg_of = [Segment(STAGE_1, T)]
    ts, qs, stages = np.concatenate(ts_l), np.concatenate(qs_l), np.concatenate(st_l)
    us = np.empty((len(ts), 2))
    with np.errstate(all="ignore"):
        for k, sg in enumerate(seg_of):
            us[k], _ = ctl.input(qs[k], sg.stage, lambda2=sg.lambda2, H_ref=sg.H_ref)
    # The reduced model has no actuator limit: count where the MuJoCo servos would saturate.
    guard.count_saturation(ts, us)
    info = {"rtol": rtol, "atol": atol, "ode_method": "DOP853", "guards": guard.summary()}
    departure = getattr(schedule, "H_ref", None)
    if departure is not None:
        info["departure_H_ref"] = departure
        events_log.insert(0, {"kind": "departure", "t": 0.0, "H_ref": departure})
    res = SimulationResult.from_states(
        ctl,
        scenario=cfg.scenario,
        model="reduced",
        t=ts,
        q=qs,
        u=us,
        stage=stages,
        switch_times=switch_times,
        status=status,
        reason=reason,
        message=message,
        info=info,
        events=events_log,
    )
    res.wall_time_s = time.perf_counter() - t_wall
    return res


def _integration_trip(
    ctl: VCCController,
    guard: RunGuard,
    seg: Segment,
    t: float,
    q: np.ndarray,
    detail: str | None,
    *,
    non_finite: bool = False,
) -> GuardTrip:
    """Why DOP853 could not continue from (t, q): a non-finite input, or steps too small."""
    with np.errstate(all="ignore"):
        u, det = ctl.input(q, seg.stage, lambda2=seg.lambda2, H_ref=seg.H_ref)
    trip = guard.check(t, q, u, seg.stage, det)
    if trip is not None and trip.reason == REASON_NON_FINITE:
        return trip
    names = ", ".join(
        f"{c} = {float(v):.6g}" for c, v in zip(ctl.system.coordinates, q, strict=True)
    )
    msg = (
        f"the ODE integrator stopped at t = {t:.6g} s in stage {seg.stage} ({detail}); state "
        f"{names}; input u = ({', '.join(f'{float(v):.3g}' for v in u)}), det of the "
        f"decoupling matrix = {float(det):.3g}. The trajectory up to t is saved."
    )
    reason = REASON_NON_FINITE if non_finite or not np.all(np.isfinite(u)) else REASON_INTEGRATION
    return GuardTrip(reason, msg, t, np.asarray(q, float), seg.stage, ctl.system.coordinates)


__all__ = ["RunFailure", "build", "closed_loop_rhs", "simulate_reduced"]
