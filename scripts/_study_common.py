"""scripts/bench_batch.py imports its start grid by this name; it lives in vcc_mj.studies."""

from vcc_mj.studies.common import arm_angle_grid  # noqa: F401
