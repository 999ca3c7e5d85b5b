"""Step edges: the foot's contact normal tells a step's edge from a flat top, and the foothold
is kept off the edges met so far (a round foot landing just beyond an edge, over the lower
step, sits on the higher step's corner and slides off it)."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from vcc_mj.core.gait import GaitGains, foothold_shift
from vcc_mj.robots.hopper import CONTACT
from vcc_mj.sim.gait import Handles, Steps, build_hopper, foot_edge

R, MARGIN = CONTACT.foot_radius, GaitGains().edge_margin


def test_a_clear_foothold_is_not_moved():
    assert foothold_shift(0.3, [], R, MARGIN) == 0.0
    # the edge at 0, the higher step on +x: 2 cm onto it, or 7 cm out over the lower one
    assert foothold_shift(0.02, [(0.0, 1)], R, MARGIN) == 0.0
    assert foothold_shift(-0.07, [(0.0, 1)], R, MARGIN) == 0.0


@pytest.mark.parametrize(
    ("x", "side", "landed"),
    [
        (-0.02, 1, 0.02),  # 2 cm beyond the edge, over the lower step: onto the higher one
        (-0.06, 1, -0.07),  # 6 cm beyond: 1 cm further out over the lower step
        (0.0, 1, 0.02),
        (0.02, -1, -0.02),  # the mirror image: the higher step on -x
        (0.06, -1, 0.07),
    ],
)
def test_a_foothold_at_an_edge_moves_to_the_nearer_clear_place(x, side, landed):
    assert x + foothold_shift(x, [(0.0, side)], R, MARGIN) == pytest.approx(landed, abs=1e-15)


@given(
    x=st.floats(-1.0, 1.0),
    edge=st.floats(-1.0, 1.0),
    side=st.sampled_from([-1, 1]),
)
def test_after_the_shift_the_foot_is_clear_and_moved_no_more_than_needed(x, edge, side):
    shift = foothold_shift(x, [(edge, side)], R, MARGIN)
    u = side * (x + shift - edge)
    assert u >= MARGIN - 1e-12 or u <= -(R + MARGIN) + 1e-12
    assert abs(shift) <= 0.5 * (R + 2 * MARGIN) + 1e-12  # the nearer of the two places


def _foot_at(m, d, h, x: float, y: float) -> None:
    """The robot upright, the leg vertical, moved so that the foot's centre is at (x, y)."""
    d.qpos[:] = 0.0
    d.qpos[h.qpos["l"]] = 1.0
    mujoco.mj_forward(m, d)
    d.qpos[h.qpos["base_x"]] += x - d.xpos[h.foot_body][0]
    d.qpos[h.qpos["base_y"]] += y - d.xpos[h.foot_body][1]
    mujoco.mj_forward(m, d)


def test_the_contact_normal_tells_a_corner_from_a_flat_top():
    """Seed 2's steps 49 and 50: a riser of 6.6 cm at x = 23.7 m, the higher step on +x. The
    foot 2 cm beyond the edge over the lower step, pressed 1 mm into the corner: the normal
    through the corner and the foot's centre, tilted asin(2 / 4.9) = 0.42 rad, beside the
    centre on the higher step's side; on the middle of the top: vertical (0)."""
    steps = Steps(0.05, 2)
    m = build_hopper(steps=steps)
    d, h = mujoco.MjData(m), Handles.of(m)
    edge, top = 23.7, float(steps.tops()[50])
    assert float(steps.centres()[50]) - 0.3 == pytest.approx(edge)
    assert top - float(steps.tops()[49]) > R  # a riser higher than the foot's radius
    depth = 1e-3
    _foot_at(m, d, h, edge - 0.02, top + math.sqrt((R - depth) ** 2 - 0.02**2))
    tilt, x, side = foot_edge(m, d, h)
    assert tilt == pytest.approx(math.asin(0.02 / (R - depth)), abs=0.02)  # (contact midpoint)
    assert tilt > GaitGains().edge_tilt and side == 1 and x == pytest.approx(edge, abs=2e-3)
    _foot_at(m, d, h, edge + 0.3, top + R - depth)
    tilt, x, side = foot_edge(m, d, h)
    assert tilt == pytest.approx(0.0, abs=1e-12) and x == pytest.approx(edge + 0.3, abs=1e-9)
    _foot_at(m, d, h, edge + 0.3, top + R + 0.1)  # in the air: no contact
    assert foot_edge(m, d, h)[2] == 0 and np.isnan(foot_edge(m, d, h)[1])


@pytest.mark.slow
def test_a_remembered_edge_keeps_the_foot_off_the_corner_it_slid_down():
    """Seed 2's 6.6 cm riser 8 cm behind the start, the higher step under the robot, hopping
    back at 0.07 m/s (the drift that walked the 100-hop run onto it): hop 3 lands beyond the
    edge, on the higher step's corner (the normal tilted towards the horizontal) and slides
    4.4 cm down it. Without the edge remembered (edge_tilt = pi/2: no contact is an edge),
    the slide throws the robot back onto the corner: hop 4 slips 5 cm, a fall (measured).
    With it, hop 4's foothold moves off the edge (4.0 cm) and the hops go on; measured slips
    <= 1.3 mm after hop 3."""
    from vcc_mj.core.gait import HopCommand
    from vcc_mj.sim.gait import GaitOptions, run_gait
    from vcc_mj.sim.status import Reason, Status

    steps = Steps(0.05, 2, x0=-0.08 - 29.7)  # the edge of steps 49 and 50 at x = -0.08 m
    cmd = HopCommand(3.6, -0.07)
    blind = run_gait(cmd, 5, GaitOptions(steps=steps, gains=GaitGains(edge_tilt=math.pi / 2)))
    assert blind.status is Status.FAILED and blind.reason is Reason.FELL
    assert "fell in hop 4" in blind.message and "slipped" in blind.message
    res = run_gait(cmd, 6, GaitOptions(steps=steps))
    assert res.status is Status.CONVERGED, res.message
    h = res.hops
    assert h[2].contact_tilt > GaitGains().edge_tilt and h[2].foot_slip > 0.03
    assert h[3].foothold_shift > 0.0  # towards the higher step (+x), clear of the corner
    assert all(x.contact_tilt <= GaitGains().edge_tilt for x in h[3:5])
    assert max(x.foot_slip for x in h[3:5]) < 0.005
