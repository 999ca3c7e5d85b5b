"""Videos of a recorded run replayed in its MuJoCo scene: the poses of the trajectory set into
the model frame by frame, rendered and encoded by :func:`vcc_mj.video.write_mp4`.

What differs between robots is given as functions: how a recorded time becomes a pose
(``pose(data, t)``: qpos set, before ``mj_forward``), where the camera looks
(``camera(cam, data)``) and what is drawn besides the model (``decorate(scene, data, t)``: a
target ghost, for example). The gait's video (:mod:`vcc_mj.gait_video`) and a spatial run's
(:mod:`vcc_mj.spatial_video`) are built on it.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np

from .gl_backend import gl_note, prepare_rendering
from .render import RenderUnavailable
from .video import VideoReport, VideoSettings, VideoSkipped, write_mp4


def replay_frames(
    model: Any,
    samples: np.ndarray,
    pose: Callable[[Any, float], None],
    settings: VideoSettings,
    *,
    camera: Callable[[Any, Any], None] | str | None = None,
    decorate: Callable[[Any, Any, float], None] | None = None,
) -> Iterator[np.ndarray]:
    """Frames (height, width, 3) uint8 of ``model`` replaying a run recorded at the times
    ``samples`` [s]: one frame at each of the video's frame times from the first sample to the
    last (:meth:`VideoSettings.frame_times`), the pose set by ``pose(data, t)``.

    ``camera``: a function that aims a free :class:`mujoco.MjvCamera` at each frame, or the
    name of one of the model's cameras, or None (MuJoCo's default view).

    Raises
    ------
    VideoSkipped
        fewer than two samples (at once: nothing is rendered).
    RenderUnavailable
        no OpenGL backend (when the generator is first advanced).
    """
    t = np.asarray(samples, float)
    if len(t) < 2:
        raise VideoSkipped("the run has fewer than two samples")
    times = settings.frame_times(float(t[0]), float(t[-1]))
    return _render(model, times, pose, settings, camera, decorate)


def _render(
    model: Any,
    times: np.ndarray,
    pose: Callable[[Any, float], None],
    settings: VideoSettings,
    camera: Callable[[Any, Any], None] | str | None,
    decorate: Callable[[Any, Any, float], None] | None,
) -> Iterator[np.ndarray]:
    """The frames of :func:`replay_frames` at the simulated ``times`` [s]."""
    prepare_rendering()
    if gl_note():
        raise RenderUnavailable(gl_note())
    import mujoco

    d = mujoco.MjData(model)
    try:
        renderer = mujoco.Renderer(model, settings.height, settings.width)
    except Exception as exc:  # no context: EGL/GLFW missing
        raise RenderUnavailable(f"no OpenGL context: {exc}") from None
    cam: Any = camera
    if callable(camera):
        cam = mujoco.MjvCamera()
        cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    try:
        for t in times:
            pose(d, float(t))
            mujoco.mj_forward(model, d)
            if callable(camera):
                camera(cam, d)
            if cam is None:
                renderer.update_scene(d)
            else:
                renderer.update_scene(d, camera=cam)
            if decorate is not None:
                decorate(renderer.scene, d, float(t))
            yield renderer.render().copy()
    finally:
        renderer.close()


def encode(
    frames: Callable[[], Iterator[np.ndarray]], path: str | Path, settings: VideoSettings
) -> VideoReport:
    """Encode the frames ``frames()`` yields to ``path``; a missing backend, imageio or too
    few samples skip it with the reason in the note (nothing else is touched)."""
    t_wall = time.perf_counter()
    try:
        it = frames()
        first = next(it)

        def chain() -> Iterator[np.ndarray]:
            yield first
            yield from it

        out, n = write_mp4(chain(), path, settings.fps)
    except (RenderUnavailable, VideoSkipped) as exc:
        return VideoReport(None, 0, f"video skipped: {exc}", time.perf_counter() - t_wall)
    wall = time.perf_counter() - t_wall
    note = (
        f"video: {out} ({n} frames, {settings.width}x{settings.height} at {settings.fps} fps, "
        f"{n / settings.fps:.1f} s, x{settings.speed:g} real time, rendered in {wall:.1f} s)"
    )
    return VideoReport(out, n, note, wall, n / wall if wall > 0 else float("nan"))


def replay_video(
    frames: Callable[[VideoSettings], Iterator[np.ndarray]],
    cfg: Any,
    path: str | Path,
    speed: float | None = None,
) -> VideoReport:
    """Encode ``frames(settings)`` to ``path`` at the config's ``video:`` settings (``speed``
    overriding its playback speed); a missing backend or imageio skips it with the reason in
    the note (the run's outputs are not touched)."""
    settings = VideoSettings.from_config(cfg, speed=speed)
    return encode(lambda: frames(settings), path, settings)


__all__ = ["encode", "replay_frames", "replay_video"]
