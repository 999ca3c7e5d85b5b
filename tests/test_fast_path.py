"""The single-state and single-run fast paths give the numbers of the batch (array) path.

A single run's closed loop evaluates the reduced models and the VCC law on one state as plain
Python floats (:func:`vcc_mj.core.systems.base.coords`), the supervisor checks one run on floats
(``Supervisor._check_one``) and the MuJoCo plant folds one run's read-outs on floats
(``MujocoPlant._measure_one``). Each is the same formula as the array code, evaluated on other
types: held here equal to the batch path to 1e-12 relative (they are measured bit-identical), on
random states of every system in every stage, with and without ``u_limit``, and the supervisor
of one run equal to that of three copies of it.
"""

from __future__ import annotations

import dataclasses
import pickle

import numpy as np
import pytest

from vcc_mj.config import load_config
from vcc_mj.core.control import Gains, VCCController
from vcc_mj.core.first_integral import ClosedForm, closed_form_integral
from vcc_mj.core.systems.base import coords
from vcc_mj.scenario import guard_limits, make_runs, make_system
from vcc_mj.sim.loop import run
from vcc_mj.sim.plants.reduced import RK4Plant
from vcc_mj.sim.supervisor import Supervisor
from vcc_mj.simulation import mujoco_plant, mujoco_timing

RTOL = 1e-12
SYSTEMS = ("chained_form", "hopping_robot", "hopping_robot_literal", "space_robot")
STAGES = (0, 1, 2)
U_LIMITS = (None, 0.3, 3.0)  # 0.3 limits almost every state, 3.0 some of them


def _close(one, batch, what=""):
    np.testing.assert_allclose(
        np.asarray(one, float), np.asarray(batch, float), rtol=RTOL, atol=0, err_msg=what
    )


def _states(s, rng, n=150):
    """Random states, some next to the target, some on the constraint H = 0 (det = 0 there:
    the law's NaN and inf), one exactly at the target."""
    q = rng.uniform(-4.0, 4.0, (n, 3))
    q[:10] = s.qr + rng.normal(0.0, 1e-7, (10, 3))
    q[10] = s.qr
    i = s.coordinates.index(s.constrained)
    q[11:15, i] = s.qr[i]
    return q


@pytest.fixture(params=SYSTEMS)
def name(request):
    return request.param


def test_one_finite_state_is_evaluated_on_floats():
    q = np.array([0.1, -0.2, 0.3])
    assert all(type(v) is float for v in coords(q))
    assert all(isinstance(v, np.ndarray) for v in coords(q[None]))
    for bad in (np.nan, np.inf, 1e301):  # numpy's semantics (NaN, inf) for these
        assert not any(type(v) is float for v in coords(np.array([0.1, bad, 0.3])))


@pytest.mark.parametrize("stage", STAGES)
@pytest.mark.parametrize("u_limit", U_LIMITS)
def test_vcc_input_of_one_state_equals_the_batch(name, stage, u_limit, rng):
    cfg = load_config(name)
    ctl = VCCController(make_system(cfg), Gains.from_dict(cfg.gains), u_limit=u_limit)
    q = _states(ctl.system, rng)
    for kw in ({}, {"lambda2": 7.0, "H_ref": 0.05}):
        u, det = ctl.input(q, stage, **kw)
        assert u.shape == (len(q), 2) and det.shape == (len(q),)
        for i, qi in enumerate(q):
            ui, di = ctl.input(qi, stage, **kw)
            assert ui.shape == (2,) and np.ndim(di) == 0
            _close(ui, u[i], f"u at {qi}")
            _close(di, det[i], f"det at {qi}")
    if u_limit is not None and stage != 1:
        assert np.nanmax(np.abs(u)) <= u_limit * (1 + 1e-12)


def test_system_formulas_of_one_state_equal_the_batch(name, rng):
    cfg = load_config(name)
    ctl = VCCController(make_system(cfg), Gains.from_dict(cfg.gains))
    s = ctl.system
    q = _states(s, rng)
    methods = ["A", "B", "H", "F", "N", "dH", "dF", "dN"]
    methods += [m for m in ("abc", "D") if hasattr(s, m)]
    for m in methods:
        batch = getattr(s, m)(q)
        for i, qi in enumerate(q):
            one = getattr(s, m)(qi)
            if m == "abc":
                for a, b in zip(one, batch, strict=True):
                    _close(a, b[i], f"{m} at {qi}")
            else:
                _close(one, batch[i], f"{m} at {qi}")
    for m in ("R1", "R2", "p2_margin"):
        batch = getattr(ctl, m)(q)
        for i, qi in enumerate(q):
            _close(getattr(ctl, m)(qi), batch[i], f"{m} at {qi}")
    _, det = ctl.input(q, 1)
    for i, qi in enumerate(q):
        _close(ctl.p2_margin_from_det(qi, det[i]), ctl.p2_margin_from_det(q, det)[i])


def test_non_finite_and_huge_states_keep_numpys_semantics(name):
    cfg = load_config(name)
    ctl = VCCController(make_system(cfg), Gains.from_dict(cfg.gains), u_limit=1.0)
    q = np.tile(np.asarray(cfg.q0(), float), (6, 1))
    q[0, 0], q[1, 1], q[2, 2], q[3, 1], q[4, 0], q[5, 1] = np.nan, np.inf, -np.inf, 1e301, 0, -3
    with np.errstate(all="ignore"):
        for stage in STAGES:
            u, det = ctl.input(q, stage)
            for i, qi in enumerate(q):
                ui, di = ctl.input(qi, stage)
                np.testing.assert_array_equal(ui, u[i])  # NaN where NaN, inf where inf
                np.testing.assert_array_equal(di, det[i])


@pytest.mark.parametrize(
    "params",
    [(3.0, 2.0, 1.0, 1.0), (5.0, -4.5, 2.0, -1.0), (2.0, 1e-9, 0.7, 0.3), (1.0, 0.0, 0.5, 0.2)],
)
def test_closed_form_of_a_float_equals_the_array(params):
    """Both branches of eq. (40): the split and the small-beta series."""
    xs = np.linspace(-20.0, 20.0, 401)
    g = closed_form_integral(xs, *params)
    cf = ClosedForm(*params)
    _close(cf(xs), g)
    for x, gx in zip(xs.tolist(), g, strict=True):
        assert type(cf(x)) is float
        _close(cf(x), gx, f"x = {x}")


def test_per_run_parameters_equal_one_run_at_a_time(rng):
    """The batch's array-valued system (a parameter sweep) on a batch of states equals each
    run's own scalar system on its one state."""
    cfg = load_config("hopping_robot")
    runs = make_runs(cfg, params={"r": [0.5, 1.0, 1.5]}, gains={"lambda2": [3.0, 4.0, 5.0]})
    q = np.array(cfg.q0()) + rng.normal(0.0, 0.3, (3, 3))
    for stage in STAGES:
        u, det = runs.controller.input(q, stage)
        for i, c in enumerate(runs.controllers):
            ui, di = c.input(q[i], stage)
            _close(ui, u[i])
            _close(di, det[i])


# ---- the supervisor of one run and of three copies of it ----------------------------------------
_PER_RUN = (
    "active",
    "stage",
    "t_end",
    "holding",
    "ev_prev",
    "stage1_timed_out",
    "peak_u",
    "n_checked",
    "n_saturated",
    "saturated_per_input",
    "first_saturation",
    "last_saturation",
    "min_margin",
    "t_min_margin",
    "N_excursion",
    "N_start",
    "switch_time",
    "H_switch",
    "F_switch",
    "N_switch",
    "converged_time",
    "_last_t",
    "_last_q",
    "_side",
    "_scale",
    "joint_path",
    "_path_q",
)


def _assert_same_runs(one: Supervisor, three: Supervisor) -> None:
    """Run 0 of ``one`` is each run of ``three``: every per-run array, trip, event, outcome."""
    assert one.B == 1 and three.B == 3
    for attr in _PER_RUN:
        a, b = getattr(one, attr), getattr(three, attr)
        for j in range(3):
            np.testing.assert_array_equal(a[0], b[j], err_msg=attr)
    for j in range(3):
        assert one.outcome(0) == three.outcome(j)
        assert one.switch_times[0] == three.switch_times[j]
        assert [s.stage for s in (one.segments[0], three.segments[j])] == [
            one.segments[0].stage
        ] * 2
        assert len(one.events[0]) == len(three.events[j])
        if one.trips[0] is not None:
            assert one.trips[0].message == three.trips[j].message
            assert one.trips[0].t == three.trips[j].t


def _pair(cfg, q0, limits=None):
    sups = []
    for B in (1, 3):
        runs = make_runs(cfg, q0=np.tile(np.asarray(q0, float), (B, 1)))
        sup = Supervisor(runs, limits or guard_limits(cfg, "mujoco"))
        sup.start(0.0, runs.q0)
        sups.append(sup)
    return sups


def _instant(sups, t, q, u=None, scalar_t=False):
    """One supervised instant of every supervisor at state q (each run the same)."""
    for sup in sups:
        Q = np.tile(np.asarray(q, float), (sup.B, 1))
        T = float(t) if scalar_t else np.full(sup.B, float(t))
        sup.update(T, Q)
        u_law, det = sup.inputs(Q)
        U = u_law if u is None else np.tile(np.asarray(u, float), (sup.B, 1))
        sup.check(T, Q, U, det)
    _assert_same_runs(*sups)


def _walk(q0, rng, n, step=0.01):
    return np.asarray(q0, float) + np.cumsum(rng.normal(0.0, step, (n, 3)), axis=0)


@pytest.mark.parametrize("name", ["hopping_robot", "space_robot"])
@pytest.mark.parametrize("scalar_t", [False, True])
def test_supervisor_of_one_run_equals_three_copies_on_a_walk(name, scalar_t, rng):
    """Stage 1 (P2 margin, saturation against a small u_max, joint speeds), the switch to
    stage 2 at Ts, stage 2; the fast path handles these instants itself."""
    cfg = load_config(name, ["schedule.Ts=0.02", "mujoco.u_max=0.5"])
    sups = _pair(cfg, cfg.q0())
    for k, q in enumerate(_walk(cfg.q0(), rng, 40, 1e-4)):
        _instant(sups, 1e-3 * (k + 1), q, scalar_t=scalar_t)
    one = sups[0]
    assert one.stage[0] == 2 and one.active[0]
    assert one.n_saturated[0] > 0 and np.isfinite(one.min_margin[0])
    q = np.asarray(cfg.q0(), float)
    u, det = one.inputs(q[None])
    assert one._check_one(np.array([0.05]), q[None], u, det)  # no trip: done on floats


@pytest.mark.parametrize(
    "case",
    ["joint_jump", "nan_state", "inf_input", "diverged", "p2", "converged"],
)
def test_supervisor_of_one_run_equals_three_copies_where_guards_fire(case):
    """An instant at which a guard trips is left to the batch code (trips, messages, the first
    guard in order): the same outcome for one run and for three copies."""
    cfg = load_config("space_robot")
    q0 = np.asarray(cfg.q0(), float)
    limits = guard_limits(cfg, "mujoco")
    if case == "diverged":
        limits = dataclasses.replace(limits, u_cap=1.0)
    if case in ("p2", "converged"):  # a state far from the last one: not a joint jump here
        limits = dataclasses.replace(limits, joint_speed_limit=None)
    sups = _pair(cfg, q0, limits)
    _instant(sups, 0.001, q0)
    q, u = q0.copy(), None
    if case == "joint_jump":
        q[0] += 1.0  # 1 rad in 1 ms
    elif case == "nan_state":
        q[1] = np.nan
    elif case == "inf_input":
        u = [np.inf, 0.0]
    elif case == "p2":  # across the D = 0 curve of Fig. 5 from the paper's start
        ctl = sups[0].controller
        side = np.sign(ctl.p2_margin(q0))
        q[1] = 0.5 * np.pi
        q[0] = next(
            p1
            for p1 in np.linspace(-0.3, 0.2, 51) * np.pi
            if np.sign(ctl.p2_margin([p1, q[1], q[2]])) == -side
        )
    elif case == "converged":  # at the target: stage 1 has converged, the margin is not watched
        q = cfg.qr() + np.array([1e-9, 0.0, 0.0])
    if u is not None:
        one = sups[0]
        _, det = one.inputs(q[None])
        assert not one._check_one(np.array([0.002]), q[None], np.array([u]), det)
    _instant(sups, 0.002, q, u)
    expected = {
        "joint_jump": "unstable",
        "nan_state": "non_finite",
        "inf_input": "non_finite",
        "diverged": "diverged",
        "p2": "singular_P2",
        "converged": None,
    }[case]
    assert sups[0].reason == [expected]


@pytest.mark.parametrize(
    "name, overrides",
    [
        ("space_robot", ["simulation.T=1"]),
        ("space_robot_converged", ["simulation.T=3"]),
        ("hopping_robot_converged", ["simulation.T=3"]),
        ("chained_form", ["simulation.T=1", "schedule.Ts=0.5"]),
    ],
)
def test_reduced_closed_loop_of_one_run_equals_three_copies(name, overrides):
    """The whole loop on the batch RK4 plant: schedule events (cycles: stage-1 convergence,
    the target, departures), the guards and the final states, bit for bit."""
    cfg = load_config(name, overrides)
    out = []
    for B in (1, 3):
        runs = make_runs(cfg, q0=np.tile(cfg.q0(), (B, 1)))
        sup = Supervisor(runs, guard_limits(cfg, "mujoco" if name != "chained_form" else "reduced"))
        plant = RK4Plant(runs.controller.system, B, runs.T, L0=runs.L0)
        run(plant, sup)
        out.append((sup, plant))
    (one, p1), (three, p3) = out
    _assert_same_runs(one, three)
    np.testing.assert_array_equal(np.tile(p1.q, (3, 1)), p3.q)
    np.testing.assert_array_equal(np.tile(p1.t, 3), p3.t)


def test_reduced_run_stopped_by_p2_equals_three_copies():
    cfg = load_config("space_robot")
    q0 = [1.0, 0.0, cfg.q0()[2]]  # right of the singular curve: psi2 winds into D = 0
    out = []
    for B in (1, 3):
        runs = make_runs(cfg, q0=np.tile(q0, (B, 1)))
        sup = Supervisor(runs, guard_limits(cfg, "reduced"))
        run(RK4Plant(runs.controller.system, B, runs.T), sup)
        out.append(sup)
    _assert_same_runs(*out)
    assert out[0].reason == ["singular_P2"]


@pytest.mark.parametrize("name", ["hopping_robot", "space_robot"])
def test_mujoco_read_outs_of_one_run_equal_a_batch_of_three(name):
    """MjData (one run, read-outs folded on floats) against mujoco.batch (three copies)."""
    cfg = load_config(name, ["simulation.T=0.1", "schedule.Ts=0.05"])
    timing = mujoco_timing(cfg)
    out = []
    for B in (0, 3):
        runs = make_runs(cfg, q0=np.tile(cfg.q0(), (max(B, 1), 1)))
        sup = Supervisor(runs, guard_limits(cfg, "mujoco"))
        plant = mujoco_plant(cfg, timing, B=B, nthread=1)
        run(plant, sup, measure=plant.measure)
        out.append((sup, plant))
    (one, p1), (three, p3) = out
    _assert_same_runs(one, three)
    for attr in ("L_max", "share_max", "com_drift", "joint_speed_max", "t_final"):
        np.testing.assert_array_equal(np.tile(getattr(p1, attr), 3), getattr(p3, attr), attr)
    assert p1.L_max[0] > 0 and p1.share_max[0] > 0 and p1.joint_speed_max[0] > 0
    # a trajectory sample on floats (the recorder's) is the array read-outs, to the bit
    for plant in (p1, p3):
        for i in range(plant.B):
            want = (
                plant.angular_momentum()[i],
                *plant.com()[i],
                plant.base_share()[i],
                *plant.qdot()[i],
                *plant.servo_setpoints()[i],
            )
            assert plant.sample_of(i) == tuple(float(v) for v in want)


def test_one_run_supervisor_and_plant_survive_pickling():
    """One run's memoryviews (supervisor and plant) and the written-out feed-forward do not
    pickle: they are made anew, on the unpickled object's own arrays."""
    cfg = load_config("space_robot")
    runs = make_runs(cfg)
    sup = Supervisor(runs, guard_limits(cfg, "mujoco"))
    plant = mujoco_plant(cfg, mujoco_timing(cfg), B=0)
    sup.start(0.0, runs.q0)
    plant.reset(sup)
    plant.measure(sup.active_indices())
    sup2, plant2 = pickle.loads(pickle.dumps((sup, plant)))
    assert sup2._one_run[5].obj is sup2.joint_path and plant2._one_run[0].obj is plant2.L_max
    np.testing.assert_array_equal(sup2.joint_path, sup.joint_path)
    q = np.asarray(cfg.q0(), float)[None]
    u, det = sup2.inputs(q)
    assert sup2._check_one(np.array([0.01]), q, u, det)  # the fast path, on the new arrays
    assert sup2.n_checked[0] == sup.n_checked[0] + 1
    M, bias = np.asarray(plant.backend.data.M).tolist(), [0.1, 0.2, 0.3, 0.4, 0.5]
    assert plant2._dynamics.torque_one(M, bias, [1.0, 2.0]) == plant._dynamics.torque_one(
        M, bias, [1.0, 2.0]
    )
