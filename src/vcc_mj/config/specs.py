"""The schema of every config section: each field's unit, range, default and why."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from ..sim.kinds import FEEDFORWARD
from .schema import Choice, Flag, Num

SCHEDULES = ("fixed", "event", "cycles", "global")
INTEGRATORS = ("Euler", "RK4", "implicit", "implicitfast")


# --------------------------------------------------------------------------------------------
GAIN_SPEC = {
    "lambda1": Num("1/s", gt=0, le=1e4),
    "lambda2": Num("1/s", gt=0, le=1e4),
    "lambda3": Num("1/s", gt=0, le=1e4),
}

SCHEDULE_SPEC = {
    "kind": Choice(SCHEDULES, required=False, default="fixed"),
    # required by kind fixed (checked in _check_consistency), ignored by event and cycles
    "Ts": Num("s", gt=0, required=False),
    # event / cycles schedules (ignored by "fixed")
    "H_tol": Num("same unit as H", gt=0, required=False, default=1e-6),
    "F_tol": Num("rad", gt=0, required=False, default=1e-6),
    "Ts_max": Num("s", gt=0, required=False),
    "theta_tol": Num("rad", gt=0, required=False, default=1e-5),
    "max_cycles": Num("", ge=1, le=100, required=False, default=5, integer=True),
    "departure": Num("same unit as H", gt=0, required=False, default=0.2),
    # stage 0 (departure) first when H(q0) = 0, for any kind (vcc_mj.departure); otherwise
    # such a start is refused
    "depart": Flag(),
    "lambda2_stage1": Num("1/s", gt=0, required=False),
    # cycles: stage 2 of a cycle ends once |H| <= H_tol and |N - N0| <= N_tol
    "N_tol": Num("same unit as N", gt=0, required=False, default=1e-6),
    # any kind: bound on max |u_i| by scaling both inputs by one factor (vcc.scale_to_limit)
    "u_limit": Num("rad/s or m/s", gt=0, required=False),
    # a plant that is not the model (docs/robustness.md), absent: off. Event / cycles: stage 1
    # also ends once |N - N at its start| reaches N_excursion_max, or once |F - F0| (above F_tol)
    # / |H|^(lambda2/lambda1), constant on the model's stage-1 path, has grown F_growth_max times
    # (anti-windup). Cycles: each cycle after the first is a loop in the joints (H out to
    # +-loop_size, N by a planned travel of at most loop_max_travel, H back, N back) whose
    # travel the model's holonomy gives, instead of a departure and stages 1 and 2.
    "N_excursion_max": Num("same unit as N", gt=0, le=1e3, required=False),
    "F_growth_max": Num("", gt=1, le=1e6, required=False),
    "loop_size": Num("same unit as H", gt=0, le=10, required=False),
    "loop_max_travel": Num("same unit as N", gt=0, le=1e3, required=False),
    # ... and |h| = min(loop_size, loop_shrink sqrt(|theta - theta_r|)) for small corrections
    "loop_shrink": Num("unit of H / sqrt(rad)", gt=0, le=1e3, required=False),
    # global (docs/global.md): joint legs planned on the model; a leg ends once both joints are
    # within move_tol of their references; at most max_turns whole turns of a joint in a plan
    "move_tol": Num("rad or m", gt=0, le=0.1, required=False),
    "max_turns": Num("", ge=0, le=10, required=False, integer=True),
}

#: the schedule keys each kind reads (H_tol, F_tol: also the guards'; u_limit: the controller's)
SCHEDULE_KEYS_USED: dict[str, frozenset[str]] = {
    "fixed": frozenset({"kind", "Ts", "H_tol", "F_tol", "depart", "departure", "u_limit"}),
    "event": frozenset(
        {"kind", "H_tol", "F_tol", "Ts_max", "lambda2_stage1", "depart", "departure", "u_limit"}
        | {"N_excursion_max", "F_growth_max"}
    ),
    "cycles": frozenset(SCHEDULE_SPEC) - {"Ts", "depart", "move_tol", "max_turns"},
    # joint legs only (vcc_mj.core.reorient): no stage 1, no departure
    "global": frozenset(
        {"kind", "N_tol", "move_tol", "theta_tol", "max_cycles", "max_turns", "loop_size"}
        | {"u_limit"}
    ),
}


def ignored_schedule_keys(raw_schedule: Any, kind: str) -> list[str]:
    """Keys given in a raw ``schedule:`` section that schedule ``kind`` does not read.

    A key at its default value (as every resolved config holds them) is not reported.
    """
    if not isinstance(raw_schedule, Mapping):
        return []
    used = SCHEDULE_KEYS_USED.get(kind, frozenset(SCHEDULE_SPEC))
    out = []
    for key, value in raw_schedule.items():
        spec = SCHEDULE_SPEC.get(key)
        if spec is None or key in used:
            continue
        if spec.default is not None and value == spec.default:
            continue
        out.append(str(key))
    return out


SIMULATION_SPEC = {
    "T": Num("s", gt=0, le=1e4),
    "rtol": Num("", gt=0, lt=1e-2, required=False, default=1e-10),
    "atol": Num("", gt=0, lt=1e-2, required=False, default=1e-12),
    "output_dt": Num("s", gt=0, required=False, default=0.005),
    # stop when the normalised P2 margin falls below this (vcc_mj.sim.supervisor); mu <= 1 at
    # the start
    "singular_threshold": Num("", gt=0, lt=1, required=False, default=1e-3),
}

MUJOCO_SPEC = {
    "timestep": Num("s", gt=0, le=0.01, required=False, default=1e-4),
    "integrator": Choice(INTEGRATORS, required=False, default="RK4"),
    "control_rate": Num("Hz", gt=0, le=1e6, required=False, default=1000.0),
    "kv": Num("N m s/rad or N s/m", gt=0, required=False, default=200.0),
    # integral action of the servos: force kv (u - q_dot) + ki (integral of u - q), 0: none.
    # A load on the joint (centrifugal, reaction) leaves a velocity servo a steady speed error
    # load / kv; the integral term removes it (docs/physics.md, "Servo fidelity")
    "ki": Num("N m/rad or N/m", ge=0, le=1e9, required=False, default=0.0),
    # the servos' computed-torque feed-forward M_eff u_dot + c_eff (vcc_mj.sim.plants.feedforward,
    # docs/servo_fidelity.md) and how it estimates u_dot; none: a plain velocity servo
    "feedforward": Choice(FEEDFORWARD, required=False, default="none"),
    "u_max": Num("rad/s or m/s", gt=0, required=False, default=50.0),
    # time constant of a first-order low-pass between the set point u and the servo (MuJoCo's
    # filter dynamics), 0: none. A step of u then reaches the stiff servo as a ramp, whose
    # transient RK4 resolves: the Gymnasium environments set it (docs/envs.md, "Momentum")
    "setpoint_filter": Num("s", ge=0, le=1.0, required=False, default=0.0),
    "point_inertia": Num("kg m^2", gt=0, le=1e-3, required=False, default=1e-9),
}

#: the simulated robot where it is not the controller's model (plant.params is checked apart)
PLANT_SPEC: dict[str, Num | None] = {
    "params": None,  # a mapping like params:, checked by _check_plant
    # on the actuated joints: viscous damping, rotor inertia, dry friction (MuJoCo's joint
    # damping, armature, frictionloss)
    "joint_damping": Num("N m s/rad or N s/m", ge=0, le=1e6, required=False, default=0.0),
    "armature": Num("kg m^2 or kg", ge=0, le=1e6, required=False, default=0.0),
    "friction": Num("N m or N", ge=0, le=1e6, required=False, default=0.0),
}

#: what the controller reads: every coordinate plus Gaussian noise
SENSOR_SPEC = {
    "noise_std": Num("rad or m", ge=0, le=1.0, required=False, default=0.0),
    "seed": Num("", ge=0, le=2**32 - 1, required=False, default=0, integer=True),
}

#: which controller closes the loop: VCC (gains, schedule) or a baseline of the literature
#: (vcc_mj.core.baselines: steer the joints to the target, then joint loops re-planned from the
#: measured body angle), all under schedule.u_limit
CONTROLLERS = ("vcc", "sinusoids", "holonomy_loops")
CONTROLLER_SPEC = {
    "kind": Choice(CONTROLLERS, required=False, default="vcc"),
    # baselines only: rate at which the joints return to their path
    "gain": Num("1/s", gt=0, le=1e3, required=False, default=20.0),
    # largest excursion of the first / second actuated joint from its target in one loop
    # (absent: per robot, its baseline_sizes in vcc_mj.robots)
    "size1": Num("unit of the first joint", gt=0, le=100, required=False),
    "size2": Num("unit of the second joint", gt=0, le=100, required=False),
    # a straight-line joint motion has arrived within this; another loop while |theta error| >
    # theta_tol
    "waypoint_tol": Num("rad or m", gt=0, le=0.1, required=False, default=1e-4),
    "theta_tol": Num("rad", gt=0, le=1.0, required=False, default=1e-4),
}

#: what counts as reaching the target: a run that ends outside it says it has not converged
TOLERANCE_SPEC = {
    "theta": Num("rad", gt=0, le=math.pi, required=False, default=1e-3),
    "joints": Num("rad or m", gt=0, le=1e3, required=False, default=1e-3),
}

#: a flight under gravity (optional section; absent: zero gravity, as in orbit): the robot leaves
#: the ground with the vertical centre-of-mass speed g duration / 2 and lands duration s later
FLIGHT_SPEC = {
    "duration": Num("s", gt=0, le=100),
    "gravity": Num("m/s^2", ge=0, le=100, required=False, default=9.81),
    # horizontal centre-of-mass speed at take-off (a hop forward: the path is a parabola in the
    # plane, not only in time); a uniform translation, so the turn is unchanged
    "forward_speed": Num("m/s", ge=-100, le=100, required=False, default=0.0),
}

VIDEO_SPEC = {
    "fps": Num("frames/s", gt=0, le=240, required=False, default=30.0, integer=True),
    "width": Num("px", ge=16, le=4096, required=False, default=640, integer=True),
    "height": Num("px", ge=16, le=4096, required=False, default=480, integer=True),
    "speed": Num("x real time", gt=0, le=100, required=False, default=1.0),
}

TOP_SPEC = (
    "scenario",
    "description",
    "system",
    "params",
    "initial",
    "target",
    "gains",
    "schedule",
    "simulation",
    "mujoco",
    "plant",
    "sensors",
    "tolerance",
    "controller",
    "video",
    "mjcf",
    "flight",
    # a hopping gait in MuJoCo instead of a VCC run (vcc_mj.config.gait)
    "gait",
)
