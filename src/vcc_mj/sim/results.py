"""Summaries of many runs (:class:`BatchResult`), taken from a supervisor and its plant."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..core.schedules import CyclesSchedule
from .status import Status
from .supervisor import Supervisor


@dataclass
class BatchResult:
    """Summary of B runs (arrays over the batch; no trajectories).

    Attributes
    ----------
    q_final, error
        final state (B, n_q) and its error to the target, angles wrapped to (-pi, pi].
    theta_error
        |error| of the body angle (the last coordinate), shape (B,).
    status, reason
        :class:`~vcc_mj.sim.status.Status` and :class:`~vcc_mj.sim.status.Reason` (None for a
        run that was not stopped) of each run, object arrays.
    t_final
        where each run ended [s] (T unless it failed or stopped early when converged).
    peak_u
        max over the run of |u_i| (the controller's input, after ``u_limit``), (B, n_u).
    switch_time
        first stage-1 -> other-stage switch [s] (NaN: none).
    H_switch, F_switch, N_switch
        H, F - F0 and N - N0 at that switch.
    N_excursion
        max over the run of |N - N0|: how far the zero dynamics went (problem P3).
    stage1_drift
        |N(switch) - N(start)|: the zero dynamics' motion during the first stage 1.
    min_margin
        min over stage 1 before convergence of the normalised P2 margin (NaN: never watched).
    cycles
        stage-1 starts (1 for the fixed and event schedules).
    converged_time
        the time from which the run held its final segment within tolerance to its end, or
        the time ``stop_when_converged`` stopped it (NaN: it ended off target).
    saturation_count
        supervised instants with some |u_i| > u_max.
    joint_path
        travel of each actuated joint over the run, (B, n_q - 1) [rad or m].
    rest_time
        when the run left the batch at rest [s] (NaN: it was stepped to its end); its
        ``t_final`` is still the run's end (:mod:`vcc_mj.sim.rest`).
    extra
        plant-specific arrays (MuJoCo: momentum drift, peak joint speed, ...).
    info
        wall time, steps, throughput and settings.
    """

    q_final: np.ndarray
    error: np.ndarray
    theta_error: np.ndarray
    status: np.ndarray
    reason: np.ndarray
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
    saturation_count: np.ndarray
    joint_path: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    #: when each run left the batch at rest [s] (NaN: stepped to its end; :mod:`vcc_mj.sim.rest`)
    rest_time: np.ndarray = field(default_factory=lambda: np.zeros(0))
    extra: dict[str, np.ndarray] = field(default_factory=dict)
    info: dict[str, Any] = field(default_factory=dict)

    @classmethod
    def from_supervisor(
        cls, sup: Supervisor, q: np.ndarray, t: np.ndarray, info: dict[str, Any]
    ) -> BatchResult:
        """The summary of the runs ``sup`` supervised, which ended at states q and times t."""
        err = sup.errors(q)
        N0 = np.broadcast_to(sup.system.N0, (sup.B,))
        cycles = np.array(
            [s.cycles if isinstance(s, CyclesSchedule) else 1 for s in sup.schedules], int
        )
        return cls(
            q_final=np.array(q, float),
            error=err,
            theta_error=np.abs(err[:, -1]),
            status=np.array(sup.status, dtype=object),
            reason=np.array(sup.reason, dtype=object),
            t_final=np.array(t, float),
            peak_u=sup.peak_u.copy(),
            switch_time=sup.switch_time.copy(),
            H_switch=sup.H_switch.copy(),
            F_switch=sup.F_switch.copy(),
            N_switch=sup.N_switch.copy(),
            N_excursion=sup.N_excursion.copy(),
            stage1_drift=np.abs(sup.N_switch + N0 - sup.N_start),
            min_margin=np.where(np.isinf(sup.min_margin), np.nan, sup.min_margin),
            cycles=cycles,
            converged_time=sup.converged_time.copy(),
            saturation_count=sup.n_saturated.copy(),
            joint_path=sup.joint_path.copy(),
            info=info,
        )

    @property
    def ok(self) -> np.ndarray:
        """Runs that reached their end (converged or not), (B,) bool."""
        return np.array([s is not None and Status(s).completed for s in self.status], bool)

    @property
    def converged(self) -> np.ndarray:
        """Runs that ended with every coordinate within tolerance, (B,) bool."""
        return self.status == Status.CONVERGED

    def counts(self) -> dict[str, int]:
        """How many runs ended with each status."""
        return {str(s): int(np.sum(self.status == s)) for s in Status}

    def status_names(self) -> np.ndarray:
        """Each run's status (``converged``, ``not_converged``, ``failed``, ``interrupted``)."""
        return np.array([str(s) for s in self.status])

    def reason_names(self) -> np.ndarray:
        """Each run's reason, ``""`` where there is none (a converged run)."""
        return np.array(["" if r is None else str(r) for r in self.reason])

    def columns(self) -> dict[str, np.ndarray]:
        """Flat per-run columns for a CSV."""
        cols: dict[str, np.ndarray] = {}
        for i in range(self.q_final.shape[1]):
            cols[f"q{i + 1}_final"] = self.q_final[:, i]
            cols[f"e{i + 1}"] = self.error[:, i]
        cols.update(
            theta_error=self.theta_error,
            status=self.status_names(),
            reason=self.reason_names(),
            t_final=self.t_final,
        )
        for j in range(self.peak_u.shape[1]):  # per input
            cols[f"peak_u{j + 1}"] = self.peak_u[:, j]
        cols.update(
            switch_time=self.switch_time,
            H_switch=self.H_switch,
            F_switch=self.F_switch,
            N_switch=self.N_switch,
            N_excursion=self.N_excursion,
            stage1_drift=self.stage1_drift,
            min_margin=self.min_margin,
            cycles=self.cycles,
            converged_time=self.converged_time,
            saturation_count=self.saturation_count,
        )
        if len(self.rest_time) == len(self.t_final):
            cols["rest_time"] = self.rest_time
        for j in range(self.joint_path.shape[1]):  # per actuated joint
            cols[f"joint_path{j + 1}"] = self.joint_path[:, j]
        cols.update(self.extra)
        return cols


__all__ = ["BatchResult"]
