"""Starts that cross and graze the space robot's D = 0 curve, on every plant: each run ends with
a status and reason of its own (no exception), and its trajectory is finite up to its end.

Near the curve the stage-1 input blows up in finite time (u2 ~ 1/D, D ~ sqrt(t* - t)): the
reference plant's DOP853 steps shrink geometrically to its floor, the RK4 batch's steps to its
``min_dt``, and MuJoCo's clamped servos see a set point beyond their range. The grid: on three
lines psi2 = const, the crossing psi1* of the curve plus offsets of both signs from 1e-12 to
0.5 rad, and singular_threshold 1e-3 down to 1e-12 (below 1e-8 the reference run's margin cannot
reach the threshold before the spacing of t stops DOP853, tests/test_guards.py). The counts by
reason are printed (``pytest -s``).
"""

from __future__ import annotations

import collections
import math

import numpy as np
import pytest
from scipy.optimize import brentq

from vcc_mj.config import load_config
from vcc_mj.core.control import reference_margin
from vcc_mj.scenario import build
from vcc_mj.sim.status import Reason, Status
from vcc_mj.simulation import (
    simulate_batch_mujoco,
    simulate_batch_reduced,
    simulate_mujoco,
    simulate_reduced,
)

PI = math.pi
PSI2 = (0.3 * PI, 0.5 * PI, 0.7 * PI)
OFFSETS = (1e-12, 1e-9, 1e-6, 1e-3, 0.1, 0.5)  # [rad] from the curve, both signs
THRESHOLDS = (1e-3, 1e-6, 1e-9, 1e-12)
#: every trip of the grid is in its first 6.3 ms (measured; the slowest: 0.5 rad from the curve
#: at psi2 = 0.3 pi): 50 ms shows each run's outcome without simulating the rest of stage 1
T_REDUCED = 0.05
#: MuJoCo at 1 kHz control: 20 instants, 400 RK4 steps of 0.05 ms
T_MUJOCO = 0.02
FAILED_REASONS = {
    Reason.SINGULAR_P2,
    Reason.NON_FINITE,
    Reason.INTEGRATION_FAILED,
    Reason.MUJOCO_WARNING,
    Reason.UNSTABLE,
    Reason.STALLED,
    Reason.STEP_COLLAPSED,
    Reason.DIVERGED,
}
NOT_CONVERGED_REASONS = {Reason.RUN_ENDED, Reason.STAGE_TIMED_OUT}


#: the paper's space robot and its controller (the grid changes only the start)
CONTROLLER, _ = build(load_config("space_robot"))


def _starts() -> list[tuple[float, float, float]]:
    """(psi1, psi2, theta) of the grid: psi1* +- each offset on each line psi2 = const."""
    theta0 = load_config("space_robot").q0()[2]
    out = []
    for psi2 in PSI2:
        star = brentq(
            lambda p1, psi2=psi2: float(CONTROLLER.p2_margin([p1, psi2, 0.0])),
            -0.3 * PI,
            0.2 * PI,
            xtol=1e-15,
        )
        out += [(star + s * d, psi2, theta0) for d in OFFSETS for s in (1.0, -1.0)]
    return out


STARTS = _starts()


def _start_margin(q0: tuple[float, float, float]) -> tuple[float, bool]:
    """The normalised P2 margin at the start (the guard's: |m0| / max(|m0|, |m at target|))
    and whether the start is on the target's side of the curve."""
    m0, mt = float(CONTROLLER.p2_margin(list(q0))), reference_margin(CONTROLLER)
    return abs(m0) / max(abs(m0), abs(mt)), np.sign(m0) == np.sign(mt)


def _judge(plant: str, q0, threshold: float, status, reason, t_end: float, counts) -> None:
    """The checks every run of the grid must pass; counts its outcome."""
    status = Status(status)
    reason = None if reason is None else Reason(reason)
    counts[(str(status), str(reason))] += 1
    where = f"{plant}: q0 = {q0}, singular_threshold = {threshold:g}"
    if status == Status.FAILED:
        assert reason in FAILED_REASONS, where
    elif status == Status.NOT_CONVERGED:
        assert reason in NOT_CONVERGED_REASONS, where
    else:
        pytest.fail(f"{where}: {status} within {T_REDUCED} s of a start next to the curve")
    mu0, same_side = _start_margin(q0)
    if mu0 < threshold:  # stage 1 starts on the curve as far as the guard is concerned
        assert reason == Reason.SINGULAR_P2 and t_end == 0.0, where
    if not same_side:  # the curve lies between the start and the target: no crossing it
        assert status == Status.FAILED, where


def _report(plant: str, counts: collections.Counter) -> None:
    print(f"\n{plant}: {sum(counts.values())} runs")
    for (status, reason), n in sorted(counts.items()):
        print(f"  {status:14s} {reason:20s} {n}")


class _FiniteRecorder:
    """Whether every sample of each run of a batch, state and input, was finite, and the time
    of its last sample."""

    def __init__(self, B: int) -> None:
        self.finite = np.ones(B, bool)
        self.t_last = np.full(B, np.nan)

    def switched(self, sup, plant, changes) -> None:
        pass

    def sample(self, sup, plant, idx, u, last) -> None:
        t, q = plant.state()
        ok = np.isfinite(q[idx]).all(axis=1) & np.isfinite(u[idx]).all(axis=1)
        self.finite[idx] &= ok
        self.t_last[idx] = t[idx]


def _length(T: float) -> list[str]:
    """Runs of T seconds, all in stage 1 (the paper's fixed switch, Ts = 0.5 s, comes later)."""
    return [f"simulation.T={T!r}", f"schedule.Ts={T!r}"]


def _config(q0, threshold: float, T: float):
    return load_config(
        "space_robot",
        [
            f"initial.psi1={q0[0]!r}",
            f"initial.psi2={q0[1]!r}",
            f"simulation.singular_threshold={threshold!r}",
            *_length(T),
        ],
    )


def _check_single(res, plant: str, q0, threshold: float, counts) -> None:
    assert np.all(np.isfinite(res.q)) and np.all(np.isfinite(res.u)), (plant, q0, threshold)
    assert np.all(np.diff(res.t) >= 0)
    if res.status == "failed":  # the trajectory ends where the run stopped
        assert res.t[-1] == pytest.approx(res.events[-1]["t"], abs=1e-12)
        assert res.message
    _judge(plant, q0, threshold, res.status, res.reason, float(res.t[-1]), counts)


def test_reference_plant_ends_every_start_near_the_curve_with_a_status():
    counts: collections.Counter = collections.Counter()
    for threshold in THRESHOLDS:
        for q0 in STARTS:
            res = simulate_reduced(_config(q0, threshold, T_REDUCED))
            _check_single(res, "reference (DOP853)", q0, threshold, counts)
    _report("reference (DOP853)", counts)
    assert sum(counts.values()) == len(THRESHOLDS) * len(STARTS)


def _batch_grid(plant: str, simulate, cfg, **kwargs) -> collections.Counter:
    """Every start of the grid as one batch per threshold; the checks of each run."""
    counts: collections.Counter = collections.Counter()
    q0 = np.array(STARTS)
    for threshold in THRESHOLDS:
        rec = _FiniteRecorder(len(STARTS))
        over = [f"simulation.singular_threshold={threshold!r}"]
        res = simulate(cfg.with_overrides(over), q0, recorder=rec, **kwargs)
        assert rec.finite.all(), [STARTS[i] for i in np.flatnonzero(~rec.finite)]
        assert np.all(np.isfinite(res.q_final))
        # every run was sampled up to its end (once, at t = 0, a start on the curve)
        assert np.all(rec.t_last <= res.t_final)
        for i, start in enumerate(STARTS):
            t_end = float(res.t_final[i])
            _judge(plant, start, threshold, res.status[i], res.reason[i], t_end, counts)
    _report(plant, counts)
    return counts


@pytest.mark.parametrize("u_cap", [1e6, None], ids=["u_cap", "no_u_cap"])
def test_rk4_batch_ends_every_start_near_the_curve_with_a_status(u_cap):
    """With the batch's input cap (``diverged``) and without it (the step shrinks to
    ``min_dt``: ``step_collapsed``)."""
    cfg = load_config("space_robot", _length(T_REDUCED))
    counts = _batch_grid(f"RK4 batch (u_cap = {u_cap})", simulate_batch_reduced, cfg, u_cap=u_cap)
    assert sum(counts.values()) == len(THRESHOLDS) * len(STARTS)


#: MuJoCo single runs: one line of the grid (each run compiles its model)
MUJOCO_STARTS = [q for q in STARTS if q[1] == 0.5 * PI]


@pytest.mark.parametrize("u_max", [100.0, 1e6], ids=["servo_range", "no_servo_range"])
def test_mujoco_single_ends_every_start_near_the_curve_with_a_status(u_max):
    """As the batch below, on MjData, with the trajectory: it ends at the trip."""
    counts: collections.Counter = collections.Counter()
    plant = f"MuJoCo MjData (u_max = {u_max:g})"
    for threshold in THRESHOLDS:
        for q0 in MUJOCO_STARTS:
            cfg = _config(q0, threshold, T_MUJOCO).with_overrides([f"mujoco.u_max={u_max!r}"])
            _check_single(simulate_mujoco(cfg), plant, q0, threshold, counts)
    _report(plant, counts)


@pytest.mark.parametrize("u_max", [100.0, 1e6], ids=["servo_range", "no_servo_range"])
def test_mujoco_batch_ends_every_start_near_the_curve_with_a_status(u_max):
    """With the config's servo range (100 rad/s: the set points are clamped) and with one that
    clamps nothing (the servos follow 1/D until MuJoCo's accelerations blow up:
    ``mujoco_warning``)."""
    cfg = load_config("space_robot", [*_length(T_MUJOCO), f"mujoco.u_max={u_max!r}"])
    plant = f"MuJoCo batch (u_max = {u_max:g})"
    counts = _batch_grid(plant, simulate_batch_mujoco, cfg, nthread=1)
    assert sum(counts.values()) == len(THRESHOLDS) * len(STARTS)


def test_a_reference_step_that_does_not_advance_time_ends_the_run(monkeypatch):
    """DOP853 always advances by ten spacings of t at least; should a step end where it began,
    the run stops there (integration_failed) instead of keeping a repeated time."""
    import scipy.integrate  # the reference plant imports DOP853 from it at each run's start

    class Stuck(scipy.integrate.DOP853):
        steps = 0

        def _step_impl(self):
            t_before = self.t
            out = super()._step_impl()
            Stuck.steps += 1
            if Stuck.steps == 5:
                self.t = t_before
            return out

    monkeypatch.setattr(scipy.integrate, "DOP853", Stuck)
    res = simulate_reduced(load_config("space_robot", _length(T_REDUCED)))
    assert res.status == "failed" and res.reason == "integration_failed"
    assert "did not advance time" in res.message
    assert res.t[-1] == res.events[-1]["t"] > 0 and np.all(np.diff(res.t) >= 0)
    assert np.all(np.isfinite(res.q)) and np.all(np.isfinite(res.u))


@pytest.mark.parametrize(
    ("model", "psi1", "threshold", "reason", "t_trip"),
    [
        # 0.3 rad beyond the curve on psi2 = pi/2 (tests/test_guards.py): the 1e-6 trip falls
        # within a DOP853 step shorter than brentq's tolerance, the 1e-12 one below the spacing
        # of t (the step collapses); on MuJoCo a start on the curve trips at t = 0
        ("reduced", -0.32264876182418417, 1e-6, "singular_P2", 7.833379e-4),
        ("reduced", -0.32264876182418417, 1e-12, "integration_failed", 7.833379e-4),
        ("mujoco", -0.6226487618241842, 1e-3, "singular_P2", 0.0),
    ],
)
def test_the_cli_ends_a_blow_up_with_the_runs_status(
    model, psi1, threshold, reason, t_trip, tmp_path, capsys
):
    """Exit 1 (a failed run), the run's status and reason on stderr, no traceback, and the
    outputs of a failed run (not an internal error) with its trajectory up to the trip."""
    import json

    from vcc_mj.cli import EXIT_FAILED, main

    out = tmp_path / "run"
    argv = ["run", "space_robot", "--model", model, "--out", str(out), "--no-figures"]
    sets = [f"initial.psi1={psi1!r}", "initial.psi2=0.5*pi"]
    for item in [*sets, f"simulation.singular_threshold={threshold!r}"]:
        argv += ["--set", item]
    assert main(argv) == EXIT_FAILED
    err = capsys.readouterr().err
    assert f"run failed ({reason})" in err and "t = " in err and "Traceback" not in err
    m = json.loads((out / "metrics.json").read_text())
    assert m["status"] == "failed" and m["reason"] == reason and "traceback" not in m
    assert m["events"][-1]["t"] == pytest.approx(t_trip, abs=1e-9)
    rows = (out / "trajectory.csv").read_text().splitlines()
    assert len(rows) >= 2  # the header and the trajectory up to the trip (t = 0 at least)
