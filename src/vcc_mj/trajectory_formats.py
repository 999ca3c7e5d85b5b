"""A run's trajectory as CSV, Parquet or HDF5 (``vcc-mj run ... --format csv,parquet,hdf5``).

Every format holds the same columns (:meth:`vcc_mj.result.SimulationResult.columns`, in their
order) and units (:meth:`~vcc_mj.result.SimulationResult.units`), float64 and ``stage`` as
int64:

* ``trajectory.csv`` -- a header of ``name [unit]``, one row per sample (:meth:`write_csv`);
* ``trajectory.parquet`` -- one column per name, its unit in the field's metadata (``unit``),
  and the run (scenario, model, system, units) as JSON in the schema's metadata key
  ``vcc_mj``; needs pyarrow (``pip install 'vcc-mj[parquet]'``);
* ``trajectory.h5`` -- a group ``trajectory`` with one dataset per column, its unit in the
  dataset's attribute ``unit``, the column order in the group's attribute ``columns`` and the
  run in the file's attributes; needs h5py (``pip install 'vcc-mj[hdf5]'``).

:func:`read_trajectory` reads any of them back: columns by name and their units.
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .errors import ConfigError
from .io import atomic_path
from .result import SimulationResult, read_trajectory_csv

#: format name -> (file name, module it needs or None, the extra that brings it)
FORMATS: dict[str, tuple[str, str | None, str | None]] = {
    "csv": ("trajectory.csv", None, None),
    "parquet": ("trajectory.parquet", "pyarrow", "parquet"),
    "hdf5": ("trajectory.h5", "h5py", "hdf5"),
}


def parse_formats(value: str | Sequence[str], argument: str = "--format") -> tuple[str, ...]:
    """Formats from ``"csv,parquet"`` or a sequence of names, each once, in the order given;
    each one's library importable.

    Raises
    ------
    ConfigError
        an unknown format, or one whose library is not installed (naming the extra).
    """
    names = value.split(",") if isinstance(value, str) else list(value)
    out: list[str] = []
    for raw in names:
        name = str(raw).strip().lower()
        if name not in FORMATS:
            raise ConfigError(f"{argument} {raw!r}: allowed {', '.join(FORMATS)} (comma-separated)")
        if name not in out:
            out.append(name)
    if not out:
        raise ConfigError(f"{argument}: give at least one of {', '.join(FORMATS)}")
    for name in out:
        _require(name, argument)
    return tuple(out)


def _require(name: str, argument: str = "--format") -> Any:
    """The module format ``name`` needs, imported (None for csv)."""
    _, module, extra = FORMATS[name]
    if module is None:
        return None
    try:
        return __import__(module)
    except ImportError:
        raise ConfigError(
            f"{argument} {name} needs {module}, which is not installed: "
            f"pip install 'vcc-mj[{extra}]' (or pip install {module})"
        ) from None


def _run_attrs(result: SimulationResult, units: dict[str, str]) -> dict[str, Any]:
    return {
        "scenario": result.scenario,
        "model": result.model,
        "system": result.system,
        "units": units,
    }


def _typed(name: str, values: np.ndarray) -> np.ndarray:
    return np.asarray(values, np.int64 if name == "stage" else np.float64)


def write_parquet(result: SimulationResult, path: str | Path) -> Path:
    """trajectory.parquet (see the module docstring), written atomically."""
    pa = _require("parquet")
    import pyarrow.parquet as pq

    cols, units = result.columns(), result.units()
    fields, arrays = [], []
    for name, values in cols.items():
        arr = pa.array(_typed(name, values))
        fields.append(pa.field(name, arr.type, metadata={"unit": units.get(name, "")}))
        arrays.append(arr)
    meta = {"vcc_mj": json.dumps(_run_attrs(result, units))}
    table = pa.Table.from_arrays(arrays, schema=pa.schema(fields, metadata=meta))
    with atomic_path(path) as tmp:
        pq.write_table(table, tmp)
    return Path(path)


def write_hdf5(result: SimulationResult, path: str | Path) -> Path:
    """trajectory.h5 (see the module docstring), written atomically."""
    h5py = _require("hdf5")
    cols, units = result.columns(), result.units()
    with atomic_path(path) as tmp, h5py.File(tmp, "w") as f:
        for key, value in _run_attrs(result, units).items():
            f.attrs[key] = json.dumps(value) if isinstance(value, dict) else value
        group = f.create_group("trajectory")
        group.attrs["columns"] = json.dumps(list(cols))
        for name, values in cols.items():
            ds = group.create_dataset(name, data=_typed(name, values))
            ds.attrs["unit"] = units.get(name, "")
    return Path(path)


def write_trajectory(
    result: SimulationResult, out_dir: str | Path, formats: Iterable[str] = ("csv",)
) -> list[Path]:
    """The trajectory in each of ``formats`` (:data:`FORMATS`) in ``out_dir``: the files."""
    out_dir = Path(out_dir)
    files = []
    for name in parse_formats(tuple(formats), "formats"):
        path = out_dir / FORMATS[name][0]
        if name == "csv":
            files.append(result.write_csv(path))
        elif name == "parquet":
            files.append(write_parquet(result, path))
        else:
            files.append(write_hdf5(result, path))
    return files


def read_trajectory(path: str | Path) -> tuple[dict[str, np.ndarray], dict[str, str]]:
    """Columns by name (in the file's order) and their units, from a trajectory.csv,
    trajectory.parquet or trajectory.h5."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix == ".csv":
        with open(path, newline="") as f:
            header = f.readline().rstrip("\r\n").split(",")
        units = {}
        for h in header:
            name, _, unit = h.partition(" [")
            units[name] = unit[:-1] if unit.endswith("]") else ""
        return read_trajectory_csv(path), units
    if suffix == ".parquet":
        _require("parquet")
        import pyarrow.parquet as pq

        table = pq.read_table(path)
        cols = {n: table.column(n).to_numpy() for n in table.column_names}
        units = {f.name: (f.metadata or {}).get(b"unit", b"").decode() for f in table.schema}
        return cols, units
    if suffix in (".h5", ".hdf5"):
        h5py = _require("hdf5")
        with h5py.File(path, "r") as f:
            group = f["trajectory"]
            order = json.loads(group.attrs["columns"])
            cols = {n: group[n][()] for n in order}
            units = {n: str(group[n].attrs["unit"]) for n in order}
        return cols, units
    raise ValueError(f"{path}: not a trajectory file (.csv, .parquet, .h5)")


__all__ = [
    "FORMATS",
    "parse_formats",
    "read_trajectory",
    "write_hdf5",
    "write_parquet",
    "write_trajectory",
]
