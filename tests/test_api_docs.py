"""The Python API as documented: every example of docs/api.md and the README runs as written."""

from __future__ import annotations

import re
from pathlib import Path

import mujoco
import numpy as np
import pytest

import vcc_mj
from vcc_mj.cli import EXIT_OK, EXIT_USAGE, main
from vcc_mj.multibody.model import build_model

ROOT = Path(__file__).resolve().parents[1]


def python_blocks(path: Path) -> list[str]:
    return re.findall(r"```python\n(.*?)```", path.read_text(), flags=re.S)


@pytest.mark.parametrize("doc", ["docs/api.md", "README.md"])
def test_the_documented_examples_run(doc, tmp_path, monkeypatch):
    blocks = python_blocks(ROOT / doc)
    assert blocks, f"{doc} has no python example"
    monkeypatch.chdir(tmp_path)  # examples that write files write them here
    namespace: dict = {}
    for i, code in enumerate(blocks):
        exec(compile(code, f"{doc} [python block {i + 1}]", "exec"), namespace)


def test_the_public_names_are_documented_with_numpydoc():
    for name in ("load", "override", "check", "simulate", "write_outputs", "run"):
        doc = getattr(vcc_mj, name).__doc__
        assert "Parameters\n    ----------" in doc and "Returns\n    -------" in doc, name
    for name in ("render_video", "export_mjcf", "scenarios"):
        assert "Returns\n    -------" in getattr(vcc_mj, name).__doc__, name
    assert set(vcc_mj.__all__) <= set(dir(vcc_mj))
    text = (ROOT / "docs" / "api.md").read_text()
    for name in ("scenarios", "load", "override", "check", "simulate", "write_outputs", "run"):
        assert f"vcc_mj.{name}(" in text, name
    assert "vcc_mj.render_video(" in text and "vcc_mj.export_mjcf(" in text


def test_export_mjcf_writes_the_model_a_run_uses(tmp_path, capsys):
    overrides = ["params.r=0.77", "params.m1=0.55", "mujoco.kv=400", "plant.joint_damping=0.5"]
    argv = ["export-mjcf", "hopping_robot", "--out", str(tmp_path / "h.xml")]
    for o in overrides:
        argv += ["--set", o]
    assert main(argv) == EXIT_OK
    exported = mujoco.MjModel.from_xml_path(str(tmp_path / "h.xml"))
    run_model = build_model(vcc_mj.load("hopping_robot", overrides))
    for field in ("body_mass", "body_inertia", "body_ipos", "body_pos", "jnt_pos"):
        a, b = getattr(exported, field), getattr(run_model, field)
        np.testing.assert_allclose(a, b, rtol=1e-6, atol=1e-12, err_msg=field)
    for field in ("actuator_gainprm", "actuator_biasprm", "actuator_ctrlrange", "dof_damping"):
        np.testing.assert_array_equal(getattr(exported, field), getattr(run_model, field))
    assert exported.opt.timestep == run_model.opt.timestep == 5e-5
    assert exported.opt.integrator == run_model.opt.integrator
    assert np.all(exported.opt.gravity == 0)
    # the default robot differs: the export carries the parameters
    default = build_model(vcc_mj.load("hopping_robot"))
    assert not np.allclose(exported.body_pos, default.body_pos)
    capsys.readouterr()
    assert main(argv) == EXIT_USAGE  # an existing file is not replaced without --force
    assert "--force" in capsys.readouterr().err
    assert main(["export-mjcf", "chained_form", "--out", str(tmp_path / "c.xml")]) == EXIT_USAGE
    assert not (tmp_path / "c.xml").exists()


def test_the_readme_gives_a_headless_alternative_to_the_viewer():
    text = (ROOT / "README.md").read_text()
    i = text.index("The viewer needs a display")
    para = text[i : text.index("\n\n", i)]
    assert "GLFW error" in para and "exits 0" in para
    assert "--video" in para and "export-mjcf" in para  # what works without a display
