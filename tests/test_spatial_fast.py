"""The spatial reduced model's fast evaluation against its reference (the dense tensor basis).

:class:`~vcc_mj.core.spatial.connection.SpatialMap` evaluates I_lock and Sigma on the products
of the hinges' bases that carry a coefficient (its ``support``); the dense product of every
basis function with every coefficient is the reference. Both are evaluated here in one process.
"""

from __future__ import annotations

import numpy as np
import pytest

from vcc_mj.core.spatial.connection import (
    N_BASIS,
    SUPPORT_CUT,
    SpatialMap,
    inverse_symmetric3,
    tensor_basis,
)
from vcc_mj.multibody.mjcf import resolve_path
from vcc_mj.multibody.spatial import load_spatial

ROBOTS = {
    "two_arm_satellite": ("yaw1", "pitch1", "yaw2", "pitch2"),
    "three_appendage_satellite": ("hinge1", "hinge2", "hinge3"),
}


def _map(name: str) -> SpatialMap:
    return load_spatial(resolve_path(f"assets/robots/{name}/scene.xml"), "base", ROBOTS[name])[2]


@pytest.mark.parametrize("name", sorted(ROBOTS))
def test_the_support_separates_the_coefficients_from_the_fits_roundoff(name):
    smap = _map(name)
    big = np.max(np.abs(smap.coef), axis=1)
    kept = np.zeros(len(big), bool)
    kept[smap.support] = True
    # a gap of more than ten orders around the cut: the kept products are the kinematics'
    # (>= 1e-3 of the largest), the dropped ones the fit's roundoff (<= 1e-15 of it)
    assert big[kept].min() > 1e-3 * big.max() and big[~kept].max() < 1e-15 * big.max()
    assert SUPPORT_CUT * big.max() < big[kept].min()
    assert 0 < kept.sum() < N_BASIS**smap.n


@pytest.mark.parametrize("name", sorted(ROBOTS))
def test_the_map_on_its_support_equals_the_dense_basis(name):
    """To 1e-14 of the largest entry: what the dropped products can add is their coefficients
    (<= 1e-15 of the largest) times basis values of at most 1 in magnitude, plus roundoff."""
    smap = _map(name)
    phi = np.random.default_rng(3).uniform(-1.6, 1.6, (500, smap.n))
    inertia, coupling = smap.inertia_and_coupling(phi)
    ref = tensor_basis(phi) @ smap.coef  # I_lock's six entries, then Sigma row-major
    n = smap.n
    assert np.max(np.abs(coupling.reshape(-1, 3 * n) - ref[:, 6:])) <= 1e-14 * np.max(np.abs(ref))
    assert np.max(np.abs(inertia[:, 0, 0] - ref[:, 0])) <= 1e-14 * np.max(np.abs(ref))
    assert np.max(np.abs(inertia[:, 1, 2] - ref[:, 5])) <= 1e-14 * np.max(np.abs(ref))
    ref = tensor_basis(phi, derivatives=True) @ smap.coef
    fast = smap.basis(phi, derivatives=True) @ smap.coef[smap.support]
    assert np.max(np.abs(fast - ref)) <= 1e-14 * np.max(np.abs(ref))


def test_a_full_map_keeps_every_product():
    """Random coefficients (no structural zero): every product is kept, and the support's
    basis is the dense tensor basis itself (the same products in the same order)."""
    rng = np.random.default_rng(0)
    n = 3
    coef = rng.normal(size=(N_BASIS**n, 6 + 3 * n))
    smap = SpatialMap(("a", "b", "c"), coef)
    assert np.array_equal(smap.support, np.arange(N_BASIS**n))
    phi = rng.uniform(-3, 3, (7, 2, n))
    assert smap.basis(phi).shape == (7, 2, N_BASIS**n)
    assert np.allclose(smap.basis(phi), tensor_basis(phi), rtol=1e-15, atol=1e-15)
    assert np.allclose(
        smap.basis(phi, derivatives=True), tensor_basis(phi, derivatives=True), rtol=0, atol=1e-15
    )


@pytest.mark.parametrize("name", sorted(ROBOTS))
def test_the_adjugate_inverse_equals_lapacks_on_the_locked_inertia(name):
    """I_lock over the joint box (condition number below 1e2 here): the adjugate inverse
    equals numpy's LU inverse to 1e-13 relative."""
    smap = _map(name)
    phi = np.random.default_rng(4).uniform(-1.6, 1.6, (300, smap.n))
    inertia, _ = smap.inertia_and_coupling(phi)
    assert np.max(np.linalg.cond(inertia)) < 1e2
    ref = np.linalg.inv(inertia)
    assert np.max(np.abs(inverse_symmetric3(inertia) - ref)) <= 1e-13 * np.max(np.abs(ref))


# ---- the MuJoCo loop's per-instant arithmetic and record -----------------------------------------
def _plant():
    from vcc_mj.config import load_config
    from vcc_mj.sim.spatial import MujocoPlant, SpatialScenario

    sc = SpatialScenario.of(load_config("two_arm_satellite"))
    return MujocoPlant(sc, _map("two_arm_satellite"), None)


def test_the_set_point_is_the_servo_law_in_float64_bit_for_bit():
    """u = dphi_ref + k_p (phi_ref - phi) as numpy computes it, written to MuJoCo's ctrl by
    the loop's scalar path (the same operations in the same order)."""
    plant = _plant()
    rng = np.random.default_rng(5)
    for _ in range(3):
        phi_ref, dphi_ref = rng.uniform(-1, 1, 4), rng.uniform(-1, 1, 4)
        phi = plant.data.qpos[plant.jq].copy()
        expected = dphi_ref + plant.kp * (phi_ref - phi)
        plant._track(phi_ref.tolist(), dphi_ref.tolist())
        assert np.array_equal(plant.data.ctrl, expected)


def test_the_record_holds_the_state_and_its_geodesic_error():
    """The sampled rows are MuJoCo's state at the sample instants; the error column is the
    geodesic distance of each row's quaternion from the target (computed once for all)."""
    from vcc_mj.core.spatial.rotations import geodesic

    plant = _plant()
    plant.sample_start()
    n = 4
    fastest = 0.0
    for k in range(2 * plant.every):
        plant.command(np.full(n, 0.5))
        fastest = max(fastest, float(np.max(np.abs(plant.data.qvel[plant.jv]))))
        if (k + 1) % plant.every == 0:
            row = plant.rec.buf[plant.rec.size - 1]
            d = plant.data
            assert np.array_equal(row[1:5], d.qpos[plant.qa + 3 : plant.qa + 7])
            assert np.array_equal(row[5 : 5 + n], d.qpos[plant.jq])
            assert np.array_equal(row[5 + n : 5 + 2 * n], d.qvel[plant.jv])
            assert np.array_equal(row[8 + 2 * n : 8 + 3 * n], d.ctrl)
    table = plant.rec.table(plant.sc.q_target)
    assert table.shape == (3, 13 + 3 * n)
    assert np.allclose(table[:, 0], [0.0, plant.every * plant.dt, 2 * plant.every * plant.dt])
    assert np.array_equal(table[:, -2], geodesic(table[:, 1:5], plant.sc.q_target))
    assert plant.rec.max_speed == fastest  # over every instant, not only the samples


def test_servo_stiffness_batched_equals_the_postures_one_by_one():
    import mujoco

    from vcc_mj.multibody.spatial import effective_inertia, servo_stiffness

    joints = ROBOTS["two_arm_satellite"]
    model, srobot, _ = load_spatial(
        resolve_path("assets/robots/two_arm_satellite/scene.xml"), "base", joints
    )
    assert isinstance(model, mujoco.MjModel)
    postures = np.random.default_rng(6).uniform(-1.4, 1.4, (12, 4))
    got = servo_stiffness(model, srobot, 200.0, 5e-5, postures=postures)
    soft = [np.linalg.eigvalsh(effective_inertia(model, srobot, p))[0] for p in postures]
    k = int(np.argmin(soft))
    assert got.inertia == pytest.approx(soft[k], rel=1e-12)
    assert got.posture == tuple(postures[k])
