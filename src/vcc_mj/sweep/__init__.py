"""``vcc-mj sweep``: many runs of one scenario from a YAML spec, chunked into batch simulations
that run as tasks on Dask distributed (a LocalCluster, an existing cluster) or in process."""

from .io import read_results
from .plan import Chunk, plan_chunks
from .runner import AUTO, IN_PROCESS, LOCAL, THREADS, SweepOutcome, run_chunk, run_sweep
from .spec import SweepSpec, bundled_spec_names, load_spec, parse_spec

__all__ = [
    "AUTO",
    "IN_PROCESS",
    "LOCAL",
    "THREADS",
    "Chunk",
    "SweepOutcome",
    "SweepSpec",
    "bundled_spec_names",
    "load_spec",
    "parse_spec",
    "plan_chunks",
    "read_results",
    "run_chunk",
    "run_sweep",
]
