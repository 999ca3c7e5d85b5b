"""The hopper's gait in MuJoCo: phases from the contacts, hop after hop.

Every physics step the foot's contact with the ground is read from MuJoCo's contacts
(``mj_contactForce``): touchdown is the first step with a foot contact of positive normal
force, lift-off the first state without one (never a clock), and the flight's momentum that
of the first state without a foot contact at all. After ``mj_step`` (RK4) the
contacts are those of the step's last stage, near the new state, but the sensors (``angmom``,
``com_vel``) and ``subtree_com`` are still those of the state before the step; so at a
lift-off or touchdown, in the flight until the foot has no contact left, and at every control
instant the new state is evaluated (``mj_forward``) before its contact force or its angular
momentum is read. In stance the spring's rate tells compression from thrust (its largest
compression is the switch). Any contact of the body or the leg with the ground is a fall.

The controllers, at the control rate:

- flight: the plan of :func:`vcc_mj.core.hopper_flight.plan_flight`, made again at every control
  instant from the measured state (the angular momentum L measured at lift-off -- constant in
  flight --, the joints, the centre of mass) until ``replan_until`` before the touchdown time,
  which the ballistic centre of mass and the planned touchdown posture give; then followed with
  joint position feedback. It lands the leg at Raibert's foot-placement angle and the body at
  the commanded attitude;
- stance: the leg held, then lengthened by the thrust stroke (hop height); the waist's rate by
  :class:`~vcc_mj.core.gait.StanceMomentumLaw` (the angular momentum towards zero);
- step edges: a stance whose foot contact normal tilts beyond ``GaitGains.edge_tilt`` is on a
  step's edge (:func:`foot_edge`), remembered; later footholds are moved off the edges met
  (:func:`~vcc_mj.core.gait.foothold_shift`): a round foot landing just beyond an edge sits on
  the higher step's corner and slides off it.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from typing import Any

import mujoco
import numpy as np

from ..core.gait import (
    GaitGains,
    HopCommand,
    StanceMomentumLaw,
    apex_of,
    foot_placement,
    foothold_shift,
    next_stroke,
)
from ..core.hopper_flight import (
    Flight,
    HopperBody,
    correct_flight,
    placement_angle,
    plan_flight,
    touchdown_time,
)
from ..multibody.params import apply_fields
from ..robots import get as get_robot
from ..robots.hopper import CONTACT, Phase
from .status import Reason, Status

ROBOT_NAME = "hopping_robot_foot"
#: the joints a gait trajectory samples: the floating base, the waist, the leg, the spring
TRAJECTORY_JOINTS = ("base_x", "base_y", "theta", "psi", "l", CONTACT.spring_joint)
#: the paper's hopping robot (configs/hopping_robot.yaml)
PAPER_PARAMS = {"M": 2.0, "J": 2.0 / 3.0, "r": 1.0, "m1": 0.5, "m2": 0.1, "d": 1.0}
POINT_INERTIA = 1e-9


@dataclass(frozen=True)
class Steps:
    """A rough ground: ``n`` steps ``width`` [m] wide side by side, the first centred at
    ``x0`` [m], the top of each at a height drawn uniformly in [-height, height] [m] by
    ``numpy.random.default_rng(seed)``; ``scene_rough.xml`` is ``Steps(0.05, 2026)``."""

    height: float = 0.05
    seed: int = 2026
    n: int = 180
    width: float = 0.6
    x0: float = -6.0

    def tops(self) -> np.ndarray:
        """The steps' top heights [m], in order along +x."""
        return np.random.default_rng(self.seed).uniform(-self.height, self.height, self.n)

    def centres(self) -> np.ndarray:
        """The steps' centres along x [m]."""
        return self.x0 + self.width * np.arange(self.n)


@dataclass(frozen=True)
class GaitOptions:
    """How a gait run is set up (:class:`GaitRun`, :func:`run_gait`), all but its commands.

    Attributes
    ----------
    rough
        ``scene_rough.xml``'s steps instead of the flat ground (ignored if ``steps`` is given).
    gravity
        along -y [m/s^2].
    gains
        the gait controller's gains (:class:`~vcc_mj.core.gait.GaitGains`).
    params
        the robot's parameters (M [kg], J [kg m^2], r [m], m1, m2 [kg], d [m]); None: the
        paper's (:data:`PAPER_PARAMS`).
    control_rate
        the controller's rate [Hz]: a set point is held for round(1 / (rate * timestep))
        physics steps.
    slip_bound
        a foot slip in a stance beyond this [m] is a fall.
    timestep
        the physics step [s]; None: the scene's (RK4 at 0.025 ms).
    steps
        a rough ground other than ``scene_rough.xml`` (:class:`Steps`); None: ``rough`` decides.
    record_every
        sample the state every that many control periods into
        :attr:`GaitResult.trajectory` (0: none).
    progress
        called with the simulated time [s] at every touchdown (None: not).
    """

    rough: bool = False
    gravity: float = 9.81
    gains: GaitGains = field(default_factory=GaitGains)
    params: Mapping[str, float] | None = None
    control_rate: float = 1000.0
    slip_bound: float = 0.05
    timestep: float | None = None
    steps: Steps | None = None
    record_every: int = 0
    progress: Callable[[float], None] | None = None


def _add_steps(spec: mujoco.MjSpec, steps: Steps) -> None:
    """Replace the flat scene's ground plane by ``steps`` (boxes 1 m deep in y that collide
    like the plane: with the foot, and with the body and legs as a fall)."""
    plane = spec.geom("ground")
    friction, conaffinity = np.array(plane.friction), int(plane.conaffinity)
    spec.delete(plane)
    half = 0.5 * steps.width
    for i, (x, top) in enumerate(zip(steps.centres(), steps.tops(), strict=True)):
        spec.worldbody.add_geom(
            name=f"step{i}",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            pos=[float(x), float(top) - 0.5, 0.0],
            size=[half, 0.5, 0.5],
            contype=0,
            conaffinity=conaffinity,
            friction=friction,
            condim=3,
            rgba=[0.35, 0.5, 0.3, 1.0],
        )


def build_hopper(
    params: Mapping[str, float] | None = None,
    *,
    rough: bool = False,
    gravity: float = 9.81,
    timestep: float | None = None,
    steps: Steps | None = None,
) -> mujoco.MjModel:
    """The hopper's MuJoCo model: ``scene.xml`` (flat) or ``scene_rough.xml``, the robot's
    parameters through its field map (paper values by default), gravity [m/s^2] along -y, the
    scene's timestep (RK4 at 0.05 ms) unless ``timestep`` [s] is given. ``steps``: the flat
    scene with its plane replaced by another rough ground (``rough`` is then ignored)."""
    robot = get_robot(ROBOT_NAME)
    scene = robot.assets_dir() / CONTACT.scenes[1 if rough and steps is None else 0]
    spec = mujoco.MjSpec.from_file(str(scene))
    if steps is not None:
        _add_steps(spec, steps)
    apply_fields(spec, robot.fields(params or PAPER_PARAMS, POINT_INERTIA))
    spec.option.gravity = np.array([0.0, -float(gravity), 0.0])
    if timestep is not None:
        spec.option.timestep = float(timestep)
    return spec.compile()


@dataclass
class Handles:
    """Addresses in a compiled hopper model."""

    qpos: dict[str, int]
    dof: dict[str, int]
    act: dict[str, int]
    foot_geom: int
    base_body: int
    foot_body: int
    robot_geoms: np.ndarray

    @classmethod
    def of(cls, m: mujoco.MjModel) -> Handles:
        names = ("base_x", "base_y", "theta", "psi", "l", CONTACT.spring_joint)
        robot_geoms = np.array(
            [g for g in range(m.ngeom) if m.geom_bodyid[g] != 0 and m.geom_contype[g]]
        )
        return cls(
            qpos={n: int(m.joint(n).qposadr[0]) for n in names},
            dof={n: int(m.joint(n).dofadr[0]) for n in names},
            act={n: m.actuator(n).id for n in ("l_dot", "psi_dot")},
            foot_geom=m.geom(CONTACT.foot_geom).id,
            base_body=m.body("base").id,
            foot_body=m.body(CONTACT.foot_body).id,
            robot_geoms=robot_geoms,
        )


def ground_contact(m: mujoco.MjModel, d: mujoco.MjData, h: Handles) -> tuple[float, int, bool]:
    """(normal force of the foot on the ground [N], the id of another robot geom touching the
    ground or -1, whether the foot has a contact at all), from MuJoCo's contacts of the last
    step. A foot contact of zero force is a separating one (the foot leaving)."""
    force = 0.0
    fell = -1
    touching = False
    f6 = np.zeros(6)
    if d.ncon == 0:
        return force, fell, touching
    for i in range(d.ncon):
        c = d.contact[i]
        g1, g2 = int(c.geom1), int(c.geom2)
        other = g2 if m.geom_bodyid[g1] == 0 else g1
        if m.geom_bodyid[g1] != 0 and m.geom_bodyid[g2] != 0:
            continue
        if other == h.foot_geom:
            touching = True
            mujoco.mj_contactForce(m, d, i, f6)
            force += float(f6[0])
        else:
            fell = other
    return force, fell, touching


def foot_edge(m: mujoco.MjModel, d: mujoco.MjData, h: Handles) -> tuple[float, float, int]:
    """The foot's contact with the ground of the largest normal force in the last step: (its
    normal's tilt from the vertical [rad], asin |n_x| in the plane of motion, the contact's x
    [m], +1 if the contact is on the foot centre's +x side else -1); (0, nan, 0) without one.
    On a step's corner or riser the contact is beside the foot's centre, on the higher step's
    side."""
    best, out = 0.0, (0.0, math.nan, 0)
    f6 = np.zeros(6)
    for i in range(d.ncon):
        c = d.contact[i]
        if h.foot_geom not in (int(c.geom1), int(c.geom2)):
            continue
        mujoco.mj_contactForce(m, d, i, f6)
        if f6[0] > best:
            x = float(c.pos[0])
            side = 1 if x > float(d.xpos[h.foot_body][0]) else -1
            best, out = float(f6[0]), (math.asin(min(abs(float(c.frame[0])), 1.0)), x, side)
    return out


@dataclass
class HopRecord:
    """One hop: from a lift-off (or the start) through its flight to the touchdown and the
    stance that follows. Angles [rad], lengths [m], times [s], momentum [kg m^2/s]."""

    hop: int
    command: dict[str, float]
    t_liftoff: float = math.nan
    #: L of the first state without a foot contact (the flight's; the flight plan starts from
    #: the lift-off state's, the first without a foot contact force)
    L_liftoff: float = math.nan
    #: L_liftoff minus the lift-off state's L: the separating contact's last effect [kg m^2/s]
    separation_impulse: float = math.nan
    speed: float = math.nan  # horizontal centre-of-mass speed in this flight
    apex_predicted: float = math.nan  # from the lift-off state (ballistic)
    apex: float = math.nan  # the highest centre of mass of this flight, measured
    flight_time_planned: float = math.nan
    t_touchdown: float = math.nan
    theta_cmd: float = math.nan
    leg_angle_cmd: float = math.nan
    theta_error: float = math.nan  # theta - theta_cmd at touchdown
    leg_angle_error: float = math.nan  # (theta + psi) - phi_cmd at touchdown
    #: max |L - L_liftoff| over this flight [kg m^2/s], and relative to max(|L_liftoff|, the
    #: body's share max (a / m0) |theta_dot|)
    momentum_deviation: float = math.nan
    momentum_drift: float = math.nan
    plan_solved: bool = False
    loop: float = math.nan  # the lift-off plan's loop amplitude [rad]
    stroke: float = math.nan  # the thrust stroke of the stance after this touchdown
    stance_time: float = math.nan
    foot_slip: float = math.nan  # the foot's largest horizontal travel in this stance
    #: the largest tilt of the foot's contact normal from the vertical in this stance [rad]
    #: (a step's edge: > GaitGains.edge_tilt)
    contact_tilt: float = math.nan
    #: the foothold's shift off the step edges met before this touchdown [m]
    foothold_shift: float = 0.0
    status: str = "ok"
    reason: str | None = None


@dataclass
class GaitResult:
    """The outcome of a gait run: per-hop records, the run's status and reason."""

    hops: list[HopRecord]
    status: Status
    reason: Reason | None
    message: str
    t_end: float
    wall_time_s: float = 0.0
    info: dict[str, Any] = field(default_factory=dict)
    #: sampled states by column (``run_gait(record_every=...)``): time [s], the joints of
    #: :data:`TRAJECTORY_JOINTS` [m, rad] and their rates (``qdot_<joint>``), the servo set
    #: points (``ctrl_l_dot`` [m/s], ``ctrl_psi_dot`` [rad/s]), the centre of mass (``com_x``,
    #: ``com_y`` [m]), its angular momentum ``L_z`` [kg m^2/s], the :class:`Phase` and the hop
    trajectory: dict[str, np.ndarray] = field(default_factory=dict)

    def touchdowns(self) -> list[HopRecord]:
        """The hops that reached their touchdown."""
        return [h for h in self.hops if not math.isnan(h.t_touchdown)]

    def table(self) -> list[dict[str, Any]]:
        return [asdict(h) for h in self.hops]


def _commands(commands: HopCommand | Sequence[HopCommand], n: int) -> list[HopCommand]:
    if isinstance(commands, HopCommand):
        return [commands] * n
    cmds = list(commands)
    return cmds + [cmds[-1]] * (n - len(cmds))


class GaitRun:
    """One gait run, a control period at a time: :meth:`control` is the gait controller (the
    servos' rate set points from the measured state and the controller's memory: the flight
    plan, the stance law, the thrust bias, the placement's integral), :meth:`advance` holds a
    set point for one control period of physics steps and detects the events (touchdown,
    lift-off, the spring's largest compression, a fall) at every step. :func:`run_gait` is
    ``while not run.done: run.advance(run.control())``; an environment may advance other set
    points (the controller then plans from the state they leave).

    Parameters as :func:`run_gait`; the run's :class:`GaitOptions` is :attr:`options`.
    """

    def __init__(
        self,
        commands: HopCommand | Sequence[HopCommand],
        hops: int,
        options: GaitOptions | None = None,
    ) -> None:
        import time

        self.wall0 = time.perf_counter()
        self.options = o = options or GaitOptions()
        self.gains = gains = o.gains
        self.hops = hops
        self.cmds = _commands(commands, hops)
        p = o.params or PAPER_PARAMS
        self.m = m = build_hopper(
            p, rough=o.rough, gravity=o.gravity, timestep=o.timestep, steps=o.steps
        )
        self.d = d = mujoco.MjData(m)
        self.h = h = Handles.of(m)
        self.body = HopperBody.from_params(p, CONTACT.m_foot)
        self.dt = m.opt.timestep
        self.n_ctrl = max(1, round(1.0 / (o.control_rate * self.dt)))
        self.dt_c = self.n_ctrl * self.dt
        self.g = o.gravity
        self.slip_bound = o.slip_bound
        self.record_every = o.record_every
        self.progress = o.progress
        self.info = {
            "control_rate": o.control_rate,
            "timestep": self.dt,
            "gravity": o.gravity,
            "rough": o.rough,
            "edge_tilt": o.gains.edge_tilt,
        }
        qa, va = h.qpos, h.dof

        # ---- the start: at rest at the first command's apex, the leg vertical
        c0 = self.cmds[0]
        d.qpos[qa["l"]] = gains.touchdown_leg
        d.qpos[qa["theta"]] = c0.body_attitude
        d.qpos[qa["psi"]] = -c0.body_attitude
        d.qpos[qa[CONTACT.spring_joint]] = 0.0
        mujoco.mj_forward(m, d)
        y_c = float(d.subtree_com[h.base_body][1])
        d.qpos[qa["base_y"]] += c0.apex_height - y_c
        d.qvel[va["base_x"]] = c0.forward_speed
        mujoco.mj_forward(m, d)

        self.records: list[HopRecord] = []
        self.stroke = gains.stroke0
        self.stance_time = gains.stance_time0  # then the last stance's duration [s]
        self.status: Status = Status.CONVERGED
        self.reason: Reason | None = None
        self.message = ""
        self.place_offset = 0.0
        #: the step edges the foot has met: (x [m], +1 if the higher step is on +x else -1)
        self.edges: list[tuple[float, int]] = []
        self.phase = Phase.FLIGHT
        self.hop = 0
        self.fl = self.start_flight(0, 0.0)
        self.rows: list[list[float]] = []
        self.stance: dict[str, Any] = {}
        self.step_count = 0
        self.t = 0.0
        self.t_max = 20.0 * hops + 10.0
        #: the last physics step's foot contact force [N]
        self.force = 0.0
        #: whether d's sensors and contacts are the current state's (mj_forward since mj_step)
        self.evaluated = True
        #: whether the last step's last RK4 stage had a foot contact
        self.touched = False
        self.done = False

    # ---- read-outs ------------------------------------------------------------------------
    def q_of(self, n: str) -> float:
        """The joint ``n``'s position [m or rad]."""
        return float(self.d.qpos[self.h.qpos[n]])

    def v_of(self, n: str) -> float:
        """The joint ``n``'s rate [m/s or rad/s]."""
        return float(self.d.qvel[self.h.dof[n]])

    def com(self) -> tuple[np.ndarray, np.ndarray]:
        """The centre of mass (x, y) [m] and its velocity [m/s]."""
        d, h = self.d, self.h
        return d.subtree_com[h.base_body][:2].copy(), d.sensor("com_vel").data[:2].copy()

    def com_y(self) -> tuple[float, float]:
        d, h = self.d, self.h
        return float(d.subtree_com[h.base_body][1]), float(d.sensor("com_vel").data[1])

    def momentum(self) -> float:
        """L about the centre of mass [kg m^2/s] from the ``angmom`` sensor: the current
        state's after :meth:`evaluate` (and at every control instant), else the state's before
        the last physics step."""
        return float(self.d.sensor("angmom").data[2])

    def evaluate(self) -> None:
        """Make d's contacts, sensors and centre of mass those of the current state
        (``mj_forward``; ``mj_step`` leaves the sensors of the state before the step). The next
        ``mj_step`` evaluates the same state again, so the motion is not changed by it (bit for
        bit, tests/test_gait_liftoff.py)."""
        if not self.evaluated:
            mujoco.mj_forward(self.m, self.d)
            self.evaluated = True

    @property
    def command(self) -> HopCommand:
        """The command of the hop under way."""
        return self.cmds[min(self.hop, self.hops - 1)]

    # ---- the controller -------------------------------------------------------------------
    def start_flight(self, hop: int, t: float) -> dict[str, Any]:
        """At lift-off: L, the speed, the touchdown targets."""
        gains, body = self.gains, self.body
        cmd = self.cmds[hop]
        rec = HopRecord(hop=hop + 1, command=asdict(cmd))
        pc, vc = self.com()
        rec.t_liftoff = t
        rec.L_liftoff = self.momentum()
        rec.speed = float(vc[0])
        rec.apex_predicted = apex_of(float(pc[1]), float(vc[1]), self.g)
        self.place_offset += gains.k_speed_i * (rec.speed - cmd.forward_speed)
        x_f = foot_placement(
            rec.speed, cmd.forward_speed, self.stance_time, gains.k_speed, self.place_offset
        )
        s = self.q_of(CONTACT.spring_joint)
        phi = placement_angle(body, gains.touchdown_leg, cmd.body_attitude, x_f, s)
        if self.edges:
            # where the foot lands (the ballistic centre of mass at the touchdown time of the
            # flat ground, plus x_f), kept off the edges met so far
            dy = float(body.foot_from_com(gains.touchdown_leg, phi - cmd.body_attitude,
                                          cmd.body_attitude, s)[1])  # fmt: skip
            tau = touchdown_time(float(pc[1]), float(vc[1]), self.g, dy, CONTACT.foot_radius, 0.0)
            if not math.isnan(tau):
                x_land = float(pc[0]) + float(vc[0]) * tau + x_f
                shift = foothold_shift(x_land, self.edges, CONTACT.foot_radius, gains.edge_margin)
                if shift != 0.0:
                    x_f += shift
                    rec.foothold_shift = shift
                    phi = placement_angle(body, gains.touchdown_leg, cmd.body_attitude, x_f, s)
        rec.theta_cmd = cmd.body_attitude
        rec.leg_angle_cmd = phi
        self.records.append(rec)
        return {
            "rec": rec,
            "psi_T": phi - cmd.body_attitude,
            "apex": float(pc[1]),
            "L_scale": 0.0,
            "L_dev": 0.0,
            "plan": None,
            "free": t == 0.0,
        }

    def control(self) -> tuple[float, float]:
        """The gait controller's set points (l_dot [m/s], psi_dot [rad/s]) now: the flight
        plan in flight, the stance law and the thrust in stance. Call once per control period
        (it advances the controller's memory)."""
        t = float(self.d.time)
        if self.phase is Phase.FLIGHT:
            return _flight_control(
                self.d, self.body, self.fl, self.gains, t, self.dt_c, self.g,
                self.q_of, self.v_of, self.com,
            )  # fmt: skip
        return _stance_control(
            self.body, self.stance, self.gains, self.dt_c, self.phase,
            self.q_of, self.v_of, self.momentum, self.com_y, self.g,
        )  # fmt: skip

    def sample(self) -> None:
        d, h = self.d, self.h
        self.rows.append(
            [
                float(d.time),
                *(float(d.qpos[h.qpos[n]]) for n in TRAJECTORY_JOINTS),
                *(float(d.qvel[h.dof[n]]) for n in TRAJECTORY_JOINTS),
                float(d.ctrl[h.act["l_dot"]]),
                float(d.ctrl[h.act["psi_dot"]]),
                *(float(v) for v in d.subtree_com[h.base_body][:2]),
                self.momentum(),
                float(self.phase),
                float(self.hop + 1),
            ]
        )

    # ---- the physics and its events ---------------------------------------------------------
    def advance(self, u: Sequence[float]) -> bool:
        """Hold the set points ``u`` = (l_dot [m/s], psi_dot [rad/s]) for one control period
        (the servos clamp them to their ctrlrange), detecting the events at every physics step;
        returns :attr:`done` (the last hop's touchdown, a fall, or the time ran out)."""
        if self.done:
            raise RuntimeError("the gait run is over")
        d, h = self.d, self.h
        if self.record_every and (self.step_count // self.n_ctrl) % self.record_every == 0:
            self.sample()
        d.ctrl[h.act["l_dot"]] = float(u[0])
        d.ctrl[h.act["psi_dot"]] = float(u[1])
        for _ in range(self.n_ctrl):
            mujoco.mj_step(self.m, d)
            self.evaluated = False
            self.step_count += 1
            self.t = float(d.time)
            if self._events() or self.t >= self.t_max:
                if not self.done:  # the time ran out
                    self.status, self.reason = Status.NOT_CONVERGED, Reason.RUN_ENDED
                    self.message = "time ran out"
                self.done = True
                break
        return self.done

    def _fall(self, message: str) -> bool:
        self.status, self.reason = Status.FAILED, Reason.FELL
        self.message = f"fell in hop {self.hop + 1} at t = {self.t:.3f} s: {message}"
        self.records[-1].status, self.records[-1].reason = "failed", "fell"
        if self.phase is not Phase.FLIGHT:  # the stance so far
            self.records[-1].foot_slip = self.stance["slip"]
            self.records[-1].contact_tilt = self.stance["tilt"]
        self.done = True
        return True

    def _events(self) -> bool:
        """The events of the physics step just made; True if the run ends."""
        m, d, h, gains, body, t = self.m, self.d, self.h, self.gains, self.body, self.t
        q_of = self.q_of
        force, fell, touching = ground_contact(m, d, h)  # the step's last RK4 stage
        self.force = force
        if fell >= 0:
            return self._fall(f"{m.geom(fell).name} touched the ground")
        # the step had no foot contact if neither its last stage nor the one before it (near
        # the state it began from) had one: then the ground did not change L in it
        untouched = not touching and not self.touched
        self.touched = touching
        if self.step_count % self.n_ctrl == 0:
            # a control instant: the momentum measured in flight and the controller's
            # read-outs are the current state's
            self.evaluate()
        if self.phase is Phase.FLIGHT:
            fl = self.fl
            if not fl["free"] and fl["rec"].t_liftoff > 0:
                # until the foot has no contact left the ground can still act: a separating
                # contact of zero force at a state can push within the next step's RK4 stages.
                # The flight's momentum is that of the first state without a foot contact (its
                # own contacts, evaluated); the plan made from the lift-off state's L follows it
                # (its corrections read L_liftoff)
                self.evaluate()
                force, fell, touching = ground_contact(m, d, h)
                self.force = force
                if fell >= 0:
                    return self._fall(f"{m.geom(fell).name} touched the ground")
                if not touching:
                    fl["free"] = True
                    rec = fl["rec"]
                    L_free = self.momentum()
                    rec.separation_impulse = L_free - rec.L_liftoff
                    rec.L_liftoff = L_free
                force = 0.0  # not a touchdown: the foot has not left the ground yet
            fl["apex"] = max(fl["apex"], float(d.subtree_com[h.base_body][1]))
            if (
                self.step_count % self.n_ctrl == 0
                and fl["rec"].t_liftoff > 0
                and fl["free"]
                and untouched
            ):
                # MuJoCo's momentum about the centre of mass against the lift-off value, and
                # the body's share (a / m0) |theta_dot| that a drift is relative to; not in a
                # step the touching foot already pushed (the touchdown's)
                fl["L_dev"] = max(fl["L_dev"], abs(self.momentum() - fl["rec"].L_liftoff))
                a = body.coefficients(q_of("l"), q_of("psi"), q_of(CONTACT.spring_joint))[0]
                fl["L_scale"] = max(fl["L_scale"], a / body.m0 * abs(self.v_of("theta")))
            rec = fl["rec"]
            if force > 0.0 and fl["free"]:
                # the last stage's contact: the touchdown if the new state has the force too
                self.evaluate()
                force = ground_contact(m, d, h)[0]
                self.force = force
            if force > 0.0 and fl["free"]:  # touchdown: a new contact, after a free step
                rec.t_touchdown = t
                th, ps = q_of("theta"), q_of("psi")
                rec.theta_error = th - rec.theta_cmd
                rec.leg_angle_error = th + ps - rec.leg_angle_cmd
                rec.apex = fl["apex"]
                scale = max(fl["L_scale"], abs(rec.L_liftoff))
                rec.momentum_drift = fl["L_dev"] / scale if scale > 0 else math.nan
                rec.momentum_deviation = fl["L_dev"]
                # the hop height law's bias from the apex of the flight just ended
                self.stroke = next_stroke(self.stroke, rec.apex, rec.command["apex_height"], gains)
                rec.stroke = self.stroke
                rec.plan_solved = bool(fl.get("solved", False))
                if self.progress is not None:
                    self.progress(t)
                if self.hop + 1 >= self.hops:
                    self.done = True
                    return True
                self.phase = Phase.COMPRESSION
                self.stance = {
                    "t0": t,
                    "foot_x0": float(d.xpos[h.foot_body][0]),
                    "phi0": th + ps,
                    "theta0": th,
                    "slip": 0.0,
                    "law": StanceMomentumLaw(k_p=gains.k_momentum_p, k_i=gains.k_momentum),
                    "l_end": q_of("l") + self.stroke,
                    "apex_target": self.cmds[min(self.hop + 1, self.hops - 1)].apex_height
                    + self.stroke,
                    "l0": q_of("l"),
                    "compressed": False,
                    "tilt": 0.0,
                }
                self._sense_edge()
            return False
        st = self.stance
        if self.step_count % self.n_ctrl == 0:
            self._sense_edge()
        # slip: the contact point's travel, the foot centre's minus its rolling R dphi
        phi = q_of("theta") + q_of("psi")
        roll = -CONTACT.foot_radius * (phi - st["phi0"])
        slip = abs(float(d.xpos[h.foot_body][0]) - st["foot_x0"] - roll)
        st["slip"] = max(st["slip"], slip)
        if st["slip"] > self.slip_bound:
            return self._fall(f"the foot slipped {st['slip']:.3f} m (bound {self.slip_bound} m)")
        s, sd = q_of(CONTACT.spring_joint), self.v_of(CONTACT.spring_joint)
        if self.phase is Phase.COMPRESSION and s < -1e-3 and sd > 0:
            self.phase = Phase.THRUST
        # lift-off: the contact force gone after the thrust began (a zero force while the
        # spring still shortens is the foot's bounce at impact, not a lift-off) and the spring
        # back on its stop (a foot that bounces off mid-thrust is still in stance)
        if force <= 0.0 and self.phase is Phase.THRUST and s > -CONTACT.liftoff_spring:
            # the step's last RK4 stage saw no force; the new state itself must have none (its
            # contacts, mj_forward), and the flight plan starts from that state's L
            self.evaluate()
            force, fell, _ = ground_contact(m, d, h)
            self.force = force
            if fell >= 0:
                return self._fall(f"{m.geom(fell).name} touched the ground")
            if force > 0.0:
                return False
            prev = self.records[-1]
            prev.stance_time = t - st["t0"]
            prev.foot_slip = st["slip"]
            prev.contact_tilt = st["tilt"]
            self.stance_time = prev.stance_time
            self.hop += 1
            self.phase = Phase.FLIGHT
            self.fl = self.start_flight(self.hop, t)
        return False

    def _sense_edge(self) -> None:
        """The foot's contact normal now (at the touchdown step and every control instant of
        the stance): tilted beyond ``edge_tilt``, its contact is a step's edge, remembered."""
        tilt, x, side = foot_edge(self.m, self.d, self.h)
        st = self.stance
        st["tilt"] = max(st["tilt"], tilt)
        if tilt > self.gains.edge_tilt and not any(
            abs(x - x_e) < CONTACT.foot_radius for x_e, _ in self.edges
        ):
            self.edges.append((x, side))

    def result(self) -> GaitResult:
        """The run's outcome (after :attr:`done`, or so far)."""
        import time

        if self.status is Status.CONVERGED:
            self.message = f"{len(self.records)} hops, every one landed"
        rows = list(self.rows)
        if self.record_every:
            self.sample()  # the last state: the touchdown or the fall
            rows, self.rows = list(self.rows), rows
        columns = ("time", *TRAJECTORY_JOINTS, *(f"qdot_{n}" for n in TRAJECTORY_JOINTS))
        columns += ("ctrl_l_dot", "ctrl_psi_dot", "com_x", "com_y", "L_z", "phase", "hop")
        table = np.array(rows, float).reshape(-1, len(columns))
        return GaitResult(
            hops=self.records,
            status=self.status,
            reason=self.reason,
            message=self.message,
            t_end=self.t,
            wall_time_s=time.perf_counter() - self.wall0,
            info=dict(self.info),
            trajectory={c: table[:, i] for i, c in enumerate(columns)} if self.record_every else {},
        )


def run_gait(
    commands: HopCommand | Sequence[HopCommand],
    hops: int,
    options: GaitOptions | None = None,
) -> GaitResult:
    """Hop ``hops`` times from rest at the first command's apex (the posture of a vertical
    leg at ``touchdown_leg``, the body at its attitude, L = 0) and stop at the last hop's
    touchdown. ``commands``: one for every hop or a list (the last one repeats); ``options``:
    the ground, gravity, gains, robot, rates and recording (:class:`GaitOptions`, its defaults
    if None).

    Status: ``converged`` if every hop landed (the errors are in the records, judged by the
    caller), ``failed`` with reason ``fell`` at the first fall (the hop's number in the message),
    a foot slip beyond :attr:`GaitOptions.slip_bound` being a fall.
    """
    run = GaitRun(commands, hops, options)
    while not run.done:
        run.advance(run.control())
    return run.result()


def _flight_control(
    d: mujoco.MjData,
    body: HopperBody,
    fl: dict[str, Any],
    gains: GaitGains,
    t: float,
    dt_c: float,
    g: float,
    q_of: Any,
    v_of: Any,
    com: Any,
) -> tuple[float, float]:
    """The joints' rate set points in flight: the plan made at lift-off (the touchdown time
    from the ballistic centre of mass and the touchdown posture), corrected from the measured
    state at every instant until ``replan_until`` before touchdown; the set point moves the
    joint from where it is to where the path is one control period later."""
    rec: HopRecord = fl["rec"]
    flight: Flight | None = fl["plan"]
    s = q_of(CONTACT.spring_joint)
    lT, psT, thT = gains.touchdown_leg, fl["psi_T"], rec.theta_cmd
    L = rec.L_liftoff
    q = (q_of("l"), q_of("psi"), q_of("theta"))
    if flight is None:
        pc, vc = com()
        dy = float(body.foot_from_com(lT, psT, thT, s)[1])
        tau = touchdown_time(float(pc[1]), float(vc[1]), g, dy, CONTACT.foot_radius, 0.0)
        if math.isnan(tau) or tau <= dt_c:
            return 0.0, 0.0
        plan = plan_flight(
            body,
            L,
            t,
            tau,
            q,
            # the leg stops extending at lift-off (the thrust's rate carried on would push the
            # foot back onto the ground); the waist keeps its rate
            (min(v_of("l"), 0.0), v_of("psi")),
            (lT, psT, thT),
            retract=gains.retract,
            s=s,
            loop_max=gains.loop_max,
            hold=min(max(gains.hold, gains.hold_fraction * tau), 0.5 * tau),
            l_min=gains.l_min,
        )
        flight = Flight(plan)
        fl["solved"] = plan.solved
        rec.loop = plan.loop
        rec.flight_time_planned = (t - rec.t_liftoff) + tau
    elif flight.plan.t_end - t > gains.replan_until:  # (the motion's end, before touchdown)
        flight, solved = correct_flight(body, L, flight.plan, t, q, thT, s=s)
        fl["solved"] = solved
    fl["plan"] = flight
    l1, p1, _, _ = flight.path(t + dt_c)
    return (float(l1) - q[0]) / dt_c, (float(p1) - q[1]) / dt_c


def _stance_control(
    body: HopperBody,
    st: dict[str, Any],
    gains: GaitGains,
    dt_c: float,
    phase: Phase,
    q_of: Any,
    v_of: Any,
    momentum: Any,
    com_y: Any,
    g: float,
) -> tuple[float, float]:
    l, ps = q_of("l"), q_of("psi")
    if gains.stance_law == "momentum":
        a, c, _, _ = body.coefficients(l, ps)
        J_e = (a - c) / body.m0
        u_p = st["law"].rate(momentum(), J_e, dt_c)
    else:  # Raibert's attitude servo: theta_dot = -k (theta - theta at touchdown)
        th = q_of("theta")
        u_p = v_of("theta") + v_of("psi") + gains.k_attitude * (th - st["theta0"])
    u_l = 0.0
    if phase is Phase.THRUST:
        # thrust towards the apex the state promises: the centre of mass's vertical energy
        # and the spring's energy above its preload, all turned into height
        y, vy = com_y()
        sp = q_of(CONTACT.spring_joint)
        k, s0 = CONTACT.spring_stiffness, CONTACT.spring_preload
        spring = 0.5 * k * ((s0 - sp) ** 2 - s0**2)
        apex = y + (0.5 * body.m0 * vy * vy + spring) / (body.m0 * g)
        u_l = gains.k_thrust * (st["apex_target"] - apex)
        u_l = min(max(u_l, -gains.thrust_speed), gains.thrust_speed)
    return u_l, u_p


DEG = math.pi / 180.0


def gait_summary(res: GaitResult, settle: int = 5) -> dict[str, Any]:
    """The numbers of a gait run: the touchdowns' attitude and leg-angle errors [rad] and how
    many are within 1 and 0.1 deg, the apex error relative to its command after ``settle``
    hops of each command, per command the forward-speed tracking (hops until within 0.1 m/s
    for good, the largest error after ``settle`` hops), the flights' momentum drift (relative,
    over the flights with |L| >= 1e-3 kg m^2/s; absolute over all), the largest foot slip."""
    td = res.touchdowns()
    worst = [max(abs(h.theta_error), abs(h.leg_angle_error)) for h in td]
    out: dict = {
        "status": str(res.status),
        "reason": None if res.reason is None else str(res.reason),
        "message": res.message,
        "hops_landed": len(td),
        "hops_without_fall": len(td) if res.reason is None else len(td) - 1,
        "max_theta_error_rad": max((abs(h.theta_error) for h in td), default=math.nan),
        "max_leg_angle_error_rad": max((abs(h.leg_angle_error) for h in td), default=math.nan),
        "touchdowns_within_1deg": sum(w <= 1.0 * DEG for w in worst),
        "touchdowns_within_0.1deg": sum(w <= 0.1 * DEG for w in worst),
        "wall_time_s": res.wall_time_s,
        "simulated_s": res.t_end,
    }
    # apex: every hop after the first few of each command
    apex_err = []
    speed_steps = []
    seg_start = 0
    for i in range(1, len(td) + 1):
        if i == len(td) or td[i].command != td[seg_start].command:
            seg = td[seg_start:i]
            cmd = seg[0].command
            steady = seg[settle:]
            apex_err += [
                abs(h.apex - h.command["apex_height"]) / h.command["apex_height"] for h in steady
            ]
            # the speed of the flight before touchdown h (measured at the lift-off before it)
            v = [h.speed for h in seg]
            ok = [abs(x - cmd["forward_speed"]) <= 0.1 * 1.0 for x in v]
            first_ok = next((j for j in range(len(ok)) if all(ok[j:])), None)
            speed_steps.append(
                {
                    "from_hop": seg[0].hop,
                    "command_m_s": cmd["forward_speed"],
                    "hops_to_within_10pct_for_good": first_ok,
                    "max_error_after_5_hops_m_s": max(
                        (abs(x - cmd["forward_speed"]) for x in v[settle:]), default=math.nan
                    ),
                }
            )
            seg_start = i
    out["max_apex_error_rel_after_5_hops"] = max(apex_err, default=math.nan)
    out["speed_steps"] = speed_steps
    flights = [h for h in td if not math.isnan(h.momentum_drift)]
    moving = [h for h in flights if abs(h.L_liftoff) >= 1e-3]
    out["max_momentum_drift_rel"] = max((h.momentum_drift for h in moving), default=math.nan)
    out["max_momentum_drift_rel_to_L"] = max(
        (h.momentum_deviation / abs(h.L_liftoff) for h in moving), default=math.nan
    )
    out["flights_with_L_over_1e-3"] = len(moving)
    out["max_momentum_deviation_abs"] = max(
        (h.momentum_deviation for h in flights), default=math.nan
    )
    out["max_abs_L_liftoff"] = max((abs(h.L_liftoff) for h in flights), default=math.nan)
    out["max_foot_slip_m"] = max(
        (h.foot_slip for h in td if not math.isnan(h.foot_slip)), default=math.nan
    )
    # step edges: the stances whose contact normal tilted beyond edge_tilt, and the footholds
    # moved off an edge met before
    edge_tilt = float(res.info.get("edge_tilt", math.inf))
    out["stances_on_an_edge"] = sum(h.contact_tilt > edge_tilt for h in res.hops)
    out["footholds_shifted"] = sum(h.foothold_shift != 0.0 for h in res.hops)
    return out


__all__ = [
    "TRAJECTORY_JOINTS",
    "GaitOptions",
    "GaitResult",
    "GaitRun",
    "Handles",
    "HopRecord",
    "Steps",
    "build_hopper",
    "gait_summary",
    "ground_contact",
    "run_gait",
]
