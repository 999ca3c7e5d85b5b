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
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.integrate import DOP853, OdeSolution
from scipy.optimize import brentq

from ...core.control import Controller
from ...core.stages import Segment
from ...core.systems.base import ReducedSystem
from ..status import Reason, Trip, format_state
from ..supervisor import Supervisor

#: brentq tolerance of the event roots (the one solve_ivp uses)
_EPS = np.finfo(float).eps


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
        dt: float = 1e-3,
        max_dq: float = 0.02,
        min_dt: float = 1e-9,
        max_steps: int | None = None,
        L0: np.ndarray | None = None,
    ) -> None:
        self.system = system
        self.L0 = L0
        self.B, self.T = B, float(T)
        self.dt, self.max_dq, self.min_dt = float(dt), float(max_dq), float(min_dt)
        self.max_steps = int(20 * T / dt) + 100 if max_steps is None else int(max_steps)
        self.t = np.zeros(B)
        self.q = np.zeros((B, 3))
        self.steps = 0
        self._u = np.zeros((B, 2))

    def reset(self, sup: Supervisor) -> None:
        self.t = np.zeros(self.B)
        self.q = np.array(sup.runs.q0, float)

    def state(self) -> tuple[np.ndarray, np.ndarray]:
        return self.t, self.q

    def apply(self, u: np.ndarray, sup: Supervisor) -> None:
        self._u = u

    def at_end(self) -> np.ndarray:
        return self.t >= self.T - 1e-12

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

    def step(self, sup: Supervisor) -> None:
        act = sup.active.copy()
        if self.steps >= self.max_steps:
            idx = np.flatnonzero(act)
            sup.fail(idx, [self._stalled(sup, i, "the step budget ran out") for i in idx])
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

    def _stalled(self, sup: Supervisor, i: int, why: str) -> Trip:
        msg = (
            f"the batch integrator stalled at t = {self.t[i]:.6g} s in stage {sup.stage[i]}: "
            f"{why}; state {format_state(sup.coordinates, self.q[i])}"
        )
        return Trip(
            Reason.STEP_COLLAPSED,
            msg,
            float(self.t[i]),
            self.q[i].copy(),
            int(sup.stage[i]),
            sup.coordinates,
        )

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
        self.t, self.q = 0.0, np.zeros(3)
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
            sup.fail([0], [self._failed(sup, str(message), bool(self._bad))])
            return
        t_new, y_new = solver.t, solver.y.copy()
        if not (np.all(np.isfinite(y_new)) and np.all(np.isfinite(solver.f))):
            sup.fail([0], [self._failed(sup, "the state or its derivative is not finite", False)])
            return
        interp = solver.dense_output()
        g_new = [fn(t_new, y_new) for _, fn in self._events]
        hits = [i for i in range(len(self._events)) if self._g[i] >= 0 and g_new[i] <= 0]
        if hits:
            roots = {}
            for i in hits:
                fn = self._events[i][1]
                roots[i] = brentq(
                    lambda s, fn=fn, interp=interp: fn(s, interp(s)),
                    solver.t_old,
                    t_new,
                    xtol=4 * _EPS,
                    rtol=4 * _EPS,
                )
            first = min(roots, key=roots.get)
            t_root = float(roots[first])
            piece.ts.append(t_root)
            piece.interpolants.append(interp)
            self.t, self.q = t_root, np.asarray(interp(t_root), float)
            self._solver = None
            if self._events[first][0] == "P2":
                sup.fail([0], [sup.p2_trip(0, self.t, self.q)])
            else:
                sup.end_segment(0, self.t, self.q)
            return
        piece.ts.append(float(t_new))
        piece.interpolants.append(interp)
        self.t, self.q, self._g = float(t_new), y_new, g_new

    def _failed(self, sup: Supervisor, detail: str, non_finite_field: bool) -> Trip:
        """Why DOP853 could not continue from the last good state."""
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
        msg = (
            f"the ODE integrator stopped at t = {t:.6g} s in stage {int(seg.stage)} ({detail}); "
            f"state {format_state(sup.coordinates, q)}; input u = "
            f"({', '.join(f'{float(v):.3g}' for v in u)}), det of the decoupling matrix = "
            f"{float(det):.3g}. The trajectory up to t is saved."
        )
        reason = Reason.NON_FINITE if non_finite_field else Reason.INTEGRATION_FAILED
        return Trip(reason, msg, t, q.copy(), int(seg.stage), sup.coordinates)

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
        us = np.empty((len(ts), 2))
        for k, sg in enumerate(seg_of):
            us[k] = sup.segment_input(0, qs[k], sg)
        return ts, qs, us, stages


__all__ = ["RK4Plant", "ReferencePlant", "closed_loop_rhs"]
