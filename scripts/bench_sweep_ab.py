"""Where a MuJoCo sweep on a LocalCluster loses against bare batch stepping: A/B pairs, one run.

Every factor is an A/B pair of the same work, measured interleaved (A, B, A, B, ...) in one run
of this script, best of ``--repeat`` (the machine is shared: the best of several is the one the
other agents disturbed least), each arm timed inside the process that steps (no transfer, no
setup in the time). The runs are a spread sample of ``specs/space_roa.yaml`` (every k-th point
of the 60 x 60 grid), at the spec's physics (RK4 at 1/15 ms, 15 steps per control period).

  (a) ``Batch.step`` of the same runs, nthread = 1: a plain process against a Dask worker of a
      LocalCluster started as the sweep starts it (LOCAL_WORKER_CONFIG);
  (b) a plain process with and without the nanny's environment (MALLOC_TRIM_THRESHOLD_=65536
      and OMP/MKL/OPENBLAS_NUM_THREADS=1, ``distributed.nanny.pre-spawn-environ``);
  (c) two processes with nthread = 1 each stepping half the runs at once, against one process
      with nthread = 2 stepping all of them (the bare floor's arrangement);
  (d) stepping with an ``ids`` array (all runs; every other run) and with the closed loop's
      bound derived fields (sensordata, xipos, subtree_com, M, qfrc_bias), against ``ids=None``
      and nothing bound -- per run and physics step;
  (e) the closed loop (``simulate_batch_mujoco``) of a chunk of 600 and of 1800 runs, and its
      Python side per control instant (wall time less the stepping).

  python scripts/bench_sweep_ab.py --runs 300 --T 0.1 --repeat 5
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import os
import statistics
import sys
import time
from pathlib import Path
from typing import Any

NANNY_ENV = {
    "MALLOC_TRIM_THRESHOLD_": "65536",
    "OMP_NUM_THREADS": "1",
    "MKL_NUM_THREADS": "1",
    "OPENBLAS_NUM_THREADS": "1",
}
SPEC = str(Path(__file__).resolve().parents[1] / "specs" / "space_roa.yaml")
_STATE: dict[str, Any] = {}


def _store() -> dict[str, Any]:
    """This process's state between calls (a Dask worker's own attribute: a function from
    __main__ reaches a worker pickled by value, with copies of its globals)."""
    try:
        from distributed import get_worker

        w = get_worker()
    except (ImportError, ValueError):
        return _STATE
    if not hasattr(w, "vcc_ab_state"):
        w.vcc_ab_state = {}
    return w.vcc_ab_state


def _points(spec_path: str, n: int, offset: int = 0) -> list[Any]:
    from vcc_mj.sweep import load_spec

    configs = load_spec(spec_path).configs()
    k = max(1, len(configs) // n)
    return [configs[(offset + i * k) % len(configs)] for i in range(n)]


def prepare_bare(spec_path: str, n: int, T: float, nthread: int, key: str) -> str:
    """Build a batch of n runs of the spec's first config (ctrl 0, the bare floor's state)."""
    import mujoco
    from mujoco.batch import Batch

    from vcc_mj.multibody.model import build_model
    from vcc_mj.simulation import mujoco_timing

    cfg = _points(spec_path, 1)[0]
    model = build_model(cfg)
    batch = Batch(model, n, nthread=nthread)
    batch.forward()
    _store()[key] = (batch, mujoco_timing(cfg, T), mujoco)
    return "ok"


def step_bare(key: str, ids_mode: str = "none", bind: bool = False) -> dict[str, float]:
    """Step the prepared batch for its T: ``ids_mode`` none (ids=None), all (an int32 array of
    every run), half (every other run); ``bind``: the closed loop's derived fields bound."""
    import numpy as np

    batch, timing, mujoco = _store()[key]
    if bind:
        for name in ("sensordata", "xipos", "subtree_com", "M", "qfrc_bias"):
            batch.bind(name)
    ids = {
        "none": None,
        "all": np.arange(batch.nsim, dtype=np.int32),
        "half": np.arange(0, batch.nsim, 2, dtype=np.int32),
    }[ids_mode]
    stepped = batch.nsim if ids is None else len(ids)
    vel = mujoco.mjtStage.mjSTAGE_VEL
    c0, t0 = time.process_time(), time.perf_counter()
    for _ in range(timing.n_ctrl):
        batch.step(ids=ids, nstep=timing.substeps, stage=vel)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    steps = stepped * timing.n_ctrl * timing.substeps
    return {"wall": wall, "cpu": cpu, "steps": steps, "us_per_step": 1e6 * wall / steps}


def closed_loop(spec_path: str, n: int, T: float, offset: int = 0) -> dict[str, float]:
    """``simulate_batch_mujoco`` of n spread points of the spec (one chunk), nthread = 1."""
    from vcc_mj.config import validate
    from vcc_mj.simulation import simulate_batch_mujoco
    from vcc_mj.sweep.plan import plan_chunks

    st = _store()
    key = ("chunk", n, offset)
    if key not in st:
        st[key] = plan_chunks(_points(spec_path, n, offset), "mujoco", n)[0]
    ch = st[key]
    cfg = validate(ch.cfg)
    c0, t0 = time.process_time(), time.perf_counter()
    res = simulate_batch_mujoco(
        cfg,
        nthread=1,
        q0=ch.q0,
        params=ch.params or None,
        gains=ch.gains or None,
        schedules=ch.schedules,
        T=T,
    )
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    info = res.info
    n_ctrl = info["control_instants"]
    physics = info["physics_wall_time_s"]
    return {
        "wall": wall,
        "cpu": cpu,
        "physics": physics,
        "sim_s": info["simulated_seconds"],
        "python_us_per_instant": 1e6 * (wall - physics) / n_ctrl,
        "steps": float(sum(res.t_final)) / cfg.sections.mujoco.timestep,
    }


def _serve(conn: Any) -> None:
    while True:
        msg = conn.recv()
        if msg is None:
            return
        fn, args = msg
        conn.send(globals()[fn](*args))


class Plain:
    """A plain spawned process (``env``: extra environment at its start)."""

    def __init__(self, env: dict[str, str] | None = None) -> None:
        saved = dict(os.environ)
        # a LocalCluster's nanny writes its pre-spawn environment into this process's
        # os.environ (distributed.nanny): a plain process starts without it unless given
        for k in NANNY_ENV:
            os.environ.pop(k, None)
        os.environ.update(env or {})
        try:
            self.conn, child = mp.get_context("spawn").Pipe()
            self.proc = mp.get_context("spawn").Process(target=_serve, args=(child,), daemon=True)
            self.proc.start()
        finally:
            os.environ.clear()
            os.environ.update(saved)

    def send(self, fn: str, *args: Any) -> None:
        self.conn.send((fn, args))

    def recv(self) -> Any:
        return self.conn.recv()

    def call(self, fn: str, *args: Any) -> Any:
        self.send(fn, *args)
        return self.recv()

    def close(self) -> None:
        self.conn.send(None)
        self.proc.join(10)


class DaskWorker:
    """One worker of a LocalCluster, addressed by its address."""

    def __init__(self, client: Any, address: str) -> None:
        self.client, self.address, self.fut = client, address, None

    def send(self, fn: str, *args: Any) -> None:
        self.fut = self.client.submit(
            globals()[fn], *args, workers=[self.address], pure=False, allow_other_workers=False
        )

    def recv(self) -> Any:
        return self.fut.result()

    def call(self, fn: str, *args: Any) -> Any:
        self.send(fn, *args)
        return self.recv()

    def close(self) -> None:
        pass


def cluster(nanny_env: bool) -> tuple[Any, Any]:
    import logging

    import dask
    from dask.distributed import Client, LocalCluster

    from vcc_mj.sweep.runner import LOCAL_WORKER_CONFIG

    conf = dict(LOCAL_WORKER_CONFIG)
    if not nanny_env:  # None unsets a pre-spawn variable (distributed.nanny)
        conf.update({f"distributed.nanny.pre-spawn-environ.{k}": None for k in NANNY_ENV})
        for k in NANNY_ENV:  # and what an earlier cluster's nanny left in os.environ
            os.environ.pop(k, None)
    with dask.config.set(conf):
        c = LocalCluster(
            n_workers=2,
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            silence_logs=logging.ERROR,
        )
    client = Client(c)
    return c, client


def together(workers: list[Any], fn: str, args: list[tuple]) -> list[Any]:
    """Start ``fn`` on every worker at once; their results."""
    for w, a in zip(workers, args, strict=True):
        w.send(fn, *a)
    return [w.recv() for w in workers]


def summary(values: list[float]) -> str:
    return f"best {min(values):.4g}, median {statistics.median(values):.4g}, n {len(values)}"


def ratio(a: list[float], b: list[float]) -> str:
    """best(a) / best(b), and the spread of the paired ratios a_i / b_i."""
    pairs = [x / y for x, y in zip(a, b, strict=True)]
    return (
        f"{min(a) / min(b):.3f} (paired: median {statistics.median(pairs):.3f}, "
        f"range {min(pairs):.3f}-{max(pairs):.3f})"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--spec", default=SPEC)
    ap.add_argument("--runs", type=int, default=300, help="runs per bare batch (a, b, d)")
    ap.add_argument("--T", type=float, default=0.1, help="simulated time per call [s]")
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--chunks", default="600,1800", help="closed-loop chunk sizes (e)")
    ap.add_argument("--chunk-T", type=float, default=0.05, help="closed-loop T (e) [s]")
    ap.add_argument("--only", default="abcdef", help="which factors (f: (b) on the closed loop)")
    ap.add_argument("--json", default=None, help="also write the raw numbers here")
    args = ap.parse_args()
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    load0 = os.getloadavg()
    t_start = time.perf_counter()
    out: dict[str, Any] = {"args": vars(args), "load_start": load0}
    n, T, spec = args.runs, args.T, args.spec
    plain = Plain()
    plain2 = Plain()
    plain_env = Plain(NANNY_ENV)
    plain_malloc = Plain({"MALLOC_TRIM_THRESHOLD_": NANNY_ENV["MALLOC_TRIM_THRESHOLD_"]})
    plain_threads = Plain({k: v for k, v in NANNY_ENV.items() if k.endswith("_THREADS")})
    c_clean, cl_clean = cluster(nanny_env=False)
    dw_clean = [DaskWorker(cl_clean, a) for a in sorted(cl_clean.scheduler_info()["workers"])]
    c_nanny, cl_nanny = cluster(nanny_env=True)
    dw = [DaskWorker(cl_nanny, a) for a in sorted(cl_nanny.scheduler_info()["workers"])]
    for name, cl in (("dask_worker_env", cl_nanny), ("dask_no_nanny_env_worker_env", cl_clean)):
        out[name] = cl.run(lambda: {k: os.environ.get(k) for k in NANNY_ENV})
        print(name, out[name])
    arms: dict[str, list[Any]] = {}

    def add(name: str, value: Any) -> None:
        arms.setdefault(name, []).append(value)

    single = {
        "plain": plain,
        "plain_again": plain2,  # A/A: how much two identical plain processes differ
        "plain_nanny_env": plain_env,
        "plain_malloc_only": plain_malloc,
        "plain_threads_only": plain_threads,
        "dask": dw[0],
        "dask_no_nanny_env": dw_clean[0],
    }
    for w in single.values():
        w.call("prepare_bare", spec, n, T, 1, "n1")
    plain.call("prepare_bare", spec, n, T, 1, "n1_bound")
    plain.call("prepare_bare", spec, n, T, 2, "n2")
    for w in (plain, plain2, *dw):
        w.call("prepare_bare", spec, n // 2, T, 1, "half")
    sizes = [int(s) for s in args.chunks.split(",")]
    for rep in range(args.repeat):
        if set("ab") & set(args.only):
            names = list(single)
            names = names[rep % len(names) :] + names[: rep % len(names)]  # rotated: no arm
            for name in names:  # always first or last
                w = single[name]
                r = w.call("step_bare", "n1")
                add(f"bare_{name}", r["wall"])
                add(f"bare_{name}_cpu", r["cpu"])
        if "d" in args.only:
            arms_d = [("none", "n1", "none", False), ("all", "n1", "all", False)]
            arms_d += [("half", "n1", "half", False), ("all_bound", "n1_bound", "all", True)]
            for name, key, mode, bind in arms_d[rep % 4 :] + arms_d[: rep % 4]:  # rotated
                r = plain.call("step_bare", key, mode, bind)
                add(f"ids_{name}", r["us_per_step"])
                add(f"ids_{name}_cpu", 1e6 * r["cpu"] / r["steps"])
        if "c" in args.only:
            r1 = plain.call("step_bare", "n2")
            add("one_proc_nthread2", r1["wall"])
            add("one_proc_nthread2_cpu", r1["cpu"])
            r2 = together([plain, plain2], "step_bare", [("half",), ("half",)])
            add("two_proc_nthread1", max(r["wall"] for r in r2))
            add("two_proc_nthread1_cpu", sum(r["cpu"] for r in r2))
            r3 = together(dw, "step_bare", [("half",), ("half",)])
            add("two_dask_workers_nthread1", max(r["wall"] for r in r3))
            add("two_dask_workers_nthread1_cpu", sum(r["cpu"] for r in r3))
        if "f" in args.only:  # the closed loop of a chunk in a plain process, env or not
            for name, w in (("plain", plain), ("plain_malloc_only", plain_malloc)):
                for size in sizes:
                    r = w.call("closed_loop", spec, size, args.chunk_T)
                    add(f"closed_{size}_{name}_cpu", r["cpu"])
                    add(f"closed_{size}_{name}_wall", r["wall"])
        if "e" in args.only:
            for size in sizes:
                r = dw[0].call("closed_loop", spec, size, args.chunk_T)
                # the call's setup (model, batch, runs, supervisor): a call of one instant
                r0 = dw[0].call("closed_loop", spec, size, 1e-3)
                setup = r0["wall"] - r0["physics"]
                loop = r["wall"] - setup
                add(f"closed_{size}_wall_per_step_us", 1e6 * r["wall"] / r["steps"])
                add(f"closed_{size}_loop_per_step_us", 1e6 * loop / r["steps"])
                add(f"closed_{size}_physics_per_step_us", 1e6 * r["physics"] / r["steps"])
                add(f"closed_{size}_setup_s", setup)
                n_ctrl = round(args.chunk_T / 1e-3)
                add(f"closed_{size}_python_us_per_instant", 1e6 * (loop - r["physics"]) / n_ctrl)
                add(f"closed_{size}_physics_share_of_loop", r["physics"] / loop)
            # 1 vs 2 workers on chunks of the first size: one alone, then one on each at once
            size, cT = sizes[0], args.chunk_T
            r1 = dw[0].call("closed_loop", spec, size, cT)
            r2 = together(dw, "closed_loop", [(spec, size, cT, 0), (spec, size, cT, 1)])
            add("closed_1worker_us_per_step", 1e6 * r1["wall"] / r1["steps"])
            add(
                "closed_2workers_us_per_step",
                1e6 * max(r["wall"] for r in r2) / sum(r["steps"] for r in r2),
            )
        print(f"repeat {rep + 1}/{args.repeat} done, load {os.getloadavg()}", flush=True)
    out["arms"] = arms
    out["load_end"] = os.getloadavg()
    out["wall_s"] = time.perf_counter() - t_start
    lines = [f"load average at start {load0}, at end {out['load_end']}; {out['wall_s']:.0f} s"]
    for k, v in arms.items():
        lines.append(f"{k}: {summary(v)}")
    a = arms

    def maybe(label: str, x: str, y: str) -> None:
        if x in a and y in a:
            lines.append(f"{label}: {ratio(a[x], a[y])}")

    maybe("(a) dask worker / plain process, wall", "bare_dask", "bare_plain")
    maybe("(a) dask worker / plain process, cpu", "bare_dask_cpu", "bare_plain_cpu")
    maybe(
        "A/A: plain process / another plain process, cpu", "bare_plain_again_cpu", "bare_plain_cpu"
    )
    maybe("(b) plain with nanny env / plain, cpu", "bare_plain_nanny_env_cpu", "bare_plain_cpu")
    maybe(
        "(b) MALLOC_TRIM_THRESHOLD_ only / plain, cpu",
        "bare_plain_malloc_only_cpu",
        "bare_plain_cpu",
    )
    maybe("(b) *_NUM_THREADS only / plain, cpu", "bare_plain_threads_only_cpu", "bare_plain_cpu")
    maybe(
        "(a) dask worker without nanny env / plain, cpu",
        "bare_dask_no_nanny_env_cpu",
        "bare_plain_cpu",
    )
    maybe(
        "(a) dask worker / dask without nanny env, cpu",
        "bare_dask_cpu",
        "bare_dask_no_nanny_env_cpu",
    )
    for size in sizes:
        maybe(
            f"(b) closed loop {size} runs, MALLOC_TRIM_THRESHOLD_ / plain, cpu",
            f"closed_{size}_plain_malloc_only_cpu",
            f"closed_{size}_plain_cpu",
        )
    maybe(
        "(c) 2 processes / 1 process nthread=2, cpu",
        "two_proc_nthread1_cpu",
        "one_proc_nthread2_cpu",
    )
    maybe("(a') dask worker without nanny env / plain", "bare_dask_no_nanny_env", "bare_plain")
    maybe("(b) plain with nanny env / plain", "bare_plain_nanny_env", "bare_plain")
    maybe(
        "(c) 2 processes nthread=1 / 1 process nthread=2", "two_proc_nthread1", "one_proc_nthread2"
    )
    maybe(
        "(c) 2 dask workers / 1 process nthread=2", "two_dask_workers_nthread1", "one_proc_nthread2"
    )
    maybe("(d) ids=all / ids=None, cpu per step", "ids_all_cpu", "ids_none_cpu")
    maybe("(d) ids=half / ids=None, cpu per step", "ids_half_cpu", "ids_none_cpu")
    maybe(
        "(d) ids=all + bound fields / ids=None, cpu per step", "ids_all_bound_cpu", "ids_none_cpu"
    )
    maybe("(d) ids=all / ids=None per step", "ids_all", "ids_none")
    maybe("(d) ids=half / ids=None per step", "ids_half", "ids_none")
    maybe("(d) ids=all + bound fields / ids=None", "ids_all_bound", "ids_none")
    if len(sizes) == 2:
        big, small = (f"closed_{s}_wall_per_step_us" for s in sizes[::-1])
        maybe(f"(e) chunk {sizes[1]} / {sizes[0]}, wall per step", big, small)
        big, small = (f"closed_{s}_loop_per_step_us" for s in sizes[::-1])
        maybe(f"(e) chunk {sizes[1]} / {sizes[0]}, loop (no setup) per step", big, small)
    maybe(
        "(e) 2 workers / 1 worker, wall per step (0.5: perfect scaling)",
        "closed_2workers_us_per_step",
        "closed_1worker_us_per_step",
    )
    text = "\n".join(lines)
    print(text)
    out["text"] = text
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=1, default=str))
    for w in (plain, plain2, plain_env, plain_malloc, plain_threads):
        w.close()
    for obj in (cl_nanny, c_nanny, cl_clean, c_clean):
        obj.close()


if __name__ == "__main__":
    main()
