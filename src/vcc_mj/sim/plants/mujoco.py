"""The MuJoCo multibody model as a plant: velocity servos under MuJoCo's own momentum conservation.

The controller runs at the control rate, with ``substeps`` physics steps between its instants.
At each instant the plant gives the supervisor q read from ``qpos`` (the actuated joints and the
base hinge theta -- never the reduced model), and writes the servo set points, clamped to the
ctrlrange as MuJoCo would clamp them, into ``ctrl``.

One run steps one ``MjData``; many runs step ``mujoco.batch.Batch`` on a thread pool. Both
backends expose the same arrays (``qpos``, ``qvel``, ``ctrl``, ``sensordata``, ``xipos``,
``subtree_com``, each with a leading run axis) after the same stages: after stepping, the
position- and velocity-dependent fields and sensors are brought to the new state (``mj_step1``
for MjData, ``stage=mjSTAGE_VEL`` for the batch). So the read-outs below -- the angular momentum
about the centre of mass (the ``angmom`` subtree sensor of the MJCF), the base body's share of
it, the centre of mass, the joint speeds and MuJoCo's warnings -- are one implementation for one
run and for many (one run folds them into its maxima on plain floats, with the same formulas:
numpy costs ~1 us per operation on arrays of one run).
"""

from __future__ import annotations

import math
import operator
import time
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any, NamedTuple

import mujoco
import numpy as np
from mujoco.batch import Batch

from ...multibody.model import RobotHandles
from ..arrays import row_max
from ..kinds import FEEDFORWARD
from ..status import Reason, Trip, format_state
from ..supervisor import Supervisor
from .feedforward import EffectiveDynamics
from .work import WorkMeter

#: how the servos' computed-torque feed-forward estimates u_dot (``mujoco.feedforward``; "none":
#: no feed-forward). "backward": the last two set points, (u_k - u_k-1) / dt_ctrl; "predict":
#: the controller's input one control period ahead at the state extrapolated with MuJoCo's
#: joint speeds, (u(q + q_dot dt_ctrl) - u_k) / dt_ctrl, plus the jump the last prediction
#: missed. "predict" reads the simulated (true) state, not the sensors: with sensors.noise_std
#: it knows more than the controller does; "backward" uses only the set points.

#: What each MuJoCo warning means for a run (mjtWarning names without the ``mjWARN_`` prefix).
MUJOCO_WARNINGS = {
    "INERTIA": "a body has a non-physical inertia (the model is invalid)",
    "CONTACTFULL": "the contact buffer is full",
    "CNSTRFULL": "the constraint buffer is full",
    "BADQPOS": "the positions became NaN/Inf or huge (MuJoCo reset the state)",
    "BADQVEL": "the velocities became NaN/Inf or huge (MuJoCo reset the state)",
    "BADQACC": "the accelerations became NaN/Inf or huge: the simulation is unstable "
    "(MuJoCo reset the state); a smaller mujoco.timestep or a lower mujoco.kv may help",
    "BADCTRL": "a control input was NaN/Inf or huge (MuJoCo zeroed it)",
}
_WARNING_IDS = [(int(getattr(mujoco.mjtWarning, f"mjWARN_{k}")), k) for k in MUJOCO_WARNINGS]


@dataclass(frozen=True)
class Timing:
    """Control and physics clocks of a MuJoCo run.

    Attributes
    ----------
    substeps
        physics steps per control period.
    dt_ctrl
        control period [s].
    n_ctrl
        control instants after the start (the run ends at ``n_ctrl * dt_ctrl``).
    """

    substeps: int
    dt_ctrl: float
    n_ctrl: int


class _SingleBackend:
    """One run on MjData, with the batch's array shapes (a leading run axis of length 1)."""

    nthread = 1

    def __init__(self, model: mujoco.MjModel) -> None:
        self.model = model
        self.data = mujoco.MjData(model)
        d = self.data
        self.qpos, self.qvel, self.ctrl = d.qpos[None], d.qvel[None], d.ctrl[None]
        self.sensordata = d.sensordata[None]
        self.xipos, self.subtree_com = d.xipos[None], d.subtree_com[None]
        # the feed-forward's inputs (mass matrix, bias forces) and its output (applied forces)
        self.M, self.qfrc_bias = d.M[None], d.qfrc_bias[None]
        self.qfrc_applied = d.qfrc_applied[None]
        self._warning_number = d.warning.number[None]  # a view: no accessor call per step

    def models(self) -> Iterator[mujoco.MjModel]:
        yield self.model

    def load(self, i: int, data: mujoco.MjData) -> None:
        if data is not self.data:
            mujoco.mj_copyData(self.data, self.model, data)
        mujoco.mj_forward(self.model, self.data)

    def forward(self) -> None:
        mujoco.mj_forward(self.model, self.data)

    #: the torques and work of the actuated joints, on every physics step (None: not metered)
    work: WorkMeter | None = None

    def step(self, ids: np.ndarray, nstep: int) -> None:
        if len(ids):
            if self.work is not None:  # one physics step at a time, fields at each new state
                self.work.step(nstep)
                return
            mujoco.mj_step(self.model, self.data, nstep=nstep)
            mujoco.mj_step1(self.model, self.data)  # fields and sensors at the new state

    def warnings(self) -> np.ndarray:
        return self._warning_number.copy()

    def warnings_list(self) -> list[list[int]]:
        """:meth:`warnings` as lists (no copy of the array)."""
        return self._warning_number.tolist()

    def body_mass_inertia_z(self, body: int) -> tuple[np.ndarray, np.ndarray]:
        return (
            np.array([self.model.body_mass[body]]),
            np.array([self.model.body_inertia[body, 2]]),
        )


class _BatchBackend:
    """Many runs on ``mujoco.batch.Batch``."""

    def __init__(self, batch: Batch) -> None:
        self.batch = batch
        self.nthread = batch.nthread
        b = batch
        self.qpos, self.qvel, self.ctrl = b.bind("qpos"), b.bind("qvel"), b.bind("ctrl")
        self.act = b.bind("act") if batch.get_model(0).na else None  # the servos' integrals
        self.sensordata = b.bind("sensordata")
        self.xipos, self.subtree_com = b.bind("xipos"), b.bind("subtree_com")
        self.M, self.qfrc_bias = b.bind("M"), b.bind("qfrc_bias")
        self.qfrc_applied = b.bind("qfrc_applied")
        self._ids = np.arange(batch.nsim)

    def models(self) -> Iterator[mujoco.MjModel]:
        # one model written over for each run: a copy per run (get_model without a model to
        # write into) costs ~1 ms, 0.9 s of setup for a batch of 900
        buf = self.batch.get_model(0)
        yield buf
        for i in range(1, self.batch.nsim):
            yield self.batch.get_model(i, model=buf)

    def load(self, i: int, data: mujoco.MjData) -> None:
        self.qpos[i], self.qvel[i], self.ctrl[i] = data.qpos, data.qvel, data.ctrl
        self.qfrc_applied[i] = data.qfrc_applied
        if self.act is not None:
            self.act[i] = data.act

    def forward(self) -> None:
        self.batch.forward()

    def step(self, ids: np.ndarray, nstep: int) -> None:
        if len(ids):
            self.batch.step(
                ids=ids.astype(np.int32), nstep=nstep, stage=mujoco.mjtStage.mjSTAGE_VEL
            )

    def warnings(self) -> np.ndarray:
        return np.asarray(self.batch.warning[:, :, 1]).copy()

    def warnings_list(self) -> list[list[int]]:
        return np.asarray(self.batch.warning[:, :, 1]).tolist()

    def body_mass_inertia_z(self, body: int) -> tuple[np.ndarray, np.ndarray]:
        view = self.batch.body(body)
        return np.asarray(view.mass)[:, 0].copy(), np.asarray(view.inertia)[:, 2].copy()


class _RunRows(NamedTuple):
    """Run 0's rows of a backend's arrays as memoryviews made once: one run read and written
    on plain floats would otherwise make a new view at every read (~0.1 us each), and a
    memoryview reads or writes one float in half the time numpy's indexing takes."""

    sensordata: memoryview
    xipos_base: memoryview  # the base body's row
    subtree_com_base: memoryview
    qvel: memoryview
    ctrl: memoryview
    M: memoryview
    qfrc_bias: memoryview
    qfrc_applied: memoryview

    @classmethod
    def of(cls, b: _SingleBackend | _BatchBackend, base: int) -> _RunRows:
        rows = (
            b.sensordata[0],
            b.xipos[0, base],
            b.subtree_com[0, base],
            b.qvel[0],
            b.ctrl[0],
            b.M[0],
            b.qfrc_bias[0],
            b.qfrc_applied[0],
        )
        return cls(*(memoryview(r) for r in rows))


class MujocoPlant:
    """B runs of the multibody model (see the module docstring).

    Parameters
    ----------
    model
        the compiled robot (:func:`vcc_mj.multibody.model.build_model`).
    handles
        named access to its joints, actuators and base body.
    B
        number of runs: 1 steps an MjData, more a ``mujoco.batch.Batch``.
    timing
        control and physics clocks.
    u_max
        servo ctrlrange [input units].
    nthread
        threads of the batch (0: every CPU).
    batch
        an already prepared batch (e.g. with per-run parameters); None: built here.
    takeoff_speed
        vertical (+y) speed of the centre of mass at t = 0 [m/s]: a hop under the model's
        gravity (0: no linear momentum).
    forward_speed
        horizontal (+x) speed of the centre of mass at t = 0 [m/s]: a hop forward.
    feedforward
        the servos' computed-torque feed-forward (:data:`FEEDFORWARD`,
        :mod:`vcc_mj.sim.plants.feedforward`): a force M_eff u_dot + c_eff on the actuated
        joints (``qfrc_applied``) beside the velocity servos, whose set points stay u.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        handles: RobotHandles,
        B: int,
        timing: Timing,
        *,
        u_max: float,
        nthread: int = 0,
        batch: Batch | None = None,
        takeoff_speed: float = 0.0,
        forward_speed: float = 0.0,
        feedforward: str = "none",
    ) -> None:
        if feedforward not in FEEDFORWARD:
            raise ValueError(f"feedforward = {feedforward!r}; allowed {', '.join(FEEDFORWARD)}")
        self.model, self.h, self.B, self.timing = model, handles, B, timing
        self.feedforward = feedforward
        self.takeoff_speed = float(takeoff_speed)
        self.forward_speed = float(forward_speed)
        self.u_max = float(u_max)
        if batch is None and B == 1:
            self.backend: _SingleBackend | _BatchBackend = _SingleBackend(model)
        else:
            self.backend = _BatchBackend(
                batch if batch is not None else Batch(model, B, nthread=nthread)
            )
        self.k = 0
        #: wall time spent in MuJoCo's stepping [s] (the rest of a run's wall time is the
        #: controller, the read-outs and the bookkeeping)
        self.physics_wall_s = 0.0
        h = handles
        self._ones = np.ones(B)
        self._every, self._none = np.ones(B, bool), np.zeros(B, bool)
        self._qpos_index = np.asarray(h.qpos_index, np.intp)
        self._actuator_ids = np.asarray(h.actuator_ids, np.intp)
        # the servos' integral parts (mujoco.ki) get the same set points
        self._integral_ids = np.asarray(h.integral_ids, np.intp)
        self._ctrl_range = (-self.u_max, self.u_max)
        self._angmom = int(model.sensor("angmom").adr[0]) + 2
        self._base, self._th_dof = h.base_body, int(h.base_dofs[2])
        self._act_dofs = h.dof_index[:-1]  # the actuated joints: every coordinate but theta
        #: one run's set points, feed-forward and read-outs on plain floats are written out for
        #: two actuated joints (the paper's robots); other sizes take the array path
        self._two = len(self._act_dofs) == 2
        # one run's addresses as plain ints (the read-outs and set points on floats)
        self._act_dof_list = self._act_dofs.tolist()
        self._actuator_list = self._actuator_ids.tolist()
        self._integral_list = self._integral_ids.tolist()
        self._pick_dofs = operator.itemgetter(*np.asarray(h.dof_index, np.intp).tolist())
        self._pick_actuators = operator.itemgetter(*self._actuator_list)
        self._dynamics = EffectiveDynamics(model, self._act_dofs) if feedforward != "none" else None
        # the last set points (the backward estimate of u_dot)
        self._u_prev = np.zeros((B, len(self._act_dofs)))
        self._no_switch = np.zeros(B, bool)
        self._segments_seen = None
        self.mass, self.inertia_z = self.backend.body_mass_inertia_z(h.base_body)
        self._mass_list, self._inertia_z_list = self.mass.tolist(), self.inertia_z.tolist()
        # per-run maxima of the read-outs
        self.L_max = np.zeros(B)
        self.share_max = np.zeros(B)
        self._com_drift = np.zeros(B)
        #: one run's centre-of-mass displacements (dx, dy, dx, dy, ...) not yet in com_drift
        self._drift_pending: list[float] = []
        self.joint_speed_max = np.zeros(B)
        self.t_final = np.zeros(B)
        self._one_run = self._one_run_views()
        self._com0 = np.zeros((B, 2))
        self._com0_list = self._com0.tolist()
        self._set_warn0(np.zeros_like(self.backend.warnings()))

    def _one_run_views(self) -> tuple[memoryview, ...] | None:
        """One run: its maxima and time as memoryviews (index 0; a float read or write at half
        numpy's cost, the arrays are never replaced) and, in ``_rows``, the backend's rows;
        None for a batch."""
        self._rows = _RunRows.of(self.backend, self._base) if self.B == 1 else None
        if self.B != 1:
            return None
        arrays = (self.L_max, self.share_max, self._com_drift, self.joint_speed_max)
        return (*(memoryview(a) for a in arrays), memoryview(self.t_final))

    def __getstate__(self) -> dict[str, Any]:
        return {**self.__dict__, "_one_run": None, "_rows": None}  # memoryviews do not pickle

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self._one_run = self._one_run_views()

    # ---- read-outs ------------------------------------------------------------------------------
    def angular_momentum(self) -> np.ndarray:
        """z angular momentum of each robot about its centre of mass [kg m^2/s], (B,)."""
        return self.backend.sensordata[:, self._angmom]

    def base_share(self) -> np.ndarray:
        """J_eff |theta_dot|: the angular momentum the base body alone carries about the robot's
        centre of mass [kg m^2/s], (B,) -- the denominator of the relative momentum drift.
        J_eff = J + M |p_B - c|^2 (p_B the base's own CG, c the robot's)."""
        b = self.backend
        rel = b.xipos[:, self._base, :2] - b.subtree_com[:, self._base, :2]
        return _share(self.inertia_z, self.mass, rel[:, 0], rel[:, 1], b.qvel[:, self._th_dof])

    def com(self) -> np.ndarray:
        """Centre of mass of each robot in the plane [m], (B, 2)."""
        return self.backend.subtree_com[:, self._base, :2]

    def qdot(self) -> np.ndarray:
        """q_dot of each run from ``qvel``, (B, n_q)."""
        return self.backend.qvel[:, self.h.dof_index]

    def servo_setpoints(self) -> np.ndarray:
        """The set points the servos follow (``ctrl`` after the clamp), (B, n_u)."""
        return self.backend.ctrl[:, self.h.actuator_ids]

    # ---- the Plant interface ------------------------------------------------------------------
    def reset(self, sup: Supervisor) -> None:
        """Every run at q0[i] with its servos at the steady state of the first input, zero
        linear momentum and the angular momentum ``runs.L0`` (:meth:`RobotHandles.set_state`)."""
        q0 = sup.runs.q0
        u0, _ = sup.inputs(q0)
        u0 = np.clip(np.where(np.isfinite(u0), u0, 0.0), -self.u_max, self.u_max)
        self.reset_to(q0, u0, None if sup.runs.L0 is None else sup.runs.L0)

    def reset_to(self, q0: np.ndarray, u0: np.ndarray, L0: np.ndarray | None = None) -> None:
        """Every run i at q0[i] (B, 3), its servos at the set points u0[i] (B, 2) and moving at
        them, zero linear momentum and the angular momentum L0[i] [kg m^2/s] (None: zero) --
        :meth:`reset` without a supervisor (the Gymnasium environments start at rest)."""
        single = isinstance(self.backend, _SingleBackend)
        data = self.backend.data if single else None
        L0 = np.zeros(self.B) if L0 is None else L0
        for i, model_i in enumerate(self.backend.models()):
            if data is None:
                data = mujoco.MjData(model_i)
            v = (self.forward_speed, self.takeoff_speed)
            self.h.set_state(model_i, data, q0[i], u0[i], float(L0[i]), com_velocity=v)
            self.backend.load(i, data)
        self.backend.qfrc_applied[:] = 0.0  # no feed-forward force left from an earlier run
        self.backend.forward()
        if self.work is not None:
            self.work.reset()
        self.k = 0
        self._u_prev = np.minimum(np.maximum(np.asarray(u0, float), -self.u_max), self.u_max)
        self._u_pred = self._u_prev.copy()
        self._segments_seen: np.ndarray | None = None  # Supervisor.segment_count at the last apply
        self._com0 = self.com().copy()
        self._com0_list = self._com0.tolist()
        self._set_warn0(self.backend.warnings())

    def _set_warn0(self, warn: np.ndarray) -> None:
        """The warning counts the runs have had so far (a new count is a new warning)."""
        self._warn0 = warn
        self._warn0_list = warn.tolist()  # compared as lists for a few runs

    def state(self) -> tuple[np.ndarray, np.ndarray]:
        # np.take: the copy qpos[:, index] makes, at a third of its cost; np.array of one
        # time: half of the multiplication's
        now = self.k * self.timing.dt_ctrl
        t = np.array((now,)) if self.B == 1 else self._ones * now
        return t, self.backend.qpos.take(self._qpos_index, axis=1)

    def measure(self, idx: np.ndarray) -> None:
        """Fold this instant's read-outs of runs ``idx`` into the per-run maxima."""
        if self.B == 1 and len(idx) == 1 and self._two:
            self._measure_one()
            return
        if len(idx) == self.B:  # every run: whole arrays, in place (no fancy indexing)
            d = self.com() - self._com0
            v = np.abs(self.backend.qvel[:, self._act_dofs])
            np.maximum(self.L_max, np.abs(self.angular_momentum()), out=self.L_max)
            np.maximum(self.share_max, self.base_share(), out=self.share_max)
            np.maximum(self.com_drift, np.hypot(d[:, 0], d[:, 1]), out=self.com_drift)
            speed = row_max(v)  # over the actuated joints
            np.maximum(self.joint_speed_max, speed, out=self.joint_speed_max)
            self.t_final[:] = self.k * self.timing.dt_ctrl
            return
        L, share = np.abs(self.angular_momentum()[idx]), self.base_share()[idx]
        self.L_max[idx] = np.maximum(self.L_max[idx], L)
        self.share_max[idx] = np.maximum(self.share_max[idx], share)
        drift = np.hypot(*(self.com()[idx] - self._com0[idx]).T)
        self.com_drift[idx] = np.maximum(self.com_drift[idx], drift)
        speed = np.max(np.abs(self.backend.qvel[idx][:, self._act_dofs]), axis=1)
        self.joint_speed_max[idx] = np.maximum(self.joint_speed_max[idx], speed)
        self.t_final[idx] = self.k * self.timing.dt_ctrl

    def _measure_one(self) -> None:
        """:meth:`measure` of a single run on plain floats: the read-outs of
        :meth:`_readouts_of`, folded as np.maximum folds them (NaN sticks; a maximum is
        written only where it changes)."""
        L, xc, yc, share, qvel = self._readouts_of(0)
        x0, y0 = self._com0_list[0]
        # the distance by numpy's hypot (math.hypot rounds otherwise), of many instants at
        # once: np.hypot of two floats costs ~0.5 us, of 64 pairs hardly more
        pending = self._drift_pending
        pending.append(xc - x0)
        pending.append(yc - y0)
        if len(pending) >= 2 * _DRIFT_BATCH:
            self._fold_drift()
        L_max, share_max, _, speed_max, t_final = self._one_run  # B = 1
        d0, d1 = self._act_dof_list
        v, w = abs(qvel[d0]), abs(qvel[d1])
        v = v if (v >= w or v != v) else w  # _nan_max, written out (as below)
        m = speed_max[0]
        if not (m >= v or m != m):
            speed_max[0] = v
        v = abs(L)
        m = L_max[0]
        if not (m >= v or m != m):
            L_max[0] = v
        m = share_max[0]
        if not (m >= share or m != m):
            share_max[0] = share
        t_final[0] = self.k * self.timing.dt_ctrl

    @property
    def com_drift(self) -> np.ndarray:
        """Largest distance of each robot's centre of mass from where it started [m], (B,)."""
        if self._drift_pending:
            self._fold_drift()
        return self._com_drift

    def _fold_drift(self) -> None:
        """Fold the pending displacements of one run into its com_drift, as np.maximum folds
        them one by one (the maximum of many is the same; NaN sticks)."""
        d = np.array(self._drift_pending).reshape(-1, 2)
        self._drift_pending = []
        v = float(np.max(np.hypot(d[:, 0], d[:, 1])))  # NaN if any is
        m = self._com_drift.item()
        if not (m >= v or m != m):
            self._com_drift[0] = v

    def _readouts_of(self, i: int) -> tuple[float, float, float, float, list[float]]:
        """Run i's read-outs on plain floats, without numpy's ~1 us per operation on arrays
        of one run: the angular momentum (:meth:`angular_momentum`), the centre of mass
        (:meth:`com`), the base's share (:meth:`base_share`, the same :func:`_share`) and
        ``qvel``."""
        r = self._rows
        if r is not None:  # one run
            L = r.sensordata[self._angmom]
            xb, yb, _ = r.xipos_base.tolist()
            xc, yc, _ = r.subtree_com_base.tolist()
            qvel = r.qvel.tolist()
        else:
            b, base = self.backend, self._base
            L = b.sensordata[i, self._angmom].item()
            xb, yb, _ = b.xipos[i, base].tolist()
            xc, yc, _ = b.subtree_com[i, base].tolist()
            qvel = b.qvel[i].tolist()
        share = _share(
            self._inertia_z_list[i], self._mass_list[i], xb - xc, yb - yc, qvel[self._th_dof]
        )
        return L, xc, yc, share, qvel

    @property
    def work(self) -> WorkMeter | None:
        """The joint torques and work of a single run (:meth:`meter_work`), else None."""
        return getattr(self.backend, "work", None)

    def meter_work(self) -> WorkMeter:
        """Meter the joint torques and the mechanical work of a single run on every physics
        step (:class:`vcc_mj.sim.plants.work.WorkMeter`); the trajectory samples then carry
        ``tau_<joint>`` and ``work_<joint>``. Its cost: each physics step also evaluates the
        position and velocity stages at its end (~+30 % wall time)."""
        b = self.backend
        if not isinstance(b, _SingleBackend):
            raise ValueError("joint work is metered on a single run (B = 1), not on a batch")
        if b.work is None:
            joints = tuple(self.h.coordinates[:-1])  # the actuated joints, by their names
            b.work = WorkMeter(b.model, b.data, joints, self._act_dofs, self._base)
        return b.work

    def torque_units(self) -> tuple[str, ...]:
        """Unit of each actuated joint's torque: ``N m`` on a hinge, ``N`` on a slide."""
        slide = int(mujoco.mjtJoint.mjJNT_SLIDE)
        joints = self.model.dof_jntid[self._act_dofs]
        return tuple("N" if int(self.model.jnt_type[j]) == slide else "N m" for j in joints)

    def sample_names(
        self, coordinates: tuple[str, ...], inputs: tuple[str, ...]
    ) -> tuple[str, ...]:
        """Names of the values of :meth:`sample_of`, in its order: ``L_z`` [kg m^2/s],
        ``com_x``, ``com_y`` [m], ``base_share`` [kg m^2/s], ``qdot_<coordinate>`` per
        coordinate and ``ctrl_<input>`` per input (the system's names, in its order); with
        :meth:`meter_work`, ``tau_<joint>`` (the mean torque of the last control period [N m
        or N]) and ``work_<joint>`` (the work so far [J]) per actuated joint."""
        if len(coordinates) != len(self.h.dof_index) or len(inputs) != len(self.h.actuator_ids):
            raise ValueError(
                f"{len(coordinates)} coordinates and {len(inputs)} inputs for a robot with "
                f"{len(self.h.dof_index)} and {len(self.h.actuator_ids)}"
            )
        qdot = tuple(f"qdot_{c}" for c in coordinates)
        names = ("L_z", "com_x", "com_y", "base_share", *qdot, *(f"ctrl_{u}" for u in inputs))
        if self.work is not None:  # by the joint (every coordinate but the body angle)
            joints = coordinates[:-1]
            names += (*(f"tau_{j}" for j in joints), *(f"work_{j}" for j in joints))
        return names

    def sample_of(self, i: int) -> tuple[float, ...]:
        """Run i's read-outs as one trajectory sample on plain floats, named by
        :meth:`sample_names`: :meth:`angular_momentum`, :meth:`com`, :meth:`base_share`,
        :meth:`qdot` and :meth:`servo_setpoints` of run i."""
        L, xc, yc, share, qvel = self._readouts_of(i)
        ctrl = (self.backend.ctrl[i] if self._rows is None else self._rows.ctrl).tolist()
        row = (L, xc, yc, share, *self._pick_dofs(qvel), *self._pick_actuators(ctrl))
        work = self.work
        return row if work is None else row + work.sample()

    def apply(self, u: np.ndarray, sup: Supervisor) -> None:
        # clamp here as MuJoCo would (it clamps internally, leaving ctrl as written), so that
        # ctrl holds the set point the servo really follows; np.clip's Python wrapper costs
        # ~2 us, np.minimum(np.maximum()) is the same clamp (NaN stays NaN)
        idx = sup.active_indices()
        if len(idx) == self.B:
            if self.B == 1 and self._two and self.feedforward != "predict":
                self._set_points_one(*u[0].tolist(), sup)  # set_points of one run
            else:
                self.set_points(u, sup)
            return
        lo, hi = self._ctrl_range
        if self._dynamics is not None:
            self._feedforward(np.minimum(np.maximum(u, lo), hi), sup)
        integral = len(self._integral_ids) > 0
        ctrl = np.minimum(np.maximum(u[idx], lo), hi)
        self.backend.ctrl[np.ix_(idx, self._actuator_ids)] = ctrl
        if integral:
            self.backend.ctrl[np.ix_(idx, self._integral_ids)] = ctrl

    def rates(self, idx: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Every velocity of runs idx, ``qvel`` (len(idx), nv): the joints, the body angle and
        the base's translation, whose drift the centre-of-mass read-out integrates (the rest
        test of :class:`vcc_mj.sim.rest.Settling`)."""
        return self.backend.qvel[idx]

    def skip_to_end(self, idx: np.ndarray) -> None:
        """Runs idx, at rest, end now at their state: their end time is the last instant's."""
        self.t_final[idx] = self.timing.n_ctrl * self.timing.dt_ctrl

    def at_end(self) -> np.ndarray:
        return (self._every if self.k >= self.timing.n_ctrl else self._none).copy()

    def step(self, sup: Supervisor) -> None:
        # MuJoCo resets a run whose step it warns about (BADQACC, ...): the trip keeps the state
        # the step started from, where the run's trajectory ends
        q_before = self.backend.qpos.take(self._qpos_index, axis=1)
        warned = self.advance(sup.active_indices())
        if warned:
            new = np.array(list(warned), int)
            trips = [self._warning_trip(sup, i, warned[i], q_before[i]) for i in warned]
            sup.fail(new, trips)

    def set_points(self, u: np.ndarray, sup: Supervisor | None = None) -> None:
        """Servo set points u (B, 2) of every run, clamped to the ctrlrange as MuJoCo clamps them
        (:meth:`apply` without a supervisor: the "predict" feed-forward then falls back to the
        backward estimate)."""
        if self.B == 1 and self._two and (self.feedforward != "predict" or sup is None):
            self._set_points_one(*u[0].tolist(), sup)
            return
        lo, hi = self._ctrl_range
        ctrl = np.minimum(np.maximum(u, lo), hi)
        if self._dynamics is not None:
            self._feedforward(ctrl, sup)
        self.backend.ctrl[:, self._actuator_ids] = ctrl
        if len(self._integral_ids):  # the servos' integral parts (mujoco.ki) follow them too
            self.backend.ctrl[:, self._integral_ids] = ctrl

    def _set_points_one(self, u0: float, u1: float, sup: Supervisor | None) -> None:
        """:meth:`set_points` of a single run on plain floats (the same clamp: NaN stays NaN;
        the backward feed-forward of :meth:`_feedforward_one`)."""
        hi = self.u_max
        lo = -hi
        c0 = lo if u0 < lo else (hi if u0 > hi else u0)
        c1 = lo if u1 < lo else (hi if u1 > hi else u1)
        if self._dynamics is not None:
            self._feedforward_one(c0, c1, self._switched_one(sup))
        r = self._rows
        assert r is not None  # B = 1
        ctrl = r.ctrl
        a0, a1 = self._actuator_list
        ctrl[a0] = c0
        ctrl[a1] = c1
        if self._integral_list:
            i0, i1 = self._integral_list
            ctrl[i0] = c0
            ctrl[i1] = c1

    def _feedforward_one(self, u0: float, u1: float, switched: bool) -> None:
        """The backward feed-forward of a single run on plain floats (:meth:`_feedforward`;
        ``switched``: its segment has just switched, no slope)."""
        dynamics = self._dynamics
        assert dynamics is not None
        r, dt = self._rows, self.timing.dt_ctrl
        assert r is not None  # B = 1
        prev = self._u_prev
        ((p0, p1),) = ((u0, u1),) if switched else prev.tolist()
        prev[0, 0] = u0
        prev[0, 1] = u1
        u_dot = [(u0 - p0) / dt, (u1 - p1) / dt]
        t0, t1 = dynamics.torque_one(r.M.tolist(), r.qfrc_bias.tolist(), u_dot)
        d0, d1 = self._act_dof_list
        force = r.qfrc_applied
        force[d0] = t0 if math.isfinite(t0) else 0.0
        force[d1] = t1 if math.isfinite(t1) else 0.0

    def _feedforward(self, u: np.ndarray, sup: Supervisor | None) -> None:
        """The feed-forward force M_eff u_dot + c_eff of every run at this instant's state for
        the clamped set points u (B, 2), into ``qfrc_applied`` of the actuated dofs."""
        # u is clamped first: a saturated servo's set point holds still, so its feed-forward is
        # c_eff alone, and the saturation count (the supervisor's, on u) means what it meant
        # without the feed-forward; the force itself is not limited (nor is the servo's)
        dynamics = self._dynamics
        if dynamics is None:
            return
        b, dt = self.backend, self.timing.dt_ctrl
        lo, hi = self._ctrl_range
        # Where a run's segment has just switched, its set point may jump: a jump is no slope.
        # The servo closes a step within M_eff / kv (0.07 ms here, well inside a control
        # period) on its own; the impulse M_eff du / dt of a slope taken across the jump would
        # come on top and overshoot the new set point (measured: 6.5 rad/s after a switch to a
        # 5 rad/s bound, against 5.0 without it)
        switched = self._switched(sup)
        if self.feedforward == "predict" and sup is not None:
            ahead = b.qpos[:, self._qpos_index] + b.qvel[:, self.h.dof_index] * dt
            u_next, _ = sup.inputs(ahead)
            u_next = np.minimum(np.maximum(u_next, lo), hi)
            # the slope ahead, and what the last prediction missed within the segment
            missed = np.where(switched[:, None], 0.0, u - self._u_pred)
            u_dot = (u_next - u) / dt + missed / dt
            self._u_pred = u_next
        elif self.B == 1 and self._two:  # one run: the same formula on plain floats
            self._feedforward_one(*u[0].tolist(), bool(switched[0]))
            return
        else:
            u_dot = np.where(switched[:, None], 0.0, u - self._u_prev) / dt
        self._u_prev = u.copy()
        tau = dynamics.torque(b.M, b.qfrc_bias, u_dot)
        b.qfrc_applied[:, self._act_dofs] = np.where(np.isfinite(tau), tau, 0.0)

    def _switched_one(self, sup: Supervisor | None) -> bool:
        """:meth:`_switched` of a single run as a bool (the same record of the segments seen,
        updated in place: it is the plant's own copy)."""
        if sup is None:
            return False
        seen, now = self._segments_seen, sup.segment_count
        if seen is None:
            self._segments_seen = now.copy()
            return False
        n = now.item(0)
        if seen.item(0) == n:
            return False
        seen[0] = n
        return True

    def _switched(self, sup: Supervisor | None) -> np.ndarray:
        """Runs whose segment changed since the last set points, (B,) bool (none without a
        supervisor, or at the first set points after a reset)."""
        if sup is None:
            return self._no_switch
        seen, now = self._segments_seen, sup.segment_count
        self._segments_seen = now.copy()
        if seen is None:
            return self._no_switch
        return now != seen

    def advance(self, ids: np.ndarray) -> dict[int, str]:
        """Step runs ``ids`` one control period; the runs among them that raised a new MuJoCo
        warning, with its name (a key of :data:`MUJOCO_WARNINGS`)."""
        t0 = time.perf_counter()
        self.backend.step(ids, self.timing.substeps)
        self.physics_wall_s += time.perf_counter() - t0
        self.k += 1
        if self.B <= 8 and self.backend.warnings_list() == self._warn0_list:
            return {}  # no new warning: the common case, cheaper compared as lists for a few runs
        warn = self.backend.warnings()
        if not (warn > self._warn0).any():
            return {}
        new = ids[np.any(warn[ids] > self._warn0[ids], axis=1)]
        out = {}
        for i in new.tolist():
            names = [k for w, k in _WARNING_IDS if warn[i, w] > self._warn0[i, w]]
            out[i] = names[0] if names else "UNKNOWN"
        warn0 = self._warn0.copy()
        warn0[new] = warn[new]
        self._set_warn0(warn0)
        return out

    def _warning_trip(self, sup: Supervisor, i: int, name: str, q: np.ndarray) -> Trip:
        """Run i's warning ``name`` in the step to now from the state q: the trip is at the
        step's start, the last control instant, where the run's trajectory ends."""
        t0, t = (self.k - 1) * self.timing.dt_ctrl, self.k * self.timing.dt_ctrl
        q = np.array(q, float)
        meaning = MUJOCO_WARNINGS.get(name, "")
        msg = (
            f"MuJoCo warning mjWARN_{name} during the step from t = {t0:.6g} s to t = {t:.6g} s "
            f"in stage {int(sup.stage[i])}: {meaning}. State at t = {t0:.6g} s: "
            f"{format_state(sup.coordinates, q)}. The trajectory up to that control instant is "
            "saved."
        )
        count = int(self.backend.warnings()[i, _warning_id(name)])
        details = {"warning": f"mjWARN_{name}", "count": count}
        return Trip(Reason.MUJOCO_WARNING, msg, t0, q, int(sup.stage[i]), sup.coordinates, details)

    def info(self) -> dict[str, Any]:
        return {
            "substeps": self.timing.substeps,
            "control_instants": self.timing.n_ctrl,
            "nthread": self.backend.nthread,
            "physics_wall_time_s": self.physics_wall_s,
        }


def _share(inertia_z: Any, mass: Any, rx: Any, ry: Any, theta_dot: Any) -> Any:
    """(J + M |r|^2) |theta_dot|, r = (rx, ry) (floats for one run or arrays for many; the
    squares as x * x, which numpy computes for x**2 of an array and pow(x, 2) may not)."""
    return (inertia_z + mass * (rx * rx + ry * ry)) * abs(theta_dot)


#: instants of one run whose centre-of-mass distances are computed at once (_measure_one)
_DRIFT_BATCH = 64


def _nan_max(a: float, b: float) -> float:
    """np.maximum of two floats: NaN if either is."""
    return a if (a >= b or a != a) else b


def _warning_id(name: str) -> int:
    return next((w for w, k in _WARNING_IDS if k == name), 0)


def bare_stepping(
    model: mujoco.MjModel, nsim: int, timing: Timing, *, nthread: int = 0
) -> dict[str, float]:
    """Wall time of stepping a batch of ``nsim`` copies for the closed loop's simulated time
    with no controller: ctrl stays at zero, the step calls are the closed loop's."""
    batch = Batch(model, nsim, nthread=nthread)
    batch.forward()
    wall = time.perf_counter()
    for _ in range(timing.n_ctrl):
        batch.step(nstep=timing.substeps, stage=mujoco.mjtStage.mjSTAGE_VEL)
    wall = time.perf_counter() - wall
    simulated = float(np.sum(batch.time))  # each run's MuJoCo clock, not the requested T
    return {
        "batch_size": nsim,
        "nthread": batch.nthread,
        "wall_time_s": wall,
        "simulated_seconds": simulated,
        "simulated_seconds_per_wall_second": simulated / wall,
        "physics_steps_per_wall_second": nsim * timing.n_ctrl * timing.substeps / wall,
    }


__all__ = ["MUJOCO_WARNINGS", "MujocoPlant", "Timing", "bare_stepping"]
