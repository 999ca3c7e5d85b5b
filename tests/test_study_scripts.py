"""The study scripts regenerate their PNG, CSV and JSON from one command (tiny grids).

Slow (about 5 min in all on two cores: the runs are full-length closed loops even on a 3 x 3
grid), so excluded from the default run: ``python -m pytest -m slow``.
"""

from __future__ import annotations

import csv
import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

from vcc_mj.sim.status import Reason, Status

ROOT = Path(__file__).resolve().parents[1]

#: what a status column may hold (BatchResult.status_names: a status or a reason); "" where a
#: panel did not run the point (space_roa's MuJoCo panel with the converged schedule)
STATUS_NAMES = {str(s) for s in Status} | {str(r) for r in Reason} | {""}
#: status names (and singular flags) of runs that ran to their end with nothing to report
PLAIN = ("ok", "converged", "False")

# script, arguments for a tiny grid, CSV rows it must write
STUDIES = [
    ("study_gains", ["--n", "3"], 2 * 3 * 3),
    ("study_space_roa", ["--n", "4"], 4 * 4),
    ("study_hopping_design", ["--n", "3", "--mujoco-n", "2"], 2 * 3 * 3),
    # 2 robots x (2 switch times + the paper's) x 2 models
    ("study_switch_time", ["--n", "2"], 2 * 3 * 2),
]


@pytest.mark.slow
@pytest.mark.parametrize(("script", "args", "rows"), STUDIES, ids=[s[0] for s in STUDIES])
def test_study_script_writes_its_figure_table_and_summary(tmp_path, script, args, rows):
    out = tmp_path / "studies"
    proc = subprocess.run(
        [sys.executable, str(ROOT / "scripts" / f"{script}.py"), *args, "--out", str(out)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    name = script.removeprefix("study_")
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
    if script == "study_space_roa":
        # --replot reads the CSV back: names in the status columns, numbers elsewhere
        (out / f"{name}.png").unlink()
        proc = subprocess.run(
            [sys.executable, str(ROOT / "scripts" / f"{script}.py"), "--replot", "--out", str(out)],
            cwd=ROOT,
            capture_output=True,
            text=True,
            timeout=120,
        )
        assert proc.returncode == 0, proc.stderr[-2000:]
        assert (out / f"{name}.png").read_bytes().startswith(b"\x89PNG\r\n\x1a\n")
