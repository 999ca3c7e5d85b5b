"""The reduced (kinematic) model as a plant: q_dot = B(q) u, with u from the supervisor's law.

:class:`RK4Plant` steps B runs at once with a fixed-step RK4 whose step is shortened so that it
lands exactly on each run's segment end (a fixed switch time is hit exactly) and so that no
coordinate moves more than ``max_dq`` in one step (near a singular curve the input is large).
Events are checked at the end of every step, as the MuJoCo loop checks them at its control
instants.

:class:`ReferencePlant` is one run on scipy's DOP853 (rtol 1e-10 in the paper configs), stepped
here rather than inside ``solve_ivp`` -- the same steps and the same root finding, so the same
numbers -- so that every accepted step is kept: a run stopped by a guard or Ctrl-C keeps its
trajectory up to the last accepted step. Each schedule segment is integrated on its own (the
input jumps at a switch) and ends on its event, located by root finding.

Where the input blows up in finite time (u ~ 1/D at a D = 0 curve, D ~ sqrt(t* - t)), the steps
shrink geometrically until the P2 guard's event or DOP853's floor on the step (ten spacings of
floating-point numbers at t) ends the run, at a state on the trajectory: an event is located to
the floating-point time past its crossing (brentq's absolute tolerance is wider than such a
step), one at the very start of a step adds no interval to the trajectory, and a step that
cannot be taken is a trip with its time and step size (``integration_failed``).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from scipy.integrate import DOP853

# scipy.integrate and scipy.optimize are imported where a single run uses them: they take 0.7 s
# to import, more than a whole compiled batch of a sweep's chunk, which needs neither
from ...core.control import Controller
from ...core.stages import Segment
from ...core.systems.base import ReducedSystem
from ..status import Reason, Trip, format_state, num
from ..supervisor import Supervisor

#: brentq tolerance of the event roots (the one solve_ivp uses)
_EPS = np.finfo(float).eps
#: a stall below this normalised P2 margin is the finite-time blow-up at a D = 0 curve (the
#: margin has fallen 100-fold from its reference) and its message says so
_NEAR_P2 = 1e-2


def stalled_trip(sup: Supervisor, i: int, t: float, q: np.ndarray, why: str) -> Trip:
    """The trip of run i whose batch integrator could not go on at time t [s], state q."""
    msg = (
        f"the batch integrator stalled at t = {t:.6g} s in stage {sup.stage[i]}: "
        f"{why}; state {format_state(sup.coordinates, q)}"
    )
    return Trip(
        Reason.STEP_COLLAPSED, msg, t, np.array(q, float), int(sup.stage[i]), sup.coordinates
    )


#: the batch integrator's largest step [s], largest change of a coordinate in one step, and the
#: step below which a run is stalled [s] (shared by every reduced batch plant)
DT, MAX_DQ, MIN_DT = 1e-3, 0.02, 1e-9


def step_budget(T: float, dt: float, max_steps: int | None = None) -> int:
    """The steps a batch may take before the runs still going stop as stalled: ``max_steps``,
    or by default ``20 T / dt`` (+100): a run that creeps along at tiny steps must not hold up
    the batch."""
    return int(20 * T / dt) + 100 if max_steps is None else int(max_steps)


class RK4Plant:
    """B runs of the reduced model on a vectorised RK4.

    Parameters
    ----------
    system
        the reduced model of the simulated robot (array-valued parameters where they vary over
        the batch); it may differ from the controller's.
    B, T
        number of runs and their length [s].
    dt
        largest step [s].
    max_dq
        largest change of any coordinate in one step.
    min_dt
        a run whose step falls below this is stopped as stalled [s].
    max_steps
        the runs still going after this many steps are stopped as stalled (default
        ``20 T / dt``): a run that creeps along at tiny steps must not hold up the batch.
    L0
        angular momentum of each run about its centre of mass [kg m^2/s], (B,); None: zero.
    """

    def __init__(
        self,
        system: ReducedSystem,
        B: int,
        T: float,
        *,
        dt: float = DT,
        max_dq: float = MAX_DQ,
        min_dt: float = MIN_DT,
        max_steps: int | None = None,
        L0: np.ndarray | None = None,
    ) -> None:
        self.system = system
        self.L0 = L0
        self.B, self.T = B, float(T)
        self.dt, self.max_dq, self.min_dt = float(dt), float(max_dq), float(min_dt)
        self.max_steps = step_budget(T, dt, max_steps)
        self.t = np.zeros(B)
        self.q = np.zeros((B, len(system.coordinates)))
        self.steps = 0
        self._u = np.zeros((B, len(system.inputs)))

    def reset(self, sup: Supervisor) -> None:
        self.t = np.zeros(self.B)
        self.q = np.array(sup.runs.q0, float)

    def state(self) -> tuple[np.ndarray, np.ndarray]:
        return self.t, self.q

    def apply(self, u: np.ndarray, sup: Supervisor) -> None:
        self._u = u

    def at_end(self) -> np.ndarray:
        return self.t >= self.T - 1e-12

    def rates(self, idx: np.ndarray, u: np.ndarray) -> np.ndarray:
        """q_dot (len(idx), n_q) of runs idx under the inputs u (B, n_u) (the rest test of
        :class:`vcc_mj.sim.rest.Settling`)."""
        return self._f(None, self.q, u)[idx]  # type: ignore[arg-type]  # u given: no sup

    def skip_to_end(self, idx: np.ndarray) -> None:
        """Runs idx, at rest, end now at their state: their time is T."""
        self.t = self.t.copy()
        self.t[idx] = self.T

    def _f(self, sup: Supervisor, x: np.ndarray, u: np.ndarray | None = None) -> np.ndarray:
        if u is None:
            u, _ = sup.inputs(x)
        with np.errstate(all="ignore"):
            # one run: B of its one state (the same numbers, without numpy's cost on batch axes)
            Bx = self.system.B(x[0] if self.B == 1 else x)
            f = np.einsum("...ij,...j->...i", Bx, u)
            if self.L0 is not None:
                f = f + self.system.momentum_drift(x, self.L0)
            return f

    def _one_system(self) -> bool:
        """Whether the plant's model has one set of parameters (not one per run): then the
        active runs' rows alone can be stepped."""
        params = getattr(self.system, "params", None)
        return params is not None and all(np.ndim(v) == 0 for v in params.values())

    def step(self, sup: Supervisor) -> None:
        act = sup.active.copy()
        if self.steps >= self.max_steps:
            idx = np.flatnonzero(act)
            sup.fail(idx, [self._stalled(sup, i, "the step budget ran out") for i in idx])
            return
        idx = sup.active_indices()
        if 0 < len(idx) <= self.B // 2 and self._one_system():
            self._step_rows(sup, idx)  # the batch compacted to the runs still going
            return
        t, q, T = self.t, self.q, self.T
        k1 = self._f(sup, q, self._u)
        target = np.minimum(sup.t_end, T)
        with np.errstate(all="ignore"):
            speed = np.max(np.abs(k1), axis=1)
            h = np.minimum(self.dt, target - t)
            h = np.where(speed * h > self.max_dq, self.max_dq / speed, h)
        lands = h >= target - t - self.min_dt  # this step ends the segment: land on t_end
        h = np.where(act, h, 0.0)
        stalled = act & (h < self.min_dt) & (t < T - 1e-12)
        if stalled.any():
            idx = np.flatnonzero(stalled)
            sup.fail(
                idx, [self._stalled(sup, i, f"its step fell below {self.min_dt:g} s") for i in idx]
            )
            act &= ~stalled
        h = np.where(act, h, 0.0)[:, None]
        k2 = self._f(sup, q + 0.5 * h * k1)
        k3 = self._f(sup, q + 0.5 * h * k2)
        k4 = self._f(sup, q + h * k3)
        with np.errstate(all="ignore"):
            q_new = q + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        bad = act & ~np.all(np.isfinite(q_new), axis=1)
        if bad.any():
            idx = np.flatnonzero(bad)
            sup.fail(idx, [sup.finite_trip(i, float(t[i]), q_new[i], None) for i in idx])
            act &= ~bad
        self.q = np.where(act[:, None], q_new, q)
        self.t = np.where(act, np.where(lands, target, t + h[:, 0]), t)
        self.steps += 1

    def _f_rows(self, sup: Supervisor, idx: np.ndarray, x: np.ndarray, u: np.ndarray | None):
        """q_dot of runs idx at their states x (len(idx), n) -- :meth:`_f` of those rows (the
        supervisor's law is evaluated on a full-size state array, the other rows as they are)."""
        if u is None:
            full = self.q.copy()
            full[idx] = x
            u = sup.inputs(full)[0][idx]
        with np.errstate(all="ignore"):
            f = np.einsum("...ij,...j->...i", self.system.B(x), u)
            if self.L0 is not None:
                f = f + self.system.momentum_drift(x, self.L0[idx])
            return f

    def _step_rows(self, sup: Supervisor, idx: np.ndarray) -> None:
        """:meth:`step` on the rows of the runs still going only (the same operations, row by
        row, as on the whole batch)."""
        t, q, T = self.t[idx], self.q[idx], self.T
        act = np.ones(len(idx), bool)
        k1 = self._f_rows(sup, idx, q, self._u[idx])
        target = np.minimum(sup.t_end[idx], T)
        with np.errstate(all="ignore"):
            speed = np.max(np.abs(k1), axis=1)
            h = np.minimum(self.dt, target - t)
            h = np.where(speed * h > self.max_dq, self.max_dq / speed, h)
        lands = h >= target - t - self.min_dt
        stalled = (h < self.min_dt) & (t < T - 1e-12)
        if stalled.any():
            bad_i = idx[stalled]
            why = f"its step fell below {self.min_dt:g} s"
            sup.fail(bad_i, [self._stalled(sup, i, why) for i in bad_i])
            act &= ~stalled
        h = np.where(act, h, 0.0)[:, None]
        k2 = self._f_rows(sup, idx, q + 0.5 * h * k1, None)
        k3 = self._f_rows(sup, idx, q + 0.5 * h * k2, None)
        k4 = self._f_rows(sup, idx, q + h * k3, None)
        with np.errstate(all="ignore"):
            q_new = q + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        bad = act & ~np.all(np.isfinite(q_new), axis=1)
        if bad.any():
            js = np.flatnonzero(bad)
            sup.fail(
                idx[js], [sup.finite_trip(int(idx[j]), float(t[j]), q_new[j], None) for j in js]
            )
            act &= ~bad
        self.q = self.q.copy()
        self.t = self.t.copy()
        self.q[idx] = np.where(act[:, None], q_new, q)
        self.t[idx] = np.where(act, np.where(lands, target, t + h[:, 0]), t)
        self.steps += 1

    def _stalled(self, sup: Supervisor, i: int, why: str) -> Trip:
        return stalled_trip(sup, i, float(self.t[i]), self.q[i], why)

    def info(self) -> dict[str, Any]:
        return {
            "integrator": "RK4 (vectorised, fixed step)",
            "dt": self.dt,
            "max_dq": self.max_dq,
            "steps": self.steps,
        }


@dataclass
class _Piece:
    """The accepted steps of one segment (kept up to date step by step)."""

    seg: Segment
    t0: float
    q0: np.ndarray
    ts: list[float] = field(default_factory=list)
    interpolants: list = field(default_factory=list)

    @property
    def t_stop(self) -> float:
        return self.ts[-1] if self.ts else self.t0

    def add(self, t: float, interp: Any) -> bool:
        """Keep a step that ends at t; False, keeping nothing, if t does not advance (scipy's
        OdeSolution takes strictly increasing times only)."""
        if not t > self.t_stop:
            return False
        self.ts.append(t)
        self.interpolants.append(interp)
        return True

    def sample(self, dt_out: float) -> tuple[np.ndarray, np.ndarray]:
        """States on the output grid inside the piece plus both of its end points."""
        t0, t1 = self.t0, self.t_stop
        if not self.interpolants:
            return np.array([t0]), self.q0[None, :].copy()
        grid = np.arange(np.ceil(t0 / dt_out - 1e-9) * dt_out, t1, dt_out)
        grid = grid[(grid > t0 + 1e-12) & (grid < t1 - 1e-12)]
        ts = np.concatenate([[t0], grid, [t1]])
        from scipy.integrate import OdeSolution

        sol = OdeSolution([t0, *self.ts], self.interpolants)
        qs = sol(ts).T
        qs[0] = self.q0  # exact end points, not interpolated ones
        return ts, qs


def _root(fn: Callable[[float, np.ndarray], float], interp: Any, t0: float, t1: float) -> float:
    """The first floating-point time at which the event fn, positive at the step's start t0 and
    not at its end t1, is <= 0 on the step's interpolant: brentq (solve_ivp's tolerance), then
    bisection within brentq's tolerance of its root, on whichever side the crossing lies.

    brentq's tolerance, 4 eps (1 + |t|) s, is absolute: on the steps of 1e-15 s of a blow-up
    (u ~ 1/D) the P2 margin changes by per cents within it, and a guard that stops "below the
    threshold" must stop there. The interpolant rounds the end points' states: where the event
    is already <= 0 at t0 on it the root is t0, where it is still > 0 at t1 the root is t1.
    """
    g = lambda s: fn(s, interp(s))  # noqa: E731
    if not g(t0) > 0:
        return t0
    if g(t1) > 0:
        return t1
    from scipy.optimize import brentq

    tol = 4 * _EPS
    x = float(brentq(g, t0, t1, xtol=tol, rtol=tol))
    # brentq stops with the crossing within tol (1 + |x|) of its root
    width = 2 * tol * (1 + abs(x))
    if g(x) > 0:
        a, b = x, x + width
        if not (b < t1 and not g(b) > 0):
            b = t1
    else:
        a, b = x - width, x
        if not (a > t0 and g(a) > 0):
            a = t0
    while True:  # g(a) > 0 >= g(b)
        m = 0.5 * (a + b)
        if not a < m < b:
            return b
        if g(m) > 0:
            a = m
        else:
            b = m


def closed_loop_rhs(
    controller: Controller, seg: Segment, system: ReducedSystem, L: float = 0.0
) -> Callable[[float, np.ndarray], np.ndarray]:
    """f(t, q) = B(q) u(q) (+ the drift of an angular momentum L) of the closed loop in one
    segment, ``system`` being the simulated robot (python-control's f(t, x))."""

    def rhs(t: float, q: np.ndarray) -> np.ndarray:
        u, _ = controller.command(q, seg)
        return system.B(q) @ u

    if L == 0.0:
        return rhs

    def with_momentum(t: float, q: np.ndarray) -> np.ndarray:
        return rhs(t, q) + system.momentum_drift(q, L)

    return with_momentum


class ReferencePlant:
    """One run of the reduced model on DOP853 with root finding (see the module docstring).

    Parameters
    ----------
    system
        the reduced model of the simulated robot (it may differ from the controller's).
    T
        length of the run [s].
    rtol, atol
        DOP853 tolerances.
    L0
        angular momentum about the centre of mass [kg m^2/s].
    """

    B = 1

    def __init__(
        self, system: ReducedSystem, T: float, *, rtol: float, atol: float, L0: float = 0.0
    ) -> None:
        self.system = system
        self.L0 = float(L0)
        self.T = float(T)
        self.rtol, self.atol = float(rtol), float(atol)
        self.t, self.q = 0.0, np.zeros(len(system.coordinates))
        self.pieces: list[_Piece] = []
        self._solver: DOP853 | None = None
        self._seg: Segment | None = None
        self._events: list[tuple[str, Callable[[float, np.ndarray], float]]] = []
        self._g: list[float] = []
        self._bad: list[float] = []

    def reset(self, sup: Supervisor) -> None:
        self.t, self.q = 0.0, np.array(sup.runs.q0[0], float)
        self.pieces = []
        self._solver = None

    def state(self) -> tuple[np.ndarray, np.ndarray]:
        return np.array([self.t]), self.q[None, :]

    def apply(self, u: np.ndarray, sup: Supervisor) -> None:
        pass  # the law is evaluated inside the integrator

    def at_end(self) -> np.ndarray:
        return np.array([self.t >= self.T - 1e-12])

    def _begin_piece(self, sup: Supervisor) -> None:
        seg = sup.segments[0]
        field = closed_loop_rhs(sup.controllers[0], seg, self.system, self.L0)
        bad = self._bad

        def rhs(t: float, q: np.ndarray) -> np.ndarray:
            f = field(t, q)
            if not np.all(np.isfinite(f)):
                bad.append(float(t))
            return f

        t_end = min(float(sup.t_end[0]), self.T)
        self.pieces.append(_Piece(seg, self.t, self.q.copy()))
        from scipy.integrate import DOP853

        self._solver = DOP853(rhs, self.t, self.q, t_end, rtol=self.rtol, atol=self.atol)
        self._seg = seg
        self._events = sup.continuous_events(0)
        self._g = [fn(self.t, self.q) for _, fn in self._events]

    def step(self, sup: Supervisor) -> None:
        seg = sup.segments[0]
        if self._solver is None or self._seg is not seg or self._solver.status != "running":
            self._begin_piece(sup)
        solver, piece = self._solver, self.pieces[-1]
        assert solver is not None
        self._bad.clear()
        message = solver.step()
        if solver.status == "failed":
            # DOP853's only failure: the step it needs is below its floor (the last accepted
            # one is t - t_old; none yet in this piece: NaN)
            h = solver.t - solver.t_old if solver.t_old is not None else math.nan
            detail = f"DOP853: {str(message).rstrip('.')}"
            sup.fail([0], [self._failed(sup, detail, bool(self._bad), h)])
            return
        t_new, y_new = float(solver.t), solver.y.copy()
        if not (np.all(np.isfinite(y_new)) and np.all(np.isfinite(solver.f))):
            detail = "the state or its derivative is not finite"
            sup.fail([0], [self._failed(sup, detail, False, t_new - self.t)])
            return
        if not t_new > self.t:
            detail = f"its step to t = {t_new!r} s did not advance time"
            sup.fail([0], [self._failed(sup, detail, False, t_new - self.t)])
            return
        interp = solver.dense_output()
        g_new = [fn(t_new, y_new) for _, fn in self._events]
        hits = [i for i in range(len(self._events)) if self._g[i] >= 0 and g_new[i] <= 0]
        if hits:
            roots = {i: _root(self._events[i][1], interp, self.t, t_new) for i in hits}
            first = min(roots, key=roots.get)
            t_root = roots[first]
            if piece.add(t_root, interp):
                self.t, self.q = t_root, np.asarray(interp(t_root), float)
            # else the event lies at the step's start, the last accepted state (self.t, self.q)
            self._solver = None
            if self._events[first][0] == "P2":
                sup.fail([0], [sup.p2_trip(0, self.t, self.q)])
            else:
                sup.end_segment(0, self.t, self.q)
            return
        piece.add(t_new, interp)
        self.t, self.q, self._g = t_new, y_new, g_new

    def _failed(self, sup: Supervisor, detail: str, non_finite_field: bool, h: float) -> Trip:
        """Why DOP853 could not continue from the last good state; h: the last step [s]."""
        t, q, seg = self.t, self.q, sup.segments[0]
        with np.errstate(all="ignore"):
            u, det = sup.controllers[0].command(q, seg)
        trip = sup.finite_trip(0, t, q, u)
        if trip is not None:
            return trip
        if non_finite_field:
            detail = (
                f"{detail} The closed-loop vector field B(q) u was not finite at "
                f"t = {self._bad[-1]:.6g} s"
            )
        # the floor under DOP853's step: ten spacings of floating-point numbers at t
        floor = 10.0 * float(np.spacing(t))
        details: dict[str, Any] = {"step_size": num(h), "step_floor": floor}
        near = ""
        mu = sup.normalised_margin(0, q)
        if mu is not None:
            details["normalised_margin"] = num(mu)
            near = (
                f" The normalised P2 margin is {mu:.3g} here, above simulation.singular_threshold"
                f" = {sup.threshold:g}: the stage-1 input grows like 1/det(R1), and the D = 0 "
                "curve lies closer in time than t can resolve; a larger threshold stops the "
                "run as singular_P2 before the step collapses."
                if 0 <= mu < _NEAR_P2
                else f" The normalised P2 margin is {mu:.3g} here."
            )
        msg = (
            f"the ODE integrator stalled at t = {t:.10g} s in stage {int(seg.stage)} ({detail}; "
            f"the last accepted step: {h:.3g} s, DOP853's floor on the step at t: {floor:.3g} s, "
            f"ten spacings of floating-point numbers); state "
            f"{format_state(sup.coordinates, q)}; input u = "
            f"({', '.join(f'{float(v):.3g}' for v in u)}), det of the decoupling matrix = "
            f"{float(det):.3g}.{near} The trajectory up to t is saved."
        )
        reason = Reason.NON_FINITE if non_finite_field else Reason.INTEGRATION_FAILED
        return Trip(reason, msg, t, q.copy(), int(seg.stage), sup.coordinates, details)

    def trajectory(
        self, sup: Supervisor, dt_out: float
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Samples on the output grid of every piece plus its end points: t, q, u, stage."""
        ts_l, qs_l, st_l, seg_of = [], [], [], []
        for piece in self.pieces:
            ts_p, qs_p = piece.sample(dt_out)
            ts_l.append(ts_p)
            qs_l.append(qs_p)
            st_l.append(np.full(len(ts_p), int(piece.seg.stage)))
            seg_of.extend([piece.seg] * len(ts_p))
        if not self.pieces:  # stopped before the first step
            ts_l, qs_l = [np.array([self.t])], [self.q[None].copy()]
            st_l, seg_of = [np.array([int(sup.stage[0])])], [sup.segments[0]]
        ts, qs, stages = np.concatenate(ts_l), np.concatenate(qs_l), np.concatenate(st_l)
        us = np.empty((len(ts), len(self.system.inputs)))
        for k, sg in enumerate(seg_of):
            us[k] = sup.segment_input(0, qs[k], sg)
        return ts, qs, us, stages


__all__ = [
    "DT",
    "MAX_DQ",
    "MIN_DT",
    "RK4Plant",
    "ReferencePlant",
    "closed_loop_rhs",
    "stalled_trip",
    "step_budget",
]
