"""A Dask worker's own CPU cost while it steps: plain process, worker, worker with a quiet
system monitor (a benchmark, not a test; CPU time of bare stepping, arms rotated).

  python scripts/bench_sweep_monitor.py 15

The worker arms start with the sweep's LOCAL_WORKER_CONFIG (today's, which already has the
quiet monitor: the "dask" arm then sets the monitor back to Dask's 0.5 s with disk counters).
"""

from __future__ import annotations

import logging
import os
import statistics
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import bench_sweep_ab as ab
import dask
from dask.distributed import Client, LocalCluster

from vcc_mj.sweep.runner import LOCAL_WORKER_CONFIG

DASK_MONITOR = {
    "distributed.admin.system-monitor.interval": "500ms",
    "distributed.admin.system-monitor.disk": True,
}
QUIET_MONITOR = {
    "distributed.admin.system-monitor.interval": "10s",
    "distributed.admin.system-monitor.disk": False,
}


def worker(extra: dict) -> tuple:
    with dask.config.set({**LOCAL_WORKER_CONFIG, **extra}):
        c = LocalCluster(
            n_workers=1,
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            silence_logs=logging.ERROR,
        )
    cl = Client(c)
    return c, cl, ab.DaskWorker(cl, next(iter(cl.scheduler_info()["workers"])))


def main() -> None:
    repeat = int(sys.argv[1]) if len(sys.argv) > 1 else 15
    plain = ab.Plain()
    c1, cl1, w1 = worker(DASK_MONITOR)
    c2, cl2, w2 = worker(QUIET_MONITOR)
    arms = {"plain": plain, "dask": w1, "dask_quiet_monitor": w2}
    for w in arms.values():
        w.call("prepare_bare", ab.SPEC, 200, 0.03, 1, "n1")
    res: dict[str, list[float]] = {k: [] for k in arms}
    names = list(arms)
    for rep in range(repeat):
        for k in names[rep % 3 :] + names[: rep % 3]:
            res[k].append(arms[k].call("step_bare", "n1")["cpu"])
    for k, v in res.items():
        print(k, "best", round(min(v), 4), "median", round(statistics.median(v), 4))
    pairs = (("dask", "plain"), ("dask_quiet_monitor", "plain"), ("dask_quiet_monitor", "dask"))
    for a, b in pairs:
        pr = [x / y for x, y in zip(res[a], res[b], strict=True)]
        print(
            f"{a}/{b}: {min(res[a]) / min(res[b]):.3f} (paired median "
            f"{statistics.median(pr):.3f}, range {min(pr):.3f}-{max(pr):.3f})"
        )
    print("load", os.getloadavg())
    plain.close()
    for o in (cl1, c1, cl2, c2):
        o.close()


if __name__ == "__main__":
    main()
