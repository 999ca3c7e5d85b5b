"""The page of the global study (docs/global.md), rendered from its summary; its text is the
package's ``page.md`` template."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")

from importlib.resources import files

from ..common import (
    page_from_summary,
)
from .hop import hop_text
from .maps import (
    DELTAS,
    FAILURES_LISTED,
    cells,
    draw_maps,
    draw_paths,
    ended,
    fmt,
    found,
    summarise,
    typed,
)
from .mismatch import MISMATCH_CSV, MISMATCH_LOG, mismatch_text
from .whole_turns import WHOLE_TURNS_JSON, whole_turns_text

#: the page's summary, in --out: every number the page shows, from which it is rendered
SUMMARY = "summary.json"


def template() -> str:
    """The page's text with its ``{fields}``: the package's page.md."""
    return files(__package__).joinpath("page.md").read_text(encoding="utf-8")


def table(summaries: dict) -> list[str]:
    lines = [
        "| robot | schedule | model | starts | " + " | ".join(DELTAS) + " | all |",
        "|---|---|---|---|" + "---|" * (len(DELTAS) + 1),
    ]
    for (robot, schedule, model, n), sm in summaries.items():
        cells = [f"{v['pct']:.1f} %" for v in sm["per_target"].values()]
        lines.append(
            f"| {robot} | {schedule} | {model} | {n} x {n} | "
            + " | ".join(cells)
            + f" | **{sm['pct']:.2f} %** ({sm['met']}/{sm['runs']}) |"
        )
    return lines


def detail(summaries: dict) -> list[str]:
    lines = [
        "| robot | schedule | model | target | met | time to converge: median / max [s] "
        "| peak joint speed [rad/s, m/s] | joint travel: median / max | momentum drift max "
        "| how the runs ended | wall s per run |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for (robot, schedule, model, n), sm in summaries.items():
        for key, v in sm["per_target"].items():
            lines.append(
                f"| {robot} | {schedule} | {model} {n}x{n} | {key} | {v['met']}/{v['runs']} | "
                f"{fmt(v['t_median'])} / {fmt(v['t_max'])} | {fmt(v['speed_max'], '.5g')} | "
                f"{fmt(v['path_median'])} / {fmt(v['path_max'])} | {fmt(v['drift_max'], '.2g')} "
                f"| {ended(v['statuses'])} | {v['wall_s_per_run']:.2f} |"
            )
    return lines


def failures(summaries: dict, limit: int) -> list[str]:
    lines = []
    for (robot, schedule, model, n), sm in summaries.items():
        if schedule != "global":
            continue
        rows = [(key, f) for key, v in sm["per_target"].items() for f in v["failures"]]
        failed = sum(v["failed"] for v in sm["per_target"].values())
        head = f"- **{robot}, {model} {n} x {n}**: {failed} of {sm['runs']} not met"
        if not rows:
            lines.append(head + ".")
            continue
        lines.append(head + ":")
        for key, f in rows[:limit]:
            q = ", ".join(f"{x:.4g}" for x in f["q0"])
            lines.append(f"  - start ({q}), theta_r - theta_0 = {key}: {f['why']}")
        if failed > min(limit, len(rows)):
            lines.append(f"  - ... and {failed - min(limit, len(rows))} more (in the CSVs)")
    return lines


def map_name(robot: str, model: str, n: int) -> str:
    """The figure of :func:`draw_maps`, in --out."""
    return f"{robot}_{model}_n{n}.png"


def write_doc(work: Path, out: Path, page: Path) -> None:
    """From the work folder's results: the figures and the page's summary into ``out``, and
    the page rendered from that summary (:func:`render`)."""
    out.mkdir(parents=True, exist_ok=True)
    studies = []
    for robot, schedule, model, n in found(work):
        studies.append(
            {"robot": robot, "schedule": schedule, "model": model, "n": n}
            | summarise(work, robot, schedule, model, n)
        )
        if schedule == "global":
            draw_maps(work, robot, model, n, out / map_name(robot, model, n))

    def load(name: str) -> Any:
        path = work / name
        if not path.exists():
            return None
        return cells(path) if path.suffix == ".csv" else json.loads(path.read_text())

    summary = {
        "studies": studies,
        "paths": draw_paths(out / "paths.png"),
        "hop": load("hop_mujoco.json"),
        "hop_tradeoff": load("hop_tradeoff.csv"),
        "whole_turns": load(WHOLE_TURNS_JSON),
        "mismatch": load(MISMATCH_CSV),
        "mismatch_plans": load(MISMATCH_LOG),
    }
    page_from_summary(out / SUMMARY, lambda sm: render(sm, out, page), summary)


def render(summary: dict, out: Path, page: Path) -> None:
    """Write the page from its summary (:func:`write_doc`), its figures' links relative to it."""
    summaries = {(s["robot"], s["schedule"], s["model"], s["n"]): s for s in summary["studies"]}
    maps = [(r, m, n) for (r, schedule, m, n) in summaries if schedule == "global"]
    trade = summary["hop_tradeoff"]
    mismatch = summary["mismatch"]
    text = template().format(
        table="\n".join(table(summaries)),
        detail="\n".join(detail(summaries)),
        failures="\n".join(failures(summaries, FAILURES_LISTED)) or "- (no global study on disk)",
        maps="\n\n".join(
            f"![{r} robot, {m}, {n} x {n}](global/{map_name(r, m, n)})" for r, m, n in maps
        ),
        paths="\n".join(
            f"| {k} | {v['family']} | {v['legs']} | {v['status']} | {v['theta_error']:.2g} |"
            for k, v in summary["paths"].items()
        ),
        hop=hop_text(summary["hop"], None if trade is None else typed(trade)),
        whole_turns=whole_turns_text(summary["whole_turns"]),
        mismatch=mismatch_text(
            None if mismatch is None else typed(mismatch), summary["mismatch_plans"]
        ),
    )
    # the figures' links, written as global/<file>, relative to the page wherever both are
    figures = Path(os.path.relpath(out.resolve(), page.resolve().parent)).as_posix()
    text = text.replace("](global/", f"]({figures}/")
    page.parent.mkdir(parents=True, exist_ok=True)
    page.write_text(text)
    print(f"wrote {page}")
