"""``vcc-mj view CONFIG``: the closed loop of ``vcc-mj run --model mujoco``, live in a window.

The run is the one of :func:`vcc_mj.simulation.simulate_mujoco` -- the same runs, supervisor,
plant (one ``MjData``) and :func:`vcc_mj.sim.loop.run` -- with a recorder that hands the
``MjData`` to ``mujoco.viewer``'s passive viewer about 60 times per second and holds the loop
to real time (times ``speed``). A translucent cyan ghost shows the target posture, as in the
videos. A spatial robot's run (:func:`view_spatial`) is
:func:`vcc_mj.sim.spatial.simulate_spatial` watched at every control instant, the target
attitude as a ghost of the body. The viewer needs a display: without one,
:func:`display_problem` says so and the CLI points to the offscreen video (``vcc-mj run CONFIG
--model mujoco --video``).
"""

from __future__ import annotations

import os
import sys
import threading
import time
import warnings
from typing import Any

import numpy as np

from .config import Config
from .errors import VCCError

#: Frames per second of wall time handed to the viewer.
VIEWER_FPS = 60.0


class DisplayUnavailable(VCCError):
    """The live viewer cannot open a window here; the message says why and what to do."""


class ViewerClosed(KeyboardInterrupt):
    """The viewer's window was closed during the run: an interruption (the run ends
    ``interrupted`` and keeps what it recorded), named as such in its message."""

    signal_name = "closing the viewer's window"


def no_display_message(why: str, config: str = "CONFIG") -> str:
    """The one paragraph ``vcc-mj view`` prints when it cannot open a window."""
    return (
        f"vcc-mj view opens a window (MuJoCo's passive viewer, through GLFW) and cannot here: "
        f"{why}. To watch the same closed loop without a display, render it offscreen (EGL, no "
        f"display or GPU needed): vcc-mj run {config} --model mujoco --video writes video.mp4, "
        "with the target posture as a ghost. On a machine with a screen, run vcc-mj view there "
        "(or forward a display, e.g. ssh -X, or start one with xvfb-run)."
    )


def display_problem() -> str | None:
    """Why no window can be opened (None: GLFW initialised, a window should open)."""
    if sys.platform.startswith("linux") and not (
        os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
    ):
        return "there is no display (neither DISPLAY nor WAYLAND_DISPLAY is set)"
    try:
        import glfw
    except ImportError as exc:
        return f"the glfw package is missing ({exc})"
    try:
        with warnings.catch_warnings():  # GLFW warns, then fails; the paragraph says it all
            warnings.simplefilter("ignore")
            ok = glfw.init()
    except Exception as exc:  # the library itself cannot be loaded
        return f"GLFW cannot start ({exc})"
    if not ok:
        where = os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY") or "?"
        return f"GLFW cannot connect to the display {where!r}"
    return None


def require_display() -> None:
    """Raise :class:`DisplayUnavailable` with :func:`display_problem`'s reason, if any."""
    why = display_problem()
    if why is not None:
        raise DisplayUnavailable(why)


class _Pacer:
    """Holds a run to real time (times ``speed``) and hands the viewer a frame about
    :data:`VIEWER_FPS` times per wall second; called with the simulated time [s]."""

    def __init__(self, viewer: Any, speed: float) -> None:
        self.viewer, self.speed = viewer, speed
        self.wall0 = time.perf_counter()
        self.next_frame = 0.0
        self.closed = False

    def __call__(self, t_sim: float) -> None:
        if self.closed:  # the loop samples the interrupted instant once more: let it
            return
        wall = time.perf_counter() - self.wall0
        if wall < self.next_frame and t_sim / self.speed < self.next_frame:
            return
        ahead = t_sim / self.speed - wall
        if ahead > 0:
            time.sleep(ahead)
        if not self.viewer.is_running():
            self.closed = True
            raise ViewerClosed("viewer closed")
        self.viewer.sync()
        self.next_frame = max(wall, t_sim / self.speed) + 1.0 / VIEWER_FPS


class _LiveView:
    """A :class:`vcc_mj.sim.loop.Recorder` that shows the run in the viewer at real time."""

    def __init__(self, viewer: Any, dt_ctrl: float, speed: float) -> None:
        self.dt = dt_ctrl
        self.pace = _Pacer(viewer, speed)

    def switched(self, sup: Any, plant: Any, changes: list) -> None:
        return None

    def sample(self, sup: Any, plant: Any, idx: np.ndarray, u: np.ndarray, last: Any) -> None:
        self.pace(plant.k * self.dt)


def add_ghost(model: Any, handles: Any, scene: Any, q_target: np.ndarray) -> None:
    """Translucent geoms of the robot at ``q_target`` (centre of mass at the origin, where the
    closed loop keeps the robot's) into ``scene`` (the viewer's ``user_scn``)."""
    import mujoco

    from .render import GHOST_RGBA

    ghost = mujoco.MjData(model)
    handles.set_state(model, ghost, q_target, np.zeros(2))
    n0 = scene.ngeom
    mujoco.mjv_addGeoms(
        model,
        ghost,
        mujoco.MjvOption(),
        mujoco.MjvPerturb(),
        int(mujoco.mjtCatBit.mjCAT_DYNAMIC),
        scene,
    )
    # just behind the robot seen from the top camera, so that coincident faces do not fight
    depth = 1.05 * float(np.max(model.geom_rbound[model.geom_bodyid > 0]))
    for i in range(n0, scene.ngeom):
        g = scene.geoms[i]
        g.pos[2] -= depth
        g.rgba[:] = GHOST_RGBA
        g.matid = -1
        g.transparent = 1
        g.castshadow = 0


def view(cfg: Config, *, speed: float = 1.0, keep_open: bool = True) -> tuple[str, str | None]:
    """Run the config's closed loop on MuJoCo, live in the passive viewer.

    Parameters
    ----------
    cfg
        scenario of the hopping or the space robot.
    speed
        playback speed (x real time).
    keep_open
        after the run, keep the window until the user closes it.

    Returns
    -------
    (status, message)
        the run's outcome (``converged``, ``not_converged``, ``failed``, ``interrupted`` -- the
        last also when the window was closed early) and its message.

    Raises
    ------
    DisplayUnavailable
        no window can be opened (:func:`display_problem`).
    """
    require_display()
    import mujoco.viewer

    from .simulation import assemble_mujoco

    a = assemble_mujoco(cfg)
    runs, sup, plant, timing = a.runs, a.sup, a.plant, a.timing
    data = plant.backend.data
    sup.start(0.0, runs.q0)
    plant.reset(sup)  # the viewer opens on the start posture; loop.run resets it again
    before = set(threading.enumerate())
    try:
        handle = mujoco.viewer.launch_passive(plant.model, data)
    except RuntimeError as exc:  # macOS: the passive viewer runs only under mjpython
        raise DisplayUnavailable(str(exc)) from None
    ui_threads = [t for t in threading.enumerate() if t not in before]
    try:
        _show(handle, plant, sup, cfg, timing, speed, keep_open)
    finally:
        # the viewer's thread tears its window down after close(); an interpreter that exits
        # before it has finished can crash (measured: a segfault at exit under EGL)
        for t in ui_threads:
            t.join(timeout=5.0)
    status, _, message = sup.outcome(0)
    return str(status), message


def _show(
    handle: Any, plant: Any, sup: Any, cfg: Config, timing: Any, speed: float, keep_open: bool
) -> None:
    from .sim.loop import run
    from .simulation import sensor

    with handle as viewer:
        with viewer.lock():
            add_ghost(plant.model, plant.h, viewer.user_scn, np.asarray(cfg.qr(), float))
            # onto the plane of motion (x, y) from above at a slant: the limbs move in the plane
            # of the body and would be hidden under it in a view straight down
            viewer.cam.lookat[:] = 0.0
            viewer.cam.elevation, viewer.cam.azimuth = -50.0, 90.0
            viewer.cam.distance = 4.0 * float(plant.model.stat.extent)
        live = _LiveView(viewer, timing.dt_ctrl, speed)
        run(plant, sup, recorder=live, measure=plant.measure, sensor=sensor(cfg, 1))
        if viewer.is_running():
            viewer.sync()
        while keep_open and viewer.is_running():
            time.sleep(1.0 / VIEWER_FPS)


class _SpatialLive:
    """The watch of a spatial run (:func:`vcc_mj.sim.spatial.simulate_spatial`'s ``watch``):
    opens the passive viewer on the MuJoCo plant's ``MjData`` with the target attitude as a
    ghost, then at every control instant holds the run to real time (times ``speed``) and
    hands the data to the viewer about :data:`VIEWER_FPS` times per second."""

    def __init__(self, cfg: Config, speed: float) -> None:
        self.cfg, self.speed = cfg, speed
        self.handle: Any = None
        self.viewer: Any = None
        self.ui_threads: list[threading.Thread] = []

    def __call__(self, plant: Any) -> Any:
        import mujoco
        import mujoco.viewer

        from .core.spatial.rotations import qmat
        from .spatial_video import CAMERA_AZIMUTH, CAMERA_ELEVATION, add_target_ghost, body_box

        m, d = plant.model, plant.data
        mujoco.mj_forward(m, d)
        body = int(m.joint(plant.sc.base).bodyid[0])
        centre = d.subtree_com[body].copy()  # it stays there: zero momentum from rest
        before = set(threading.enumerate())
        try:
            self.handle = mujoco.viewer.launch_passive(m, d)
        except RuntimeError as exc:  # macOS: the passive viewer runs only under mjpython
            raise DisplayUnavailable(str(exc)) from None
        self.ui_threads = [t for t in threading.enumerate() if t not in before]
        self.viewer = self.handle.__enter__()
        with self.viewer.lock():
            target = qmat(np.asarray(plant.sc.q_target, float))
            add_target_ghost(self.viewer.user_scn, centre, target, body_box(m, body))
            cam = self.viewer.cam
            cam.lookat[:] = centre
            cam.azimuth, cam.elevation = CAMERA_AZIMUTH, CAMERA_ELEVATION
            cam.distance = 1.6 * float(m.stat.extent)
        return _Pacer(self.viewer, self.speed)

    def close(self, keep_open: bool) -> None:
        if self.viewer is None:
            return
        if self.viewer.is_running():
            self.viewer.sync()
        while keep_open and self.viewer.is_running():
            time.sleep(1.0 / VIEWER_FPS)
        self.handle.__exit__(None, None, None)
        for t in self.ui_threads:  # as in view(): let the window go before the interpreter
            t.join(timeout=5.0)


def view_spatial(
    cfg: Config, *, speed: float = 1.0, keep_open: bool = True
) -> tuple[str, str | None]:
    """Run a spatial config on MuJoCo (:func:`vcc_mj.sim.spatial.simulate_spatial`: plans,
    execution, re-plans), live in the passive viewer with the target attitude as a ghost.

    Parameters and returns as :func:`view`; ``interrupted`` also when the window was closed
    early.

    Raises
    ------
    DisplayUnavailable
        no window can be opened (:func:`display_problem`).
    """
    require_display()
    from .sim.spatial import simulate_spatial

    live = _SpatialLive(cfg, speed)
    try:
        result = simulate_spatial(cfg, "mujoco", watch=live)
    finally:
        live.close(keep_open)
    m = result.metrics()
    return str(m["status"]), m.get("message")


__all__ = [
    "DisplayUnavailable",
    "ViewerClosed",
    "add_ghost",
    "display_problem",
    "no_display_message",
    "require_display",
    "view",
    "view_spatial",
]
