"""One data object for a closed-loop run, whatever the model: trajectory, events and metrics."""

from __future__ import annotations

import csv
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from . import robots
from .core.angles import wrap_angle, wraps
from .io import atomic_write


@dataclass
class SimulationResult:
    """Trajectory and diagnostics of one closed-loop run.

    Attributes
    ----------
    scenario, model, system
        the config's scenario name, ``"reduced"`` or ``"mujoco"``, the system.
    coordinates, inputs, angles
        names of q's columns (e.g. ``("psi1", "psi2", "theta")``), of u's, and which of q's are
        angles.
    q_target
        q_r, shape (3,) [rad, or m for the hopping robot's l].
    t
        sample times [s], shape (N,). A switch time appears twice: end of one stage, start of next.
    q, u
        states (N, 3) [rad or m] and inputs (N, 2) [rad/s or m/s], in the system's coordinate and
        input order; :meth:`units` gives every column's unit.
    stage
        VCC stage at each sample (0 departure, 1, 2).
    H, F, N
        control constraint, first integral and zero dynamics along the run (units of their
        coordinates).
    F0
        F at the target.
    p2_margin
        det(R1)/H: crosses zero at the P2 singularity (see :meth:`VCCController.p2_margin`).
    switch_times
        times [s] where the stage changed.
    extra
        model-specific columns (MuJoCo: ``L_z`` [kg m^2/s], ``com_x``, ``com_y`` [m],
        ``base_share``, ``qdot_<coordinate>``, ``ctrl_<input>``, ``tau_<joint>`` (the joint's
        mean torque over the control period before the sample [N m, or N on a slide]) and
        ``work_<joint>`` (its mechanical work since the start [J])).
    whole_turns
        angles whose target is taken literally (``target.whole_turns``): their
        :meth:`final_error` is not wrapped.
    info, events
        diagnostics (integrator, guards, momentum drift, ...) and what happened when.
    status, reason, message
        ``converged``, ``not_converged``, ``failed`` or ``interrupted``; why, in a word and in
        a sentence (None for a converged run).
    wall_time_s
        wall time of the simulation [s].
    """

    scenario: str
    model: str
    system: str
    coordinates: tuple[str, ...]
    inputs: tuple[str, ...]
    angles: tuple[str, ...]
    q_target: np.ndarray
    t: np.ndarray
    q: np.ndarray
    u: np.ndarray
    stage: np.ndarray
    H: np.ndarray
    F: np.ndarray
    N: np.ndarray
    F0: float
    p2_margin: np.ndarray
    switch_times: list[float] = field(default_factory=list)
    #: angles whose target is taken literally (``target.whole_turns``): errors not wrapped
    whole_turns: tuple[str, ...] = ()
    extra: dict[str, np.ndarray] = field(default_factory=dict)
    info: dict[str, Any] = field(default_factory=dict)
    events: list[dict[str, Any]] = field(default_factory=list)
    status: str = "converged"
    reason: str | None = None
    message: str | None = None
    wall_time_s: float = float("nan")

    # ---------------------------------------------------------------------------------------
    @classmethod
    def from_states(
        cls,
        controller: Any,
        *,
        scenario: str,
        model: str,
        t: np.ndarray,
        q: np.ndarray,
        u: np.ndarray,
        stage: np.ndarray,
        **fields: Any,
    ) -> SimulationResult:
        """A result from sampled states and inputs; H, F, N and the P2 margin are evaluated
        here, from the controller's system, so every model derives them the same way.

        ``controller`` is the run's :class:`vcc_mj.core.control.VCCController`; ``fields`` are the
        remaining attributes (switch_times, extra, info, events, status, reason, message).
        """
        system = controller.system
        with np.errstate(all="ignore"):
            H, F, N = system.H(q), system.F(q), system.N(q)
            margin = controller.p2_margin(q)
        return cls(
            scenario=scenario,
            model=model,
            system=system.name,
            coordinates=system.coordinates,
            inputs=system.inputs,
            angles=system.angles,
            q_target=system.qr.copy(),
            t=t,
            q=q,
            u=u,
            stage=stage,
            H=H,
            F=F,
            N=N,
            F0=float(system.F0),
            p2_margin=margin,
            whole_turns=tuple(system.whole_turns),
            **fields,
        )

    def coord(self, name: str) -> np.ndarray:
        """Column of q by coordinate name."""
        return self.q[:, self.coordinates.index(name)]

    @property
    def body_angle(self) -> str:
        """Name of the coordinate the posture problem is about (theta; q3 for the chained form)."""
        return self.coordinates[-1]

    def final_error(self) -> dict[str, float]:
        err = {}
        for i, c in enumerate(self.coordinates):
            e = float(self.q[-1, i] - self.q_target[i])
            err[c] = float(wrap_angle(e)) if wraps(c, self.angles, self.whole_turns) else e
        return err

    def windings(self) -> dict[str, dict[str, Any]]:
        """What the wrapped ``final_error`` hides, per angle coordinate.

        ``turns_from_target``: whole turns between the final angle and its target (final
        error = wrapped error + 2 pi turns); ``net_winding_turns``: (q(T) - q(0)) / 2 pi, the
        net rotation of the joint over the run [turns].
        """
        turns: dict[str, int] = {}
        winding: dict[str, float] = {}
        if not len(self.t):
            return {"turns_from_target": turns, "net_winding_turns": winding}
        for i, c in enumerate(self.coordinates):
            if c not in self.angles:
                continue
            e = float(self.q[-1, i] - self.q_target[i])
            turns[c] = round((e - float(wrap_angle(e))) / (2 * np.pi))
            winding[c] = float(self.q[-1, i] - self.q[0, i]) / (2 * np.pi)
        return {"turns_from_target": turns, "net_winding_turns": winding}

    def metrics(self) -> dict[str, Any]:
        """The run's summary (written to metrics.json)."""
        fe = self.final_error()
        out: dict[str, Any] = {
            "scenario": self.scenario,
            "model": self.model,
            "system": self.system,
            "status": self.status,
            "reason": self.reason,
            "message": self.message,
            "final_time": float(self.t[-1]) if len(self.t) else 0.0,
            "final_state": {c: float(self.q[-1, i]) for i, c in enumerate(self.coordinates)},
            "target_state": {c: float(self.q_target[i]) for i, c in enumerate(self.coordinates)},
            "final_error": fe,
            **self.windings(),
            "whole_turns": list(self.whole_turns),
            "theta_error": abs(fe[self.body_angle]),
            "final_F_error": float(self.F[-1] - self.F0) if len(self.F) else None,
            "switch_time": self.switch_times[0] if self.switch_times else None,
            "switch_times": list(self.switch_times),
            "peak_input": {
                name: float(np.max(np.abs(self.u[:, j]))) if len(self.u) else 0.0
                for j, name in enumerate(self.inputs)
            },
            "min_abs_p2_margin": _nanmin_abs(self.p2_margin[self.stage == 1]),
            "wall_time_s": self.wall_time_s,
            "events": self.events,
        }
        out.update(self.info)
        return out

    def columns(self) -> dict[str, np.ndarray]:
        cols: dict[str, np.ndarray] = {"time": self.t}
        for i, c in enumerate(self.coordinates):
            cols[c] = self.q[:, i]
        for j, name in enumerate(self.inputs):
            cols[name] = self.u[:, j]
        cols.update({"H": self.H, "F": self.F, "N": self.N, "stage": self.stage})
        cols["p2_margin"] = self.p2_margin
        cols.update(self.extra)
        return cols

    def units(self) -> dict[str, str]:
        """Unit of each column of :meth:`columns` ("" for a dimensionless one)."""
        robot = robots.REGISTRY.get(self.system)  # units of H, F, N, non-angle coordinates
        sig = dict(robot.signal_units) if robot is not None else {}
        if robot is not None and robot.from_mjcf:  # the file's hinges (angles), slides [m]
            sig |= {c: "m" for c in self.coordinates if c not in self.angles}
            a1, a2 = self.coordinates[:2]
            sig |= {"H": sig.get(a1, "rad"), "N": sig.get(a2, "rad"), "F": "rad"}

        def of(c: str) -> str:
            return "rad" if c in self.angles else sig.get(c, "")

        def rate(unit: str) -> str:
            return f"{unit}/s" if unit else "1/s"

        units = {"time": "s", **{c: of(c) for c in self.coordinates}}
        for j, name in enumerate(self.inputs):  # input j drives coordinate j (actuated first)
            units[name] = rate(of(self.coordinates[j]))
        units |= {"H": sig.get("H", ""), "F": sig.get("F", ""), "N": sig.get("N", "")}
        units |= {"stage": "", "p2_margin": ""}
        for name in self.extra:
            if name in _EXTRA_UNITS:  # (a gait's floating base and foot spring)
                units[name] = _EXTRA_UNITS[name]
            elif name.startswith("qdot_"):
                units[name] = rate(of(name[5:]))
            elif name.startswith("ctrl_"):
                units[name] = units.get(name[5:], "")
            elif name.startswith("tau_") and name[4:] in self.coordinates:  # torque or force
                units[name] = "N" if of(name[4:]) == "m" else "N m"
            elif name.startswith("work_") and name[5:] in self.coordinates:
                units[name] = "J"
            else:
                units[name] = _EXTRA_UNITS.get(name, "")
        return units

    def write_csv(self, path: str | Path) -> Path:
        """trajectory.csv: a header of ``name [unit]`` (bare name if dimensionless) and one
        row per sample, floats in their shortest exact form (0.005, not 0.0050000000000000001).
        """
        cols = self.columns()
        names = list(cols)
        units = self.units()
        header = [f"{n} [{units[n]}]" if units.get(n) else n for n in names]
        data = np.column_stack([np.asarray(cols[n], float) for n in names]) if len(self.t) else []

        def writer(f) -> None:
            w = csv.writer(f)
            w.writerow(header)
            for row in data:
                w.writerow(
                    [
                        int(v) if n == "stage" else repr(float(v))
                        for n, v in zip(names, row, strict=True)
                    ]
                )

        return atomic_write(path, writer)


#: units of the MuJoCo read-outs
_EXTRA_UNITS = {"L_z": "kg m^2/s", "com_x": "m", "com_y": "m", "base_share": "kg m^2/s"}
# a gait's (vcc_mj.gait_simulation): the floating base's slides and the foot spring
_EXTRA_UNITS |= {n: "m" for n in ("base_x", "base_y", "spring")}
_EXTRA_UNITS |= {f"qdot_{n}": "m/s" for n in ("base_x", "base_y", "spring")}


def _nanmin_abs(x: np.ndarray) -> float | None:
    x = np.abs(np.asarray(x, float))
    x = x[np.isfinite(x)]
    return float(x.min()) if x.size else None


def read_trajectory_csv(path: str | Path) -> dict[str, np.ndarray]:
    """Columns of a trajectory.csv by name (without the unit: ``"time"`` for ``"time [s]"``)."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    names, body = [n.split(" [")[0] for n in rows[0]], rows[1:]
    arr = np.array([[float(v) for v in r] for r in body]) if body else np.zeros((0, len(names)))
    return {n: arr[:, i] for i, n in enumerate(names)}


__all__ = ["SimulationResult", "read_trajectory_csv", "wrap_angle"]
