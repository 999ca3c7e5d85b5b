"""The hop: the shortest flight against the joint-speed bound, and its MuJoCo run."""

from __future__ import annotations

import json
import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from ...config import load_config
from ...progress import iter_bar
from ...simulation import simulate_reduced
from ..common import (
    write_csv,
)
from .maps import fmt

HOP_LIMITS = (3.0, 4.0, 5.0, 7.0, 10.0, 15.0, 20.0)  # [m/s, rad/s]


def hop_tradeoff(out: Path, figures: Path) -> None:
    """Shortest flight against the joint-speed bound (configs/hopping_robot_hop.yaml, reduced
    model, DOP853): the first time after which theta and the joints stay within 1e-3; and the
    config itself in MuJoCo with gravity. The numbers go to ``out``, the figure and the video's
    last frame to ``figures``."""
    rows: dict[str, list] = {"u_limit": [], "t_land": [], "status": []}
    for u in iter_bar(HOP_LIMITS, "hop: u_limit", unit="run"):
        cfg = load_config(
            "hopping_robot_hop",
            [f"schedule.u_limit={u}", "simulation.T=6.0", "flight=null", f"mujoco.u_max={2 * u}"],
        )
        res = simulate_reduced(cfg)
        e = np.abs(res.q - res.q_target)
        e[:, 1:] = np.abs(np.angle(np.exp(1j * (res.q[:, 1:] - res.q_target[1:]))))
        bad = np.flatnonzero(np.any(e > 1e-3, axis=1))
        t_land = float(res.t[bad[-1] + 1]) if len(bad) and bad[-1] + 1 < len(res.t) else math.nan
        rows["u_limit"].append(u)
        rows["t_land"].append(t_land if len(bad) else 0.0)
        rows["status"].append(str(res.status))
        print(f"u_limit {u:g}: lands within 1e-3 after {t_land:.3f} s")
    write_csv(out / "hop_tradeoff.csv", rows)
    from ..simulation import simulate_mujoco

    cfg = load_config("hopping_robot_hop")
    res = simulate_mujoco(cfg)
    info = res.info
    qd = max(np.max(np.abs(res.extra[f"qdot_{c}"])) for c in ("l", "psi"))
    e = res.q[-1] - res.q_target
    hop = {
        "status": str(res.status),
        "theta_error": float(abs(e[2])),
        "joint_error": float(max(abs(e[0]), abs(e[1]))),
        "relative_momentum_drift": float(info["relative_momentum_drift"]),
        "peak_joint_speed": float(qd),
        "com_distance": float(res.extra["com_x"][-1] - res.extra["com_x"][0]),
        **info["flight"],
    }
    (out / "hop_mujoco.json").write_text(json.dumps(hop, indent=1))
    print(hop)
    from ..video import RenderUnavailable, VideoSkipped, save_poster_frame

    try:  # the video's last frame: the whole path of the centre of mass, the ground line
        save_poster_frame(cfg, res, figures / "hop_video.png", t=float(res.t[-1]))
    except (RenderUnavailable, VideoSkipped) as exc:
        print(f"no frame of the video: {exc}")
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(12, 4.5))
    ax.plot(rows["u_limit"], rows["t_land"], "o-")
    ax.axhline(1.0, color="0.5", ls="--", lw=0.8)
    ax.set_xlabel("joint-speed bound u_limit [m/s, rad/s]")
    ax.set_ylabel("shortest flight [s]")
    ax.set_title("landing posture within 1e-3 (reduced model, lambda = 40/s)")
    y = res.extra["com_y"] - res.extra["com_y"][0]
    v0, g = hop["takeoff_speed"], hop["gravity"]
    bx.plot(res.t, y, "k-", lw=2, label="MuJoCo, centre of mass")
    bx.plot(res.t, v0 * res.t - 0.5 * g * res.t**2, "c--", lw=1, label="v0 t - g t^2 / 2")
    cx = bx.twinx()
    cx.semilogy(res.t, np.abs(res.q[:, 2] - res.q_target[2]) + 1e-12, "r-", lw=1)
    cx.set_ylabel("|theta - theta_r| [rad]", color="r")
    bx.set_xlabel("t [s]")
    bx.set_ylabel("height of the centre of mass over take-off [m]")
    bx.set_title(f"MuJoCo, gravity on: theta error at touchdown {hop['theta_error']:.2g} rad")
    bx.legend(loc="lower center", fontsize=8)
    fig.tight_layout()
    figures.mkdir(parents=True, exist_ok=True)
    fig.savefig(figures / "hop.png", dpi=90)
    plt.close(fig)


def hop_text(hop: dict | None, trade: dict | None) -> str:
    if hop is None or trade is None:
        return "(not run: `vcc-mj study global --hop`)"
    pairs = zip(trade["u_limit"], trade["t_land"], strict=True)
    u_one = float(np.interp(1.0, trade["t_land"][::-1], trade["u_limit"][::-1]))
    t_five = float(np.interp(5.0, trade["u_limit"], trade["t_land"]))
    rows = "\n".join(f"| {u:g} | {fmt(t, '.3f')} |" for u, t in pairs)
    return (
        f"`vcc-mj run hopping_robot_hop --model mujoco` (gravity {hop['gravity']:g} m/s², "
        f"take-off speed {hop['takeoff_speed']:.4g} m/s up and {hop['forward_speed']:g} m/s "
        f"forward, flight {hop['duration']:g} s, {hop['com_distance']:.4g} m far): "
        f"status **{hop['status']}**, |θ − θr| = {hop['theta_error']:.2g} rad and joints within "
        f"{hop['joint_error']:.2g} at touchdown (t = {hop['t_final']:g} s, centre of mass "
        f"{hop['com_height_final']:.2g} m from its take-off height, apex "
        f"{hop['com_height_max']:.4g} m), "
        f"relative momentum drift {hop['relative_momentum_drift']:.2g}, peak joint speed "
        f"{hop['peak_joint_speed']:.4g} (u_limit 9.8; MuJoCo's servos overshoot it by about "
        "0.2 %, the actuators' range is 15). A 1 s flight needs a bound of "
        f"{u_one:.3g} (linear between the points below); at the global configs' 5 the shortest "
        f"flight is {t_five:.3g} s.\n\n"
        "Shortest flight against the joint-speed bound (reduced model, the hop config's gains, "
        "first time after which θ and the joints stay within 1e-3 of the landing posture):\n\n"
        "| u_limit [m/s, rad/s] | shortest flight [s] |\n|---|---|\n"
        + rows
        + "\n\n![hop](global/hop.png)\n\n"
        "`vcc-mj run hopping_robot_hop --model mujoco --video` films the hop with a fixed camera "
        "framing the whole flight (the parabola of the take-off speeds over `flight.duration`, "
        "swept with every posture of the run, and the simulated centre of mass), the centre of "
        "mass path as dots (solid: travelled; faint: still to come) and a ground line at the "
        "take-off height of the centre of mass; its last frame:\n\n"
        "![the hop's video at touchdown](global/hop_video.png)"
    )
