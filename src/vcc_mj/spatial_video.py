"""The video of a spatial run: the robot's scene in MuJoCo at the recorded attitude and joints
of every frame, and a ghost of the body at the target attitude.

The trajectory holds the attitude and the joints, not the base's position: with zero linear
momentum from rest the centre of mass stays where it started, so each frame places the base
so that the centre of mass is at the origin (exact up to that constant). The ghost is the base
body's box at the target attitude, translucent, with the edge of its +z face marked, around
the same centre: when the manoeuvre ends within tolerance the body fills it.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

from .config import Config
from .replay import replay_frames, replay_video
from .video import VideoReport, VideoSettings

#: the ghost's colour (RGBA)
GHOST_RGBA = (0.35, 0.85, 0.45, 0.3)
#: the camera's azimuth and elevation [deg] (it looks at the centre of mass)
CAMERA_AZIMUTH, CAMERA_ELEVATION = 135.0, -25.0


def body_box(m: Any, body: int) -> np.ndarray:
    """The half sizes [m] of the base body's box geom (the ghost's shape)."""
    box = [g for g in range(m.ngeom) if m.geom_bodyid[g] == body and m.geom_type[g] == 6]
    return np.array(m.geom_size[box[0]] if box else [0.2, 0.2, 0.2], float)


def add_target_ghost(scene: Any, centre: np.ndarray, target: np.ndarray, half: np.ndarray) -> None:
    """The base body's box at the target attitude (rotation matrix ``target``) around
    ``centre`` [m], translucent, its +z face's edge marked, into ``scene`` (an ``MjvScene``:
    a video frame's or the live viewer's ``user_scn``)."""
    import mujoco

    for size, offset in ((half, 0.0), (np.array([half[0], half[1], 0.004]), half[2])):
        if scene.ngeom >= scene.maxgeom:
            return
        mujoco.mjv_initGeom(
            scene.geoms[scene.ngeom],
            mujoco.mjtGeom.mjGEOM_BOX,
            size * (1.02 if offset == 0.0 else 1.0),
            np.asarray(centre, float) + target[:, 2] * offset,
            np.asarray(target, float).ravel(),
            np.array(GHOST_RGBA if offset == 0.0 else (*GHOST_RGBA[:3], 0.8), np.float32),
        )
        scene.ngeom += 1


def spatial_frames(cfg: Config, result: Any, settings: VideoSettings) -> Iterator[np.ndarray]:
    """Frames (height, width, 3) uint8 of a spatial run (a
    :class:`vcc_mj.sim.spatial.SpatialResult`) at the video's frame times.

    Raises
    ------
    RenderUnavailable
        no OpenGL backend (when the generator is first advanced).
    VideoSkipped
        fewer than two samples (:func:`vcc_mj.replay.replay_frames`).
    """
    import mujoco

    from .core.spatial.rotations import qmat, qnormalize
    from .sim import spatial

    sc = spatial.SpatialScenario.of(cfg)
    m = spatial.plant_model(sc)
    cols = result.columns()
    base = m.joint(sc.base)
    qa = int(base.qposadr[0])
    body = int(base.bodyid[0])
    jq = [int(m.joint(j).qposadr[0]) for j in sc.actuated]
    half = body_box(m, body)
    target = qmat(np.asarray(sc.q_target, float))

    def pose(d: Any, t: float) -> None:
        q = np.array([np.interp(t, result.t, cols[f"q_{a}"]) for a in "wxyz"])
        d.qpos[qa + 3 : qa + 7] = qnormalize(q)
        for a, j in zip(jq, sc.actuated, strict=True):
            d.qpos[a] = float(np.interp(t, result.t, cols[j]))
        d.qpos[qa : qa + 3] = 0.0
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        d.qpos[qa : qa + 3] = -d.subtree_com[body]

    def decorate(scene: Any, d: Any, t: float) -> None:
        add_target_ghost(scene, d.xpos[body], target, half)

    # the arms' reach sets the distance: the whole robot in view, whatever its size
    reach = float(m.stat.extent)

    def camera(cam: Any, d: Any) -> None:
        cam.azimuth, cam.elevation, cam.distance = CAMERA_AZIMUTH, CAMERA_ELEVATION, 1.6 * reach
        cam.lookat[:] = 0.0  # the centre of mass

    return replay_frames(m, result.t, pose, settings, camera=camera, decorate=decorate)


def make_spatial_video(
    cfg: Config, result: Any, path: str | Path, *, speed: float | None = None
) -> VideoReport:
    """Render and encode a spatial run to ``path`` (:func:`vcc_mj.replay.replay_video`)."""
    return replay_video(lambda settings: spatial_frames(cfg, result, settings), cfg, path, speed)


__all__ = ["add_target_ghost", "body_box", "make_spatial_video", "spatial_frames"]
