"""Command line: ``vcc-mj run CONFIG``, ``vcc-mj reproduce``, ``vcc-mj list``, ``vcc-mj check``.

Exit codes: 0 success; 1 the run failed (singularity, NaN, MuJoCo warning: partial results are
saved); 2 a user mistake (bad config, bad option, existing output folder), told in one paragraph
without a traceback (``--debug`` shows it); 130 interrupted.
"""

from __future__ import annotations

import argparse
import sys
import traceback
from collections.abc import Sequence

from . import __version__
from .errors import ConfigError

EXIT_OK, EXIT_FAILED, EXIT_USAGE, EXIT_INTERRUPTED = 0, 1, 2, 130


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # argparse's own exit code is 2 too; keep it short
        self.print_usage(sys.stderr)
        print(f"vcc-mj: error: {message}", file=sys.stderr)
        raise SystemExit(EXIT_USAGE)


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="vcc-mj", description="Variable Constraint Control of free-flying robots")
    p.add_argument("--version", action="version", version=f"vcc-mj {__version__}")
    p.add_argument("--debug", action="store_true", help="show tracebacks of errors")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)

    r = sub.add_parser("run", help="simulate one scenario and write its outputs")
    r.add_argument("config", help="YAML config file, or a bundled scenario name (vcc-mj list)")
    r.add_argument("--model", default="reduced", choices=("reduced", "mujoco"))
    r.add_argument(
        "--out", default=None, help="output folder (default: runs/<scenario>-<model>-<time>)"
    )
    r.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a config value by its dotted path, e.g. gains.lambda2=6",
    )
    r.add_argument("--force", action="store_true", help="write into a non-empty --out folder")
    r.add_argument("--no-figures", action="store_true", help="skip the response figure")
    r.add_argument("--video", action="store_true", help="render an MP4 (MuJoCo model only)")
    r.add_argument("--speed", type=float, default=None, help="video playback speed factor")
    r.add_argument(
        "--debug", action="store_true", default=argparse.SUPPRESS, help=argparse.SUPPRESS
    )

    c = sub.add_parser("check", help="validate a config and print the resolved values")
    c.add_argument("config")
    c.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE")
    c.add_argument(
        "--debug", action="store_true", default=argparse.SUPPRESS, help=argparse.SUPPRESS
    )

    sub.add_parser("list", help="list the bundled scenarios")

    rp = sub.add_parser("reproduce", help="run every paper scenario and regenerate the report")
    rp.add_argument("--out", default="reproduction", help="output folder (default: reproduction)")
    rp.add_argument("--models", default="reduced,mujoco", help="comma-separated models to run")
    rp.add_argument("--no-video", action="store_true", help="skip the videos")
    rp.add_argument(
        "--report", default=None, help="where to write the report (default: docs/reproduction.md)"
    )
    rp.add_argument(
        "--debug", action="store_true", default=argparse.SUPPRESS, help=argparse.SUPPRESS
    )
    return p


def _cmd_run(args: argparse.Namespace) -> int:
    from .config import load_config
    from .runner import run

    cfg = load_config(args.config, args.overrides)
    if args.video and args.model != "mujoco":
        raise ConfigError("--video renders the MuJoCo model: add --model mujoco")
    out = run(cfg, args.model, args.out, force=args.force, figures=not args.no_figures)
    m = out.metrics
    if args.video:
        from .video import render_result_video

        note = render_result_video(cfg, out, speed=args.speed)
        print(note)
    print(
        f"{m['scenario']} [{m['model']}]: status {m['status']}, |theta - theta_r| = "
        f"{m['theta_error']:.3e} rad at t = {m['final_time']:g} s "
        f"(wall {m['wall_time_s']:.2f} s) -> {out.out_dir}"
    )
    if m["status"] != "ok":
        print(f"vcc-mj: run failed ({m['reason']}): {m['message']}", file=sys.stderr)
        return EXIT_INTERRUPTED if m["reason"] == "interrupted" else EXIT_FAILED
    return EXIT_OK


def _cmd_check(args: argparse.Namespace) -> int:
    import yaml

    from .config import load_config

    cfg = load_config(args.config, args.overrides)
    print(yaml.safe_dump(cfg.to_dict(), sort_keys=False), end="")
    print(f"# valid; config hash {cfg.hash()[:16]}")
    return EXIT_OK


def _cmd_list(args: argparse.Namespace) -> int:
    from .config import bundled_config_names, load_config

    for name in bundled_config_names():
        cfg = load_config(name)
        print(f"{name:28s} {cfg.raw.get('description', '')}")
    return EXIT_OK


def _cmd_reproduce(args: argparse.Namespace) -> int:
    from .reproduce import reproduce

    models = tuple(m.strip() for m in args.models.split(",") if m.strip())
    return reproduce(args.out, models=models, video=not args.no_video, report=args.report)


COMMANDS = {"run": _cmd_run, "check": _cmd_check, "list": _cmd_list, "reproduce": _cmd_reproduce}


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    debug = getattr(args, "debug", False)
    try:
        return COMMANDS[args.command](args)
    except ConfigError as exc:
        if debug:
            traceback.print_exc()
        print(f"vcc-mj: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("vcc-mj: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
