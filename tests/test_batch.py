"""Batch simulators: the vectorised reduced RK4 and the mujoco.batch closed loop agree with the
single-run simulators, and a batch never mixes its runs."""

from __future__ import annotations

import numpy as np
import pytest

from vcc_mj.config import load_config
from vcc_mj.scenario import make_runs
from vcc_mj.simulation import simulate_batch_reduced, simulate_reduced


# ---- reduced model -----------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["chained_form", "hopping_robot", "space_robot"])
def test_batch_rk4_agrees_with_dop853_on_the_paper_scenarios(name):
    """Fixed step 1 ms (shortened where |u| is large, landing on Ts exactly) against DOP853 at
    rtol 1e-10: the final states agree to 1e-8 (measured 1e-12 .. 1e-10)."""
    cfg = load_config(name)
    ref = simulate_reduced(cfg)
    res = simulate_batch_reduced(cfg)
    assert res.status[0] == ref.status == "not_converged"  # the paper's fixed Ts (P3)
    np.testing.assert_allclose(res.q_final[0], ref.q[-1], rtol=0, atol=1e-8)
    assert res.switch_time[0] == cfg.schedule["Ts"]
    np.testing.assert_allclose(res.peak_u[0], np.max(np.abs(ref.u), axis=0), rtol=1e-6)


def test_batch_with_event_schedule_agrees_with_root_finding():
    """Events are checked at step ends in the batch, located by root finding in DOP853: the
    switch happens within one step (1 ms) and the final theta agrees to 1e-6 rad."""
    # the switch is at 4.59 s; by 10 s stage 2 has settled to 6e-6 rad
    cfg = load_config("space_robot_converged", ["schedule.kind=event", "simulation.T=10"])
    ref = simulate_reduced(cfg)
    res = simulate_batch_reduced(cfg)
    assert abs(res.switch_time[0] - ref.switch_times[0]) <= 1e-3
    assert abs(res.error[0, 2] - ref.final_error()["theta"]) <= 1e-6


def test_runs_of_a_batch_do_not_mix():
    cfg = load_config("space_robot", ["simulation.T=1"])
    rng = np.random.default_rng(5)
    q0 = np.array(cfg.q0()) + np.column_stack([rng.uniform(-0.2, 0.2, (5, 2)), np.zeros(5)])
    both = simulate_batch_reduced(cfg, q0=q0)
    for i in (0, 3):
        one = simulate_batch_reduced(cfg, q0=q0[i : i + 1])
        np.testing.assert_allclose(both.q_final[i], one.q_final[0], rtol=0, atol=1e-12)
        assert both.status[i] == one.status[0]


def test_parameter_and_gain_batches_equal_single_runs():
    cfg = load_config("hopping_robot", ["simulation.T=2"])
    r = np.array([0.5, 1.0, 1.5])
    lam2 = np.array([3.0, 4.0, 5.0])
    res = simulate_batch_reduced(cfg, params={"r": r}, gains={"lambda2": lam2})
    for i in range(3):
        ref = simulate_reduced(cfg.with_overrides([f"params.r={r[i]}", f"gains.lambda2={lam2[i]}"]))
        np.testing.assert_allclose(res.q_final[i], ref.q[-1], rtol=0, atol=1e-8)


def test_schedule_batch_equals_single_runs():
    cfg = load_config("space_robot", ["simulation.T=2"])
    Ts = [0.1, 0.5, 1.3]
    res = simulate_batch_reduced(cfg, schedules=[{"Ts": x} for x in Ts])
    for i, x in enumerate(Ts):
        ref = simulate_reduced(cfg.with_overrides([f"schedule.Ts={x}"]))
        np.testing.assert_allclose(res.q_final[i], ref.q[-1], rtol=0, atol=1e-8)
        assert res.switch_time[i] == x


def test_p2_guard_and_divergence_stop_runs():
    cfg = load_config("space_robot")
    # start right of the singular curve (Fig. 5): psi2 winds into D = 0 during stage 1
    q0 = np.array([[1.0, 0.0, cfg.q0()[2]], cfg.q0()])
    res = simulate_batch_reduced(cfg, q0=q0)
    assert res.reason[0] == "singular_P2" and res.ok[1]
    assert res.t_final[0] < cfg.schedule["Ts"]
    # lambda2 < lambda1 (P1): the stage-1 input grows like exp((lambda1 - lambda2) t)
    cfg = load_config("chained_form", ["schedule.Ts=2", "simulation.T=2"])
    res = simulate_batch_reduced(
        cfg, gains={"lambda1": [3.0, 6.0], "lambda2": [5.0, 2.0]}, u_cap=1e2
    )
    assert res.ok[0] and res.peak_u[0, 0] <= 5.0 + 1e-9
    assert res.status[1] == "failed" and res.reason[1] == "diverged"


def test_stop_when_converged():
    cfg = load_config("space_robot_converged")
    # 4 ms steps (max_dq = 0.02 at 5 rad/s allows them): the test is of the stopping rule
    res = simulate_batch_reduced(cfg, dt=4e-3, stop_when_converged=(1e-4, 1e-4))
    assert res.status[0] == "converged"
    assert res.converged_time[0] < cfg.simulation["T"]
    assert res.theta_error[0] <= 1e-4 and np.all(np.abs(res.error[0]) <= 1e-4)


def test_batch_runs_validate_sizes():
    cfg = load_config("space_robot")
    with pytest.raises(ValueError, match="inconsistent"):
        make_runs(cfg, q0=np.zeros((3, 3)), params={"r": [0.1, 0.2]})
    with pytest.raises(ValueError, match="u_limit"):
        make_runs(cfg, schedules=[{"u_limit": 1.0}, {"u_limit": 2.0}])
    with pytest.raises(ValueError, match=r"shape \(3,\)"):
        make_runs(cfg, gains={"lambda2": np.ones((3, 2))})


# ---- MuJoCo ------------------------------------------------------------------------------------
#: the plain velocity servo, and the configs' own (PI + feed-forward)
PLAIN_SERVO = ("mujoco.ki=0", "mujoco.feedforward=none")


@pytest.mark.parametrize("servo", [PLAIN_SERVO, ()], ids=["plain_servo", "config_servo"])
@pytest.mark.parametrize("name", ["hopping_robot", "space_robot"])
def test_mujoco_batch_equals_simulate_mujoco(name, servo):
    """Same model, same controller, same control instants, same read-outs: the single run (on
    MjData) and each run of a batch (on mujoco.batch) have bit-identical states, on the plain
    velocity servo and on the configs' PI + feed-forward (whose single run and batch do the
    same elimination, on floats and on columns), and their momentum drift, peak joint speed
    and status agree to 1e-12."""
    from vcc_mj.simulation import simulate_batch_mujoco, simulate_mujoco

    # output_dt = one control period: the single run samples every instant the batch reads
    over = ["simulation.T=0.6", "schedule.Ts=0.3", "simulation.output_dt=0.001", *servo]
    cfg = load_config(name, over)
    ref = simulate_mujoco(cfg)
    res = simulate_batch_mujoco(cfg, q0=np.tile(cfg.q0(), (3, 1)), nthread=2)
    np.testing.assert_array_equal(res.q_final, np.tile(ref.q[-1], (3, 1)))
    m = ref.metrics()
    assert list(res.status) == [m["status"]] * 3 == ["not_converged"] * 3
    assert list(res.reason) == [m["reason"]] * 3 == ["run_ended"] * 3
    for key in ("relative_momentum_drift", "max_abs_angular_momentum", "com_drift"):
        np.testing.assert_allclose(res.extra[key], m[key], rtol=1e-12, atol=0)
    speed = max(np.max(np.abs(ref.extra[f"qdot_{c}"])) for c in ref.coordinates[:2])
    np.testing.assert_allclose(res.extra["peak_joint_speed"], speed, rtol=1e-12)
    assert res.switch_time[0] == ref.switch_times[0]
    np.testing.assert_array_equal(res.saturation_count, m["saturation_count"])


def test_a_failing_run_fails_alike_single_and_in_a_batch():
    """A start beyond a singular curve trips the P2 guard at the same control instant, with the
    same state, single and in a batch beside runs that go on."""
    from vcc_mj.simulation import simulate_batch_mujoco, simulate_mujoco

    cfg = load_config("space_robot", ["simulation.T=0.1", "schedule.Ts=0.1"])
    bad = np.array([np.pi, 0.0, cfg.q0()[2]])  # right of the singular curve (Fig. 5)
    ref = simulate_mujoco(cfg.with_overrides(["initial.psi1=pi", "initial.psi2=0.0"]))
    res = simulate_batch_mujoco(cfg, q0=np.stack([cfg.q0(), bad]), nthread=2)
    assert ref.status == "failed" and ref.reason == "singular_P2"
    assert list(res.status) == ["not_converged", "failed"] and res.reason[1] == ref.reason
    assert res.t_final[1] == ref.t[-1]
    np.testing.assert_array_equal(res.q_final[1], ref.q[-1])


def test_mujoco_parameter_batch_uses_per_run_model_fields():
    """Per-run body masses and positions (Batch.body(...).mass = ..., set_const) give the run a
    config with those parameters would give (compiled separately)."""
    from vcc_mj.simulation import simulate_batch_mujoco, simulate_mujoco

    cfg = load_config("space_robot", ["simulation.T=0.3", "schedule.Ts=0.2"])
    m2 = np.array([2.0, 3.5, 5.0])
    r = np.array([0.15, 0.18, 0.25])
    res = simulate_batch_mujoco(cfg, params={"m2": m2, "r": r}, nthread=2)
    for i in (0, 2):
        ref = simulate_mujoco(cfg.with_overrides([f"params.m2={m2[i]}", f"params.r={r[i]}"]))
        np.testing.assert_allclose(res.q_final[i], ref.q[-1], rtol=0, atol=1e-9)
        drift = ref.metrics()["relative_momentum_drift"]
        np.testing.assert_allclose(res.extra["relative_momentum_drift"][i], drift, rtol=1e-6)
    # and the runs really differ
    assert np.ptp(res.q_final[:, 2]) > 1e-3


def test_bare_batch_stepping_steps_the_closed_loops_physics():
    """The benchmark's reference advances every run by whole control periods, as the closed
    loop does: MuJoCo's own clocks, summed over the runs."""
    from vcc_mj.simulation import bare_batch_stepping

    cfg = load_config("space_robot")
    out = bare_batch_stepping(cfg, 4, nthread=1, T=0.05)
    assert out["simulated_seconds"] == pytest.approx(4 * 0.05, rel=1e-12)
    assert out["physics_steps_per_wall_second"] > 0
    # T = 51.2 ms is 51 control periods of 1 ms, not nsim * T
    assert bare_batch_stepping(cfg, 4, nthread=1, T=0.0512)["simulated_seconds"] == (
        pytest.approx(4 * 0.051, rel=1e-12)
    )
