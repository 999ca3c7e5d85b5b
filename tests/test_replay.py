"""vcc_mj.replay.replay_frames: the one place that turns a run's sample times into the video's
frame times and refuses a run too short to replay (the gait's and the spatial run's videos
both go through it)."""

from __future__ import annotations

import os

import mujoco
import numpy as np
import pytest

from vcc_mj.render import RenderUnavailable
from vcc_mj.replay import replay_frames
from vcc_mj.video import VideoSettings, VideoSkipped

#: a box on a slide along x, in front of MuJoCo's default camera
BOX = """
<mujoco>
  <visual><global offwidth="64" offheight="48"/></visual>
  <worldbody>
    <light pos="0 0 3"/>
    <body><joint name="x" type="slide" axis="1 0 0"/>
      <geom type="box" size="0.1 0.1 0.1" rgba="1 0 0 1"/></body>
  </worldbody>
</mujoco>
"""


def _pose_log(times: list[float]):
    def pose(d, t: float) -> None:
        times.append(t)
        d.qpos[0] = t  # the box moves 1 m per simulated second

    return pose


@pytest.mark.parametrize("samples", [[], [0.5]])
def test_fewer_than_two_samples_are_refused_before_anything_is_rendered(samples):
    seen: list[float] = []
    model = mujoco.MjModel.from_xml_string(BOX)
    with pytest.raises(VideoSkipped, match="fewer than two samples"):
        replay_frames(model, np.array(samples), _pose_log(seen), VideoSettings(fps=10))
    assert seen == []


@pytest.mark.parametrize(("speed", "n"), [(1.0, 10), (2.0, 5)])
def test_frames_at_the_videos_frame_times_from_the_first_sample_to_the_last(speed, n):
    """Samples from 0.2 s to 1.15 s at 10 fps: frames every speed / fps = 0.1 s (x1) or 0.2 s
    (x2) of simulated time from 0.2 s, none past the last sample; each an HxWx3 uint8 image of
    the pose at its time (the box moved: the first and last frames differ)."""
    model = mujoco.MjModel.from_xml_string(BOX)
    seen: list[float] = []
    settings = VideoSettings(fps=10, width=64, height=48, speed=speed)
    try:
        frames = list(replay_frames(model, np.array([0.2, 0.7, 1.15]), _pose_log(seen), settings))
    except RenderUnavailable as exc:
        if os.environ.get("VCC_MJ_SKIP_GL_TESTS"):
            pytest.skip(f"no OpenGL backend: {exc}")
        raise
    assert len(frames) == len(seen) == n
    np.testing.assert_allclose(seen, 0.2 + np.arange(n) * speed / 10, rtol=0, atol=1e-12)
    assert seen[-1] <= 1.15
    assert all(f.shape == (48, 64, 3) and f.dtype == np.uint8 for f in frames)
    assert np.any(frames[0] != frames[-1])
