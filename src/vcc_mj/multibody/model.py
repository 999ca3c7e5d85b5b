"""MJCF models of the hopping and space robots, parameterised from the YAML config.

The MJCF files in ``assets/mjcf/`` hold the paper's values so that they open as they are in
MuJoCo's viewer. :func:`build_spec` loads the scene of a config's system and overwrites, through
:class:`mujoco.MjSpec`, every value that depends on a parameter (masses, inertias, joint and mass
positions, the geometry that shows them) and every numerical setting of the config's ``mujoco:``
section: the config is the one source of truth. The builder holds no controller state, so the
same model serves the closed loop (:mod:`vcc_mj.multibody.sim`), videos and batch sweeps.

:class:`RobotHandles` gives named access to the model: q in the paper's coordinate order, the
velocity-servo inputs, the angular momentum about the centre of mass and the centre of mass.
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
from numpy.typing import ArrayLike

from ..config import COORDINATES, Config
from ..errors import ConfigError

#: systems with a multibody model
SYSTEMS = ("hopping_robot", "space_robot")

#: the base (floating) body of both robots: the robot's body (M, J) of the paper
BASE_BODY = "base"
#: joints of the planar floating base, in qpos order
BASE_JOINTS = ("base_x", "base_y", "theta")
#: actuator names = the reduced model's input names, in input order
ACTUATORS: dict[str, tuple[str, str]] = {
    "hopping_robot": ("l_dot", "psi_dot"),
    "space_robot": ("psi1_dot", "psi2_dot"),
}
#: bodies that carry a point mass (their tiny rotational inertia is mujoco.point_inertia)
POINT_BODIES: dict[str, tuple[str, ...]] = {
    "hopping_robot": ("upper_leg", "lower_leg"),
    "space_robot": ("arm1", "arm2"),
}
#: a site or body a camera can follow (the base CG); the MJCF also has a "track" camera
TRACK_SITE = "base_cg"

INTEGRATORS = {
    "Euler": mujoco.mjtIntegrator.mjINT_EULER,
    "RK4": mujoco.mjtIntegrator.mjINT_RK4,
    "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
    "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
}


def mjcf_dir() -> Path:
    """Folder of the shipped MJCF files (``assets/mjcf`` of the repository)."""
    return Path(str(resources.files("vcc_mj.assets_mjcf")))


def robot_path(system: str) -> Path:
    """The robot's own MJCF file (bodies, joints, actuators, sensors)."""
    return mjcf_dir() / f"{_check_system(system)}.xml"


def scene_path(system: str) -> Path:
    """The scene MJCF (includes the robot; options, light, backdrop)."""
    return mjcf_dir() / f"scene_{_check_system(system)}.xml"


def _check_system(system: str) -> str:
    if system not in SYSTEMS:
        raise ConfigError(
            f"system = {system!r} has no multibody model: choose one of {', '.join(SYSTEMS)}"
        )
    return system


# ----------------------------------------------------------------------------------------------
# Layout: every parameter-dependent value of the MJCF, as a function of the paper's parameters.
# The MJCF files hold layout(paper params); tests/test_mujoco_model.py checks that they do.
def layout(system: str, params: dict[str, float], point_inertia: float) -> dict[str, Any]:
    """Parameter-dependent values of the model, by element kind and name.

    Returns a mapping with keys ``body`` (name -> mass, inertia, ipos, pos), ``geom`` (name ->
    size, fromto or pos), ``site`` and ``camera`` (name -> pos). Visual sizes scale with the
    robot's lengths; they carry no mass.
    """
    p = {k: float(v) for k, v in params.items()}
    pi3 = [point_inertia] * 3
    if _check_system(system) == "hopping_robot":
        M, J, r, m1, m2, d = (p[k] for k in ("M", "J", "r", "m1", "m2", "d"))
        hy = max(r, 0.25 * d)  # body box reaches the waist; still visible when r = 0
        return {
            "body": {
                "base": {"mass": M, "inertia": [J, J, J], "ipos": [0, 0, 0]},
                # waist at distance r from the body CG, on the body's -y axis
                "upper_leg": {"pos": [0, -r, 0], "mass": m2, "inertia": pi3, "ipos": [d, 0, 0]},
                # the slide's zero is the upper leg's end: tip at 2d + l from the waist
                "lower_leg": {"pos": [2 * d, 0, 0], "mass": m1, "inertia": pi3, "ipos": [0, 0, 0]},
            },
            "geom": {
                "base_box": {"size": [0.6 * hy, hy, 0.15 * hy]},
                "upper_leg_capsule": {"fromto": [0, 0, 0, 2 * d, 0, 0], "size": [0.06 * d]},
                "m2_sphere": {"pos": [d, 0, 0], "size": [0.1 * d]},
                "lower_leg_capsule": {"fromto": [-2 * d, 0, 0, 0, 0, 0], "size": [0.035 * d]},
                "foot_sphere": {"size": [0.15 * d]},
            },
            "site": {},
            "camera": {"track": {"pos": [0, 0, 8 * d]}},
        }
    M, J, r, m1, m2, l1, l2 = (p[k] for k in ("M", "J", "r", "m1", "m2", "l1", "l2"))
    s = 0.5 * (l1 + l2)
    hx = max(r, 0.2 * s)
    return {
        "body": {
            "base": {"mass": M, "inertia": [J, J, J], "ipos": [0, 0, 0]},
            # hinges on opposite sides of the body CG (eq. 50: the 4 r^2 term)
            "arm1": {"pos": [r, 0, 0], "mass": m1, "inertia": pi3, "ipos": [l1, 0, 0]},
            "arm2": {"pos": [-r, 0, 0], "mass": m2, "inertia": pi3, "ipos": [l2, 0, 0]},
        },
        "geom": {
            "base_box": {"size": [hx, 0.6 * hx, 0.15 * hx]},
            "arm1_capsule": {"fromto": [0, 0, 0, l1, 0, 0], "size": [0.05 * s]},
            "tip1_sphere": {"pos": [l1, 0, 0], "size": [0.12 * s]},
            "arm2_capsule": {"fromto": [0, 0, 0, l2, 0, 0], "size": [0.05 * s]},
            "tip2_sphere": {"pos": [l2, 0, 0], "size": [0.12 * s]},
        },
        "site": {"tip1": {"pos": [l1, 0, 0]}, "tip2": {"pos": [l2, 0, 0]}},
        "camera": {"track": {"pos": [0, 0, 7 * s]}},
    }


def _set(element: Any, attr: str, value: Any) -> None:
    setattr(element, attr, np.asarray(value, float) if np.ndim(value) else float(value))


def build_spec(cfg: Config) -> mujoco.MjSpec:
    """The MJCF scene of ``cfg.system`` with the config's parameters and numerical settings.

    Parameters
    ----------
    cfg
        validated scenario of the hopping or the space robot.

    Returns
    -------
    mujoco.MjSpec
        uncompiled; :func:`build_model` compiles it.
    """
    system = _check_system(cfg.system)
    mj = cfg.mujoco
    spec = mujoco.MjSpec.from_file(str(scene_path(system)))
    spec.modelname = cfg.scenario
    spec.option.timestep = float(mj["timestep"])
    spec.option.integrator = INTEGRATORS[mj["integrator"]]
    spec.option.gravity = np.zeros(3)  # in flight: the posture changes only through the joints
    lay = layout(system, cfg.params, mj["point_inertia"])
    for name, values in lay["body"].items():
        body = spec.body(name)
        for attr, v in values.items():
            _set(body, attr, v)
    for kind in ("geom", "site", "camera"):
        for name, values in lay[kind].items():
            element = getattr(spec, kind)(name)
            for attr, v in values.items():
                if attr == "size":
                    size = np.zeros(3)
                    size[: len(v)] = v
                    v = size
                _set(element, attr, v)
    kv, u_max = float(mj["kv"]), float(mj["u_max"])
    for name in ACTUATORS[system]:
        act = spec.actuator(name)
        act.set_to_velocity(kv=kv)
        act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
        act.ctrlrange = np.array([-u_max, u_max])
    return spec


def build_model(cfg: Config) -> mujoco.MjModel:
    """Compiled :class:`mujoco.MjModel` of the config's robot (see :func:`build_spec`)."""
    return build_spec(cfg).compile()


# ----------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class RobotHandles:
    """Named access to a compiled robot model, in the reduced model's coordinate order.

    Attributes
    ----------
    system
        ``hopping_robot`` or ``space_robot``.
    coordinates
        names of q: hopping (l, psi, theta), space (psi1, psi2, theta); the joints have these names.
    qpos_index, dof_index
        addresses of q in ``qpos`` and of q_dot in ``qvel``.
    base_dofs
        dofs of the floating base (base_x, base_y, theta) in ``qvel``.
    actuator_ids
        velocity servos in input order (u1, u2).
    base_body
        id of the base body (its subtree is the whole robot).
    point_bodies
        ids of the point-mass bodies.
    """

    system: str
    coordinates: tuple[str, ...]
    qpos_index: np.ndarray
    dof_index: np.ndarray
    base_dofs: np.ndarray
    actuator_ids: np.ndarray
    base_body: int
    point_bodies: np.ndarray

    @classmethod
    def from_model(cls, model: mujoco.MjModel, system_name: str) -> RobotHandles:
        """Look the named elements up once."""
        system = _check_system(system_name)
        coords = COORDINATES[system]
        joints = [model.joint(c) for c in coords]
        base = [model.joint(n) for n in BASE_JOINTS]
        return cls(
            system=system,
            coordinates=coords,
            qpos_index=np.array([int(j.qposadr[0]) for j in joints]),
            dof_index=np.array([int(j.dofadr[0]) for j in joints]),
            base_dofs=np.array([int(j.dofadr[0]) for j in base]),
            actuator_ids=np.array([model.actuator(n).id for n in ACTUATORS[system]]),
            base_body=model.body(BASE_BODY).id,
            point_bodies=np.array([model.body(n).id for n in POINT_BODIES[system]]),
        )

    # ---- state --------------------------------------------------------------------------------
    def read_q(self, data: mujoco.MjData) -> np.ndarray:
        """q = (q1, q2, theta) from ``qpos``, shape (3,)."""
        return data.qpos[self.qpos_index]

    def read_qdot(self, data: mujoco.MjData) -> np.ndarray:
        """q_dot from ``qvel``, shape (3,)."""
        return data.qvel[self.dof_index]

    def write_u(self, data: mujoco.MjData, u: ArrayLike) -> None:
        """Velocity-servo set points u = (q1_dot, q2_dot) into ``ctrl``."""
        data.ctrl[self.actuator_ids] = u

    def set_state(
        self, model: mujoco.MjModel, data: mujoco.MjData, q: ArrayLike, q1_dot: ArrayLike
    ) -> None:
        """Put the robot at q with joint speeds q1_dot and zero linear and angular momentum.

        The base velocities (x_dot, y_dot, theta_dot) are solved from MuJoCo's own mass matrix:
        the generalised momenta of the base dofs are the robot's linear momentum and its angular
        momentum, and they are set to zero. The base position is placed so that the centre of
        mass is at the origin. ``data.time`` and ``ctrl`` are reset.
        """
        mujoco.mj_resetData(model, data)
        data.qpos[self.qpos_index] = q
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        c = data.subtree_com[self.base_body]
        data.qpos[model.joint("base_x").qposadr[0]] -= c[0]
        data.qpos[model.joint("base_y").qposadr[0]] -= c[1]
        act = self.dof_index[:2]
        data.qvel[act] = q1_dot
        mujoco.mj_forward(model, data)
        Mfull = np.zeros((model.nv, model.nv))
        mujoco.mj_fullM(model, data, Mfull)
        b = self.base_dofs
        data.qvel[b] = -np.linalg.solve(Mfull[np.ix_(b, b)], Mfull[np.ix_(b, act)] @ data.qvel[act])
        data.ctrl[self.actuator_ids] = q1_dot
        mujoco.mj_forward(model, data)

    # ---- momentum and centre of mass ------------------------------------------------------------
    def update_com_quantities(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        """Recompute, from qpos and qvel only, what :meth:`angular_momentum` and :meth:`com` read.

        After ``mj_step`` the derived quantities in ``data`` belong to the state before the step;
        this brings them to the current state (kinematics, com positions and velocities,
        ``mj_subtreeVel``) without touching the state.
        """
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        mujoco.mj_comVel(model, data)
        mujoco.mj_subtreeVel(model, data)

    def angular_momentum(
        self, model: mujoco.MjModel, data: mujoco.MjData, *, update: bool = True
    ) -> float:
        """z angular momentum of the whole robot about its centre of mass [kg m^2/s].

        MuJoCo's own ``subtree_angmom`` of the base body (``mj_subtreeVel``). The reduced model's
        A(q) q_dot equals m0 times this (paper normalisation, ``momentum_scale``).
        ``update=False`` reads the values last computed (e.g. right after ``mj_forward``).
        """
        if update:
            self.update_com_quantities(model, data)
        return float(data.subtree_angmom[self.base_body, 2])

    def com(self, data: mujoco.MjData) -> np.ndarray:
        """Centre of mass of the robot [m], shape (3,), as last computed (``subtree_com``).

        Valid after ``mj_forward`` or :meth:`angular_momentum` / :meth:`update_com_quantities`.
        """
        return data.subtree_com[self.base_body].copy()

    def base_share(self, model: mujoco.MjModel, data: mujoco.MjData) -> float:
        """J_eff |theta_dot|: the angular momentum the base body alone carries about the system CG.

        J_eff = J + M |p_B - c|^2 is the base body's moment of inertia about the system centre
        of mass c (p_B its own CG), theta_dot its angular speed. The denominator of
        ``relative_momentum_drift``. Reads the values last computed (see :meth:`com`).
        """
        b = self.base_body
        rel = data.xipos[b, :2] - data.subtree_com[b, :2]
        J_eff = model.body_inertia[b, 2] + model.body_mass[b] * float(rel @ rel)
        return float(J_eff * abs(data.qvel[self.base_dofs[2]]))

    def point_inertia_momentum_bound(self, model: mujoco.MjModel, data: mujoco.MjData) -> float:
        """Sum over point-mass bodies of I_p |omega_z|: their rotational share of the momentum.

        The paper's point masses have no rotational inertia; MuJoCo needs a tiny positive one,
        which adds at most this much to the angular momentum. Reads ``cvel`` as last computed.
        """
        ids = self.point_bodies
        return float(np.sum(model.body_inertia[ids, 2] * np.abs(data.cvel[ids, 2])))


__all__ = [
    "ACTUATORS",
    "BASE_BODY",
    "BASE_JOINTS",
    "INTEGRATORS",
    "POINT_BODIES",
    "SYSTEMS",
    "TRACK_SITE",
    "RobotHandles",
    "build_model",
    "build_spec",
    "layout",
    "mjcf_dir",
    "robot_path",
    "scene_path",
]
