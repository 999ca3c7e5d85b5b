"""The reduced batch at compiled speed: :class:`RK4Plant`'s steps, the VCC law and the
supervisor's uneventful instants of every run in one numba kernel.

:class:`RK4Plant` steps all runs in lockstep on numpy arrays: each step costs numpy's overhead of
some hundred operations, and a batch takes as many steps as its slowest run (a run near a
singular curve shortens its steps to ``max_dq / |u|``). :class:`CompiledPlant` is the same plant
-- the same fixed-step RK4, shortened to land on each segment end and to move no coordinate by
more than ``max_dq``, the same law (:class:`vcc_mj.core.control.VCCController`, component by
component in the same order) -- whose :meth:`step` advances each run on its own, step after
step, through every instant at which nothing happens, doing there what the loop and the
supervisor do at such an instant (the inputs, the guards' bookkeeping: peak inputs, joint path,
N excursion, the P2 margin's minimum, the saturation count; the segment's event value; the
converged time of :class:`vcc_mj.sim.rest.Settling`). It stops each run at the first instant at
which something may happen -- its segment is due (its end time, its event crossing zero), a
guard may trip (a value not finite, the P2 margin below the threshold, ``u_cap``), it may be at
rest, or its run ends -- and hands that instant to the loop (:func:`vcc_mj.sim.loop.run`), whose
supervisor does it as for any plant: schedules, trips and their messages are the supervisor's.

Covered: the reduced space robot (:class:`vcc_mj.core.systems.space.SpaceRobot`, one set of
parameters for the batch, no angular momentum, the controller's model as the plant) under VCC
with or without ``u_limit``, on the fixed and event schedules with or without the departure
first (events ``Departed``, ``Stage1Converged``), on the cycles schedule without loops (the
converged schedule of ``space_robot_converged``: departures, stage 1 to its event, stage 2 to
``AtTarget``, the next cycle decided by the schedule at the instant the loop does) and on the
global schedule (its legs' event ``JointsReached``; the planning is the schedule's, at the
instants the loop does).
:func:`covers` says whether a batch is covered; :func:`vcc_mj.simulation.simulate_batch_reduced`
falls back to :class:`RK4Plant` where it is not (or where numba is not installed). The numbers
equal RK4Plant's to rounding: the same formulas in the same order, but libm's atan2 for numpy's
(tests/test_compiled.py).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ...core.control import VCCController
from ...core.reorient import GlobalSchedule, JointsReached, joint_count
from ...core.schedules import (
    AtTarget,
    CyclesSchedule,
    Departed,
    DepartureFirst,
    EventSchedule,
    FixedSchedule,
    Stage1Converged,
)
from ...core.stages import Stage
from ...core.systems.space import SpaceRobot
from ..status import Trip
from ..supervisor import Runs, Supervisor
from . import reduced
from .reduced import stalled_trip, step_budget

try:  # the compiled path is optional: without numba the batch is RK4Plant's
    import numba
except ImportError:  # pragma: no cover - the fallback is tested by forcing it
    numba = None

#: event kinds of a segment, as the kernel reads them
EV_NONE, EV_DEPARTED, EV_STAGE1, EV_JOINTS, EV_AT_TARGET = 0, 1, 2, 3, 4
#: what stopped a run in the kernel
AT_INSTANT, STALLED, NOT_FINITE, BUDGET = 0, 1, 2, 3

# indices of the kernel's constants
(
    A0, A1, A2, A12, B0, B1, BC12, C0, C2, QR0, QR1, QR2, F0, N0, W1, R_, W4, HALF_R, PHI,
    C_LIN, C_ATAN, K_, SMALL, E_, E2, ALPHA, GAMMA, ETA, LAM1, LAM2, LAM3, H_TOL, F_TOL, THR,
    U_MAX, U_CAP, TOL_TH, TOL_J, WRAP0, WRAP1, WRAP2, T_, DT, MAX_DQ, MIN_DT, MAX_STEPS,
    DUE_MARGIN, REST_TOL, U_LIM, REPORT_T, N_CONST,
) = range(51)  # fmt: skip


def available() -> bool:
    """Whether numba is installed (the compiled path can run)."""
    return numba is not None


def covers(runs: Runs, sup: Supervisor, plant_system: Any, *, recorder: Any = None) -> str | None:
    """None if :class:`CompiledPlant` covers this batch, else why not (a sentence)."""
    if numba is None:
        return "numba is not installed"
    if recorder is not None:
        return "a recorder samples every step"
    ctl = runs.controller
    if type(ctl) is not VCCController:
        return "the controller is not VCC"
    if type(ctl.system) is not SpaceRobot or plant_system is not ctl.system:
        return "the model is not the reduced space robot the controller is designed on"
    if runs.varied:
        return "parameters or gains vary over the batch"
    if runs.L0 is not None and np.any(np.asarray(runs.L0) != 0):
        return "the runs carry angular momentum"
    if sup.limits.joint_speed_limit is not None:
        return "the joint-jump guard is on"
    for s in runs.schedules:
        inner = s.inner if type(s) is DepartureFirst else s
        if type(inner) is GlobalSchedule and joint_count(ctl.system) == 2:
            continue
        if type(inner) is CyclesSchedule:
            if inner.loop_size is not None:
                return "the cycles schedule's loops are not covered"
            if type(inner.stage1_event) is not Stage1Converged:
                return "stage 1's event has anti-windup bounds"
            if inner.N_excursion_max or inner.F_growth_max:
                return "stage 1's event has anti-windup bounds"
            continue
        if type(inner) not in (FixedSchedule, EventSchedule):
            return f"schedule {type(inner).__name__} is not covered"
        if type(inner) is EventSchedule and type(inner.stage1_event) is not Stage1Converged:
            return "stage 1's event has anti-windup bounds"
        if type(inner) is EventSchedule and (inner.N_excursion_max or inner.F_growth_max):
            return "stage 1's event has anti-windup bounds"
    return None


def _constants(sup: Supervisor, plant: CompiledPlant, rest_tol: float | None) -> np.ndarray:
    s = sup.system
    kc = s.kernel_constants()
    g = sup.controller.gains
    lim, tol = sup.limits, sup.tolerance
    c = np.zeros(N_CONST)
    nan = math.nan
    for idx, key in (
        (A0, "a0"), (A1, "a1"), (A2, "a2"), (A12, "a12"), (B0, "b0"), (B1, "b1"),
        (BC12, "bc12"), (C0, "c0"), (C2, "c2"), (W1, "W1"), (R_, "R"), (W4, "W4"),
        (HALF_R, "half_R"), (PHI, "phi"), (C_LIN, "c_lin"), (C_ATAN, "c_atan"), (K_, "k"),
        (SMALL, "small"), (E_, "e"), (E2, "e2"), (ALPHA, "alpha"), (GAMMA, "gamma"),
        (ETA, "eta"),
    ):  # fmt: skip
        c[idx] = kc[key]
    c[QR0], c[QR1], c[QR2] = (float(v) for v in s.qr)
    c[F0], c[N0] = float(s.F0), float(s.N0)
    c[LAM1], c[LAM2], c[LAM3] = float(g.lambda1), float(g.lambda2), float(g.lambda3)
    c[H_TOL], c[F_TOL], c[THR] = sup.H_tol, sup.F_tol, sup.threshold
    c[U_MAX] = nan if lim.u_max is None else float(lim.u_max)
    c[U_CAP] = nan if lim.u_cap is None else float(lim.u_cap)
    c[TOL_TH], c[TOL_J] = float(tol.theta), float(tol.joints)
    c[WRAP0], c[WRAP1], c[WRAP2] = (float(s.wraps(n)) for n in s.coordinates)
    c[T_], c[DT], c[MAX_DQ], c[MIN_DT] = plant.T, plant.dt, plant.max_dq, plant.min_dt
    c[MAX_STEPS] = float(plant.max_steps)
    c[DUE_MARGIN] = 1e-9 * max(1.0, sup.T)  # Supervisor._due's margin
    c[REST_TOL] = nan if rest_tol is None else float(rest_tol)
    u_limit = sup.controller.u_limit
    c[U_LIM] = nan if u_limit is None else float(u_limit)
    c[REPORT_T] = math.inf  # no progress to report: hand back only where something happens
    return c


def _segments(sup: Supervisor, idx: np.ndarray) -> np.ndarray:
    """Per run of idx: stage, t_end, H_ref, N_ref (NaN: None), lambda2 (NaN: the gain), event
    kind, the event's two numbers, holding, final -- as the kernel reads a segment."""
    out = np.zeros((len(idx), 11))
    for j, i in enumerate(idx.tolist()):
        seg = sup.segments[i]
        hold = bool(sup.holding[i])
        ev, kind, e1, e2, e3 = seg.event, EV_NONE, 0.0, 0.0, 0.0
        if ev is not None and not hold:
            if type(ev) is Departed:
                kind, e1 = EV_DEPARTED, float(ev.level)
            elif type(ev) is Stage1Converged:
                kind, e1, e2 = EV_STAGE1, float(ev.H_tol), float(ev.F_tol)
            elif type(ev) is JointsReached:  # its H_at = q_r,H + H_ref, as it computes it
                H_at = float(sup.system.qr[0]) + float(ev.H_ref)
                kind, e1, e2, e3 = EV_JOINTS, H_at, float(ev.N_ref), float(ev.tol)
            elif type(ev) is AtTarget:
                kind, e1, e2 = EV_AT_TARGET, float(ev.H_tol), float(ev.N_tol)
            else:  # pragma: no cover - covers() admits no other event
                raise TypeError(f"event {type(ev).__name__} is not covered")
        final = hold or (sup.t_end[i] >= sup.T - 1e-12 and (ev is None or hold))
        out[j] = (
            int(seg.stage),
            sup.t_end[i],
            seg.H_ref,
            math.nan if seg.N_ref is None else seg.N_ref,
            math.nan if seg.lambda2 is None else seg.lambda2,
            kind,
            e1,
            e2,
            hold,
            final,
            e3,
        )
    return out


def _jit(fn: Any) -> Any:
    """fn compiled by numba (cached on disk: a new process loads it), or fn itself without
    numba (then :func:`covers` keeps the batch on RK4Plant)."""
    if numba is None:
        return fn
    return numba.njit(cache=True, nogil=True, error_model="numpy")(fn)


_PI, _TWO_PI = math.pi, 2 * math.pi


@_jit
def _G(c, psi2):
    x = psi2 - c[PHI]
    if c[SMALL] != 0.0:
        e, alpha = c[E_], c[ALPHA]
        i1 = -math.sin(x)
        i2 = x / 2 + math.sin(2 * x) / 4
        inv = (x + e * i1 + c[E2] * i2) / alpha
        cos_inv = (math.sin(x) - e * i2) / alpha
        return c[GAMMA] * inv + c[ETA] * cos_inv
    m = math.floor((x + _PI) / _TWO_PI)
    y = x - _TWO_PI * m
    return c[C_LIN] * x + c[C_ATAN] * (
        m * _PI + math.atan2(c[K_] * math.sin(y / 2), math.cos(y / 2))
    )


@_jit
def _b_row(c, p1, p2):
    """The third row of B (theta_dot per joint speed): (b / a, c / a) of eq. (50)."""
    c1, c2, c12 = math.cos(p1), math.cos(p2), math.cos(p1 - p2)
    a = c[A0] + c[A1] * c1 + c[A2] * c2 + c[A12] * c12
    b = c[B0] + c[B1] * c1 + c[BC12] * c12
    cc = c[C0] + c[C2] * c2 + c[BC12] * c12
    return b / a, cc / a


@_jit
def _law(c, x0, x1, x2, stage, H_ref, N_ref, lam2):
    """u0, u1, det of VCCController._law at (x0, x1, x2) -- the rows [dH; dF or dN] B as
    _rows_times_B forms them, dH = (1, 0, 0) -- and B's third row there."""
    b20, b21 = _b_row(c, x0, x1)
    H = x0 - c[QR0]
    if stage == 1:
        r0 = -c[LAM1] * H
        l2 = c[LAM2] if math.isnan(lam2) else lam2
        F = x2 - _G(c, x1)
        r1 = -l2 * (F - c[F0])
        cx = math.cos(x1 - c[PHI])
        slope = (c[W4] + c[HALF_R] * cx) / (c[W1] + c[R_] * cx)
        s0, s1, s2 = 0.0, -slope, 1.0
    else:
        r0 = -c[LAM1] * H if stage == 2 else -c[LAM1] * (H - H_ref)
        if stage == 2:
            r1 = -c[LAM3] * (x1 - c[N0])
        elif math.isnan(N_ref):
            r1 = 0.0
        else:
            r1 = -c[LAM3] * (x1 - N_ref)
        s0, s1, s2 = 0.0, 1.0, 0.0
    # [dH; second] B, B = ((1, 0), (0, 1), (b20, b21)), each entry summed in order
    R00 = 1.0 * 1.0 + 0.0 * 0.0 + 0.0 * b20
    R01 = 1.0 * 0.0 + 0.0 * 1.0 + 0.0 * b21
    R10 = s0 * 1.0 + s1 * 0.0 + s2 * b20
    R11 = s0 * 0.0 + s1 * 1.0 + s2 * b21
    det = R00 * R11 - R01 * R10
    u0 = (R11 * r0 - R01 * r1) / det
    u1 = (R00 * r1 - R10 * r0) / det
    L = c[U_LIM]
    if math.isnan(L):
        return u0, u1, det, b20, b21
    if stage == 1:  # _scale_to_limit: both inputs by one factor
        u0, u1 = _scale(u0, u1, L)
        return u0, u1, det, b20, b21
    # _limit_second_row: the part steering N (r1) slowed first
    uH0 = (R11 * r0 - R01 * 0.0) / det
    uH1 = (R00 * 0.0 - R10 * r0) / det
    uN0, uN1 = u0 - uH0, u1 - uH1
    b0, b1 = _sigma_bound(uH0, uN0, L), _sigma_bound(uH1, uN1, L)
    bound = b0 if (b0 <= b1 or b0 != b0) else b1  # _nan_min
    if bound != bound:  # _sigma
        sigma = 1.0
    else:
        sigma = 0.0 if bound <= 0.0 else (1.0 if bound >= 1.0 else bound)
    u0, u1 = _scale(uH0 + sigma * uN0, uH1 + sigma * uN1, L)
    return u0, u1, det, b20, b21


@_jit
def _sigma_bound(u_H, u_N, L):
    """control._sigma_bound of floats."""
    if u_N > 0:
        return (L - u_H) / u_N
    if u_N == 0:
        return math.inf
    return (-L - u_H) / u_N


@_jit
def _scale(u0, u1, L):
    """control._scale_to_limit of floats: u times min(1, L / max |u_i|)."""
    a0, a1 = abs(u0), abs(u1)
    peak = a0 if (a0 >= a1 or a0 != a0) else a1  # _nan_max
    f = L / peak if peak > L else 1.0
    return u0 * f, u1 * f


@_jit
def _rates(b20, b21, u0, u1):
    """q_dot = B u (RK4Plant._f's einsum, entry by entry in order) from B's third row."""
    return 1.0 * u0 + 0.0 * u1, 0.0 * u0 + 1.0 * u1, b20 * u0 + b21 * u1


@_jit
def _wrap(x):
    return _PI - np.mod(_PI - x, _TWO_PI)


@_jit
def _advance(
    c, q, t, u, idx, seg, steps, code, q_bad, ev_prev, peak_u, joint_path, path_q,
    N_exc, min_margin, t_min_margin, side, scale, n_checked, n_sat, sat_in, first_sat,
    last_sat, conv_time,
):  # fmt: skip
    T = c[T_]
    for j in range(len(idx)):
        i = idx[j]
        stage = int(seg[j, 0])
        t_end, H_ref, N_ref, lam2 = seg[j, 1], seg[j, 2], seg[j, 3], seg[j, 4]
        ev_kind, e1, e2, e3 = int(seg[j, 5]), seg[j, 6], seg[j, 7], seg[j, 10]
        hold, final = seg[j, 8] != 0.0, seg[j, 9] != 0.0
        x0, x1, x2 = q[i, 0], q[i, 1], q[i, 2]
        ti = t[i]
        ua, ub = u[i, 0], u[i, 1]
        bx0, bx1 = _b_row(c, x0, x1)  # B's third row at the state (then from the law there)
        code[j] = AT_INSTANT
        while True:
            # ---- RK4Plant.step
            if steps[i] >= c[MAX_STEPS]:
                code[j] = BUDGET
                break
            k10, k11, k12 = _rates(bx0, bx1, ua, ub)
            target = min(t_end, T)
            speed = max(max(abs(k10), abs(k11)), abs(k12))
            if math.isnan(k10) or math.isnan(k11) or math.isnan(k12):
                speed = math.nan
            h = min(c[DT], target - ti)
            if speed * h > c[MAX_DQ]:
                h = c[MAX_DQ] / speed
            lands = h >= target - ti - c[MIN_DT]
            if h < c[MIN_DT] and ti < T - 1e-12:
                code[j] = STALLED
                break
            hh = 0.5 * h
            y0, y1, y2 = x0 + hh * k10, x1 + hh * k11, x2 + hh * k12
            v0, v1, _, by0, by1 = _law(c, y0, y1, y2, stage, H_ref, N_ref, lam2)
            k20, k21, k22 = _rates(by0, by1, v0, v1)
            y0, y1, y2 = x0 + hh * k20, x1 + hh * k21, x2 + hh * k22
            v0, v1, _, by0, by1 = _law(c, y0, y1, y2, stage, H_ref, N_ref, lam2)
            k30, k31, k32 = _rates(by0, by1, v0, v1)
            y0, y1, y2 = x0 + h * k30, x1 + h * k31, x2 + h * k32
            v0, v1, _, by0, by1 = _law(c, y0, y1, y2, stage, H_ref, N_ref, lam2)
            k40, k41, k42 = _rates(by0, by1, v0, v1)
            h6 = h / 6.0
            n0 = x0 + h6 * (k10 + 2 * k20 + 2 * k30 + k40)
            n1 = x1 + h6 * (k11 + 2 * k21 + 2 * k31 + k41)
            n2 = x2 + h6 * (k12 + 2 * k22 + 2 * k32 + k42)
            if not (math.isfinite(n0) and math.isfinite(n1) and math.isfinite(n2)):
                q_bad[j, 0], q_bad[j, 1], q_bad[j, 2] = n0, n1, n2
                code[j] = NOT_FINITE
                break
            x0, x1, x2 = n0, n1, n2
            ti = target if lands else ti + h
            steps[i] += 1
            # ---- the next instant: hand it to the loop if anything may happen there
            if ti >= T - 1e-12:
                break
            if ti >= c[REPORT_T]:  # a progress report is due: the loop takes this instant
                break
            if not hold and ti >= t_end - c[DUE_MARGIN]:
                break
            ev = math.nan
            if ev_kind == EV_DEPARTED:
                ev = e1 - abs(x0 - c[QR0])
            elif ev_kind == EV_STAGE1:
                hh1 = abs(x0 - c[QR0]) / e1
                ff1 = abs(x2 - _G(c, x1) - c[F0]) / e2
                ev = (math.nan if math.isnan(hh1) or math.isnan(ff1) else max(hh1, ff1)) - 1.0
            elif ev_kind == EV_JOINTS:
                hj, nj = abs(x0 - e1), abs(x1 - e2)
                ev = (math.nan if math.isnan(hj) or math.isnan(nj) else max(hj, nj)) / e3 - 1.0
            elif ev_kind == EV_AT_TARGET:  # AtTarget: max(|H| / H_tol, |N - N0| / N_tol) - 1
                ht, nt = abs(x0 - c[QR0]) / e1, abs(x1 - c[N0]) / e2
                ev = (math.nan if math.isnan(ht) or math.isnan(nt) else max(ht, nt)) - 1.0
            if ev_kind != EV_NONE and ev_prev[i] > 0 and ev <= 0:
                break
            w0, w1, det, nb0, nb1 = _law(c, x0, x1, x2, stage, H_ref, N_ref, lam2)
            a0, a1 = abs(w0), abs(w1)
            if not (math.isfinite(a0) and math.isfinite(a1)):
                break
            watch = False
            mu = math.nan
            if stage == 1:
                H = x0 - c[QR0]
                mu = side[i] * (det / H) / scale[i]
                hn = abs(H) / c[H_TOL]
                conv = False
                if hn <= 1.0:
                    fn = abs(x2 - _G(c, x1) - c[F0]) / c[F_TOL]
                    cv = (math.nan if math.isnan(fn) else max(hn, fn)) - 1.0
                    conv = cv <= 0
                watch = not conv
                if watch and not (mu >= c[THR]):
                    break
            if not math.isnan(c[U_CAP]) and max(a0, a1) > c[U_CAP]:
                break
            if final and not math.isnan(c[REST_TOL]):
                left = T - ti
                if left > 1e-12 and max(a0, a1) * left <= c[REST_TOL]:
                    r0_, r1_, r2_ = _rates(nb0, nb1, w0, w1)
                    rmax = max(max(abs(r0_), abs(r1_)), abs(r2_))
                    if rmax * left <= c[REST_TOL]:
                        break  # Settling decides: at rest
            # ---- nothing happens here: the update's, check's and Settling's bookkeeping
            if ev_kind != EV_NONE and not math.isnan(ev):
                ev_prev[i] = ev
            if not (peak_u[i, 0] >= a0):
                peak_u[i, 0] = a0
            if not (peak_u[i, 1] >= a1):
                peak_u[i, 1] = a1
            joint_path[i, 0] += abs(x0 - path_q[i, 0])
            joint_path[i, 1] += abs(x1 - path_q[i, 1])
            path_q[i, 0], path_q[i, 1] = x0, x1
            if watch and mu < min_margin[i]:
                min_margin[i], t_min_margin[i] = mu, ti
            Nd = abs(x1 - c[N0])
            if not (N_exc[i] >= Nd) and not math.isnan(Nd):
                N_exc[i] = Nd
            if not math.isnan(c[U_MAX]):
                n_checked[i] += 1
                o0, o1 = a0 > c[U_MAX], a1 > c[U_MAX]
                if o0 or o1:
                    n_sat[i] += 1
                    sat_in[i, 0] += o0
                    sat_in[i, 1] += o1
                    if math.isnan(first_sat[i]):
                        first_sat[i] = ti
                    last_sat[i] = ti
            if final:
                e0 = x0 - c[QR0]
                e1_ = x1 - c[QR1]
                e2_ = x2 - c[QR2]
                if c[WRAP0] != 0.0:
                    e0 = _wrap(e0)
                if c[WRAP1] != 0.0:
                    e1_ = _wrap(e1_)
                if c[WRAP2] != 0.0:
                    e2_ = _wrap(e2_)
                within = abs(e2_) <= c[TOL_TH] and abs(e0) <= c[TOL_J] and abs(e1_) <= c[TOL_J]
                if within:
                    if math.isnan(conv_time[i]):
                        conv_time[i] = ti
                else:
                    conv_time[i] = math.nan
            ua, ub = w0, w1
            bx0, bx1 = nb0, nb1
        q[i, 0], q[i, 1], q[i, 2] = x0, x1, x2
        t[i] = ti
        u[i, 0], u[i, 1] = ua, ub


def kernel() -> Any:
    """(advance, law): the compiled functions (compiled at their first call, or loaded from
    numba's cache)."""
    return _advance, _law


class CompiledPlant:
    """B runs of the reduced space robot on the compiled RK4 (see the module docstring).

    Parameters
    ----------
    system, B, T, dt, max_dq, min_dt, max_steps
        as :class:`vcc_mj.sim.plants.reduced.RK4Plant`.
    settling
        the batch's :class:`vcc_mj.sim.rest.Settling` (its converged times and rest test are
        kept through the uneventful instants too).
    """

    def __init__(
        self,
        system: SpaceRobot,
        B: int,
        T: float,
        *,
        dt: float = reduced.DT,
        max_dq: float = reduced.MAX_DQ,
        min_dt: float = reduced.MIN_DT,
        max_steps: int | None = None,
        settling: Any = None,
        report_every: float | None = None,
    ) -> None:
        self.system = system
        #: simulated seconds between the instants handed back for a progress report (None:
        #: only where something happens); the loop's bookkeeping there is the kernel's
        self.report_every = report_every
        self.B, self.T = B, float(T)
        self.dt, self.max_dq, self.min_dt = float(dt), float(max_dq), float(min_dt)
        self.max_steps = step_budget(T, dt, max_steps)
        self.settling = settling
        self.t = np.zeros(B)
        self.q = np.zeros((B, 3))
        self._u = np.zeros((B, 2))
        self._steps = np.zeros(B, np.int64)
        self.kernel_calls = 0
        self._c: np.ndarray | None = None

    # ---- the Plant interface (RK4Plant's) -------------------------------------------------------
    def reset(self, sup: Supervisor) -> None:
        self.t = np.zeros(self.B)
        self.q = np.array(sup.runs.q0, float)
        self._steps[:] = 0
        rest = None if self.settling is None else self.settling.rest_tol
        self._c = _constants(sup, self, rest)

    def state(self) -> tuple[np.ndarray, np.ndarray]:
        return self.t, self.q

    def apply(self, u: np.ndarray, sup: Supervisor) -> None:
        self._u = np.array(u, float)

    def at_end(self) -> np.ndarray:
        return self.t >= self.T - 1e-12

    def rates(self, idx: np.ndarray, u: np.ndarray) -> np.ndarray:
        """q_dot (len(idx), 3) of runs idx under u (B, 2) (:class:`vcc_mj.sim.rest.Settling`)."""
        with np.errstate(all="ignore"):
            Bx = self.system.B(self.q)
            return np.einsum("...ij,...j->...i", Bx, u)[idx]

    def skip_to_end(self, idx: np.ndarray) -> None:
        self.t = self.t.copy()
        self.t[idx] = self.T

    @property
    def steps(self) -> int:
        """The most steps any run took (RK4Plant's count of batch steps)."""
        return int(self._steps.max()) if self.B else 0

    def step(self, sup: Supervisor) -> None:
        idx = sup.active_indices()
        if not len(idx):
            return
        advance, _ = kernel()
        seg = _segments(sup, idx)
        code = np.zeros(len(idx), np.int64)
        q_bad = np.zeros((len(idx), 3))
        arrays = sup.guard_arrays()
        settling = self.settling
        conv = settling.converged_time if settling is not None else np.full(self.B, np.nan)
        self.t = self.t.copy()  # the loop's t of this instant stays as it was
        self.q = self.q.copy()
        if self.report_every is not None and self._c is not None:
            self._c[REPORT_T] = float(np.min(self.t[idx])) + self.report_every
        advance(
            self._c, self.q, self.t, self._u, idx.astype(np.int64), seg, self._steps, code,
            q_bad, sup.ev_prev, sup.peak_u, sup.joint_path, arrays["path_q"], sup.N_excursion,
            sup.min_margin, sup.t_min_margin, arrays["side"], arrays["scale"], sup.n_checked,
            sup.n_saturated, sup.saturated_per_input, sup.first_saturation,
            sup.last_saturation, conv,
        )  # fmt: skip
        self.kernel_calls += 1
        if not np.any(code):
            return
        stalled = idx[code == STALLED]
        if len(stalled):
            why = f"its step fell below {self.min_dt:g} s"
            sup.fail(stalled, [self._stalled(sup, i, why) for i in stalled])
        bad = np.flatnonzero(code == NOT_FINITE)
        if len(bad):
            sup.fail(
                idx[bad],
                [sup.finite_trip(int(idx[j]), float(self.t[idx[j]]), q_bad[j], None) for j in bad],
            )
        out = idx[code == BUDGET]
        if len(out):
            sup.fail(out, [self._stalled(sup, i, "the step budget ran out") for i in out])

    def _stalled(self, sup: Supervisor, i: int, why: str) -> Trip:
        return stalled_trip(sup, i, float(self.t[i]), self.q[i], why)

    def info(self) -> dict[str, Any]:
        return {
            "integrator": "RK4 (compiled, fixed step)",
            "dt": self.dt,
            "max_dq": self.max_dq,
            "steps": self.steps,
            "kernel_calls": self.kernel_calls,
        }


__all__ = ["CompiledPlant", "available", "covers", "kernel"]
_ = Stage  # the stages are the kernel's ints 0, 1, 2
