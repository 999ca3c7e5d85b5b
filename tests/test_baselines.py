"""The baselines of the literature (vcc_mj.core.baselines): their formulas checked against
integrating the reduced models, their closed loops on the same plants and speed bound as VCC."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from vcc_mj.config import load_config
from vcc_mj.core.baselines import (
    Ellipse,
    JointPathController,
    PathSegment,
    chained_form_period,
    curvature,
    ellipse_area,
    plan_rectangle,
    plan_sinusoid,
    rectangle_holonomy,
)
from vcc_mj.core.stages import Stage
from vcc_mj.errors import ConfigError
from vcc_mj.scenario import make_runs, make_system
from vcc_mj.simulation import simulate_batch_mujoco, simulate_batch_reduced

TIGHT = {"rtol": 1e-11, "atol": 1e-13}


def _system(name: str):
    return make_system(load_config(name))


def _sinusoid_period(system, q0, a: float, b: float, omega: float) -> np.ndarray:
    """q after one period of u1 = a sin(omega t), u2 = b cos(omega t) on the reduced model."""

    def f(t, q):
        return system.B(q) @ np.array([a * math.sin(omega * t), b * math.cos(omega * t)])

    sol = solve_ivp(f, (0.0, 2 * math.pi / omega), q0, method="DOP853", **TIGHT)
    return sol.y[:, -1]


# ---- Murray-Sastry: one period of sinusoids --------------------------------------------------
@pytest.mark.parametrize(
    ("a", "b", "omega", "q0"),
    [(1.0, 1.0, 1.0, (0, 0, 0)), (2.0, -0.5, 3.0, (0.3, -1.2, 0.7)), (-1.5, 2.0, 0.5, (1, 2, 3))],
)
def test_chained_form_period_is_pi_a_b_over_omega_squared(a, b, omega, q0):
    """u1 = a sin wt, u2 = b cos wt on q3_dot = q2 u1: q1, q2 return and q3 moves by
    pi a b / w^2 (sign and factor as integrated, from any start)."""
    s = _system("chained_form")
    q = _sinusoid_period(s, np.array(q0, float), a, b, omega)
    assert q[:2] == pytest.approx(q0[:2], abs=1e-9)
    dq3 = q[2] - q0[2]
    assert dq3 == pytest.approx(math.pi * a * b / omega**2, rel=1e-8)
    assert chained_form_period(a, b, omega) == pytest.approx(dq3, rel=1e-8)


def test_sinusoid_plan_is_exact_on_the_chained_form():
    """kappa = -1 everywhere: the first-order estimate is the exact pi a b / w^2, and the
    planned period, integrated, changes q3 by the error asked for."""
    s = _system("chained_form")
    assert float(curvature(s, 0.7, -1.3)) == pytest.approx(-1.0, abs=1e-8)
    for err in (0.8, -0.3):
        p = plan_sinusoid(s, (2.0, 2.0), err, size1=2.0, size2=2.0, u_limit=5.0, bounds={})
        a, b = p.amplitudes
        assert p.predicted == pytest.approx(chained_form_period(a, b, p.omega), rel=1e-12)
        assert p.predicted == pytest.approx(err, rel=1e-8)
        assert p.omega == pytest.approx(5.0 / 2.0)  # the full loop's, at the bound
        assert max(abs(a), abs(b)) < 5.0
        q = _sinusoid_period(s, np.array([2.0, 2.0, 0.0]), a, b, p.omega)
        assert q[2] == pytest.approx(err, rel=1e-7)


@pytest.mark.parametrize("name", ["hopping_robot_converged", "space_robot_converged"])
def test_first_order_estimate_of_a_small_period_on_the_robots(name):
    """On the robots kappa varies: the estimate kappa(centre) x area is first order. For a small
    ellipse it is within 1 % of the integrated period, for one ten times larger not as close
    (the error grows with the size: what the outer loop re-plans away)."""
    s = _system(name)
    qr = s.qr
    rel = []
    for scale in (0.02, 0.2):
        a1, a2, omega = scale, -2 * scale, 1.0
        q0 = np.array([qr[0], qr[1], 0.0])
        q = _sinusoid_period(s, q0, omega * a1, omega * a2, omega)
        est = float(curvature(s, qr[0] + a1, qr[1])) * float(ellipse_area(a1, a2))
        rel.append(abs(est / q[2] - 1.0))
    assert rel[0] < 1e-2
    assert rel[1] > 5 * rel[0]


def test_the_ellipse_law_follows_the_sinusoids():
    """The state-feedback form of the sinusoids (phase read off the joints) on the hopping
    robot's reduced model: the joints follow phi_r + (a1 (1 - cos wt), a2 sin wt) to 1e-8."""
    s = _system("hopping_robot_converged")
    a1, a2, omega = 0.3, 0.6, 4.0
    path = Ellipse(a1, 0.0, a1, a2, omega)  # centre (a1, 0): starts at the target (0, 0)
    ctl = JointPathController(s, gain=20.0, u_limit=10.0)
    seg = PathSegment(Stage.SINUSOID, 10.0, None, path=path)
    ts = np.linspace(0.0, 2 * math.pi / omega, 9)
    sol = solve_ivp(
        lambda t, q: s.B(q) @ ctl.command(q, seg)[0],
        (0.0, ts[-1]),
        np.array([0.0, 0.0, 1.0]),
        t_eval=ts,
        method="DOP853",
        **TIGHT,
    )
    assert sol.y[0] == pytest.approx(a1 * (1 - np.cos(omega * ts)), abs=1e-8)
    assert sol.y[1] == pytest.approx(a2 * np.sin(omega * ts), abs=1e-8)


# ---- Reyhanoglu-McClamroch: holonomy of a closed loop -------------------------------------------
def _rectangle_by_integration(system, corner, h1: float, h2: float) -> float:
    """theta change of the reduced model driven around the rectangle leg by leg."""
    q = np.array([corner[0], corner[1], 0.0])
    for d in ((h1, 0.0), (0.0, h2), (-h1, 0.0), (0.0, -h2)):
        u = np.array(d)
        q = solve_ivp(lambda t, x, u=u: system.B(x) @ u, (0, 1), q, method="DOP853", **TIGHT).y[
            :, -1
        ]
    assert q[:2] == pytest.approx(corner, abs=1e-12)
    return float(q[2])


@pytest.mark.parametrize("name", ["hopping_robot_converged", "space_robot_converged"])
@pytest.mark.parametrize(("h1", "h2"), [(0.4, 1.2), (-0.5, 0.7), (0.3, -2.0)])
def test_area_integral_of_the_curvature_is_the_loops_body_rotation(name, h1, h2):
    """Green's theorem with this sign convention: iint kappa dA over the rectangle, oriented as
    the loop runs, equals integrating theta_dot = J . phi_dot around it (1e-8 relative)."""
    s = _system(name)
    corner = (float(s.qr[0]) + (0.5 if name.startswith("hopping") else 0.0), float(s.qr[1]))
    if name.startswith("hopping") and h1 < 0:
        corner = (corner[0] + 0.5, corner[1])  # keep the leg l >= 0
    by_area = float(rectangle_holonomy(s, corner, h1, h2))
    by_ode = _rectangle_by_integration(s, corner, h1, h2)
    assert by_area == pytest.approx(by_ode, rel=1e-8)
    assert abs(by_ode) > 1e-3  # a loop that turns the body: the test can fail


def test_rectangle_plan_hits_the_error_on_the_model_and_keeps_the_leg_extended():
    """The hopping robot's leg starts at l_r = 0: the plan's loop only extends it (h1 > 0), and
    its integrated holonomy is the error asked for."""
    s = _system("hopping_robot_converged")
    corner = (float(s.qr[0]), float(s.qr[1]))
    p = plan_rectangle(s, corner, -0.05, size1=1.0, size2=2.0, bounds={"hopping_robot": {"l": 0}})
    assert p.h1 > 0
    assert _rectangle_by_integration(s, corner, p.h1, p.h2) == pytest.approx(-0.05, rel=1e-8)


# ---- the config and the closed loop ---------------------------------------------------------
def test_controller_kind_defaults_to_vcc_and_names_its_choices():
    assert load_config("space_robot_converged").controller["kind"] == "vcc"
    with pytest.raises(ConfigError, match=r"controller\.kind.*vcc, sinusoids, holonomy_loops"):
        load_config("space_robot_converged", ["controller.kind=bang_bang"])


def test_a_baseline_needs_the_speed_bound():
    cfg = load_config("chained_form", ["controller.kind=sinusoids"])
    with pytest.raises(ConfigError, match=r"schedule\.u_limit") as exc:
        make_runs(cfg)
    assert "schedule.u_limit" in exc.value.fields


@pytest.mark.parametrize("kind", ["sinusoids", "holonomy_loops"])
def test_baselines_reach_the_chained_form_target_within_the_bound(kind):
    """Two starts on the reduced model (RK4 batch): joints and q3 within 1e-3, no input above
    u_limit, the loops planned from the measured state."""
    cfg = load_config(
        "chained_form", [f"controller.kind={kind}", "schedule.u_limit=5", "simulation.T=12"]
    )
    q0 = np.array([[0.0, 0.0, -1.0], [3.0, 1.0, 4.0]])
    res = simulate_batch_reduced(cfg, q0=q0, dt=4e-3, stop_when_converged=(1e-3, 1e-3))
    assert [str(s) for s in res.status] == ["converged", "converged"], res.reason
    assert np.max(res.peak_u) <= 5.0 * (1 + 1e-12)
    assert np.all(res.converged_time < 12.0)


def test_a_baseline_single_mujoco_run_and_a_batch_of_two_agree():
    """The same loop on MjData and on mujoco.batch: bit-identical final states, the same
    status, for a baseline whose runs have their own segments (0.5 s of the space robot: the
    steer to the target, 0.2 s, and the first leg of a loop)."""
    from vcc_mj.simulation import simulate_mujoco

    cfg = load_config(
        "space_robot_converged", ["controller.kind=holonomy_loops", "simulation.T=0.5"]
    )
    ref = simulate_mujoco(cfg)
    res = simulate_batch_mujoco(cfg, q0=np.tile(cfg.q0(), (2, 1)), nthread=1)
    np.testing.assert_array_equal(res.q_final, np.tile(ref.q[-1], (2, 1)))
    assert list(res.status) == [ref.status] * 2 == ["not_converged"] * 2
    assert set(ref.stage.tolist()) == {int(Stage.STEER)}


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["sinusoids", "holonomy_loops"])
@pytest.mark.parametrize("name", ["hopping_robot_converged", "space_robot_converged"])
def test_baselines_reach_the_target_from_the_papers_start_in_mujoco(name, kind):
    """What the baselines must show: from the paper's start, MuJoCo, simulation.T = 40 s, the body
    angle ends within 1e-3 rad, every joint within 1e-3, the joints within 1 % of u_limit."""
    cfg = load_config(name, [f"controller.kind={kind}", "simulation.T=40"])
    res = simulate_batch_mujoco(cfg, q0=np.array([cfg.q0()]))
    assert str(res.status[0]) == "converged", res.reason[0]
    assert res.theta_error[0] <= 1e-3
    assert res.extra["peak_joint_speed"][0] <= 1.01 * cfg.schedule["u_limit"]


def test_effort_recorder_on_a_straight_steer():
    """The chained form's paper start needs no loop (the straight line from (0, 0) to (2, 2)
    gives q3 = int q2 dq1 = 2, the target; the line ends 1e-4 short, 4e-4 off in q3, inside
    controller.theta_tol = 1e-3): the joint path is 2 sqrt 2 long, and the input
    energy is the cruise at 5 in both inputs until the error is 5 / gain = 0.25 (50 x 0.35 s)
    plus the exponential tail (2 gain^2 0.25^2 / (2 gain) = 1.25)."""
    from vcc_mj.sim.effort import EffortRecorder

    cfg = load_config(
        "chained_form",
        [
            "controller.kind=holonomy_loops",
            "controller.theta_tol=1e-3",
            "schedule.u_limit=5",
            "simulation.T=1.5",
            "schedule.Ts=1",  # unused by a baseline, but the config checks Ts <= T
        ],
    )
    rec = EffortRecorder(1, 1e-3, 1e-3)
    res = simulate_batch_reduced(cfg, dt=1e-3, recorder=rec)
    assert str(res.status[0]) == "converged"
    assert rec.path_length[0] == pytest.approx(2 * math.sqrt(2), rel=1e-6)
    assert rec.energy[0] == pytest.approx(50 * 0.35 + 1.25, rel=1e-2)
    gain = cfg.controller["gain"]
    # on the line q3 = s^2 / 2, so q3 is off by 2 e where the joints are off by e: the body
    # coordinate enters its 1e-3 last, at e = 5e-4 -- cruise 0.35 s, then 0.25 exp(-gain t)
    assert rec.time_to_converge[0] == pytest.approx(0.35 + math.log(500) / gain, abs=3e-3)


@pytest.mark.slow
def test_compare_script_writes_the_document_from_its_own_run(tmp_path):
    """vcc-mj study compare --quick: the document, its JSON and the figures, and every
    paper-start status in the document is the one in the JSON of the same run."""
    import json
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    doc, out = tmp_path / "comparison.md", tmp_path / "comparison"
    subprocess.run(
        [
            sys.executable,
            "-m",
            "vcc_mj",
            "study",
            "compare",
            "--quick",
            "--doc",
            str(doc),
            "--out",
            str(out),
        ],
        cwd=root,
        check=True,
    )
    text = doc.read_text()
    data = json.loads((out / "comparison.json").read_text())
    for robot in ("chained_form", "hopping_robot", "space_robot"):
        assert (out / f"theta_{robot}.png").stat().st_size > 0
        assert (out / f"joints_{robot}.png").stat().st_size > 0
        for label, s in data[robot]["paper_start"].items():
            status = next(iter(s["statuses"]))
            assert f"| {label} | {status} |" in text


def test_vcc_mj_check_of_a_baseline_reports_vccs_design_without_its_warnings():
    """diagnose() (vcc-mj check, run) of a baseline config: VCC's margins at the same start, no
    VCC warning -- a start across the P2 curves is refused by VCC, not by the baselines."""
    from vcc_mj.diagnosis import diagnose

    across = ["initial.psi1=0.3*pi", "initial.psi2=0.5*pi"]  # beyond a D = 0 curve
    vcc = diagnose(load_config("space_robot_converged", across))
    base = diagnose(load_config("space_robot_converged", [*across, "controller.kind=sinusoids"]))
    assert any("singular curve" in w for w in vcc.warnings)
    assert base.warnings == []
    assert base.margin_start == vcc.margin_start
