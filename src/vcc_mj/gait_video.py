"""The video of a gait run: the hopper's scene in MuJoCo, its recorded joints (the floating
base, the waist, the leg and the foot spring) at every frame, seen from the side by a camera
that follows the centre of mass along x (the ground stays in view), encoded by
:func:`vcc_mj.video.write_mp4`."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

from .config import Config
from .replay import replay_frames, replay_video
from .result import SimulationResult
from .sim.gait import TRAJECTORY_JOINTS, Steps, build_hopper
from .video import VideoReport, VideoSettings

#: the camera's distance from the plane of motion [m] and its height above the ground [m]
CAMERA_DISTANCE = 11.0
CAMERA_HEIGHT = 2.5


def follow_camera(cam: Any, d: Any) -> None:
    """Aim the free camera ``cam`` at the plane of motion from the side (the model's x right,
    y up, looking along -z), following the centre of mass of ``d`` along x, the ground in
    view."""
    cam.azimuth, cam.elevation, cam.distance = 90.0, -90.0, CAMERA_DISTANCE
    cam.lookat[:] = [float(d.subtree_com[1][0]), CAMERA_HEIGHT, 0.0]


def _columns(result: SimulationResult) -> dict[str, np.ndarray]:
    cols = {c: result.q[:, i] for i, c in enumerate(result.coordinates)}
    cols.update(result.extra)
    return cols


def gait_frames(
    cfg: Config, result: SimulationResult, settings: VideoSettings
) -> Iterator[np.ndarray]:
    """Frames (height, width, 3) uint8 of a gait run at the video's frame times.

    Raises
    ------
    RenderUnavailable
        no OpenGL backend (when the generator is first advanced).
    VideoSkipped
        fewer than two samples (:func:`vcc_mj.replay.replay_frames`).
    """
    g = cfg.gait
    steps = Steps(g["step_height"], g["seed"]) if g["ground"] == "rough" else None
    m = build_hopper(cfg.params, gravity=g["gravity"], steps=steps)
    cols = _columns(result)
    adr = [int(m.joint(n).qposadr[0]) for n in TRAJECTORY_JOINTS]

    def pose(d: Any, t: float) -> None:
        for a, n in zip(adr, TRAJECTORY_JOINTS, strict=True):
            d.qpos[a] = float(np.interp(t, result.t, cols[n]))

    return replay_frames(m, result.t, pose, settings, camera=follow_camera)


def make_gait_video(
    cfg: Config, result: SimulationResult, path: str | Path, *, speed: float | None = None
) -> VideoReport:
    """Render and encode a gait run to ``path`` (:func:`vcc_mj.replay.replay_video`)."""
    return replay_video(lambda settings: gait_frames(cfg, result, settings), cfg, path, speed)


__all__ = ["follow_camera", "gait_frames", "make_gait_video"]
