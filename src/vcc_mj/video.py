"""Videos, GIFs, poster frames and frame strips of a robot run, rendered offscreen.

Frames are rendered at the video rate, not at every physics step: the robot is posed from the
logged trajectory (linear interpolation between samples, ``simulation.output_dt`` apart) at the
simulated times ``t_k = t_0 + k * speed / fps``, so a clip plays in real time at ``speed = 1``.
Each frame shows the robot, a translucent ghost of the target posture at the robot's centre of
mass (:mod:`vcc_mj.render`), and an overlay drawn with Pillow: time, stage and theta - theta_r,
a dial with theta and theta_r, and a strip chart of theta - theta_r with a cursor. A hop under
gravity (``flight:``) is filmed by a fixed camera framing the whole flight -- the parabola of
take-off speed g duration / 2 and the simulated centre of mass -- with the centre of mass path
as dots and a ground line at the take-off height (:func:`flight_view`).

Encoding uses imageio with imageio-ffmpeg's bundled ffmpeg (H.264, yuv420p, CRF 23): the optional
``video`` extra. Without it, or without a working OpenGL backend, :func:`render_result_video`
returns a note saying that the video was skipped and why; the run's other outputs are untouched.
"""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from . import robots
from .config import VIDEO_SPEC, Config
from .core.angles import wraps
from .io import atomic_path
from .render import RenderUnavailable, RobotScene
from .result import SimulationResult
from .sim.status import Status

#: H.264 constant rate factor (x264's default): clean for these flat-shaded scenes, which then
#: take ~15 kB per second of video at 640 x 480.
CRF = 23


class VideoSkipped(RuntimeError):
    """A video could not be made; the message says why."""


# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class VideoSettings:
    """Frame rate [1/s], image size [px] and playback speed [x real time] of a clip."""

    fps: int = 30
    width: int = 640
    height: int = 480
    speed: float = 1.0

    @classmethod
    def from_config(
        cls,
        cfg: Config,
        *,
        speed: float | None = None,
        fps: int | None = None,
        width: int | None = None,
        height: int | None = None,
    ) -> VideoSettings:
        """The config's ``video:`` section, with explicit values (``--speed``) taking precedence.

        Raises
        ------
        ConfigError
            naming the option and its allowed range if an explicit value is out of range.
        """
        v = cfg.video
        out = {}
        for key, value in (("fps", fps), ("width", width), ("height", height), ("speed", speed)):
            if value is None:
                out[key] = v[key]
            else:
                out[key] = VIDEO_SPEC[key].check(value, f"--{key}" if key == "speed" else key)
        # H.264 in yuv420p needs even sizes; round down rather than let ffmpeg rescale
        out["width"] -= out["width"] % 2
        out["height"] -= out["height"] % 2
        return cls(int(out["fps"]), int(out["width"]), int(out["height"]), float(out["speed"]))

    def frame_times(self, t0: float, t1: float) -> np.ndarray:
        """Simulated times of the frames of a run from t0 to t1 [s] (both ends included)."""
        n = math.floor((t1 - t0) * self.fps / self.speed + 1e-9) + 1
        return t0 + np.arange(max(n, 1)) * (self.speed / self.fps)


def frame_count(duration: float, fps: int, speed: float = 1.0) -> int:
    """Number of frames of a clip of ``duration`` simulated seconds (as :meth:`frame_times`)."""
    return len(VideoSettings(fps=fps, speed=speed).frame_times(0.0, duration))


# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Samples:
    """The trajectory at the frame times: q (n, 3), stage (n,), centre of mass (n, 3) or None,
    and the inputs u (n, 2) in force (those of the sample at or before each time)."""

    t: np.ndarray
    q: np.ndarray
    stage: np.ndarray
    com: np.ndarray | None
    u: np.ndarray | None = None


def sample_trajectory(result: SimulationResult, times: np.ndarray) -> Samples:
    """Interpolate the logged states at ``times``.

    q is continuous through a stage switch (only u jumps), so linear interpolation is exact at the
    samples, with an error of order output_dt^2 |q''| between them; the stage is the one in
    force at each time (the later one at a switch).
    """
    t = np.asarray(result.t, float)
    times = np.clip(np.asarray(times, float), t[0], t[-1])
    q = np.column_stack([np.interp(times, t, result.q[:, i]) for i in range(result.q.shape[1])])
    idx = np.clip(np.searchsorted(t, times, side="right") - 1, 0, len(t) - 1)
    stage = np.asarray(result.stage)[idx].astype(int)
    u = np.asarray(result.u, float)[idx]
    com = None
    if "com_x" in result.extra and "com_y" in result.extra:
        cx = np.interp(times, t, result.extra["com_x"])
        cy = np.interp(times, t, result.extra["com_y"])
        cz = np.interp(times, t, result.extra["com_z"]) if "com_z" in result.extra else 0 * cx
        com = np.column_stack([cx, cy, cz])
    return Samples(times, q, stage, com, u)


# --------------------------------------------------------------------------------------------
#: dots of the centre-of-mass path in a flight's video
PATH_DOTS = 30
#: points of the predicted parabola the fixed camera frames
PARABOLA_POINTS = 41


@dataclass(frozen=True)
class FlightView:
    """What the video of a hop shows besides the robot (:func:`flight_view`).

    Attributes
    ----------
    frame_path
        centre-of-mass positions [m] the fixed camera frames: the parabola of the take-off speed
        over the whole ``flight.duration`` and the simulated path.
    com
        the centre of mass at the result's samples [m], shape (N, 3): the simulated one, or on
        the reduced model (which has no translation) the parabola from the start's CG.
    dot_times, dots
        times [s] and centre-of-mass positions [m] of the path's dots.
    ground
        the centre of mass at take-off [m]: the ground line runs through it.
    """

    frame_path: np.ndarray
    com: np.ndarray
    dot_times: np.ndarray
    dots: np.ndarray
    ground: np.ndarray


def _parabola(t: np.ndarray, v0: float, vx: float, g: float, up: np.ndarray) -> np.ndarray:
    """Centre-of-mass displacement [m] (n, 3) after times t [s] from a take-off at (vx, v0)."""
    return np.outer(vx * t, (1.0, 0.0, 0.0)) + np.outer(v0 * t - 0.5 * g * t**2, up)


def flight_view(cfg: Config, result: SimulationResult, scene: RobotScene) -> FlightView | None:
    """The fixed camera's path, the path's dots and the ground of a hop (None: no ``flight:``).

    The parabola is the take-off speed v0 = g duration / 2 along the scene's vertical (against
    its gravity) and ``flight.forward_speed`` vx along x: height v0 t - g t^2 / 2 (apex
    v0^2 / (2 g) at duration / 2) over the distance vx t.
    """
    flight = cfg.sections.flight
    if flight is None:
        return None
    g, duration = flight.gravity, flight.duration
    vx, v0 = cfg.takeoff_velocity
    grav = np.asarray(scene.model.opt.gravity, float)
    up = -grav / np.linalg.norm(grav) if np.linalg.norm(grav) > 0 else np.array([0.0, 1.0, 0.0])
    t = np.asarray(result.t, float)
    ex = result.extra
    if "com_x" in ex and "com_y" in ex:
        cz = ex["com_z"] if "com_z" in ex else np.zeros_like(ex["com_x"])
        com = np.column_stack([ex["com_x"], ex["com_y"], cz]).astype(float)
    else:  # the reduced model: the centre of mass of a free flyer under uniform gravity
        scene.pose(scene.data, result.q[0])
        p0 = scene.com(scene.data)
        com = p0 + _parabola(t - t[0], v0, vx, g, up)
    p0 = com[0]
    parabola = p0 + _parabola(np.linspace(0.0, duration, PARABOLA_POINTS), v0, vx, g, up)
    every = max(1, len(com) // 200)
    frame_path = np.vstack([parabola, com[::every], com[-1:]])
    dot_times = np.linspace(t[0], t[-1], PATH_DOTS)
    dots = np.column_stack([np.interp(dot_times, t, com[:, i]) for i in range(3)])
    return FlightView(frame_path, com, dot_times, dots, p0.copy())


# --------------------------------------------------------------------------------------------
def _font(size: int) -> Any:
    from PIL import ImageFont

    try:
        import matplotlib

        path = Path(matplotlib.get_data_path()) / "fonts" / "ttf" / "DejaVuSans.ttf"
        return ImageFont.truetype(str(path), size)
    except (ImportError, OSError):
        return ImageFont.load_default(size)


_PRETTY = {"psi": "\u03c8", "psi1": "\u03c81", "psi2": "\u03c82", "theta": "\u03b8"}


def _names(c: str) -> tuple[str, str]:
    """A coordinate and its target as the overlay writes them: the paper's symbols (psi1, psi1r)
    where it has them, else the joint's own name (shoulder, shoulder_r)."""
    return (_PRETTY[c], f"{_PRETTY[c]}r") if c in _PRETTY else (c, f"{c}_r")


def stage_labels(coordinates: tuple[str, ...]) -> dict[int, str]:
    """What each VCC stage drives, in the system's coordinates (paper notation)."""
    (c0, r0), (c1, r1) = (_names(c) for c in coordinates[:2])
    return {
        0: f"departure: {c0} leaves {r0}",
        1: f"stage 1: {c0} \u2192 {r0}, F \u2192 F\u2080",
        2: f"stage 2: {c1} \u2192 {r1}",
    }


#: below this joint speed [rad/s or m/s] a joint counts as at rest in the overlay's label
AT_REST_SPEED = 1e-4


def stage_label(
    coordinates: tuple[str, ...],
    schedule_kind: str,
    stage: int,
    u: np.ndarray,
    H: float,
    at_target: bool,
) -> str:
    """The overlay's line for one frame: what the schedule does with the joints now.

    Stages 0, 1, 2 are the paper's (a departure moves H away from 0, a loop's H leg back to 0);
    ``schedule.kind: global`` has no stage 1: its stage 0 segments are planned joint legs, named
    by the joint that moves. A robot at rest within tolerance of its target says so.
    """
    (c0, r0), (c1, _) = (_names(c) for c in coordinates[:2])
    moving = [abs(float(v)) > AT_REST_SPEED for v in np.asarray(u, float)[:2]]
    if not any(moving):
        return "at rest at the target" if at_target else "at rest"
    if schedule_kind == "global":
        legs = " and ".join(n for n, m in zip((c0, c1), moving, strict=True) if m)
        return f"planned leg: {legs} {'move' if all(moving) else 'moves'}"
    if stage == 0 and float(H) * float(u[0]) < 0:  # H back towards 0 (a loop's third leg)
        return f"loop: {c0} \u2192 {r0}"
    return stage_labels(coordinates)[stage] if stage in (0, 1, 2) else f"stage {stage}"


class Overlay:
    """Information bar at the bottom of each frame: caption, theta - theta_r chart, theta dial.

    The caption gives the scenario, time, stage and theta - theta_r; the strip chart shows
    theta - theta_r over the whole run with a cursor at the frame's time; the dial shows theta
    (robot colour) and theta_r (ghost colour), 0 up and counter-clockwise positive, as the camera
    sees the body turn. Static parts are drawn once; each frame adds the moving ones.
    """

    INK = (25, 25, 30, 255)
    GREY = (110, 110, 120, 255)
    BAR = (250, 250, 250, 235)
    ROBOT = (40, 75, 150, 255)
    GHOST_INK = (0, 150, 200, 255)
    CURSOR = (200, 50, 50, 255)
    #: bar height as a fraction of the image height
    BAR_FRACTION = 0.24

    def __init__(
        self,
        width: int,
        height: int,
        t: np.ndarray,
        err: np.ndarray,
        *,
        title: str,
        coordinates: tuple[str, ...],
        switch_times: list[float],
    ) -> None:
        from PIL import Image, ImageDraw

        self.w, self.h = width, height
        bar_h = round(self.BAR_FRACTION * height)
        self.view_bottom = height - bar_h  # image rows above the bar belong to the robot
        self.bar_top = 0  # the layer holds the bar only: it is composited onto the bottom rows
        pad = max(2, round(0.015 * height))
        self.pad = pad
        self.line = (bar_h - 2 * pad) / 4
        self.font = _font(max(7, round(0.78 * self.line)))
        self.small = _font(max(6, round(0.62 * self.line)))
        self.labels = stage_labels(coordinates)
        self.base = Image.new("RGBA", (width, bar_h), (0, 0, 0, 0))
        d = ImageDraw.Draw(self.base)
        d.rectangle((0, 0, width, bar_h), fill=self.BAR)
        d.line((0, self.bar_top, width, self.bar_top), fill=(200, 200, 205, 255))
        self.text_x = pad * 2
        d.text((self.text_x, self.bar_top + pad), title, font=self.small, fill=self.GREY)
        widest = max(
            *(d.textlength(x, font=self.font) for x in self.labels.values()),
            d.textlength("\u03b8 \u2212 \u03b8r = +000.00\u00b0", font=self.font),
            d.textlength(title, font=self.small),
        )
        caption_right = self.text_x + widest + 4 * pad
        # dial, right end of the bar, with its legend to its left
        r = (bar_h - 2 * pad) / 2 - 1
        cx, cy = width - pad - r - 1, self.bar_top + bar_h / 2
        self.dial = (cx, cy, r)
        d.ellipse((cx - r, cy - r, cx + r, cy + r), fill=(255, 255, 255, 255), outline=self.GREY)
        for k in range(12):  # 30-degree ticks
            a = k * math.pi / 6
            d.line(
                (cx - math.sin(a) * r, cy - math.cos(a) * r,
                 cx - math.sin(a) * r * 0.85, cy - math.cos(a) * r * 0.85),
                fill=self.GREY,
            )  # fmt: skip
        legend_w = d.textlength("\u03b8r", font=self.small)
        lx = cx - r - pad - legend_w
        d.text((lx, cy - self.line), "\u03b8", font=self.small, fill=self.ROBOT)
        d.text((lx, cy + 0.1 * self.line), "\u03b8r", font=self.small, fill=self.GHOST_INK)
        # strip chart of theta - theta_r between the caption and the dial (if there is room)
        x0, x1 = caption_right, lx - 2 * pad
        self.chart = None
        self.t0, self.t1 = float(t[0]), float(max(t[-1], t[0] + 1e-9))
        if x1 - x0 > 0.12 * width:
            y0 = self.bar_top + pad + self.line
            y1 = bar_h - pad
            self.chart = (x0, y0, x1, y1)
            e_deg = np.degrees(err)
            self.emax = float(max(np.nanmax(np.abs(e_deg)) if e_deg.size else 0.0, 1e-3))
            head = "\u03b8 \u2212 \u03b8r"
            rng = f"\u00b1{self.emax:.3g}\u00b0"
            d.text((x0, self.bar_top + pad), head, font=self.small, fill=self.GREY)
            if d.textlength(head + rng, font=self.small) + 3 * pad < x1 - x0:
                w_rng = d.textlength(rng, font=self.small)
                d.text((x1 - w_rng, self.bar_top + pad), rng, font=self.small, fill=self.GREY)
            d.line((x0, self._y(0.0), x1, self._y(0.0)), fill=(170, 170, 178, 255))
            for ts in switch_times:
                xs = self._x(ts)
                dash = max(2, round(0.012 * height))
                for yy in np.arange(y0, y1, 2 * dash):
                    d.line((xs, yy, xs, min(yy + dash, y1)), fill=self.GREY)
            step = max(1, len(t) // 2000)
            pts = [(self._x(a), self._y(b)) for a, b in zip(t[::step], e_deg[::step], strict=True)]
            if len(pts) > 1:
                d.line(pts, fill=self.ROBOT, width=max(1, round(0.004 * height)))

    def view_region(self) -> tuple[float, float, float, float]:
        """The part of the image the overlay leaves to the robot: (left, top, right, bottom)."""
        m = 0.03
        return (m, m, 1 - m, self.view_bottom / self.h - m)

    def _x(self, t: float) -> float:
        x0, _, x1, _ = self.chart
        return x0 + (x1 - x0) * (t - self.t0) / (self.t1 - self.t0)

    def _y(self, e_deg: float) -> float:
        _, y0, _, y1 = self.chart
        return 0.5 * (y0 + y1) - 0.5 * (y1 - y0) * 0.9 * e_deg / self.emax

    def apply(
        self,
        frame: np.ndarray,
        t: float,
        stage: int,
        theta: float,
        theta_r: float,
        label: str | None = None,
    ) -> np.ndarray:
        """The frame (h, w, 3) uint8 with the overlay at simulated time t; ``label`` says what
        the schedule does (:func:`stage_label`; None: the stage's name)."""
        from PIL import Image, ImageDraw

        layer = self.base.copy()
        d = ImageDraw.Draw(layer)
        line, x, y = self.line, self.text_x, self.bar_top + self.pad
        err = (theta - theta_r + math.pi) % (2 * math.pi) - math.pi
        d.text((x, y + line), f"t = {t:.2f} s", font=self.font, fill=self.INK)
        if label is None:
            label = self.labels.get(stage, f"stage {stage}")
        d.text((x, y + 2 * line), label, font=self.font, fill=self.INK)
        d.text((x, y + 3 * line), f"\u03b8 \u2212 \u03b8r = {math.degrees(err):+.2f}\u00b0",
               font=self.font, fill=self.INK)  # fmt: skip
        cx, cy, r = self.dial
        for ang, col, wid, frac in ((theta_r, self.GHOST_INK, 0.012, 0.95),
                                    (theta, self.ROBOT, 0.008, 0.8)):  # fmt: skip
            tip = (cx - math.sin(ang) * r * frac, cy - math.cos(ang) * r * frac)
            d.line((cx, cy, *tip), fill=col, width=max(1, round(wid * self.h)))
        dot = max(1.5, 0.006 * self.h)
        d.ellipse((cx - dot, cy - dot, cx + dot, cy + dot), fill=self.INK)
        if self.chart is not None:
            _, y0, _, y1 = self.chart
            xc, yc = self._x(t), self._y(math.degrees(err))
            d.line((xc, y0, xc, y1), fill=self.CURSOR)
            rr = max(1.5, 0.008 * self.h)
            d.ellipse((xc - rr, yc - rr, xc + rr, yc + rr), fill=self.CURSOR)
        out = frame.copy()
        bar = Image.fromarray(frame[self.view_bottom :]).convert("RGBA")
        bar.alpha_composite(layer)
        out[self.view_bottom :] = np.asarray(bar.convert("RGB"))
        return out


# --------------------------------------------------------------------------------------------
def _title(result: SimulationResult, settings: VideoSettings | None) -> str:
    model = "MuJoCo" if result.model == "mujoco" else f"{result.model} model"
    if settings is None:  # a still
        return f"{result.scenario} \u00b7 {model}"
    speed = "real time" if settings.speed == 1 else f"\u00d7{settings.speed:g} real time"
    return f"{result.scenario} \u00b7 {model} \u00b7 {speed}"


def _check_result(result: SimulationResult) -> None:
    if not robots.get(result.system).has_multibody:
        raise VideoSkipped(f"the {result.system} has no multibody model to render")
    if len(result.t) < 2:
        raise VideoSkipped("the run has fewer than two samples: nothing to animate")


def render_frames(
    cfg: Config,
    result: SimulationResult,
    settings: VideoSettings,
    *,
    overlay: bool = True,
    ghost: bool = True,
    times: np.ndarray | None = None,
) -> Iterator[np.ndarray]:
    """Frames (height, width, 3) uint8 of a run, one per video frame time.

    Parameters
    ----------
    cfg
        the run's config (builds the model; ``target`` is the ghost's posture).
    result
        a run of the hopping or the space robot: ``t``, ``q``, ``stage`` and, from MuJoCo,
        ``com_x``/``com_y`` (without them the centre of mass stays at the origin, as it does
        with zero linear momentum). Reduced-model runs render on the same multibody geometry.
    settings
        frame rate, size and speed; the frame times are ``settings.frame_times``.
    overlay, ghost
        draw the caption/dial/chart, and the translucent target posture.
    times
        explicit simulated times instead of the video-rate ones (poster frames).

    Raises
    ------
    RenderUnavailable
        no OpenGL backend (raised when the generator is first advanced).
    VideoSkipped
        the result cannot be animated (chained form, fewer than two samples).
    """
    _check_result(result)
    still = times is not None
    if times is None:
        times = settings.frame_times(float(result.t[0]), float(result.t[-1]))
    smp = sample_trajectory(result, times)
    q_target = np.asarray(result.q_target, float)
    kind = str(cfg.schedule["kind"])
    t = cfg.sections.tolerance
    tol = np.array([t.joints] * (len(q_target) - 1) + [t.theta])
    off = smp.q - q_target
    wrapped = [wraps(c, result.angles, result.whole_turns) for c in result.coordinates]
    off = np.where(wrapped, (off + math.pi) % (2 * math.pi) - math.pi, off)
    at_target = np.all(np.abs(off) <= tol, axis=1)
    ov = None
    if overlay:
        err = result.q[:, -1] - q_target[-1]
        ov = Overlay(
            settings.width,
            settings.height,
            np.asarray(result.t, float),
            (err + math.pi) % (2 * math.pi) - math.pi,
            title=_title(result, None if still else settings),
            coordinates=tuple(result.coordinates),
            switch_times=list(result.switch_times),
        )
    with RobotScene(cfg, settings.width, settings.height) as scene:
        # one camera per run, fitted to all its postures and the target's: stills and videos
        # of a run are framed alike
        every = max(1, len(result.q) // 100)
        region = ov.view_region() if ov is not None else (0.03, 0.03, 0.97, 0.97)
        flight = flight_view(cfg, result, scene)
        postures = [*result.q[::every], result.q[-1], q_target]
        coms = smp.com
        if flight is None:
            scene.fit(postures, region)
        else:  # a hop: a fixed camera over the whole flight, its path and the ground
            scene.fit(postures, region, path=flight.frame_path)
            scene.show_path(flight.dots, ground=flight.ground)
            t = np.asarray(result.t, float)
            coms = np.column_stack([np.interp(smp.t, t, flight.com[:, i]) for i in range(3)])
        for k in range(len(smp.t)):
            com = None if coms is None else coms[k]
            done = None
            if flight is not None:  # the dots up to this frame's time are solid
                done = int(np.searchsorted(flight.dot_times, smp.t[k] + 1e-9, side="right"))
            img = scene.render(smp.q[k], q_target if ghost else None, com=com, path_done=done)
            if ov is not None:
                label = stage_label(
                    tuple(result.coordinates),
                    kind,
                    int(smp.stage[k]),
                    smp.u[k],
                    float(smp.q[k, 0] - q_target[0]),
                    bool(at_target[k]),
                )
                th = smp.q[k, -1]
                img = ov.apply(img, float(smp.t[k]), int(smp.stage[k]), th, q_target[-1], label)
            yield img


def _imageio() -> Any:
    try:
        import imageio.v2 as iio
        import imageio_ffmpeg  # noqa: F401  (the writer needs its bundled ffmpeg)
    except ImportError as exc:
        raise VideoSkipped(
            f"{exc.name or 'imageio'} is not installed (a dependency of vcc-mj): "
            "pip install imageio imageio-ffmpeg"
        ) from None
    return iio


def _write_atomically(path: str | Path, write: Callable[[str], None]) -> Path:
    """Call ``write(tmp)`` on a temporary file beside ``path`` (:func:`~vcc_mj.io.atomic_path`:
    its name keeps the extension, from which ffmpeg and Pillow choose the format)."""
    path = Path(path)
    with atomic_path(path) as tmp:
        write(str(tmp))
    return path


def write_mp4(frames: Iterable[np.ndarray], path: str | Path, fps: int) -> tuple[Path, int]:
    """Encode frames to an H.264 MP4 (yuv420p, CRF 23); the file is complete or absent.

    Returns the path and the number of frames written.
    """
    iio = _imageio()
    count = [0]

    def write(tmp: str) -> None:
        writer = iio.get_writer(
            tmp,
            format="FFMPEG",
            mode="I",
            fps=fps,
            codec="libx264",
            pixelformat="yuv420p",
            quality=None,  # rate control by CRF below, not imageio's bitrate scale
            macro_block_size=2,  # sizes are even already: never let ffmpeg rescale
            ffmpeg_log_level="error",
            output_params=["-crf", str(CRF), "-preset", "medium", "-movflags", "+faststart"],
        )
        try:
            for frame in frames:
                writer.append_data(frame)
                count[0] += 1
        finally:
            writer.close()
        if count[0] == 0:
            raise VideoSkipped("no frames to write")

    return _write_atomically(path, write), count[0]


@dataclass
class VideoReport:
    """What :func:`make_video` did: the file (or None), frames, timing and the one-line note."""

    path: Path | None
    frames: int
    note: str
    wall_time_s: float
    render_fps: float = float("nan")


def make_video(
    cfg: Config,
    result: SimulationResult,
    path: str | Path,
    *,
    speed: float | None = None,
    settings: VideoSettings | None = None,
) -> VideoReport:
    """Render and encode a run to ``path``; never raises for a missing backend or imageio.

    Returns
    -------
    VideoReport
        ``path`` is None and ``note`` starts with "video skipped:" if no video could be made
        (no OpenGL, no imageio, nothing to animate); otherwise ``note`` names the file.
    """
    t_wall = time.perf_counter()
    settings = settings or VideoSettings.from_config(cfg, speed=speed)
    try:
        _check_result(result)
        _imageio()
        frames = render_frames(cfg, result, settings)
        first = next(frames)  # creates the GL context: fails here, before ffmpeg starts
        from .progress import iter_bar

        total = len(settings.frame_times(float(result.t[0]), float(result.t[-1])))
        frames = iter_bar(itertools.chain([first], frames), "video", total=total, unit="frame")
        out, n = write_mp4(frames, path, settings.fps)
    except (RenderUnavailable, VideoSkipped) as exc:
        return VideoReport(None, 0, f"video skipped: {exc}", time.perf_counter() - t_wall)
    wall = time.perf_counter() - t_wall
    dur = n / settings.fps
    partial = "" if Status(result.status).completed else f" (partial run: {result.reason})"
    note = (
        f"video: {out} ({n} frames, {settings.width}x{settings.height} at {settings.fps} fps, "
        f"{dur:.1f} s, x{settings.speed:g} real time, {out.stat().st_size / 1e6:.2f} MB, "
        f"rendered in {wall:.1f} s){partial}"
    )
    return VideoReport(out, n, note, wall, n / wall if wall > 0 else float("nan"))


def render_result_video(cfg: Config, run_output: Any, speed: float | None = None) -> str:
    """Write ``run_output.out_dir / "video.mp4"`` for a finished MuJoCo run; return a note.

    ``run_output`` is :class:`vcc_mj.runner.RunOutput`. A missing OpenGL backend or imageio skips
    the video with the reason in the note; the run's metrics and trajectory are already written
    and are not touched.
    """
    rep = make_video(cfg, run_output.result, Path(run_output.out_dir) / "video.mp4", speed=speed)
    return rep.note


# --------------------------------------------------------------------------------------------
def save_poster_frame(
    cfg: Config,
    result: SimulationResult,
    path: str | Path,
    *,
    t: float | None = None,
    width: int | None = None,
    height: int | None = None,
) -> Path:
    """A PNG of the robot at simulated time ``t`` (default: the first sample) with its overlay.

    Raises
    ------
    RenderUnavailable, VideoSkipped
        if there is no OpenGL backend or nothing to show.
    """
    from PIL import Image

    settings = VideoSettings.from_config(cfg, width=width, height=height)
    t = float(result.t[0]) if t is None else float(t)
    (frame,) = render_frames(cfg, result, settings, times=np.array([t]))
    return _write_atomically(path, lambda tmp: Image.fromarray(frame).save(tmp, optimize=True))


def save_frame_strip(
    cfg: Config,
    result: SimulationResult,
    path: str | Path,
    *,
    times: Iterable[float] | None = None,
    n: int = 4,
    width: int = 320,
    height: int = 240,
) -> Path:
    """A PNG of frames side by side (default: start, switch, and two later times).

    A still that shows the robot turning itself, for places where a GIF does not play.

    Raises
    ------
    RenderUnavailable, VideoSkipped
        if there is no OpenGL backend or nothing to show.
    """
    from PIL import Image

    _check_result(result)
    if times is None:
        t0, t1 = float(result.t[0]), float(result.t[-1])
        ts = result.switch_times[0] if result.switch_times else 0.5 * (t0 + t1)
        picks = [t0, ts, *np.linspace(ts, t1, n)[1:-1], t1][:n] if n > 2 else [t0, t1][:n]
        times = picks
    settings = VideoSettings.from_config(cfg, width=width, height=height)
    frames = list(render_frames(cfg, result, settings, times=np.asarray(list(times), float)))
    strip = np.concatenate(frames, axis=1)
    return _write_atomically(path, lambda tmp: Image.fromarray(strip).save(tmp, optimize=True))


def write_gif(
    cfg: Config,
    result: SimulationResult,
    path: str | Path,
    *,
    fps: int = 10,
    width: int = 320,
    height: int = 240,
    speed: float | None = None,
    hold_s: float = 1.0,
) -> tuple[Path, int]:
    """A small looping GIF of the run (README), holding the last frame ``hold_s`` seconds.

    Returns the path and the number of distinct frames.

    Raises
    ------
    RenderUnavailable, VideoSkipped
        if there is no OpenGL backend, no imageio or nothing to show.
    """
    iio = _imageio()
    settings = VideoSettings.from_config(cfg, speed=speed, fps=fps, width=width, height=height)
    frames = list(render_frames(cfg, result, settings))
    durations = [1000.0 / settings.fps] * len(frames)
    durations[-1] += 1000.0 * hold_s
    out = _write_atomically(
        path, lambda tmp: iio.mimsave(tmp, frames, format="GIF", duration=durations, loop=0)
    )
    return out, len(frames)


__all__ = [
    "FlightView",
    "Overlay",
    "RenderUnavailable",
    "VideoReport",
    "VideoSettings",
    "VideoSkipped",
    "flight_view",
    "frame_count",
    "make_video",
    "render_frames",
    "render_result_video",
    "sample_trajectory",
    "save_frame_strip",
    "save_poster_frame",
    "write_gif",
    "write_mp4",
]
