"""The supervisor's guards, each written once: non-finite states, joint jumps, the P2 margin,
divergence, saturation counts; their thresholds (:class:`GuardLimits`) and the trips' texts.
:class:`Guards` is the part of :class:`~vcc_mj.sim.supervisor.Supervisor` that checks them (the
module docstring of :mod:`vcc_mj.sim.supervisor` describes each guard)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..core.floatmath import div_quiet
from ..core.schedules import stage1_converged
from ..core.stages import Stage
from .arrays import (
    NAN,
    STAGE1,
    all_true,
    any_true,
    nonzero,
    per_run_times,
    row_any,
    row_max,
)
from .status import Reason, Trip, format_state, num


def below(x: float, bound: float) -> str:
    """x with the digits it takes to read as different from ``bound`` (printed with :g): a
    margin of 0.00099 below a threshold of 0.001 must not print as "0.001 < 0.001"."""
    if not np.isfinite(x):
        return f"{x:g}"
    for digits in range(3, 18):
        text = f"{x:.{digits}g}"
        if float(text) != float(f"{bound:g}"):
            return text
    return repr(float(x))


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


def side_text(sign: float) -> str:
    return "det(R1)/H > 0" if sign > 0 else "det(R1)/H < 0"


class Guards:
    """The guards of :class:`~vcc_mj.sim.supervisor.Supervisor` (its state: see there)."""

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
        t = per_run_times(t, self.B)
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
        in1 = (self.stage if every else self.stage[idx]) == STAGE1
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
                for j in nonzero(low):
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
            for j in nonzero(cap):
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
            any_over = row_any(over)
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
        watch, mu = False, NAN
        if stage[0] == STAGE1:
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
        mu = float(self._side[i] * m / scale) if np.isfinite(scale) else NAN
        H = float(s.H(q))
        m_target, m_start, t_start = self.m_target[i], self._m_start[i], self._t_start[i]
        start_side = side_text(self._side[i])
        target_side = side_text(np.sign(m_target) or 1.0)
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
                f"is {below(abs(mu), self.threshold)} of the margin at the target "
                f"({m_target:.3g}), below simulation.singular_threshold = {self.threshold:g}"
            )
        else:
            where = (
                f"P2 singularity before convergence at t = {t:.6g} s in stage 1: the normalised "
                f"margin det(R1)/H / max(|start value| = {abs(m_start):.3g}, |target "
                f"value| = {abs(m_target):.3g}) fell to {below(mu, self.threshold)} < "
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


__all__ = ["GuardLimits", "Guards", "below", "side_text"]
