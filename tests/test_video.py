"""Offscreen video: frame timing, rendering on CPU (Mesa EGL), encoding, and skipping cleanly.

Short clips at small sizes keep each test to a few seconds. The rendering tests need a working
OpenGL backend (EGL on these machines) and imageio; the skip tests take the backend away.
"""

from __future__ import annotations

import itertools
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.ndimage import binary_dilation

from vcc_mj import gl_backend
from vcc_mj.cli import main
from vcc_mj.config import load_config
from vcc_mj.errors import ConfigError

iio = pytest.importorskip("imageio.v2")
pytest.importorskip("imageio_ffmpeg")

from vcc_mj import video  # noqa: E402
from vcc_mj.render import RenderUnavailable, RobotScene  # noqa: E402
from vcc_mj.simulation import simulate_mujoco  # noqa: E402
from vcc_mj.video import VideoSettings, frame_count, render_frames  # noqa: E402

#: small clips: 0.6 s simulated at 20 fps, 160 x 120 px
CLIP = ["simulation.T=0.6", "video.fps=20", "video.width=160", "video.height=120"]


@pytest.fixture(scope="module")
def gl():
    """A working offscreen OpenGL backend, or a failure saying why.

    CI runs on CPU-only machines with Mesa's software EGL, so a missing backend is a broken
    install, not a reason to skip; set VCC_MJ_SKIP_GL_TESTS=1 to skip on machines without it.
    """
    try:
        RobotScene(load_config("space_robot"), 32, 32).close()
    except RenderUnavailable as exc:
        if os.environ.get("VCC_MJ_SKIP_GL_TESTS"):
            pytest.skip(f"no OpenGL backend: {exc}")
        pytest.fail(f"no OpenGL backend: {exc} (set VCC_MJ_SKIP_GL_TESTS=1 to skip)")


needs_gl = pytest.mark.usefixtures("gl")


@pytest.fixture(scope="module")
def space_run():
    cfg = load_config("space_robot", CLIP)
    return cfg, simulate_mujoco(cfg)


def _decode(path: Path) -> list[np.ndarray]:
    """Every frame of a video file (the reader's length is unknown, so no list(reader))."""
    with iio.get_reader(path) as reader:
        return [np.asarray(f) for f in reader.iter_data()]


def _robot_mask(frame: np.ndarray) -> np.ndarray:
    """Pixels of the robot or ghost: coloured, where the backdrop is grey (r = g = b)."""
    f = frame.astype(int)
    return (f.max(axis=2) - f.min(axis=2)) > 40


def _view(frame: np.ndarray) -> np.ndarray:
    """The part of the frame above the information bar."""
    return frame[: int(frame.shape[0] * (1 - video.Overlay.BAR_FRACTION)) - 1]


# ---- timing -------------------------------------------------------------------------------------
def test_frame_times_are_real_time_at_the_video_rate():
    s = VideoSettings(fps=30, width=64, height=48, speed=1.0)
    t = s.frame_times(0.0, 1.0)
    assert len(t) == 31
    np.testing.assert_allclose(np.diff(t), 1 / 30, rtol=1e-12)
    assert t[-1] == pytest.approx(1.0)
    fast = VideoSettings(fps=30, speed=4.0).frame_times(0.0, 8.0)
    assert len(fast) == 61  # 8 s at x4 = 2 s of video
    np.testing.assert_allclose(np.diff(fast), 4 / 30, rtol=1e-12)
    assert frame_count(0.6, 20) == 13


def test_speed_option_overrides_config_and_is_checked():
    cfg = load_config("space_robot", ["video.speed=2"])
    assert VideoSettings.from_config(cfg).speed == 2.0
    assert VideoSettings.from_config(cfg, speed=0.5).speed == 0.5
    with pytest.raises(ConfigError, match=r"--speed = 0 is out of range"):
        VideoSettings.from_config(cfg, speed=0)
    # H.264 in yuv420p needs even sizes: odd ones are rounded down, not rescaled by ffmpeg
    odd = VideoSettings.from_config(cfg, width=161, height=121)
    assert (odd.width, odd.height) == (160, 120)


def test_samples_interpolate_the_logged_trajectory(space_run):
    _, res = space_run
    # at logged times the samples are the logged states
    s = video.sample_trajectory(res, res.t[[0, 7, -1]])
    np.testing.assert_allclose(s.q, res.q[[0, 7, -1]], atol=1e-12)
    # half way between two samples: the mean (linear interpolation)
    tm = 0.5 * (res.t[3] + res.t[4])
    np.testing.assert_allclose(video.sample_trajectory(res, [tm]).q[0], res.q[3:5].mean(0))
    # the stage in force: stage 1 before the switch, stage 2 from it on
    ts = res.switch_times[0]
    st = video.sample_trajectory(res, [ts - 1e-3, ts, ts + 1e-3]).stage
    assert list(st) == [1, 2, 2]
    assert s.com is not None and np.all(np.abs(s.com) < 1e-6)  # zero momentum: the CG stays


# ---- rendering ----------------------------------------------------------------------------------
@needs_gl
def test_short_clip_renders_decodes_and_moves(space_run, tmp_path, monkeypatch):
    cfg, res = space_run
    calls = []
    original = RobotScene.render

    def counting(self, *a, **k):
        calls.append(1)
        return original(self, *a, **k)

    monkeypatch.setattr(RobotScene, "render", counting)
    rep = video.make_video(cfg, res, tmp_path / "clip.mp4")
    assert rep.path is not None, rep.note
    n = frame_count(res.t[-1] - res.t[0], 20)
    assert n == 13 and rep.frames == n
    # frames at the video rate, not at every logged sample (121) or physics step (6000)
    assert len(calls) == n

    frames = _decode(rep.path)
    assert len(frames) == n
    assert all(f.shape == (120, 160, 3) and f.dtype == np.uint8 for f in frames)
    for f in frames:
        v = _view(f)
        assert v.std() > 10, "blank frame"
        assert _robot_mask(v).mean() > 0.03, "no robot in the frame"
    # successive frames differ, and where they differ is the robot: the arms swing all through
    # the clip (slowest near t = 0.3 s, where psi2_dot changes sign) while the camera, which
    # follows the fixed centre of mass, keeps the backdrop still. Where the robot is comes from
    # the frames as rendered (before 4:2:0 chroma subsampling blurs its colours).
    raw = list(render_frames(cfg, res, VideoSettings.from_config(cfg)))
    for (a, b), (ra, rb) in zip(itertools.pairwise(frames), itertools.pairwise(raw), strict=True):
        change = np.abs(_view(a).astype(int) - _view(b).astype(int)).mean(axis=2)
        robot = binary_dilation(_robot_mask(_view(ra)) | _robot_mask(_view(rb)), iterations=2)
        on_robot, elsewhere = change[robot].mean(), change[~robot].mean()
        assert on_robot > 1.0  # grey levels
        assert on_robot > 10 * elsewhere


@needs_gl
def test_decoded_video_matches_rendered_frames(space_run, tmp_path):
    cfg, res = space_run
    settings = VideoSettings.from_config(cfg)
    raw = list(render_frames(cfg, res, settings))
    path, _ = video.write_mp4(raw, tmp_path / "clip.mp4", settings.fps)
    dec = _decode(path)
    assert len(dec) == len(raw)
    for r, d in zip(raw, dec, strict=True):
        mse = np.mean((r.astype(float) - d.astype(float)) ** 2)
        assert 10 * math.log10(255**2 / mse) > 28  # PSNR [dB]: a faithful encoding
    assert oct(path.stat().st_mode & 0o777) != oct(0o600)  # not left owner-only by mkstemp


@needs_gl
@pytest.mark.parametrize("name", ["space_robot", "hopping_robot"])
def test_camera_keeps_the_whole_robot_in_view(name):
    cfg = load_config(name, ["simulation.T=1.5", "video.width=160", "video.height=120"])
    res = simulate_mujoco(cfg)
    settings = VideoSettings.from_config(cfg, fps=6)
    for f in render_frames(cfg, res, settings, overlay=False):
        mask = _robot_mask(f)
        assert mask.mean() > 0.03
        # nothing of the robot (or its ghost) touches the image border
        border = np.concatenate([mask[0], mask[-1], mask[:, 0], mask[:, -1]])
        assert not border.any()


@needs_gl
def test_ghost_of_the_target_posture_is_drawn(space_run):
    cfg, res = space_run
    settings = VideoSettings.from_config(cfg)
    t = np.array([0.0])
    with_ghost = next(render_frames(cfg, res, settings, times=t, overlay=False))
    without = next(render_frames(cfg, res, settings, times=t, overlay=False, ghost=False))
    differs = np.abs(with_ghost.astype(int) - without.astype(int)).max(axis=2) > 20
    assert differs.mean() > 0.01
    # the ghost is a translucent cyan: where it is drawn, blue exceeds red
    f = with_ghost[differs].astype(int)
    assert np.mean(f[:, 2] > f[:, 0]) > 0.9


@needs_gl
def test_poster_frame_strip_and_gif(space_run, tmp_path):
    from PIL import Image

    cfg, res = space_run
    png = video.save_poster_frame(cfg, res, tmp_path / "poster.png", t=0.3)
    with Image.open(png) as im:
        assert im.size == (160, 120)
    strip = video.save_frame_strip(cfg, res, tmp_path / "strip.png", width=80, height=60)
    with Image.open(strip) as im:
        assert im.size == (4 * 80, 60)
    gif, n = video.write_gif(cfg, res, tmp_path / "clip.gif", fps=5, width=96, height=72)
    assert n == frame_count(0.6, 5)
    frames = iio.mimread(gif)
    assert len(frames) == n and frames[0].shape[:2] == (72, 96)


@needs_gl
def test_cli_run_with_video(tmp_path, capsys):
    out = tmp_path / "run"
    args = ["run", "space_robot", "--model", "mujoco", "--video", "--out", str(out)]
    args += [x for kv in CLIP for x in ("--set", kv)] + ["--speed", "2"]
    assert main(args) == 3  # a 0.6 s clip does not converge
    text = capsys.readouterr().out
    assert "video: " in text and "x2 real time" in text
    frames = _decode(out / "video.mp4")
    assert len(frames) == frame_count(0.6, 20, speed=2.0) == 7
    assert (out / "metrics.json").exists()


# ---- no video, run intact -----------------------------------------------------------------------
def _run_cli_subprocess(tmp_path: Path, env_changes: dict[str, str | None]):
    env = dict(os.environ)
    for k, v in env_changes.items():
        if v is None:
            env.pop(k, None)
        else:
            env[k] = v
    out = tmp_path / "run"
    cmd = [sys.executable, "-m", "vcc_mj", "run", "space_robot", "--model", "mujoco", "--video"]
    for kv in ("simulation.T=0.3", "schedule.Ts=0.2", "video.width=64", "video.height=48"):
        cmd += ["--set", kv]
    cmd += ["--out", str(out)]
    proc = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=120)
    return proc, out


@pytest.mark.parametrize(
    ("case", "env", "why"),
    [
        # EGL is there but finds no driver: what a machine without Mesa's EGL looks like
        (
            "egl-no-driver",
            {"MUJOCO_GL": "egl", "__EGL_VENDOR_LIBRARY_FILENAMES": "/nonexistent/egl.json"},
            "no OpenGL context (MUJOCO_GL=egl)",
        ),
        # a value MuJoCo rejects at import: the simulation must still run
        ("bogus", {"MUJOCO_GL": "nonexistent"}, "is not a backend MuJoCo knows"),
        ("disabled", {"MUJOCO_GL": "disable"}, "switches MuJoCo rendering off"),
        # GLFW without a display (MuJoCo's own default)
        ("glfw-no-display", {"MUJOCO_GL": "glfw", "DISPLAY": None}, "GLFW needs a display"),
    ],
)
def test_without_gl_the_run_completes_and_says_the_video_was_skipped(tmp_path, case, env, why):
    proc, out = _run_cli_subprocess(tmp_path, env)
    assert proc.returncode == 3, proc.stderr  # 0.3 s is too short to converge: exit 3
    assert "video skipped:" in proc.stdout and why in proc.stdout, proc.stdout
    assert "Traceback" not in proc.stderr
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["status"] == "not_converged" and metrics["final_time"] == pytest.approx(0.3)
    assert (out / "trajectory.csv").exists()
    assert not (out / "video.mp4").exists()
    assert not list(out.glob(".video*"))  # no half-written temporary file either


def test_without_imageio_the_video_is_skipped(space_run, tmp_path, monkeypatch):
    cfg, res = space_run
    monkeypatch.setitem(sys.modules, "imageio", None)
    monkeypatch.setitem(sys.modules, "imageio.v2", None)
    rep = video.make_video(cfg, res, tmp_path / "clip.mp4")
    assert rep.path is None
    assert rep.note.startswith("video skipped:")
    assert "pip install imageio imageio-ffmpeg" in rep.note
    assert not (tmp_path / "clip.mp4").exists()


def test_chained_form_has_nothing_to_render(tmp_path):
    from vcc_mj.simulation import simulate_reduced

    cfg = load_config("chained_form", ["simulation.T=0.5", "schedule.Ts=0.2"])
    rep = video.make_video(cfg, simulate_reduced(cfg), tmp_path / "x.mp4")
    assert rep.path is None and "no multibody model" in rep.note


# ---- the GL backend is chosen before MuJoCo is imported -----------------------------------------
@pytest.mark.parametrize(
    ("user", "expected"),
    [(None, "egl"), ("", "egl"), ("glfw", "glfw"), ("osmesa", None), ("egl", "egl")],
)
def test_mujoco_gl_is_egl_unless_the_user_chose(user, expected):
    env = dict(os.environ)
    env.pop("MUJOCO_GL", None)
    if user is not None:
        env["MUJOCO_GL"] = user
    code = (
        "import os, sys, vcc_mj; assert 'mujoco' not in sys.modules; "
        "from vcc_mj.gl_backend import select_gl_backend; select_gl_backend(); "
        "import mujoco; print(os.environ['MUJOCO_GL'])"
    )
    proc = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    if expected is None:  # osmesa: kept if libOSMesa is installed, else rendering switched off
        import ctypes.util

        expected = "osmesa" if ctypes.util.find_library("OSMesa") else "disable"
    assert proc.stdout.strip() == expected


@needs_gl
def test_a_scene_renders_after_a_simulation_imported_mujoco_without_a_backend():
    """MUJOCO_GL unset and no display: MuJoCo, imported by the simulation before anything
    renders, picked GLFW; the renderer still gets the headless backend (prepare_rendering)."""
    env = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "DISPLAY")}
    code = (
        "import os, sys; from vcc_mj.config import load_config; "
        "from vcc_mj.multibody.model import build_model; cfg = load_config('space_robot'); "
        "build_model(cfg); assert 'mujoco' in sys.modules and 'MUJOCO_GL' not in os.environ; "
        "from vcc_mj.render import RobotScene; RobotScene(cfg, 32, 32).close(); "
        "print(os.environ['MUJOCO_GL'])"
    )
    proc = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "egl"


def test_select_gl_backend_rules(monkeypatch):
    monkeypatch.setattr(gl_backend, "_note", None)
    monkeypatch.setattr(gl_backend, "_requested", None)
    monkeypatch.delenv("MUJOCO_GL", raising=False)
    assert gl_backend.select_gl_backend() == "egl" and gl_backend.gl_note() is None
    monkeypatch.setenv("MUJOCO_GL", "nonexistent")
    assert gl_backend.select_gl_backend() == "disable"
    assert os.environ["MUJOCO_GL"] == "disable"
    assert "nonexistent" in gl_backend.gl_note()
    assert "egl" in gl_backend.valid_values("Linux") and "cgl" not in gl_backend.valid_values(
        "Linux"
    )


@needs_gl
def test_rendering_shows_a_progress_bar_on_a_terminal_only(space_run, tmp_path, monkeypatch):
    import io

    class Terminal(io.StringIO):
        def isatty(self) -> bool:
            return True

    cfg, res = space_run
    term = Terminal()
    monkeypatch.setattr(sys, "stderr", term)
    assert video.make_video(cfg, res, tmp_path / "a.mp4").path is not None
    assert "video:" in term.getvalue() and "/13 [" in term.getvalue()  # frames
    pipe = io.StringIO()  # not a terminal: nothing
    monkeypatch.setattr(sys, "stderr", pipe)
    assert video.make_video(cfg, res, tmp_path / "b.mp4").path is not None
    assert pipe.getvalue() == ""


# ---- a hop under gravity ------------------------------------------------------------------------
@needs_gl
def test_hop_video_has_a_fixed_camera_and_the_centre_of_mass_parabola(monkeypatch):
    """configs/hopping_robot_hop.yaml: the camera stays put for the whole flight, the dots of
    the path lie on the simulated centre of mass -- a parabola of take-off speed g T / 2 and
    flight.forward_speed -- and fill in as the robot flies; the ground line is at the take-off
    height, on the same image row in every frame."""
    cfg = load_config("hopping_robot_hop", ["video.fps=10", "video.width=128", "video.height=96"])
    res = simulate_mujoco(cfg)
    fl = cfg.flight
    g, v0, vx = fl["gravity"], 0.5 * fl["gravity"] * fl["duration"], fl["forward_speed"]
    assert vx > 0
    seen = []
    original = RobotScene.render

    def recording(self, *a, **k):
        img = original(self, *a, **k)
        seen.append((self.camera.lookat.copy(), float(self.camera.distance), list(self.marks)))
        return img

    monkeypatch.setattr(RobotScene, "render", recording)
    frames = list(render_frames(cfg, res, VideoSettings.from_config(cfg), overlay=False))
    assert len(frames) == len(seen) == 11
    for lookat, dist, _ in seen:  # a fixed camera
        np.testing.assert_array_equal(lookat, seen[0][0])
        assert dist == seen[0][1]
    t, com = res.t, np.column_stack([res.extra["com_x"], res.extra["com_y"]])
    dot_t = np.linspace(t[0], t[-1], video.PATH_DOTS)
    solid = []
    for _, _, marks in seen:
        dots = np.array([p for kind, p in marks if kind in ("path", "path_ahead")])
        solid.append(sum(kind == "path" for kind, _ in marks))
        assert len(dots) == video.PATH_DOTS
        # on the simulated centre of mass (the dots stand in front of the robot: z differs)
        on_path = np.column_stack([np.interp(dot_t, t, com[:, i]) for i in range(2)])
        np.testing.assert_allclose(dots[:, :2], on_path, atol=1e-12)
        # ... which is the parabola (linear interpolation between 2 ms samples: g dt^2 / 8)
        rel = dots[:, :2] - dots[0, :2]
        np.testing.assert_allclose(rel[:, 0], vx * dot_t, atol=1e-6)
        np.testing.assert_allclose(rel[:, 1], v0 * dot_t - 0.5 * g * dot_t**2, atol=1e-5)
        (ground,) = [p for kind, p in marks if kind == "ground"]
        assert ground[1] == pytest.approx(com[0, 1], abs=1e-12)  # the take-off height
    assert solid[0] == 1 and solid[-1] == video.PATH_DOTS and solid == sorted(solid)
    # in the pixels: the ground line on one row throughout, the lit path growing
    rows = []
    lit = []
    for f in frames:
        x = f.astype(int)
        grey = (x.max(axis=2) - x.min(axis=2) < 12) & (x.max(axis=2) < 75)
        rows.append(tuple(np.flatnonzero(grey.mean(axis=1) > 0.3)))
        lit.append(int(np.sum((x[..., 0] > 150) & (x[..., 1] < 110) & (x[..., 2] < 110))))
    assert rows[0] and all(r == rows[0] for r in rows)
    assert lit[-1] > 5 * max(lit[0], 1)
