"""Schedules that switch on the state (kind event / cycles) and the joint-speed bound u_limit."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from conftest import COMPLETED, bundled_run

from vcc_mj.config import load_config
from vcc_mj.core.control import (
    Gains,
    VCCController,
    limit_second_row,
    scale_to_limit,
)
from vcc_mj.core.schedule_factory import make_schedule
from vcc_mj.core.schedules import (
    AtTarget,
    CyclesSchedule,
    DepartureFirst,
    EventSchedule,
    FixedSchedule,
    Stage1Converged,
    body_angle_error,
)
from vcc_mj.core.stages import Stage
from vcc_mj.errors import ConfigError
from vcc_mj.scenario import build, make_system, schedule_spec
from vcc_mj.simulation import simulate_reduced

CONVERGED = ("hopping_robot_converged", "space_robot_converged")


# ---- the speed bound ---------------------------------------------------------------------------
def test_scale_to_limit_keeps_direction_and_bounds_speed(rng):
    u = rng.normal(scale=30.0, size=(500, 2))
    v = scale_to_limit(u, 5.0)
    assert np.all(np.max(np.abs(v), axis=1) <= 5.0 * (1 + 1e-12))
    # same direction (cross product zero, dot product positive): q_dot = B u keeps its path
    np.testing.assert_allclose(u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0], 0.0, atol=1e-9)
    assert np.all(np.sum(u * v, axis=1) > 0)
    slow = np.max(np.abs(u), axis=1) <= 5.0
    np.testing.assert_array_equal(v[slow], u[slow])
    assert np.all(np.isnan(scale_to_limit(np.array([np.nan, 1.0]), 5.0))[0])
    assert not np.all(np.isfinite(scale_to_limit(np.array([np.inf, 1.0]), 5.0)))


def test_limit_second_row_slows_N_before_H(rng):
    u_H = rng.uniform(-2, 2, size=(400, 2))
    u_N = rng.normal(scale=40.0, size=(400, 2))
    v = limit_second_row(u_H, u_N, 5.0)
    assert np.all(np.max(np.abs(v), axis=1) <= 5.0 * (1 + 1e-12))
    # v = u_H + sigma u_N with sigma in [0, 1]: the H part is never scaled while it fits
    sigma = np.sum((v - u_H) * u_N, axis=1) / np.sum(u_N * u_N, axis=1)
    np.testing.assert_allclose(v, u_H + sigma[:, None] * u_N, atol=1e-12)
    assert np.all((sigma >= -1e-12) & (sigma <= 1 + 1e-12))
    # and sigma is the largest that fits: one input is at the bound unless sigma = 1
    at_bound = np.isclose(np.max(np.abs(v), axis=1), 5.0)
    assert np.all(at_bound | np.isclose(sigma, 1.0))


def test_stage2_with_u_limit_keeps_the_decay_of_H():
    cfg = load_config("space_robot")
    ctl = VCCController(make_system(cfg), Gains.from_dict(cfg.gains), u_limit=5.0)
    q = np.array([cfg.qr()[0] + 0.01, cfg.qr()[1] + 3.0, 0.0])  # N far away, H small
    u, _ = ctl.input(q, Stage.STAGE2)
    assert abs(u[1]) == pytest.approx(5.0)
    # H = psi1 - psi1r is actuated directly (R2 = I): its rate is still -lambda1 H
    assert u[0] == pytest.approx(-cfg.gains["lambda1"] * 0.01, rel=1e-12)


@pytest.mark.parametrize(("name", "u_limit"), [("hopping_robot", 0.3), ("space_robot", 3.0)])
def test_u_limit_retimes_stage1_without_changing_its_path(name, u_limit):
    """q_dot = B(q) u(q) is autonomous: scaling u only re-times it, so the event fires at the
    same state, however much later."""
    base = ["schedule.kind=event", "schedule.H_tol=1e-3", "schedule.F_tol=1e-4", "simulation.T=40"]
    free = simulate_reduced(load_config(name, base))
    slow = simulate_reduced(load_config(name, [*base, f"schedule.u_limit={u_limit}"]))
    assert np.max(np.abs(slow.u)) <= u_limit * (1 + 1e-9)
    assert np.max(np.abs(free.u)) > 2 * u_limit  # the bound really acted
    assert slow.switch_times[0] > free.switch_times[0] * 1.2

    def at_switch(r):
        k = int(np.searchsorted(r.t, r.switch_times[0]))
        return r.q[k]

    np.testing.assert_allclose(at_switch(slow), at_switch(free), atol=1e-5)


# ---- the event schedule ------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["hopping_robot", "space_robot"])
def test_event_schedule_switches_on_the_state_and_beats_fixed_Ts(name):
    fixed = simulate_reduced(load_config(name, ["simulation.T=20"]))
    cfg = load_config(f"{name}_converged", ["schedule.kind=event"])
    res = simulate_reduced(cfg)
    assert res.status in COMPLETED
    k = int(np.searchsorted(res.t, res.switch_times[0]))
    H_tol, F_tol = cfg.schedule["H_tol"], cfg.schedule["F_tol"]
    assert abs(res.H[k]) <= H_tol * (1 + 1e-6) and abs(res.F[k] - res.F0) <= F_tol * (1 + 1e-6)
    assert abs(res.H[k - 1]) > H_tol or abs(res.F[k - 1] - res.F0) > F_tol  # not earlier
    err = res.metrics()["theta_error"]
    assert err < 1e-4
    assert err < fixed.metrics()["theta_error"] / 30


def test_event_functions_broadcast_and_cross_zero_at_the_tolerances():
    cfg = load_config("space_robot")
    s = make_system(cfg)
    ev = Stage1Converged(s, 1e-3, 1e-4)
    q = np.array(cfg.qr()) + np.array([[2e-3, 0, 0], [5e-4, 0, 0], [0, 0, 5e-5]])
    v = ev(q)
    assert v.shape == (3,)
    assert v[0] > 0 and v[1] < 0 and v[2] < 0
    assert isinstance(ev(q[0]), float)
    tgt = AtTarget(s, 1e-3, 1e-6)
    assert tgt(np.array(cfg.qr())) == pytest.approx(-1.0)
    assert body_angle_error(s, np.array([0.0, 0.0, 2 * np.pi + 0.1])) == pytest.approx(0.1)


def test_lambda2_stage1_must_exceed_lambda1():
    with pytest.raises(ConfigError, match="lambda2_stage1"):  # at load time or at build time
        build(load_config("space_robot_converged", ["schedule.lambda2_stage1=5"]))
    cfg = load_config("space_robot_converged", ["schedule.lambda2_stage1=30"])
    _, sch = build(cfg)
    assert sch.start(0.0, np.array(cfg.q0())).lambda2 == 30


# ---- the cycles schedule -----------------------------------------------------------------------
def _cycles(cfg, **kw):
    ctl = VCCController(make_system(cfg), Gains.from_dict(cfg.gains))
    sch = cfg.schedule
    args = dict(
        H_tol=sch["H_tol"],
        F_tol=sch["F_tol"],
        N_tol=sch["N_tol"],
        theta_tol=1e-5,
        max_cycles=3,
        departure=0.05,
        Ts_max=5.0,
    )
    args.update(kw)
    return CyclesSchedule(ctl, 20.0, **args), ctl


def test_cycles_state_machine():
    cfg = load_config("space_robot_converged")
    sch, _ctl = _cycles(cfg)
    qr = np.array(cfg.qr())
    seg = sch.start(0.0, np.array(cfg.q0()))
    assert seg.stage == Stage.STAGE1 and seg.t_end == 5.0 and sch.cycles == 1
    seg = sch.advance(2.0, qr, seg)
    assert seg.stage == Stage.STAGE2 and isinstance(seg.event, AtTarget)
    # stage 2 reached the target but theta is 1e-3 off: depart (H -> +-0.05, N held) ...
    off = qr + np.array([0.0, 0.0, 1e-3])
    seg = sch.advance(4.0, off, seg)
    assert seg.stage == Stage.DEPARTURE and abs(seg.H_ref) == 0.05
    # ... then stage 1 again
    seg = sch.advance(4.5, off + np.array([seg.H_ref, 0, 0]), seg)
    assert seg.stage == Stage.STAGE1 and sch.cycles == 2 and seg.t_end == 9.5
    # within theta_tol: hold stage 2 to T, no event, no more cycles
    seg = sch.advance(6.0, qr, seg)
    seg = sch.advance(7.0, qr + np.array([0, 0, 1e-6]), seg)
    assert seg.stage == Stage.STAGE2 and seg.event is None and seg.t_end == 20.0
    assert sch.advance(20.0, qr, seg) is None
    assert [c["another_cycle"] for c in sch.log] == [True, False]


def test_cycles_stop_at_max_cycles_and_when_time_runs_out():
    cfg = load_config("space_robot_converged")
    qr = np.array(cfg.qr())
    off = qr + np.array([0.0, 0.0, 1e-3])
    sch, _ = _cycles(cfg, max_cycles=1)
    seg = sch.advance(1.0, qr, sch.start(0.0, np.array(cfg.q0())))
    assert sch.advance(2.0, off, seg).stage == Stage.STAGE2  # hold: no second cycle allowed
    sch, _ = _cycles(cfg)
    seg = sch.advance(6.0, qr, sch.start(0.0, np.array(cfg.q0())))
    # the first cycle took 11 s, 9 s are left: a second one would be cut off at T
    nxt = sch.advance(11.0, off, seg)
    assert nxt.stage == Stage.STAGE2 and nxt.event is None
    assert sch.log[-1]["time_left"] is False


def test_cycles_start_on_the_constraint_with_a_departure():
    cfg = load_config("hopping_robot_converged", ["initial.l=0.0"])
    _ctl, sch = build(cfg)
    seg = sch.start(0.0, np.array(cfg.q0()))
    assert seg.stage == Stage.DEPARTURE and seg.H_ref > 0  # the leg can only extend (l >= 0)
    res = simulate_reduced(cfg)
    assert res.status == "converged" and res.metrics()["theta_error"] < 1e-4
    assert res.stage[0] == Stage.DEPARTURE


def test_make_schedule_builds_each_kind_and_the_config_sets_u_limit():
    cfg = load_config("space_robot_converged")
    ctl = VCCController(make_system(cfg), Gains.from_dict(cfg.gains))
    spec = schedule_spec(cfg.schedule)
    assert isinstance(make_schedule(spec, 20.0, ctl), CyclesSchedule)
    assert type(make_schedule(replace(spec, kind="event"), 20.0, ctl)) is EventSchedule
    assert type(make_schedule(replace(spec, kind="fixed"), 20.0, ctl)) is FixedSchedule
    dep = make_schedule(replace(spec, kind="fixed", depart=True), 20.0, ctl)
    assert type(dep) is DepartureFirst and type(dep.inner) is FixedSchedule
    with pytest.raises(ValueError, match="kind"):
        make_schedule(replace(spec, kind="nope"), 20.0, ctl)
    # the joint-speed bound is the controller's, set once from the config
    ctl_cfg, _ = build(cfg)
    assert ctl_cfg.u_limit == cfg.schedule["u_limit"]
    assert build(load_config("space_robot"))[0].u_limit is None


# ---- the shipped converged configs -------------------------------------------------------------
@pytest.mark.parametrize("name", CONVERGED)
def test_converged_configs_on_the_reduced_model(name):
    cfg = load_config(name)
    res = simulate_reduced(cfg)
    m = res.metrics()
    assert m["status"] == "converged"
    assert m["final_time"] <= 20.0
    err = m["final_error"]
    assert abs(err["theta"]) <= 1e-4
    assert all(abs(v) <= 1e-4 for v in err.values())
    assert np.max(np.abs(res.u)) <= cfg.schedule["u_limit"] * (1 + 1e-9)
    assert cfg.schedule["u_limit"] <= cfg.mujoco["u_max"]


@pytest.mark.parametrize("name", CONVERGED)
def test_converged_configs_in_mujoco(name):
    """The converged configs' requirement, on the multibody model: theta and the joints within
    1e-4 of the target, relative momentum drift <= 1e-5, within 20 s, no joint faster than
    mujoco.u_max."""
    cfg = load_config(name)
    res = bundled_run(name, "mujoco")  # shared with tests/test_baseline.py
    m = res.metrics()
    assert m["status"] == "converged", m["message"]
    assert m["final_time"] <= 20.0 + 1e-9
    assert all(abs(v) <= 1e-4 for v in m["final_error"].values()), m["final_error"]
    assert m["relative_momentum_drift"] <= 1e-5
    u_max = cfg.mujoco["u_max"]
    for c in res.coordinates[:2]:
        assert np.max(np.abs(res.extra[f"qdot_{c}"])) <= u_max
    assert m["saturation_count"] == 0


@pytest.mark.slow
def test_converged_schedule_on_the_region_of_attraction_in_mujoco():
    """On a 20 x 20 grid of initial (psi1, psi2): of the points the paper's schedule turns to
    within 1e-2 rad in MuJoCo, at least 90 % end with theta and the joints within 1e-4, drift
    <= 1e-5 and no joint faster than u_max under the converged schedule (vcc-mj study space_roa
    measures the same on 60 x 60)."""
    from vcc_mj.simulation import simulate_batch_mujoco

    paper, conv = load_config("space_robot"), load_config("space_robot_converged")
    n = 20
    edges = np.linspace(-np.pi, np.pi, n + 1)
    x = 0.5 * (edges[:-1] + edges[1:])
    P1, P2 = np.meshgrid(x, x, indexing="ij")
    q0 = np.stack([P1.ravel(), P2.ravel(), np.full(n * n, paper.q0()[2])], -1)
    mj = simulate_batch_mujoco(paper, q0=q0)
    turned = mj.ok & (mj.theta_error <= 1e-2)
    assert turned.sum() >= 5
    res = simulate_batch_mujoco(conv, q0=q0[turned])
    met = (
        res.ok
        & np.all(np.abs(res.error) <= 1e-4, axis=1)
        & (res.extra["relative_momentum_drift"] <= 1e-5)
        & (res.extra["peak_joint_speed"] <= conv.mujoco["u_max"])
    )
    assert met.mean() >= 0.9, (met.sum(), turned.sum())
