"""The studies (vcc_mj.studies, ``vcc-mj study NAME``): the command, its errors, where a study
writes, the package data; and the map studies regenerating their PNG, CSV and JSON from one
command (tiny grids).

The runs of the studies are slow (about 5 min in all on two cores: the runs are full-length
closed loops even on a 3 x 3 grid), so excluded from the default run: ``python -m pytest -m
slow``. The rest takes a few seconds.
"""

from __future__ import annotations

import argparse
import csv
import importlib
import json
import math
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

from vcc_mj import studies
from vcc_mj.cli import EXIT_OK, EXIT_USAGE, main
from vcc_mj.sim.status import Reason, Status
from vcc_mj.studies.common import docs_path
from vcc_mj.sweep import bundled_spec_names, load_spec

ROOT = Path(__file__).resolve().parents[1]


def test_list_names_every_study_with_a_description(capsys):
    assert main(["study", "--list"]) == EXIT_OK
    lines = capsys.readouterr().out.splitlines()
    assert [line.split()[0] for line in lines] == list(studies.STUDIES)
    for name, line in zip(studies.STUDIES, lines, strict=True):
        assert line.split(None, 1)[1] == studies.describe(name)
        assert len(studies.describe(name)) > 30, name
    # every module of the package is on the list: a new study cannot be left out of it
    folder = Path(studies.__file__).parent
    modules = {p.stem for p in folder.glob("*.py")} - {"__init__", "common"}
    modules |= {p.parent.name for p in folder.glob("*/__init__.py")}  # studies that are packages
    assert modules == set(studies.STUDIES.values())


@pytest.mark.parametrize("name", list(studies.STUDIES))
def test_every_study_imports_and_shows_its_options_through_the_cli(name, capsys):
    assert main(["study", name, "--help"]) == EXIT_OK
    out = capsys.readouterr().out
    assert out.startswith(f"usage: vcc-mj study {name} ")
    module = importlib.import_module(f"vcc_mj.studies.{studies.STUDIES[name]}")
    # --list reads the first line of the docstring without importing: the same line
    assert module.__doc__.strip().splitlines()[0] == studies.describe(name)


@pytest.mark.parametrize(
    ("argv", "words"),
    [
        (["study", "nosuch"], "study 'nosuch': no such study"),
        (["study", "glob"], "did you mean 'global'?"),
        (["study"], "give a study NAME"),
        (["study", "--list", "gains"], "--list takes no study name"),
        (["study", "gains", "--bogus"], "unrecognized arguments: --bogus"),
    ],
)
def test_an_unknown_study_or_option_is_a_clear_error(argv, words, capsys):
    assert main(argv) == EXIT_USAGE
    err = capsys.readouterr().err
    assert words in err and "Traceback" not in err


def test_the_console_command_refuses_an_unknown_study_without_a_traceback(tmp_path):
    proc = subprocess.run(
        [sys.executable, "-m", "vcc_mj", "study", "nosuch"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert proc.returncode == EXIT_USAGE
    assert "no such study" in proc.stderr and "Traceback" not in proc.stderr


#: each study that writes into docs/ by default, with the options that reach its outputs
WRITES_DOCS = {
    "robustness": [],
    "global": ["--doc"],
    "compare": [],
    "servo_fidelity": [],
    "physics_table": [],
    "physics_defaults": [],
    "space_roa": [],
    "hopping_design": [],
    "gains": [],
    "switch_time": [],
    "any_robot_map": [],
    "envs_success": [],
    "design_atlas": [],
}


@pytest.mark.parametrize("name", list(WRITES_DOCS))
def test_outside_a_checkout_a_study_asks_for_its_output_paths(name, tmp_path, monkeypatch, capsys):
    """Run from an installed package, a study never writes into the package's folder: it
    refuses before anything runs, naming the option to give."""
    monkeypatch.chdir(tmp_path)
    assert main(["study", name, *WRITES_DOCS[name]]) == EXIT_USAGE
    err = capsys.readouterr().err
    assert "required outside a vcc-mj checkout" in err and "Traceback" not in err
    assert list(tmp_path.iterdir()) == []


def test_inside_the_checkout_a_study_defaults_to_its_docs(tmp_path, monkeypatch):
    monkeypatch.chdir(ROOT)
    assert docs_path(None, "docs/studies", "--out") == ROOT / "docs" / "studies"
    assert docs_path(tmp_path / "x", "docs/studies", "--out") == tmp_path / "x"


def test_a_bundled_sweep_spec_is_the_spec_file_of_the_checkout(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)  # no specs/ folder here: the names resolve to the package data
    assert set(bundled_spec_names()) == {p.stem for p in (ROOT / "specs").glob("*.yaml")}
    for name in bundled_spec_names():
        assert load_spec(name).hash() == load_spec(ROOT / "specs" / f"{name}.yaml").hash()
    assert main(["sweep", "space_ro"]) == EXIT_USAGE
    err = capsys.readouterr().err
    assert "no bundled spec of that name (did you mean 'space_roa'?)" in err


def test_a_wheel_holds_the_studies_and_the_specs(tmp_path):
    """``pip install .`` (not -e) ships every study module and every spec: a wheel built from a
    clean copy of the sources (no stale build/ folder) lists them."""
    src = tmp_path / "src"
    skip = shutil.ignore_patterns("__pycache__", "*.egg-info", "build")
    for part in ("src", "configs", "assets", "specs"):
        shutil.copytree(ROOT / part, src / part, ignore=skip)
    for part in ("pyproject.toml", "README.md", "LICENSE"):
        shutil.copy(ROOT / part, src / part)
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "wheel",
            "-q",
            "--no-deps",
            "--wheel-dir",
            str(tmp_path / "dist"),
            str(src),
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    (wheel,) = (tmp_path / "dist").glob("vcc_mj-*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    for module in [*studies.STUDIES.values(), "common", "__init__"]:
        assert {f"vcc_mj/studies/{module}.py", f"vcc_mj/studies/{module}/__init__.py"} & names
    assert "vcc_mj/studies/global_maps/page.md" in names  # the page template, package data
    for spec in (ROOT / "specs").glob("*.yaml"):
        assert f"vcc_mj/assets_specs/{spec.name}" in names
    assert not any(n.startswith("scripts/") for n in names)


#: what a status column may hold (BatchResult.status_names: a status or a reason); "" where a
#: panel did not run the point (space_roa's MuJoCo panel with the converged schedule)
STATUS_NAMES = {str(s) for s in Status} | {str(r) for r in Reason} | {""}
#: status names (and singular flags) of runs that ran to their end with nothing to report
PLAIN = ("ok", "converged", "False")

# study, arguments for a tiny grid, CSV rows it must write
STUDIES = [
    ("gains", ["--n", "3"], 2 * 3 * 3),
    ("space_roa", ["--n", "4"], 4 * 4),
    ("hopping_design", ["--n", "3", "--mujoco-n", "2"], 2 * 3 * 3),
    # 2 robots x (2 switch times + the paper's) x 2 models
    ("switch_time", ["--n", "2"], 2 * 3 * 2),
    # 2 x 2 x 1 designs x 4 x 4 starts
    ("design_atlas", ["--quick"], 2 * 2 * 4 * 4),
]


def _study(*argv: str, cwd: Path, timeout: int) -> subprocess.CompletedProcess:
    """``vcc-mj study ...`` in a fresh interpreter, run from ``cwd``."""
    return subprocess.run(
        [sys.executable, "-m", "vcc_mj", "study", *argv],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=timeout,
    )


@pytest.mark.slow
@pytest.mark.parametrize(("name", "args", "rows"), STUDIES, ids=[s[0] for s in STUDIES])
def test_study_writes_its_figure_table_and_summary(tmp_path, name, args, rows):
    out = tmp_path / "studies"
    # run outside the checkout: everything goes where --out says
    proc = _study(name, *args, "--out", str(out), cwd=tmp_path, timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    png = (out / f"{name}.png").read_bytes()
    assert png.startswith(b"\x89PNG\r\n\x1a\n") and len(png) > 10_000
    with open(out / f"{name}.csv", newline="") as f:
        table = list(csv.DictReader(f))
    assert len(table) == rows
    # every run either ends with a finite body-angle error or says why it stopped
    # (a status name -- how the run ended or the reason it stopped -- or a singular flag), and
    # the table has both for every panel
    err_cols = [k for k in table[0] if k.endswith("theta_error")]
    assert err_cols
    for k in table[0]:
        if k.endswith("status"):
            assert {row[k] for row in table} <= STATUS_NAMES, k
    for e in err_cols:
        prefix = e.removesuffix("theta_error")
        flag = next(k for k in (prefix + "status", prefix + "singular") if k in table[0])
        for row in table:
            if row[e] in ("", "nan") and row[flag] in ("", "nan"):
                continue  # a panel that did not run this point
            stopped = row[flag] not in PLAIN
            assert math.isfinite(float(row[e])) or stopped, (e, row)
    summary = json.loads((out / f"{name}.json").read_text())
    assert summary["total_wall_time_s"] > 0 and summary["machine"]["nproc"] >= 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["studies"]
    if name == "space_roa":
        # --replot reads the CSV back: names in the status columns, numbers elsewhere
        (out / f"{name}.png").unlink()
        proc = _study(name, "--replot", "--out", str(out), cwd=tmp_path, timeout=120)
        assert proc.returncode == 0, proc.stderr[-2000:]
        assert (out / f"{name}.png").read_bytes().startswith(b"\x89PNG\r\n\x1a\n")


def test_the_mujoco_mismatch_study_resumes_from_its_part_files(tmp_path, monkeypatch):
    """Hours of MuJoCo runs at 200 draws: each part (50 draws of one config and level) is on disk
    as soon as it is done, and a second call computes none of them again -- it returns the
    rows it wrote, identical; the acceptance runs (the same draws) are not run twice."""
    from vcc_mj.studies import robustness as rb

    calls: list[tuple[str, float, int]] = []

    class Fake:
        status = "converged"

        def __init__(self, n: int) -> None:
            self.n = n

        def counts(self) -> dict:
            return {}

        def status_names(self):
            return np.array([self.status] * self.n)

    def run_batch(name, model, overrides, plant_params):
        n = len(next(iter(plant_params.values())))
        calls.append((name, model, n))
        return Fake(n)

    def rows_of(res, **fixed):
        B = res.n
        rows = {
            k: [v] * B if not hasattr(v, "__len__") or isinstance(v, str) else list(v)
            for k, v in fixed.items()
        }
        rows["draw"] = [int(d) for d in fixed["draw"]]
        rows["theta_error"] = [1e-3 * (d + 1) for d in rows["draw"]]
        return rows

    monkeypatch.setattr(rb, "run_batch", run_batch)
    monkeypatch.setattr(rb, "rows_of", rows_of)
    args = argparse.Namespace(work=tmp_path, draws=200, mj_draws=120)
    first = rb.study_mismatch(args, "mujoco")
    n_calls = len(calls)
    # 2 robots x 3 configs: 1 run at 0 %, 120 draws in parts of 50, 50, 20 at four levels
    assert n_calls == 6 * (1 + 4 * 3)
    assert {n for _, _, n in calls} == {1, 50, 20}
    assert len(list((tmp_path / "mismatch_mujoco.parts").glob("*.json"))) == n_calls
    again = rb.study_mismatch(args, "mujoco")
    assert len(calls) == n_calls  # nothing recomputed
    assert again == first
    # a part made with another version of its config (e.g. another servo) is run again
    part = tmp_path / "mismatch_mujoco.parts" / "hopping_robot-0.05-50-100.json"
    doc = json.loads(part.read_text())
    part.write_text(json.dumps({**doc, "config_hash": "an older config"}))
    assert rb.study_mismatch(args, "mujoco") == first
    assert calls[n_calls:] == [("hopping_robot", "mujoco", 50)]
    assert json.loads(part.read_text())["config_hash"] == doc["config_hash"]
    del calls[n_calls:]
    assert len(first["draw"]) == 6 * (1 + 4 * 120)
    # with the acceptance study on disk, its draws are the robust space config's 10 % rows
    other = tmp_path / "with_acceptance"
    other.mkdir()
    accepted = rows_of(
        Fake(200),
        robot="space_robot",
        model="mujoco",
        config="space_robot_robust",
        level=0.10,
        draw=range(200),
    )
    accepted["factor_M"] = [1.0] * 200
    (other / "acceptance.json").write_text(json.dumps({"rows": accepted}))
    calls.clear()
    rows = rb.study_mismatch(argparse.Namespace(work=other, draws=200, mj_draws=120), "mujoco")
    assert len(calls) == n_calls - 3  # its three parts at 10 % were not run
    assert len(list((other / "mismatch_mujoco.parts").glob("*.json"))) == n_calls
    sel = [
        i
        for i, (c, lv) in enumerate(zip(rows["config"], rows["level"], strict=True))
        if c == "space_robot_robust" and lv == 0.10
    ]
    assert [rows["theta_error"][i] for i in sel] == accepted["theta_error"][:120]
    assert "factor_M" not in rows
    # an interrupted batch (Ctrl-C, SIGTERM) stops the study and writes no part of its runs
    fresh = tmp_path / "interrupted"
    fresh.mkdir()
    Fake.status = "interrupted"
    with pytest.raises(KeyboardInterrupt):
        rb.study_mismatch(argparse.Namespace(work=fresh, draws=200, mj_draws=120), "mujoco")
    assert not list(fresh.glob("mismatch_mujoco.parts/*.json"))


def test_the_page_leaves_out_rows_of_a_config_changed_since(tmp_path):
    """The MuJoCo mismatch study's last complete file records the hash of each config it ran;
    rows of a config whose resolved config is no longer that (a new servo, say) are not shown
    under its name, the others are."""
    from vcc_mj.studies import robustness as rb

    rows = {
        "robot": ["space_robot", "space_robot"],
        "config": ["space_robot", "space_robot_robust"],
        "level": [0.02, 0.02],
        "theta_error": [1e-3, 2e-4],
        "status": ["not_converged", "converged"],
    }
    hashes = {"space_robot": "an older config", "space_robot_robust": rb._config_hash(
        "space_robot_robust")}  # fmt: skip
    (tmp_path / "mismatch_mujoco.json").write_text(
        json.dumps({"rows": rows, "config_hashes": hashes})
    )
    got = rb.load(tmp_path, "mismatch_mujoco")
    assert got["config"].tolist() == ["space_robot_robust"]
    assert got["theta_error"].tolist() == [2e-4]
    hashes["space_robot"] = rb._config_hash("space_robot")
    (tmp_path / "mismatch_mujoco.json").write_text(
        json.dumps({"rows": rows, "config_hashes": hashes})
    )
    assert rb.load(tmp_path, "mismatch_mujoco")["config"].tolist() == rows["config"]
