"""Turn from any posture to any posture: a planner of joint paths on the reduced model.

Off the singular set the momentum constraint is not integrable, so every posture is reachable
from every start; the VCC law's stage 1 finds one way, but only from starts on the right side of
the P2 singular curves (D = 0). The planner here never runs stage 1. It moves one joint at a time
with the VCC law's stage 0 (the departure law, H_dot = -lambda1 (H - H_ref), N_dot = -lambda3
(N - N_ref): R2 = [dH; dN] B is the identity, regular everywhere, so there is no singular curve
on the way), along paths whose body rotation it computes on the model:

    rotation of a path = sum over its legs of the integral of B[2, j] dq_j   (q_j the moving joint)

Each leg moves one joint along a straight line, so the rotation does not depend on how fast the
leg runs (u_limit re-times it, the servos lag it): only the path counts. A plan is four legs,

    X -> x1,   Y -> y1,   X -> X_T,   Y -> Y_T

with (X, Y) = (H's joint, N's joint) or swapped (which joint moves first), X_T, Y_T the target's
joint angles at their equivalent nearest the current angle (a revolute joint's target is the same
posture at every q_r + 2 pi k), and one of x1, y1 solved for so that the model's body angle ends
at theta_r + 2 pi k:

``turns``
    y1 = Y_T + 2 pi k (|k| <= ``max_turns``, Y revolute), x1 solved for: X to x1, Y by k whole
    turns plus the way to its target at X = x1, X back. The last leg is empty. A whole turn of the
    space robot's psi2 at fixed psi1 turns the body by 0.8-1.3 rad (of either sign by its
    direction), so some k and x1 reach every body angle.
``loops``
    x1 = X + h (|h| in ``sizes``), y1 solved for: a loop (a rectangle in the joints) whose
    holonomy is the body-angle error. The small corrections after a plan ran on a real plant.

Targets taken literally (``system.whole_turns``, the config's ``target.whole_turns``): a literal
joint's X_T, Y_T is its q_r itself, so a ``turns`` plan of a literal Y ends with Y back by its k
turns at X = X_T (a loop: a turn is worth the difference of one turn at x1 and at X_T); a literal
theta_r is solved for unwrapped (the residual is theta - theta_r itself), its ``turns`` scan has
as many more turns as the rotation wanted needs, and a Y that wraps may end k - j turns back
(the last leg Y -> Y_T + 2 pi j at X_T).

The cheapest root (joint travel plus a cost per leg) over both orders and both families wins. The
roots are bracketed on a grid (Gauss-Legendre legs of few nodes) and refined on the one chosen
(Illinois regula falsi, legs of :data:`REFINE_NODES` nodes).

:class:`GlobalSchedule` runs plans as segments: each leg a stage-0 segment with H_ref and N_ref,
ended once both joints are at their references; after a plan it measures the body angle and
plans again (a correction) while |theta - theta_r| (wrapped, unless theta_r is taken literally)
> ``theta_tol``.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .angles import wrap_angle
from .control import Gains, VCCController, scale_to_limit
from .schedules import (
    DEPART_MAX_TIME_CONSTANTS,
    CyclesSchedule,
    body_angle_error,
)
from .stages import EventBase, Segment, Stage
from .systems.base import ReducedSystem

#: Gauss-Legendre nodes per leg on the scan grid (brackets roots; error ~1e-4 rad on long legs).
SCAN_NODES = 12
#: ... and on the refinement of the chosen root (legs of several turns to ~1e-12 rad).
REFINE_NODES = 96
#: grid points of a scan of x1 or y1
SCAN_POINTS = 241
#: half width of the scan of x1 in a ``turns`` plan for a revolute X [rad] (the start is within
#: pi of its target's equivalent)
TURNS_HALF_WIDTH = 1.5 * math.pi
#: half width of the scan of y1 in a ``loops`` plan for a revolute Y [rad]
LOOPS_HALF_WIDTH = 4.0 * math.pi
#: ... and for a prismatic coordinate [m]
PRISMATIC_HALF_WIDTH = 1.5
#: cost of a leg in the choice of a plan, as joint travel [rad or m]: its exponential tail
LEG_COST = 0.5
#: candidates (cheapest first) refined before the planner gives up (a coarse bracket can miss)
MAX_REFINED = 6
#: a refined root must leave the model's body angle within this of its target [rad]
ROOT_TOL = 1e-9
#: iterations of the root refinement (Illinois converges superlinearly; 1e-13 rad in < 15)
REFINE_ITERATIONS = 40
#: most turns a literal theta_r (``target.whole_turns``) adds to ``max_turns`` in a scan
MAX_EXTRA_TURNS = 20


@dataclass(frozen=True)
class Plan:
    """Legs of a joint path and what the model says it does.

    Attributes
    ----------
    moves
        (coordinate index, value) per leg, in order; the other joint is held.
    family
        ``turns``, ``loops`` or ``direct`` (no root found: straight to the target).
    rotation
        the model's body rotation along the path [rad].
    residual
        wrapped body-angle error the model predicts at the end [rad].
    travel
        joint travel (sum of |leg|) [rad or m].
    """

    moves: tuple[tuple[int, float], ...]
    family: str
    rotation: float
    residual: float
    travel: float

    def as_dict(self) -> dict[str, Any]:
        """Plain values (logs, metrics)."""
        return {
            "family": self.family,
            "moves": [[int(i), float(v)] for i, v in self.moves],
            "rotation": self.rotation,
            "residual": self.residual,
            "travel": self.travel,
        }


def joint_count(system: ReducedSystem) -> int:
    """Actuated joints of a system: every coordinate but the body angle (the last)."""
    return len(system.coordinates) - 1


def nearest_equivalent(system: ReducedSystem, q: np.ndarray) -> np.ndarray:
    """The target's joint values at their equivalent nearest q's (revolute joints: q_r + 2 pi k
    within pi of q; prismatic ones and those of ``system.whole_turns`` as they are), shape
    (n_joints,) in coordinate order."""
    q = np.asarray(q, float)
    nj = joint_count(system)
    out = np.array(system.qr[:nj], float)
    for j in range(nj):
        if system.wraps(system.coordinates[j]):
            out[j] = q[j] + wrap_angle(out[j] - q[j])
    return out


def _residual(system: ReducedSystem, rot: Any, need: float) -> Any:
    """The body-angle error the model predicts after a rotation ``rot`` when ``need`` is wanted:
    wrapped (theta_r + 2 pi k is the same posture) unless theta's target is taken literally."""
    r = np.asarray(rot, float) - need
    return wrap_angle(r) if system.wraps(system.coordinates[-1]) else r


@functools.lru_cache(maxsize=8)
def _gauss(nodes: int) -> tuple[np.ndarray, np.ndarray]:
    """Gauss-Legendre nodes and weights on [-1, 1] (computing them costs more than a leg)."""
    return np.polynomial.legendre.leggauss(nodes)


def _with(cur: list[Any], axis: int, value: Any) -> list[Any]:
    """The joint values ``cur`` with joint ``axis`` at ``value``."""
    out = list(cur)
    out[axis] = value
    return out


def _leg_rotation(
    system: ReducedSystem, axis: int, start: Any, end: Any, held: list[Any], nodes: int
) -> np.ndarray:
    """Integral of B[theta, axis] from ``start`` to ``end`` along joint ``axis`` with every
    other joint j at ``held[j]`` (``held[axis]`` is not read; arrays broadcast), by
    Gauss-Legendre with ``nodes`` nodes [rad]."""
    x, w = _gauss(nodes)
    nj = len(held)
    others = [j for j in range(nj) if j != axis]
    arrays = np.broadcast_arrays(
        *(np.asarray(v, float) for v in (start, end, *(held[j] for j in others)))
    )
    start, end = arrays[0], arrays[1]
    half = 0.5 * (end - start)
    pts = np.zeros((*start.shape, nodes, nj + 1))
    pts[..., axis] = start[..., None] + half[..., None] * (x + 1.0)
    for j, value in zip(others, arrays[2:], strict=True):
        pts[..., j] = value[..., None]
    b = system.B(pts)[..., -1, axis]
    return half * np.sum(b * w, axis=-1)


def path_rotation(
    system: ReducedSystem, q: np.ndarray, moves: list[tuple[int, Any]], nodes: int = REFINE_NODES
) -> np.ndarray:
    """The model's body rotation along legs ``moves`` from the joints of q (values may be
    arrays, broadcast together) [rad]."""
    cur = [np.asarray(q[j], float) for j in range(joint_count(system))]
    total: Any = 0.0
    for axis, value in moves:
        value = np.asarray(value, float)
        total = total + _leg_rotation(system, axis, cur[axis], value, cur, nodes)
        cur[axis] = value
    return np.asarray(total, float)


def _scans(
    system: ReducedSystem,
    q: np.ndarray,
    sizes: tuple[float, ...],
    max_turns: int,
    need: float = 0.0,
    pair: tuple[int, int] = (0, 1),
) -> list[tuple[str, list[tuple[int, Any]], int, np.ndarray, np.ndarray]]:
    """(family, moves with None at the scanned leg, that leg, scan grid, the model's rotation on
    the grid) of every plan family of the joints ``pair`` from q, the other joints held where
    q has them (module docstring); ``need``: the rotation wanted, which widens the turns
    scanned when theta's target is taken literally."""
    nj = joint_count(system)
    target = nearest_equivalent(system, q)
    literal = [not system.wraps(system.coordinates[j]) for j in range(nj)]
    literal_theta = not system.wraps(system.coordinates[-1])
    bounds = system.lower_bounds
    lower = [bounds.get(system.coordinates[j], -math.inf) for j in range(nj)]
    revolute = [system.coordinates[j] in system.angles for j in range(nj)]
    cur = [q[j] for j in range(nj)]
    n = SCAN_NODES
    out = []
    with np.errstate(all="ignore"):
        for X, Y in (pair, pair[::-1]):
            # turns: X -> x1 (scanned), Y -> Y_T + 2 pi k, X -> X_T. B is 2 pi periodic in a
            # revolute Y, so the legs are shared: Y by k turns adds k times one turn's rotation
            half = TURNS_HALF_WIDTH if revolute[X] else PRISMATIC_HALF_WIDTH
            lo = max(lower[X], min(q[X], target[X]) - half)
            grid = np.linspace(lo, max(q[X], target[X]) + half, SCAN_POINTS)
            base = _leg_rotation(system, X, q[X], grid, cur, n)
            base = base + _leg_rotation(system, Y, q[Y], target[Y], _with(cur, X, grid), n)
            at_T = _with(cur, Y, target[Y])
            base = base + _leg_rotation(system, X, grid, target[X], at_T, n)
            turn_at = _with(cur, X, grid)
            turn = _leg_rotation(system, Y, target[Y], target[Y] + 2 * math.pi, turn_at, 2 * n)
            # a turn of Y at X_T (the plan's last leg, if Y comes back by whole turns there)
            turn_T = 0.0
            if revolute[Y] and (literal[Y] or literal_theta):
                end = target[Y] + 2 * math.pi
                turn_T = float(
                    _leg_rotation(system, Y, target[Y], end, _with(cur, X, target[X]), 2 * n)
                )
            K = max_turns
            if literal_theta and revolute[Y]:
                # a literal theta_r may be whole turns away: at least the turns that the best
                # turn on the grid needs to get there, and max_turns more to choose from
                each = np.abs(turn - turn_T) if literal[Y] else np.abs(turn)
                best = float(np.nanmax(each)) if np.any(np.isfinite(each)) else 0.0
                if best > 0:
                    K += min(MAX_EXTRA_TURNS, math.ceil(abs(need) / best))
            ks = range(-K, K + 1) if revolute[Y] else range(1)
            for k in ks:
                # Y ends at Y_T + 2 pi j: j = k (no last leg) while theta_r is an orientation
                # (the plans of docs/global.md); a literal Y's j = 0; a literal theta_r also
                # tries Y back by k - j turns at X_T
                if literal[Y]:
                    js: Any = (0,)
                elif literal_theta and revolute[Y]:
                    js = ks
                else:
                    js = (k,)
                for j in js:
                    y1 = float(target[Y] + 2 * math.pi * k)
                    moves = [(X, None), (Y, y1), (X, float(target[X]))]
                    if j != k:
                        moves.append((Y, float(target[Y] + 2 * math.pi * j)))
                    rot = base + k * turn if j == k else base + k * turn + (j - k) * turn_T
                    out.append(("turns", moves, 0, grid, rot))
            # loops: X -> X + h, Y -> y1 (scanned), X -> X_T, Y -> Y_T
            half = LOOPS_HALF_WIDTH if revolute[Y] else PRISMATIC_HALF_WIDTH
            lo = max(lower[Y], q[Y] - half)
            grid = np.linspace(lo, q[Y] + half, SCAN_POINTS)
            tail = _leg_rotation(system, Y, grid, target[Y], _with(cur, X, target[X]), n)
            for size in sizes:
                for sign in (-1.0, 1.0):
                    x1 = float(q[X] + sign * size)
                    if x1 < lower[X]:
                        continue
                    rot = _leg_rotation(system, X, q[X], x1, cur, n)
                    rot = rot + _leg_rotation(system, Y, q[Y], grid, _with(cur, X, x1), n)
                    rot = rot + _leg_rotation(system, X, x1, target[X], _with(cur, Y, grid), n)
                    rot = rot + tail
                    moves = [(X, x1), (Y, None), (X, float(target[X])), (Y, float(target[Y]))]
                    out.append(("loops", moves, 1, grid, rot))
    return out


def _fill(moves: list[tuple[int, Any]], leg: int, value: Any) -> list[tuple[int, Any]]:
    return [(a, value if i == leg else v) for i, (a, v) in enumerate(moves)]


def _travel(q: np.ndarray, moves: list[tuple[int, Any]], nj: int = 2) -> tuple[Any, Any]:
    """Joint travel and number of non-empty legs of ``moves`` from the ``nj`` joints of q
    (values may be arrays)."""
    cur = [np.asarray(q[j], float) for j in range(nj)]
    travel: Any = 0.0
    legs: Any = 0
    for axis, value in moves:
        d = np.abs(np.asarray(value, float) - cur[axis])
        travel = travel + d
        legs = legs + (d > 1e-9)
        cur[axis] = np.asarray(value, float)
    return travel, legs


def _pairs(system: ReducedSystem, q: np.ndarray) -> list[tuple[tuple[int, int], list]]:
    """The joint pairs a plan may turn with, each with the legs that first bring every other
    joint straight to its target (in coordinate order): for two joints the one pair and no
    such leg; for more, every pair."""
    nj = joint_count(system)
    target = nearest_equivalent(system, q)
    out = []
    for a in range(nj):
        for b in range(a + 1, nj):
            rest = [(k, float(target[k])) for k in range(nj) if k not in (a, b)]
            out.append(((a, b), rest))
    return out


def plan_path(
    system: ReducedSystem,
    q: np.ndarray,
    *,
    sizes: tuple[float, ...] = (0.6,),
    max_turns: int = 2,
) -> Plan:
    """The cheapest plan (module docstring) from state q to the target posture.

    With more than two actuated joints every pair of joints is tried: the other joints go
    straight to their targets first (one leg each), then the pair's plan turns the body; the
    cheapest plan of every pair wins.

    Parameters
    ----------
    system
        the reduced model (its target q_r).
    q
        current state (joints and body angle).
    sizes
        |h| of the ``loops`` family [unit of the first joint].
    max_turns
        most whole turns of a revolute joint in a ``turns`` plan.
    """
    q = np.asarray(q, float)
    nj = joint_count(system)
    theta_r = float(system.qr[-1])
    need0 = theta_r - q[-1]  # rotation wanted, modulo 2 pi
    candidates = []
    for pair, rest in _pairs(system, q):
        start, need, extra = q, need0, 0.0
        if rest:  # the other joints to their targets first: the pair plans from there
            start = q.copy()
            for axis, value in rest:
                start[axis] = value
            start[-1] = q[-1] + float(path_rotation(system, q, rest))
            need = theta_r - start[-1]
            travel, legs = _travel(q, rest, nj)
            extra = float(travel + LEG_COST * legs)
        for family, moves, leg, grid, rot in _scans(system, start, sizes, max_turns, need, pair):
            r = np.asarray(_residual(system, rot, need), float)
            ok = np.isfinite(r[1:]) & np.isfinite(r[:-1])
            cross = ok & (np.sign(r[1:]) != np.sign(r[:-1])) & (np.abs(r[1:] - r[:-1]) < 1.0)
            idx = np.flatnonzero(cross)
            if not len(idx):
                continue
            roots = grid[idx] - r[idx] * (grid[idx + 1] - grid[idx]) / (r[idx + 1] - r[idx])
            travel, legs = _travel(start, _fill(moves, leg, roots), nj)
            cost = np.asarray(travel + LEG_COST * legs, float) + extra
            for j in np.argsort(cost)[:3]:
                lo, hi = grid[idx[j]], grid[idx[j] + 1]
                candidates.append((float(cost[j]), family, moves, leg, lo, hi, start, need, rest))
    candidates.sort(key=lambda c: c[0])
    for _, family, moves, leg, a, b, start, need, rest in candidates[:MAX_REFINED]:
        value = _refine(system, start, moves, leg, need, a, b)
        plan = _plan(system, q, [*rest, *_fill(moves, leg, value)], family, need0)
        if abs(plan.residual) <= ROOT_TOL:
            return plan
    target = nearest_equivalent(system, q)
    moves = [(j, float(target[j])) for j in range(nj)]
    return _plan(system, q, moves, "direct", need0)


def _plan(
    system: ReducedSystem, q: np.ndarray, moves: list[tuple[int, Any]], family: str, need: float
) -> Plan:
    nj = joint_count(system)
    rot = float(path_rotation(system, q, moves))
    travel, _ = _travel(q, moves, nj)
    cur = [float(q[j]) for j in range(nj)]
    kept = []
    for axis, value in moves:  # empty legs dropped
        if abs(float(value) - cur[axis]) > 1e-12:
            kept.append((int(axis), float(value)))
            cur[axis] = float(value)
    return Plan(tuple(kept), family, rot, float(_residual(system, rot, need)), float(travel))


def _refine(
    system: ReducedSystem,
    q: np.ndarray,
    moves: list[tuple[int, Any]],
    leg: int,
    need: float,
    a: float,
    b: float,
) -> float:
    """The root in [a, b] of the wrapped residual (Illinois regula falsi)."""

    def f(x: float) -> float:
        rot = float(path_rotation(system, q, _fill(moves, leg, x)))
        return float(_residual(system, rot, need))

    fa, fb = f(a), f(b)
    if fa == 0.0:
        return a
    if np.sign(fa) == np.sign(fb):  # the coarse bracket missed on the fine legs: the nearer end
        return a if abs(fa) < abs(fb) else b
    side = 0
    x = a
    for _ in range(REFINE_ITERATIONS):
        x = (a * fb - b * fa) / (fb - fa)
        fx = f(x)
        if fx == 0.0 or abs(b - a) < 1e-14:
            break
        if np.sign(fx) == np.sign(fb):
            b, fb = x, fx
            if side == -1:
                fa *= 0.5
            side = -1
        else:
            a, fa = x, fx
            if side == 1:
                fb *= 0.5
            side = 1
        if abs(fx) < 1e-13:
            break
    return float(x)


# ----------------------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class JointsReached(EventBase):
    """Event max(|H - H_ref|, |N - N_ref|) / tol - 1: a leg has brought both joints to their
    references.

    ``H_ref`` and ``N_ref`` are floats for one run; a :meth:`stack` of many runs' events holds
    them as arrays (one per run), evaluated on those runs' stacked states in one go: the same
    operations element by element, so the same numbers as each event on its own.
    """

    system: ReducedSystem
    H_ref: float | np.ndarray
    N_ref: float | np.ndarray
    tol: float

    def __post_init__(self) -> None:
        s = self.system
        iH = s.coordinates.index(s.constrained)
        # the supervisor asks once per run and instant: plain floats and indices at hand
        object.__setattr__(self, "_iH", iH)
        object.__setattr__(self, "_iN", s.coordinates.index(s.zero_dynamics))
        H_ref = self.H_ref if np.ndim(self.H_ref) else float(self.H_ref)
        object.__setattr__(self, "_H_at", float(s.qr[iH]) + H_ref)

    def family(self) -> tuple[Any, ...]:
        return ("joints_reached", self.tol)

    def stack(self, events: list[Any]) -> JointsReached:
        H_ref = np.array([e.H_ref for e in events], float)
        N_ref = np.array([e.N_ref for e in events], float)
        return JointsReached(self.system, H_ref, N_ref, self.tol)

    def __call__(self, q: np.ndarray) -> np.ndarray | float:
        if np.ndim(q) == 1:
            h = abs(float(q[self._iH]) - self._H_at)
            return max(h, abs(float(q[self._iN]) - self.N_ref)) / self.tol - 1.0
        q = np.asarray(q, float)
        h = np.abs(q[..., self._iH] - self._H_at)
        return np.maximum(h, np.abs(q[..., self._iN] - self.N_ref)) / self.tol - 1.0

    def key(self) -> tuple[Any, ...]:
        """What tells this event from another, apart from the system it reads."""
        return ("joints_reached", self.H_ref, self.N_ref, self.tol)


@dataclass(frozen=True, eq=False)
class JointsAt(EventBase):
    """Event max_j |q_j - ref_j| / tol - 1 over every actuated joint: a leg of a robot with
    more than two joints has brought them to their references (:class:`JointsReached` for
    two). ``refs`` is one run's (n_joints,) or, :meth:`stack`-ed, one row per run."""

    system: ReducedSystem
    refs: tuple[float, ...] | np.ndarray
    tol: float

    def family(self) -> tuple[Any, ...]:
        return ("joints_at", self.tol)

    def stack(self, events: list[Any]) -> JointsAt:
        return JointsAt(self.system, np.array([e.refs for e in events], float), self.tol)

    def __call__(self, q: np.ndarray) -> np.ndarray | float:
        q = np.asarray(q, float)
        refs = np.asarray(self.refs, float)
        e = np.max(np.abs(q[..., : refs.shape[-1]] - refs), axis=-1) / self.tol - 1.0
        return float(e) if np.ndim(e) == 0 else e

    def key(self) -> tuple[Any, ...]:
        return ("joints_at", tuple(np.asarray(self.refs, float).ravel().tolist()), self.tol)


class JointController:
    """The departure law of :class:`GlobalSchedule` for any number of actuated joints: each
    joint to its reference, u_j = -lambda_j (q_j - q_j,ref), lambda1 for the first joint (H's)
    and lambda3 for the others (N's and the rest), as VCC's stage 0 moves two joints (R2 = I);
    then every input scaled by one factor to max_j |u_j| <= u_limit
    (:func:`~vcc_mj.core.control.scale_to_limit`). The legs move one joint at a time, so this
    is the two-joint law on every leg. It inverts no decoupling matrix: ``det`` is 1 and there
    is no P2 margin (NaN).

    Parameters
    ----------
    system
        the reduced model (:class:`~vcc_mj.core.systems.joints.JointsSystem`).
    gains
        lambda1, lambda3 [1/s] (lambda2 is not used).
    u_limit
        bound on max_j |u_j| [the inputs' units].
    """

    def __init__(self, system: ReducedSystem, gains: Gains, *, u_limit: float | None) -> None:
        if u_limit is None:
            raise ValueError("schedule.kind global needs schedule.u_limit (it times the legs)")
        self.system = system
        self.gains = gains
        self.u_limit = float(u_limit)
        nj = joint_count(system)
        lams = [gains.lambda1 if j == 0 else gains.lambda3 for j in range(nj)]
        #: per joint [1/s], shape (n_joints,) (or (B, n_joints) for gains varied per run)
        self._lam = np.stack(np.broadcast_arrays(*(np.asarray(v, float) for v in lams)), axis=-1)

    def command(self, q: np.ndarray, segment: Segment) -> tuple[np.ndarray, np.ndarray]:
        """u (..., n_joints) and det = 1 (...) at states q (..., n_joints + 1): towards the
        segment's ``joint_refs`` in a leg (stage 0), towards the target's joints in any other
        segment (the hold once the plans are done, or a run that starts at its target)."""
        q = np.asarray(q, float)
        if segment.stage == Stage.DEPARTURE and segment.joint_refs is not None:
            refs = np.asarray(segment.joint_refs, float)
        else:
            refs = np.asarray(self.system.qr, float)[..., : self._lam.shape[-1]]
        u = scale_to_limit(-self._lam * (q[..., : refs.shape[-1]] - refs), self.u_limit)
        det = np.ones(q.shape[:-1])
        return u, (np.float64(1.0) if det.ndim == 0 else det)

    def singularity_margin(self, q: np.ndarray, det: np.ndarray) -> np.ndarray:
        return np.full(np.shape(q)[:-1], np.nan)[()]

    def p2_margin(self, q: np.ndarray) -> np.ndarray:
        return np.full(np.shape(q)[:-1], np.nan)[()]


class GlobalSchedule(CyclesSchedule):
    """Plans of joint legs (:func:`plan_path`) until |theta - theta_r| <= theta_tol.

    Parameters
    ----------
    controller
        the run's controller (its system is the model the plans are made on; its u_limit and
        lambda1, lambda3 time the legs): VCC's for two actuated joints, a
        :class:`JointController` for more.
    T
        length of the run [s].
    theta_tol
        wrapped body-angle error [rad] that ends the planning.
    max_cycles
        most plans (the first and the corrections).
    move_tol
        a leg ends once both joints are within this of their references.
    final_tol
        ... the last leg of a plan within this (then the joints are held at the target).
    sizes, max_turns
        as :func:`plan_path`.

    Attributes
    ----------
    cycles
        plans started.
    log
        one dict per finished plan: time, body-angle error, the plan, whether another follows.
    """

    def __init__(
        self,
        controller: VCCController | JointController,
        T: float,
        *,
        theta_tol: float,
        max_cycles: int,
        move_tol: float,
        final_tol: float,
        sizes: tuple[float, ...] = (0.6,),
        max_turns: int = 2,
    ) -> None:
        super().__init__(
            controller,
            T,
            H_tol=final_tol,
            F_tol=final_tol,
            N_tol=final_tol,
            theta_tol=theta_tol,
            max_cycles=max_cycles,
            departure=1.0,
        )
        if controller.u_limit is None:
            raise ValueError("schedule.kind global needs schedule.u_limit (it times the legs)")
        s = controller.system
        if (s.constrained, s.zero_dynamics) != tuple(s.coordinates[:2]):
            # the legs address the joints as (H's, N's) = coordinates 0 and 1
            raise ValueError(
                f"schedule.kind global: {s.name} has H on {s.constrained} and N on "
                f"{s.zero_dynamics}; the planner needs them as its first two coordinates"
            )
        self.move_tol, self.final_tol = float(move_tol), float(final_tol)
        self.sizes = tuple(float(s) for s in sizes)
        self.max_turns = int(max_turns)
        self._nj = joint_count(s)
        self._legs: list[tuple[tuple[float, ...], tuple[float, ...], float]] = []
        self._plan: Plan | None = None
        self._hold: tuple[float, ...] = (0.0,) * self._nj

    def _segment(self, t: float, cur: tuple[float, ...], ref: tuple[float, ...], tol: float):
        """A leg from joints ``cur`` to ``ref`` starting at t: stage 0 with both references
        (with more than two joints: every joint's, :class:`JointController`)."""
        s, ctl = self.controller.system, self.controller
        lam = min(float(ctl.gains.lambda1), float(ctl.gains.lambda3))
        span = max(abs(r - c) for r, c in zip(ref, cur, strict=True))
        t_end = t + span / float(ctl.u_limit) + DEPART_MAX_TIME_CONSTANTS / lam
        if self._nj != 2:
            return Segment(
                Stage.DEPARTURE, min(t_end, self.T), JointsAt(s, ref, tol), joint_refs=ref
            )
        H_ref = ref[0] - float(s.qr[0])
        return Segment(
            Stage.DEPARTURE,
            min(t_end, self.T),
            JointsReached(s, H_ref, ref[1], tol),
            H_ref=H_ref,
            N_ref=ref[1],
        )

    def duration(self, plan: Plan) -> float:
        """Estimated time of a plan [s]: its travel at u_limit plus each leg's tail."""
        ctl = self.controller
        lam = min(float(ctl.gains.lambda1), float(ctl.gains.lambda3))
        tail = math.log(max(float(ctl.u_limit) / (lam * self.move_tol), 1.0)) / lam
        return plan.travel / float(ctl.u_limit) + len(plan.moves) * tail

    def _start_plan(self, t: float, q: np.ndarray) -> Segment:
        s = self.controller.system
        plan = plan_path(s, q, sizes=self.sizes, max_turns=self.max_turns)
        self._plan = plan
        self.cycles += 1
        self._cycle_start = float(t)
        cur = tuple(float(q[j]) for j in range(self._nj))
        legs = []
        for i, (axis, value) in enumerate(plan.moves):
            ref = tuple(value if j == axis else c for j, c in enumerate(cur))
            tol = self.final_tol if i == len(plan.moves) - 1 else self.move_tol
            legs.append((cur, ref, tol))
            cur = ref
        if not legs:  # the joints are at the target already
            target = nearest_equivalent(s, q)
            legs.append((cur, tuple(float(v) for v in target), self.final_tol))
        self._hold = legs[-1][1]
        self._legs = legs
        return self._next_leg(t)

    def _next_leg(self, t: float) -> Segment:
        cur, ref, tol = self._legs.pop(0)
        return self._segment(t, cur, ref, tol)

    def start(self, t0: float, q0: np.ndarray) -> Segment:
        return self._start_plan(t0, np.asarray(q0, float))

    def advance(self, t: float, q: np.ndarray, seg: Segment) -> Segment | None:
        if seg.event is None:  # the final hold ran to T
            return None
        if self._legs:
            return self._next_leg(t)
        return self._plan_done(t, np.asarray(q, float))

    def _plan_done(self, t: float, q: np.ndarray) -> Segment:
        s = self.controller.system
        err = float(body_angle_error(s, q))
        left = self.T - t
        nxt = None
        if abs(err) > self.theta_tol and self.cycles < self.max_cycles:
            nxt = plan_path(s, q, sizes=self.sizes, max_turns=self.max_turns)
        fits = nxt is not None and self.duration(nxt) <= left
        again = nxt is not None and fits
        assert self._plan is not None
        self.log.append(
            {
                "t": float(t),
                "theta_error": err,
                "another_cycle": again,
                "time_left": fits or nxt is None,
                "plan": self._plan.as_dict(),
            }
        )
        if again:
            return self._start_plan(t, q)
        if self._nj != 2:
            return Segment(Stage.DEPARTURE, self.T, None, joint_refs=self._hold)
        H_ref = self._hold[0] - float(s.qr[0])
        return Segment(Stage.DEPARTURE, self.T, None, H_ref=H_ref, N_ref=self._hold[1])


__all__ = [
    "GlobalSchedule",
    "JointController",
    "JointsAt",
    "JointsReached",
    "Plan",
    "joint_count",
    "nearest_equivalent",
    "path_rotation",
    "plan_path",
]
