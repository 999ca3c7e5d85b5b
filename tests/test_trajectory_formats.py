"""Trajectories as CSV, Parquet and HDF5 (vcc_mj.trajectory_formats, ``vcc-mj run --format``):
each format reads back to the run's columns bit for bit, with their units; a missing library is
named with its extra before anything runs."""

from __future__ import annotations

import json
import sys

import numpy as np
import pytest

import vcc_mj
from vcc_mj.cli import main
from vcc_mj.config import load_config
from vcc_mj.simulation import simulate_mujoco, simulate_reduced
from vcc_mj.trajectory_formats import FORMATS, read_trajectory, write_trajectory


@pytest.fixture(scope="module")
def results():
    """A short MuJoCo run (with its read-outs, torques and work) and a reduced-model run."""
    cfg = load_config("space_robot_robust", ["simulation.T=0.05"])
    return {"mujoco": simulate_mujoco(cfg), "reduced": simulate_reduced(cfg)}


@pytest.mark.parametrize("model", ["mujoco", "reduced"])
def test_every_format_reads_back_the_columns_and_units_bit_for_bit(results, model, tmp_path):
    res = results[model]
    files = write_trajectory(res, tmp_path, FORMATS)
    assert [p.name for p in files] == ["trajectory.csv", "trajectory.parquet", "trajectory.h5"]
    cols, units = res.columns(), res.units()
    for path in files:
        got, got_units = read_trajectory(path)
        assert list(got) == list(cols), path.name  # the same columns, in the same order
        for name, values in cols.items():
            np.testing.assert_array_equal(got[name], np.asarray(values, float), err_msg=name)
        assert got_units == {n: units.get(n, "") for n in cols}, path.name
    # the binary formats keep stage an integer, the rest float64
    parquet, _ = read_trajectory(tmp_path / "trajectory.parquet")
    h5, _ = read_trajectory(tmp_path / "trajectory.h5")
    for got in (parquet, h5):
        assert got["stage"].dtype == np.int64 and got["time"].dtype == np.float64
    if model == "mujoco":
        assert units["tau_psi1"] == "N m" and units["work_psi1"] == "J"


def test_the_hdf5_and_parquet_files_say_which_run_they_are(results, tmp_path):
    import h5py
    import pyarrow.parquet as pq

    res = results["mujoco"]
    write_trajectory(res, tmp_path, ["parquet", "hdf5"])
    meta = json.loads(pq.read_schema(tmp_path / "trajectory.parquet").metadata[b"vcc_mj"])
    assert meta["scenario"] == "space_robot_robust" and meta["model"] == "mujoco"
    with h5py.File(tmp_path / "trajectory.h5") as f:
        assert f.attrs["scenario"] == "space_robot_robust" and f.attrs["system"] == "space_robot"
        assert f["trajectory/psi1"].attrs["unit"] == "rad"


def test_run_writes_the_formats_asked_for(tmp_path, capsys):
    out = tmp_path / "run"
    code = main(
        ["run", "space_robot_robust", "--set", "simulation.T=0.05", "--no-figures",
         "--format", "parquet,hdf5", "--out", str(out)]
    )  # fmt: skip
    assert code == 3  # 0.05 s: not converged, every file written
    doc = json.loads((out / "metrics.json").read_text())
    assert doc["files"] == ["trajectory.parquet", "trajectory.h5", "metrics.json"]
    assert not (out / "trajectory.csv").exists()
    cols, _ = vcc_mj.read_trajectory(out / "trajectory.h5")
    assert cols["time"][-1] == pytest.approx(0.05)


@pytest.mark.parametrize(("module", "extra"), [("pyarrow", "parquet"), ("h5py", "hdf5")])
def test_a_missing_library_is_named_with_its_extra_before_the_run(
    module, extra, tmp_path, capsys, monkeypatch
):
    monkeypatch.setitem(sys.modules, module, None)  # import fails as if it were not installed
    out = tmp_path / "run"
    fmt = "parquet" if extra == "parquet" else "hdf5"
    code = main(["run", "space_robot_robust", "--format", f"csv,{fmt}", "--out", str(out)])
    assert code == 2
    err = capsys.readouterr().err
    assert f"--format {fmt} needs {module}" in err and f"pip install 'vcc-mj[{extra}]'" in err
    assert not out.exists()  # refused before any folder or run
    with pytest.raises(vcc_mj.ConfigError, match=rf"formats {fmt} needs {module}"):
        vcc_mj.write_outputs(load_config("space_robot_robust"), None, tmp_path, formats=[fmt])


def test_an_unknown_format_is_refused(capsys):
    assert main(["run", "space_robot_robust", "--format", "xlsx"]) == 2
    assert "--format 'xlsx': allowed csv, parquet, hdf5" in capsys.readouterr().err
