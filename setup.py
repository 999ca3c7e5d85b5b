"""Build step of the package (the rest of the build is pyproject.toml's): the built package
records the git commit it was built from in vcc_mj/build_info.json, so that the provenance of a
run of an installed wheel names that commit (or null, with the reason: built outside a git
checkout). The writer is vcc_mj.provenance.write_build_info, loaded from the source tree (the
package's dependencies need not be installed at build time)."""

import importlib.util
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py

ROOT = Path(__file__).resolve().parent


def _provenance_module():
    spec = importlib.util.spec_from_file_location(
        "_vcc_mj_provenance", ROOT / "src" / "vcc_mj" / "provenance.py"
    )
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


class BuildPyWithCommit(build_py):
    """build_py, then vcc_mj/build_info.json in the built package."""

    def run(self) -> None:
        super().run()
        _provenance_module().write_build_info(ROOT, Path(self.build_lib) / "vcc_mj")


setup(cmdclass={"build_py": BuildPyWithCommit})
