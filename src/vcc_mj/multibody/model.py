"""MJCF models of the hopping and space robots, parameterised from the YAML config.

The robots live in ``assets/robots/<system>/`` (one folder per robot, as in MuJoCo Menagerie: the
robot file, a ``scene.xml`` that includes it, and a README with the parameter table). The files
hold the paper's values, so they open as they are in MuJoCo's viewer. :func:`build_spec` loads the
scene of a config's system, sets the config's ``mujoco:`` settings (timestep, integrator, servo
gain and range) and writes the config's parameters through the one path
:mod:`vcc_mj.multibody.params` (:func:`~vcc_mj.multibody.params.physical_fields` and
:func:`~vcc_mj.multibody.params.apply_fields`, the same functions a batch sweep uses); the visual
geometry follows the physical fields. The builder holds no controller state, so the same model
serves the closed loop, videos and batch sweeps.

:class:`RobotHandles` gives named access to the model: q in the paper's coordinate order, the
velocity-servo inputs, the angular momentum about the centre of mass and the centre of mass.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np
from numpy.typing import ArrayLike

from .. import robots
from ..robots.base import assets_root
from .mjcf import build_spec as build_mjcf_spec
from .mjcf import robot_of
from .params import apply_fields, check_system, multibody_of, physical_fields, visual_fields
from .sensors import add_work_sensors
from .servo import INTEGRAL_SUFFIX, INTEGRATORS, set_servo
from .source import ModelSource


def mjcf_dir() -> Path:
    """Folder of the shipped robots (``assets/robots`` of the repository): one folder each."""
    return assets_root()


def robot_dir(system: str) -> Path:
    """The robot's folder: ``<system>.xml``, ``scene.xml`` and ``README.md``."""
    return robots.get(check_system(system)).assets_dir()


def robot_path(system: str) -> Path:
    """The robot's own MJCF file (bodies, joints, actuators, sensors)."""
    return robots.get(check_system(system)).robot_path()


def scene_path(system: str) -> Path:
    """The scene MJCF (includes the robot; options, light, backdrop)."""
    return robots.get(check_system(system)).scene_path()


def build_spec(cfg: ModelSource) -> mujoco.MjSpec:
    """The MJCF scene of ``cfg.system`` with the config's parameters and numerical settings.

    Parameters
    ----------
    cfg
        validated scenario of the hopping or the space robot.

    Returns
    -------
    mujoco.MjSpec
        uncompiled; :func:`build_model` compiles it. Its physical fields are
        :func:`~vcc_mj.multibody.params.physical_fields` of ``cfg.params``, its visual geometry
        :func:`~vcc_mj.multibody.params.visual_fields` of those; everything else is the MJCF's.
    """
    robot = robots.get(cfg.system)
    if robot.from_mjcf:  # the user's file as it is, with the config's numerical settings
        spec = build_mjcf_spec(cfg)
        add_work_sensors(spec, robot_of(cfg).actuated)  # the joints' torques and work
        return spec
    system = check_system(cfg.system)
    names = multibody_of(system)
    mj = cfg.sections.mujoco
    spec = mujoco.MjSpec.from_file(str(scene_path(system)))
    spec.modelname = cfg.scenario
    spec.option.timestep = mj.timestep
    spec.option.integrator = INTEGRATORS[mj.integrator]
    # in orbit no gravity; in a hop (flight:) gravity along -y, the plane's vertical. Uniform
    # gravity exerts no torque about the centre of mass: the posture still changes only through
    # the joints, and the centre of mass flies a parabola
    flight = cfg.sections.flight
    g = 0.0 if flight is None else flight.gravity
    spec.option.gravity = np.array([0.0, -g, 0.0])
    # the simulated robot: the controller's params unless plant.params says otherwise
    fields = physical_fields(system, cfg.plant_params, mj.point_inertia)
    visuals = visual_fields(system, fields, spec)  # scaled from the MJCF's own values
    apply_fields(spec, fields)
    apply_fields(spec, visuals)
    for name in names.actuators:
        set_servo(spec, spec.actuator(name), mj)
    plant = cfg.sections.plant
    for name in robot.coordinate_names()[: robot.n_joints]:  # the actuated joints
        joint = spec.joint(name)
        # MjsJoint.damping is [linear, quadratic, cubic] in MuJoCo 4: viscous is the first
        joint.damping = np.array([plant.joint_damping, 0.0, 0.0])
        joint.armature = plant.armature
        joint.frictionloss = plant.friction
    add_work_sensors(spec, robot.coordinate_names()[: robot.n_joints])
    return spec


def build_model(cfg: ModelSource) -> mujoco.MjModel:
    """Compiled :class:`mujoco.MjModel` of the config's robot (see :func:`build_spec`), its
    constraint stage off where the model has nothing for it (:func:`skip_empty_constraints`)."""
    return skip_empty_constraints(build_spec(cfg).compile())


def skip_empty_constraints(model: mujoco.MjModel) -> mujoco.MjModel:
    """Disable MuJoCo's constraint stage on a model that can have no constraint at all.

    No geom can collide (``contype`` and ``conaffinity`` all zero), no equality, no joint or
    tendon limit, no friction loss: then every step would build an empty constraint problem and
    call the solver on it, ~15 % of an RK4 step of the paper robots. Disabling the stage leaves
    every state bit for bit the same (tests/test_mujoco_model.py). A model with any of these (a
    user's MJCF, ``plant.friction`` > 0) keeps the stage on.
    """
    can_collide = bool(np.any(model.geom_contype) or np.any(model.geom_conaffinity))
    has_any = (
        can_collide
        or model.neq > 0
        or bool(np.any(model.jnt_limited))
        or bool(np.any(model.tendon_limited))
        or bool(np.any(model.dof_frictionloss > 0))
        or bool(np.any(model.tendon_frictionloss > 0))
        or model.nflex > 0
    )
    if not has_any:
        model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONSTRAINT)
    return model


def _integral_ids(model: mujoco.MjModel, inputs: tuple[str, ...]) -> np.ndarray:
    """Ids of the servos' integral parts (``mujoco.ki`` > 0) in input order; empty if none."""
    ids = [
        mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, n + INTEGRAL_SUFFIX) for n in inputs
    ]
    return np.array([i for i in ids if i >= 0], np.intp)


def mjcf_text(cfg: ModelSource) -> str:
    """The MJCF of the model :func:`build_model` compiles, in one file (the scene with its robot
    included); MuJoCo's writer keeps 6 significant digits of each number."""
    spec = build_spec(cfg)
    spec.compile()  # MjSpec.to_xml writes a compiled spec
    return spec.to_xml()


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
    integral_ids: np.ndarray = field(default_factory=lambda: np.zeros(0, np.intp))

    @classmethod
    def for_config(cls, model: mujoco.MjModel, cfg: ModelSource) -> RobotHandles:
        """The handles of a config's model: by the paper robots' names, or for ``system:
        mjcf`` by the joints the config names (:meth:`from_names`)."""
        if not robots.get(cfg.system).from_mjcf:
            return cls.from_model(model, cfg.system)
        robot = robot_of(cfg)
        return cls.from_names(
            model,
            robot.actuated,
            robot.base,
            tuple(robot.actuator_name(i) for i in range(len(robot.actuated))),
            robot.base_body,
        )

    @classmethod
    def from_names(
        cls,
        model: mujoco.MjModel,
        actuated: tuple[str, ...],
        base: tuple[str, str, str],
        actuators: tuple[str, ...],
        base_body: str,
    ) -> RobotHandles:
        """Handles of any planar robot: q = (actuated joints, base hinge), no point masses."""
        joints = [model.joint(n) for n in (*actuated, base[2])]
        return cls(
            system="mjcf",
            coordinates=(*actuated, "theta"),
            qpos_index=np.array([int(j.qposadr[0]) for j in joints]),
            dof_index=np.array([int(j.dofadr[0]) for j in joints]),
            base_dofs=np.array([int(model.joint(n).dofadr[0]) for n in base]),
            actuator_ids=np.array([model.actuator(n).id for n in actuators]),
            base_body=model.body(base_body).id,
            point_bodies=np.zeros(0, int),
            integral_ids=_integral_ids(model, actuators),
        )

    @classmethod
    def from_model(cls, model: mujoco.MjModel, system_name: str) -> RobotHandles:
        """Look the named elements up once."""
        system = check_system(system_name)
        names = multibody_of(system)
        coords = robots.get(system).coordinate_names()
        joints = [model.joint(c) for c in coords]
        base = [model.joint(n) for n in names.base_joints]
        return cls(
            system=system,
            coordinates=coords,
            qpos_index=np.array([int(j.qposadr[0]) for j in joints]),
            dof_index=np.array([int(j.dofadr[0]) for j in joints]),
            base_dofs=np.array([int(j.dofadr[0]) for j in base]),
            actuator_ids=np.array([model.actuator(n).id for n in names.actuators]),
            base_body=model.body(names.base_body).id,
            point_bodies=np.array([model.body(n).id for n in names.point_bodies]),
            integral_ids=_integral_ids(model, names.actuators),
        )

    # ---- state --------------------------------------------------------------------------------
    def read_q(self, data: mujoco.MjData) -> np.ndarray:
        """q = (actuated joints, theta) from ``qpos``, shape (n_q,)."""
        return data.qpos[self.qpos_index]

    def read_qdot(self, data: mujoco.MjData) -> np.ndarray:
        """q_dot from ``qvel``, shape (n_q,)."""
        return data.qvel[self.dof_index]

    def write_u(self, data: mujoco.MjData, u: ArrayLike) -> None:
        """Velocity-servo set points u = (q1_dot, q2_dot) into ``ctrl`` (and into the servos'
        integral parts, if any)."""
        data.ctrl[self.actuator_ids] = u
        if len(self.integral_ids):
            data.ctrl[self.integral_ids] = u

    def set_state(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        q: ArrayLike,
        q1_dot: ArrayLike,
        angular_momentum: float = 0.0,
        com_velocity: tuple[float, float] = (0.0, 0.0),
    ) -> None:
        """Put the robot at q with joint speeds q1_dot, the centre of mass moving at
        ``com_velocity`` [m/s] (zero: no linear momentum) and the given angular momentum about
        its centre of mass [kg m^2/s].

        The base velocities (x_dot, y_dot, theta_dot) are solved from MuJoCo's own mass matrix:
        the generalised momenta of the base dofs are the robot's linear momentum and its angular
        momentum about the base hinge, which equals the one about the centre of mass when the
        linear momentum is zero. The base position is placed so that the centre of mass is at
        the origin. ``data.time`` and ``ctrl`` are reset.
        """
        mujoco.mj_resetData(model, data)
        data.qpos[self.qpos_index] = q
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        c = data.subtree_com[self.base_body]
        # the base slides by address (their names are the MJCF's)
        slide_x, slide_y = (int(model.dof_jntid[d]) for d in self.base_dofs[:2])
        data.qpos[model.jnt_qposadr[slide_x]] -= c[0]
        data.qpos[model.jnt_qposadr[slide_y]] -= c[1]
        act = self.dof_index[:-1]  # the actuated joints: all but the base hinge
        data.qvel[act] = q1_dot
        mujoco.mj_forward(model, data)
        Mfull = np.zeros((model.nv, model.nv))
        mujoco.mj_fullM(model, data, Mfull)
        b = self.base_dofs
        momenta = np.array([0.0, 0.0, float(angular_momentum)])  # (p_x, p_y, L) of the base dofs
        rhs = momenta - Mfull[np.ix_(b, act)] @ data.qvel[act]
        data.qvel[b] = np.linalg.solve(Mfull[np.ix_(b, b)], rhs)
        # the base slides carry every body: adding a velocity to them translates the whole robot,
        # which leaves the angular momentum about the centre of mass as it is
        data.qvel[b[0]] += float(com_velocity[0])
        data.qvel[b[1]] += float(com_velocity[1])
        self.write_u(data, q1_dot)
        # a filtered servo's set point (mujoco.setpoint_filter) starts at the joints' speeds
        adr = model.actuator_actadr[self.actuator_ids]
        data.act[adr[adr >= 0]] = np.asarray(q1_dot, float)[adr >= 0]
        if len(self.integral_ids):  # the integral parts start at the joints' positions
            adr = model.actuator_actadr[self.integral_ids]
            data.act[adr] = data.qpos[self.qpos_index[:-1]]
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
    "INTEGRATORS",
    "RobotHandles",
    "build_model",
    "build_spec",
    "mjcf_dir",
    "robot_dir",
    "robot_path",
    "scene_path",
    "skip_empty_constraints",
]
