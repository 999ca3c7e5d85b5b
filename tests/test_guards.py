"""Run-time guards: P2 singularities, non-finite values, saturation, MuJoCo warnings, departure."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import COMPLETED
from scipy.optimize import brentq

import vcc_mj.sim.plants.reduced as reduced_plant
from vcc_mj import robots
from vcc_mj.config import bundled_config_names, load_config
from vcc_mj.core.stages import Segment, Stage
from vcc_mj.scenario import build, guard_limits, make_runs
from vcc_mj.sim.supervisor import Supervisor
from vcc_mj.simulation import mujoco_plant, mujoco_timing, simulate_reduced

PI = math.pi


def space_margin_along_psi1(psi2: float):
    """det(R1)/H of the paper's space robot (psi1r = -0.45 pi, psi2r = 0.45 pi) on a line."""
    ctl, _ = build(load_config("space_robot"))
    return ctl, lambda p1: float(ctl.p2_margin([p1, psi2, 0.0]))


def space_singular_psi1(psi2: float = 0.5 * PI) -> float:
    """The D = 0 curve of Fig. 5 crossing the line psi2 = const, found from SpaceRobot.D.

    On psi1 in (-0.3 pi, 0.2 pi) the margin det(R1)/H = D / ((psi1 - psi1r) a a_hat) changes
    sign once (the paper's start, psi1 = -0.65 pi, is on the target's side of it).
    """
    ctl, m = space_margin_along_psi1(psi2)
    root = brentq(m, -0.3 * PI, 0.2 * PI, xtol=1e-14)
    # it is a zero of D itself, not of the P1 factor H
    q = np.array([root, psi2, 0.0])
    assert abs(float(ctl.system.D(q))) < 1e-12 * abs(float(ctl.system.D(q + np.array([0.3, 0, 0]))))
    assert abs(root - ctl.system.qr[0]) > 0.5
    return root


PAPER = ("chained_form", "hopping_robot", "hopping_robot_literal", "space_robot")


@pytest.mark.parametrize("name", PAPER)
def test_paper_scenarios_are_not_flagged(name):
    """The normalised P2 margin of every paper scenario stays >= 0.6 (threshold 1e-3).

    Measured minima: chained form, hopping robot and space robot 1.0 (the margin only grows
    from its start; the space robot's |det R1 / H| goes 0.0197 -> 0.08), literal hopping 0.646.
    """
    res = simulate_reduced(load_config(name))
    assert res.status in COMPLETED, res.message
    g = res.info["guards"]
    assert g["min_normalised_margin"] >= 0.6
    assert g["singular_threshold"] == 1e-3


#: the planar robots' other posture configs (a spatial robot has no stage 1 and no P2 margin,
#: a gait config hops)
OTHERS = [
    n
    for n in bundled_config_names()
    if n not in PAPER
    and load_config(n).gait is None
    and robots.get(load_config(n).system).base_kind is robots.BaseKind.PLANAR
]


@pytest.mark.parametrize("name", OTHERS)
def test_other_bundled_scenarios_stay_far_from_the_threshold(name):
    """Every other shipped scenario keeps its margin 100x above the threshold (measured: the
    converged space robot's cycles dip to 0.54, the lowest). Schedules that never run stage 1
    (kind global: joint legs only) have no margin to watch."""
    res = simulate_reduced(load_config(name))
    assert res.status in COMPLETED, res.message
    g = res.info["guards"]
    if g["min_normalised_margin"] is None:
        assert not np.any(res.stage == 1)
        return
    assert g["min_normalised_margin"] >= 100 * g["singular_threshold"]


def test_the_papers_space_start_is_on_the_targets_side():
    _, m = space_margin_along_psi1(0.25 * PI)
    assert np.sign(m(-0.65 * PI)) == np.sign(m(-0.45 * PI + 1e-6)) == -1


def test_start_beyond_a_D0_curve_stops_at_the_threshold_and_saves_the_trajectory():
    psi1_0 = 0.3 * PI
    assert psi1_0 > space_singular_psi1() + 0.5  # the other side of the curve from the target
    cfg = load_config("space_robot", [f"initial.psi1={psi1_0}", "initial.psi2=0.5*pi"])
    res = simulate_reduced(cfg)
    assert res.status == "failed" and res.reason == "singular_P2"
    ev = res.events[-1]
    assert ev["reason"] == "singular_P2"
    assert ev["start_side"] == "det(R1)/H > 0" and ev["target_side"] == "det(R1)/H < 0"
    for text in ("t = ", "psi1 = ", "psi2 = ", "theta = ", "a D = 0 curve (Fig. 5) lies"):
        assert text in res.message
    # stopped on the near side, at the threshold, before convergence
    assert math.isclose(ev["normalised_margin"], 1e-3, rel_tol=1e-6)
    assert abs(ev["H"]) > 1.0
    D0 = float(build(cfg)[0].system.D(res.q[0]))
    D_end = ev["D"]
    assert np.sign(D_end) == np.sign(D0) and abs(D_end) < 0.01 * abs(D0)
    # the partial trajectory ends at the trip and is finite
    assert res.t[-1] == pytest.approx(ev["t"], abs=1e-12) and len(res.t) > 2
    assert np.all(np.isfinite(res.q)) and np.all(np.isfinite(res.u))
    assert res.stage[-1] == 1


def test_the_trip_is_the_finite_time_blow_up_not_an_artefact_of_the_threshold():
    """u2 ~ 1/D: D reaches 0 in finite time t*, and the trip of every threshold is t*.

    Near the curve d(mu^2)/dt tends to a constant -k (mu_dot ~ 1/mu), so mu ~ sqrt(k (t* - t))
    and a threshold trips at t* - threshold^2 / k: the trips of 1e-3 and 1e-6 differ by
    (1e-3^2 - 1e-6^2) / k (here 2.83e-9 s; the next order is relative O(mu) = O(1e-3), measured
    5.1e-4, allowed 5e-3), with k = -2 mu^2 m_dot / m at the 1e-3 trip (m = det(R1)/H, m_dot
    along the closed loop's field; the normalisation of mu cancels). Thresholds 1e-9 and 1e-12
    would trip 3e-21 s and 3e-27 s before t*, below the spacing of t (1e-19 s at t = 7.8e-4 s):
    those runs end where DOP853's step collapses, at t* (measured within 5e-18 s of it, allowed
    5 % of the 1e-6 trip's 2.8e-15 s), with the reason the guard or the integrator gives there.
    """
    psi1_0 = space_singular_psi1() + 0.3
    over = [f"initial.psi1={psi1_0}", "initial.psi2=0.5*pi"]
    runs = {
        th: simulate_reduced(
            load_config("space_robot", [*over, f"simulation.singular_threshold={th}"])
        )
        for th in (1e-3, 1e-6, 1e-9, 1e-12)
    }
    for th in (1e-3, 1e-6):
        # located to the spacing of t (1.1e-19 s), which moves mu by k / (2 mu) 1.1e-19, 1.9e-5
        # of 1e-6 (measured 4e-6; up to 1.9e-5 under tests/rounding_noise.py)
        assert runs[th].reason == "singular_P2"
        assert runs[th].events[-1]["normalised_margin"] == pytest.approx(th, rel=1e-4)
    t3, t6 = runs[1e-3].t[-1], runs[1e-6].t[-1]
    assert t3 < t6 < t3 + 1e-6
    ctl, _ = build(load_config("space_robot", over))
    q3 = runs[1e-3].q[-1]
    f = reduced_plant.closed_loop_rhs(ctl, Segment(Stage.STAGE1, 4.0), ctl.system)(0.0, q3)
    h = 1e-12  # [s], 3e-4 of the 2.8e-9 s left to t*: h = 1e-10 .. 1e-13 agree on k to 3e-8
    m_dot = (float(ctl.p2_margin(q3 + h * f)) - float(ctl.p2_margin(q3 - h * f))) / (2 * h)
    k = -2 * 1e-3**2 * m_dot / float(ctl.p2_margin(q3))  # d(mu^2)/dt -> -k, k > 0
    assert k > 0
    assert t6 - t3 == pytest.approx((1e-3**2 - 1e-6**2) / k, rel=5e-3)
    t_star = t6 + 1e-6**2 / k
    for th in (1e-9, 1e-12):
        res = runs[th]
        assert res.status == "failed" and res.reason in ("integration_failed", "singular_P2")
        assert abs(res.t[-1] - t_star) < 0.05 * 1e-6**2 / k, res.message
        assert np.all(np.isfinite(res.q)) and np.all(np.isfinite(res.u))


def test_without_the_guard_the_integrator_dies_at_the_singularity():
    psi1_0 = space_singular_psi1() + 0.3
    cfg = load_config(
        "space_robot",
        [f"initial.psi1={psi1_0}", "initial.psi2=0.5*pi", "simulation.singular_threshold=1e-15"],
    )
    res = simulate_reduced(cfg)
    assert res.status == "failed" and res.reason in (
        "integration_failed",
        "non_finite",
        "singular_P2",
    )
    assert np.max(np.abs(res.u[:, 1])) > 1e7  # rad/s: what the guard spares the user


def test_a_start_on_the_singular_curve_fails_at_t0():
    psi1_star = space_singular_psi1()
    cfg = load_config("space_robot", [f"initial.psi1={psi1_star}", "initial.psi2=0.5*pi"])
    res = simulate_reduced(cfg)
    assert res.status == "failed" and res.reason == "singular_P2"
    assert "stage 1 starts on a P2 singular curve at t = 0 s" in res.message
    assert len(res.t) == 1 and res.t[0] == 0.0


def test_drift_of_the_zero_dynamics_onto_a_curve_is_reported_as_such():
    cfg = load_config("space_robot", ["initial.psi1=-0.1*pi", "initial.psi2=0.9*pi"])
    res = simulate_reduced(cfg)
    assert res.reason == "singular_P2"
    assert res.events[-1]["start_side"] == res.events[-1]["target_side"]
    assert "carried it onto a D = 0 curve" in res.message


def test_hopping_robot_that_violates_h1_gt_h2_hits_P2():
    """r = 5 gives h2 > h1 (eq. 47 violated): D = 0 at cos psi = -h1/h2 (psi* = 2.364 at l = 0)."""
    cfg = load_config("hopping_robot", ["params.r=5", "initial.psi=3.0"])
    h1, h2 = build(cfg)[0].system.h1_h2(0.0)
    assert h2 > h1
    assert math.acos(-h1 / h2) == pytest.approx(2.3643, abs=1e-4)
    res = simulate_reduced(cfg)
    assert res.reason == "singular_P2"
    assert res.events[-1]["start_side"] != res.events[-1]["target_side"]


@pytest.mark.parametrize("psi0", [-3.0, -2.0, -1.0, 1.0, 2.0, 3.0])
def test_hopping_robot_with_h1_gt_h2_never_hits_P2(psi0):
    """The paper's remedy for P2 (eq. 47): the Fig. 3 robot (h1 > h2) from any waist angle."""
    cfg = load_config("hopping_robot", [f"initial.psi={psi0}"])
    h1, h2 = build(cfg)[0].system.h1_h2(0.0)
    assert h1 > h2
    res = simulate_reduced(cfg)
    assert res.status in COMPLETED, res.message


# ---- non-finite values -------------------------------------------------------------------------
def test_a_nan_in_the_loop_fails_with_the_trajectory_up_to_it(monkeypatch):
    orig = reduced_plant.closed_loop_rhs

    def poisoned(ctl, seg, system, L=0.0):
        f = orig(ctl, seg, system, L)
        return lambda t, q: f(t, q) * (np.nan if t > 0.3 else 1.0)

    monkeypatch.setattr(reduced_plant, "closed_loop_rhs", poisoned)
    res = simulate_reduced(load_config("space_robot"))
    assert res.status == "failed" and res.reason == "non_finite"
    assert 0.25 < res.t[-1] <= 0.3 + 1e-9
    assert np.all(np.isfinite(res.q))
    assert "t = " in res.message


def _started(cfg, model="reduced", **runs):
    """A supervisor of runs of cfg, started at t = 0."""
    sup = Supervisor(make_runs(cfg, **runs), guard_limits(cfg, model))
    sup.start(0.0, sup.runs.q0)
    return sup


def _check(sup, t, q, u=None):
    """One supervised instant at states q with the law's inputs (or the given ones)."""
    q = np.array(q, float)
    u_law, det = sup.inputs(q)
    sup.check(np.full(sup.B, t), q, u_law if u is None else np.array(u, float), det)


def test_guard_check_reports_nan_state_and_input_run_by_run():
    cfg = load_config("space_robot")
    q0 = np.array(cfg.q0())
    sup = _started(cfg, q0=np.tile(q0, (3, 1)))
    assert sup.active.all()
    _check(sup, 0.1, [[np.nan, 1.0, 0.0], q0, q0], [[0.0, 0.0], [np.inf, 0.0], [1.0, 1.0]])
    assert sup.reason == ["non_finite", "non_finite", None]
    assert "state" in sup.trips[0].message and "input" in sup.trips[1].message
    assert sup.active.tolist() == [False, False, True]
    assert sup.events[0][0]["kind"] == "failure" and sup.events[0][0]["t"] == 0.1


def test_guard_is_silent_after_convergence_and_in_stage_2():
    cfg = load_config("space_robot")
    ctl, _ = build(cfg)
    # three runs; the last switches to stage 2 at 0.01 s
    sup = _started(cfg, schedules=[{"Ts": 0.5}, {"Ts": 0.5}, {"Ts": 0.01}])
    q = np.tile(cfg.q0(), (3, 1))
    sup.update(np.full(3, 0.02), q)
    assert sup.stage.tolist() == [1, 1, 2]
    near = ctl.system.qr + np.array([1e-9, 0, 0])
    on_curve = [space_singular_psi1(), 0.5 * PI, 0.0]
    _check(sup, 0.02, [near, on_curve, on_curve])
    # converged (stage 1) and R2 = I (stage 2): silent; before convergence on D = 0: P2
    assert sup.reason[0] is None and sup.reason[2] is None
    assert sup.reason[1] == "singular_P2" and "D = " in sup.trips[1].message


# ---- saturation -------------------------------------------------------------------------------
def test_saturation_is_counted_against_u_max():
    cfg = load_config("space_robot", ["mujoco.u_max=20"])
    sup = _started(cfg)
    q = np.array([cfg.q0()])
    for t, u in zip([0.0, 0.1, 0.2, 0.3], [[1, 25], [-21, 0], [0, 0], [30, -40]], strict=True):
        _check(sup, t, q, [u])
    s = sup.guard_summary(0)["saturation"]
    assert s["saturated_instants"] == 3 and s["instants"] == 4
    assert s["per_input"] == {"psi1_dot": 2, "psi2_dot": 2}
    assert s["first_time"] == 0.0 and s["last_time"] == 0.3
    assert s["peak_command"] == {"psi1_dot": 30.0, "psi2_dot": 40.0}


def test_saturation_of_many_runs_at_once_equals_one_run_at_a_time():
    """Five runs at one instant count what one run counts over five instants; a non-finite
    input is a failure, not a saturated instant."""
    cfg = load_config("space_robot", ["mujoco.u_max=20"])
    u = [[1, 25], [-21, 0], [0, 0], [30, -40], [np.nan, 50]]
    many = _started(cfg, q0=np.tile(cfg.q0(), (5, 1)))
    _check(many, 0.1, np.tile(cfg.q0(), (5, 1)), u)
    one = _started(cfg)
    for k, ui in enumerate(u):
        _check(one, 0.1 * k, [cfg.q0()], [ui])
    assert int(many.n_saturated.sum()) == int(one.n_saturated[0]) == 3
    assert many.saturated_per_input.sum(axis=0).tolist() == one.saturated_per_input[0].tolist()
    assert many.reason[4] == one.reason[0] == "non_finite"


def test_the_space_robot_start_would_saturate_a_20_rad_s_servo():
    """The paper's start commands psi2_dot = 65.7 rad/s: beyond u_max = 20 for t < 0.03 s."""
    res = simulate_reduced(load_config("space_robot", ["mujoco.u_max=20"]))
    s = res.info["guards"]["saturation"]
    assert s["saturated_instants"] > 0 and s["per_input"]["psi1_dot"] == 0
    assert s["first_time"] == 0.0 and s["last_time"] < 0.05
    assert s["peak_command"]["psi2_dot"] == pytest.approx(65.69, abs=0.01)


# ---- MuJoCo warnings -------------------------------------------------------------------------
@pytest.mark.parametrize("B", [0, 2])
def test_a_mujoco_warning_stops_the_run_once_with_its_name(B):
    """On MjData (B = 0: one run) and on mujoco.batch (2 runs, only the second disturbed)."""
    cfg = load_config("space_robot")
    runs = {} if B == 0 else {"q0": np.tile(cfg.q0(), (B, 1))}
    sup = _started(cfg, "mujoco", **runs)
    plant = mujoco_plant(cfg, mujoco_timing(cfg), B=B)
    plant.reset(sup)
    plant.step(sup)
    assert sup.active.all()
    bad = sup.B - 1
    plant.backend.qvel[bad, 0] = 1e12  # beyond mjMAXVAL: MuJoCo warns and resets
    _, q_before = plant.state()
    plant.step(sup)
    trip = sup.trips[bad]
    assert trip is not None and trip.reason == "mujoco_warning"
    assert "mjWARN_BADQVEL" in trip.message and "t = 0.002 s" in trip.message
    # the trip is where the step started, not MuJoCo's reset state
    assert trip.t == 0.001 and "State at t = 0.001 s" in trip.message
    np.testing.assert_array_equal(trip.q, q_before[bad])
    assert not np.array_equal(plant.state()[1][bad], q_before[bad])
    assert sup.active.tolist() == [True] * (sup.B - 1) + [False]
    plant.step(sup)
    assert len(sup.events[bad]) == 1  # reported once


# ---- departure (H(q0) = 0) -------------------------------------------------------------------
def test_departure_moves_H_off_the_constraint_with_N_held():
    cfg = load_config("chained_form", ["initial.q2=2.0", "schedule.depart=true"])
    res = simulate_reduced(cfg)
    assert res.status in COMPLETED
    lam1 = cfg.gains["lambda1"]
    dep = res.stage == 0
    assert dep.any() and res.stage[0] == 0
    # H_dot = -lambda1 (H - H_ref) from H = 0 reaches 0.9 H_ref after ln(10)/lambda1
    # (to the ODE's accuracy: rtol 1e-10 on H ~ 0.2 gives event times good to ~1e-8 s)
    assert res.switch_times[0] == pytest.approx(math.log(10) / lam1, abs=1e-8)
    assert abs(res.H[dep][-1]) == pytest.approx(0.9 * 0.2, rel=1e-9)
    assert np.ptp(res.N[dep]) < 1e-12  # q1 held
    assert res.switch_times[1] - res.switch_times[0] == pytest.approx(cfg.schedule["Ts"])
    assert abs(res.final_error()["q3"]) < 1e-2


def test_departure_keeps_the_hopping_leg_length_non_negative():
    cfg = load_config("hopping_robot", ["initial.l=0", "schedule.depart=true", "simulation.T=10"])
    res = simulate_reduced(cfg)
    assert res.status in COMPLETED and res.info["departure_H_ref"] == 0.2
    assert res.coord("l").min() >= -1e-9


# ---- the same guard in the MuJoCo simulator -------------------------------------------------
def test_mujoco_run_beyond_a_D0_curve_fails_singular_P2_with_its_trajectory():
    from vcc_mj.simulation import simulate_mujoco

    cfg = load_config(
        "space_robot", ["initial.psi1=0.3*pi", "initial.psi2=0.5*pi", "simulation.T=1"]
    )
    res = simulate_mujoco(cfg)
    assert res.status == "failed" and res.reason == "singular_P2", res.message
    assert res.events[-1]["start_side"] != res.events[-1]["target_side"]
    # the reduced model trips at 0.01745 s; MuJoCo checks at 1 kHz with clamped servos
    assert 0.01 < res.t[-1] < 0.05 and len(res.t) > 2
    assert np.all(np.isfinite(res.q))


def test_paper_mujoco_runs_move_well_within_the_jump_limit():
    """The instability check allows 2 u_max; the paper's MuJoCo runs peak at 0.66 u_max."""
    from vcc_mj.simulation import simulate_mujoco

    res = simulate_mujoco(load_config("space_robot", ["simulation.T=0.6"]))
    assert res.status in COMPLETED, res.message
    u_max = res.info["guards"]["saturation"]["u_max"]
    peak = max(np.max(np.abs(res.extra[f"qdot_{c}"])) for c in ("psi1", "psi2"))
    assert peak < 0.7 * u_max


def test_an_unstable_mujoco_run_is_not_mistaken_for_P2():
    """Euler with a 1 ms step and kv = 1e6 diverges; the joints jump far beyond the servo range."""
    from vcc_mj.simulation import simulate_mujoco

    cfg = load_config(
        "space_robot",
        ["simulation.T=0.6", "mujoco.kv=1e6", "mujoco.timestep=0.001", "mujoco.integrator=Euler"],
    )
    res = simulate_mujoco(cfg)
    assert res.status == "failed" and res.reason == "unstable", res.message
    assert "mujoco.timestep" in res.message and res.t[-1] < 0.01
