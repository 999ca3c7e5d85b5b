"""Honest outcomes: a run that reached its end is ``converged`` exactly when every coordinate is
within ``tolerance`` of the target, and otherwise ``not_converged`` with the reason."""

from __future__ import annotations

import numpy as np
import pytest

from vcc_mj.config import load_config
from vcc_mj.sim.status import Reason, Status
from vcc_mj.simulation import simulate_batch_mujoco, simulate_batch_reduced, simulate_reduced


def _starts(cfg, n: int, spread: float, seed: int = 3) -> np.ndarray:
    rng = np.random.default_rng(seed)
    q0 = np.tile(np.array(cfg.q0(), float), (n, 1))
    q0[:, :2] += rng.uniform(-spread, spread, (n, 2))
    return q0


def _assert_statuses_match_numbers(res, cfg) -> None:
    tol = cfg.tolerance
    within = (np.abs(res.error[:, -1]) <= tol["theta"]) & np.all(
        np.abs(res.error[:, :-1]) <= tol["joints"], axis=1
    )
    for i, (status, reason) in enumerate(zip(res.status, res.reason, strict=True)):
        if status == Status.CONVERGED:
            assert within[i] and reason is None, (i, res.error[i])
        elif status == Status.NOT_CONVERGED:
            assert not within[i] and reason is not None, (i, res.error[i])
        else:
            assert status == Status.FAILED and reason is not None, (i, status, reason)


@pytest.mark.parametrize(
    ("name", "overrides"),
    [
        ("space_robot", ["simulation.T=2"]),  # the paper's fixed schedule
        ("space_robot_converged", ["simulation.T=12", "schedule.Ts_max=6"]),
    ],
)
def test_a_small_reduced_study_reports_every_status_by_its_numbers(name, overrides):
    cfg = load_config(name, overrides)
    res = simulate_batch_reduced(cfg, q0=_starts(cfg, 24, 0.6), dt=4e-3)
    _assert_statuses_match_numbers(res, cfg)
    counts = res.counts()
    assert sum(counts.values()) == 24
    assert counts["converged"] + counts["not_converged"] + counts["failed"] == 24


def test_a_small_mujoco_study_reports_every_status_by_its_numbers():
    over = ["simulation.T=2", "schedule.Ts=0.5", "tolerance.theta=0.01", "tolerance.joints=5e-3"]
    cfg = load_config("space_robot", over)
    res = simulate_batch_mujoco(cfg, q0=_starts(cfg, 6, 0.4), nthread=2)
    _assert_statuses_match_numbers(res, cfg)
    assert {str(s) for s in res.status} >= {"converged", "not_converged"}


def test_stage_timed_out_is_the_reason_when_stage1_hits_Ts_max():
    res = simulate_reduced(
        load_config("space_robot_converged", ["schedule.Ts_max=0.5", "schedule.max_cycles=1"])
    )
    assert res.status == Status.NOT_CONVERGED and res.reason == Reason.STAGE_TIMED_OUT
    assert "schedule.Ts_max" in res.message


def test_cycles_exhausted_and_no_time_left_are_told_apart():
    tight = ["schedule.theta_tol=1e-9", "tolerance.theta=1e-9"]
    one = simulate_reduced(load_config("space_robot_converged", [*tight, "schedule.max_cycles=1"]))
    assert one.status == Status.NOT_CONVERGED and one.reason == Reason.CYCLES_EXHAUSTED
    short = simulate_reduced(
        load_config("space_robot_converged", [*tight, "schedule.max_cycles=9", "simulation.T=12"])
    )
    assert short.status == Status.NOT_CONVERGED and short.reason == Reason.NO_TIME_LEFT


def test_the_tolerance_decides_and_is_recorded():
    loose = simulate_reduced(load_config("space_robot", ["tolerance.theta=4e-3"]))
    tight = simulate_reduced(load_config("space_robot"))
    assert (
        loose.metrics()["theta_error"]
        == tight.metrics()["theta_error"]
        == pytest.approx(3.788e-3, rel=1e-3)
    )
    assert loose.status == Status.CONVERGED and tight.status == Status.NOT_CONVERGED
    assert tight.metrics()["tolerance"] == {"theta": 1e-3, "joints": 1e-3}
    assert "Ts" in tight.message and tight.reason == Reason.RUN_ENDED
