"""The README's GIF of a spatial half turn: ``two_arm_satellite`` (a half turn about the body's
z axis) run on MuJoCo through ``vcc-mj run``'s code, replayed with the target ghost
(:mod:`vcc_mj.spatial_video`) and written as a small looping GIF.

    python scripts/spatial_flip_gif.py [--out docs/img/two_arm_satellite.gif] [--speed 4]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import imageio.v3 as iio

from vcc_mj.config import load_config
from vcc_mj.sim.spatial import simulate_spatial
from vcc_mj.spatial_video import spatial_frames
from vcc_mj.video import VideoSettings


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", default="two_arm_satellite")
    ap.add_argument("--out", type=Path, default=Path("docs/img/two_arm_satellite.gif"))
    ap.add_argument("--speed", type=float, default=4.0, help="x real time")
    ap.add_argument("--fps", type=int, default=8)
    args = ap.parse_args(argv)
    cfg = load_config(args.config)
    res = simulate_spatial(cfg, "mujoco")
    print(
        f"{cfg.scenario}: {res.status.value}, geodesic error {res.info['geodesic_error']:.2e} "
        f"rad after {res.info['plans']} plans, {res.info['manoeuvre_time']:.1f} s"
    )
    settings = VideoSettings(fps=args.fps, width=320, height=240, speed=args.speed)
    frames = list(spatial_frames(cfg, res, settings))
    durations = [1000.0 / settings.fps] * len(frames)
    durations[-1] += 1500.0  # hold the end: the body inside its ghost
    args.out.parent.mkdir(parents=True, exist_ok=True)
    iio.imwrite(args.out, frames, extension=".gif", duration=durations, loop=0)
    print(f"wrote {args.out} ({len(frames)} frames, {args.out.stat().st_size / 1e3:.0f} kB)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
