"""Runs leave a batch once they are at rest in their final segment (vcc_mj.sim.rest): each row
is the row of the same run stepped to T, to the tolerance policy of tests/pins.py, on the fixed,
event and global schedules, reduced and MuJoCo; and a converged row says when it converged."""

from __future__ import annotations

import numpy as np
import pytest
from pins import BATCH_KINDS, Comparison, Kind, coordinate_kind

from vcc_mj.config import load_config
from vcc_mj.simulation import simulate_batch_mujoco, simulate_batch_reduced


def _same_rows(left, full, coords, period: float | None = None) -> None:
    """Every row of the batch whose runs left at rest equals the row stepped to T: statuses
    and reasons exactly, the numbers at the pins' tolerances."""
    assert list(left.status) == list(full.status)
    assert list(left.reason) == list(full.reason)
    cmp = Comparison([])
    for j, c in enumerate(coords):
        cmp.add(f"q_final.{c}", coordinate_kind(c), left.q_final[:, j], full.q_final[:, j])
    for k, kind in BATCH_KINDS.items():
        a = left.extra[k] if k in left.extra else getattr(left, k, None)
        b = full.extra[k] if k in full.extra else getattr(full, k, None)
        if a is not None and b is not None:
            cmp.add(k, kind, a, b, period)
    for k in ("joint_path", "stage1_drift"):
        cmp.add(k, coordinate_kind("psi1"), getattr(left, k), getattr(full, k))
    assert not cmp.failures(), cmp.failures()


def _grid(cfg, n: int, half: float) -> np.ndarray:
    q0 = np.asarray(cfg.q0(), float)
    g = np.linspace(-half, half, n)
    a, b = np.meshgrid(q0[0] + g, q0[1] + g, indexing="ij")
    return np.column_stack([a.ravel(), b.ravel(), np.full(a.size, q0[2])])


@pytest.mark.parametrize(
    ("name", "overrides", "n", "compiled"),
    [
        # the paper's fixed switch: stage 2 decays to rest, off target (P3), and P2 trips
        ("space_robot", ["simulation.T=8"], 2, None),
        # the event schedule (stage 1 to convergence): converged and at rest
        ("space_robot_converged", ["schedule.kind=event", "simulation.T=13"], 1, None),
        # planned joint legs (schedule.kind: global) on a shortened run
        ("space_robot_global", ["simulation.T=6"], 2, None),
        # the same on numpy's RK4Plant, which then steps only the rows of the runs going on
        ("space_robot_global", ["simulation.T=6"], 2, False),
    ],
    ids=["fixed", "event", "global", "global_numpy"],
)
def test_rows_that_leave_at_rest_equal_rows_stepped_to_the_end(name, overrides, n, compiled):
    cfg = load_config(name, overrides)
    q0 = _grid(cfg, n, 0.3) if n > 1 else np.array([cfg.q0(), np.add(cfg.q0(), (0.2, 0.1, 0))])
    # 4 ms steps (max_dq = 0.02 shortens them where the joints are fast): the test is of
    # leaving, not of the integrator
    left = simulate_batch_reduced(cfg, q0=q0, dt=4e-3, compiled=compiled)
    full = simulate_batch_reduced(cfg, q0=q0, dt=4e-3, rest_tol=None, compiled=compiled)
    _same_rows(left, full, cfg.coordinates)
    T = cfg.simulation["T"]
    rested = np.isfinite(left.rest_time)
    assert rested.any() and np.all(left.rest_time[rested] < T)  # the test sees runs leave
    assert left.info["steps"] < full.info["steps"] or not rested.all()
    np.testing.assert_array_equal(left.t_final[rested], T)  # a row ends at T all the same
    assert left.info["simulated_seconds"] < full.info["simulated_seconds"]
    conv = left.status == "converged"
    # converged rows say when: the start of their last stretch within tolerance
    assert np.all(np.isfinite(left.converged_time[conv]))
    assert np.all(left.converged_time[conv] <= np.where(rested, left.rest_time, T)[conv])
    assert np.all(np.isnan(left.converged_time[~conv]))
    np.testing.assert_array_equal(left.converged_time, full.converged_time)


def test_a_run_carrying_angular_momentum_never_rests():
    """Its body keeps turning at a rate L / A_3 (the drift term), so it is stepped to T."""
    cfg = load_config("space_robot", ["simulation.T=3", "initial.angular_momentum=0.01"])
    res = simulate_batch_reduced(cfg, q0=np.tile(cfg.q0(), (2, 1)), dt=4e-3)
    assert np.all(np.isnan(res.rest_time))
    assert np.all(res.t_final == 3.0)


@pytest.mark.slow
def test_mujoco_rows_that_leave_at_rest_equal_rows_stepped_to_the_end():
    """The same on MuJoCo, whose rates are every velocity (qvel): the event schedule's runs
    switch at ~4.6 s and converge in stage 2 (converged_time ~8.4-9.2 s)."""
    cfg = load_config("space_robot_converged", ["schedule.kind=event", "simulation.T=13"])
    q0 = np.array([cfg.q0(), np.add(cfg.q0(), (0.2, 0.1, 0))])
    left = simulate_batch_mujoco(cfg, q0=q0, nthread=2)
    full = simulate_batch_mujoco(cfg, q0=q0, nthread=2, rest_tol=None)
    period = 1.0 / cfg.mujoco["control_rate"]
    _same_rows(left, full, cfg.coordinates, period)
    # the rest test reads every velocity, the base's translation too: with the joints' and
    # body's rates alone a run left at ~11.7 s while its centre of mass went on drifting
    # (2.6e-9 m by T, 2.4e-4 of the read-out, above the pins' 1e-5 of it); with them, these
    # runs (the free base keeps MuJoCo's integration drift) are stepped to T
    conv = left.status == "converged"
    assert conv.all() and np.all(np.isfinite(left.converged_time))
    cmp = Comparison([])
    cmp.add("com_drift", Kind.COM, left.extra["com_drift"], full.extra["com_drift"])
    assert not cmp.failures(), cmp.failures()
