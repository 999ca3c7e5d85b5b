"""The one supervisor of B closed-loop runs: schedule segments and events, guards, statuses.

Every plant -- the reduced model's RK4 batch and its DOP853 reference integrator, MuJoCo on
MjData or on ``mujoco.batch`` -- is driven by this class; a single run is a batch of one. Per run
it keeps the schedule's state machine (each run has its own schedule object), the stage, whether
the run is still going and, once it stops, why (:class:`~vcc_mj.sim.status.Trip`).

The guards, each written once
-----------------------------
* **non-finite** state or input;
* **joint jump** (MuJoCo): the actuated joints moved faster than ``joint_speed_limit`` between two
  checks -- the servos are clamped to ``u_max``, so that is a numerical instability, not P2;
* **P2 margin**: stage 1 approaches a singularity of R1 before convergence (Section 2.2, the
  D = 0 curves of Fig. 5). ``det(R1)/H`` removes the zero that P1 expects at H = 0, so it crosses
  zero exactly on a D = 0 curve. Its size depends on the robot and the units, so the guard
  compares the *normalised* margin

      mu(q) = side * (det(R1)/H)(q) / max(|value at the stage-1 start|, |value at the target|)

  with ``singular_threshold`` (``side``: the sign where stage 1 started). mu is at most 1 at the
  start and falls below the threshold before the margin changes sign, so a run is stopped on the
  near side of the singular curve. The target term (the P1 limit at q_r, eq. 45) keeps a start
  that is itself almost on a singular curve from normalising itself to 1. The guard watches stage
  1 until :func:`~vcc_mj.core.schedules.stage1_converged` holds; after that det(R1) -> 0 is P1's
  expected zero. Stages 0 and 2 use R2, the identity for the paper's systems;
* **diverged**: |u| beyond ``u_cap`` (the batch integrator would crawl);
* **saturation** (counted, not stopping): instants with a commanded |u_i| > ``u_max``;
* plant faults reported through :meth:`Supervisor.fail` (MuJoCo warnings, a stalled or failed
  integrator) with the plant's message.

The guards are written for arrays over the runs. Numpy costs ~1 us per operation on arrays of
one run, more than the arithmetic of a guard, so a single run (B = 1) is checked on plain floats
at the instants where no guard trips (``Supervisor._check_one``: the same tests and bookkeeping,
held equal to three copies of the run by tests/test_fast_path.py); an instant where one trips is
left to the array code, trips and messages included.

How a plant drives it
---------------------
::

    sup.start(t0, q0)                   # first segments; a singular stage-1 start trips
    loop:  sup.update(t, q)             # segments that are due (t_end or event) advance
           u, det = sup.inputs(q)       # the controller of each run's segment
           sup.check(t, q, u, det)      # the guards; tripped runs stop
           ... the plant advances the runs that are still ``active``
    sup.finish(...)                     # runs that reached the end

A root-finding integrator asks for :meth:`Supervisor.continuous_events` instead and ends
segments exactly with :meth:`Supervisor.end_segment`.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..core.control import Controller, reference_margin
from ..core.floatmath import div_quiet
from ..core.schedules import CyclesSchedule, FixedSchedule, Schedule, stage1_converged
from ..core.stages import Segment, Stage
from .status import Reason, Status, Trip, format_state, num


@dataclass(frozen=True)
class GuardLimits:
    """Thresholds of the guards (see the module docstring).

    Attributes
    ----------
    singular_threshold
        stop stage 1 when the normalised P2 margin falls below this.
    H_tol, F_tol
        stage 1 has converged once |H| <= H_tol and |F - F0| <= F_tol.
    u_max
        actuator speed range for the saturation count [input units]; None: not counted.
    joint_speed_limit
        largest believable speed of the actuated coordinates between two checks; None: off.
    u_cap
        a run whose |u| exceeds this has diverged; None: off.
    """

    singular_threshold: float = 1e-3
    H_tol: float = 1e-6
    F_tol: float = 1e-6
    u_max: float | None = None
    joint_speed_limit: float | None = None
    u_cap: float | None = None


@dataclass(frozen=True)
class Tolerance:
    """When a run that reached its end counts as converged.

    Attributes
    ----------
    theta
        largest |theta - theta_r| [rad] (the last coordinate; wrapped if it is an angle).
    joints
        largest error of each actuated coordinate [rad or m].
    """

    theta: float = 1e-3
    joints: float = 1e-3

    def within(self, err: np.ndarray) -> np.ndarray:
        """Whether errors ``err`` (..., n) -- body angle last, wrapped where it is an angle --
        are within tolerance: the one definition of "at the target" that a run's status, the
        start-at-target check, a batch's early stop and the environments' success share."""
        err = np.abs(np.asarray(err, float))
        return (err[..., -1] <= self.theta) & np.all(err[..., :-1] <= self.joints, axis=-1)


@dataclass
class Runs:
    """B closed-loop runs of one scenario, ready to be supervised.

    Attributes
    ----------
    controller
        evaluates every run at once (array-valued parameters or gains where they vary).
    controllers
        one scalar controller per run (schedules, messages and events read single states).
    schedules
        one schedule object per run.
    q0
        initial states, shape (B, n_q).
    T
        length of the runs [s].
    varied
        whether parameters or gains differ between runs (then ``controller`` has array values).
    """

    controller: Controller
    controllers: list[Controller]
    schedules: list[Schedule]
    q0: np.ndarray
    T: float
    varied: bool = False
    #: angular momentum each run starts with about its centre of mass [kg m^2/s], (B,) or None
    L0: np.ndarray | None = None

    @property
    def B(self) -> int:
        return len(self.schedules)


_NAN = float("nan")
_STAGE1 = int(Stage.STAGE1)  # a plain int: comparing an int array with an IntEnum is slow

#: Up to this many runs, a bool array is reduced in Python (``b.any()`` costs ~1 us, most of a
#: single run's guard)
_FEW = 8


def _per_run(t: np.ndarray | float, B: int) -> np.ndarray:
    """t as a (B,) array (plants hand over one already; broadcast_to costs ~10 us)."""
    if isinstance(t, np.ndarray) and t.shape == (B,):
        return t
    return np.broadcast_to(np.asarray(t, float), (B,))


def _below(x: float, bound: float) -> str:
    """x with the digits it takes to read as different from ``bound`` (printed with :g): a
    margin of 0.00099 below a threshold of 0.001 must not print as "0.001 < 0.001"."""
    if not np.isfinite(x):
        return f"{x:g}"
    for digits in range(3, 18):
        text = f"{x:.{digits}g}"
        if float(text) != float(f"{bound:g}"):
            return text
    return repr(float(x))


def any_true(b: np.ndarray) -> bool:
    """b.any() of a bool array over runs, cheaper for a few runs."""
    return True in b.tolist() if len(b) <= _FEW else bool(b.any())


def all_true(b: np.ndarray) -> bool:
    """b.all() of a bool array over runs, cheaper for a few runs."""
    return False not in b.tolist() if len(b) <= _FEW else bool(b.all())


def row_max(x: np.ndarray) -> np.ndarray:
    """Largest entry of each row of x (runs, columns); NaN if any is (np.maximum of the columns,
    folded in order: the same numbers for two columns as the paper robots' pairwise maximum)."""
    out = x[:, 0]
    for j in range(1, x.shape[1]):
        out = np.maximum(out, x[:, j])
    return out


def _row_any(b: np.ndarray) -> np.ndarray:
    """Whether any entry of each row of the bool array b (runs, columns) is set."""
    out = b[:, 0]
    for j in range(1, b.shape[1]):
        out = out | b[:, j]
    return out


def _nonzero(b: np.ndarray) -> np.ndarray:
    """np.flatnonzero(b) of a bool array (an empty int array without a call when none is set)."""
    return np.flatnonzero(b) if any_true(b) else _NO_RUNS


_NO_RUNS = np.zeros(0, int)
_NO_RUNS.flags.writeable = False
_ONE_RUN = np.zeros(1, int)  # the one run of a batch of one
_ONE_RUN.flags.writeable = False


class Supervisor:
    """Schedules, guards and statuses of B runs (see the module docstring).

    Parameters
    ----------
    runs
        the runs: controllers, schedules, initial states, length.
    limits
        thresholds of the guards.
    tolerance
        when a run that reached its end has converged.
    """

    def __init__(self, runs: Runs, limits: GuardLimits, tolerance: Tolerance | None = None) -> None:
        self.runs = runs
        self.limits = limits
        self.tolerance = Tolerance() if tolerance is None else tolerance
        self.B = B = runs.B
        self.T = float(runs.T)
        self.controller = runs.controller
        self.controllers = runs.controllers
        self.schedules = runs.schedules
        self.system = runs.controller.system
        self.coordinates: tuple[str, ...] = tuple(self.system.coordinates)
        self.inputs_names: tuple[str, ...] = tuple(self.system.inputs)
        #: sizes read from the system: coordinates q (the actuated joints, then the body angle)
        #: and inputs u
        self.n_q, self.n_u = len(self.coordinates), len(self.inputs_names)
        #: the actuated joints are every coordinate but the last (the body angle)
        self.n_joints = self.n_q - 1
        #: the single run's float fast path is written out for the paper's sizes (n = 3, m = 2)
        self._fast_one = B == 1 and (self.n_q, self.n_u) == (3, 2)
        self.varied = runs.varied
        self.threshold = float(limits.singular_threshold)
        self.H_tol, self.F_tol = float(limits.H_tol), float(limits.F_tol)
        if runs.varied:
            self.m_target = np.array([reference_margin(c) for c in runs.controllers])
        else:
            self.m_target = np.full(B, reference_margin(runs.controllers[0]))
        # per-run state
        self.segments: list[Segment] = [Segment(Stage.STAGE1, self.T)] * B
        #: segments each run has entered: a change is a switch of segment, where the inputs may
        #: jump (a plant's servo feed-forward takes no slope across it)
        self.segment_count = np.zeros(B, int)
        self.stage = np.ones(B, int)
        self.t_end = np.full(B, self.T)
        self.holding = np.zeros(B, bool)
        self.active = np.ones(B, bool)
        self.ev_prev = np.full(B, _NAN)
        self.trips: list[Trip | None] = [None] * B
        #: outcome of the runs that reached their end (set by :meth:`conclude`)
        self.outcomes: list[tuple[Status, Reason | None, str | None] | None] = [None] * B
        self.stage1_timed_out = np.zeros(B, bool)
        self.events: list[list[dict[str, Any]]] = [[] for _ in range(B)]
        self.switch_times: list[list[float]] = [[] for _ in range(B)]
        self._groups: dict[tuple, np.ndarray] | None = None
        #: joint-move segments with their per-run references, by group (reset with _groups)
        self._refs: dict[tuple, Segment] = {}
        self._active_idx: np.ndarray | None = None
        #: active runs that are not holding (update's runs) and those of them with an event
        self._moving_idx: np.ndarray | None = None
        self._with_event: np.ndarray | None = None
        # the moving runs and, per event family, their positions there and one event: kept
        # while _moving() returns that same array (it makes a new one when a segment changes)
        self._ev_plan: tuple[np.ndarray, list[tuple[np.ndarray, Any]]] | None = None
        self._due_margin = 1e-9 * max(1.0, self.T)
        self._no_det = np.full(B, _NAN)
        # P2 guard, per run
        self._side = np.ones(B)
        self._scale = np.full(B, _NAN)
        self._m_start = np.full(B, _NAN)
        self._t_start = np.full(B, _NAN)
        self._first_start: list[dict[str, Any] | None] = [None] * B
        self.min_margin = np.full(B, np.inf)
        self.t_min_margin = np.full(B, _NAN)
        # joint-jump guard
        self._last_t = np.full(B, _NAN)
        self._last_q = np.full((B, self.n_q), _NAN)
        # diagnostics
        self.peak_u = np.zeros((B, self.n_u))
        self.n_checked = np.zeros(B, int)
        self.n_saturated = np.zeros(B, int)
        self.saturated_per_input = np.zeros((B, self.n_u), int)
        self.first_saturation = np.full(B, _NAN)
        self.last_saturation = np.full(B, _NAN)
        self.switch_time = np.full(B, _NAN)
        self.H_switch = np.full(B, _NAN)
        self.F_switch = np.full(B, _NAN)
        self.N_switch = np.full(B, _NAN)
        self.N_start = np.full(B, _NAN)
        self.N_excursion = np.zeros(B)
        self.converged_time = np.full(B, _NAN)
        #: runs that started within tolerance of their target: nothing to do, converged at t0
        self.at_target_start = np.zeros(B, bool)
        #: travel of each actuated joint over the run (sum of |dq| between supervised instants)
        self.joint_path = np.zeros((B, self.n_joints))
        self._path_q = np.full((B, self.n_joints), _NAN)
        self._one_run = self._one_run_views()

    def _one_run_views(self) -> tuple[memoryview, ...] | None:
        """One run (:meth:`_check_one`): the arrays it reads and writes as memoryviews,
        indexed [0] or [0, j] -- a float at half numpy's cost (the arrays are never
        replaced); None for a batch."""
        if not self._fast_one:
            return None
        arrays = (self.active, self.stage, self._last_t, self._last_q, self._path_q)
        arrays += (self.joint_path, self.peak_u, self.N_excursion, self.n_checked)
        return tuple(memoryview(a) for a in arrays)

    def __getstate__(self) -> dict[str, Any]:
        return {**self.__dict__, "_one_run": None}  # memoryviews do not pickle

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self._one_run = self._one_run_views()

    # ---- status ----------------------------------------------------------------------------
    def active_indices(self) -> np.ndarray:
        """Indices of the runs still going."""
        if self._active_idx is None:
            self._active_idx = np.flatnonzero(self.active)
        return self._active_idx

    def outcome(self, i: int) -> tuple[Status | None, Reason | None, str | None]:
        """(status, reason, message) of run i; status None while it is still going."""
        trip = self.trips[i]
        if trip is not None:
            return trip.status, trip.reason, trip.message
        return self.outcomes[i] or (None, None, None)

    @property
    def status(self) -> list[Status | None]:
        return [self.outcome(i)[0] for i in range(self.B)]

    @property
    def reason(self) -> list[Reason | None]:
        return [self.outcome(i)[1] for i in range(self.B)]

    def conclude(self, q: np.ndarray) -> None:
        """Judge the runs that reached their end (no trip) at their final states q (B, 3):
        converged if every coordinate is within :attr:`tolerance`, otherwise not converged with
        the reason the schedule or the plant gives."""
        err = self.errors(np.asarray(q, float))
        tol = self.tolerance
        theta_name = self.coordinates[-1]
        for i in range(self.B):
            if self.trips[i] is not None:
                continue
            e_th = abs(float(err[i, -1]))
            e_j = np.abs(err[i, :-1])
            if tol.within(err[i]):
                self.outcomes[i] = (Status.CONVERGED, None, None)
                continue
            worst = int(np.argmax(e_j))
            off = (
                f"|{theta_name} - {theta_name}_r| = {e_th:.3g} (tolerance.theta = {tol.theta:g})"
                if e_th > tol.theta
                else f"|{self.coordinates[worst]} - target| = {e_j[worst]:.3g} "
                f"(tolerance.joints = {tol.joints:g})"
            )
            reason, why = self._why_not(i)
            self.outcomes[i] = (Status.NOT_CONVERGED, reason, f"not converged: {off}; {why}")

    def _why_not(self, i: int) -> tuple[Reason, str]:
        L0 = self.runs.L0
        if L0 is not None and L0[i] != 0:
            return Reason.ANGULAR_MOMENTUM, (
                f"the robot carries angular momentum {L0[i]:.3g} kg m^2/s about its centre of "
                "mass: no joint motion holds a posture, the body keeps turning"
            )
        if self.stage1_timed_out[i]:
            return Reason.STAGE_TIMED_OUT, (
                "the last stage 1 ended at its time limit (schedule.Ts_max), not at "
                "convergence (|H| <= H_tol and |F - F0| <= F_tol)"
            )
        sched = self.schedules[i]
        if isinstance(sched, CyclesSchedule) and sched.log and not sched.log[-1]["another_cycle"]:
            last = sched.log[-1]
            if sched.cycles >= sched.max_cycles:
                return Reason.CYCLES_EXHAUSTED, (
                    f"the schedule ran its schedule.max_cycles = {sched.max_cycles} cycles"
                )
            if not last["time_left"]:
                took = last["t"] - sched.log[-2]["t"] if len(sched.log) > 1 else last["t"]
                return Reason.NO_TIME_LEFT, (
                    f"at t = {last['t']:.4g} s (|{self.coordinates[-1]} - "
                    f"{self.coordinates[-1]}_r| = {abs(last['theta_error']):.3g} rad then) another "
                    f"VCC cycle, the last of which took {took:.3g} s, would not have fitted in "
                    f"the {self.T - last['t']:.3g} s left of simulation.T = {self.T:g} s"
                )
            if abs(last["theta_error"]) > sched.theta_tol:
                return Reason.STALLED, self._stalled(sched, last)
        if isinstance(sched, FixedSchedule) and np.isfinite(self.switch_time[i]):
            return Reason.RUN_ENDED, (
                f"the fixed switch at t = {self.switch_time[i]:.4g} s (schedule.Ts) left "
                f"|H| = {abs(self.H_switch[i]):.3g} and |F - F0| = {abs(self.F_switch[i]):.3g}, "
                "which stage 2 carries into the final posture (the paper's problem P3); "
                "schedule.kind: event or cycles switches on the state instead"
            )
        return Reason.RUN_ENDED, (
            f"the run ended at simulation.T = {self.T:g} s before the target was reached"
        )

    def _stalled(self, sched: CyclesSchedule, last: dict[str, Any]) -> str:
        """Why a cycles (or global) schedule stopped trying while the body angle was off."""
        if last.get("no_loop"):
            why = (
                "no loop of the joints fits: on both sides of the target the loop's N leg "
                "would bring stage 1 near a P2 singular curve, or it would not reduce the "
                f"error within schedule.loop_max_travel = {sched.loop_max_travel:g}"
            )
        elif "plan" in last:  # the global schedule's planned legs
            why = (
                f"the planner found no plan of joint legs within schedule.max_turns = "
                f"{getattr(sched, 'max_turns', math.nan)} that reduces the error"
            )
        else:
            why = "the schedule found no further cycle to run"
        if "plan" not in last:
            why += "; schedule.kind: global (docs/global.md) plans any start to any target"
        return (
            f"the run stalled at t = {last['t']:.4g} s with |{self.coordinates[-1]} - "
            f"{self.coordinates[-1]}_r| = {abs(last['theta_error']):.3g} rad and held that "
            f"posture for the remaining {self.T - last['t']:.3g} s of simulation.T = "
            f"{self.T:g} s: {why}"
        )

    def fail(self, idx: np.ndarray | list[int], trips: list[Trip]) -> None:
        """Stop runs ``idx`` (still active ones only) with their trips."""
        for i, trip in zip(np.asarray(idx, int), trips, strict=True):
            if self.active[i]:
                self.active[i] = False
                self.trips[i] = trip
                self.events[i].append(trip.event())
                self._invalidate()

    def _invalidate(self) -> None:
        """Forget the cached index sets: a run has stopped."""
        self._groups = self._active_idx = self._moving_idx = self._with_event = None
        self._refs = {}

    def finish(self, idx: np.ndarray | list[int]) -> None:
        """Runs ``idx`` have reached their end (status stays as it is)."""
        idx = np.asarray(idx, int)
        if len(idx):
            self.active[idx] = False
            self._invalidate()

    def interrupt(self, t: np.ndarray | float, message_of: Any) -> None:
        """Ctrl-C or SIGTERM: every active run stops, interrupted, at its time ``t``."""
        t = np.broadcast_to(np.asarray(t, float), (self.B,))
        idx = np.flatnonzero(self.active)
        trips = []
        for i in idx:
            msg = (
                f"interrupted by {message_of} at t = {t[i]:.6g} s; the partial trajectory up "
                "to that time is saved"
            )
            trips.append(
                Trip(
                    Reason.INTERRUPTED,
                    msg,
                    float(t[i]),
                    np.full(self.n_q, _NAN),
                    int(self.stage[i]),
                    self.coordinates,
                    status=Status.INTERRUPTED,
                )
            )
        self.fail(idx, trips)

    # ---- segments ----------------------------------------------------------------------------
    def start(self, t0: float, q0: np.ndarray) -> None:
        """First segment of every run at (t0, q0[i]); a stage-1 start on a singular curve trips."""
        q0 = np.asarray(q0, float)
        self.N_start[:] = np.asarray(self.system.N(q0), float) * np.ones(self.B)
        err = self.errors(q0)
        tol = self.tolerance
        self.at_target_start = tol.within(err)
        self._path_q[:] = np.broadcast_to(q0, (self.B, self.n_q))[:, : self.n_joints]
        for i, schedule in enumerate(self.schedules):
            if self.at_target_start[i]:
                # nothing to do: stage 2 holds the target (its input is 0 there); the loop ends
                # the run at t0, converged, instead of a departure that comes back off target
                self._enter(i, t0, q0[i], Segment(Stage.STAGE2, self.T))
                self.holding[i] = True
                self.events[i].append({"kind": "at_target", "t": float(t0)})
                continue
            self._enter(i, t0, q0[i], schedule.start(t0, q0[i]))
        self._begin_stage1(np.flatnonzero(self.stage == Stage.STAGE1), t0, q0)

    def _enter(self, i: int, t: float, qi: np.ndarray, seg: Segment) -> None:
        self.segments[i] = seg
        self.segment_count[i] += 1
        self.stage[i] = int(seg.stage)
        self.t_end[i] = min(seg.t_end, self.T)
        self.ev_prev[i] = float(seg.event(qi)) if seg.event is not None else _NAN
        self._groups = self._moving_idx = self._with_event = None
        self._refs = {}

    def _advance(self, i: int, t: float, qi: np.ndarray) -> Segment | None:
        """End run i's segment at (t, qi); returns the old segment if the stage changed."""
        seg = self.segments[i]
        nxt = self.schedules[i].advance(float(t), qi.copy(), seg)
        if nxt is None:
            self.holding[i] = True
            self.t_end[i] = self.T
            self._moving_idx = self._with_event = None
            return None
        if (
            seg.stage == Stage.STAGE1
            and nxt.stage != Stage.STAGE1
            and np.isnan(self.switch_time[i])
        ):
            s = self.controllers[i].system
            self.switch_time[i] = t
            self.H_switch[i] = float(s.H(qi))
            self.F_switch[i] = float(s.F(qi) - s.F0)
            self.N_switch[i] = float(s.N(qi) - s.N0)
        if nxt.stage != seg.stage:
            self.switch_times[i].append(float(t))
        self._enter(i, t, qi, nxt)
        return seg if nxt.stage != seg.stage else None

    def update(self, t: np.ndarray | float, q: np.ndarray) -> list[tuple[int, Segment]]:
        """End the segments that are due at (t, q) -- their ``t_end`` or their event crossing
        zero since the last call -- and start the next ones.

        Returns
        -------
        list of (run, old segment)
            the runs whose stage changed (a recorder samples the old stage's end there).
        """
        idx, with_event = self._moving()
        if not len(idx):
            return []
        t = _per_run(t, self.B)
        if self.B == 1 and not self.varied:
            ending, crossed = self._due_one(float(t[0]), q, bool(len(with_event)))
        else:
            ending, crossed = self._due(t, q, idx, with_event)
        if not len(ending):
            return []
        changed = []
        for j in ending:
            i = int(idx[j])
            seg = self.segments[i]
            if seg.stage == Stage.STAGE1 and seg.event is not None and seg.leg is None:
                # ended by its time limit, not by its event: stage 1 did not converge
                self.stage1_timed_out[i] = not (crossed is not None and crossed[j])
            old = self._advance(i, float(t[i]), q[i])
            if old is not None:
                changed.append((i, old))
        new1 = [i for i, _ in changed if self.stage[i] == Stage.STAGE1]
        if new1:
            self._begin_stage1(np.array(new1), t, q)
        return changed

    def _due(
        self, t: np.ndarray, q: np.ndarray, idx: np.ndarray, with_event: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray | None]:
        """Positions in idx (the moving runs) of the segments that end at (t, q), and where
        each run's event crossed zero (None: no run has an event); the events' last values
        move on to these."""
        every = len(idx) == self.B
        ti = t if every else t[idx]
        due = ti >= (self.t_end if every else self.t_end[idx]) - self._due_margin
        if len(with_event):  # runs without an event have NaN values: nothing crosses
            ev = self._event_values(q, idx)
            prev = self.ev_prev if every else self.ev_prev[idx]
            crossed = (prev > 0) & (ev <= 0)
            self.ev_prev[idx] = np.where(np.isnan(ev), prev, ev)
            due |= crossed
        else:
            crossed = None
        return _nonzero(due & (ti < self.T - 1e-12)), crossed

    def _due_one(
        self, t: float, q: np.ndarray, with_event: bool
    ) -> tuple[np.ndarray, np.ndarray | None]:
        """:meth:`_due` of a single moving run on plain floats (the same tests: numpy's
        comparisons of float64 are Python's), without numpy's ~1 us per operation on arrays of
        one run."""
        due = t >= float(self.t_end[0]) - self._due_margin
        crossed = None
        if with_event:
            ev = self._event_values(q, _ONE_RUN).item()
            prev = float(self.ev_prev[0])
            hit = prev > 0 and ev <= 0
            if ev == ev:  # NaN keeps the last value
                self.ev_prev[0] = ev
            due = due or hit
            crossed = np.array([hit])
        return (_ONE_RUN if due and t < self.T - 1e-12 else _NO_RUNS), crossed

    def _moving(self) -> tuple[np.ndarray, np.ndarray]:
        """The active runs that do not hold their last segment, and those of them whose segment
        has an event."""
        if self._moving_idx is None:
            idx = self.active_indices()
            self._moving_idx = idx[~self.holding[idx]]
            self._with_event = np.array(
                [i for i in self._moving_idx if self.segments[i].event is not None], int
            )
        assert self._with_event is not None
        return self._moving_idx, self._with_event

    def end_segment(self, i: int, t: float, q: np.ndarray) -> Segment | None:
        """End run i's segment at (t, q), where a root-finding plant located its event."""
        q = np.asarray(q, float)
        if self.segments[i].stage == Stage.STAGE1 and self.segments[i].leg is None:
            self.stage1_timed_out[i] = False
        old = self._advance(i, t, q)
        if self.stage[i] == Stage.STAGE1 and old is not None:
            tt = np.full(self.B, float(t))
            qq = np.broadcast_to(q, (self.B, self.n_q))
            self._begin_stage1(np.array([i]), tt, qq)
        return old

    def _event_values(self, q: np.ndarray, idx: np.ndarray) -> np.ndarray:
        """Event function of each run's segment at q[idx] (NaN where there is none)."""
        if len(idx) == 1 and not self.varied:  # one run: its event of its one state
            ev = self.segments[idx[0]].event
            if ev is None:
                return np.array([_NAN])
            with np.errstate(all="ignore"):
                return np.array([float(ev(q[idx[0]]))])
        out = np.full(len(idx), _NAN)
        for js, ev in self._event_plan(idx):
            with np.errstate(all="ignore"):
                if self.varied:  # the event of the batch's array-valued system, for every run
                    full = dataclasses.replace(ev, system=self.system)(q)
                    out[js] = np.asarray(full)[idx[js]]
                elif len(js) == 1:  # one state: the event without batch axes is cheaper
                    out[js[0]] = float(ev(q[idx[js[0]]]))
                else:
                    out[js] = np.asarray(ev(q[idx[js]]), float)
        return out

    def _event_plan(self, idx: np.ndarray) -> list[tuple[np.ndarray, Any]]:
        """How to evaluate the events of runs ``idx`` (the moving runs): groups of positions in
        idx with one event each, kept while idx is the same array (:meth:`_moving` makes a new
        one when a segment changes or a run stops). Events of one
        family (:meth:`~vcc_mj.core.stages.Event.family`) are one :meth:`stack` evaluation --
        the global schedule's legs, each with its own joint references, are one per instant
        instead of one per run; with an array-valued system (``varied``) runs share an
        evaluation only where their keys are equal."""
        if self._ev_plan is not None and self._ev_plan[0] is idx:
            return self._ev_plan[1]
        groups: dict[Any, list[int]] = {}
        for j, i in enumerate(idx.tolist()):
            ev = self.segments[i].event
            if ev is not None:
                groups.setdefault(ev.key() if self.varied else ev.family(), []).append(j)
        plan = []
        for js in groups.values():
            events = [self.segments[idx[j]].event for j in js]
            ev = events[0]
            if len({e.key() for e in events}) > 1:
                ev = ev.stack(events)
            plan.append((np.array(js), ev))
        self._ev_plan = (idx, plan)
        return plan

    def continuous_events(self, i: int) -> list[tuple[str, Any]]:
        """Run i's events as continuous functions f(t, q) for a root-finding integrator.

        ``schedule``: the segment's event; ``P2``: the normalised P2 margin minus the threshold
        (stage 1 before convergence; +1 once converged). Both decrease through zero.
        """
        seg = self.segments[i]
        events: list[tuple[str, Any]] = []
        if seg.event is not None:
            ev = seg.event
            events.append(("schedule", lambda _t, y, ev=ev: ev(y)))
        if seg.stage == Stage.STAGE1:

            def p2(t: float, y: np.ndarray) -> float:
                mu = self.normalised_margin(i, y)
                if mu is None:
                    return 1.0
                self._observe(i, t, mu)
                return mu - self.threshold if np.isfinite(mu) else -1.0

            events.append(("P2", p2))
        return events

    def normalised_margin(self, i: int, qi: np.ndarray) -> float | None:
        """The normalised P2 margin mu of run i at the state qi (NaN where it is not finite);
        None where the guard does not watch it: outside stage 1, or once stage 1 converged."""
        if self.stage[i] != _STAGE1:
            return None
        ctl = self.controllers[i]
        if stage1_converged(ctl.system, qi, self.H_tol, self.F_tol) <= 0:
            return None
        with np.errstate(all="ignore"):
            return float(self._side[i] * ctl.p2_margin(qi) / self._scale[i])

    # ---- control -------------------------------------------------------------------------------
    def groups(self) -> dict[tuple, np.ndarray]:
        """Active runs by control key (stage, lambda2, H_ref): one input evaluation per group."""
        if self._groups is None:
            keys: dict[tuple, list[int]] = {}
            for i in np.flatnonzero(self.active):
                keys.setdefault(self.segments[i].control_key(), []).append(i)
            self._groups = {k: np.array(v) for k, v in keys.items()}
        return self._groups

    def inputs(self, q: np.ndarray, *, quiet: bool = False) -> tuple[np.ndarray, np.ndarray]:
        """Input u (B, 2) and decoupling determinant (B,) of every active run at q (B, 3);
        zero input and NaN determinant for runs that have stopped. ``quiet``: numpy's
        floating-point warnings are already off (the closed loop's np.errstate; entering
        another costs ~1 us)."""
        if self.B == 1 and not self.varied and self.active[0]:  # one run: no batch arrays
            if quiet:
                u1, d1 = self.controller.command(q[0], self.segments[0])
            else:
                with np.errstate(all="ignore"):
                    u1, d1 = self.controller.command(q[0], self.segments[0])
            # the controller's u is a new array (Controller.command): a view of it is the row
            u = u1[None] if type(u1) is np.ndarray else np.array(u1, float, ndmin=2)
            return u, np.array([d1], float)
        u = np.zeros((self.B, self.n_u))
        det = self._no_det.copy()
        with np.errstate(all="ignore"):
            for key, idx in self.groups().items():
                seg = self.segments[idx[0]]
                joint_move = seg.N_ref is not None or seg.joint_refs is not None
                if joint_move and (len(idx) > 1 or self.varied):
                    if key not in self._refs:
                        self._refs[key] = self._joint_refs(seg, idx)
                    seg = self._refs[key]
                if self.varied:
                    uu, dd = self.controller.command(q, seg)
                    u[idx], det[idx] = uu[idx], dd[idx]
                elif len(idx) == 1:  # one state: the law without batch axes is cheaper
                    i = idx[0]
                    u[i], det[i] = self.controller.command(q[i], seg)
                else:
                    u[idx], det[idx] = self.controller.command(q[idx], seg)
        return u, det

    def _joint_refs(self, seg: Segment, idx: np.ndarray) -> Segment:
        """``seg`` with the H_ref and N_ref of runs idx as arrays (of all B runs if the batch's
        controller is array-valued): one law evaluation for joint moves of different targets."""
        n = self.B if self.varied else len(idx)
        at = idx if self.varied else np.arange(len(idx))
        if seg.joint_refs is not None:  # more than two joints: every joint's reference
            refs = np.zeros((n, self.n_joints))
            refs[at] = [self.segments[i].joint_refs for i in idx]
            return dataclasses.replace(seg, joint_refs=refs)
        H_ref, N_ref = np.zeros(n), np.zeros(n)
        H_ref[at] = [self.segments[i].H_ref for i in idx]
        N_ref[at] = [self.segments[i].N_ref for i in idx]
        return dataclasses.replace(seg, H_ref=H_ref, N_ref=N_ref)

    def segment_input(self, i: int, qi: np.ndarray, seg: Segment | None = None) -> np.ndarray:
        """Run i's input at one state in its current segment (or in ``seg``)."""
        with np.errstate(all="ignore"):
            return self.controllers[i].command(qi, self.segments[i] if seg is None else seg)[0]

    # ---- guards --------------------------------------------------------------------------------
    def _begin_stage1(self, idx: np.ndarray, t: np.ndarray | float, q: np.ndarray) -> None:
        """Record the P2 margin's reference value and side at stage-1 starts; trip a start on
        (or next to) a singular curve."""
        t = np.broadcast_to(np.asarray(t, float), (self.B,))
        trips, failed = [], []
        for i in idx:
            qi = np.asarray(q[i], float)
            trip = self.finite_trip(i, float(t[i]), qi, None)
            if trip is not None:
                trips.append(trip)
                failed.append(i)
                continue
            ctl = self.controllers[i]
            with np.errstate(all="ignore"):
                m0 = float(ctl.p2_margin(qi))
            mt = self.m_target[i]
            self._m_start[i], self._t_start[i] = m0, float(t[i])
            self._side[i] = np.sign(m0) if m0 != 0 and np.isfinite(m0) else (np.sign(mt) or 1.0)
            scale = max(abs(m0), abs(mt)) if np.isfinite(m0) else _NAN
            self._scale[i] = scale if np.isfinite(scale) and scale > 0 else _NAN
            if self._first_start[i] is None:
                self._first_start[i] = {
                    "t": float(t[i]),
                    "p2_margin": num(m0),
                    "side": _side_text(self._side[i]),
                }
            if stage1_converged(ctl.system, qi, self.H_tol, self.F_tol) <= 0:
                continue
            mu = float(self._side[i] * m0 / self._scale[i]) if np.isfinite(self._scale[i]) else _NAN
            self._observe(i, float(t[i]), mu)
            if not (np.isfinite(mu) and mu >= self.threshold):
                trips.append(self.p2_trip(i, float(t[i]), qi, at_start=True))
                failed.append(i)
        self.fail(failed, trips)

    def _observe(self, i: int, t: float, mu: float) -> None:
        if np.isfinite(mu) and mu < self.min_margin[i]:
            self.min_margin[i], self.t_min_margin[i] = mu, t

    def check(
        self,
        t: np.ndarray | float,
        q: np.ndarray,
        u: np.ndarray,
        det: np.ndarray,
        idx: np.ndarray | None = None,
    ) -> None:
        """Every guard at one supervised instant of runs ``idx`` (default: the active ones).

        Parameters
        ----------
        t
            time of each run [s], shape (B,) or scalar.
        q, u, det
            states (B, 3), the inputs (B, 2) and decoupling determinants (B,) that
            :meth:`inputs` returned for them.
        """
        if idx is None and self._fast_one and not self.varied and self._check_one(t, q, u, det):
            return
        idx = self.active_indices() if idx is None else idx[self.active[idx]]
        n = len(idx)
        if not n:
            return
        t = _per_run(t, self.B)
        # the common case -- every run active -- reads whole arrays instead of fancy indexing
        every = n == self.B
        qi, ui, ti = (q, u, t) if every else (q[idx], u[idx], t[idx])
        a = np.abs(ui)
        finite = np.isfinite(qi).all(axis=1) & np.isfinite(a).all(axis=1)
        all_finite = all_true(finite)
        if every and all_finite:
            np.maximum(self.peak_u, a, out=self.peak_u)
        else:
            old = self.peak_u[idx]
            peak = np.maximum(old, a)
            self.peak_u[idx] = peak if all_finite else np.where(finite[:, None], peak, old)
        nj = self.n_joints
        moved = np.abs(qi[:, :nj] - (self._path_q if every else self._path_q[idx]))
        if every and all_finite:
            self.joint_path += moved
            self._path_q[:] = qi[:, :nj]
        else:
            ok_idx = idx[finite]
            self.joint_path[ok_idx] += moved[finite]
            self._path_q[ok_idx] = qi[finite, :nj]
        failed: list[int] = []
        trips: list[Trip] = []
        if not all_finite:
            for j in np.flatnonzero(~finite):
                failed.append(idx[j])
                trips.append(self.finite_trip(idx[j], float(ti[j]), qi[j], ui[j]))
        lim = self.limits
        if lim.joint_speed_limit is not None:
            last_t, last_q = (
                (self._last_t, self._last_q) if every else (self._last_t[idx], self._last_q[idx])
            )
            dt = ti - last_t
            moved = np.abs(qi[:, :nj] - last_q[:, :nj])
            speed = row_max(moved) / dt  # max over the actuated joints
            jump = (dt > 0) & (speed > lim.joint_speed_limit)
            if not all_finite:
                jump &= finite
            if any_true(jump):
                for j in np.flatnonzero(jump):
                    failed.append(idx[j])
                    trips.append(self._jump_trip(idx[j], float(ti[j]), qi[j], float(speed[j])))
            if every:
                self._last_t[:] = ti
                self._last_q[:] = qi
            else:
                self._last_t[idx] = ti
                self._last_q[idx] = qi
        s = self.system
        in1 = (self.stage if every else self.stage[idx]) == _STAGE1
        if not all_finite:
            in1 &= finite
        if any_true(in1):
            ctl = self.controller
            if self.varied:
                margin = np.asarray(ctl.singularity_margin(q, det))[idx]
            elif n == 1:  # one state: cheaper without batch axes
                margin = ctl.singularity_margin(qi[0], det[idx[0]])
            else:
                margin = np.asarray(ctl.singularity_margin(qi, det[idx]))
            mu = (self._side if every else self._side[idx]) * margin
            mu = mu / (self._scale if every else self._scale[idx])
            # stage 1 has converged only where |H|/H_tol <= 1 (the first half of
            # stage1_converged's test): evaluate F (costly) only there
            near = in1 & (np.abs(self._of_states(s.H, q, qi, idx)) / self.H_tol <= 1.0)
            conv = near
            if any_true(near):
                H_tol, F_tol = self.H_tol, self.F_tol
                c = self._of_states(lambda x: stage1_converged(s, x, H_tol, F_tol), q, qi, idx)
                conv = near & (c <= 0)
            watch = in1 & ~conv
            if any_true(watch):
                w = idx[watch]
                better = mu[watch] < self.min_margin[w]
                self.min_margin[w[better]] = mu[watch][better]
                self.t_min_margin[w[better]] = ti[watch][better]
                low = watch & ~(mu >= self.threshold)  # NaN counts as low
                for j in _nonzero(low):
                    failed.append(idx[j])
                    trips.append(self.p2_trip(idx[j], float(ti[j]), qi[j]))
        N = np.abs(self._of_states(lambda x: s.N(x) - s.N0, q, qi, idx))
        if every:
            np.fmax(self.N_excursion, N, out=self.N_excursion)
        else:
            self.N_excursion[idx] = np.fmax(self.N_excursion[idx], N)
        if lim.u_cap is not None:
            cap = np.max(a, axis=1) > lim.u_cap
            if not all_finite:
                cap &= finite
            for j in _nonzero(cap):
                failed.append(idx[j])
                trips.append(self._diverged_trip(idx[j], float(ti[j]), qi[j], ui[j]))
        if failed:
            first: dict[int, Trip] = {}
            for i, trip in zip(failed, trips, strict=True):
                first.setdefault(int(i), trip)  # the first guard in the order above wins
            self.fail(list(first), list(first.values()))
        if lim.u_max is not None:
            ok = idx if not failed else idx[self.active[idx]]
            over = (a if not failed else np.abs(u[ok])) > lim.u_max
            any_over = _row_any(over)
            if every and not failed:
                self.n_checked += 1
            else:
                self.n_checked[ok] += 1
            if any_true(any_over):
                self.n_saturated[ok] += any_over
                self.saturated_per_input[ok] += over
                sat = ok[any_over]
                first_t = self.first_saturation[sat]
                self.first_saturation[sat] = np.where(np.isnan(first_t), t[sat], first_t)
                self.last_saturation[sat] = t[sat]

    def _check_one(
        self, t: np.ndarray | float, q: np.ndarray, u: np.ndarray, det: np.ndarray
    ) -> bool:
        """:meth:`check` of a single run (B = 1) on plain floats, for the instants at which no
        guard trips: the same tests and the same bookkeeping as the batch code below, without
        numpy's ~1 us per operation on arrays of one run. Returns False, having changed
        nothing, where a guard would trip (or a value is not finite): :meth:`check` then does
        the instant, trips and messages included, the batch way. tests/test_fast_path.py holds
        the two equal."""
        active, stage, last_t, last_q, at, path, peak, N_max, n_checked = self._one_run  # B = 1
        if not active[0]:
            return True
        ti = float(t.item(0)) if isinstance(t, np.ndarray) else float(t)
        qi = q[0]
        x0, x1, x2 = qi.tolist()
        ((u0, u1),) = u.tolist()
        a0, a1 = abs(u0), abs(u1)
        if not (
            math.isfinite(x0)
            and math.isfinite(x1)
            and math.isfinite(x2)
            and math.isfinite(a0)
            and math.isfinite(a1)
        ):
            return False
        lim = self.limits
        if lim.joint_speed_limit is not None:
            dt = ti - last_t[0]
            if dt > 0.0:  # NaN before the first check
                if max(abs(x0 - last_q[0, 0]), abs(x1 - last_q[0, 1])) / dt > lim.joint_speed_limit:
                    return False
        s = self.system
        watch, mu = False, _NAN
        if stage[0] == _STAGE1:
            margin = float(self.controller.singularity_margin(qi, det[0]))
            mu = float(self._side[0]) * margin / float(self._scale[0])
            # s._H on the floats: s.H(qi) without coords() again; numpy's division by 0
            near = div_quiet(abs(s._H((x0, x1, x2))), self.H_tol) <= 1.0
            watch = not (near and stage1_converged(s, qi, self.H_tol, self.F_tol) <= 0)
            if watch and not (mu >= self.threshold):
                return False
        if lim.u_cap is not None and max(a0, a1) > lim.u_cap:
            return False
        # nothing trips: the bookkeeping
        path[0, 0] += abs(x0 - at[0, 0])
        path[0, 1] += abs(x1 - at[0, 1])
        at[0, 0] = x0
        at[0, 1] = x1
        if not peak[0, 0] >= a0:
            peak[0, 0] = a0
        if not peak[0, 1] >= a1:
            peak[0, 1] = a1
        if lim.joint_speed_limit is not None:
            last_t[0] = ti
            last_q[0, 0] = x0
            last_q[0, 1] = x1
            last_q[0, 2] = x2
        if watch and mu < float(self.min_margin[0]):
            self.min_margin[0], self.t_min_margin[0] = mu, ti
        N = abs(s._N((x0, x1, x2)) - s.N0)  # s.N(qi) - N0 without coords() again
        if N > N_max[0]:
            N_max[0] = N
        if lim.u_max is not None:
            n_checked[0] += 1
            over0, over1 = a0 > lim.u_max, a1 > lim.u_max
            if over0 or over1:
                self.n_saturated[0] += 1
                self.saturated_per_input[0] += (over0, over1)
                if math.isnan(float(self.first_saturation[0])):
                    self.first_saturation[0] = ti
                self.last_saturation[0] = ti
        return True

    def _of_states(self, fn: Any, q: np.ndarray, qi: np.ndarray, idx: np.ndarray) -> np.ndarray:
        """fn of the checked runs' states, shape (len(idx),): of every state if the runs have
        different systems (the batch's array-valued one), of the one state without batch axes
        if there is one (cheaper: the same numbers), else of the batch qi."""
        if self.varied:
            return np.asarray(fn(q))[idx]
        if len(idx) == 1:
            return np.array([fn(qi[0])], float)
        return np.asarray(fn(qi))

    def guard_arrays(self) -> dict[str, np.ndarray]:
        """The per-run arrays the guards read and write besides the public ones (the P2
        margin's side and scale, the joints at the last check, the events' last values): a
        compiled plant that checks the uneventful instants itself
        (:mod:`vcc_mj.sim.plants.compiled`) updates them in place."""
        return {"side": self._side, "scale": self._scale, "path_q": self._path_q}

    def converged_mask(self, q: np.ndarray, idx: np.ndarray, tol: Tolerance) -> np.ndarray:
        """Runs of idx that hold the final stage with every coordinate within ``tol``."""
        final = self.holding[idx] | (self.t_end[idx] >= self.T - 1e-12)
        final &= np.array([self.segments[i].event is None for i in idx], bool)
        return final & tol.within(self.errors(q[idx]))

    def errors(self, q: np.ndarray) -> np.ndarray:
        """q - q_r with angles wrapped to (-pi, pi], shape (..., 3)."""
        return self.system.errors(q)

    # ---- trips ---------------------------------------------------------------------------------
    def finite_trip(self, i: int, t: float, q: np.ndarray, u: np.ndarray | None) -> Trip | None:
        bad_q = not np.all(np.isfinite(q))
        bad_u = u is not None and not np.all(np.isfinite(u))
        if not (bad_q or bad_u):
            return None
        what = "state" if bad_q else "input"
        stage = int(self.stage[i])
        msg = (
            f"the {what} stopped being finite at t = {t:.6g} s in stage {stage}: "
            f"{format_state(self.coordinates, q)}"
        )
        if u is not None:
            msg += f"; u = ({', '.join(f'{float(v):.6g}' for v in np.ravel(u))})"
        msg += ". The trajectory up to the last finite sample is saved."
        return Trip(
            Reason.NON_FINITE, msg, t, np.array(q, float), stage, self.coordinates, {"what": what}
        )

    def _jump_trip(self, i: int, t: float, q: np.ndarray, speed: float) -> Trip:
        stage = int(self.stage[i])
        lim = self.limits.joint_speed_limit
        msg = (
            f"the simulation is numerically unstable at t = {t:.6g} s in stage {stage}: the "
            f"joints moved at {speed:.3g} per second between t = {self._last_t[i]:.6g} s and t, "
            f"beyond {lim:g} (2 x mujoco.u_max) that the clamped servos allow; state "
            f"{format_state(self.coordinates, q)}. Try a smaller mujoco.timestep, a lower "
            "mujoco.kv or the RK4/implicitfast integrator. The trajectory up to t is saved."
        )
        return Trip(
            Reason.UNSTABLE,
            msg,
            t,
            np.array(q, float),
            stage,
            self.coordinates,
            {"joint_speed": speed},
        )

    def _diverged_trip(self, i: int, t: float, q: np.ndarray, u: np.ndarray) -> Trip:
        stage = int(self.stage[i])
        peak = float(np.max(np.abs(u)))
        msg = (
            f"the input diverged at t = {t:.6g} s in stage {stage}: max |u| = {peak:.3g} beyond "
            f"the batch's cap {self.limits.u_cap:g}; state {format_state(self.coordinates, q)}"
        )
        return Trip(
            Reason.DIVERGED, msg, t, np.array(q, float), stage, self.coordinates, {"peak_u": peak}
        )

    def p2_trip(self, i: int, t: float, q: np.ndarray, *, at_start: bool = False) -> Trip:
        """The P2 failure of run i at (t, q), with the numbers and the side of the curve."""
        q = np.asarray(q, float)
        ctl = self.controllers[i]
        s = ctl.system
        with np.errstate(all="ignore"):
            m = float(ctl.p2_margin(q))
        scale = self._scale[i]
        mu = float(self._side[i] * m / scale) if np.isfinite(scale) else _NAN
        H = float(s.H(q))
        m_target, m_start, t_start = self.m_target[i], self._m_start[i], self._t_start[i]
        start_side = _side_text(self._side[i])
        target_side = _side_text(np.sign(m_target) or 1.0)
        same = np.sign(m_target) == self._side[i]
        details: dict[str, Any] = {
            "p2_margin": num(m),
            "normalised_margin": num(mu),
            "singular_threshold": self.threshold,
            "p2_margin_at_stage1_start": num(m_start),
            "p2_margin_at_target": num(m_target),
            "stage1_start_time": num(t_start),
            "start_side": start_side,
            "target_side": target_side,
            "H": num(H),
        }
        D_text = ""
        D_of = getattr(s, "D", None)  # the paper's D of eqs. (44), (54); the chained form has none
        if D_of is not None:
            with np.errstate(all="ignore"):
                D = float(D_of(q))
            details["D"] = num(D)
            D_text = f", D = {D:.3g}"
        if at_start:
            where = (
                f"stage 1 starts on a P2 singular curve at t = {t:.6g} s: det(R1)/H = {m:.3g} "
                f"is {_below(abs(mu), self.threshold)} of the margin at the target "
                f"({m_target:.3g}), below simulation.singular_threshold = {self.threshold:g}"
            )
        else:
            where = (
                f"P2 singularity before convergence at t = {t:.6g} s in stage 1: the normalised "
                f"margin det(R1)/H / max(|start value| = {abs(m_start):.3g}, |target "
                f"value| = {abs(m_target):.3g}) fell to {_below(mu, self.threshold)} < "
                f"simulation.singular_threshold = {self.threshold:g}"
            )
            if mu < 0:  # a sampled check (MuJoCo's control instants) can miss the threshold
                where += " (it had already crossed zero, the D = 0 curve, since the last check)"
        if same:
            side = (
                f"The run started (t = {t_start:.4g} s) on the target's side of the singular "
                f"curve ({start_side}); the uncontrolled zero dynamics N carried it onto a D = 0 "
                "curve."
            )
        else:
            side = (
                f"The run started (t = {t_start:.4g} s) on the side {start_side}, while the "
                f"target is on the side {target_side}: a D = 0 curve (Fig. 5) lies between them, "
                "and stage 1 cannot cross it."
            )
        msg = (
            f"{where}; state {format_state(self.coordinates, q)} (|H| = {abs(H):.3g} > "
            f"schedule.H_tol = {self.H_tol:g}: not converged{D_text}). {side} The stage-1 "
            "input grows like 1/det(R1) here. Choose an initial state between the singular "
            "curves that contain the target, or another target. The partial trajectory is saved."
        )
        return Trip(Reason.SINGULAR_P2, msg, t, q, Stage.STAGE1, self.coordinates, details)

    # ---- summaries -----------------------------------------------------------------------------
    def guard_summary(self, i: int) -> dict[str, Any]:
        """Diagnostics of run i for metrics.json (``guards`` key)."""
        out: dict[str, Any] = {
            "singular_threshold": self.threshold,
            "H_tol": self.H_tol,
            "F_tol": self.F_tol,
            "p2_margin_at_target": num(self.m_target[i]),
            "stage1_start": self._first_start[i],
            "min_normalised_margin": (
                num(self.min_margin[i]) if np.isfinite(self.min_margin[i]) else None
            ),
            "t_min_normalised_margin": (
                float(self.t_min_margin[i]) if np.isfinite(self.t_min_margin[i]) else None
            ),
        }
        u_max = self.limits.u_max
        if u_max is not None:
            n = int(self.n_checked[i])
            first, last = self.first_saturation[i], self.last_saturation[i]
            out["saturation"] = {
                "u_max": u_max,
                "instants": n,
                "saturated_instants": int(self.n_saturated[i]),
                "fraction": int(self.n_saturated[i]) / n if n else 0.0,
                "first_time": None if math.isnan(first) else float(first),
                "last_time": None if math.isnan(last) else float(last),
                "per_input": self.saturated_per_input_of(i),
                "peak_command": {
                    k: float(v) for k, v in zip(self.inputs_names, self.peak_u[i], strict=True)
                },
            }
        return out

    def saturated_per_input_of(self, i: int) -> dict[str, int]:
        """Per input: instants of run i with |u_i| > u_max."""
        return {
            k: int(v) for k, v in zip(self.inputs_names, self.saturated_per_input[i], strict=True)
        }


def _side_text(sign: float) -> str:
    return "det(R1)/H > 0" if sign > 0 else "det(R1)/H < 0"


__all__ = ["GuardLimits", "Runs", "Supervisor", "row_max"]
