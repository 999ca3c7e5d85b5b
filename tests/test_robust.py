"""A controller that survives a real plant (docs/robustness.md): the anti-windup of stage 1 and
the holonomy loops of the cycles schedule, on plants that are not the controller's model."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from vcc_mj.config import load_config
from vcc_mj.core.schedule_factory import make_schedule
from vcc_mj.core.schedules import (
    CyclesSchedule,
    EventSchedule,
    Stage1Bounded,
    Stage1Converged,
    loop_plan,
)
from vcc_mj.core.stages import Stage
from vcc_mj.scenario import build, schedule_spec
from vcc_mj.simulation import (
    simulate_batch_mujoco,
    simulate_batch_reduced,
    simulate_mujoco,
    simulate_reduced,
)

ROBUST = "space_robot_robust"
SPACE_PARAMS = ("M", "J", "r", "m1", "m2", "l1", "l2")
#: draws 1 and 5 of the study in docs/robustness.md (seed 11, rounded): each plant parameter over
#: the model's, in SPACE_PARAMS order. On the first the converged config's stage 1 winds psi2 up
#: (F runs away from F0 as H -> 0); on the second it converges but ends 7e-3 rad off.
WINDS_UP = dict(
    zip(SPACE_PARAMS, (0.9999, 0.9182, 1.0364, 0.923, 1.0895, 0.9047, 0.9187), strict=True)
)
LANDS_OFF = dict(
    zip(SPACE_PARAMS, (1.0856, 1.0704, 0.9965, 0.9326, 1.0192, 1.065, 1.0494), strict=True)
)


def plant(name: str, ratios: dict[str, float]) -> list[str]:
    """--set overrides of a plant whose parameters are ``ratios`` times the model's."""
    params = load_config(name).params
    return [f"plant.params.{k}={params[k] * v!r}" for k, v in ratios.items()]


def theta_error(res) -> float:
    return abs(float(res.q[-1, -1] - res.q_target[-1]))


# ---- the keys ------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["space_robot_converged", "hopping_robot_converged"])
def test_configs_without_the_new_keys_build_the_schedules_they_always_did(name):
    """Absent keys are off: the converged configs keep Stage1Converged and departure cycles (their
    numbers are pinned bit for bit by tests/test_baseline.py)."""
    cfg = load_config(name)
    spec = schedule_spec(cfg.schedule)
    assert (spec.N_excursion_max, spec.F_growth_max) == (None, None)
    assert (spec.loop_size, spec.loop_shrink) == (None, None)
    _, sched = build(cfg)
    assert isinstance(sched, CyclesSchedule) and sched.loop_size is None
    seg = sched.start(0.0, np.asarray(cfg.q0(), float))
    assert isinstance(seg.event, Stage1Converged)


def test_robust_config_reads_its_keys():
    spec = schedule_spec(load_config(ROBUST).schedule)
    assert spec.N_excursion_max == pytest.approx(2 * math.pi, rel=1e-15)
    assert (spec.F_growth_max, spec.loop_size, spec.loop_shrink) == (2.0, 0.6, 10.0)


# ---- anti-windup ---------------------------------------------------------------------------------
def test_F_over_H_to_the_rho_is_constant_on_the_models_stage1_path():
    """H_dot = -lambda1 H and F_dot = -lambda2 (F - F0) make |F - F0| / |H|^(lambda2/lambda1) a
    constant of stage 1 on the model, however u_limit re-times it: the progress test of
    Stage1Bounded does not fire on the plant the controller was designed for (1e-7 relative over
    1 s from the paper start, RK45 at rtol 1e-11)."""
    cfg = load_config(ROBUST)
    ctl, _ = build(cfg)
    s = ctl.system
    rho = cfg.gains["lambda2"] / cfg.gains["lambda1"]

    def rhs(_t, q):
        return s.B(q) @ ctl.input(q, Stage.STAGE1)[0]

    sol = solve_ivp(rhs, (0.0, 1.0), cfg.q0(), rtol=1e-11, atol=1e-13, dense_output=True)
    qs = sol.sol(np.linspace(0.0, 1.0, 51)).T
    ratio = np.abs(s.F(qs) - s.F0) / np.abs(s.H(qs)) ** rho
    assert abs(float(s.H(qs[-1]))) < 0.5 * abs(float(s.H(qs[0])))  # stage 1 made progress
    np.testing.assert_allclose(ratio, ratio[0], rtol=1e-7)
    ev = Stage1Bounded(s, 2e-4, 1e-5, float(s.N(qs[0])), float(ratio[0]), rho, 2 * np.pi, 2.0)
    assert np.all(np.asarray(ev(qs)) > 0.4)  # neither the F test (0.5) nor the N test fires


def test_anti_windup_ends_stage1_on_a_plant_that_winds_it_up():
    """On a plant 10 % off the model, stage 1 of the converged config winds psi2 at the speed
    bound (over 90 % of u_limit x time) while F runs away from F0; with F_growth_max = 2 the same
    stage 1 ends within 1.5 s, psi2 less than a turn from its start."""
    short = ["simulation.T=6", "schedule.Ts_max=5"]
    over = plant("space_robot_converged", WINDS_UP)
    free = simulate_reduced(load_config("space_robot_converged", [*short, *over]))
    u_limit = 5.0
    assert free.switch_times[0] == pytest.approx(5.0)  # stage 1 ran to its time limit
    in1 = free.stage == Stage.STAGE1
    assert np.ptp(free.N[in1]) > 0.9 * u_limit * 5.0
    bounded = simulate_reduced(
        load_config("space_robot_converged", [*short, *over, "schedule.F_growth_max=2"])
    )
    t1 = bounded.switch_times[0]
    assert t1 < 1.5
    in1 = bounded.stage == Stage.STAGE1
    assert np.ptp(bounded.N[in1]) < 2 * np.pi


# ---- loops ---------------------------------------------------------------------------------------
def test_a_loop_on_the_model_removes_the_body_angle_error():
    """Joints at their target, body 0.01 rad off, the plant the model: one loop planned on the
    model's holonomy brings theta within 1e-5 rad (what is left: the plan's 0.005 rad grid of N
    and the |H| <= H_tol = 2e-4 rad at which stage 2 reports the target)."""
    at_target = ["initial.psi1=-0.45*pi", "initial.psi2=0.45*pi", "initial.theta=0.01"]
    cfg = load_config(ROBUST, at_target)
    res = simulate_reduced(cfg)
    assert res.status == "converged"
    assert theta_error(res) < 1e-5
    assert len(res.switch_times) <= 4  # H out, N, H back, N back: one loop


def test_loop_plan_keeps_stage1_off_the_P2_curves():
    """The space robot's D = 0 curves cross psi1 - psi1r = +0.7 rad for some psi2: a loop of
    size 0.9 on that side is refused, the one on the other side is planned."""
    cfg = load_config(ROBUST)
    ctl, _ = build(cfg)
    q = np.array(ctl.system.qr, float)
    q[-1] += 0.05
    h, d = loop_plan(ctl, q, 0.9, 30.0)
    assert h == pytest.approx(-0.9)
    path = np.stack([np.full(9, q[0] + h), q[1] + np.linspace(0, d, 9), np.full(9, q[2])], -1)
    assert np.all(ctl.p2_margin(path) < 0)  # the target's side all along the N leg


def test_robust_config_converges_where_the_converged_one_winds_up():
    """Two plants 10 % off the model (reduced model, DOP853): the robust config ends within
    tolerance (1e-3 rad, joints too) on both; the converged config ends more than 1 rad off on
    the first (its stage 1 winds psi2 up until Ts_max; measured 3.04 rad)."""
    for ratios in (WINDS_UP, LANDS_OFF):
        res = simulate_reduced(load_config(ROBUST, plant(ROBUST, ratios)))
        assert res.status == "converged", res.message
        assert theta_error(res) <= 1e-3
        assert np.max(np.abs(res.q[-1, :2] - res.q_target[:2])) <= 1e-3
    old = simulate_reduced(load_config("space_robot_converged", plant(ROBUST, WINDS_UP)))
    assert old.status == "not_converged" and theta_error(old) > 1.0


def test_angular_momentum_keeps_the_joints_within_the_bound_and_says_why():
    """MuJoCo, 1e-2 kg m^2/s about the centre of mass: the body keeps turning, so the run cannot
    end within tolerance; the schedule does not wind up (peak joint speed within 1 % of u_limit)
    and the run says why (not_converged, angular_momentum). 6 s of the run."""
    cfg = load_config(ROBUST, ["initial.angular_momentum=1e-2", "simulation.T=6"])
    res = simulate_batch_mujoco(cfg, q0=np.array([cfg.q0()]))
    assert str(res.status[0]) == "not_converged"
    assert str(res.reason[0]) == "angular_momentum"
    assert res.extra["peak_joint_speed"][0] <= 1.01 * cfg.schedule["u_limit"]


# ---- longer measurements -------------------------------------------------------------------------
@pytest.mark.slow
def test_twenty_mismatched_plants_on_the_reduced_model():
    """20 plants, every parameter uniformly +-10 % (seed 11, the first draws of the study in
    docs/robustness.md), vectorised RK4: the robust config brings every one within 1e-3 rad, the
    converged config fewer than half."""
    rng = np.random.default_rng(11)
    factors = {k: rng.uniform(0.9, 1.1, 200)[:20] for k in SPACE_PARAMS}
    robust = load_config(ROBUST)
    pp = {k: robust.params[k] * factors[k] for k in SPACE_PARAMS}
    res = simulate_batch_reduced(robust, plant_params=pp)
    assert np.all(res.converged), res.counts()
    assert np.max(res.theta_error) <= 1e-3
    old = simulate_batch_reduced(load_config("space_robot_converged"), plant_params=pp)
    assert np.sum(old.converged) < 10


@pytest.mark.slow
@pytest.mark.parametrize(
    "overrides",
    [
        ["sensors.noise_std=1e-4"],
        ["mujoco.control_rate=100"],
        plant(ROBUST, WINDS_UP),
    ],
    ids=["noise_1e-4", "control_rate_100", "plant_10_percent_off"],
)
def test_robust_config_on_mujoco_ends_within_tolerance(overrides):
    """MuJoCo: sensor noise of 1e-4 rad on every coordinate, a controller sampled at 100 Hz (a
    whole 200 physics steps of 5e-5 s), a plant 10 % off the model: each run ends within
    tolerance (1e-3 rad) with the joints never faster than 1 % over u_limit."""
    cfg = load_config(ROBUST, overrides)
    res = simulate_mujoco(cfg)
    assert res.status == "converged", res.message
    assert theta_error(res) <= 1e-3
    peak = max(np.max(np.abs(res.extra["qdot_psi1"])), np.max(np.abs(res.extra["qdot_psi2"])))
    assert peak <= 1.01 * cfg.schedule["u_limit"]


@pytest.mark.slow
@pytest.mark.parametrize("L", [1e-3, 1e-2])
def test_angular_momentum_on_mujoco_for_the_whole_run(L):
    """The whole 30 s with 1e-3 and 1e-2 kg m^2/s: the joints stay within 1 % of u_limit and a
    run that ends off its target says it is the momentum."""
    cfg = load_config(ROBUST, [f"initial.angular_momentum={L}"])
    res = simulate_batch_mujoco(cfg, q0=np.array([cfg.q0()]))
    assert res.extra["peak_joint_speed"][0] <= 1.01 * cfg.schedule["u_limit"]
    if str(res.status[0]) != "converged":
        assert str(res.status[0]) == "not_converged"
        assert str(res.reason[0]) == "angular_momentum"


def test_event_schedule_takes_the_anti_windup_too():
    """kind: event with F_growth_max builds the bounded stage-1 event (one per stage-1 start,
    with that start's N)."""
    cfg = load_config("space_robot_converged", ["schedule.kind=event", "schedule.F_growth_max=3"])
    ctl, _ = build(cfg)
    sched = make_schedule(schedule_spec(cfg.schedule), 20.0, ctl)
    assert type(sched) is EventSchedule
    q0 = np.asarray(cfg.q0(), float)
    ev = sched.start(0.0, q0).event
    assert isinstance(ev, Stage1Bounded)
    assert ev.N_start == pytest.approx(q0[1]) and float(ev(q0)) == pytest.approx(1 - 1 / 3)


def test_a_loop_leg_at_its_time_limit_is_not_a_stage1_timeout():
    """A loop's N leg is stage 1 ended by its travel: where it ends at its time limit and the run
    then ends outside tolerance, the reason is the time the run had, not stage 1's Ts_max --
    the hopping robust config on a plant 10 % off (draw 189 of the robustness study, reduced
    model: ends 1.01e-3 rad off with its N legs stalled at F = F0; measured). A real stage-1
    timeout still says stage_timed_out (tests/test_status.py)."""
    from vcc_mj.studies.robustness import factors

    cfg = load_config("hopping_robot_robust")
    f = factors("hopping_robot", 0.10, 190)
    res = simulate_batch_reduced(cfg, plant_params={k: cfg.params[k] * f[k][189:] for k in f})
    assert res.status_names()[0] == "not_converged" and res.theta_error[0] > 1e-3
    assert res.reason_names()[0] == "no_time_left"
