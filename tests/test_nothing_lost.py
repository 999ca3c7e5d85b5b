"""Nothing lost: no silent overwrite, atomic files, Ctrl-C/kill safety, provenance, reruns."""

from __future__ import annotations

import hashlib
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from vcc_mj.cli import EXIT_NOT_CONVERGED, main
from vcc_mj.config import load_config
from vcc_mj.io import atomic_write, write_json
from vcc_mj.result import read_trajectory_csv
from vcc_mj.runner import run

PNG_END = b"IEND\xaeB`\x82"

# A `vcc-mj run` process that stops at a chosen point of its run and waits there to be signalled,
# so that a test's signal provably arrives while the run is at that point, however slow the
# machine. BLOCK_AT=step: in the first call of its progress callback (passed to the public
# `vcc_mj.runner.run(..., progress=...)`) at or after BLOCK_AFTER seconds of simulated time;
# BLOCK_AT=csv: after BLOCK_AFTER rows of trajectory.csv, flushed to its temporary file;
# BLOCK_AT=json: halfway through metrics.json. There it creates the file MARK (atomically; it
# holds the simulated time, the row count or the JSON length) and sleeps until a signal ends it;
# if none comes within a minute it exits with status 3 rather than hang. It runs
# `vcc_mj.cli.main`, so the signal handling and exit codes under test are the CLI's own.
BLOCKING_CLI = r"""
import os, signal, sys, time
from pathlib import Path

# Ctrl-C in a terminal reaches Python's default SIGINT handler; a test runner started in the
# background (a CI script, `cmd &`) passes SIGINT on as ignored, and Python keeps it ignored.
signal.signal(signal.SIGINT, signal.default_int_handler)

mark = Path(os.environ["MARK"])
block_at, block_after = os.environ["BLOCK_AT"], float(os.environ.get("BLOCK_AFTER", "0"))


def ready_then_wait(text):
    tmp = mark.with_name(mark.name + ".tmp")
    tmp.write_text(text)
    os.replace(tmp, mark)  # the test never reads a half-written marker
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        time.sleep(0.005)  # short sleeps: a signal caught by another thread is handled at once too
    os.write(2, b"test child: no signal within 60 s of the marker\n")
    os._exit(3)


if block_at == "step":
    import vcc_mj.runner as runner

    def progress(t):
        if t >= block_after:
            ready_then_wait(repr(t))

    real_run = runner.run

    def run_with_progress(*args, **kwargs):
        return real_run(*args, **{**kwargs, "progress": progress})

    runner.run = run_with_progress

elif block_at == "csv":
    import csv

    real_writer = csv.writer

    class BlockingWriter:
        def __init__(self, f, *args, **kwargs):
            self.f, self.w, self.rows = f, real_writer(f, *args, **kwargs), 0

        def writerow(self, row):
            self.w.writerow(row)
            self.rows += 1
            if self.rows == block_after:
                self.f.flush()  # these rows are in the temporary file
                ready_then_wait(str(self.rows))

        def writerows(self, rows):
            for row in rows:
                self.writerow(row)

    csv.writer = BlockingWriter

elif block_at == "json":
    import json

    real_dumps = json.dumps

    def blocking_dump(obj, f, **kwargs):
        text = real_dumps(obj, **kwargs)
        f.write(text[: len(text) // 2])
        f.flush()
        ready_then_wait(str(len(text)))

    json.dump = blocking_dump

else:
    sys.exit(f"test child: BLOCK_AT={block_at!r}")

from vcc_mj.cli import main

sys.exit(main(sys.argv[1:]))
"""


def start_blocking(
    args: list[str], tmp_path: Path, mark: Path, block_at: str, block_after: float = 0
) -> subprocess.Popen:
    """Start `vcc-mj ARGS` in ``tmp_path``, to stop at ``block_at`` (see BLOCKING_CLI)."""
    env = {**os.environ, "MARK": str(mark), "BLOCK_AT": block_at, "BLOCK_AFTER": str(block_after)}
    return subprocess.Popen(
        [sys.executable, "-c", BLOCKING_CLI, *args],
        cwd=tmp_path,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def wait_until_blocked(proc: subprocess.Popen, mark: Path, timeout: float = 60.0) -> str:
    """The marker's text, once the child has stopped at its point; fails if it ended before."""
    t_end = time.monotonic() + timeout
    while not mark.exists():
        if proc.poll() is not None:
            _, err = proc.communicate()
            pytest.fail(f"the run ended (exit {proc.returncode}) before its marker:\n{err}")
        if time.monotonic() > t_end:
            pytest.fail(f"no marker within {timeout:g} s")
        time.sleep(0.005)
    return mark.read_text()


def assert_every_file_complete(folder: Path) -> list[str]:
    """Every visible file parses completely; returns their names."""
    names = sorted(p.name for p in folder.iterdir() if not p.name.startswith("."))
    for name in names:
        path = folder / name
        if name.endswith(".csv"):
            lines = path.read_text().splitlines()
            width = len(lines[0].split(","))
            assert all(len(line.split(",")) == width for line in lines), name
            cols = read_trajectory_csv(path)
            assert len(cols["time"]) == len(lines) - 1
        elif name.endswith(".json"):
            json.loads(path.read_text(), parse_constant=lambda c: pytest.fail(f"{c} in JSON"))
        elif name.endswith(".png"):
            assert path.read_bytes().endswith(PNG_END), name
        else:
            pytest.fail(f"unexpected file {name}")
    return names


# ---- no silent overwrite ------------------------------------------------------------------------
def test_an_existing_output_folder_is_not_overwritten(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["run", "chained_form", "--out", str(out), "--no-figures"]) == EXIT_NOT_CONVERGED
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    capsys.readouterr()
    assert main(["run", "chained_form", "--out", str(out), "--no-figures"]) == 2
    err = capsys.readouterr().err
    assert "the folder exists and is not empty" in err and "--force" in err
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before


def test_force_replaces_and_says_so(tmp_path):
    out = tmp_path / "run"
    run(load_config("chained_form"), "reduced", out, figures=False)
    res = run(load_config("chained_form", ["gains.lambda2=6"]), "reduced", out, force=True)
    doc = json.loads((out / "metrics.json").read_text())
    assert doc["config"]["gains"]["lambda2"] == 6
    assert doc["replaced_files"] == ["metrics.json", "trajectory.csv"]
    assert res.replaced == ["metrics.json", "trajectory.csv"]


def test_default_output_folders_are_new_and_distinct(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    cfg = load_config("chained_form")
    a = run(cfg, "reduced", None, figures=False).out_dir
    b = run(cfg, "reduced", None, figures=False).out_dir
    assert a != b and a.parent == b.parent == Path("runs")
    assert a.name.startswith("chained_form-reduced-")


def test_a_config_error_found_late_leaves_no_empty_folder(tmp_path):
    with pytest.raises(Exception, match="chained form is a kinematic test system"):
        run(load_config("chained_form"), "mujoco", tmp_path / "x")
    assert not (tmp_path / "x").exists()


# ---- atomic files -------------------------------------------------------------------------------
def test_atomic_write_keeps_the_old_file_when_the_writer_fails(tmp_path):
    path = write_json(tmp_path / "m.json", {"a": 1})

    def broken(f):
        f.write('{"a": 2, "b": [')
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        atomic_write(path, broken)
    assert json.loads(path.read_text()) == {"a": 1}
    assert [p.name for p in tmp_path.iterdir()] == ["m.json"]  # no stray temporary file


def test_atomic_files_have_ordinary_permissions(tmp_path):
    path = write_json(tmp_path / "m.json", {"a": 1})
    umask = os.umask(0)
    os.umask(umask)
    assert path.stat().st_mode & 0o777 == 0o666 & ~umask


def test_metrics_are_strict_json_even_with_nan(tmp_path):
    write_json(tmp_path / "m.json", {"x": float("nan"), "y": [float("inf")]})
    doc = json.loads((tmp_path / "m.json").read_text(), parse_constant=lambda c: 1 / 0)
    assert doc == {"x": "nan", "y": ["inf"]}


# where each stage's run stops to be killed: at t >= 0.2 s of its 4 s, after the header and 49
# rows of trajectory.csv, halfway through metrics.json
KILL_POINTS = {
    "simulation": ("step", 0.2),
    "trajectory.csv": ("csv", 50),
    "metrics.json": ("json", 1),
}


@pytest.mark.parametrize("stage", list(KILL_POINTS))
def test_a_run_killed_mid_way_leaves_no_truncated_file(tmp_path, stage):
    """SIGKILL (no handler can run) while simulating, while writing the csv, or the metrics."""
    out = tmp_path / "out"
    mark = tmp_path / "mark"
    argv = ["run", "space_robot", "--out", str(out), "--no-figures"]
    proc = start_blocking(argv, tmp_path, mark, *KILL_POINTS[stage])
    try:
        marked = wait_until_blocked(proc, mark)
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=30)
    finally:
        proc.kill()
        proc.communicate()
    assert proc.returncode == -signal.SIGKILL
    names = assert_every_file_complete(out)
    if stage == "simulation":
        assert names == []
    if stage == "trajectory.csv":
        assert names == []
        tmp = [p for p in out.iterdir() if p.name.startswith(".trajectory.csv.")]
        # the partial data were never renamed
        assert len(tmp) == 1 and len(tmp[0].read_text().splitlines()) == int(marked) == 50
    if stage == "metrics.json":
        assert names == ["trajectory.csv"]
        tmp = [p for p in out.iterdir() if p.name.startswith(".metrics.json.")]
        assert len(tmp) == 1 and tmp[0].stat().st_size == int(marked) // 2 > 0


# ---- Ctrl-C and SIGTERM -------------------------------------------------------------------------
@pytest.mark.parametrize("sig, name", [(signal.SIGINT, "SIGINT"), (signal.SIGTERM, "SIGTERM")])
def test_an_interrupted_run_saves_its_partial_results(tmp_path, sig, name):
    out = tmp_path / "out"
    mark = tmp_path / "mark"
    argv = ["run", "space_robot", "--out", str(out), "--no-figures"]
    proc = start_blocking(argv, tmp_path, mark, "step", 0.4)  # stops at t >= 0.4 s of 4 s
    try:
        t_mark = float(wait_until_blocked(proc, mark))
        proc.send_signal(sig)
        _, stderr = proc.communicate(timeout=60)
    finally:
        proc.kill()
    assert proc.returncode == 130, stderr
    assert "Traceback" not in stderr
    assert name in stderr and "partial results in" in stderr
    assert_every_file_complete(out)
    doc = json.loads((out / "metrics.json").read_text())
    assert doc["status"] == "interrupted" and doc["reason"] == "interrupted"
    assert name in doc["message"]
    traj = read_trajectory_csv(out / "trajectory.csv")
    # the step the run stopped at is kept, and nothing after it
    assert traj["time"][-1] == doc["final_time"] == t_mark < 4.0
    assert len(traj["time"]) > 2


# ---- a failed run keeps its partial trajectory ------------------------------------------------
def test_a_singular_run_exits_1_and_saves_partial_results(tmp_path, capsys):
    out = tmp_path / "p2"
    code = main(
        ["run", "space_robot", "--out", str(out), "--set", "initial.psi1=0.3*pi",
         "--set", "initial.psi2=0.5*pi"]
    )  # fmt: skip
    err = capsys.readouterr().err
    assert code == 1
    assert "run failed (singular_P2)" in err and "partial results in" in err
    names = assert_every_file_complete(out)
    assert {"metrics.json", "trajectory.csv", "response.png"} <= set(names)
    doc = json.loads((out / "metrics.json").read_text())
    assert doc["status"] == "failed" and doc["reason"] == "singular_P2"
    traj = read_trajectory_csv(out / "trajectory.csv")
    assert traj["time"][-1] == pytest.approx(doc["events"][-1]["t"], abs=1e-12)


def test_a_singular_start_exits_1_and_saves_its_one_sample(tmp_path, capsys):
    from scipy.optimize import brentq

    from vcc_mj.scenario import build

    ctl, _ = build(load_config("space_robot"))
    psi1_star = brentq(lambda p: float(ctl.p2_margin([p, 0.5 * 3.141592653589793, 0])), -0.9, 0.6)
    out = tmp_path / "s"
    argv = ["run", "space_robot", "--out", str(out), "--set", f"initial.psi1={psi1_star!r}"]
    assert main([*argv, "--set", "initial.psi2=0.5*pi"]) == 1
    assert "stage 1 starts on a P2 singular curve" in capsys.readouterr().err
    assert_every_file_complete(out)
    traj = read_trajectory_csv(out / "trajectory.csv")
    assert list(traj["time"]) == [0.0]
    doc = json.loads((out / "metrics.json").read_text())
    assert doc["reason"] == "singular_P2" and doc["final_time"] == 0.0


# ---- provenance and reruns ----------------------------------------------------------------------
def test_metrics_record_what_is_needed_to_rerun(tmp_path):
    out = run(load_config("space_robot"), "reduced", tmp_path / "a", figures=False)
    doc = json.loads((tmp_path / "a" / "metrics.json").read_text())
    cfg = load_config("space_robot")
    assert doc["config"] == cfg.to_dict()
    blob = json.dumps(doc["config"], sort_keys=True, separators=(",", ":")).encode()
    assert doc["config_hash"] == hashlib.sha256(blob).hexdigest() == cfg.hash()
    prov = doc["provenance"]
    import mujoco

    import vcc_mj

    assert prov["vcc_mj_version"] == vcc_mj.__version__
    assert prov["mujoco_version"] == mujoco.__version__
    assert "git_commit" in prov and (prov["git_commit"] is None or len(prov["git_commit"]) >= 40)
    assert doc["files"] == ["trajectory.csv", "metrics.json"]
    assert out.metrics["status"] == "not_converged" and out.metrics["reason"] == "run_ended"


@pytest.mark.parametrize("how", ["positional", "--from"])
def test_rerunning_a_saved_metrics_json_reproduces_its_numbers(tmp_path, how, capsys):
    a, b = tmp_path / "a", tmp_path / "b"
    over = ["--set", "gains.lambda2=7", "--set", "initial.theta=0.1", "--set", "schedule.Ts=0.4"]
    assert (
        main(["run", "space_robot", "--out", str(a), "--no-figures", *over]) == EXIT_NOT_CONVERGED
    )
    src = ["--from", str(a / "metrics.json")] if how == "--from" else [str(a / "metrics.json")]
    assert main(["run", *src, "--out", str(b), "--no-figures"]) == EXIT_NOT_CONVERGED
    assert "rerunning the config saved in" in capsys.readouterr().err
    ma, mb = (json.loads((d / "metrics.json").read_text()) for d in (a, b))
    for key in ("final_state", "final_error", "theta_error", "peak_input", "switch_times",
                "min_abs_p2_margin", "config", "config_hash", "model", "guards"):  # fmt: skip
        assert ma[key] == mb[key], key
    assert ma["config"]["gains"]["lambda2"] == 7
    assert (a / "trajectory.csv").read_bytes() == (b / "trajectory.csv").read_bytes()


def test_a_rerun_can_take_further_overrides(tmp_path):
    run(load_config("chained_form"), "reduced", tmp_path / "a", figures=False)
    cfg = load_config(tmp_path / "a" / "metrics.json", ["gains.lambda3=8"])
    assert cfg.gains["lambda3"] == 8 and cfg.gains["lambda2"] == 5
