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

from vcc_mj.cli import main
from vcc_mj.config import load_config
from vcc_mj.io import atomic_write, write_json
from vcc_mj.result import read_trajectory_csv
from vcc_mj.runner import run

PNG_END = b"IEND\xaeB`\x82"

# A vcc-mj process whose reduced simulation sleeps at every integrator step (and that tells the
# test, through a marker file, when it has taken MARK_AFTER steps), and whose file writers can be
# slowed down, so that a signal can be sent at a known stage of the run.
SLOW_CLI = r"""
import os, sys, time
from pathlib import Path
import vcc_mj.reduced_sim as rs

step_sleep = float(os.environ.get("STEP_SLEEP", "0"))
mark, mark_after = os.environ.get("MARK"), int(os.environ.get("MARK_AFTER", "0"))
count = [0]

def on_step(t, q):
    count[0] += 1
    if mark and count[0] == mark_after:
        Path(mark).write_text(str(t))
    time.sleep(step_sleep)

orig = rs.simulate_reduced
rs.simulate_reduced = lambda cfg, **kw: orig(cfg, on_step=on_step, **kw)

row_sleep = float(os.environ.get("ROW_SLEEP", "0"))
if row_sleep:
    import csv
    real_writer = csv.writer

    class SlowWriter:
        def __init__(self, f):
            self.w = real_writer(f)
        def writerow(self, row):
            self.w.writerow(row)
            time.sleep(row_sleep)

    csv.writer = SlowWriter

json_sleep = float(os.environ.get("JSON_SLEEP", "0"))
if json_sleep:
    import json
    real_dumps = json.dumps

    def slow_dump(obj, f, **kw):
        text = real_dumps(obj, **kw)
        for i in range(0, len(text), 500):
            f.write(text[i : i + 500])
            f.flush()
            time.sleep(json_sleep)

    json.dump = slow_dump

from vcc_mj.cli import main
sys.exit(main(sys.argv[1:]))
"""


def start_slow(args: list[str], tmp_path: Path, **env: str) -> subprocess.Popen:
    full_env = {**os.environ, **{k: str(v) for k, v in env.items()}}
    return subprocess.Popen(
        [sys.executable, "-c", SLOW_CLI, *args],
        cwd=tmp_path,
        env=full_env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def wait_for(pred, timeout: float = 60.0) -> None:
    t_end = time.monotonic() + timeout
    while not pred():
        if time.monotonic() > t_end:
            raise TimeoutError("condition not reached")
        time.sleep(0.01)


def has_tmp(folder: Path, prefix: str) -> bool:
    return folder.is_dir() and any(p.name.startswith(prefix) for p in folder.iterdir())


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
    assert main(["run", "chained_form", "--out", str(out), "--no-figures"]) == 0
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


@pytest.mark.parametrize("stage", ["simulation", "trajectory.csv", "metrics.json"])
def test_a_run_killed_mid_way_leaves_no_truncated_file(tmp_path, stage):
    """SIGKILL (no handler can run) while simulating, while writing the csv, or the metrics."""
    out = tmp_path / "out"
    mark = tmp_path / "mark"
    proc = start_slow(
        ["run", "space_robot", "--out", str(out), "--no-figures"],
        tmp_path,
        STEP_SLEEP=0.002 if stage == "simulation" else 0,
        MARK=mark,
        MARK_AFTER=20,
        ROW_SLEEP=0.002,
        JSON_SLEEP=0.05,
    )
    try:
        if stage == "simulation":
            wait_for(mark.exists)
        elif stage == "trajectory.csv":  # its temporary file holds some rows already
            wait_for(lambda: has_tmp(out, ".trajectory.csv."))
            time.sleep(0.2)
        else:
            wait_for(lambda: has_tmp(out, ".metrics.json."))
            time.sleep(0.2)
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
        assert tmp and tmp[0].stat().st_size > 0  # the partial data were never renamed
    if stage == "metrics.json":
        assert names == ["trajectory.csv"]
        tmp = [p for p in out.iterdir() if p.name.startswith(".metrics.json.")]
        assert tmp and tmp[0].stat().st_size > 0


# ---- Ctrl-C and SIGTERM -------------------------------------------------------------------------
@pytest.mark.parametrize("sig, name", [(signal.SIGINT, "SIGINT"), (signal.SIGTERM, "SIGTERM")])
def test_an_interrupted_run_saves_its_partial_results(tmp_path, sig, name):
    out = tmp_path / "out"
    mark = tmp_path / "mark"
    proc = start_slow(
        ["run", "space_robot", "--out", str(out), "--no-figures"],
        tmp_path,
        STEP_SLEEP=0.01,
        MARK=mark,
        MARK_AFTER=30,
    )
    try:
        wait_for(mark.exists)
        t_mark = float(mark.read_text())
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
    assert t_mark <= traj["time"][-1] == doc["final_time"] < 4.0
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

    from vcc_mj.reduced_sim import build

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
    assert out.metrics["status"] == "ok"


@pytest.mark.parametrize("how", ["positional", "--from"])
def test_rerunning_a_saved_metrics_json_reproduces_its_numbers(tmp_path, how, capsys):
    a, b = tmp_path / "a", tmp_path / "b"
    over = ["--set", "gains.lambda2=7", "--set", "initial.theta=0.1", "--set", "schedule.Ts=0.4"]
    assert main(["run", "space_robot", "--out", str(a), "--no-figures", *over]) == 0
    src = ["--from", str(a / "metrics.json")] if how == "--from" else [str(a / "metrics.json")]
    assert main(["run", *src, "--out", str(b), "--no-figures"]) == 0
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
