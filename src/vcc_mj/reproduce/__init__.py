"""``vcc-mj reproduce``: every paper scenario on both models, every figure, the report.

The report (docs/reproduction.md by default) is regenerated from the numbers of this run. Each
claim of the paper is carried by a :class:`Claim`: the paper's statement, the measured numbers,
one or more explicit :class:`Criterion` and the value each criterion is applied to. Its verdict
is never written by hand: :func:`verdict_of` computes it from those checks (yes: every criterion
holds; partly: some do; no: none does).

The work is split in two so that the verdicts can be tested without simulating:

* :func:`measure` runs what is needed beyond the scenario runs (a swapped-gain integration, two
  longer runs) and returns plain numbers, ``{claim key: {name: value}}``;
* :func:`claims_from_measurements` is pure: numbers in, claims (and so verdicts) out.

The package: ``claims`` (the framework: criteria, checks, verdicts), ``paper`` (the paper's
claims and the measurements behind them), ``report`` (the Markdown page) and, here, the
orchestration of ``vcc-mj reproduce`` (runs, figures, files).
"""

from __future__ import annotations

import shutil
import time
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..io import refuse_nonempty_folder
from ..sim.kinds import MODELS
from .claims import Check, Claim, Criterion, Verdict, verdict_of
from .paper import (
    CLAIM_BUILDERS,
    SCENARIOS,
    ReproductionInterrupted,
    claims_from_measurements,
    expected_claim_keys,
    interrupted_claim,
    measure,
    stop_if_interrupted,
    system_of,
)
from .report import body_error_text, claims_table, machine_text, render_report

if TYPE_CHECKING:
    from ..result import SimulationResult

README_IMAGES = Path("docs") / "img"
#: the models ``--models`` may name; the claims are measured on the reduced runs, so it is required


def check_reproduce_options(
    out: str | Path,
    models: Sequence[str],
    *,
    force: bool = False,
    update_docs: bool = False,
) -> None:
    """Refuse bad options before anything runs (:class:`~vcc_mj.errors.ConfigError`)."""
    from ..errors import ConfigError

    unknown = [m for m in models if m not in MODELS]
    if unknown or not models:
        raise ConfigError(
            f"--models {','.join(models)!r}: unknown model {(unknown or [''])[0]!r}; allowed: "
            f"{', '.join(MODELS)} (comma-separated)"
        )
    if "reduced" not in models:
        raise ConfigError(
            f"--models {','.join(models)!r}: the claims are measured on the reduced runs, so "
            "the list must contain reduced (allowed: reduced, or reduced,mujoco)"
        )
    out = Path(out)
    refuse_nonempty_folder(out, force, "give another --out")
    if update_docs and not is_checkout(Path.cwd()):
        raise ConfigError(
            f"--update-docs rewrites docs/reproduction.md and docs/img/ of a vcc-mj checkout: "
            f"run it from the repository's top folder (this folder, {str(Path.cwd())!r}, has no "
            "pyproject.toml of vcc-mj with a docs/ folder)"
        )


def is_checkout(root: Path) -> bool:
    """Whether ``root`` is the top folder of a vcc-mj checkout (its pyproject.toml and docs/):
    only there may a command write the tracked docs (``reproduce --update-docs``, the studies'
    default outputs)."""
    pyproject = root / "pyproject.toml"
    try:
        text = pyproject.read_text()
    except OSError:
        return False
    return (root / "docs").is_dir() and 'name = "vcc-mj"' in text


#: figures of a reproduction the README shows (copied to docs/img/ by --update-docs)
_README_FIGURES = (
    "fig3",
    "fig6",
    "fig7",
    "strip_hopping_robot",
    "strip_space_robot",
    "gif_hopping_robot",
    "gif_space_robot",
)


def reproduce(
    out: str | Path = "reproduction",
    *,
    models: Sequence[str] = ("reduced", "mujoco"),
    video: bool = True,
    report: str | Path | None = None,
    run_figures: bool = True,
    force: bool = False,
    update_docs: bool = False,
) -> int:
    """Run every paper scenario, write figures, videos and the report; print a summary.

    Parameters
    ----------
    out
        output folder: every run, the figures, ``reproduction.md`` and ``summary.json``. A
        non-empty folder is refused unless ``force``.
    models
        ``("reduced",)`` or ``("reduced", "mujoco")``.
    video
        render the MuJoCo runs' videos and the README stills.
    report
        also write the report to this path.
    run_figures
        draw each run's response figure in its folder (the report's figures are always drawn).
    update_docs
        rewrite the checkout's tracked docs/reproduction.md and docs/img/ (only when asked:
        the current folder must be the repository).

    Returns
    -------
    int
        the process exit code: 0 when every run completed, 1 if one failed, 130 if the
        reproduction was interrupted (Ctrl-C, SIGTERM): it stops at once, and the claims it had
        not measured have the verdict ``interrupted``, never ``no``.
    """
    from ..config import load_config
    from ..errors import interruption_name
    from ..io import write_json, write_text
    from ..plotting import overlay_figure, response_figure, singular_curve_figure
    from ..runner import run

    models = tuple(models)
    check_reproduce_options(out, models, force=force, update_docs=update_docs)
    t0 = time.perf_counter()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    results: dict[str, dict[str, SimulationResult]] = {}
    metrics: dict[str, dict[str, dict]] = {}
    outputs: dict[tuple[str, str], Any] = {}
    files: dict[str, Path] = {}
    notes: list[str] = []
    measurements: dict[str, dict[str, Any]] = {}
    interrupted = ""
    jobs = [(n, m) for n, ms in SCENARIOS for m in ms if m in models]
    try:
        for name, model in _progress(jobs, "scenarios"):
            cfg = load_config(name)
            T = cfg.simulation["T"]
            with _time_bar(f"{name} [{model}]", T, enabled=model == "mujoco") as tick:
                ro = run(
                    cfg, model, out / name / model, force=force, figures=run_figures, progress=tick
                )
            results.setdefault(name, {})[model] = ro.result
            metrics.setdefault(name, {})[model] = ro.metrics
            outputs[(name, model)] = ro
            stop_if_interrupted(ro.result, f"{name} [{model}]")

        figs = out / "figures"
        files["fig1"] = response_figure(
            results["chained_form"]["reduced"],
            figs / "fig1_chained_form.png",
            title="Fig. 1: chained form",
        )
        files["fig3"] = overlay_figure(
            list(results["hopping_robot"].values()), figs / "fig3_hopping_robot.png"
        )
        files["fig6"] = overlay_figure(
            list(results["space_robot"].values()), figs / "fig6_space_robot.png"
        )
        space_cfg = load_config("space_robot")
        files["fig5"] = singular_curve_figure(
            system_of(space_cfg), figs / "fig5_singular_curves.png", q0=space_cfg.q0()
        )
        files["fig7"] = singular_curve_figure(
            system_of(space_cfg),
            figs / "fig7_space_trajectory.png",
            q0=space_cfg.q0(),
            trajectories=list(results["space_robot"].values()),
        )

        if video and "mujoco" in models:
            from ..video import render_result_video, save_frame_strip, write_gif

            for name in _progress(["hopping_robot", "space_robot"], "videos"):
                ro = outputs.get((name, "mujoco"))
                if ro is None:
                    continue
                cfg = load_config(name)
                notes.append(f"{name}: {render_result_video(cfg, ro)}")
                try:  # stills for the README; a missing GL backend must not lose the report
                    files[f"strip_{name}"] = save_frame_strip(
                        cfg, ro.result, figs / f"{name}_strip.png"
                    )
                    # the hopping robot's motion is over in ~2 s: play its GIF twice as fast
                    files[f"gif_{name}"] = write_gif(
                        cfg,
                        ro.result,
                        figs / f"{name}.gif",
                        speed=2.0 if "hopping" in name else 1.0,
                    )[0]
                except Exception as exc:
                    notes.append(f"{name}: README stills skipped ({exc})")

        measure(results, into=measurements)
    except ReproductionInterrupted as exc:
        interrupted = f"interrupted ({exc.message})"
    except KeyboardInterrupt as exc:
        interrupted = f"interrupted by {interruption_name(exc)}"

    claims = claims_from_measurements(measurements)
    if interrupted:
        done = {c.key for c in claims}
        claims += [
            interrupted_claim(k, interrupted) for k in expected_claim_keys(models) if k not in done
        ]
    wall = time.perf_counter() - t0
    text = render_report(claims, metrics, wall, interrupted=interrupted, machine=machine_text())
    written = [write_text(out / "reproduction.md", text)]
    write_json(
        out / "summary.json",
        {
            "complete": not interrupted,
            "interrupted": interrupted or None,
            "wall_time_s": wall,
            "measurements": measurements,
            "claims": [c.to_dict() for c in claims],
            "runs": metrics,
        },
    )
    if not interrupted:  # a partial report never replaces a complete one outside --out
        if report is not None:
            written.append(write_text(Path(report), text))
        if update_docs:
            written.append(write_text(Path("docs") / "reproduction.md", text))
            README_IMAGES.mkdir(parents=True, exist_ok=True)
            for key in _README_FIGURES:
                if key in files and Path(files[key]).exists():
                    shutil.copyfile(files[key], README_IMAGES / Path(files[key]).name)

    _print_summary(metrics, claims, notes, wall, written, interrupted)
    if interrupted:
        return 130
    # the paper's scenarios are expected not to converge (that is a finding); a failed run
    # means the report is incomplete
    done = ("converged", "not_converged")
    failed = [(n, m) for n, ms in metrics.items() for m, d in ms.items() if d["status"] not in done]
    return 1 if failed else 0


def _print_summary(metrics, claims, notes, wall, written, interrupted="") -> None:
    print(
        f"\n{'scenario':24s} {'model':8s} {'status':13s} {'body-angle error':>24s} {'wall [s]':>9s}"
    )
    for name, by_model in metrics.items():
        for model, m in by_model.items():
            print(
                f"{name:24s} {model:8s} {m['status']:13s} {body_error_text(m):>24s} "
                f"{m['wall_time_s']:9.2f}"
            )
    print(f"\n{'claim':70s} reproduces")
    for c in claims:
        print(f"{c.topic[:70]:70s} {c.verdict.value}")
    for n in notes:
        print(n)
    state = f"incomplete, {interrupted}; " if interrupted else ""
    print(f"\nreport: {', '.join(str(p) for p in written)} ({state}{wall:.0f} s)")


def _progress(iterable: Sequence[Any], desc: str) -> Any:
    from ..progress import iter_bar

    return iter_bar(iterable, desc, total=len(iterable), unit="run")


def _time_bar(desc: str, T: float, *, enabled: bool):
    """A progress bar over simulated time; yields the callback ``tick(t)`` (or None)."""
    from ..progress import time_bar

    return time_bar(desc, T, enabled=enabled)


__all__ = [
    "CLAIM_BUILDERS",
    "SCENARIOS",
    "Check",
    "Claim",
    "Criterion",
    "ReproductionInterrupted",
    "Verdict",
    "check_reproduce_options",
    "claims_from_measurements",
    "claims_table",
    "is_checkout",
    "measure",
    "render_report",
    "reproduce",
    "verdict_of",
]
