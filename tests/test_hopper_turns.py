"""The hopper's body attitude changed by 90 deg between successive touchdowns: the flight
plan's leg path above its joint stop, and the gait landing 0, +90, 0, -90 deg, ... in MuJoCo."""

from __future__ import annotations

import math

import numpy as np
import pytest

from vcc_mj.core.gait import HopCommand
from vcc_mj.core.hopper_flight import (
    FlightPlan,
    HopperBody,
    largest_retraction,
    plan_flight,
)
from vcc_mj.robots.hopper import CONTACT
from vcc_mj.sim.gait import PAPER_PARAMS, run_gait
from vcc_mj.sim.status import Status

BODY = HopperBody.from_params(PAPER_PARAMS, CONTACT.m_foot)
#: 1 deg: the landing tolerance the gait is asked for
DEG = math.pi / 180.0


def _alternating(apex: float, hops: int) -> list[HopCommand]:
    seq = (0.0, 1.0, 0.0, -1.0)
    return [HopCommand(apex, 0.0, seq[i % 4] * math.pi / 2) for i in range(hops)]


@pytest.mark.parametrize("l_dot", [-3.0, -1.0, 0.0, 0.5])
def test_the_largest_retraction_keeps_the_leg_path_at_its_floor(l_dot):
    """With the retraction of :func:`largest_retraction`, the leg's path from l0 = 0.97 m at
    rate l_dot over a 0.8 s motion touches l_min = 0.1 m and never goes below it (to the
    grid's resolution, 1e-5 m on a 10x finer grid); 1 mm more retraction goes below it."""
    l0, tau, l_min = 0.97, 0.8, 0.1
    r = largest_retraction(l0, l_dot * tau, 1.0, l_min)
    assert r > 0.0

    def lowest(retract: float) -> float:
        plan = FlightPlan(0.0, tau, l0, l_dot, 0.0, 0.0, 1.0, 0.0, retract, 0.0)
        return float(np.min(plan.path(np.linspace(0.0, tau, 20001))[0]))

    assert l_min - 1e-5 <= lowest(r) <= l_min + 1e-5
    assert lowest(r + 1e-3) < l_min - 1e-4


def test_plan_flight_shrinks_the_retraction_only_when_the_leg_would_pass_its_floor():
    """A leg at rest at lift-off keeps the full 0.85 m retraction (its lowest point 0.15 m is
    above the 0.1 m floor: the upright gait is unchanged); a leg shortening at 3 m/s gets a
    smaller one and its path stays >= 0.1 m."""
    q0, target = (1.0, 0.0, 0.0), (1.0, 0.0, 0.0)
    kw = {"retract": 0.85, "hold": 0.12, "l_min": 0.1}
    rest = plan_flight(BODY, 0.0, 0.0, 0.9, q0, (0.0, 0.0), target, **kw)
    assert rest.retract == 0.85
    fast = plan_flight(BODY, 0.0, 0.0, 0.9, q0, (-3.0, 0.0), target, **kw)
    assert fast.retract < 0.85
    t = np.linspace(0.0, fast.t_end, 5001)
    assert float(np.min(fast.path(t)[0])) >= 0.1 - 1e-5


def test_a_90_degree_turn_and_back_lands_on_command():
    """Upright, then 90 deg, then upright again (the return flight starts from a stance at
    90 deg), apex 4.2 m: every touchdown within 0.1 deg of its commanded attitude and leg
    angle (measured <= 1.5e-6 rad), no fall. About 3 s of MuJoCo."""
    res = run_gait(_alternating(4.2, 3), 3)
    assert res.status == Status.CONVERGED, res.message
    td = res.touchdowns()
    assert [h.theta_cmd for h in td] == [0.0, math.pi / 2, 0.0]
    for h in td:
        assert abs(h.theta_error) <= 0.1 * DEG and abs(h.leg_angle_error) <= 0.1 * DEG


@pytest.mark.slow
def test_the_attitude_changes_by_90_degrees_at_every_touchdown():
    """0, +90, 0, -90 deg, ... over 12 hops at a 4.2 m apex (flights of 1.05-1.12 s): no
    fall, every touchdown within 1 deg of its commands (measured <= 1.5e-6 rad)."""
    res = run_gait(_alternating(4.2, 12), 12)
    assert res.status == Status.CONVERGED, res.message
    td = res.touchdowns()
    assert len(td) == 12
    for h in td:
        assert abs(h.theta_error) <= DEG and abs(h.leg_angle_error) <= DEG
