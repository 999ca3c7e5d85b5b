"""Attitude manoeuvres of the two-arm satellite in MuJoCo, re-planned from the measured attitude.

A measurement, not the package's closed loop: the planner (vcc_mj.core.spatial.planner) plans
on the reduced model; each plan is executed in MuJoCo (the file's free joint, velocity servos
kv 200, RK4 at 5e-5 s, zero gravity) by set points at 1 kHz

    u = phi_ref_dot(t) + k_p (phi_ref(t) - phi)             [rad/s],  k_p = 100 /s

along the plan's timeline (each segment from rest to rest within u_max and 20 rad/s^2 on every
joint: vcc_mj.core.spatial.paths.SpeedProfile), then held at the
target joints for ``--settle`` s; the planner re-plans from MuJoCo's quaternion and joints
until the geodesic error is within ``--tol``. Per pair: status, geodesic and joint errors, the
manoeuvre time, the largest joint speed, and the relative angular-momentum drift
max |L| / max |I_lock omega| (L the ``angmom`` sensor).

    python scripts/spatial_mujoco.py --pairs 5 --seed 1 --flip
"""

from __future__ import annotations

import argparse
import json
import time

import mujoco
import numpy as np

from vcc_mj.core.spatial.paths import SpeedProfile
from vcc_mj.core.spatial.planner import SpatialPlanner
from vcc_mj.core.spatial.rotations import geodesic, haar_quaternions, qexp, qmul
from vcc_mj.multibody.mjcf import resolve_path
from vcc_mj.multibody.spatial import load_spatial

SCENE = "assets/robots/two_arm_satellite/scene.xml"
JOINTS = ("yaw1", "pitch1", "yaw2", "pitch2")
K_P = 100.0
#: the joints' acceleration on the segments' trapezoidal profiles [rad/s^2]
ACCEL = 20.0
CONTROL_DT = 1e-3


class MujocoExecutor:
    """Executes plans on one MjData, keeping the statistics of the whole manoeuvre."""

    def __init__(self, smap, q0, phi0, u_max: float, settle: float, factors=None) -> None:
        self.model = mujoco.MjModel.from_xml_path(str(resolve_path(SCENE)))
        if factors is not None:  # the plant's masses and inertias off the model's
            self.model.body_mass[1:] *= factors[:, 0]
            self.model.body_inertia[1:] *= factors[:, 1:]
        self.data = mujoco.MjData(self.model)
        mujoco.mj_setConst(self.model, self.data)
        self.smap, self.u_max, self.settle = smap, u_max, settle
        self.data.qpos[3:7] = q0
        self.data.qpos[7:] = phi0
        mujoco.mj_forward(self.model, self.data)
        self.sub = round(CONTROL_DT / self.model.opt.timestep)
        self.max_L = 0.0
        self.max_share = 0.0
        self.max_speed = 0.0
        self.time = 0.0

    def _track(self, phi_ref, dphi_ref) -> None:
        d = self.data
        d.ctrl[:] = dphi_ref + K_P * (phi_ref - d.qpos[7:])
        mujoco.mj_step(self.model, d, nstep=self.sub)
        L = d.sensor("angmom").data
        inertia, _ = self.smap.inertia_and_coupling(d.qpos[7:])
        self.max_L = max(self.max_L, float(np.linalg.norm(L)))
        self.max_share = max(self.max_share, float(np.linalg.norm(inertia @ d.qvel[3:6])))
        self.max_speed = max(self.max_speed, float(np.max(np.abs(d.qvel[6:]))))
        self.time += CONTROL_DT

    def __call__(self, q, plan):
        for seg in plan.segments:
            prof = SpeedProfile(seg, self.u_max, ACCEL)
            for tk in np.arange(CONTROL_DT, prof.duration + CONTROL_DT / 2, CONTROL_DT):
                sk, sdot = prof.at(tk)
                phi, dphi = seg(np.array([sk]))
                self._track(phi[0], dphi[0] * sdot)
        end = np.asarray(plan.segments[-1].end, float)
        for _ in range(round(self.settle / CONTROL_DT)):
            self._track(end, np.zeros_like(end))
        return self.data.qpos[3:7].copy(), self.data.qpos[7:].copy()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pairs", type=int, default=5)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--tol", type=float, default=1e-4)
    ap.add_argument("--u-max", type=float, default=1.8, help="planned joint-speed bound [rad/s]")
    ap.add_argument("--settle", type=float, default=0.3)
    ap.add_argument("--flip", action="store_true", help="the first pair a half turn about z")
    ap.add_argument(
        "--spread",
        type=float,
        default=0.0,
        help="plant-model mismatch: every body's mass and principal inertias times U(1 -+ spread)",
    )
    args = ap.parse_args(argv)
    _, _, smap = load_spatial(SCENE, "base", JOINTS)
    planner = SpatialPlanner(smap)
    rng = np.random.default_rng(args.seed)
    rows = []
    for i in range(args.pairs):
        q0, qt = haar_quaternions(rng, 2)
        if args.flip and i == 0:
            qt = qmul(q0, qexp([0.0, 0.0, np.pi]))
        p0, pt = rng.uniform(planner.lo, planner.hi, (2, 4))
        nb = smap.n + 1  # the body and one body per hinge (the bundled robots)
        factors = rng.uniform(1 - args.spread, 1 + args.spread, (nb, 4)) if args.spread else None
        ex = MujocoExecutor(smap, q0, p0, args.u_max, args.settle, factors)
        t0 = time.time()
        out = planner.manoeuvre(
            q0, p0, qt, pt, u_max=args.u_max, tol=args.tol, accel=ACCEL, plant=ex
        )
        row = {
            "i": i,
            "angle": float(geodesic(q0, qt)),
            "status": out.status.value,
            "reason": out.reason,
            "errors": out.errors,
            "joint_error": out.joint_error,
            "time_s": ex.time,
            "plans": len(out.plans),
            "max_speed": ex.max_speed,
            "drift": ex.max_L / ex.max_share,
            "wall_s": time.time() - t0,
            "spread": args.spread,
        }
        rows.append(row)
        print(json.dumps(row), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
