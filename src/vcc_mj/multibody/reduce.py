"""The reduced model of an MJCF robot, derived numerically from MuJoCo at the file's own values.

The angular momentum of the robot about its centre of mass is MuJoCo's ``mj_angmomMat`` of the
base body times ``qvel`` -- the quantity the plant's ``angmom`` subtree sensor measures and
conserves (``subtree_angmom``), so the controller's model and the plant's read-out are one
definition. Its z row gives a (the base hinge's column), b, c (the actuated joints' columns);
the base slides' columns vanish (translation does not change the momentum about the centre of
mass) and no column depends on theta, x or y (the robot is free).

For a planar tree of rigid bodies a, b, c lie in the span of (1, cos, sin) of each hinge and
(1, x, x^2) of each slide (positions are sums of rotations of fixed vectors, linear in each slide;
the momentum is bilinear in positions). :func:`momentum_map` samples them on a small grid, fits
the 3 x 3 coefficients of each by least squares, and checks the fit at random postures (random
theta and base position too): a residual above :data:`FIT_TOL` means the model is not of that
form and is refused, so the map is exact to rounding where it is accepted. The pure core
(:class:`vcc_mj.core.systems.tabulated.TabulatedSystem`) integrates F from it.
"""

from __future__ import annotations

import functools
from typing import Any

import mujoco
import numpy as np

from ..core.systems.joints import JointMomentumMap, JointsSystem, basis
from ..core.systems.tabulated import HINGE, MomentumMap, TabulatedSystem
from .mjcf import MjcfError, MjcfRobot, compile_spec, load_spec, robot_of
from .source import ModelSource

#: Largest residual of the fitted a, b, c at postures off the fit's grid, relative to max |a|.
FIT_TOL = 1e-9
#: Samples per coordinate of the fit (5: frequencies 0..2 of a hinge are resolved, so a
#: frequency-2 term would show in the residual rather than alias into the fit).
_N_FIT = 5
_N_CHECK = 24


class _Probe:
    """a and the joints' columns (b, c, ...) of a compiled model at any posture, from
    ``mj_angmomMat``."""

    def __init__(self, model: mujoco.MjModel, robot: MjcfRobot) -> None:
        self.model, self.data = model, mujoco.MjData(model)
        j = [model.joint(n) for n in (*robot.base, *robot.actuated)]
        self.qadr = [int(x.qposadr[0]) for x in j]
        self.cols = [int(x.dofadr[0]) for x in j[2:]]  # theta, phi1, phi2, ...
        self.slide_cols = [int(j[0].dofadr[0]), int(j[1].dofadr[0])]
        self.body = model.body(robot.base_body).id
        self.mat = np.zeros((3, model.nv))

    def __call__(self, *phi: float, base: tuple[float, float, float] = (0, 0, 0)):
        d = self.data
        d.qpos[:] = self.model.qpos0
        for adr, v in zip(self.qadr, (*base, *phi), strict=True):
            d.qpos[adr] = v
        d.qvel[:] = 0.0
        mujoco.mj_forward(self.model, d)
        mujoco.mj_angmomMat(self.model, d, self.mat, self.body)
        row = self.mat[2]
        return np.array([row[c] for c in self.cols]), float(np.max(np.abs(row[self.slide_cols])))


def _grid(kind: str, rng: tuple[float, float] | None, scale: float) -> np.ndarray:
    if kind == HINGE:
        return 2 * np.pi * np.arange(_N_FIT) / _N_FIT
    lo, hi = rng if rng is not None else (-scale, scale)
    return np.linspace(lo, hi, _N_FIT)


def _require_mass(Y0: np.ndarray, robot: MjcfRobot) -> None:
    """a (the robot's moment of inertia about its centre of mass) > 0 at every grid posture."""
    if not np.all(Y0 > 0):
        raise MjcfError(
            f"{robot.path.name}: the robot's moment of inertia about its centre of mass (a) is "
            f"not positive at every posture ({Y0.min():.3g} kg m^2): give its bodies mass",
            fields=("mjcf.path",),
        )


def _check_fit(
    probe: _Probe,
    robot: MjcfRobot,
    axes: list[np.ndarray],
    scale: float,
    a_scale: float,
    predict: Any,
    what: str,
) -> None:
    """The fitted map ``predict(phi)`` against MuJoCo at :data:`_N_CHECK` random postures off
    the grid (random theta and base position too); refused above :data:`FIT_TOL`."""
    rng = np.random.default_rng(1)
    worst, where, slide = 0.0, None, 0.0
    for _ in range(_N_CHECK):
        p = []
        for kind, xs in zip(robot.kinds, axes, strict=True):
            p.append(rng.uniform(-np.pi, np.pi) if kind == HINGE else rng.uniform(xs[0], xs[-1]))
        base = (rng.uniform(-2, 2) * scale, rng.uniform(-2, 2) * scale, rng.uniform(-np.pi, np.pi))
        got, s = probe(*p, base=base)
        err = float(np.max(np.abs(got - predict(p))))
        slide = max(slide, s)
        if err > worst:
            worst, where = err, (p, base)
    if worst > FIT_TOL * a_scale or slide > FIT_TOL * a_scale:
        raise MjcfError(
            f"{robot.path.name}: the angular momentum is not that of a planar tree of rigid "
            f"bodies: {what} fitted on (1, cos, sin) per hinge and (1, x, x^2) per slide miss "
            f"MuJoCo's mj_angmomMat by {max(worst, slide):.3g} kg m^2 (allowed "
            f"{FIT_TOL:g} x {a_scale:.3g}) at {robot.actuated} = {where[0] if where else '?'}",
            fields=("mjcf.path",),
        )


def momentum_map(model: mujoco.MjModel, robot: MjcfRobot) -> MomentumMap:
    """Fit and check a, b, c of a checked robot (:func:`vcc_mj.multibody.mjcf.inspect_mjcf`).

    Raises
    ------
    MjcfError
        if the momentum is not of the planar rigid-tree form (residual above :data:`FIT_TOL`),
        depends on theta or the base position, or a <= 0 somewhere on the grid.
    """
    probe = _Probe(model, robot)
    scale = max(float(model.stat.extent), 0.1)
    x1 = _grid(robot.kinds[0], robot.ranges[0], scale)
    x2 = _grid(robot.kinds[1], robot.ranges[1], scale)
    Y = np.zeros((3, len(x1), len(x2)))
    for i, u in enumerate(x1):
        for j, v in enumerate(x2):
            Y[:, i, j] = probe(float(u), float(v))[0]
    a_scale = float(np.max(np.abs(Y[0])))
    _require_mass(Y[0], robot)
    P1 = np.linalg.pinv(basis(robot.kinds[0], x1))
    P2 = np.linalg.pinv(basis(robot.kinds[1], x2))
    coef = np.einsum("ai,kij,bj->kab", P1, Y, P2)
    mmap = MomentumMap(
        joints=robot.actuated,
        kinds=robot.kinds,
        coef=coef,
        ranges=robot.ranges,
        source=robot.path.name,
    )
    _check_fit(probe, robot, [x1, x2], scale, a_scale, lambda p: np.array(mmap.abc(*p)), "a, b, c")
    return mmap


def joint_momentum_map(model: mujoco.MjModel, robot: MjcfRobot) -> JointMomentumMap:
    """:func:`momentum_map` of a robot with any number n >= 2 of actuated joints: a and every
    b_j on the tensor basis of the joints (3^n coefficients each), fitted on a 5^n grid of
    postures (the product of the per-joint pseudo-inverses: the grid is a tensor product) and
    checked at random postures off it, with the same rules and tolerance.

    Raises
    ------
    MjcfError
        as :func:`momentum_map`.
    """
    probe = _Probe(model, robot)
    n = len(robot.actuated)
    scale = max(float(model.stat.extent), 0.1)
    axes = [_grid(k, r, scale) for k, r in zip(robot.kinds, robot.ranges, strict=True)]
    Y = np.zeros((n + 1, *(len(x) for x in axes)))
    for idx in np.ndindex(*Y.shape[1:]):
        Y[(slice(None), *idx)] = probe(*(float(axes[j][i]) for j, i in enumerate(idx)))[0]
    a_scale = float(np.max(np.abs(Y[0])))
    _require_mass(Y[0], robot)
    coef = Y
    for j, (kind, x) in enumerate(zip(robot.kinds, axes, strict=True)):
        P = np.linalg.pinv(basis(kind, x))  # (3, samples) of joint j
        coef = np.moveaxis(np.tensordot(P, coef, axes=([1], [j + 1])), 0, j + 1)
    mmap = JointMomentumMap(
        joints=robot.actuated,
        kinds=robot.kinds,
        coef=coef,
        ranges=robot.ranges,
        source=robot.path.name,
    )
    _check_fit(probe, robot, axes, scale, a_scale, lambda p: mmap.values(np.array(p)), "a, b_j")
    return mmap


@functools.lru_cache(maxsize=16)
def _map_of(robot: MjcfRobot) -> MomentumMap | JointMomentumMap:
    model = compile_spec(load_spec(robot.path), robot.path)
    if len(robot.actuated) == 2:  # the VCC design's map (a, b, c: TabulatedSystem)
        return momentum_map(model, robot)
    return joint_momentum_map(model, robot)


def mjcf_momentum_map(cfg: ModelSource) -> MomentumMap | JointMomentumMap:
    """The momentum map of a ``system: mjcf`` config's file (cached per file version)."""
    return _map_of(robot_of(cfg))


def mjcf_system(cfg: ModelSource, qr: Any = None) -> TabulatedSystem | JointsSystem:
    """The reduced model of a ``system: mjcf`` config, designed for its target (or ``qr``):
    with two actuated joints VCC's (:class:`TabulatedSystem`), with more the global
    schedule's (:class:`JointsSystem`)."""
    qr = cfg.qr() if qr is None else qr
    return _system(mjcf_momentum_map(cfg), tuple(float(v) for v in qr))


@functools.lru_cache(maxsize=64)
def _system(
    mmap: MomentumMap | JointMomentumMap, qr: tuple[float, ...]
) -> TabulatedSystem | JointsSystem:
    if isinstance(mmap, JointMomentumMap):
        return JointsSystem(mmap, qr)
    return TabulatedSystem(mmap, qr)


__all__ = ["FIT_TOL", "joint_momentum_map", "mjcf_momentum_map", "mjcf_system", "momentum_map"]
