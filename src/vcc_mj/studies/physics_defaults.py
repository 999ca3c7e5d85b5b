"""Physics defaults: the cheapest MuJoCo setting at the studies' fidelity (docs/physics.md).

The cheapest integrator / timestep / servo gain / control rate whose runs stay within the
fidelity the studies need; writes the section's numbers to physics_defaults.json in ``--out``
(default in a checkout: docs/studies/), prints the section rendered from them and writes it
into the page ``--write`` (the "physics-defaults" section of docs/physics.md) when given;
``--page-only --write PAGE`` rewrites the section from physics_defaults.json alone.

For the paper scenarios of both robots (configs/space_robot.yaml, configs/hopping_robot.yaml:
the full grid), every other bundled robot scenario (``*_converged``, ``*_robust``,
``*_literal``: RK4 over the timesteps, the config's gain and rate) and a sample of the global
maps (``*_global``: corner starts of the maps' grids turned by pi, RK4 over the timesteps) and a
sample of the region-of-attraction sweep the setting is chosen for (``specs/space_roa.yaml``:
5 x 5 of its 60 x 60 starts, with its own overrides; RK4 over the timesteps, gains and rates),
each setting runs as a ``vcc-mj sweep`` (:func:`vcc_mj.sweep.run_sweep`, one chunk per setting, its
starts in one batch) on a Dask LocalCluster. Every run is compared with the run of the same
start at the reference setting -- RK4 at 0.025 ms with the config's servo gain and control rate,
i.e. the scenario's own physics, integrated finely:

* relative angular-momentum drift (max |L| / peak base momentum, :mod:`vcc_mj.sim.plants.mujoco`)
  <= 1e-5;
* |theta - theta_ref| at the end <= 1e-4 rad, and the same status (a run the P2 guard stops must
  be stopped in both).

A setting passes where every run of a scenario meets both; the recommended setting is the
cheapest one that passes on both paper scenarios and on the sample of the sweep's grid (the
starts near the paper's alone do not show the fast starts of the grid, whose joints turn at up
to the servo's 100 rad/s and whose servo mode, kv / M_eff ~ 1.4e4 1/s, is then what RK4 must
resolve). Cheapest by work, not by the wall clock (the machine is shared: the wall
times of two sweeps minutes apart differ by 2x): fewest force evaluations per simulated second,
``stages / timestep`` with 4 stages for RK4 and 1 for Euler and implicitfast, then the lower
control rate (fewer controller calls). The measured wall times are in the table too.

Usage::

    vcc-mj study physics_defaults [--write docs/physics.md] [--workers 2] [--quick]

About 6-10 min on 2 cores (``--quick``: two timesteps and short runs, a smoke test).
"""

from __future__ import annotations

import logging
import math
import platform
import tempfile
import time
from pathlib import Path

import mujoco
import numpy as np

from ..config import load_config
from ..errors import ConfigError
from ..io import write_section
from ..sweep import parse_spec, run_sweep
from .common import (
    DEFAULT_OUT,
    add_page_only,
    argument_parser,
    docs_path,
    machine,
    page_from_summary,
)

INTEGRATORS = ("RK4", "implicitfast", "Euler")
#: 1/15 ms: 15 steps per 1 ms control period, between 0.05 and 0.1 ms
TIMESTEPS = (2.5e-5, 5e-5, 1e-3 / 15, 1e-4, 2e-4, 5e-4)
#: servo gain (times the config's kv) and control rate, tried with RK4 at the coarser steps
#: (a different gain or rate is a different physics: it passes only if its theta stays within
#: THETA_TOL of the config's reference)
KV_FACTORS = (0.5, 1.0, 2.0)
CONTROL_RATES = (1000.0, 500.0)
GAIN_RATE_STEPS = (1e-4, 2e-4, 5e-4)
REF = ("RK4", 2.5e-5, 1.0, 1000.0)
#: force evaluations per step: what a step costs, independent of the machine's load
STAGES = {"RK4": 4, "implicitfast": 1, "Euler": 1}
DRIFT_TOL, THETA_TOL = 1e-5, 1e-4
#: the paper scenarios and a small sample of starts around the paper's (2 x 2)
FULL = {
    "space_robot": {"initial.psi1": ["-0.65*pi", "-0.6*pi"], "initial.psi2": ["0.25*pi"]},
    "hopping_robot": {"initial.l": ["pi/3", 0.8], "initial.psi": [2.0]},
}
RK4_ONLY = (
    "space_robot_converged",
    "space_robot_robust",
    "hopping_robot_converged",
    "hopping_robot_robust",
    "hopping_robot_literal",
)
#: a sample of the global maps (docs/global.md): starts at opposite corners of each robot's grid,
#: each turned by pi (the longest plans there); runs of GLOBAL_T s (the maps' runs converge
#: within 7.5 s; the rest holds the target)
GLOBAL_SAMPLE = {
    "space_robot_global": {
        "initial.psi1": [-2.6, 2.6],
        "initial.psi2": [2.6],
        "target.theta": ["-0.08*pi + pi"],
    },
    "hopping_robot_global": {
        "initial.l": [0.2, 1.2],
        "initial.psi": [-2.5],
        "target.theta": ["pi"],
    },
}
GLOBAL_T = 12.0
#: the section's numbers, in --out: the section is rendered from this file
SUMMARY_NAME = "physics_defaults.json"
#: the sweep whose setting is chosen here, and every ROA_EVERY-th value of each of its grid's
#: axes from ROA_FIRST (5 x 5 of its 60 x 60 starts, spread over [-pi, pi)^2)
ROA_SPEC = "space_roa"
ROA_FIRST, ROA_EVERY = 5, 12
ROA_LABEL = "space_roa sample"
#: where the recommended setting must pass: the paper scenarios and the sweep's sample
CHOSEN = (*FULL, ROA_LABEL)
CHOSEN_ON = "both paper scenarios and the sample of the space_roa sweep"


def roa_sample() -> tuple[str, dict, list[str]]:
    """The sample of ``specs/space_roa.yaml``'s grid: its base, the sampled grid, and its
    overrides other than the physics (``mujoco.*``, which this study sets)."""
    from ..sweep.spec import load_spec

    spec = load_spec(ROA_SPEC)
    grid = {
        k: list(dict.fromkeys(p[k] for p in spec.points))[ROA_FIRST::ROA_EVERY] for k in spec.keys
    }
    overrides = [o for o in spec.overrides if not o.startswith("mujoco.")]
    return spec.base, grid, overrides


def _wrap(x: np.ndarray) -> np.ndarray:
    return (x + np.pi) % (2 * np.pi) - np.pi


def measure(
    name: str,
    grid: dict,
    client,
    work: Path,
    T: float | None,
    ref: dict | None = None,
    *,
    overrides: list[str] | None = None,
    label: str | None = None,
) -> tuple[list[dict], dict]:
    """One sweep of scenario ``name`` (with ``overrides``) over ``grid``; per setting: drift,
    theta vs the reference (rows of ``ref``, the columns of an earlier sweep, or of this one);
    and the columns. Rows are labelled ``label`` (default: ``name``)."""
    cfg = load_config(name, overrides or [])
    kv0 = cfg.mujoco["kv"]
    g = dict(grid)
    if "mujoco.kv" in g:
        g["mujoco.kv"] = [f * kv0 for f in g["mujoco.kv"]]
    spec = parse_spec(
        {
            "base": name,
            "model": "mujoco",
            "grid": g,
            "overrides": [*(overrides or []), *([f"simulation.T={T}"] if T else [])],
            "chunk_size": 64,
        }
    )
    # resume: a --work folder of an earlier call keeps its chunks (the report is redone from them)
    res = run_sweep(spec, work / (label or name), client=client, progress=True, resume=True)
    c = res.columns
    setting_keys = [k for k in spec.keys if k.startswith("mujoco.")]
    start_keys = [k for k in spec.keys if not k.startswith("mujoco.")]
    ref_of = {
        "mujoco.integrator": REF[0],
        "mujoco.timestep": REF[1],
        "mujoco.kv": REF[2] * kv0,
        "mujoco.control_rate": REF[3],
    }
    n = len(c["run"])
    rc = c if ref is None else ref
    ref_rows = {}
    for i in range(len(rc["run"])):
        if all(rc[k][i] == ref_of[k] for k in setting_keys):
            ref_rows[tuple(rc[k][i] for k in start_keys)] = i
    groups: dict[tuple, list[int]] = {}
    for i in range(n):
        groups.setdefault(tuple(c[k][i] for k in setting_keys), []).append(i)
    out = []
    for key, rows in groups.items():
        s = dict(zip(setting_keys, key, strict=True))
        refs = [ref_rows[tuple(c[k][i] for k in start_keys)] for i in rows]
        same = all(c["status"][i] == rc["status"][r] for i, r in zip(rows, refs, strict=True))
        done = [i for i in rows if c["status"][i] in ("converged", "not_converged")]
        drift = max((c["relative_momentum_drift"][i] for i in done), default=math.nan)
        dth = max(
            (
                abs(_wrap(c["final_theta"][i] - rc["final_theta"][r]))
                for i, r in zip(rows, refs, strict=True)
                if i in done
            ),
            default=math.nan,
        )
        sim_s = sum(c["t_final"][i] for i in rows)
        wall = sum(c["wall_time_s"][i] for i in rows)  # the runs' shares of their chunk's wall
        out.append(
            {
                "scenario": label or name,
                "config": name,
                "overrides": list(overrides or []),
                "integrator": s.get("mujoco.integrator", cfg.mujoco["integrator"]),
                "timestep": s.get("mujoco.timestep", cfg.mujoco["timestep"]),
                "kv_factor": s.get("mujoco.kv", kv0) / kv0,
                "kv": s.get("mujoco.kv", kv0),
                "control_rate": s.get("mujoco.control_rate", cfg.mujoco["control_rate"]),
                "runs": len(rows),
                "T": T or cfg.simulation["T"],
                "completed": len(done),
                "same_status": same,
                "statuses": sorted(
                    {
                        c["status"][i] + (f"/{c['reason'][i]}" if c["reason"][i] else "")
                        for i in rows
                    }
                ),
                "drift": drift,
                "dtheta": dth,
                "wall_per_sim_s": wall / sim_s if sim_s > 0 else math.nan,
                "work_s": wall,
                "passes": bool(same and done and drift <= DRIFT_TOL and dth <= THETA_TOL),
            }
        )
    return out, c


def measure_settings(
    name: str,
    starts: dict,
    integrators: tuple[str, ...],
    steps: tuple[float, ...],
    gain_rate_steps: tuple[float, ...],
    client,
    work: Path,
    T: float | None,
    *,
    overrides: list[str] | None = None,
    label: str | None = None,
) -> list[dict]:
    """The rows of scenario ``name`` over ``starts``: ``integrators`` x ``steps`` at the
    config's gain and rate (with the reference), then RK4 with the other gains and rates at
    ``gain_rate_steps``, against that reference."""
    kw = dict(overrides=overrides, label=label)
    grid = {
        "mujoco.integrator": list(integrators),
        "mujoco.timestep": list(steps),
        "mujoco.kv": [1.0],
        "mujoco.control_rate": [REF[3]],
        **starts,
    }
    rows, ref = measure(name, grid, client, work, T, **kw)
    grid = {
        "mujoco.integrator": ["RK4"],
        "mujoco.timestep": list(gain_rate_steps),
        "mujoco.kv": list(KV_FACTORS),
        "mujoco.control_rate": list(CONTROL_RATES),
        **starts,
    }
    more, _ = measure(name, grid, client, work / "gain_rate", T, ref=ref, **kw)
    return rows + [r for r in more if (r["kv_factor"], r["control_rate"]) != (1.0, REF[3])]


def choose(rows: list[dict]) -> tuple[tuple | None, dict, dict]:
    """The cheapest setting ``(integrator, timestep, kv_factor, control_rate)`` whose rows pass
    on every scenario of :data:`CHOSEN` (None if none does), the passing settings' rows and
    every candidate's rows. Cheapest: fewest force evaluations per simulated second, then the
    lower control rate, then the gain nearest the config's (a tie in work keeps its physics)."""
    cand: dict[tuple, list[dict]] = {}
    for r in rows:
        if r["scenario"] in CHOSEN:
            key = (r["integrator"], r["timestep"], r["kv_factor"], r["control_rate"])
            cand.setdefault(key, []).append(r)
    passing = {
        k: v
        for k, v in cand.items()
        if {r["scenario"] for r in v} == set(CHOSEN) and all(r["passes"] for r in v)
    }
    if not passing:
        return None, passing, cand

    def cost(k: tuple) -> tuple[float, float, float]:
        return (STAGES[k[0]] / k[1], k[3], abs(math.log(k[2])))

    return min(passing, key=cost), passing, cand


def _fmt(v: float) -> str:
    return "-" if v is None or (isinstance(v, float) and math.isnan(v)) else f"{v:.2e}"


def summary(
    rows: list[dict], choice: dict | None, elapsed: float, workers: int, quick: bool
) -> dict:
    """The section's numbers: the rows and the choice, with what the section quotes of the
    configs (their physics) and of specs/space_roa.yaml, and the versions."""
    from ..sweep.spec import load_spec

    spec = load_spec("space_roa")
    keys = ("integrator", "timestep", "kv", "control_rate")
    configs = {r["config"]: {k: load_config(r["config"]).mujoco[k] for k in keys} for r in rows}
    spec_cfg = load_config(spec.base, list(spec.overrides)).mujoco
    return {
        "rows": rows,
        "choice": choice,
        "elapsed_s": elapsed,
        "workers": workers,
        "quick": quick,
        "configs": configs,
        "spec": {k: spec_cfg[k] for k in keys} | {"base_kv": load_config(spec.base).mujoco["kv"]},
        "versions": {
            "mujoco": mujoco.__version__,
            "numpy": np.__version__,
            "python": platform.python_version(),
        },
        "machine": machine(),
    }


def report(sm: dict) -> str:
    """The section, from its summary (:func:`summary`)."""
    rows, choice, quick, v = sm["rows"], sm["choice"], sm["quick"], sm["versions"]
    L = [
        "## Cheaper physics at equal fidelity (measured)",
        "",
        "Written by `vcc-mj study physics_defaults --write docs/physics.md`"
        + (" (**--quick: a smoke test, not the measurement**)" if quick else "")
        + f": {sum(r['work_s'] for r in rows) / 60:.0f} worker-minutes of simulation on a Dask "
        f"LocalCluster of {sm['workers']} workers (this report written {sm['elapsed_s']:.0f} s "
        "after its start; a --work folder of an earlier call keeps its chunks); MuJoCo "
        f"{v['mujoco']}, numpy {v['numpy']}, Python {v['python']}. "
        "Each setting is one chunk of a `vcc-mj sweep` (its starts in one batch); each run is "
        "compared with the run of the same start at the reference: RK4 at 0.025 ms with the "
        "config's kv and control rate (the scenario's own physics, finely integrated). A setting "
        f"passes where every run keeps the relative momentum drift <= {DRIFT_TOL:g}, ends with "
        f"|theta - theta_ref| <= {THETA_TOL:g} rad and ends with the reference's status. "
        '"wall / sim s" is the measured wall time per simulated second of one run (one worker '
        "core; the machine is shared, so compare within the table).",
        "",
    ]
    for name in dict.fromkeys(r["scenario"] for r in rows):
        sub = [r for r in rows if r["scenario"] == name]
        mj = sm["configs"][sub[0]["config"]]
        L.append(f"### {name}")
        L.append("")
        if name == ROA_LABEL:
            L.append(
                f"A sample of the sweep `specs/{ROA_SPEC}.yaml`: every {ROA_EVERY}th start of "
                f"each axis of its grid from the {ROA_FIRST + 1}th, with its overrides other than "
                f"the physics ({', '.join(sub[0]['overrides']) or 'none'})."
            )
            L.append("")
        L.append(
            f"{sub[0]['runs']} start(s) per setting; config {sub[0]['config']}: "
            f"{mj['integrator']}, "
            f"{mj['timestep']:g} s, kv {mj['kv']:g}, "
            f"{mj['control_rate']:g} Hz; runs of T = {sub[0]['T']:g} s."
        )
        L.append("")
        L.append(
            "| integrator | timestep [ms] | kv | control rate [Hz] | statuses | "
            "max relative drift | max abs(theta - theta_ref) [rad] | wall / sim s | passes |"
        )
        L.append("|---|---|---|---|---|---|---|---|---|")
        for r in sorted(
            sub, key=lambda r: (r["integrator"], r["kv"], -r["control_rate"], r["timestep"])
        ):
            L.append(
                f"| {r['integrator']} | {r['timestep'] * 1e3:g} | {r['kv']:g} | "
                f"{r['control_rate']:g} | {', '.join(r['statuses'])} | {_fmt(r['drift'])} | "
                f"{_fmt(r['dtheta'])} | {r['wall_per_sim_s']:.3g} | "
                f"{'**yes**' if r['passes'] else 'no'} |"
            )
        L.append("")
    L.append("Cheapest passing timestep per scenario (config's integrator, kv and rate):")
    L.append("")
    L.append("| scenario | cheapest passing timestep [ms] | first-order integrators: least drift |")
    L.append("|---|---|---|")
    for name in dict.fromkeys(r["scenario"] for r in rows):
        mj = sm["configs"][next(r["config"] for r in rows if r["scenario"] == name)]
        ok = [
            r["timestep"]
            for r in rows
            if r["scenario"] == name
            and r["passes"]
            and r["integrator"] == "RK4"
            and r["kv_factor"] == 1.0
            and r["control_rate"] == mj["control_rate"]
        ]
        first = [
            r["drift"]
            for r in rows
            if r["scenario"] == name and r["integrator"] != "RK4" and not math.isnan(r["drift"])
        ]
        L.append(
            f"| {name} | {max(ok) * 1e3:g} | "
            + (f"{min(first):.1e} (none passes)" if first else "not run")
            + " |"
            if ok
            else f"| {name} | none | - |"
        )
    L.append("")
    if choice is None:
        L.append(f"**No setting of the grid passes on {CHOSEN_ON}.**")
    else:
        own = " (the config's)" if choice["kv_factor"] == 1.0 else ""
        L.append(
            f"**Cheapest setting that passes on {CHOSEN_ON}: {choice['integrator']} at "
            f"{choice['timestep'] * 1e3:g} ms, kv x {choice['kv_factor']:g}{own}, "
            f"control {choice['control_rate']:g} Hz** "
            f"({choice['speedup']:.1f}x fewer force evaluations per simulated second than the "
            f"configs' RK4 at {choice['config_timestep'] * 1e3:g} ms; "
            + (
                "the configs' setting was not measured here"
                if math.isnan(choice["wall_speedup"])
                else f"measured wall time per simulated second {choice['wall_speedup']:.1f}x less"
            )
            + "). RK4 at that timestep on the "
            "other "
            f"bundled scenarios: {choice['others']}."
        )
    L.append("")
    L.append(_closing(choice, sm["spec"]))
    return "\n".join(L)


def _closing(choice: dict | None, spec: dict) -> str:
    """What the choice means for the bundled configs and the sweep specs."""
    keep = (
        "The bundled configs keep RK4 at 0.05 ms (tests/test_baseline.py pins their numbers to "
        "1e-9, and docs/reproduction.md reproduces the paper with them). "
    )
    if choice is not None and choice["speedup"] > 1.0 + 1e-9:
        reach = (
            "So the cheaper step holds for the paper's fixed-Ts scenarios, the sweep's grid and "
            "every other bundled scenario measured (the list above). "
            if choice["others_pass"]
            else "So the cheaper step holds for the paper's fixed-Ts scenarios and the sweep's "
            "grid, not for every config: the per-scenario tables say which configs need a finer "
            "step (stiffer servos, kv 2000, are less stable in RK4). "
        )
        text = (
            reach
            + keep
            + "The cheaper setting is for the sweep specs of the paper scenarios, where 1e-4 rad "
            "in theta and 1e-5 in drift are the fidelity the maps need; a spec on another config "
            "should take that config's row above. "
        )
    else:
        text = (
            "So no setting cheaper than the configs' own passes: on the sweep's grid the fast "
            "starts turn the joints at up to the servos' 100 rad/s, and the servo's stiff mode "
            "(kv / M_eff) must be resolved finely there, while the starts near the paper's pass "
            "at coarser steps. "
            + keep
            + "A coarser step or a softer servo is a different physics on those starts: the "
            "tables give its theta error against the reference, for a user who accepts it. "
        )
    return text + _spec_agrees(choice, spec)


def _spec_agrees(choice: dict | None, mj: dict) -> str:
    """Whether specs/space_roa.yaml runs the setting chosen here (``mj``: its physics, read
    from its overrides, and its base config's kv)."""
    used = (
        f"`specs/space_roa.yaml` runs {mj['integrator']} at {mj['timestep'] * 1e3:g} ms, kv "
        f"{mj['kv']:g} (x {mj['kv'] / mj['base_kv']:g}), {mj['control_rate']:g} Hz"
    )
    if choice is None:
        return used + "."
    same = (
        mj["integrator"] == choice["integrator"]
        and math.isclose(mj["timestep"], choice["timestep"])
        and math.isclose(mj["kv"] / mj["base_kv"], choice["kv_factor"])
        and math.isclose(mj["control_rate"], choice["control_rate"])
    )
    return used + (": the setting chosen above." if same else ": NOT the setting chosen above.")


def main(argv: list[str] | None = None) -> int:
    ap = argument_parser("physics_defaults", __doc__)
    ap.add_argument("--write", type=Path, default=None, help="write the section into this file")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--quick", action="store_true", help="two timesteps, T = 0.6 s: smoke test")
    ap.add_argument("--work", type=Path, default=None, help="keep the sweeps' folders here")
    ap.add_argument(
        "--out",
        type=Path,
        default=None,
        help=f"folder of the section's numbers, {SUMMARY_NAME} (default in a checkout: "
        f"{DEFAULT_OUT})",
    )
    add_page_only(ap)
    args = ap.parse_args(argv)
    numbers = docs_path(args.out, DEFAULT_OUT, "--out") / SUMMARY_NAME

    def page(sm: dict) -> None:
        text = report(sm)
        print(text)
        if args.write:
            write_section(args.write, "physics-defaults", text)
            print(f"wrote {args.write}")

    if args.page_only:
        if not args.write:
            raise ConfigError("--page-only: give the page, --write PAGE")
        page_from_summary(numbers, page)
        return 0
    from dask.distributed import Client, LocalCluster

    t0 = time.perf_counter()
    work = args.work or Path(tempfile.mkdtemp(prefix="physics_defaults-"))
    steps = (2.5e-5, 2e-4) if args.quick else TIMESTEPS
    gr_steps = (2e-4,) if args.quick else GAIN_RATE_STEPS
    rk4_steps = steps if args.quick else TIMESTEPS[:-1]  # 0.5 ms: RK4 unstable at kv 2000
    T = 0.6 if args.quick else None
    cluster = LocalCluster(
        n_workers=args.workers,
        threads_per_worker=1,
        processes=True,
        dashboard_address=None,
        silence_logs=logging.ERROR,
    )
    client = Client(cluster)
    rows: list[dict] = []
    try:
        for name, starts in FULL.items():
            rows += measure_settings(name, starts, INTEGRATORS, steps, gr_steps, client, work, T)
        for name in RK4_ONLY:
            rows += measure(name, {"mujoco.timestep": list(rk4_steps)}, client, work, T)[0]
        for name, sample in GLOBAL_SAMPLE.items():
            grid = {"mujoco.timestep": list(rk4_steps), **sample}
            rows += measure(name, grid, client, work, T or GLOBAL_T)[0]
        # the sweep the setting is for, on a sample of its own grid (RK4 only: the first-order
        # integrators fail on the paper scenarios already)
        roa_base, sample, extra = roa_sample()
        if args.quick:
            sample = {k: v[:2] for k, v in sample.items()}
        rows += measure_settings(
            roa_base,
            sample,
            ("RK4",),
            steps,
            gr_steps,
            client,
            work,
            T,
            overrides=extra,
            label=ROA_LABEL,
        )
    finally:
        client.close()
        cluster.close()
    best, passing, cand = choose(rows)
    choice = None
    if best is not None:
        work_per_s = STAGES[best[0]] / best[1]  # force evaluations per simulated second
        cfg_steps = load_config("space_robot").mujoco["timestep"]
        base = ("RK4", cfg_steps, 1.0, 1000.0)
        base_cost = sum(r["wall_per_sim_s"] for r in cand.get(base, [])) or math.nan
        others, others_pass = [], True
        for name in (*RK4_ONLY, *GLOBAL_SAMPLE):
            r = next((r for r in rows if r["scenario"] == name and r["timestep"] == best[1]), None)
            if r is not None:
                what = (
                    f"drift {_fmt(r['drift'])}, theta {_fmt(r['dtheta'])} rad"
                    if r["completed"]
                    else ", ".join(r["statuses"])
                )
                others.append(f"{name} {what} ({'passes' if r['passes'] else 'fails'})")
                others_pass = others_pass and r["passes"]
        choice = {
            "integrator": best[0],
            "timestep": best[1],
            "kv_factor": best[2],
            "control_rate": best[3],
            "speedup": (STAGES["RK4"] / cfg_steps) / work_per_s,
            "wall_speedup": base_cost / sum(r["wall_per_sim_s"] for r in passing[best]),
            "config_timestep": cfg_steps,
            "others": "; ".join(others) or "not measured",
            "others_pass": bool(others) and others_pass,
        }
    sm = summary(rows, choice, time.perf_counter() - t0, args.workers, args.quick)
    page_from_summary(numbers, page, sm)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
