"""Choose MuJoCo's integrator, timestep and servo gain by measurement; write docs/physics.md.

For both robots, runs the paper scenario on the multibody model for every integrator x timestep
x kv of the grid, and on the reduced model once, and tabulates the relative momentum drift, the
centre-of-mass drift, theta's final error and its difference from the reduced model's, and the
wall time. Also measures the effect of the point masses' tiny rotational inertia on theta and
writes the MuJoCo-vs-reduced overlay figures.

Usage::

    vcc-mj study physics_table [--out docs/physics.md] [--figures docs/figures] [--jobs 2] [--quick]

``--out`` (the page) and ``--figures`` (its overlay figures and the page's numbers,
physics_table.json) default, in a checkout, to docs/physics.md and docs/figures/;
``--page-only`` rewrites the page from physics_table.json alone (keeping the other studies'
sections).

Takes about 3 minutes on 2 cores (``--quick``: a smaller grid, for a smoke test).
"""

from __future__ import annotations

import argparse
import os
import platform
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import mujoco
import numpy as np

from ..config import load_config
from ..io import write_text
from ..plotting import overlay_figure
from ..progress import iter_bar
from ..result import wrap_angle
from ..simulation import simulate_mujoco, simulate_reduced
from .common import add_page_only, argument_parser, docs_path, machine, page_from_summary

ROBOTS = ("hopping_robot", "space_robot")
INTEGRATORS = ("Euler", "implicitfast", "implicit", "RK4")
TIMESTEPS = (1e-3, 5e-4, 2e-4, 1e-4, 5e-5)
KVS = (200.0, 500.0, 1000.0, 2000.0)
#: the page's numbers, in --figures: the page is rendered from this file
SUMMARY_NAME = "physics_table.json"
#: what the page shows of each run of the grid
ROW_KEYS = (
    "overrides",
    "integrator",
    "timestep",
    "kv",
    "point_inertia",
    "status",
    "reason",
    "drift",
    "com_drift",
    "theta_final",
    "theta_error",
    "wall",
)
POINT_INERTIAS = (1e-9, 1e-7, 1e-5)
#: the section of docs/physics.md that `vcc-mj study physics_defaults` writes
KEEP_BEGIN, KEEP_END = "<!-- begin physics-defaults -->", "<!-- end physics-defaults -->"
#: every section of docs/physics.md another study or script writes: `vcc-mj study
#: physics_defaults`, `vcc-mj study servo_fidelity` and scripts/spatial_physics.py
KEPT = (
    (KEEP_BEGIN, KEEP_END),
    ("<!-- begin servo-fidelity -->", "<!-- end servo-fidelity -->"),
    ("<!-- begin spatial-physics -->", "<!-- end spatial-physics -->"),
)


def keep_sections(text: str, old: str) -> str:
    """``text`` followed by the sections of :data:`KEPT` that the page ``old`` has (the other
    studies' numbers survive a rewrite of the page)."""
    for begin, end in KEPT:
        i, j = old.find(begin), old.find(end)
        if 0 <= i < j:
            text = text.rstrip("\n") + "\n\n" + old[i : j + len(end)] + "\n"
    return text


def run_one(args: tuple[str, list[str]]) -> dict:
    name, overrides = args
    cfg = load_config(name, overrides)
    res = simulate_mujoco(cfg)
    m = res.metrics()
    return {
        "robot": name,
        "overrides": overrides,
        "integrator": cfg.mujoco["integrator"],
        "timestep": cfg.mujoco["timestep"],
        "kv": cfg.mujoco["kv"],
        "ki": cfg.mujoco["ki"],
        "feedforward": cfg.mujoco["feedforward"],
        "point_inertia": cfg.mujoco["point_inertia"],
        "status": m["status"],
        "reason": m["reason"],
        "drift": m["relative_momentum_drift"],
        "com_drift": m["com_drift"],
        "theta_final": float(res.q[-1, 2]),
        "theta_error": m["theta_error"],
        "q1_error": abs(next(iter(m["final_error"].values()))),
        "wall": res.wall_time_s,
        "result": res if not overrides or overrides[-1] == "keep" else None,
    }


def _fmt(x: float) -> str:
    return "-" if x is None or not np.isfinite(x) else f"{x:.2e}"


def main(argv: list[str] | None = None) -> int:
    ap = argument_parser("physics_table", __doc__)
    ap.add_argument("--out", default=None, help="the page (default in a checkout: docs/physics.md)")
    ap.add_argument(
        "--figures", default=None, help="its figures (default in a checkout: docs/figures)"
    )
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--quick", action="store_true", help="small grid (smoke test)")
    add_page_only(ap)
    args = ap.parse_args(argv)
    args.out = str(docs_path(args.out, "docs/physics.md", "--out"))
    args.figures = str(docs_path(args.figures, "docs/figures", "--figures"))
    summary = Path(args.figures) / SUMMARY_NAME

    def page(sm: dict) -> None:
        text = render(sm)
        old = Path(args.out).read_text() if Path(args.out).exists() else ""
        write_text(args.out, keep_sections(text, old))

    if args.page_only:
        page_from_summary(summary, page)
        return 0
    page_from_summary(summary, page, measure(args))
    print(f"wrote {args.out}")
    return 0


def measure(args: argparse.Namespace) -> dict:
    """Every run of the table, the overlay figures, and the page's numbers."""
    integrators = ("implicitfast", "RK4") if args.quick else INTEGRATORS
    timesteps = (1e-3, 1e-4) if args.quick else TIMESTEPS
    kvs = (200.0, 2000.0) if args.quick else KVS

    t0 = time.perf_counter()
    reduced = {n: simulate_reduced(load_config(n)) for n in ROBOTS}
    jobs = []
    for n in ROBOTS:
        for integ in integrators:
            for dt in timesteps:
                for kv in kvs:
                    jobs.append(
                        (
                            n,
                            [
                                f"mujoco.integrator={integ}",
                                f"mujoco.timestep={dt}",
                                f"mujoco.kv={kv}",
                            ],
                        )
                    )
        for p in POINT_INERTIAS:
            jobs.append((n, [f"mujoco.point_inertia={p}"]))
    with ProcessPoolExecutor(max_workers=max(1, args.jobs)) as pool:
        rows = list(iter_bar(pool.map(run_one, jobs), "MuJoCo runs", total=len(jobs), unit="run"))
    configured = {n: run_one((n, [])) for n in ROBOTS}
    elapsed = time.perf_counter() - t0

    fig_dir = Path(args.figures)
    robots = {}
    for n in ROBOTS:
        red = reduced[n]
        fig = overlay_figure([red, configured[n]["result"]], fig_dir / f"mujoco_vs_reduced_{n}.png")
        res = configured[n].pop("result")
        keep = np.r_[True, np.diff(red.t) > 0]
        along = []
        for i, name in enumerate(res.coordinates):
            d = res.q[:, i] - np.interp(res.t, red.t[keep], red.q[keep, i])
            k = int(np.argmax(np.abs(d)))
            along.append(
                {"coordinate": name, "max": abs(d[k]), "t": float(res.t[k]), "final": d[-1]}
            )
        cfg = load_config(n)
        robots[n] = {
            "theta_final_reduced": float(red.q[-1, 2]),
            "theta_error_reduced": red.metrics()["theta_error"],
            "rtol": cfg.simulation["rtol"],
            "mujoco": {k: cfg.mujoco[k] for k in ("control_rate", "u_max", "point_inertia")},
            "rows": [{k: r[k] for k in ROW_KEYS} for r in rows if r["robot"] == n],
            "configured": configured[n],
            "overlay": os.path.relpath(fig, Path(args.out).parent),
            "along": along,
        }
    return {
        "robots": robots,
        "elapsed_s": elapsed,
        "jobs": args.jobs,
        "versions": {
            "mujoco": mujoco.__version__,
            "numpy": np.__version__,
            "python": platform.python_version(),
        },
        "machine": machine(),
    }


def render(sm: dict) -> str:
    """The page (without the other studies' sections), from its summary (:func:`measure`)."""
    lines = [TEXT_HEAD]
    for n, rb in sm["robots"].items():
        th_red = rb["theta_final_reduced"]
        mj = rb["mujoco"]
        lines.append(f"\n### {n}\n")
        lines.append(
            f"Reduced model (DOP853, rtol {rb['rtol']:g}): final "
            f"|theta - theta_r| = {rb['theta_error_reduced']:.4e} rad. Control rate "
            f"{mj['control_rate']:g} Hz, u_max {mj['u_max']:g}, point inertia "
            f"{mj['point_inertia']:g} kg m^2 in every row.\n"
        )
        lines.append(
            "| integrator | timestep [s] | kv | status | relative momentum drift | "
            "com drift [m] | abs(theta - theta_r) [rad] | "
            "abs(theta_mj - theta_red) [rad] | wall [s] |"
        )
        lines.append("|---|---|---|---|---|---|---|---|---|")
        for r in rb["rows"]:
            if "mujoco.point_inertia" in r["overrides"][0]:
                continue
            ok = r["status"] not in ("failed", "interrupted")  # the run reached its end
            dth = abs(float(wrap_angle(r["theta_final"] - th_red))) if ok else float("nan")
            lines.append(
                f"| {r['integrator']} | {r['timestep']:g} | {r['kv']:g} | "
                f"{r['status'] if ok else r['reason']} | {_fmt(r['drift']) if ok else '-'} | "
                f"{_fmt(r['com_drift']) if ok else '-'} | "
                f"{_fmt(r['theta_error']) if ok else '-'} | {_fmt(dth)} | {r['wall']:.2f} |"
            )
        c = rb["configured"]
        lines.append(
            f"\nConfigured run ({c['integrator']}, {c['timestep']:g} s, kv {c['kv']:g}, ki "
            f"{c['ki']:g}, feed-forward {c['feedforward']}): drift "
            f"{_fmt(c['drift'])}, com drift {_fmt(c['com_drift'])} m, abs(theta - theta_r) "
            f"{c['theta_error']:.4e} rad, abs(theta_mj - theta_red) "
            f"{abs(float(wrap_angle(c['theta_final'] - th_red))):.2e} rad; overlay: "
            f"`{rb['overlay']}`.\n"
        )
        lines.append(
            "Largest difference along the configured run (MuJoCo minus reduced, on "
            "MuJoCo's output grid):\n"
        )
        lines.append("| coordinate | max abs difference | at t [s] | final difference |")
        lines.append("|---|---|---|---|")
        for a in rb["along"]:
            lines.append(
                f"| {a['coordinate']} | {a['max']:.2e} | {a['t']:.3f} | {a['final']:+.2e} |"
            )
        lines.append("")
        lines.append("Point-mass rotational inertia (configured integrator, timestep and kv):\n")
        lines.append("| point_inertia [kg m^2] | theta final [rad] | change from 1e-9 [rad] |")
        lines.append("|---|---|---|")
        pr = [r for r in rb["rows"] if "mujoco.point_inertia" in r["overrides"][0]]
        base = next(r["theta_final"] for r in pr if r["point_inertia"] == POINT_INERTIAS[0])
        for r in pr:
            lines.append(
                f"| {r['point_inertia']:g} | {r['theta_final']:.12f} | "
                f"{r['theta_final'] - base:+.2e} |"
            )
    v = sm["versions"]
    lines.append(
        f"\nGenerated by `vcc-mj study physics_table` in {sm['elapsed_s']:.0f} s with "
        f"{sm['jobs']} processes; MuJoCo {v['mujoco']}, numpy {v['numpy']}, Python "
        f"{v['python']}.\n"
    )
    lines.append(TEXT_TAIL)
    return "\n".join(lines)


TEXT_HEAD = """# Physics of the MuJoCo models

This page says what the multibody models are, why they are the paper's robots, how the angular
momentum is measured, and how the integrator, the timestep and the servo gain were chosen. The
tables are written by `vcc-mj study physics_table` (rerun it after changing a model or a config).

## The models

`assets/robots/hopping_robot/hopping_robot.xml` and `assets/robots/space_robot/space_robot.xml`
hold one robot each (bodies, joints, velocity servos, sensors, default classes); the `scene.xml`
beside each includes it and sets the options: zero gravity (in flight the posture can change
only through the joints), RK4, an explicit timestep. The files carry the paper's values and open
as they are (`python -m mujoco.viewer --mjcf assets/robots/space_robot/scene.xml`); each robot's
`README.md` lists its parameters and where they sit in the MJCF.
At load time `vcc_mj.multibody.model.build_spec(cfg)` overwrites, through `mujoco.MjSpec`, every
value that depends on a parameter (masses, inertias, joint and mass positions, the visual
geometry) and every setting of the config's `mujoco:` section; `tests/test_mujoco_model.py`
checks that every key reaches the compiled model, that changing one changes it, and that the XML
holds exactly what the builder writes for the paper config.

Both robots move in the x-y plane and turn about +z. Everything is named: joints after the
paper's coordinates (`l`, `psi`, `theta`; `psi1`, `psi2`, `theta`), actuators after the inputs
(`l_dot`, `psi_dot`; `psi1_dot`, `psi2_dot`), the base body `base` with a site `base_cg` and a
`trackcom` camera `track` for renderers.

**Floating base: two slides and a hinge, not a free joint.** The slides `base_x`, `base_y` and the
hinge `theta` are the robot's exact planar coordinates: no constraint force (and so no solver
tolerance) is needed to keep the motion in the plane, theta is a joint coordinate read straight
from `qpos` (no quaternion to unwrap over turns), and with no external force the generalised
momenta of these three dofs are the robot's linear momentum and its angular momentum about the
moving base origin, which MuJoCo's equations of motion conserve on their own. A free joint would
add three out-of-plane dofs that stay at rest only by symmetry and would make theta a derived
quantity.

**Mass.** `inertiafromgeom="false"`: the physics is in explicit `<inertial>` elements only; the
geoms (body box, leg/arm capsules, spheres at the point masses) have no mass and no contacts
(`contype = conaffinity = 0`). No armature, damping, friction, stiffness or joint limits
(tested: all zero), so the model has nothing the paper's model does not have.

**Point masses.** MuJoCo needs a positive rotational inertia; each point-mass body has
`mujoco.point_inertia` (default 1e-9 kg m^2) on its diagonal. Its share of the angular momentum
is I_p |omega_z| per body, which the momentum test computes from MuJoCo's body angular velocities:
MuJoCo's L minus the reduced model's A(q) q_dot / m0 equals this share to 1e-12 of the momentum's
scale. Its effect on theta is measured below (rows with point_inertia 1e-7 and 1e-5): it is linear
in I_p, so at 1e-9 it is about 1e-10 rad to 1e-9 rad, six orders below the 1e-3 rad tolerance.

### Hopping robot: the geometry of eq. (34)

Body CG B (mass M, inertia J), waist hinge W at distance r from B, upper leg of length 2d with m2
at its centre, prismatic lower leg with m1 at the tip, 2d + l from W. In the base frame W is at
(0, -r) (the leg hangs along -y at theta = 0); the upper-leg frame is turned by -pi/2 so that its
x axis is the leg axis; the slide `l` is along it, its zero at the upper leg's end.

For point masses (B counts as one, plus J for the body's own rotation) the angular momentum about
the system CG is

    m0 L = m0 J theta_dot + sum over pairs i<j of m_i m_j (r_ij x r_ij_dot),   m0 = M + m1 + m2.

With e_w the direction B -> W (angle theta + const) and e_L the leg direction (angle
theta + psi + const'), the three pair vectors are r e_w + d e_L (B-m2), r e_w + (2d + l) e_L
(B-m1) and (d + l) e_L (m2-m1). For x = A e(phi1) + C e(phi2),
x × x_dot = A^2 phi1_dot + C^2 phi2_dot + A C (phi1_dot + phi2_dot) cos(phi2 - phi1)
+ A C_dot sin(phi2 - phi1). Collecting:

* psi_dot (terms with the leg's angle only): M m2 d^2 + M m1 (2d + l)^2 + m1 m2 (d + l)^2
  = m1 (m2 + M) l^2 + (m1 m2 + 4 m1 M + m2 M) d^2 + 2 m1 (m2 + 2M) l d = **c1**, plus the cross
  terms r M (m2 d + m1 (2d + l)) cos(phi2 - phi1) = **c2** cos(...);
* theta_dot: m0 J + c1 + 2 c2 cos(...) + M (m1 + m2) r^2 = m0 J + c1 + 2 c2 cos + **c3**;
* l_dot: only B-m1 has it off the pair axis: M m1 r sin(phi2 - phi1) = **b**.

So eq. (34) holds with cos psi and sin psi exactly when phi2 - phi1 = psi: at psi = 0 the leg
points straight away from the body CG (on the line B-W), and psi is counterclockwise like theta
(hinge axis +z). c1/m0 is the point-mass inertia of this layout about the system CG. The test
`test_angular_momentum_is_the_reduced_models_A_qdot` checks m0 L_MuJoCo = A(q) q_dot at random
states and velocities (also random base linear velocities, which must drop out) for the paper's
and three random parameter sets.

### Space robot: the geometry and sign convention of eq. (50)

Body CG B (M, J), hinge i at offset s_i from B, arm i of length l_i with m_i at its tip, arm
direction angle phi_i. The pair vectors are s_1 + l1 e(phi_1) (B-m1), s_2 + l2 e(phi_2) (B-m2) and
(s_2 - s_1) + l2 e(phi_2) - l1 e(phi_1) (m1-m2). Reading eq. (50):

1. **Where the joints sit.** The coefficient of theta_dot in a contains m1 m2 (l1^2 + l2^2 + 4 r^2)
   and M m_i r^2: |s_i| = r and |s_2 - s_1|^2 = 4 r^2, so s_2 = -s_1: the hinges are on
   opposite sides of the body CG, at (+r, 0) and (-r, 0) in the base frame.
2. **Where each arm points at psi = 0.** a contains 2 m1 l1 r (M + 2 m2) cos psi1: the B-m1 pair
   gives 2 M m1 r l1 cos(phi_1 - angle(s_1)) and the m1-m2 pair 2 m1 m2 (2r) l1 cos(phi_1 -
   angle(s_1)) (because s_2 - s_1 = -2 s_1 and the l1 term enters with a minus sign), which adds
   up to the printed term if cos(phi_1 - angle(s_1)) = cos psi1: at psi1 = 0 arm 1 points
   straight away from B through its hinge (along +x), and likewise arm 2 along -x.
3. **The cross term.** The m1-m2 pair gives -2 m1 m2 l1 l2 cos(phi_1 - phi_2); with
   phi_1 = theta + s psi1 and phi_2 = theta + pi + s psi2 this is +2 m1 m2 l1 l2 cos(psi1 - psi2)
   as printed, for either sense s = +-1 (the same sense for both arms: opposite senses would give
   cos(psi1 + psi2)).
4. **The sense.** The coefficient of psi1_dot works out to s (m1 (M + m2) l1^2 + m1 l1 r (M + 2 m2)
   cos psi1 + m1 m2 l1 l2 cos(psi1 - psi2)) = s b, and that of psi2_dot to s c. Eq. (50) is
   a theta_dot - b psi1_dot - c psi2_dot = 0, so s = -1: **psi1 and psi2 are measured clockwise,
   opposite to theta**. In the MJCF the arm hinges have axis (0, 0, -1) while `theta` has +z;
   arm 1's frame sits at (+r, 0, 0) with its x axis (the arm) along +x, arm 2's at (-r, 0, 0)
   turned by pi about z so that its arm points along -x.

A mirror-image layout (theta clockwise, psi counterclockwise) is the same robot; flipping only
the arm axes to +z, or putting both hinges on one side, breaks the momentum test by O(1)
(checked by hand: relative mismatch 1.2 and 0.65; for the hopping leg not pointing away from the
body at psi = 0: 1.4).

## The closed loop

The velocity servos are `<velocity kv=...>` on the actuated joints: force = kv (ctrl - q_dot)
[N s/m, N m s/rad], ctrlrange = +-u_max (the commanded u is clamped to it, and each control
instant with |u| > u_max is counted in `saturation_count`). The controller runs at
`mujoco.control_rate` (1 kHz) with 1/(control_rate timestep) physics steps between its instants;
it reads q from `qpos` through the named joints, lets the schedule end the segment (`t_end` or
`event`), computes u with the one VCC core and writes it to `ctrl`. This is the one closed loop of
every simulator (`vcc_mj.sim.loop.run`): the supervisor `vcc_mj.sim.supervisor.Supervisor`
(schedule, guards, statuses) drives the MuJoCo plant `vcc_mj.sim.plants.mujoco.MujocoPlant`, on
one `MjData` for a single run and on `mujoco.batch` for a batch, with the same read-outs. The
run starts at the servos' steady state: joint speeds = the first input, and the base velocities
solved from MuJoCo's own mass matrix so that the linear and angular momentum are zero (machine
precision).

Two servo additions, both on in the paper and converged configs (ki / kv = 600 1/s, feed-forward
`backward`) and off in the robust ones (accepted with the plain servo) and by default:
`mujoco.ki` > 0 adds the servo's integral part (a PI velocity servo, kv (u - q_dot) + ki
(integral of u - q), a second actuator whose activation integrates the same set point), and
`mujoco.feedforward` (`backward` or `predict`) the computed-torque feed-forward M_eff u_dot +
c_eff (`vcc_mj.sim.plants.feedforward`, written into `qfrc_applied` beside the servo, whose set
point stays the clamped u). What each buys: "Servo fidelity" below; the tables of this section
vary kv with the configs' ki and feed-forward.

What `schedule.u_limit` bounds is the commanded input: max_i |u_i| <= u_limit at every control
instant (`peak_u`; VCC and the baselines scale u to it as a whole). The joints' measured speed
(`peak_joint_speed`, MuJoCo's `qvel`) follows u with the servo's transient. Where u steps by du,
the angle error e = integral of (u - q_dot) of the PI servo with the feed-forward's c_eff obeys
M_eff e'' + kv e' + ki e = 0 from e' = du: the joint lags by about M_eff du / kv and, with
ki > 0, recovers that angle by passing the new set point -- by 0.40 m/s after a 5 m/s step of the
hopping robot's leg at its target, by 0.19 and 0.27 rad/s after one of the space robot's psi1
and psi2 at theirs (MuJoCo: 0.40, 0.18 and 0.27; 0.63 m/s from a corner of a loop where the leg
is out and M_eff larger). A plain velocity servo (ki = 0) does not pass it. So the baselines
never step to the bound: each departure from a path's start ramps up from gain waypoint_tol at
gain u_limit (`vcc_mj.core.baselines.JointPathController`), which only re-times the joint path,
and their measured joint speed stays within 1 % of u_limit (where a ramp ends, the backward
feed-forward's slope is one control period late and leaves the joint about M_eff accel / kv above
its set point: at most 5.026 measured, against 5.25-5.63 with the steps). VCC's stage switch is
such a step of its law: on the converged configs it takes the joints to 5.59 rad/s (space robot,
a reversal of 10 rad/s) and 5.79 m/s (hopping robot, 5 m/s).

## Angular momentum, its drift and the centre of mass

* `L_z` (column of trajectory.csv): the z component of the MJCF's `subtreeangmom` sensor
  `angmom` on the base body (MuJoCo's `subtree_angmom`), read after each control period's steps
  with the position- and velocity-dependent fields and sensors brought to the new state
  (`mj_step1` on MjData, `mjSTAGE_VEL` on `mujoco.batch`): the angular momentum of the whole
  robot about its own centre of mass. It is zero at t = 0 and stays zero exactly in the
  continuous dynamics; what is left is integration error.
* `max_abs_angular_momentum` = max over all control instants t_k (1 kHz, including t = 0) of
  |L_z(t_k)| [kg m^2/s].
* `relative_momentum_drift` = max_k |L_z(t_k)| / max_k J_eff(t_k) |theta_dot(t_k)|, where
  J_eff = J + M |p_B - c|^2 is the base body's moment of inertia about the system centre of mass
  c (p_B the body's own CG) and theta_dot the body's angular speed: the denominator is the peak
  angular momentum the base body alone carries about the system CG, the scale against which a
  spurious momentum would turn it (`peak_base_angular_momentum` in metrics.json).
* `com_drift` = max_k |c(t_k) - c(0)| in the plane [m]; c(0) is at the origin.

## Choosing integrator, timestep and servo gain

Two requirements pull against each other:

* **A stiff servo** follows u closely. Its lag is tau = I_eff / kv, with I_eff the joint's
  effective inertia 1 / (M^-1)_jj from MuJoCo's mass matrix (at the start and target postures:
  0.29-0.40 kg for the slide l, 0.25-0.80 kg m^2 for the waist, 0.14-0.20 kg m^2 for the arms),
  so tau = 0.25-0.8 ms for the hopping robot at kv = 1000 and 0.3-0.4 ms for the space robot at
  kv = 500. The MuJoCo run departs from the reduced model, where q1_dot = u exactly, by O(tau):
  in theta's final value this difference falls like 1/kv (columns
  "abs(theta_mj - theta_red)").
* **Integration error** grows with kv: at every control instant the set point jumps and the
  servo answers with a transient of time constant tau; an explicit integrator needs h << tau to
  follow it, and a fixed-step integrator conserves the angular and linear momentum (nonlinear
  functions M(q) q_dot of the state) only up to its truncation error. RK4 is unstable beyond
  h kv / I_eff ~ 2.8 (the `unstable` and `mujoco_warning` rows: the run fails when the joints
  move faster than 2 u_max between two control instants, the supervisor's joint-jump guard, or
  on MuJoCo's bad-qacc warning, whichever comes first; e.g. the space robot at 0.2 ms and
  kv = 2000: 2e-4 x 2000 / 0.14 = 2.8).

Euler, implicit and implicitfast are first order in the momentum: even at 0.05 ms, the smallest
step tried, they leave 3e-4 (hopping) and 1.4e-3 (space) of the base body's momentum and move
the centre of mass by 1.4 mm and 56 mm. At 1 ms a coarse first-order step fails outright:
implicitfast with kv = 2000 leaves 6e-3 (hopping) and 9.7e-2 (space) of it, the space robot's
centre of mass wanders 3.9 m, and its theta ends 1.08 rad from the target where the reduced
model ends 3.8e-3 rad from it. RK4 is fourth order and holds the drift to 1e-11..1e-4 where it
is stable. The settings were chosen from the RK4 rows as the cheapest that meet both
requirements of tests/test_mujoco_closed_loop.py with a margin of about 2 or more: drift <= 1e-5
and com drift < 1e-6 m, theta within 1e-3 rad of the reduced model: **RK4, 0.05 ms; kv = 1000
for the hopping robot, kv = 500 for the space robot**, whose arms are lighter and whose start
(psi2_dot = 65.7 rad/s braking at several hundred rad/s^2) makes the transients larger; the
space robot's u_max is 100 rad/s (the paper's start needs 65.7; with u_max = 20 the first 65 ms
saturate). At 0.1 ms the same gains give a
com drift of 9e-7 m (hopping) and 2e-6 m (space, kv = 500): too close to or over 1e-6 m.

The tables below are the full grid (control rate 1 kHz, paper scenarios; wall times are for one
process on a shared 2-core machine and only comparable within a table).
"""

TEXT_TAIL = """
## Why the two models differ along the way, and agree at the end

Along the run the MuJoCo trajectory departs from the reduced one by more than at the end (table
"Largest difference along the configured run"):

* hopping robot: at the switch (Ts = 0.2 s) the waist input steps from +1.2 to -9.4 rad/s; the
  servo follows in about a millisecond, during which psi and theta lag the reduced model's jump
  by about 1e-2 rad;
* space robot: in stage 1 psi2 is the zero dynamics, an integrator of the input (problem P3):
  the lag of the psi2 servo while it brakes from 65.7 rad/s, and the reaction torque of that
  braking on the psi1 servo (which delays H's decay by a few milliseconds), accumulate in psi2 to
  about 6e-2 rad at Ts.

Stage 2 steers psi (psi2) to its target with H held at 0 and keeps F = F0 invariant, so these
differences leave theta's final value within a few 1e-4 rad of the reduced model's: MuJoCo,
conserving the angular momentum on its own, confirms the reduced model's prediction, the hopping
robot's 0.354 rad miss included (its Ts = 0.2 s is too short, not a modelling artefact).
"""

if __name__ == "__main__":
    raise SystemExit(main())
