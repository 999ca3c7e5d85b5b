"""Many closed-loop runs of one scenario at once: the reduced model vectorised in numpy.

A sweep varies the initial state, the robot's parameters or the gains over a batch of B runs of
one config. The systems and :class:`vcc_mj.vcc.VCCController` broadcast over leading axes of q
and over array-valued parameters, so one call computes the input of every run;
:class:`BatchLoop` adds what is per run -- the schedule's state machine (each run has its own
:class:`vcc_mj.schedule.Schedule` object, driven exactly as the single-run simulators drive
it), the P2 guard and the diagnostics the studies need -- and is shared with the MuJoCo batch
(:mod:`vcc_mj.batch_mujoco`).

The integrator is a fixed-step RK4, vectorised over the batch, with each run's step shortened
so that it lands exactly on its segment's ``t_end`` (a fixed switch time is hit exactly) and so
that no coordinate moves more than ``max_dq`` in one step (near a singular curve the input is
large). Event switches (``Segment.event``) are checked at the end of every step, as the MuJoCo
loop checks them at its control instants; :func:`simulate_reduced` locates them by root finding
instead. ``tests/test_batch.py`` pins the agreement with :func:`simulate_reduced` (DOP853).
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .config import Config
from .guards import reference_margin
from .result import wrap_angle
from .schedule import Schedule, Segment, make_schedule
from .systems import SYSTEM_CLASSES, make_system
from .systems.base import ReducedSystem
from .vcc import STAGE_1, Gains, VCCController

#: status codes of a run in a batch
OK, SINGULAR, NON_FINITE, STALLED, DIVERGED = 0, 1, 2, 3, 5
STATUS_NAMES = {
    OK: "ok",
    SINGULAR: "singular_P2",
    NON_FINITE: "non_finite",
    STALLED: "stalled",
    4: "mujoco_warning",
    DIVERGED: "diverged",
}


def _as_batch(values: Mapping[str, ArrayLike] | None, B: int) -> dict[str, np.ndarray]:
    out: dict[str, np.ndarray] = {}
    for k, v in (values or {}).items():
        a = np.asarray(v, float)
        if a.ndim == 0:
            a = np.full(B, float(a))
        if a.shape != (B,):
            raise ValueError(f"{k}: expected a scalar or shape ({B},), got {a.shape}")
        out[k] = a
    return out


def batch_size(
    q0: ArrayLike | None,
    params: Mapping[str, ArrayLike] | None,
    gains: Mapping[str, ArrayLike] | None,
    schedules: Sequence[Mapping[str, Any]] | None = None,
) -> int:
    """B from whichever of q0 (B, 3), params or gains ((B,) arrays), schedules is given."""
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


@dataclass
class BatchResult:
    """Summary of B runs (arrays over the batch; no trajectories).

    Attributes
    ----------
    q_final, error
        final state (B, 3) and its error to the target, angles wrapped to (-pi, pi].
    theta_error
        |error| of the body angle (the last coordinate), shape (B,).
    status
        0 ok, 1 singular (P2 guard), 2 non-finite, 3 stalled (step below the minimum), 4 MuJoCo
        warning, 5 diverged (|u| beyond ``u_cap``).
    t_final
        where each run ended [s] (T unless it failed or stopped early when converged).
    peak_u
        max over the run of |u_i| (the controller's input, after ``u_limit``), (B, 2).
    switch_time
        first stage-1 -> stage-2 switch [s] (NaN: none).
    H_switch, F_switch, N_switch
        H, F - F0 and N - N0 at that switch.
    N_excursion
        max over the run of |N - N0|: how far the zero dynamics went (problem P3).
    stage1_drift
        |N(switch) - N(start)|: the zero dynamics' motion during the first stage 1.
    min_margin
        min over stage 1 before convergence of the normalised P2 margin (< 0: a D = 0 curve was
        crossed; the guard stops a run below ``singular_threshold``).
    cycles
        stage-1 starts (1 for the fixed and event schedules).
    converged_time
        first time the run met the convergence test of ``stop_when_converged`` (NaN: never).
    extra
        model-specific arrays (MuJoCo: momentum drift, peak joint speed, ...).
    info
        wall time, steps, throughput and settings.
    """

    q_final: np.ndarray
    error: np.ndarray
    theta_error: np.ndarray
    status: np.ndarray
    t_final: np.ndarray
    peak_u: np.ndarray
    switch_time: np.ndarray
    H_switch: np.ndarray
    F_switch: np.ndarray
    N_switch: np.ndarray
    N_excursion: np.ndarray
    stage1_drift: np.ndarray
    min_margin: np.ndarray
    cycles: np.ndarray
    converged_time: np.ndarray
    extra: dict[str, np.ndarray] = field(default_factory=dict)
    info: dict[str, Any] = field(default_factory=dict)

    @property
    def ok(self) -> np.ndarray:
        return self.status == OK

    def status_names(self) -> np.ndarray:
        return np.array([STATUS_NAMES[int(s)] for s in self.status])

    def columns(self) -> dict[str, np.ndarray]:
        """Flat per-run columns for a CSV."""
        cols: dict[str, np.ndarray] = {}
        for i in range(3):
            cols[f"q{i + 1}_final"] = self.q_final[:, i]
            cols[f"e{i + 1}"] = self.error[:, i]
        cols.update(
            theta_error=self.theta_error,
            status=self.status,
            t_final=self.t_final,
            peak_u1=self.peak_u[:, 0],
            peak_u2=self.peak_u[:, 1],
            switch_time=self.switch_time,
            H_switch=self.H_switch,
            F_switch=self.F_switch,
            N_switch=self.N_switch,
            N_excursion=self.N_excursion,
            stage1_drift=self.stage1_drift,
            min_margin=self.min_margin,
            cycles=self.cycles,
            converged_time=self.converged_time,
        )
        cols.update(self.extra)
        return cols


# ----------------------------------------------------------------------------------------------
class BatchLoop:
    """Per-run schedules, batched inputs, P2 guard and diagnostics of B runs of one config.

    Parameters
    ----------
    cfg
        the scenario; its schedule, gains, parameters and target are the batch's defaults.
    q0
        initial states (B, 3); None: the config's.
    params, gains
        per-run values of some parameters / gains, each a scalar or shape (B,).
    schedules
        per-run overrides of the config's ``schedule`` section (e.g. ``[{"Ts": 0.1}, ...]``);
        ``u_limit`` must be the same for every run.
    """

    def __init__(
        self,
        cfg: Config,
        q0: ArrayLike | None = None,
        params: Mapping[str, ArrayLike] | None = None,
        gains: Mapping[str, ArrayLike] | None = None,
        schedules: Sequence[Mapping[str, Any]] | None = None,
    ) -> None:
        self.cfg = cfg
        B = batch_size(q0, params, gains, schedules)
        self.B = B
        self.T = float(cfg.simulation["T"])
        q0 = np.asarray(cfg.q0(), float) if q0 is None else np.asarray(q0, float)
        self.q0 = np.array(np.broadcast_to(q0, (B, 3)), float)
        p_var = _as_batch(params, B)
        g_var = _as_batch(gains, B)
        self.varied = bool(p_var or g_var)
        p_all = {**cfg.params, **p_var}
        g_all = {**cfg.gains, **g_var}
        self.params, self.gains_all = p_all, g_all
        cls = SYSTEM_CLASSES[cfg.system]
        self.system: ReducedSystem = cls(p_all, cfg.qr()) if p_var else make_system(cfg)
        sch = cfg.schedule
        sch_runs = [sch] * B if schedules is None else [{**sch, **o} for o in schedules]
        u_limit = sch_runs[0].get("u_limit")
        if any(o.get("u_limit") != u_limit for o in sch_runs):
            raise ValueError("schedule overrides: u_limit must be the same for every run")
        self.controller = VCCController(self.system, Gains(**g_all), u_limit=u_limit)
        # one scalar controller per run (the schedules' state machines read single states)
        if self.varied:
            ctls = []
            for i in range(B):
                pi = {k: float(np.broadcast_to(v, (B,))[i]) for k, v in p_all.items()}
                gi = {k: float(np.broadcast_to(v, (B,))[i]) for k, v in g_all.items()}
                ctls.append(VCCController(cls(pi, cfg.qr()), Gains(**gi), u_limit=u_limit))
        else:
            ctls = [VCCController(self.system, Gains.from_dict(cfg.gains), u_limit=u_limit)] * B
        self.controllers = ctls
        self.schedules: list[Schedule] = [
            make_schedule(o, self.T, c) for o, c in zip(sch_runs, ctls, strict=True)
        ]
        # P2 guard (vcc_mj.guards.RunGuard, vectorised)
        sim = cfg.simulation
        self.threshold = float(sim["singular_threshold"])
        self.H_tol, self.F_tol = float(sch["H_tol"]), float(sch["F_tol"])
        if self.varied:
            self.m_target = np.array([reference_margin(c) for c in ctls])
        else:
            self.m_target = np.full(B, reference_margin(ctls[0]))
        # per-run state
        self.segments: list[Segment] = [
            s.start(0.0, self.q0[i]) for i, s in enumerate(self.schedules)
        ]
        self.holding = np.zeros(B, bool)
        self.active = np.ones(B, bool)
        self.status = np.zeros(B, int)
        self.ev_prev = np.full(B, np.nan)
        self.t_end = np.array([s.t_end for s in self.segments], float)
        self.stage = np.array([s.stage for s in self.segments], int)
        self._side = np.ones(B)
        self._scale = np.full(B, np.nan)
        # diagnostics
        nan = np.full(B, np.nan)
        self.peak_u = np.zeros((B, 2))
        self.switch_time, self.H_switch, self.F_switch = nan.copy(), nan.copy(), nan.copy()
        self.N_switch = nan.copy()
        self.N_start = np.asarray(self.system.N(self.q0), float) * np.ones(B)
        self.N_excursion = np.zeros(B)
        self.min_margin = np.full(B, np.inf)
        self.converged_time = nan.copy()
        self._groups: dict[tuple, np.ndarray] | None = None
        self._init_events()
        for i in np.flatnonzero(self.stage == STAGE_1):
            self._begin_stage1(i, self.q0[i])

    # ---- grouping ------------------------------------------------------------------------------
    @staticmethod
    def _control_key(seg: Segment) -> tuple:
        return (seg.stage, seg.lambda2, seg.H_ref)

    def groups(self) -> dict[tuple, np.ndarray]:
        """Active runs by (stage, lambda2, H_ref): one input computation per group."""
        if self._groups is None:
            keys: dict[tuple, list[int]] = {}
            for i in np.flatnonzero(self.active):
                keys.setdefault(self._control_key(self.segments[i]), []).append(i)
            self._groups = {k: np.array(v) for k, v in keys.items()}
        return self._groups

    def inputs(self, q: np.ndarray) -> np.ndarray:
        """u of every run at states q (B, 3); zero for inactive runs."""
        u = np.zeros((self.B, 2))
        for (stage, lam2, H_ref), idx in self.groups().items():
            with np.errstate(all="ignore"):
                if self.varied:
                    uu, _ = self.controller.input(q, stage, lambda2=lam2, H_ref=H_ref)
                    u[idx] = uu[idx]
                else:
                    u[idx], _ = self.controller.input(q[idx], stage, lambda2=lam2, H_ref=H_ref)
        return u

    # ---- events --------------------------------------------------------------------------------
    def _event_values(self, q: np.ndarray, idx: np.ndarray) -> np.ndarray:
        """Event function of each run's segment at q[idx] (NaN where there is none)."""
        out = np.full(len(idx), np.nan)
        by_key: dict[Any, list[int]] = {}
        for j, i in enumerate(idx):
            ev = self.segments[i].event
            if ev is None:
                continue
            key = ev.key() if hasattr(ev, "key") else ("callable", id(ev))
            by_key.setdefault(key, []).append(j)
        for key, js in by_key.items():
            js = np.array(js)
            ev = self.segments[idx[js[0]]].event
            with np.errstate(all="ignore"):
                if key[0] == "callable":
                    out[js] = [float(self.segments[idx[j]].event(q[idx[j]])) for j in js]
                elif self.varied:
                    full = dataclasses.replace(ev, system=self.system)(q)
                    out[js] = np.asarray(full)[idx[js]]
                else:
                    out[js] = np.asarray(ev(q[idx[js]]), float)
        return out

    def _init_events(self) -> None:
        idx = np.flatnonzero(self.active)
        self.ev_prev[idx] = self._event_values(self.q0, idx)

    def _begin_stage1(self, i: int, q: np.ndarray) -> None:
        with np.errstate(all="ignore"):
            m0 = float(self.controllers[i].p2_margin(q))
        mt = self.m_target[i]
        self._side[i] = np.sign(m0) if m0 != 0 and np.isfinite(m0) else (np.sign(mt) or 1.0)
        scale = max(abs(m0), abs(mt)) if np.isfinite(m0) else np.nan
        self._scale[i] = scale if np.isfinite(scale) and scale > 0 else np.nan

    def update(self, t: np.ndarray, q: np.ndarray) -> None:
        """End the segments that are due at (t, q) and start the next ones (schedule.advance)."""
        t = np.broadcast_to(np.asarray(t, float), (self.B,))
        idx = np.flatnonzero(self.active & ~self.holding)
        if not len(idx):
            return
        due = t[idx] >= self.t_end[idx] - 1e-9 * max(1.0, self.T)
        ev = self._event_values(q, idx)
        crossed = (self.ev_prev[idx] > 0) & (ev <= 0)
        self.ev_prev[idx] = np.where(np.isnan(ev), self.ev_prev[idx], ev)
        ended = idx[(due | crossed) & (t[idx] < self.T - 1e-12)]
        for i in ended:
            seg = self.segments[i]
            nxt = self.schedules[i].advance(float(t[i]), q[i].copy(), seg)
            if nxt is None:
                self.holding[i] = True
                self.t_end[i] = self.T
                continue
            if seg.stage == STAGE_1 and nxt.stage != STAGE_1 and np.isnan(self.switch_time[i]):
                s = self.controllers[i].system
                self.switch_time[i] = t[i]
                self.H_switch[i] = float(s.H(q[i]))
                self.F_switch[i] = float(s.F(q[i]) - s.F0)
                self.N_switch[i] = float(s.N(q[i]) - s.N0)
            self.segments[i] = nxt
            self.t_end[i] = min(nxt.t_end, self.T)
            self.stage[i] = nxt.stage
            self.ev_prev[i] = float(nxt.event(q[i])) if nxt.event is not None else np.nan
            if nxt.stage == STAGE_1:
                self._begin_stage1(i, q[i])
            self._groups = None

    # ---- guard and diagnostics -------------------------------------------------------------------
    def observe(self, t: np.ndarray, q: np.ndarray, u: np.ndarray, idx: np.ndarray) -> None:
        """Record diagnostics at (t, q, u) of runs idx; trip the P2 guard and non-finite runs."""
        if not len(idx):
            return
        qi, ui = q[idx], u[idx]
        finite = np.all(np.isfinite(qi), axis=1) & np.all(np.isfinite(ui), axis=1)
        self.peak_u[idx] = np.where(
            finite[:, None], np.maximum(self.peak_u[idx], np.abs(ui)), self.peak_u[idx]
        )
        s = self.system
        with np.errstate(all="ignore"):
            if self.varied:
                H, F, N = (np.asarray(f(q))[idx] for f in (s.H, s.F, s.N))
                F0, N0 = (
                    np.broadcast_to(s.F0, (self.B,))[idx],
                    np.broadcast_to(s.N0, (self.B,))[idx],
                )
                margin = np.asarray(self.controller.p2_margin(q))[idx]
            else:
                H, F, N = s.H(qi), s.F(qi), s.N(qi)
                F0, N0 = s.F0, s.N0
                margin = self.controller.p2_margin(qi)
        self.N_excursion[idx] = np.fmax(self.N_excursion[idx], np.abs(N - N0))
        in1 = self.stage[idx] == STAGE_1
        converged = (np.abs(H) <= self.H_tol) & (np.abs(F - F0) <= self.F_tol)
        watch = in1 & ~converged & finite
        mu = self._side[idx] * margin / self._scale[idx]
        w = idx[watch]
        self.min_margin[w] = np.fmin(self.min_margin[w], mu[watch])
        trip = watch & ~(np.isfinite(mu) & (mu >= self.threshold))
        self.fail(idx[trip], SINGULAR)
        self.fail(idx[~finite], NON_FINITE)

    def fail(self, idx: np.ndarray, code: int) -> None:
        idx = np.asarray(idx, int)
        idx = idx[self.active[idx]]
        if len(idx):
            self.active[idx] = False
            self.status[idx] = code
            self._groups = None

    def finish(self, idx: np.ndarray) -> None:
        idx = np.asarray(idx, int)
        if len(idx):
            self.active[idx] = False
            self._groups = None

    def converged_mask(
        self, q: np.ndarray, idx: np.ndarray, theta_tol: float, joint_tol: float
    ) -> np.ndarray:
        """Runs of idx holding the final stage with every coordinate within tolerance."""
        err = self.errors(q[idx])
        final = self.holding[idx] | (self.t_end[idx] >= self.T - 1e-12)
        final &= np.array([self.segments[i].event is None for i in idx], bool)
        return (
            final
            & (np.abs(err[:, -1]) <= theta_tol)
            & np.all(np.abs(err[:, :-1]) <= joint_tol, axis=1)
        )

    def errors(self, q: np.ndarray) -> np.ndarray:
        """q - q_r with angles wrapped to (-pi, pi], shape (..., 3)."""
        s = self.system
        e = np.asarray(q, float) - s.qr
        for j, c in enumerate(s.coordinates):
            if c in s.angles:
                e[..., j] = wrap_angle(e[..., j])
        return e

    def result(self, q: np.ndarray, t: np.ndarray, info: dict[str, Any]) -> BatchResult:
        err = self.errors(q)
        drift = np.abs(self.N_switch + np.broadcast_to(self.system.N0, (self.B,)) - self.N_start)
        cycles = np.array([getattr(s, "cycles", 1) for s in self.schedules], int)
        return BatchResult(
            q_final=np.array(q, float),
            error=err,
            theta_error=np.abs(err[:, -1]),
            status=self.status.copy(),
            t_final=np.array(t, float),
            peak_u=self.peak_u.copy(),
            switch_time=self.switch_time.copy(),
            H_switch=self.H_switch.copy(),
            F_switch=self.F_switch.copy(),
            N_switch=self.N_switch.copy(),
            N_excursion=self.N_excursion.copy(),
            stage1_drift=drift,
            min_margin=np.where(np.isinf(self.min_margin), np.nan, self.min_margin),
            cycles=cycles,
            converged_time=self.converged_time.copy(),
            info=info,
        )


# ----------------------------------------------------------------------------------------------
def simulate_batch_reduced(
    cfg: Config,
    q0: ArrayLike | None = None,
    params: Mapping[str, ArrayLike] | None = None,
    gains: Mapping[str, ArrayLike] | None = None,
    schedules: Sequence[Mapping[str, Any]] | None = None,
    *,
    dt: float = 1e-3,
    max_dq: float = 0.02,
    min_dt: float = 1e-9,
    u_cap: float = 1e6,
    max_steps: int | None = None,
    stop_when_converged: tuple[float, float] | None = None,
) -> BatchResult:
    """B closed-loop runs of ``cfg`` on its reduced model, vectorised RK4.

    Parameters
    ----------
    cfg
        the scenario (schedule, gains, parameters, target, ``simulation.T``).
    q0, params, gains, schedules
        what varies over the batch (see :class:`BatchLoop`).
    dt
        largest RK4 step [s].
    max_dq
        largest change of any coordinate in one step (the step is shortened where u is large).
    min_dt
        a run whose step falls below this is stopped as stalled.
    u_cap
        a run whose input exceeds this is stopped as diverged (e.g. lambda2 < lambda1, P1): the
        steps it would need (``max_dq / |u|``) would hold up the whole batch.
    max_steps
        the runs still going after this many steps are stopped as stalled (default
        ``20 T / dt``): a run that creeps along at tiny steps must not hold up the batch.
    stop_when_converged
        ``(theta_tol, joint_tol)``: stop a run once it holds the final stage with the body angle
        within theta_tol and the joints within joint_tol (its time is ``converged_time``).

    Returns
    -------
    BatchResult
    """
    wall = time.perf_counter()
    loop = BatchLoop(cfg, q0, params, gains, schedules)
    B, T = loop.B, loop.T
    system = loop.system
    q = loop.q0.copy()
    t = np.zeros(B)
    n_steps = 0

    def f(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        u = loop.inputs(x)
        with np.errstate(all="ignore"):
            return np.einsum("...ij,...j->...i", system.B(x), u), u

    if max_steps is None:
        max_steps = int(20 * T / dt) + 100
    while loop.active.any():
        if n_steps >= max_steps:
            loop.fail(np.flatnonzero(loop.active), STALLED)
            break
        loop.update(t, q)
        act = loop.active.copy()
        k1, u1 = f(q)
        loop.observe(t, q, u1, np.flatnonzero(act))
        act &= loop.active
        loop.fail(np.flatnonzero(act & (np.max(np.abs(u1), axis=1) > u_cap)), DIVERGED)
        act &= loop.active
        if stop_when_converged is not None:
            idx = np.flatnonzero(act)
            done = idx[loop.converged_mask(q, idx, *stop_when_converged)]
            loop.converged_time[done] = t[done]
            loop.finish(done)
            act &= loop.active
        if not act.any():
            break
        target = np.minimum(loop.t_end, T)
        with np.errstate(all="ignore"):
            speed = np.max(np.abs(k1), axis=1)
            h = np.minimum(dt, target - t)
            h = np.where(speed * h > max_dq, max_dq / speed, h)
        lands = h >= target - t - min_dt  # this step ends the segment: land on t_end exactly
        h = np.where(act, h, 0.0)
        stalled = act & (h < min_dt) & (t < T - 1e-12)
        loop.fail(np.flatnonzero(stalled), STALLED)
        act &= ~stalled
        h = np.where(act, h, 0.0)[:, None]
        k2, _ = f(q + 0.5 * h * k1)
        k3, _ = f(q + 0.5 * h * k2)
        k4, _ = f(q + h * k3)
        with np.errstate(all="ignore"):
            q_new = q + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        bad = act & ~np.all(np.isfinite(q_new), axis=1)
        loop.fail(np.flatnonzero(bad), NON_FINITE)
        act &= ~bad
        q = np.where(act[:, None], q_new, q)
        t = np.where(act, np.where(lands, target, t + h[:, 0]), t)
        n_steps += 1
        ended = act & (t >= T - 1e-12)
        if ended.any():
            idx = np.flatnonzero(ended)
            u_end = loop.inputs(q)
            loop.observe(t, q, u_end, idx)
            if stop_when_converged is not None:
                ok = idx[loop.converged_mask(q, idx, *stop_when_converged)]
                loop.converged_time[ok] = np.where(
                    np.isnan(loop.converged_time[ok]), t[ok], loop.converged_time[ok]
                )
            loop.finish(idx)
    wall = time.perf_counter() - wall
    info = {
        "model": "reduced",
        "integrator": "RK4 (vectorised, fixed step)",
        "dt": dt,
        "max_dq": max_dq,
        "batch_size": B,
        "steps": n_steps,
        "wall_time_s": wall,
        "simulated_seconds": float(np.sum(t)),
        "runs_per_wall_second": B / wall if wall > 0 else float("nan"),
        "simulated_seconds_per_wall_second": float(np.sum(t)) / wall if wall > 0 else float("nan"),
    }
    return loop.result(q, t, info)


__all__ = [
    "DIVERGED",
    "NON_FINITE",
    "OK",
    "SINGULAR",
    "STALLED",
    "STATUS_NAMES",
    "BatchLoop",
    "BatchResult",
    "batch_size",
    "simulate_batch_reduced",
]
