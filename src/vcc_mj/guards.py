"""Run-time guards shared by the reduced and the MuJoCo simulators.

A run must stop with an explanation, not with NaNs, when

* stage 1 approaches a singularity of R1 before convergence -- the paper's problem P2
  (Section 2.2; the D = 0 curves of Fig. 5);
* the state or the input stops being finite;
* MuJoCo reports a warning (instability, bad QACC, ...).

It also counts, without stopping, the instants where the commanded joint speed is beyond the
actuators' range ``mujoco.u_max`` (saturation).

The P2 margin
-------------
``VCCController.p2_margin(q) = det(R1)/H`` removes the zero of det(R1) that P1 expects at H = 0,
so it crosses zero exactly on a D = 0 curve. Its size depends on the robot and the units, so the
guard compares the *normalised* margin

    mu(q) = side * p2_margin(q) / max(|p2_margin at the stage-1 start|, |p2_margin at the target|)

with ``simulation.singular_threshold``, where ``side`` is the sign of the margin where stage 1
started. ``mu`` is at most 1 at the start, and it falls below the threshold before the margin
changes sign, so the run is stopped on the near side of the singular curve. The target term
(the P1 limit of the margin at q_r, eq. 45) keeps a start that is itself almost on a singular
curve from normalising itself to 1. The guard is active in stage 1 only until convergence
(|H| <= ``schedule.H_tol`` and |F - F0| <= ``schedule.F_tol``); after that det(R1) -> 0 is P1's
expected zero, not P2. Stage 0 and stage 2 use R2, which is the identity for all three systems
(H and N are actuated coordinates), so they cannot be singular.

How a simulator uses it
-----------------------
::

    guard = RunGuard.from_config(cfg, controller)
    trip = guard.begin_segment(t, q, seg.stage)       # at the start of every schedule segment
    ...                                               # at every control/sample instant:
    trip = trip or guard.check(t, q, u, seg.stage)    # None, or a GuardTrip: stop the run
    guard.count_saturation(t, u)                      # MuJoCo: the commanded speed, unclipped
    ...
    result.info["guards"] = guard.summary()
    if trip: result.status, result.reason, result.message = trip.result_fields()
             result.events.append(trip.event())
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

if TYPE_CHECKING:
    from .config import Config
    from .vcc import VCCController

STATUS_OK = "ok"
STATUS_FAILED = "failed"
STATUS_INTERRUPTED = "interrupted"

REASON_SINGULAR_P2 = "singular_P2"
REASON_NON_FINITE = "non_finite"
REASON_INTEGRATION = "integration_failed"
REASON_MUJOCO_WARNING = "mujoco_warning"
REASON_UNSTABLE = "unstable"
REASON_INTERRUPTED = "interrupted"

#: A MuJoCo joint moving faster than this many times u_max between two checks is an instability.
JUMP_FACTOR = 2.0

#: Relative displacement of H used to evaluate the P1 limit of det(R1)/H at the target: the
#: margin is smooth in H, so the one-sided value differs from the limit by O(1e-6) relative.
_LIMIT_STEP = 1e-6


@dataclass
class GuardTrip:
    """Why and where a run had to stop.

    Attributes
    ----------
    reason
        machine-readable tag (``singular_P2``, ``non_finite``, ``mujoco_warning``, ...).
    message
        one-paragraph explanation for the user, with time and state.
    t, q, stage
        where it happened.
    details
        numbers behind the message (margins, thresholds, side of the start, ...).
    """

    reason: str
    message: str
    t: float
    q: np.ndarray
    stage: int
    coordinates: tuple[str, ...] = ()
    details: dict[str, Any] = field(default_factory=dict)

    def result_fields(self) -> tuple[str, str, str]:
        """``(status, reason, message)`` for :class:`~vcc_mj.result.SimulationResult`."""
        return STATUS_FAILED, self.reason, self.message

    def event(self) -> dict[str, Any]:
        """The entry for ``SimulationResult.events`` (and metrics.json)."""
        names = self.coordinates or tuple(f"q{i + 1}" for i in range(len(self.q)))
        return {
            "kind": "failure",
            "reason": self.reason,
            "t": float(self.t),
            "stage": int(self.stage),
            "state": {c: _num(v) for c, v in zip(names, np.asarray(self.q, float), strict=True)},
            **self.details,
        }


def _num(v: Any) -> float | str:
    """A JSON-safe number: NaN/Inf become strings rather than invalid JSON."""
    x = float(v)
    return x if np.isfinite(x) else repr(x)


def _fmt_state(coords: Sequence[str], q: ArrayLike) -> str:
    return ", ".join(f"{c} = {float(v):.6g}" for c, v in zip(coords, np.asarray(q), strict=True))


def reference_margin(controller: VCCController) -> float:
    """det(R1)/H at the target, in the limit H -> 0 (the paper's L of eq. 45, normalised).

    Evaluated one small step off the control constraint, along the gradient of H.
    """
    s = controller.system
    qr = np.asarray(s.qr, float)
    g = np.asarray(s.dH(qr), float)
    step = _LIMIT_STEP * max(1.0, float(np.max(np.abs(qr))))
    with np.errstate(all="ignore"):
        return float(controller.p2_margin(qr + step * g / float(g @ g)))


class RunGuard:
    """Checks of one closed-loop run; see the module docstring for the P2 normalisation.

    Parameters
    ----------
    controller
        the run's VCC controller (its system gives H, F, F0, D).
    threshold
        ``simulation.singular_threshold``: stop when the normalised P2 margin falls below it.
    H_tol, F_tol
        ``schedule.H_tol``/``F_tol``: stage 1 has converged when both |H| and |F - F0| are below.
    u_max
        actuator speed range (``mujoco.u_max``) for the saturation count; None: no count.
    joint_speed_limit
        largest believable speed of the actuated coordinates between two checks (MuJoCo: the
        servos are clamped to u_max, so a much faster motion is a numerical instability, not a
        P2 singularity); None: not checked (the reduced model has no actuator limit).
    """

    def __init__(
        self,
        controller: VCCController,
        *,
        threshold: float = 1e-3,
        H_tol: float = 1e-6,
        F_tol: float = 1e-6,
        u_max: float | None = None,
        joint_speed_limit: float | None = None,
    ) -> None:
        self.controller = controller
        self.joint_speed_limit = None if joint_speed_limit is None else float(joint_speed_limit)
        self._last: tuple[float, np.ndarray] | None = None
        self.system = controller.system
        self.threshold = float(threshold)
        self.H_tol, self.F_tol = float(H_tol), float(F_tol)
        self.u_max = None if u_max is None else float(u_max)
        self.coordinates: tuple[str, ...] = tuple(self.system.coordinates)
        self.inputs: tuple[str, ...] = tuple(self.system.inputs)
        self.m_target = reference_margin(controller)
        # set by begin_segment at each stage-1 start
        self._active = False
        self._scale = float("nan")
        self._side = 1.0
        self._m_start = float("nan")
        self._t_start = float("nan")
        self._first_start: dict[str, Any] | None = None
        self._min_mu = float("inf")
        self._t_min_mu: float | None = None
        # saturation
        self._n_checked = 0
        self._n_saturated = 0
        self._per_input = np.zeros(len(self.inputs), dtype=int)
        self._peak = np.zeros(len(self.inputs))
        self._first_sat: float | None = None
        self._last_sat: float | None = None

    @classmethod
    def from_config(
        cls, cfg: Config, controller: VCCController, *, model: str = "reduced"
    ) -> RunGuard:
        """The guard with the thresholds of a config.

        With ``model="mujoco"`` the actuated joints may not move faster than
        ``JUMP_FACTOR * mujoco.u_max`` between two checks.
        """
        sch, sim = cfg.schedule, cfg.simulation
        limit = JUMP_FACTOR * cfg.mujoco["u_max"] if model == "mujoco" else None
        return cls(
            controller,
            threshold=sim["singular_threshold"],
            H_tol=sch["H_tol"],
            F_tol=sch["F_tol"],
            # the chained form has no actuators: nothing to saturate
            u_max=None if cfg.system == "chained_form" else cfg.mujoco["u_max"],
            joint_speed_limit=limit,
        )

    # ------------------------------------------------------------------------------------------
    def margin(self, q: ArrayLike) -> np.ndarray:
        """det(R1)/H (unnormalised)."""
        with np.errstate(all="ignore"):
            return self.controller.p2_margin(q)

    def normalised_margin(self, q: ArrayLike, det_R1: ArrayLike | None = None) -> np.ndarray:
        """mu(q) of the current stage-1 segment (1 at its start at most, < 0 past a D = 0 curve).

        ``det_R1``: det(R1) at q if the caller has it (saves evaluating R1 again).
        """
        ctl = self.controller
        with np.errstate(all="ignore"):
            m = ctl.p2_margin(q) if det_R1 is None else ctl.p2_margin_from_det(q, det_R1)
            return self._side * m / self._scale

    def converged(self, q: ArrayLike) -> bool:
        """Stage 1 has converged: |H| <= H_tol and |F - F0| <= F_tol."""
        s = self.system
        return bool(abs(float(s.H(q))) <= self.H_tol and abs(float(s.F(q) - s.F0)) <= self.F_tol)

    @staticmethod
    def _side_text(sign: float) -> str:
        return "det(R1)/H > 0" if sign > 0 else "det(R1)/H < 0"

    def begin_segment(self, t: float, q: ArrayLike, stage: int) -> GuardTrip | None:
        """Call at the start of every schedule segment; returns a trip for a singular start.

        At a stage-1 start the margin's reference value and side are recorded.
        """
        q = np.asarray(q, float)
        self._active = stage == 1
        if not self._active:
            return None
        trip = self._check_finite(t, q, None, stage)
        if trip is not None:
            return trip
        m0 = float(self.margin(q))
        self._m_start, self._t_start = m0, float(t)
        self._side = float(np.sign(m0)) if m0 != 0 else float(np.sign(self.m_target) or 1.0)
        scale = max(abs(m0), abs(self.m_target)) if np.isfinite(m0) else float("nan")
        self._scale = scale if np.isfinite(scale) and scale > 0 else float("nan")
        if self._first_start is None:
            self._first_start = {
                "t": float(t),
                "p2_margin": _num(m0),
                "side": self._side_text(self._side),
            }
        if self.converged(q):
            return None
        mu = float(self.normalised_margin(q)) if np.isfinite(self._scale) else float("nan")
        self._observe(t, mu)
        if not (np.isfinite(mu) and mu >= self.threshold):
            return self.p2_trip(t, q, stage, at_start=True)
        return None

    def _observe(self, t: float, mu: float) -> None:
        if np.isfinite(mu) and mu < self._min_mu:
            self._min_mu, self._t_min_mu = mu, float(t)

    def p2_event(self) -> Callable[[float, np.ndarray], float]:
        """Continuous event ``mu(q) - threshold`` (decreasing through 0 at the trip) for an ODE
        integrator's root finding; +1 once stage 1 has converged. Valid in the current stage-1
        segment."""

        def event(t: float, q: np.ndarray) -> float:
            if self.converged(q):
                return 1.0
            mu = float(self.normalised_margin(q))
            self._observe(t, mu)
            return mu - self.threshold if np.isfinite(mu) else -1.0

        return event

    def check(
        self,
        t: float,
        q: ArrayLike,
        u: ArrayLike | None = None,
        stage: int | None = None,
        det: ArrayLike | None = None,
    ) -> GuardTrip | None:
        """Non-finite state/input, and (stage 1 before convergence) the P2 margin, at one instant.

        ``det`` is the determinant of the stage's decoupling matrix at q, as
        :meth:`VCCController.input` returns it with u: given, the P2 margin is not computed
        again from R1 (the control loops' hot path). Does not count saturation: call
        :meth:`count_saturation` with the commanded input.
        """
        q = np.asarray(q, float)
        if stage is None:
            stage = 1 if self._active else -1
        trip = self._check_finite(t, q, u, stage) or self._check_jump(t, q, stage)
        if trip is not None or stage != 1 or not self._active:
            return trip
        if self.converged(q):
            return None
        mu = float(self.normalised_margin(q, det))
        self._observe(t, mu)
        if not (np.isfinite(mu) and mu >= self.threshold):
            return self.p2_trip(t, q, stage)
        return None

    def _check_jump(self, t: float, q: np.ndarray, stage: int) -> GuardTrip | None:
        last, self._last = self._last, (float(t), q.copy())
        if self.joint_speed_limit is None or last is None or not t > last[0]:
            return None
        n = len(self.inputs)  # the actuated coordinates come first (eq. 2)
        speed = float(np.max(np.abs(q[:n] - last[1][:n]))) / (t - last[0])
        if speed <= self.joint_speed_limit:
            return None
        msg = (
            f"the simulation is numerically unstable at t = {t:.6g} s in stage {stage}: the "
            f"joints moved at {speed:.3g} per second between t = {last[0]:.6g} s and t, beyond "
            f"{JUMP_FACTOR:g} x mujoco.u_max = {self.joint_speed_limit:g} that the clamped servos "
            f"allow; state {_fmt_state(self.coordinates, q)}. Try a smaller mujoco.timestep, a "
            "lower mujoco.kv or the RK4/implicitfast integrator. The trajectory up to t is saved."
        )
        return GuardTrip(
            REASON_UNSTABLE, msg, float(t), q, stage, self.coordinates, {"joint_speed": speed}
        )

    def _check_finite(
        self, t: float, q: np.ndarray, u: ArrayLike | None, stage: int
    ) -> GuardTrip | None:
        bad_q = not np.all(np.isfinite(q))
        bad_u = u is not None and not np.all(np.isfinite(np.asarray(u, float)))
        if not (bad_q or bad_u):
            return None
        what = "state" if bad_q else "input"
        msg = (
            f"the {what} stopped being finite at t = {t:.6g} s in stage {stage}: "
            f"{_fmt_state(self.coordinates, q)}"
        )
        if u is not None:
            msg += f"; u = ({', '.join(f'{float(v):.6g}' for v in np.ravel(u))})"
        msg += ". The trajectory up to the last finite sample is saved."
        return GuardTrip(
            REASON_NON_FINITE, msg, float(t), q, stage, self.coordinates, {"what": what}
        )

    def p2_trip(
        self, t: float, q: ArrayLike, stage: int = 1, *, at_start: bool = False
    ) -> GuardTrip:
        """The P2 failure at (t, q), with the numbers and the side of the singular curve."""
        q = np.asarray(q, float)
        s = self.system
        m = float(self.margin(q))
        mu = float(self.normalised_margin(q)) if np.isfinite(self._scale) else float("nan")
        H = float(s.H(q))
        start_side = self._side_text(self._side)
        target_side = self._side_text(np.sign(self.m_target) or 1.0)
        same = np.sign(self.m_target) == self._side
        details: dict[str, Any] = {
            "p2_margin": _num(m),
            "normalised_margin": _num(mu),
            "singular_threshold": self.threshold,
            "p2_margin_at_stage1_start": _num(self._m_start),
            "p2_margin_at_target": _num(self.m_target),
            "stage1_start_time": _num(self._t_start),
            "start_side": start_side,
            "target_side": target_side,
            "H": _num(H),
        }
        D_text = ""
        if hasattr(s, "D"):
            with np.errstate(all="ignore"):
                D = float(s.D(q))
            details["D"] = _num(D)
            D_text = f", D = {D:.3g}"
        if at_start:
            where = (
                f"stage 1 starts on a P2 singular curve at t = {t:.6g} s: det(R1)/H = {m:.3g} "
                f"is {abs(mu):.3g} of the margin at the target ({self.m_target:.3g}), below "
                f"simulation.singular_threshold = {self.threshold:g}"
            )
        else:
            where = (
                f"P2 singularity before convergence at t = {t:.6g} s in stage 1: the normalised "
                f"margin det(R1)/H / max(|start value| = {abs(self._m_start):.3g}, |target "
                f"value| = {abs(self.m_target):.3g}) fell to {mu:.3g} < "
                f"simulation.singular_threshold = {self.threshold:g}"
            )
            if mu < 0:  # a sampled check (MuJoCo's control instants) can miss the threshold
                where += " (it had already crossed zero, the D = 0 curve, since the last check)"
        if same:
            side = (
                f"The run started (t = {self._t_start:.4g} s) on the target's side of the "
                f"singular curve ({start_side}); the uncontrolled zero dynamics N carried it "
                "onto a D = 0 curve."
            )
        else:
            side = (
                f"The run started (t = {self._t_start:.4g} s) on the side {start_side}, while the "
                f"target is on the side {target_side}: a D = 0 curve (Fig. 5) lies between them, "
                "and stage 1 cannot cross it."
            )
        msg = (
            f"{where}; state {_fmt_state(self.coordinates, q)} (|H| = {abs(H):.3g} > "
            f"schedule.H_tol = {self.H_tol:g}: not converged{D_text}). {side} The stage-1 "
            "input grows like 1/det(R1) here. Choose an initial state between the singular "
            "curves that contain the target, or another target. The partial trajectory is saved."
        )
        return GuardTrip(REASON_SINGULAR_P2, msg, float(t), q, stage, self.coordinates, details)

    # ------------------------------------------------------------------------------------------
    def count_saturation(self, t: float | ArrayLike, u: ArrayLike) -> None:
        """Count instants where a commanded speed is beyond ``u_max`` (``u`` of shape (2,) or
        (N, 2) with ``t`` of shape (N,))."""
        if self.u_max is None:
            return
        if np.ndim(u) == 1 and np.ndim(t) == 0:
            self._count_one(float(t), [abs(float(v)) for v in u])
            return
        u = np.atleast_2d(np.asarray(u, float))
        t = np.atleast_1d(np.asarray(t, float))
        a = np.abs(u)
        finite = np.all(np.isfinite(a), axis=1)
        over = a > self.u_max
        any_over = np.any(over, axis=1)
        self._n_checked += len(a)
        self._n_saturated += int(np.count_nonzero(any_over))
        self._per_input += np.count_nonzero(over, axis=0)
        if np.any(finite):
            self._peak = np.maximum(self._peak, np.max(a[finite], axis=0))
        if np.any(any_over):
            ts = t[any_over]
            self._first_sat = float(ts[0]) if self._first_sat is None else self._first_sat
            self._last_sat = float(ts[-1])

    def _count_one(self, t: float, a: list[float]) -> None:
        # the MuJoCo loop counts one instant per control period: plain floats, no array calls
        self._n_checked += 1
        over = [v > self.u_max for v in a]
        if all(math.isfinite(v) for v in a):
            self._peak = np.maximum(self._peak, a)
        if any(over):
            self._n_saturated += 1
            self._per_input += over
            self._first_sat = t if self._first_sat is None else self._first_sat
            self._last_sat = t

    @property
    def saturated_instants(self) -> int:
        """Instants counted so far with some |u_i| > u_max."""
        return self._n_saturated

    @property
    def saturated_per_input(self) -> dict[str, int]:
        """Per input: instants counted so far with |u_i| > u_max."""
        return {k: int(v) for k, v in zip(self.inputs, self._per_input, strict=True)}

    def summary(self) -> dict[str, Any]:
        """Diagnostics for metrics.json (``guards`` key)."""
        out: dict[str, Any] = {
            "singular_threshold": self.threshold,
            "H_tol": self.H_tol,
            "F_tol": self.F_tol,
            "p2_margin_at_target": _num(self.m_target),
            "stage1_start": self._first_start,
            "min_normalised_margin": _num(self._min_mu) if self._t_min_mu is not None else None,
            "t_min_normalised_margin": self._t_min_mu,
        }
        if self.u_max is not None:
            n = self._n_checked
            out["saturation"] = {
                "u_max": self.u_max,
                "instants": n,
                "saturated_instants": self._n_saturated,
                "fraction": self._n_saturated / n if n else 0.0,
                "first_time": self._first_sat,
                "last_time": self._last_sat,
                "per_input": self.saturated_per_input,
                "peak_command": {k: float(v) for k, v in zip(self.inputs, self._peak, strict=True)},
            }
        return out


# ----------------------------------------------------------------------------------------------
#: What each MuJoCo warning means for a run (mjtWarning names without the ``mjWARN_`` prefix).
MUJOCO_WARNINGS = {
    "INERTIA": "a body has a non-physical inertia (the model is invalid)",
    "CONTACTFULL": "the contact buffer is full",
    "CNSTRFULL": "the constraint buffer is full",
    "BADQPOS": "the positions became NaN/Inf or huge (MuJoCo reset the state)",
    "BADQVEL": "the velocities became NaN/Inf or huge (MuJoCo reset the state)",
    "BADQACC": "the accelerations became NaN/Inf or huge: the simulation is unstable "
    "(MuJoCo reset the state); a smaller mujoco.timestep or a lower mujoco.kv may help",
    "BADCTRL": "a control input was NaN/Inf or huge (MuJoCo zeroed it)",
}


class MujocoWarningWatch:
    """Turns a new MuJoCo warning (``data.warning[i].number`` increasing) into a :class:`GuardTrip`.

    Parameters
    ----------
    data
        the ``mujoco.MjData`` of the run; the counts at construction are the baseline.
    coordinates
        names of the reduced state, for the message.
    """

    def __init__(self, data: Any, coordinates: Sequence[str] = ()) -> None:
        import mujoco

        self._kinds = [(int(getattr(mujoco.mjtWarning, f"mjWARN_{k}")), k) for k in MUJOCO_WARNINGS]
        self.coordinates = tuple(coordinates)
        self._seen = {i: int(data.warning[i].number) for i, _ in self._kinds}

    def check(self, t: float, data: Any, q: ArrayLike, stage: int = -1) -> GuardTrip | None:
        """A trip if MuJoCo raised a warning since the last check."""
        for i, name in self._kinds:
            n = int(data.warning[i].number)
            if n > self._seen[i]:
                info = int(data.warning[i].lastinfo)
                self._seen[i] = n
                msg = (
                    f"MuJoCo warning mjWARN_{name} at t = {t:.6g} s in stage {stage} "
                    f"(lastinfo {info}): {MUJOCO_WARNINGS[name]}. State: "
                    f"{_fmt_state(self.coordinates or [f'q{k}' for k in range(len(q))], q)}. "
                    "The trajectory up to this instant is saved."
                )
                return GuardTrip(
                    REASON_MUJOCO_WARNING,
                    msg,
                    float(t),
                    np.asarray(q, float),
                    stage,
                    self.coordinates,
                    {"warning": f"mjWARN_{name}", "count": n, "lastinfo": info},
                )
        return None


def interrupted_fields(exc: BaseException, t: float) -> tuple[str, str, str]:
    """``(status, reason, message)`` of a run stopped by Ctrl-C or SIGTERM at time t."""
    from .errors import interruption_name

    return (
        STATUS_INTERRUPTED,
        REASON_INTERRUPTED,
        f"interrupted by {interruption_name(exc)} at t = {t:.6g} s; the partial trajectory up "
        "to that time is saved",
    )


__all__ = [
    "MUJOCO_WARNINGS",
    "REASON_INTEGRATION",
    "REASON_INTERRUPTED",
    "REASON_MUJOCO_WARNING",
    "REASON_NON_FINITE",
    "REASON_SINGULAR_P2",
    "REASON_UNSTABLE",
    "STATUS_FAILED",
    "STATUS_INTERRUPTED",
    "STATUS_OK",
    "GuardTrip",
    "MujocoWarningWatch",
    "RunGuard",
    "interrupted_fields",
    "reference_margin",
]
