"""Turn from any posture to any posture (docs/global.md): the planner of joint legs on the model,
the stage-0 law with joint references, and the global configs in closed loop."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from scipy.integrate import solve_ivp

from vcc_mj.cli import EXIT_OK, main
from vcc_mj.config import load_config
from vcc_mj.core.angles import wrap_angle
from vcc_mj.core.control import Gains, VCCController
from vcc_mj.core.reorient import (
    GlobalSchedule,
    nearest_equivalent,
    path_rotation,
    plan_path,
)
from vcc_mj.core.stages import Segment, Stage
from vcc_mj.errors import ConfigError
from vcc_mj.scenario import build, make_system
from vcc_mj.simulation import simulate_batch_reduced, simulate_reduced

SPACE, HOPPING = "space_robot_global", "hopping_robot_global"
CONFIGS = Path(__file__).resolve().parents[1] / "configs"


def _theta_ode(system, q, moves) -> float:
    """Body rotation along axis-parallel legs by an ODE solver (an independent quadrature)."""
    cur = np.array(q[:2], float)
    total = 0.0
    for axis, value in moves:
        other = float(cur[1 - axis])

        def rhs(x, th, axis=axis, other=other):
            p = np.zeros(3)
            p[axis], p[1 - axis] = x, other
            return [system.B(p)[2, axis]]

        sol = solve_ivp(rhs, (cur[axis], value), [0.0], rtol=1e-12, atol=1e-13)
        total += float(sol.y[0, -1])
        cur[axis] = value
    return total


@pytest.mark.parametrize("name", [SPACE, HOPPING])
def test_leg_rotation_is_the_integral_of_the_connection(name):
    """Gauss-Legendre legs of several turns equal an ODE solver's integral to 1e-10 rad."""
    system = make_system(load_config(name))
    q = np.array([0.7, -1.1, 0.0])
    moves = [(0, 1.3), (1, -1.1 + 2 * math.pi + 0.4), (0, 0.2)]
    assert float(path_rotation(system, q, moves)) == pytest.approx(
        _theta_ode(system, q, moves), abs=1e-10
    )


@pytest.mark.parametrize(
    ("name", "q", "theta_r"),
    [
        (SPACE, (2.5, -2.5, 0.0), math.pi),
        (SPACE, (0.0, 0.0, 0.3), 0.3 - math.pi / 2),
        (SPACE, (-1.4137, 1.4137, 0.0), 0.002),  # at the joint target: a small correction
        (HOPPING, (1.2, -2.5, 0.5), 0.5 - math.pi),
        (HOPPING, (0.2, 2.4, 0.0), math.pi / 4),
    ],
)
def test_a_plan_turns_the_models_body_to_its_target(name, q, theta_r):
    """The planned legs turn the model's body (independent ODE quadrature) to theta_r modulo
    2 pi to 1e-8 rad, end with the joints at an equivalent of their target, and keep l >= 0."""
    cfg = load_config(name, [f"target.theta={theta_r!r}"])
    system = make_system(cfg)
    q = np.asarray(q, float)
    _, sched = build(cfg)
    plan = plan_path(system, q, sizes=sched.sizes, max_turns=sched.max_turns)
    assert plan.family in ("turns", "loops")
    rot = _theta_ode(system, q, plan.moves)
    assert abs(wrap_angle(q[2] + rot - theta_r)) < 1e-8
    end = np.array(q[:2])
    for axis, value in plan.moves:
        end[axis] = value
        if name == HOPPING:
            assert end[0] >= 0.0
    assert np.allclose(wrap_angle(end - system.qr[:2]), 0.0, atol=1e-12)
    assert np.allclose(end, nearest_equivalent(system, end), atol=1e-12)


def test_the_target_is_taken_at_its_nearest_equivalent():
    system = make_system(load_config(SPACE))
    q = np.array(system.qr) + np.array([2 * math.pi + 0.1, -4 * math.pi - 0.2, 0.0])
    eq = nearest_equivalent(system, q)
    assert eq == pytest.approx(q[:2] - [0.1, -0.2], abs=1e-12)
    hop = make_system(load_config(HOPPING))  # l is not an angle: no equivalent
    assert nearest_equivalent(hop, np.array([0.5, 7.0, 0.0]))[0] == 0.0


def test_departure_with_N_ref_steers_N_and_without_holds_it():
    """Stage 0 with N_ref: u = [-lambda1 (H - H_ref), -lambda3 (N - N_ref)] (R2 is the
    identity); without N_ref the paper's departure, N held."""
    system = make_system(load_config(SPACE))
    ctl = VCCController(system, Gains(2.0, 4.0, 3.0))
    q = np.array([0.1, 0.5, 0.0])
    H = float(system.H(q))
    u, _ = ctl.command(q, Segment(Stage.DEPARTURE, 1.0, H_ref=0.2, N_ref=1.0))
    assert u == pytest.approx([-2.0 * (H - 0.2), -3.0 * (0.5 - 1.0)], rel=1e-12)
    u, _ = ctl.command(q, Segment(Stage.DEPARTURE, 1.0, H_ref=0.2))
    assert u == pytest.approx([-2.0 * (H - 0.2), 0.0], abs=1e-12)


@pytest.mark.parametrize(
    ("name", "sets"),
    [
        # a start the converged schedule stops at a D = 0 curve from, half a turn to go
        (SPACE, ["initial.psi1=2.5", "initial.psi2=-2.5", "target.theta=pi"]),
        # the paper's hopping start with theta_r + 2 pi: the same posture as theta_r
        (HOPPING, ["target.theta=pi/2+2*pi"]),
    ],
)
def test_global_config_converges_from_any_start(name, sets):
    """DOP853 closed loop: every joint and theta (wrapped) within 1e-4 well within 30 s, the
    inputs within u_limit, no stage 1."""
    cfg = load_config(name, sets)
    res = simulate_reduced(cfg)
    assert str(res.status) == "converged"
    e = res.q[-1] - res.q_target
    e = [wrap_angle(x) if c in res.angles else x for x, c in zip(e, res.coordinates, strict=True)]
    assert np.all(np.abs(e) <= 1e-4)
    assert np.max(np.abs(res.u)) <= cfg.schedule["u_limit"] * (1 + 1e-12)
    assert not np.any(res.stage == int(Stage.STAGE1))


def test_batch_tracks_joint_travel_and_matches_the_plan():
    """BatchResult.joint_path: the sum of |dq| of each joint; for the planned legs it is the
    plan's travel (to the tails' 1e-4)."""
    cfg = load_config(SPACE, ["target.theta=pi/4"])
    q0 = np.array([[1.0, -2.0, 0.0], [-2.0, 0.5, 0.0]])
    res = simulate_batch_reduced(cfg, q0=q0, dt=4e-3, stop_when_converged=(1e-4, 1e-4))
    assert list(res.status_names()) == ["converged", "converged"]
    system = make_system(cfg)
    _, sched = build(cfg)
    for i in range(2):
        plan = plan_path(system, q0[i], sizes=sched.sizes, max_turns=sched.max_turns)
        assert float(res.joint_path[i].sum()) == pytest.approx(plan.travel, abs=2e-3)


def test_global_needs_u_limit(tmp_path):
    raw = yaml.safe_load((CONFIGS / f"{SPACE}.yaml").read_text())
    del raw["schedule"]["u_limit"]
    path = tmp_path / "no_limit.yaml"
    path.write_text(yaml.safe_dump(raw))
    with pytest.raises(ConfigError, match=r"schedule\.u_limit"):
        load_config(path)


def test_cli_accepts_any_start_and_target(capsys):
    sets = ["initial.psi1=3.0", "target.theta=-pi"]
    assert main(["check", SPACE, "--set", sets[0], "--set", sets[1]]) == EXIT_OK
    cfg = load_config(SPACE, sets)
    assert cfg.q0()[0] == 3.0 and cfg.qr()[2] == pytest.approx(-math.pi, abs=1e-15)
    assert isinstance(build(cfg)[1], GlobalSchedule)


# ---- a hop under gravity -------------------------------------------------------------------------
HOP = "hopping_robot_hop"


def test_flight_turns_gravity_on_only_where_asked():
    from vcc_mj.multibody.model import build_model

    assert build_model(load_config(HOP)).opt.gravity == pytest.approx([0.0, -9.81, 0.0])
    assert np.all(build_model(load_config(HOPPING)).opt.gravity == 0.0)
    assert "flight" not in load_config(HOPPING).raw  # other configs resolve as before


def test_flight_longer_run_than_the_flight_is_refused():
    with pytest.raises(ConfigError, match=r"flight\.duration"):
        load_config(HOP, ["simulation.T=1.5"])


def test_takeoff_is_a_parabola_with_no_angular_momentum():
    """The take-off speed g T / 2 is a uniform translation: the angular momentum about the centre
    of mass stays 0 (1e-12) and the centre of mass follows v t - g t^2 / 2 (1e-9 m over 0.05 s
    of MuJoCo with the joints moving)."""
    import mujoco

    from vcc_mj.multibody.model import RobotHandles, build_model

    cfg = load_config(HOP)
    model = build_model(cfg)
    data = mujoco.MjData(model)
    h = RobotHandles.from_model(model, cfg.system)
    v0 = 0.5 * 9.81 * 1.0
    h.set_state(model, data, cfg.q0(), [0.5, -1.0], 0.0, com_velocity=(0.0, v0))
    assert abs(h.angular_momentum(model, data)) < 1e-12
    y0 = float(h.com(data)[1])
    data.ctrl[h.actuator_ids] = [0.5, -1.0]
    n = round(0.05 / model.opt.timestep)
    for _ in range(n):
        mujoco.mj_step(model, data)
    t = n * model.opt.timestep
    h.update_com_quantities(model, data)
    assert float(h.com(data)[1]) - y0 == pytest.approx(v0 * t - 0.5 * 9.81 * t * t, abs=1e-9)
    assert abs(h.angular_momentum(model, data)) < 1e-9


@pytest.mark.slow
def test_the_hop_lands_in_its_posture_in_mujoco():
    """The hop: gravity on, 1 s flight from the paper's start: |theta - theta_r| <= 1e-3 at
    touchdown, relative momentum drift <= 1e-5, centre of mass back at its take-off height."""
    from vcc_mj.simulation import simulate_mujoco

    res = simulate_mujoco(load_config(HOP))
    assert str(res.status) == "converged"
    assert abs(res.q[-1, 2] - res.q_target[2]) <= 1e-3
    assert res.info["relative_momentum_drift"] <= 1e-5
    assert abs(res.info["flight"]["com_height_final"]) < 1e-6
    assert res.info["flight"]["com_height_max"] == pytest.approx(9.81 / 8, rel=1e-6)


@pytest.mark.slow
@pytest.mark.parametrize("name", [SPACE, HOPPING])
def test_global_mujoco_small_grid(name):
    """MuJoCo on a 3 x 3 grid of starts and two targets half a turn apart: every run converged
    to 1e-4 within 30 s, joint speeds <= 5, momentum drift <= 1e-5."""
    from vcc_mj.simulation import simulate_batch_mujoco

    if name == SPACE:
        a = b = np.linspace(-2.6, 2.6, 3)
    else:
        a, b = np.linspace(0.2, 1.2, 3), np.linspace(-2.5, 2.5, 3)
    A, B = np.meshgrid(a, b, indexing="ij")
    for delta in (math.pi, -math.pi / 2):
        base = load_config(name)
        th0 = float(base.q0()[2])
        cfg = load_config(name, [f"target.theta={th0 + delta!r}"])
        q0 = np.stack([A.ravel(), B.ravel(), np.full(A.size, th0)], -1)
        res = simulate_batch_mujoco(cfg, q0=q0, nthread=1, stop_when_converged=(1e-4, 1e-4))
        assert np.all(res.converged), res.reason_names()
        assert np.all(np.abs(res.error) <= 1e-4)
        assert np.all(res.converged_time <= 30.0)
        assert np.all(res.extra["peak_joint_speed"] <= 5.0)
        assert np.all(res.extra["relative_momentum_drift"] <= 1e-5)


def test_joint_moves_of_a_batch_are_one_evaluation_with_each_runs_references():
    """The supervisor evaluates the legs of B runs (different H_ref, N_ref) in one call; each
    run's input is the one its own segment gives (to the last bit)."""
    from vcc_mj.scenario import make_runs
    from vcc_mj.simulation import supervisor

    cfg = load_config(SPACE, ["target.theta=1.0"])
    q0 = np.array([[1.0, -2.0, 0.0], [-2.0, 0.5, 0.3], [0.3, 2.9, -1.0]])
    sup = supervisor(cfg, make_runs(cfg, q0=q0), "reduced")
    sup.start(0.0, q0)
    assert len(sup.groups()) == 1  # three different joint moves, one control key
    u, _ = sup.inputs(q0)
    for i in range(3):
        ui, _ = sup.controllers[i].command(q0[i], sup.segments[i])
        assert np.array_equal(u[i], ui)
    assert len({(s.H_ref, s.N_ref) for s in sup.segments}) == 3


def test_leg_events_of_a_batch_are_one_evaluation_with_each_runs_references():
    """The legs' JointsReached events of B runs (each its own H_ref, N_ref) form one family and
    one stacked evaluation; each run's value is its own event's at its own state (to the last
    bit), also after some runs stopped."""
    from vcc_mj.scenario import make_runs
    from vcc_mj.simulation import supervisor

    cfg = load_config(SPACE, ["target.theta=1.0"])
    q0 = np.array([[1.0, -2.0, 0.0], [-2.0, 0.5, 0.3], [0.3, 2.9, -1.0], [2.0, 1.0, 0.5]])
    sup = supervisor(cfg, make_runs(cfg, q0=q0), "reduced")
    sup.start(0.0, q0)
    events = [seg.event for seg in sup.segments]
    assert len({e.key() for e in events}) == 4 and len({e.family() for e in events}) == 1
    q = q0 + np.array([0.01, -0.02, 0.0])
    for stopped in ([], [2]):
        sup.finish(stopped)
        idx, _ = sup._moving()
        plan = sup._event_plan(idx)
        assert len(plan) == 1  # one evaluation for every moving run
        got = sup._event_values(q, idx)
        want = [events[i](q[i]) for i in idx]
        assert np.array_equal(got, want)


def test_global_config_on_a_plant_5_percent_off_still_converges():
    """The controller keeps the model while every plant parameter is 5 % off (alternating
    signs): its first plan misses, and the corrections, planned from the measured theta, bring
    every joint and theta within 1e-4 (docs/global.md, "On mismatched plants"); on the model
    itself one plan is enough."""
    cfg = load_config(HOPPING)
    off = {k: [v * (1 + 0.05 * (-1) ** i)] for i, (k, v) in enumerate(cfg.params.items())}
    kw = {"dt": 4e-3, "stop_when_converged": (1e-4, 1e-4)}
    res = simulate_batch_reduced(cfg, plant_params=off, **kw)
    assert list(res.status_names()) == ["converged"], (res.reason_names(), res.theta_error)
    assert res.theta_error[0] <= 1e-4 and np.all(np.abs(res.error[0, :2]) <= 1e-4)
    assert res.cycles[0] >= 2
    assert simulate_batch_reduced(cfg, **kw).cycles[0] == 1
