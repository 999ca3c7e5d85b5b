"""The lift-off state: the flight begins at the first state without a foot contact force, and
its angular momentum -- the flight planner's L and the reference of the constancy measurement
-- is that state's, not the sensor's value from before the last physics step."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from vcc_mj.core.gait import HopCommand
from vcc_mj.sim import gait
from vcc_mj.sim.gait import GaitRun, Handles, build_hopper, ground_contact, run_gait
from vcc_mj.sim.status import Status


def _state_of(m: mujoco.MjModel, d: mujoco.MjData) -> mujoco.MjData:
    """A fresh MjData at d's state, evaluated by mj_forward: its own contacts and sensors."""
    e = mujoco.MjData(m)
    e.qpos[:], e.qvel[:], e.act[:], e.ctrl[:] = d.qpos, d.qvel, d.act, d.ctrl
    e.time = d.time
    mujoco.mj_forward(m, e)
    return e


def test_after_mj_step_the_sensors_are_the_state_before_the_step():
    """MuJoCo's timing the lift-off depends on: mj_step evaluates the sensors at the state it
    starts from, then integrates (RK4) -- so after it the ``com`` sensor is the old state's
    centre of mass (falling under gravity, it has moved by ~v dt), and mj_forward makes it the
    new state's (bit for bit: the same computation)."""
    m = build_hopper()
    d = mujoco.MjData(m)
    h = Handles.of(m)
    d.qpos[h.qpos["base_y"]] += 2.0  # in the air
    d.qvel[h.dof["base_y"]] = -3.0
    mujoco.mj_forward(m, d)
    before = d.sensor("com").data.copy()
    mujoco.mj_step(m, d)
    after_step = d.sensor("com").data.copy()
    new = _state_of(m, d).sensor("com").data.copy()
    assert np.array_equal(after_step, before)
    assert abs(new[1] - before[1]) > 0.5 * 3.0 * m.opt.timestep  # it did move
    mujoco.mj_forward(m, d)
    assert np.array_equal(d.sensor("com").data, new)


def test_evaluating_the_state_between_steps_leaves_the_motion_as_it_was():
    """GaitRun.evaluate (mj_forward after mj_step) only recomputes what the next mj_step
    recomputes at its start: 0.1 s of a stance (the foot's contact active) with an mj_forward
    every 7th step is the same, bit for bit, as without (the same process)."""
    from vcc_mj.robots.hopper import Phase

    run = GaitRun(HopCommand(3.6, 0.5, 0.0), 2)
    while run.phase is Phase.FLIGHT:
        run.advance(run.control())
    m = run.m
    d1, d2 = _state_of(m, run.d), _state_of(m, run.d)
    d1.qacc_warmstart[:] = d2.qacc_warmstart[:] = run.d.qacc_warmstart
    for k in range(4000):
        mujoco.mj_step(m, d1)
        mujoco.mj_step(m, d2)
        if k % 7 == 0:
            mujoco.mj_forward(m, d2)
    assert d1.ncon > 0
    assert np.array_equal(d1.qpos, d2.qpos) and np.array_equal(d1.qvel, d2.qvel)


def test_the_flight_plan_and_its_reference_use_the_lift_off_states_momentum(monkeypatch):
    """At every lift-off of four hops at 0.8 m/s: the state has no foot contact force (its own
    contacts, evaluated afresh), and the L the flight planner gets is that state's angular
    momentum (the same mj_forward: to 1e-12), as is the flight's reference L_liftoff up to the
    separating contact's last impulse. Before, the
    planner got the ``angmom`` sensor of the state one step earlier, still pushed by the
    ground: up to 5e-3 of |L| off on flat ground."""
    liftoffs: list[tuple[float, float, float]] = []  # (t, L of the state, its foot force)
    plans: list[tuple[float, float]] = []  # (t, L given to the planner)
    start, plan = GaitRun.start_flight, gait.plan_flight

    def start_flight(self, hop, t):
        if t > 0.0:
            e = _state_of(self.m, self.d)
            force = ground_contact(self.m, e, self.h)[0]
            liftoffs.append((t, float(e.sensor("angmom").data[2]), force))
        return start(self, hop, t)

    def plan_flight(body, L, t, *args, **kwargs):
        plans.append((t, L))
        return plan(body, L, t, *args, **kwargs)

    monkeypatch.setattr(GaitRun, "start_flight", start_flight)
    monkeypatch.setattr(gait, "plan_flight", plan_flight)
    res = run_gait(HopCommand(3.6, 0.8, 0.0), 4)
    assert res.status == Status.CONVERGED, res.message
    flights = [r for r in res.hops if r.t_liftoff > 0.0]
    assert len(liftoffs) == len(flights) == 3
    first_plans = [next(L for t, L in plans if t >= t0) for t0, _, _ in liftoffs]
    for (t0, L_state, force), L_plan, rec in zip(liftoffs, first_plans, flights, strict=True):
        assert force == 0.0
        assert abs(L_state) > 0.01  # the stance left momentum: a stale value would differ
        assert rec.t_liftoff == t0
        assert L_plan == pytest.approx(L_state, rel=0.0, abs=1e-12)
        # the flight's reference: the first state without a foot contact, the lift-off
        # state's L plus the separating contact's last effect (on flat ground: nil, measured)
        assert rec.L_liftoff - rec.separation_impulse == pytest.approx(L_state, abs=1e-12)
        assert abs(rec.separation_impulse) <= 1e-6 * abs(L_state)
        assert rec.momentum_drift <= 1e-6


@pytest.mark.slow
def test_on_seed_1s_steps_every_flight_keeps_its_momentum():
    """The first 79 hops of the 100-hop run (0 -> 1 m/s -> 0) on ``Steps(0.05, 1)``: hop 79
    lifts off after a stance on an edge, and its separating foot, of zero force at the
    lift-off state, still pushes in the steps after it (the ground's last impulse, measured
    1.1e-3 kg m^2/s against |L| = 0.05). With L read from the sensor (the state before the
    step) the flight's reference missed it: 8.2e-3 of |L| in that flight. From the first
    state without a foot contact, every flight's momentum is constant to 1e-6 of its |L|
    (a control instant on the touchdown step is not counted: the ground already acts)."""
    from vcc_mj.core.gait import speed_profile
    from vcc_mj.sim.gait import GaitOptions, Steps, gait_summary

    res = run_gait(speed_profile(100), 79, GaitOptions(steps=Steps(0.05, 1)))
    assert res.status == Status.CONVERGED, res.message
    hop79 = res.hops[78]
    assert abs(hop79.separation_impulse) > 1e-4 * abs(hop79.L_liftoff)
    assert gait_summary(res)["max_momentum_drift_rel_to_L"] <= 1e-6
