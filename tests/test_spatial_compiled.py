"""The compiled holonomy (numba) against the numpy path, in one process.

:mod:`vcc_mj.multibody.spatial_compiled` integrates loops and legs by the same Magnus steps and
the same ordered tree of products as :func:`vcc_mj.core.spatial.connection.holonomy`; what
differs is rounding (libm's sin, cos and tanh, the angle-sum and double-angle identities, a
reassociated dot product for BLAS'). Each step's quaternion differs by a few ulp, and the
product of up to 1024 of them by a few 1e-16 rad: 1e-14 rad bounds it with a margin of ~5 at
the planner's steps (measured over 200 random loops: at most 2.1e-15 rad at 64 and 1024 steps on
the two-arm satellite, 9e-16 on the three-appendage one; 5.5e-15 at 3 steps and 1.2e-14 at one,
where a single Magnus step turns the body by radians and its rounding grows with the angle).
"""

from __future__ import annotations

import numpy as np
import pytest

from vcc_mj.config import load_config
from vcc_mj.core.spatial import connection
from vcc_mj.core.spatial.connection import holonomy
from vcc_mj.core.spatial.paths import HARMONICS, Leg, Loop
from vcc_mj.core.spatial.rotations import geodesic, haar_quaternions
from vcc_mj.multibody import spatial_compiled
from vcc_mj.multibody.mjcf import resolve_path
from vcc_mj.multibody.spatial import load_spatial
from vcc_mj.sim.spatial import SpatialScenario

pytestmark = pytest.mark.skipif(not spatial_compiled.available(), reason="numba is not installed")

ROBOTS = {
    "two_arm_satellite": ("yaw1", "pitch1", "yaw2", "pitch2"),
    "three_appendage_satellite": ("hinge1", "hinge2", "hinge3"),
}
#: rounding over up to 1024 steps (module docstring)
TOL = 1e-14


def _map(name):
    return load_spatial(resolve_path(f"assets/robots/{name}/scene.xml"), "base", ROBOTS[name])[2]


def _numpy(smap, path, steps, q0=None):
    """The numpy path alone (the compiled one unregistered for the call)."""
    fast = connection.compiled()
    connection.use_compiled(None)
    try:
        return holonomy(smap, path, steps, q0)
    finally:
        connection.use_compiled(fast)


def test_loading_a_map_registers_the_compiled_path():
    _map("two_arm_satellite")
    assert connection.compiled() is spatial_compiled.holonomy


@pytest.mark.parametrize("name", sorted(ROBOTS))
def test_loops_equal_the_numpy_path_to_rounding(name):
    smap = _map(name)
    n = smap.n
    rng = np.random.default_rng(7)
    center, half = rng.uniform(-0.3, 0.3, n), rng.uniform(0.8, 1.4, n)
    worst = 0.0
    # batches of no, one and two dimensions; based at the centre or elsewhere; 8 to 1024 steps
    # (one chunk of steps, and several: 33 loops at 1024 steps are 9 chunks of 124)
    for batch, steps, based in (((), 1024, False), ((5,), 8, True), ((2, 3), 64, False),
                                ((33,), 1024, True), ((16,), 64, True)):  # fmt: skip
        coef = rng.normal(size=(*batch, 2 * HARMONICS, n)) * 0.6 * half
        base = center + rng.uniform(-0.5, 0.5, n) * half if based else None
        loop = Loop(center, half, coef, base)
        fast = holonomy(smap, loop, steps)
        ref = _numpy(smap, loop, steps)
        assert fast.shape == ref.shape == (*batch, 4)
        err = float(np.max(geodesic(fast, ref)))
        assert err <= TOL, (batch, steps, err)
        # the loops turn the body by a real amount (not a test of two identities)
        assert np.min(geodesic(ref, np.array([1.0, 0, 0, 0]))) > 1e-3
        worst = max(worst, err)
    # the rotation from a start attitude: the same product with q0 on the left
    q0 = haar_quaternions(np.random.default_rng(1), 1)[0]
    loop = Loop(center, half, rng.normal(size=(4, 2 * HARMONICS, n)) * 0.5 * half)
    assert np.max(geodesic(holonomy(smap, loop, 64, q0), _numpy(smap, loop, 64, q0))) <= TOL


@pytest.mark.parametrize("name", sorted(ROBOTS))
def test_legs_equal_the_numpy_path_to_rounding(name):
    smap = _map(name)
    rng = np.random.default_rng(11)
    for steps in (1, 64, 1024):
        leg = Leg(rng.uniform(-1.2, 1.2, smap.n), rng.uniform(-1.2, 1.2, smap.n))
        fast, ref = holonomy(smap, leg, steps), _numpy(smap, leg, steps)
        assert fast.shape == ref.shape == (4,)
        assert float(geodesic(fast, ref)) <= TOL


def test_a_path_the_kernel_does_not_cover_runs_on_numpy_bit_for_bit():
    smap = _map("two_arm_satellite")
    leg = Leg(np.zeros(4), np.full(4, 0.7))
    # a plain function of s (the reduced plant's sub-paths are such), and a subclass of Leg
    path = leg.__call__
    assert spatial_compiled.holonomy(smap, path, 64) is None
    assert np.array_equal(holonomy(smap, path, 64), _numpy(smap, path, 64))

    class Sub(Leg):
        pass

    assert spatial_compiled.holonomy(smap, Sub(leg.start, leg.end), 64) is None
    # a loop with more rows of coefficients than Loop reads (it reads HARMONICS pairs)
    wide = Loop(np.zeros(4), np.ones(4), np.zeros((2 * HARMONICS + 2, 4)))
    assert spatial_compiled.holonomy(smap, wide, 64) is None


def test_without_numba_nothing_is_registered_and_the_kernel_declines(monkeypatch):
    monkeypatch.setattr(spatial_compiled, "numba", None)
    fast = connection.compiled()
    try:
        connection.use_compiled(None)
        assert spatial_compiled.install() is False and connection.compiled() is None
        smap = _map("two_arm_satellite")
        assert spatial_compiled.holonomy(smap, Leg(np.zeros(4), np.ones(4)), 8) is None
    finally:
        connection.use_compiled(fast)


def test_the_bundled_half_turn_plans_the_same_either_way():
    """The planner's finite-difference Jacobians (steps of 1e-6) and Newton's null space take
    the rounding's 1e-15 to ~2e-7 rad on the loops' coefficients (measured 2.6e-7): the same
    plan -- its segments, kinds and legs, Newton's starts -- within 1e-5 rad, both converged
    within the planner's tolerance."""
    cfg = load_config("two_arm_satellite")
    sc = SpatialScenario.of(cfg)
    _, _, smap = load_spatial(sc.scene, sc.base, sc.actuated)
    fast_planner = sc.planner_of(smap)
    fast = fast_planner.plan(sc.q0, sc.phi0, sc.q_target, sc.phi_target)
    held = connection.compiled()
    connection.use_compiled(None)
    try:
        ref_planner = sc.planner_of(smap)
        ref = ref_planner.plan(sc.q0, sc.phi0, sc.q_target, sc.phi_target)
    finally:
        connection.use_compiled(held)
    assert fast is not None and ref is not None
    assert fast_planner.tries == ref_planner.tries
    assert [type(s) for s in fast.segments] == [type(s) for s in ref.segments]
    assert fast.loops == ref.loops
    for a, b in zip(fast.segments, ref.segments, strict=True):
        if isinstance(a, Leg):
            assert np.array_equal(a.start, b.start) and np.array_equal(a.end, b.end)
        else:
            np.testing.assert_allclose(a.coef, b.coef, rtol=0, atol=1e-5)
    assert fast.residual < 1e-8 and ref.residual < 1e-8
    # each plan's own attitude, measured by the fine integration, reaches the target
    for planner, plan in ((fast_planner, fast), (ref_planner, ref)):
        assert float(geodesic(planner.measure(sc.q0, plan), sc.q_target)) < 1e-7
