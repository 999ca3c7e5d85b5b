"""A ``gait:`` config run: :func:`vcc_mj.sim.gait.run_gait` from the config, its outcome as the
one :class:`~vcc_mj.result.SimulationResult` the run/outputs machinery writes (metrics.json
with the per-hop metrics and the run's status, the trajectory file).

The trajectory's coordinates are the robot's (l, psi, theta), its inputs the servos' rate set
points; the VCC columns H, F, N and the P2 margin do not apply to a gait and are NaN, ``stage``
is 0. The gait's own columns are in ``extra``: the floating base (``base_x``, ``base_y``
[m]), the foot spring ``spring`` [m], the joints' rates, the centre of mass, ``L_z``, the
:class:`~vcc_mj.robots.hopper.Phase` and the hop number.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from .config import Config
from .config.gait import hop_commands
from .core.gait import GaitGains, HopCommand
from .result import SimulationResult
from .robots.hopper import CONTACT, ROBOT
from .sim.gait import GaitOptions, GaitResult, Steps, gait_summary, run_gait

#: the trajectory's sample interval [control periods of 1 ms]: 500 samples per simulated second
RECORD_EVERY = 2


def hop_metrics(res: GaitResult) -> list[dict[str, Any]]:
    """Per hop (its flight, its touchdown and the stance after it): the commands, the apex
    height [m], the flight's forward speed [m/s], the angular momentum at lift-off [kg m^2/s],
    the touchdown's attitude and leg-angle errors [rad], the foot's slip in the stance [m], the
    flight's momentum drift (relative), and the hop's status."""

    def num(x: float) -> float | None:
        return None if math.isnan(x) else float(x)

    return [
        {
            "hop": h.hop,
            "command": dict(h.command),
            "apex_height_m": num(h.apex),
            "forward_speed_m_s": num(h.speed),
            "liftoff_momentum_kg_m2_s": num(h.L_liftoff),
            "touchdown_attitude_error_rad": num(h.theta_error),
            "touchdown_leg_angle_error_rad": num(h.leg_angle_error),
            "leg_angle_command_rad": num(h.leg_angle_cmd),
            "foot_slip_m": num(h.foot_slip),
            "flight_momentum_drift": num(h.momentum_drift),
            "flight_s": num(h.t_touchdown - h.t_liftoff),
            "status": h.status,
            "reason": h.reason,
        }
        for h in res.hops
    ]


def commands_of(cfg: Config) -> list[HopCommand]:
    """The config's hop commands, one per hop."""
    return [HopCommand(**c) for c in hop_commands(cfg.gait)]


def gains_of(cfg: Config) -> GaitGains:
    """The config's gait controller gains (``gait.gains``, defaults :class:`GaitGains`'s)."""
    return GaitGains(**cfg.gait["gains"])


def gait_of(cfg: Config, progress: Callable[[float], None] | None = None) -> GaitResult:
    """Run the config's gait (flat ground, or the steps of ``gait.step_height`` and
    ``gait.seed``), sampling its trajectory."""
    g = cfg.gait
    steps = Steps(g["step_height"], g["seed"]) if g["ground"] == "rough" else None
    options = GaitOptions(
        gravity=float(g["gravity"]),
        gains=gains_of(cfg),
        params=cfg.params,
        steps=steps,
        record_every=RECORD_EVERY,
        progress=progress,
    )
    return run_gait(commands_of(cfg), int(g["hops"]), options)


def simulate_gait(
    cfg: Config, *, progress: Callable[[float], None] | None = None
) -> SimulationResult:
    """The gait of ``cfg`` in MuJoCo as a :class:`SimulationResult` (model ``mujoco``).

    Status ``converged`` when every hop landed, ``failed`` with reason ``fell`` (the hop's
    number in the message) at a fall; metrics.json's ``gait`` holds the summary
    (:func:`~vcc_mj.sim.gait.gait_summary`) and the per-hop metrics (:func:`hop_metrics`).
    """
    res = gait_of(cfg, progress)
    tr = res.trajectory
    coords = ROBOT.coordinate_names()
    t = tr["time"]
    nan = np.full(len(t), np.nan)
    q = np.column_stack([tr[c] for c in coords])
    u = np.column_stack([tr["ctrl_l_dot"], tr["ctrl_psi_dot"]])
    extra = {
        k: v for k, v in tr.items() if k not in ("time", *coords, "ctrl_l_dot", "ctrl_psi_dot")
    }
    last = res.hops[-1]
    q_target = np.array([1.0, last.leg_angle_cmd - last.theta_cmd, last.theta_cmd])
    summary = gait_summary(res)
    info = {
        "gait": {"summary": summary, "hops": hop_metrics(res), **res.info},
        "spring_joint": CONTACT.spring_joint,
    }
    return SimulationResult(
        scenario=cfg.scenario,
        model="mujoco",
        system=cfg.system,
        coordinates=coords,
        inputs=("l_dot", "psi_dot"),
        angles=ROBOT.angles,
        q_target=q_target,
        t=t,
        q=q,
        u=u,
        stage=np.zeros(len(t), dtype=int),
        H=nan,
        F=nan.copy(),
        N=nan.copy(),
        F0=math.nan,
        p2_margin=nan.copy(),
        extra=extra,
        info=info,
        status=str(res.status),
        reason=None if res.reason is None else str(res.reason),
        message=res.message,
        wall_time_s=res.wall_time_s,
    )


def expected_duration(cfg: Config) -> float:
    """About how long the gait runs [s] of simulated time (for a progress bar): per hop the
    ballistic flight from the touchdown height 3.2 m to the apex and back, and a 0.16 s
    stance."""
    g = cfg.gait
    total = 0.0
    for c in hop_commands(g):
        total += 2.0 * math.sqrt(2.0 * max(c["apex_height"] - 3.2, 0.01) / g["gravity"]) + 0.16
    return total


__all__ = [
    "RECORD_EVERY",
    "commands_of",
    "expected_duration",
    "gains_of",
    "hop_metrics",
    "simulate_gait",
]
