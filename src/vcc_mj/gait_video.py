"""The video of a gait run: the hopper's scene in MuJoCo, its recorded joints (the floating
base, the waist, the leg and the foot spring) at every frame, seen from the side by a camera
that follows the centre of mass along x (the ground stays in view), encoded by
:func:`vcc_mj.video.write_mp4`."""

from __future__ import annotations

import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

from .config import Config
from .gl_backend import gl_note, prepare_rendering
from .render import RenderUnavailable
from .result import SimulationResult
from .sim.gait import TRAJECTORY_JOINTS, Steps, build_hopper
from .video import VideoReport, VideoSettings, VideoSkipped, write_mp4

#: the camera's distance from the plane of motion [m] and its height above the ground [m]
CAMERA_DISTANCE = 11.0
CAMERA_HEIGHT = 2.5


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
        fewer than two samples.
    """
    if len(result.t) < 2:
        raise VideoSkipped("the run has fewer than two samples")
    prepare_rendering()
    if gl_note():
        raise RenderUnavailable(gl_note())
    import mujoco

    g = cfg.gait
    steps = Steps(g["step_height"], g["seed"]) if g["ground"] == "rough" else None
    m = build_hopper(cfg.params, gravity=g["gravity"], steps=steps)
    d = mujoco.MjData(m)
    cols = _columns(result)
    adr = [int(m.joint(n).qposadr[0]) for n in TRAJECTORY_JOINTS]
    times = settings.frame_times(float(result.t[0]), float(result.t[-1]))
    try:
        renderer = mujoco.Renderer(m, settings.height, settings.width)
    except Exception as exc:  # no context: EGL/GLFW missing
        raise RenderUnavailable(f"no OpenGL context: {exc}") from None
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    # looking straight along -z at the plane of motion, +y (up) at the top of the image
    cam.azimuth, cam.elevation, cam.distance = 90.0, -90.0, CAMERA_DISTANCE
    try:
        for t in times:
            for a, n in zip(adr, TRAJECTORY_JOINTS, strict=True):
                d.qpos[a] = float(np.interp(t, result.t, cols[n]))
            mujoco.mj_forward(m, d)
            # look along -z at the plane of motion (the model's x right, y up)
            cam.lookat[:] = [float(d.subtree_com[1][0]), CAMERA_HEIGHT, 0.0]
            renderer.update_scene(d, camera=cam)
            yield renderer.render().copy()
    finally:
        renderer.close()


def make_gait_video(
    cfg: Config, result: SimulationResult, path: str | Path, *, speed: float | None = None
) -> VideoReport:
    """Render and encode a gait run to ``path``; a missing backend or imageio skips it with
    the reason in the note (the run's outputs are not touched)."""
    t_wall = time.perf_counter()
    settings = VideoSettings.from_config(cfg, speed=speed)
    try:
        frames = gait_frames(cfg, result, settings)
        first = next(frames)

        def chain() -> Iterator[np.ndarray]:
            yield first
            yield from frames

        out, n = write_mp4(chain(), path, settings.fps)
    except (RenderUnavailable, VideoSkipped) as exc:
        return VideoReport(None, 0, f"video skipped: {exc}", time.perf_counter() - t_wall)
    wall = time.perf_counter() - t_wall
    note = (
        f"video: {out} ({n} frames, {settings.width}x{settings.height} at {settings.fps} fps, "
        f"{n / settings.fps:.1f} s, x{settings.speed:g} real time, rendered in {wall:.1f} s)"
    )
    return VideoReport(out, n, note, wall, n / wall if wall > 0 else float("nan"))


def render_gait_video(cfg: Config, run_output: Any, speed: float | None = None) -> str:
    """``run_output.out_dir / "video.mp4"`` of a finished gait run (a
    :class:`vcc_mj.runner.RunOutput`); returns the note."""
    out = Path(run_output.out_dir) / "video.mp4"
    return make_gait_video(cfg, run_output.result, out, speed=speed).note


__all__ = ["gait_frames", "make_gait_video", "render_gait_video"]
