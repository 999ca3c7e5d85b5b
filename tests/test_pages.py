"""The generated pages of docs/ are what their studies render from the committed summaries.

Each study writes the numbers its page shows into one compact summary next to the page and
renders the page from that file (:func:`vcc_mj.studies.common.page_from_summary`); its raw
per-run results stay in the (unversioned) work folder. ``vcc-mj study NAME --page-only``
renders the page from the committed summary alone: on a copy of docs/ it must write every page
byte for byte as committed -- a page edited by hand, or a summary out of step with its page,
fails here. Also: docs/ holds no raw tables, and no link of a page or the README points at a
file that is not there.
"""

from __future__ import annotations

import importlib.util
import re
import shutil
from pathlib import Path

import pytest

from vcc_mj import studies
from vcc_mj.cli import EXIT_USAGE, main

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"


def _argv(d: Path) -> dict[str, list[str]]:
    """Each study's --page-only call on the copy ``d`` of docs/ (the same layout, so that the
    links, relative to the page, are the same)."""
    return {
        "global": ["--out", d / "global", "--page", d / "global.md"],
        "robustness": ["--out", d / "studies" / "robustness", "--doc", d / "robustness_study.md"],
        "compare": ["--out", d / "comparison", "--doc", d / "comparison.md"],
        "envs_success": ["--out", d / "envs", "--doc", d / "envs.md"],
        "servo_fidelity": [
            *("--out", d / "studies", "--doc", d / "servo_fidelity.md"),
            *("--physics", d / "physics.md"),
        ],
        "physics_table": ["--out", d / "physics.md", "--figures", d / "figures"],
        "physics_defaults": ["--out", d / "studies", "--write", d / "physics.md"],
        "any_robot_map": ["--out", d / "any_robot.md"],
    }


#: the page (or pages) each study writes, relative to docs/
PAGES = {
    "global": ["global.md"],
    "robustness": ["robustness_study.md"],
    "compare": ["comparison.md"],
    "envs_success": ["envs.md"],
    "servo_fidelity": ["servo_fidelity.md", "physics.md"],
    "physics_table": ["physics.md"],
    "physics_defaults": ["physics.md"],
    "any_robot_map": ["any_robot.md"],
}


@pytest.fixture(scope="module")
def docs_copy(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("checkout") / "docs"
    shutil.copytree(DOCS, d)
    return d


@pytest.mark.parametrize("name", list(PAGES))
def test_the_page_is_what_the_study_renders_from_its_committed_summary(name, docs_copy, capsys):
    if name == "envs_success" and importlib.util.find_spec("gymnasium") is None:
        pytest.skip("the envs study needs the rl extra (gymnasium)")
    for page in PAGES[name]:
        (docs_copy / page).write_text("a page that must be rewritten\n")
    if name in ("envs_success", "any_robot_map"):
        # these rewrite one block of a hand-written page: start from the committed page
        for page in PAGES[name]:
            shutil.copy(DOCS / page, docs_copy / page)
    if name == "physics_table":  # keeps the other studies' sections of the page it rewrites
        shutil.copy(DOCS / "physics.md", docs_copy / "physics.md")
    if name in ("servo_fidelity", "physics_defaults"):  # sections of docs/physics.md
        shutil.copy(DOCS / "physics.md", docs_copy / "physics.md")
    before = {p: (DOCS / p).read_bytes() for p in PAGES[name]}
    argv = [str(a) for a in _argv(docs_copy)[name]]
    assert studies.run(name, ["--page-only", *argv]) == 0
    for page in PAGES[name]:
        assert (docs_copy / page).read_bytes() == before[page], f"{page} differs"
    capsys.readouterr()


def test_every_study_that_writes_a_page_renders_it_from_a_summary():
    """The list above is every study with a --page-only (no page left without one)."""
    have = {name for name in studies.STUDIES if "--page-only" in studies.module_source(name)}
    assert have == set(PAGES)


def test_page_only_without_a_summary_is_a_clear_error(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    code = main(["study", "compare", "--page-only", "--out", "nowhere", "--doc", "page.md"])
    assert code == EXIT_USAGE
    err = capsys.readouterr().err
    assert "--page-only" in err and "comparison.json does not exist" in err
    assert "Traceback" not in err and not (tmp_path / "page.md").exists()


#: what docs/ may hold: pages, figures and the summaries the pages are rendered from
ALLOWED = {".md", ".png", ".gif", ".svg", ".json"}


def test_docs_holds_pages_figures_and_small_summaries_only():
    files = [p for p in DOCS.rglob("*") if p.is_file()]
    assert {p.suffix for p in files} <= ALLOWED, sorted({p.suffix for p in files} - ALLOWED)
    # the summaries are compact: the raw per-run tables belong in results/ (not versioned)
    summaries = sum(p.stat().st_size for p in files if p.suffix == ".json")
    assert summaries < 400_000, summaries
    assert sum(p.stat().st_size for p in files) < 5_000_000


#: a markdown link to a file: [text](path.ext) or ![alt](path.ext), an optional #anchor
LINK = re.compile(r"\]\(([^)\s#]+\.[A-Za-z0-9]+)(?:#[^)]*)?\)")


@pytest.mark.parametrize("page", ["README.md", *(f"docs/{p.name}" for p in DOCS.glob("*.md"))])
def test_no_link_of_a_page_points_at_a_missing_file(page):
    text = (ROOT / page).read_text()
    missing = [
        target
        for target in LINK.findall(text)
        if "://" not in target
        and not target.startswith("mailto:")
        and not ((ROOT / page).parent / target).exists()
    ]
    assert missing == []


def test_a_page_is_rendered_from_its_summary_as_read_back(tmp_path):
    """A run and a later --page-only render from the same thing: the file as read back, its
    non-finite floats (strict JSON: the strings "nan", "inf") floats again."""
    import json
    import math

    import numpy as np

    from vcc_mj.studies.common import page_from_summary

    seen: list[dict] = []
    path = tmp_path / "summary.json"
    summary = {"e": np.float64(1e-3), "t": math.nan, "big": math.inf, "n": np.int64(3)}
    page_from_summary(path, seen.append, summary)
    page_from_summary(path, seen.append)
    assert json.dumps(seen[0]) == json.dumps(seen[1])  # NaN-aware: the same values
    for got in seen:
        assert got["e"] == 1e-3 and got["n"] == 3 and got["big"] == math.inf
        assert math.isnan(got["t"])
    assert "NaN" not in path.read_text()  # strict JSON: any parser reads it
