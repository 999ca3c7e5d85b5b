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
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..core.control import Controller, reference_margin
from ..core.schedules import Schedule, stage1_converged
from ..core.stages import Segment, Stage
from .arrays import (
    NAN,
    NO_RUNS,
    ONE_RUN,
    STAGE1,
    nonzero,
    per_run_times,
)
from .guards import GuardLimits, Guards, side_text
from .outcomes import Outcomes
from .status import Reason, Status, Trip, num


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


class Supervisor(Guards, Outcomes):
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
        self.ev_prev = np.full(B, NAN)
        self.trips: list[Trip | None] = [None] * B
        #: outcome of the runs that reached their end (set by :meth:`conclude`)
        self.outcomes: list[tuple[Status, Reason | None, str | None] | None] = [None] * B
        self.stage1_timed_out = np.zeros(B, bool)
        self.events: list[list[dict[str, Any]]] = [[] for _ in range(B)]
        self.switch_times: list[list[float]] = [[] for _ in range(B)]
        self._groups: dict[tuple, np.ndarray] | None = None
        # each run's control key as a code into _keys, set when it enters a segment: groups()
        # then groups the active runs in numpy, not by a key call per run at every change
        self._keys: list[tuple] = [self.segments[0].control_key()]
        self._key_codes: dict[tuple, int] = {self._keys[0]: 0}
        self._key_code = np.zeros(B, np.intp)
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
        self._no_det = np.full(B, NAN)
        # P2 guard, per run
        self._side = np.ones(B)
        self._scale = np.full(B, NAN)
        self._m_start = np.full(B, NAN)
        self._t_start = np.full(B, NAN)
        self._first_start: list[dict[str, Any] | None] = [None] * B
        self.min_margin = np.full(B, np.inf)
        self.t_min_margin = np.full(B, NAN)
        # joint-jump guard
        self._last_t = np.full(B, NAN)
        self._last_q = np.full((B, self.n_q), NAN)
        # diagnostics
        self.peak_u = np.zeros((B, self.n_u))
        self.n_checked = np.zeros(B, int)
        self.n_saturated = np.zeros(B, int)
        self.saturated_per_input = np.zeros((B, self.n_u), int)
        self.first_saturation = np.full(B, NAN)
        self.last_saturation = np.full(B, NAN)
        self.switch_time = np.full(B, NAN)
        self.H_switch = np.full(B, NAN)
        self.F_switch = np.full(B, NAN)
        self.N_switch = np.full(B, NAN)
        self.N_start = np.full(B, NAN)
        self.N_excursion = np.zeros(B)
        self.converged_time = np.full(B, NAN)
        #: runs that started within tolerance of their target: nothing to do, converged at t0
        self.at_target_start = np.zeros(B, bool)
        #: travel of each actuated joint over the run (sum of |dq| between supervised instants)
        self.joint_path = np.zeros((B, self.n_joints))
        self._path_q = np.full((B, self.n_joints), NAN)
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
                    np.full(self.n_q, NAN),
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
        key = seg.control_key()
        code = self._key_codes.get(key)
        if code is None:
            code = self._key_codes[key] = len(self._keys)
            self._keys.append(key)
        self._key_code[i] = code
        self.segment_count[i] += 1
        self.stage[i] = int(seg.stage)
        self.t_end[i] = min(seg.t_end, self.T)
        self.ev_prev[i] = float(seg.event(qi)) if seg.event is not None else NAN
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
        t = per_run_times(t, self.B)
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
        return nonzero(due & (ti < self.T - 1e-12)), crossed

    def _due_one(
        self, t: float, q: np.ndarray, with_event: bool
    ) -> tuple[np.ndarray, np.ndarray | None]:
        """:meth:`_due` of a single moving run on plain floats (the same tests: numpy's
        comparisons of float64 are Python's), without numpy's ~1 us per operation on arrays of
        one run."""
        due = t >= float(self.t_end[0]) - self._due_margin
        crossed = None
        if with_event:
            ev = self._event_values(q, ONE_RUN).item()
            prev = float(self.ev_prev[0])
            hit = prev > 0 and ev <= 0
            if ev == ev:  # NaN keeps the last value
                self.ev_prev[0] = ev
            due = due or hit
            crossed = np.array([hit])
        return (ONE_RUN if due and t < self.T - 1e-12 else NO_RUNS), crossed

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
                return np.array([NAN])
            with np.errstate(all="ignore"):
                return np.array([float(ev(q[idx[0]]))])
        out = np.full(len(idx), NAN)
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
        if self.stage[i] != STAGE1:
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
            act = np.flatnonzero(self.active)
            codes = self._key_code[act]
            order = np.argsort(codes, kind="stable")  # each group's runs stay ascending
            cuts = np.flatnonzero(np.diff(codes[order])) + 1
            parts = np.split(act[order], cuts) if len(act) else []
            parts.sort(key=lambda a: a[0])  # the groups in the order of their first run
            self._groups = {self._keys[self._key_code[a[0]]]: a for a in parts}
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
            scale = max(abs(m0), abs(mt)) if np.isfinite(m0) else NAN
            self._scale[i] = scale if np.isfinite(scale) and scale > 0 else NAN
            if self._first_start[i] is None:
                self._first_start[i] = {
                    "t": float(t[i]),
                    "p2_margin": num(m0),
                    "side": side_text(self._side[i]),
                }
            if stage1_converged(ctl.system, qi, self.H_tol, self.F_tol) <= 0:
                continue
            mu = float(self._side[i] * m0 / self._scale[i]) if np.isfinite(self._scale[i]) else NAN
            self._observe(i, float(t[i]), mu)
            if not (np.isfinite(mu) and mu >= self.threshold):
                trips.append(self.p2_trip(i, float(t[i]), qi, at_start=True))
                failed.append(i)
        self.fail(failed, trips)

    def converged_mask(self, q: np.ndarray, idx: np.ndarray, tol: Tolerance) -> np.ndarray:
        """Runs of idx that hold the final stage with every coordinate within ``tol``."""
        final = self.holding[idx] | (self.t_end[idx] >= self.T - 1e-12)
        final &= np.array([self.segments[i].event is None for i in idx], bool)
        return final & tol.within(self.errors(q[idx]))

    def errors(self, q: np.ndarray) -> np.ndarray:
        """q - q_r with angles wrapped to (-pi, pi], shape (..., 3)."""
        return self.system.errors(q)

    # ---- trips ---------------------------------------------------------------------------------


__all__ = ["GuardLimits", "Runs", "Supervisor", "Tolerance"]
