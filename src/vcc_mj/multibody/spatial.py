"""The reduced model of a spatial free-floating MJCF robot, derived from MuJoCo at its own values.

A spatial robot is a tree of rigid bodies whose root (the base body) floats on a free joint and
whose n >= 2 actuated joints are hinges in its subtree. Its angular momentum about the centre of
mass, ``mj_angmomMat`` of the base body times ``qvel`` (what the ``subtreeangmom`` sensor
reads), is in the world frame

    L = R (I_lock omega + Sigma phi_dot)

with R the base's attitude and omega its angular velocity in the body frame (the free joint's
``qvel[3:6]``): the matrix's rotational columns are R I_lock, the hinges' columns R Sigma, the
translational columns vanish (translation does not move the momentum about the centre of
mass). :func:`spatial_map` reads I_lock and Sigma at the identity attitude on a 5^n grid of
postures -- on which the hinges' basis (1, cos, sin, cos 2x, sin 2x) is interpolated exactly --
and checks them at random postures and random attitudes off the grid: a residual above
:data:`FIT_TOL` (relative to the largest entry of I_lock) means the model is not of that form
and is refused, so the map is exact to rounding where it is accepted. The pure core
(:mod:`vcc_mj.core.spatial.connection`) takes it from there.

:func:`servo_stiffness` is the velocity servos' stiffness against the step, kv h / I_eff, over
postures (I_eff the softest mode of the joints' effective inertia, the Schur complement of the
mass matrix over the free base).
"""

from __future__ import annotations

import functools
import itertools
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from ..core.spatial.connection import INERTIA_ENTRIES, N_BASIS, SpatialMap, hinge_basis
from ..core.spatial.rotations import haar_quaternions, qmat
from .mjcf import MjcfError, compile_spec, load_spec, resolve_path

#: Largest residual of the fitted I_lock, Sigma at postures off the fit's grid, relative to
#: the largest entry of I_lock.
FIT_TOL = 1e-9
_N_CHECK = 24


@dataclass(frozen=True)
class SpatialRobot:
    """A checked spatial MJCF robot.

    Attributes
    ----------
    path
        the file (resolved).
    base
        name of the free joint of the base body.
    base_body
        the body that carries it (its subtree is the robot).
    actuated
        names of the actuated hinges, in the order of phi.
    """

    path: Path
    base: str
    base_body: str
    actuated: tuple[str, ...]


def _fail(path: Path, text: str, field: str = "mjcf.path") -> MjcfError:
    return MjcfError(f"{path.name}: {text}", fields=(field,))


def inspect_spatial(model: mujoco.MjModel, path: Path, base: str, actuated: tuple[str, ...]):
    """Check that ``base`` is a free joint on a body of the world and ``actuated`` are n >= 2
    hinges in its subtree, with gravity off; returns the :class:`SpatialRobot`.

    Raises
    ------
    MjcfError
        naming ``mjcf.base`` or ``mjcf.actuated`` and the rule the file breaks.
    """
    try:
        jb = model.joint(base)
    except KeyError:
        raise _fail(path, f"no joint {base!r} (mjcf.base)", "mjcf.base") from None
    if int(jb.type[0]) != int(mujoco.mjtJoint.mjJNT_FREE):
        raise _fail(
            path,
            f"joint {base!r} is not a free joint: a spatial base is one <freejoint>",
            "mjcf.base",
        )
    root = int(jb.bodyid[0])
    if int(model.body_parentid[root]) != 0:
        raise _fail(path, f"the free joint {base!r} must be on a body of the world", "mjcf.base")
    if len(actuated) < 2:
        raise _fail(
            path, f"{len(actuated)} actuated joints: a spatial robot needs n >= 2", "mjcf.actuated"
        )
    for name in actuated:
        try:
            j = model.joint(name)
        except KeyError:
            raise _fail(path, f"no joint {name!r} (mjcf.actuated)", "mjcf.actuated") from None
        if int(j.type[0]) != int(mujoco.mjtJoint.mjJNT_HINGE):
            raise _fail(
                path,
                f"joint {name!r} is not a hinge: the spatial model takes hinges only",
                "mjcf.actuated",
            )
        b = int(j.bodyid[0])
        while b not in (0, root):
            b = int(model.body_parentid[b])
        if b != root:
            raise _fail(
                path,
                f"joint {name!r} is not in the subtree of {model.body(root).name!r}",
                "mjcf.actuated",
            )
    if np.any(model.opt.gravity != 0):
        raise _fail(
            path, f"gravity is {tuple(model.opt.gravity)}: a free-floating robot needs zero gravity"
        )
    return SpatialRobot(path, base, model.body(root).name, tuple(actuated))


class _Probe:
    """I_lock, Sigma (body frame) of a compiled model at any posture and attitude."""

    def __init__(self, model: mujoco.MjModel, robot: SpatialRobot) -> None:
        self.model, self.data = model, mujoco.MjData(model)
        jb = model.joint(robot.base)
        self.qadr_base = int(jb.qposadr[0])
        self.dadr_base = int(jb.dofadr[0])
        self.qadr = [int(model.joint(n).qposadr[0]) for n in robot.actuated]
        self.dadr = [int(model.joint(n).dofadr[0]) for n in robot.actuated]
        self.body = model.body(robot.base_body).id
        self.mat = np.zeros((3, model.nv))

    def __call__(self, phi, quat=(1.0, 0.0, 0.0, 0.0), pos=(0.0, 0.0, 0.0)):
        """(I_lock, Sigma, largest |translational column|) in the body frame [kg m^2, kg m]."""
        d = self.data
        d.qpos[:] = self.model.qpos0
        d.qpos[self.qadr_base : self.qadr_base + 3] = pos
        d.qpos[self.qadr_base + 3 : self.qadr_base + 7] = quat
        d.qpos[self.qadr] = phi
        mujoco.mj_forward(self.model, d)
        mujoco.mj_angmomMat(self.model, d, self.mat, self.body)
        Rt = qmat(np.asarray(quat, float)).T
        a = self.dadr_base
        inertia = Rt @ self.mat[:, a + 3 : a + 6]
        coupling = Rt @ self.mat[:, self.dadr]
        return inertia, coupling, float(np.max(np.abs(self.mat[:, a : a + 3])))


def _values(inertia: np.ndarray, coupling: np.ndarray) -> np.ndarray:
    return np.concatenate([[inertia[r, s] for r, s in INERTIA_ENTRIES], coupling.ravel()])


def spatial_map(model: mujoco.MjModel, robot: SpatialRobot) -> SpatialMap:
    """Fit and check I_lock and Sigma of a checked spatial robot (module docstring).

    Raises
    ------
    MjcfError
        if the fit misses MuJoCo by more than :data:`FIT_TOL` off its grid, or I_lock is not
        positive definite on it.
    """
    probe = _Probe(model, robot)
    n = len(robot.actuated)
    grid = 2 * np.pi * np.arange(N_BASIS) / N_BASIS
    Y = np.zeros((*(N_BASIS,) * n, 6 + 3 * n))
    for idx in np.ndindex(*(N_BASIS,) * n):
        inertia, coupling, _ = probe(grid[list(idx)])
        if np.linalg.eigvalsh(inertia)[0] <= 0:
            raise _fail(
                robot.path, "the locked inertia is not positive definite: give the bodies mass"
            )
        Y[idx] = _values(inertia, coupling)
    # the 5-point grid interpolates the 5 basis functions exactly: invert it joint by joint
    P = np.linalg.inv(hinge_basis(grid)[0])  # (5 coefficients, 5 samples)
    coef = Y
    for j in range(n):
        coef = np.moveaxis(np.tensordot(P, coef, axes=([1], [j])), 0, j)
    jr = [model.joint(name) for name in robot.actuated]
    smap = SpatialMap(
        joints=robot.actuated,
        coef=coef.reshape(N_BASIS**n, -1),
        lower=tuple(float(j.range[0]) if j.limited[0] else -np.inf for j in jr),
        upper=tuple(float(j.range[1]) if j.limited[0] else np.inf for j in jr),
        source=robot.path.name,
    )
    _check(probe, robot, smap, float(np.max(np.abs(Y[..., :3]))))
    return smap


def _check(probe: _Probe, robot: SpatialRobot, smap: SpatialMap, scale: float) -> None:
    rng = np.random.default_rng(1)
    quats = haar_quaternions(rng, _N_CHECK)
    worst, where = 0.0, None
    for q in quats:
        phi = rng.uniform(-np.pi, np.pi, len(robot.actuated))
        inertia, coupling, trans = probe(phi, q, rng.uniform(-2, 2, 3))
        I_fit, S_fit = smap.inertia_and_coupling(phi)
        err = max(
            float(np.max(np.abs(inertia - I_fit))), float(np.max(np.abs(coupling - S_fit))), trans
        )
        if err > worst:
            worst, where = err, phi
    if worst > FIT_TOL * scale:
        raise _fail(
            robot.path,
            f"the angular momentum is not that of a tree of rigid bodies on hinges: I_lock, "
            f"Sigma fitted on (1, cos, sin, cos 2x, sin 2x) per hinge miss MuJoCo's "
            f"mj_angmomMat by {worst:.3g} kg m^2 (allowed {FIT_TOL:g} x {scale:.3g}) at "
            f"{robot.actuated} = {np.round(where, 3).tolist()}",
        )


@functools.lru_cache(maxsize=16)
def _load(path: Path, stamp: float, base: str, actuated: tuple[str, ...]):
    model = compile_spec(load_spec(path), path)
    robot = inspect_spatial(model, path, base, actuated)
    return model, robot, spatial_map(model, robot)


def load_spatial(
    path: str | Path, base: str, actuated: tuple[str, ...]
) -> tuple[mujoco.MjModel, SpatialRobot, SpatialMap]:
    """The compiled model, the checked robot and its :class:`SpatialMap` of an MJCF file
    (cached per file version). Registers the compiled holonomy with the core where numba is
    installed (:func:`vcc_mj.multibody.spatial_compiled.install`)."""
    # imported here: importing this module (vcc_mj.envs does) does not import numba (0.45 s)
    from . import spatial_compiled

    spatial_compiled.install()
    p = resolve_path(path)
    return _load(p, p.stat().st_mtime, base, tuple(actuated))


@dataclass(frozen=True)
class Stiffness:
    """The velocity servos' stiffness against the step over postures.

    Attributes
    ----------
    ratio
        the worst kv h / I_eff [-] (RK4 is stable below 2.785, Euler below 2).
    inertia
        the softest mode of the joints' effective inertia there [kg m^2].
    posture
        the joint values where it is softest [rad].
    joint
        the joint with the largest share of that mode.
    """

    ratio: float
    inertia: float
    posture: tuple[float, ...]
    joint: str


def effective_inertia(model: mujoco.MjModel, robot: SpatialRobot, phi) -> np.ndarray:
    """The joints' effective inertia at phi: the Schur complement M_pp - M_pb M_bb^-1 M_bp of
    the mass matrix over the free base (n, n) [kg m^2] (attitude-free: the mass matrix of a
    free-floating tree does not depend on the base's pose)."""
    return _schur(_Probe(model, robot), [phi])[0]


def _schur(probe: _Probe, postures) -> np.ndarray:
    """:func:`effective_inertia` at each of ``postures`` (k, n) (k, n, n), on one probe (its
    MjData reused), the Schur complements in one batch."""
    model, d = probe.model, probe.data
    M = np.zeros((len(postures), model.nv, model.nv))
    for i, phi in enumerate(postures):
        d.qpos[:] = model.qpos0
        d.qpos[probe.qadr_base : probe.qadr_base + 3] = 0.0
        d.qpos[probe.qadr_base + 3 : probe.qadr_base + 7] = (1.0, 0.0, 0.0, 0.0)
        d.qpos[probe.qadr] = phi
        mujoco.mj_forward(model, d)
        mujoco.mj_fullM(model, d, M[i])
    b = list(range(probe.dadr_base, probe.dadr_base + 6))
    p = probe.dadr
    Mbb, Mbp, Mpp = M[:, b][:, :, b], M[:, b][:, :, p], M[:, p][:, :, p]
    return Mpp - np.swapaxes(Mbp, -1, -2) @ np.linalg.solve(Mbb, Mbp)


def servo_stiffness(
    model: mujoco.MjModel, robot: SpatialRobot, kv: float, h: float, postures=None, points: int = 9
) -> Stiffness:
    """kv h / I_eff at its worst over ``postures`` (k, n) [rad] (default: a ``points``^n grid
    of the joints' ranges, or of [-pi, pi] for an unlimited joint) (see :class:`Stiffness`)."""
    if postures is None:
        axes = []
        for name in robot.actuated:
            j = model.joint(name)
            lo, hi = j.range if j.limited[0] else (-np.pi, np.pi)
            axes.append(np.linspace(lo, hi, points))
        postures = itertools.product(*axes)
    postures = [tuple(float(x) for x in phi) for phi in postures]
    w, V = np.linalg.eigh(_schur(_Probe(model, robot), postures))
    k = int(np.argmin(w[:, 0]))  # the first of the softest, as a loop over them would keep
    inertia, mode = float(w[k, 0]), V[k, :, 0]
    return Stiffness(
        kv * h / inertia, inertia, postures[k], robot.actuated[int(np.argmax(np.abs(mode)))]
    )


__all__ = [
    "FIT_TOL",
    "SpatialRobot",
    "Stiffness",
    "effective_inertia",
    "inspect_spatial",
    "load_spatial",
    "servo_stiffness",
    "spatial_map",
]
