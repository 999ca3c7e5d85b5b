"""Command line: ``vcc-mj run CONFIG``, ``vcc-mj reproduce``, ``vcc-mj list``, ``vcc-mj check``,
``vcc-mj init``,
``vcc-mj export-mjcf``, ``vcc-mj sweep``, ``vcc-mj study``, ``vcc-mj view``.

Exit codes:

* 0 the run converged (every coordinate within ``tolerance``), or the command succeeded;
* 3 the run reached its end but did not converge (``status: not_converged``, with the reason;
  all results are saved) -- a finished run that missed its target is not a success;
* 1 the run failed (P2 singularity, NaN, MuJoCo warning; partial results are saved), or an
  internal error (a bug: traceback shown);
* 2 a user mistake (bad config or override, bad option, existing output folder, unwritable
  path), told in one paragraph without a traceback (``--debug`` shows it);
* 130 interrupted (Ctrl-C or SIGTERM; the partial results are saved).

``vcc-mj check`` exits with the code ``vcc-mj run`` would on the reduced model, which it runs
once to predict the outcome: 0 the prediction converged, 3 it did not converge, 1 it failed (a
warning says why, and names the bundled config that reaches the target where there is one);
2 an invalid config. With ``--no-predict``: 0 for a valid config.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import signal
import sys
import time
import traceback
from collections.abc import Iterator, Sequence

from . import __version__, robots
from .errors import ConfigError, Terminated
from .gl_backend import select_gl_backend

EXIT_OK, EXIT_FAILED, EXIT_USAGE, EXIT_NOT_CONVERGED, EXIT_INTERRUPTED = 0, 1, 2, 3, 130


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

    r = sub.add_parser(
        "run",
        help="simulate one scenario and write its outputs",
        description="Simulate one scenario. CONFIG is a YAML file, a bundled scenario name "
        "(vcc-mj list) or the metrics.json of an earlier run, which is rerun with its saved "
        "config (and its model, unless --model is given).",
    )
    r.add_argument(
        "config",
        nargs="?",
        default=None,
        help="YAML config, bundled scenario name, or metrics.json of a run to rerun",
    )
    r.add_argument(
        "--from",
        dest="from_metrics",
        default=None,
        metavar="METRICS_JSON",
        help="rerun the config saved in an earlier run's metrics.json",
    )
    r.add_argument(
        "--model",
        default=None,
        choices=("reduced", "mujoco"),
        help="model to simulate (default: reduced, or the saved run's model when rerunning)",
    )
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
    r.add_argument(
        "--force", action="store_true", help="write into a non-empty --out folder (replaces files)"
    )
    r.add_argument("--no-figures", action="store_true", help="skip the response figure")
    r.add_argument(
        "--format",
        dest="formats",
        default="csv",
        metavar="FORMATS",
        help="trajectory file formats, comma-separated: csv (default), parquet (needs "
        "vcc-mj[parquet]), hdf5 (needs vcc-mj[hdf5])",
    )
    r.add_argument("--video", action="store_true", help="render an MP4 (MuJoCo model only)")
    r.add_argument("--speed", type=float, default=None, help="video playback speed factor")
    r.add_argument(
        "--debug", action="store_true", default=argparse.SUPPRESS, help=argparse.SUPPRESS
    )

    c = sub.add_parser(
        "check",
        help="validate a config and print its diagnosis before running",
        description="Validate a config and print the VCC diagnosis at its start: H(q0), D(q0), "
        "the side of the singular curves and the P2 margin, the design condition h1 > h2 "
        "(hopping robot), the first and the predicted peak joint speeds against mujoco.u_max. "
        "Warnings name the condition. Exit status: 0 the reduced model's prediction "
        "converged (or --no-predict and the config is valid), 3 the prediction did not "
        "converge, 1 it failed (the warning names a bundled config that handles the start, "
        "where one does), 2 the config is invalid.",
    )
    c.add_argument("config")
    c.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE")
    c.add_argument(
        "--plot",
        default=None,
        metavar="PNG",
        help="draw the singular curves for this target, with the start and the reduced "
        "model's predicted joint path, its switches or planned legs (Fig. 5 and 7 style)",
    )
    c.add_argument(
        "--no-predict",
        action="store_true",
        help="skip the reduced-model run that predicts the peak joint speed",
    )
    c.add_argument("--show-config", action="store_true", help="also print the resolved config")
    c.add_argument(
        "--debug", action="store_true", default=argparse.SUPPRESS, help=argparse.SUPPRESS
    )

    sub.add_parser("list", help="list the bundled scenarios")
    i = sub.add_parser(
        "init",
        help="write a commented config NAME.yaml to start from",
        description="Write NAME.yaml, a commented config with every required field: for the "
        "paper's robots the bundled <robot>_global config (any start to any target), for "
        "--robot mjcf the robot of --mjcf FILE with its base and actuated joints filled in. "
        "Edit its initial: and target: lines, then vcc-mj run NAME.yaml.",
    )
    i.add_argument("name", help="the scenario's name; the file is NAME.yaml unless --out")
    i.add_argument(
        "--robot",
        default=None,
        choices=("space_robot", "hopping_robot", "mjcf"),
        help="the robot (default: space_robot; mjcf with --mjcf)",
    )
    i.add_argument("--mjcf", default=None, metavar="FILE", help="the robot's MJCF (or its scene)")
    i.add_argument("--out", default=None, help="the YAML file (default: NAME.yaml)")
    i.add_argument("--force", action="store_true", help="replace an existing file")
    i.add_argument(
        "--debug", action="store_true", default=argparse.SUPPRESS, help=argparse.SUPPRESS
    )
    _add_export_mjcf_parser(sub)

    rp = sub.add_parser("reproduce", help="run every paper scenario and regenerate the report")
    rp.add_argument("--out", default="reproduction", help="output folder (default: reproduction)")
    rp.add_argument(
        "--models",
        default="reduced,mujoco",
        help="comma-separated models to run: reduced (required) and mujoco",
    )
    rp.add_argument("--no-video", action="store_true", help="skip the videos")
    rp.add_argument(
        "--report",
        default=None,
        help="also write the report here (it is always written to OUT/reproduction.md)",
    )
    rp.add_argument(
        "--force", action="store_true", help="write into a non-empty --out folder (replaces files)"
    )
    rp.add_argument(
        "--update-docs",
        action="store_true",
        help="rewrite docs/reproduction.md and docs/img/ of the checkout in the current folder",
    )
    rp.add_argument(
        "--debug", action="store_true", default=argparse.SUPPRESS, help=argparse.SUPPRESS
    )
    _add_sweep_parser(sub)
    _add_study_parser(sub)
    _add_view_parser(sub)
    return p


def _add_study_parser(sub: argparse._SubParsersAction) -> None:
    s = sub.add_parser(
        "study",
        help="run one of the studies that write the pages of docs/ (vcc-mj study --list)",
        description="Run a study (vcc_mj.studies): a long measurement that writes its raw "
        "per-run results (results/NAME/ in a checkout, not versioned), its figures, the summary "
        "its doc page is rendered from, and the page. The options after NAME are the study's "
        "own (vcc-mj study NAME --help; --page-only rewrites a page from its summary). Inside a "
        "vcc-mj checkout a study writes its docs/ page by default; elsewhere give the output "
        "paths (--out, --doc, --work, ...).",
    )
    s.add_argument("--list", action="store_true", help="list the studies with what each measures")
    s.add_argument("name", nargs="?", default=None, help="the study (vcc-mj study --list)")
    s.add_argument(
        "options", nargs=argparse.REMAINDER, help="the study's options (vcc-mj study NAME --help)"
    )


def _add_export_mjcf_parser(sub: argparse._SubParsersAction) -> None:
    e = sub.add_parser(
        "export-mjcf",
        help="write the MJCF of the MuJoCo model a run of CONFIG uses",
        description="Write the MuJoCo model a run of CONFIG uses -- the robot's scene with the "
        "config's parameters, mujoco: settings and plant options applied -- as one MJCF file "
        "(MuJoCo's writer keeps 6 significant digits of each number).",
    )
    e.add_argument("config", help="YAML config, bundled scenario name, or a run's metrics.json")
    e.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE")
    e.add_argument("--out", default=None, help="the XML file (default: <scenario>.xml)")
    e.add_argument("--force", action="store_true", help="replace an existing file")
    e.add_argument(
        "--debug", action="store_true", default=argparse.SUPPRESS, help=argparse.SUPPRESS
    )


def _add_view_parser(sub: argparse._SubParsersAction) -> None:
    v = sub.add_parser(
        "view",
        help="watch the MuJoCo closed loop live (needs a display; else see run --video)",
        description="Run CONFIG's closed loop on the MuJoCo model live in MuJoCo's passive "
        "viewer, with a ghost of the target posture. Needs a display; without one, use "
        "vcc-mj run CONFIG --model mujoco --video.",
    )
    v.add_argument("config", help="YAML config or bundled scenario name (vcc-mj list)")
    v.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE")
    v.add_argument("--speed", type=float, default=1.0, help="playback speed (x real time)")
    v.add_argument("--close-at-end", action="store_true", help="close the window when the run ends")
    v.add_argument(
        "--debug", action="store_true", default=argparse.SUPPRESS, help=argparse.SUPPRESS
    )


def _cmd_export_mjcf(args: argparse.Namespace) -> int:
    from pathlib import Path

    from .api import export_mjcf
    from .config import load_config

    cfg = load_config(args.config, args.overrides)
    _print_config_notes(cfg)
    robot = robots.get(cfg.system)
    if not robot.has_multibody:
        raise ConfigError(
            f"export-mjcf: {robot.no_multibody()}; give a {robots.with_multibody()} config"
        )
    if robot.base_kind is robots.BaseKind.SPATIAL:  # no parameters: the file is the model
        raise ConfigError(
            f"export-mjcf: {robot.title}'s model is its MJCF file as shipped, "
            f"{robot.scene_path()} (the config sets only mujoco.timestep, integrator and kv)"
        )
    path = Path(args.out if args.out is not None else f"{cfg.scenario}.xml")
    if path.exists() and not args.force:
        raise ConfigError(f"--out {str(path)!r}: the file exists; pass --force to replace it")
    if path.is_dir():
        raise ConfigError(f"--out {str(path)!r} is a folder; give the XML file's name")
    print(f"{export_mjcf(cfg, path)}: the {cfg.system} model of {cfg.scenario}")
    return EXIT_OK


def _notes(metrics: dict) -> list[str]:
    """Warnings worth a line on stderr even for a successful run."""
    out = []
    sat = (metrics.get("guards") or {}).get("saturation") or {}
    if sat.get("saturated_instants"):
        peaks = ", ".join(f"{k} up to {v:.3g}" for k, v in sat["peak_command"].items())
        would = "would saturate" if metrics.get("model") == "reduced" else "saturated"
        out.append(
            f"note: the commanded joint speed exceeds mujoco.u_max = {sat['u_max']:g} at "
            f"{sat['saturated_instants']} of {sat['instants']} instants (t = "
            f"{sat['first_time']:.4g} to {sat['last_time']:.4g} s; {peaks}): the actuators "
            f"{would}"
        )
    if metrics.get("replaced_files"):
        out.append(
            "note: --force: the folder already held "
            + ", ".join(metrics["replaced_files"])
            + "; files of the same name were replaced"
        )
    if metrics.get("figure_error"):
        out.append(f"note: the response figure was skipped: {metrics['figure_error']}")
    return out


def _print_config_notes(cfg) -> None:
    """Warnings about the input that do not stop a run (they name their field)."""
    for note in cfg.notes:
        print(f"vcc-mj: warning: {note}", file=sys.stderr)


def _winding_notes(metrics: dict) -> list[str]:
    """A joint that ends whole turns from its target: final_error (wrapped) does not show it."""
    out = []
    turns = metrics.get("turns_from_target") or {}
    winding = metrics.get("net_winding_turns") or {}
    for c, n in turns.items():
        if n:
            out.append(
                f"note: {c} ends {n:+d} full turn(s) from its target (final_error wraps it to "
                f"{metrics['final_error'][c]:.3g} rad); net winding since t = 0: "
                f"{winding.get(c, float('nan')):+.3f} turns"
            )
    return out


def _summary_line(m: dict, out_dir: object, total_wall: float) -> str:
    """One line: status, the body coordinate's error (theta; q3 for the chained form), where."""
    if "geodesic_error" in m:  # a spatial run: the attitude's geodesic error
        return (
            f"{m['scenario']} [{m['model']}]: {m['status']}, geodesic error "
            f"{m['geodesic_error']:.3e} rad, joints within {m['joint_error']:.1e} rad at t = "
            f"{m['final_time']:g} s (wall {total_wall:.2f} s) -> {out_dir}"
        )
    body = list(m["final_state"])[-1]
    unit = " rad" if body == "theta" else ""
    parts = [f"simulation {m['wall_time_s']:.2f} s"]
    if m.get("outputs_wall_time_s") is not None:
        parts.append(f"outputs {m['outputs_wall_time_s']:.2f} s")
    return (
        f"{m['scenario']} [{m['model']}]: {m['status']}, |{body} - {body}_r| = "
        f"{m['theta_error']:.3e}{unit} at t = {m['final_time']:g} s "
        f"(wall {total_wall:.2f} s: {', '.join(parts)}) -> {out_dir}"
    )


def _gait_summary_line(m: dict, out_dir: object, total_wall: float) -> str:
    """One line for a gait run: status, hops landed, the largest touchdown errors, where."""
    s = m["gait"]["summary"]
    return (
        f"{m['scenario']} [{m['model']}]: {m['status']}, {s['hops_landed']} hops landed, "
        f"touchdown errors <= {s['max_theta_error_rad']:.2e} rad (attitude), "
        f"{s['max_leg_angle_error_rad']:.2e} rad (leg angle) at t = {m['final_time']:.3f} s "
        f"(wall {total_wall:.2f} s) -> {out_dir}"
    )


def _cmd_run(args: argparse.Namespace) -> int:
    t_start = time.perf_counter()
    from .config import load_config, read_raw_config
    from .progress import time_bar
    from .runner import run

    if args.config is not None and args.from_metrics is not None:
        raise ConfigError("run: give either CONFIG or --from METRICS_JSON, not both")
    source = args.from_metrics if args.from_metrics is not None else args.config
    if source is None:
        raise ConfigError(
            "run: give a CONFIG (a YAML file, a bundled scenario name from 'vcc-mj list', or an "
            "earlier run's metrics.json) or --from METRICS_JSON"
        )
    _, path, saved = read_raw_config(source)
    if args.from_metrics is not None and saved is None:
        raise ConfigError(
            f"--from {source!r}: not a metrics.json of a vcc-mj run (it has no 'config' and "
            "'config_hash'); give a YAML config as CONFIG instead"
        )
    cfg = load_config(source, args.overrides)
    gait = cfg.gait is not None  # a hopping gait in MuJoCo (vcc_mj.config.gait)
    default_model = "mujoco" if gait else "reduced"
    model = args.model or (str(saved.get("model", default_model)) if saved else default_model)
    if saved is not None:
        msg = f"rerunning the config saved in {path} on the {model} model"
        changed = _changed_mjcf_files(saved, cfg)
        if changed:
            msg += (
                f" (note: the robot's MJCF files changed since that run: {', '.join(changed)}; "
                "the rerun uses them as they are now, under another config_hash)"
            )
        elif not args.overrides and saved.get("config_hash") not in (None, cfg.hash()):
            msg += (
                " (note: its config_hash differs from the re-validated config's, probably "
                "because newer versions add fields with defaults)"
            )
        print(msg, file=sys.stderr)
    if args.speed is not None and not args.speed > 0:
        raise ConfigError(f"--speed {args.speed:g}: allowed > 0 (x real time)")
    if args.speed is not None and not args.video:
        raise ConfigError(
            f"--speed {args.speed:g} sets the video's playback speed: add --video (with "
            "--model mujoco), or drop --speed"
        )
    if args.video and model != "mujoco":
        raise ConfigError("--video renders the MuJoCo model: add --model mujoco")
    from .trajectory_formats import parse_formats

    formats = parse_formats(args.formats)  # a missing library is said before the run
    _print_config_notes(cfg)
    from .diagnosis import diagnose

    for w in [] if gait else diagnose(cfg).warnings:  # the paper's conditions, before a run
        print(f"vcc-mj: warning: {w}", file=sys.stderr)
    command = ["vcc-mj", *(sys.argv[1:] if args.argv is None else args.argv)]
    if gait:
        from .gait_simulation import expected_duration

        duration = expected_duration(cfg)
    else:
        duration = cfg.simulation["T"]
    with time_bar(f"{cfg.scenario} [{model}]", duration) as tick:
        out = run(
            cfg,
            model,
            args.out,
            force=args.force,
            figures=not args.no_figures,
            command=command,
            progress=tick,
            formats=formats,
        )
    m = out.metrics
    if args.video and m["status"] != "interrupted":  # a failed run's video shows why
        if gait:
            from .gait_video import make_gait_video as make_video
        elif robots.get(cfg.system).base_kind is robots.BaseKind.SPATIAL:
            from .spatial_video import make_spatial_video as make_video
        else:
            from .video import make_video
        print(make_video(cfg, out.result, out.out_dir / "video.mp4", speed=args.speed).note)
    if gait:
        print(_gait_summary_line(m, out.out_dir, time.perf_counter() - t_start))
    else:
        print(_summary_line(m, out.out_dir, time.perf_counter() - t_start))
    for line in [*_notes(m), *_winding_notes(m)]:
        print(line, file=sys.stderr)
    if m["status"] == "converged":
        return EXIT_OK
    if m["status"] == "not_converged":
        print(f"vcc-mj: {m['message']} (reason: {m['reason']})", file=sys.stderr)
        return EXIT_NOT_CONVERGED
    print(
        f"vcc-mj: run {m['status']} ({m['reason']}): {m['message']} "
        f"[partial results in {out.out_dir}]",
        file=sys.stderr,
    )
    if m["status"] == "interrupted" or m["reason"] == "interrupted":
        return EXIT_INTERRUPTED
    return EXIT_FAILED


def _changed_mjcf_files(saved: dict, cfg) -> list[str]:
    """The MJCF files of a saved ``system: mjcf`` run whose content differs now (or that are
    gone or new), by path relative to the MJCF's folder."""
    from pathlib import PurePath

    from .runner import mjcf_files

    now = mjcf_files(cfg)
    then = (saved.get("provenance") or {}).get("mjcf_files") or saved.get("mjcf_files")
    if now is None or not isinstance(then, dict):
        return []
    if any(PurePath(k).is_absolute() for k in then):  # written with absolute paths: by name
        now = {PurePath(k).name: v for k, v in now.items()}
        then = {PurePath(k).name: v for k, v in then.items()}
    out = [f"{k} (content differs)" for k in now if k in then and now[k] != then[k]]
    out += [f"{k} (new)" for k in now if k not in then]
    out += [f"{k} (gone)" for k in then if k not in now]
    return out


def _cmd_check(args: argparse.Namespace) -> int:
    import yaml

    from .config import load_config
    from .diagnosis import diagnose

    cfg = load_config(args.config, args.overrides)
    _print_config_notes(cfg)
    if args.show_config:
        print(yaml.safe_dump(cfg.to_dict(), sort_keys=False), end="")
    if cfg.gait is not None:  # no VCC conditions to diagnose: the config is valid
        print(
            f"# valid: {cfg.scenario} is a gait of {cfg.gait['hops']} hops in MuJoCo (no VCC "
            f"stages to diagnose); run it with vcc-mj run {args.config}"
        )
        return EXIT_OK
    d = diagnose(cfg, predict=not args.no_predict)
    for line in d.lines():
        if not line.startswith("warning: "):
            print(line)
    for w in d.warnings:
        print(f"vcc-mj: warning: {w}", file=sys.stderr)
    if args.plot:
        from .path_figure import applies, joint_path_figure

        why = applies(cfg)
        if why is not None:
            raise ConfigError(f"--plot: {why}")
        run = [d.predicted_run] if d.predicted_run is not None else []  # the predicted path
        if run:
            png = joint_path_figure(
                cfg,
                run,
                args.plot,
                labels=["predicted path (reduced model)"],
                title=f"{cfg.scenario}: predicted joint path, {run[0].status}",
            )
        else:  # --no-predict, or a start at its target: the map and the start
            from .plotting import singular_map_figure
            from .scenario import make_system

            png = singular_map_figure(make_system(cfg), args.plot, q0=cfg.q0())
        print(f"singular curves: {png}")
    print(f"# valid; config hash {cfg.hash()[:16]}")
    if d.predicted_to_converge is False:
        return EXIT_FAILED if d.prediction["status"] == "failed" else EXIT_NOT_CONVERGED
    return EXIT_OK


def _cmd_init(args: argparse.Namespace) -> int:
    from pathlib import Path

    from .io import write_text
    from .template import config_template

    robot = args.robot or ("mjcf" if args.mjcf is not None else "space_robot")
    path = Path(args.out if args.out is not None else f"{args.name}.yaml")
    if path.exists() and not args.force:
        raise ConfigError(f"{str(path)!r}: the file exists; pass --force to replace it")
    write_text(path, config_template(args.name, robot, args.mjcf))
    print(
        f"{path}: a {robot} config; edit its initial: and target:, then vcc-mj check {path} && "
        f"vcc-mj run {path}" + (" --model mujoco" if robots.get(robot).from_mjcf else "")
    )
    return EXIT_OK


def _cmd_list(args: argparse.Namespace) -> int:
    from .config import bundled_config_names, load_config

    for name in bundled_config_names():
        cfg = load_config(name)
        print(f"{name:28s} {cfg.raw.get('description', '')}")
    sys.stdout.flush()  # a closed pipe (vcc-mj list | head -1) shows here, inside main
    return EXIT_OK


def _cmd_reproduce(args: argparse.Namespace) -> int:
    from .reproduce import reproduce

    models = tuple(m.strip() for m in args.models.split(",") if m.strip())
    return reproduce(
        args.out,
        models=models,
        video=not args.no_video,
        report=args.report,
        force=args.force,
        update_docs=args.update_docs,
    )


def _add_sweep_parser(sub: argparse._SubParsersAction) -> None:
    s = sub.add_parser(
        "sweep",
        help="run many points of one scenario from a YAML sweep spec (Dask distributed)",
        description="Run every point of a sweep spec (base, model, grid, random, overrides) in "
        "chunks, each one batch simulation, as tasks on Dask distributed; writes results.csv "
        "(one row per run), summary.json and, for two swept keys, map.png.",
    )
    s.add_argument(
        "spec", help="sweep spec: a YAML file, or a bundled spec's name (e.g. space_roa)"
    )
    s.add_argument("--out", default=None, help="output folder (default: sweeps/<spec>-<time>)")
    s.add_argument(
        "--scheduler",
        default="auto",
        help="auto (default: threads where the chunks are the reduced model's compiled batch, "
        "else local), local (a LocalCluster), inprocess (no Dask), threads (no Dask, a "
        "thread per worker), or a Dask scheduler address such as tcp://host:8786",
    )
    s.add_argument(
        "--workers", type=int, default=None, help="LocalCluster workers or threads (default: CPUs)"
    )
    s.add_argument("--resume", action="store_true", help="keep the finished chunks in --out")
    s.add_argument("--no-progress", action="store_true", help="no progress bar")
    s.add_argument(
        "--debug", action="store_true", default=argparse.SUPPRESS, help=argparse.SUPPRESS
    )


def _cmd_sweep(args: argparse.Namespace) -> int:
    import datetime as _dt
    from pathlib import Path

    from .sweep import load_spec, run_sweep

    if args.workers is not None and args.workers < 1:
        raise ConfigError(f"--workers {args.workers}: allowed >= 1")
    spec = load_spec(args.spec)
    out = args.out
    if out is None:
        stamp = _dt.datetime.now().strftime("%Y%m%d-%H%M%S-%f")
        out = Path("sweeps") / f"{Path(args.spec).stem}-{stamp}"
    command = ["vcc-mj", *(sys.argv[1:] if args.argv is None else args.argv)]
    try:
        res = run_sweep(
            spec,
            out,
            scheduler=args.scheduler,
            workers=args.workers,
            resume=args.resume,
            progress=not args.no_progress,
            command=command,
        )
    except KeyboardInterrupt as exc:
        from .errors import interruption_name

        print(f"vcc-mj: {_sweep_interrupted(args, out, interruption_name(exc))}", file=sys.stderr)
        return EXIT_INTERRUPTED
    s = res.summary
    counts = ", ".join(f"{v} {k}" for k, v in s["counts"].items() if v)
    print(
        f"sweep of {s['runs']} runs ({spec.model}): {counts}; {len(res.computed)} chunks "
        f"computed, {len(res.resumed)} kept; wall {s['wall_time_s']:.1f} s -> {res.out_dir}"
    )
    return EXIT_OK


def _sweep_interrupted(args: argparse.Namespace, out: object, by: str) -> str:
    """What an interrupted sweep kept, and the command that goes on from there."""
    import json
    import shlex
    from pathlib import Path

    try:
        s = json.loads((Path(str(out)) / "summary.json").read_text())
        kept = (
            f"{s['runs_done']} of {s['runs']} runs ({s['chunks_done']} of {s['chunks']} "
            "chunks) are saved"
        )
    except (OSError, ValueError, KeyError):
        kept = "the chunks finished so far are saved"
    again = ["vcc-mj", "sweep", args.spec, "--out", str(out), "--resume"]
    if args.scheduler != "auto":
        again += ["--scheduler", args.scheduler]
    if args.workers is not None:
        again += ["--workers", str(args.workers)]
    return (
        f"sweep interrupted by {by}: {kept} in {out}; to compute only the rest: {shlex.join(again)}"
    )


def _cmd_study(args: argparse.Namespace) -> int:
    from . import studies

    if args.list:
        if args.name is not None:
            raise ConfigError("study --list takes no study name")
        width = max(map(len, studies.STUDIES))
        for name in studies.STUDIES:
            print(f"{name:{width}s}  {studies.describe(name)}")
        sys.stdout.flush()  # a closed pipe shows here, inside main
        return EXIT_OK
    if args.name is None:
        raise ConfigError(
            "study: give a study NAME (vcc-mj study --list shows them): "
            + ", ".join(studies.STUDIES)
        )
    main = studies.load(args.name)
    try:
        return int(main(list(args.options)) or EXIT_OK)
    except SystemExit as exc:  # the study's own argparse: --help (0) or a bad option (2)
        code = exc.code
        return code if isinstance(code, int) else (EXIT_OK if code is None else EXIT_USAGE)


def _cmd_view(args: argparse.Namespace) -> int:
    from .config import load_config
    from .viewer import DisplayUnavailable, no_display_message, view, view_spatial

    cfg = load_config(args.config, args.overrides)
    robot = robots.get(cfg.system)
    if not robot.has_multibody:
        raise ConfigError(f"view: {robot.title} has no MuJoCo model; choose a robot config")
    if not args.speed > 0:
        raise ConfigError(f"--speed {args.speed:g}: allowed > 0 (x real time)")
    show = view_spatial if robot.base_kind is robots.BaseKind.SPATIAL else view
    try:
        status, message = show(cfg, speed=args.speed, keep_open=not args.close_at_end)
    except DisplayUnavailable as exc:
        print(f"vcc-mj: {no_display_message(str(exc), args.config)}", file=sys.stderr)
        return EXIT_USAGE
    print(f"{cfg.scenario} [mujoco, live]: {status}" + (f": {message}" if message else ""))
    codes = {"converged": EXIT_OK, "not_converged": EXIT_NOT_CONVERGED}
    return codes.get(status, EXIT_INTERRUPTED if status == "interrupted" else EXIT_FAILED)


COMMANDS = {
    "run": _cmd_run,
    "check": _cmd_check,
    "list": _cmd_list,
    "init": _cmd_init,
    "reproduce": _cmd_reproduce,
    "export-mjcf": _cmd_export_mjcf,
    "sweep": _cmd_sweep,
    "study": _cmd_study,
    "view": _cmd_view,
}


def _raise_terminated(signum: int, frame: object) -> None:
    raise Terminated()


@contextlib.contextmanager
def _sigterm_as_interrupt() -> Iterator[None]:
    """``kill <pid>`` saves partial results like Ctrl-C (only possible in the main thread)."""
    try:
        old = signal.signal(signal.SIGTERM, _raise_terminated)
    except ValueError:  # not the main thread
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, old)


def _silence_stdout() -> None:
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):  # stdout is no file (tests capture it)
        pass


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    args.argv = None if argv is None else list(argv)
    debug = getattr(args, "debug", False)
    # before any command imports MuJoCo: a run may simulate and then render its video
    select_gl_backend()
    try:
        with _sigterm_as_interrupt():
            return COMMANDS[args.command](args)
    except ConfigError as exc:
        if debug:
            traceback.print_exc()
        print(f"vcc-mj: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except NotImplementedError as exc:  # an option that exists in the schema but not yet in code
        if debug:
            traceback.print_exc()
        print(f"vcc-mj: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except BrokenPipeError:
        # the reader of stdout went away (vcc-mj list | head -1): not an error of ours. Point
        # stdout at /dev/null so that the interpreter's final flush does not fail again.
        _silence_stdout()
        return EXIT_OK
    except OSError as exc:  # a path the user gave cannot be read or written
        if debug:
            traceback.print_exc()
        where = f" {exc.filename!r}" if getattr(exc, "filename", None) else ""
        print(f"vcc-mj: error: cannot access{where}: {exc.strerror or exc}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt as exc:
        from .errors import interruption_name

        print(
            f"vcc-mj: interrupted by {interruption_name(exc)}; files already written are complete",
            file=sys.stderr,
        )
        return EXIT_INTERRUPTED


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
