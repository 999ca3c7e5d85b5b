"""Behaviour pinned across refactors: every bundled scenario, reduced and MuJoCo, and five
batches give the numbers recorded in tests/data/baseline_metrics.json.

The numbers were recorded on another machine, so each is compared at the tolerance of its kind
(tests/pins.py, docs/testing.md): above what rounding moves, below what a change of behaviour
moves. Two slow tests hold the policy to that on the machine they run on: a start perturbed by
+-1e-13 still passes every comparison and moves no quantity by a tenth of its bound, and lambda1
changed by 1e-5 relative breaks at least one pin of every scenario.

A deliberate change of behaviour re-records only the entries it changes (``record_baseline.py
--rerecord``); their earlier values stay under ``superseded`` with the overrides that restore the
old behaviour (the plain velocity servo, say), and the slow tests hold the current code to them.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from conftest import bundled_run
from pins import BATCH_KINDS, RUN_KINDS, Comparison, Kind, coordinate_kind

from vcc_mj.config import load_config

BASELINE = json.loads((Path(__file__).parent / "data" / "baseline_metrics.json").read_text())
#: the two runs of 15-20 s each are shared with tests/test_adaptive_schedule.py
RUNS = sorted(BASELINE["runs"])
#: relative size of the start perturbation that stands in for another machine's rounding
ULPS = 1e-13
#: a perturbed start must move every pinned quantity by less than this share of its bound
ROUNDING_SHARE = 0.1
#: a change of behaviour every scenario's pins must see: lambda1 changed by this, relatively
BEHAVIOUR_CHANGE = 1e-5
#: a bound is at least this multiple of the change a start ULPS off makes (docs/testing.md)
CONDITIONING = 100


def _expected_status(recorded: str, name: str, q_final: list[float], overrides=()) -> str:
    """What a run recorded as "ok" (not stopped) must now say: converged exactly when its
    recorded final state is within the config's tolerance of the target."""
    if recorded != "ok":
        return recorded
    cfg = load_config(name, list(overrides))
    err = np.asarray(q_final, float) - np.asarray(cfg.qr(), float)
    for j, c in enumerate(cfg.coordinates):
        if c in ("psi", "psi1", "psi2", "theta"):
            err[j] = (err[j] + np.pi) % (2 * np.pi) - np.pi
    tol = cfg.tolerance
    ok = abs(err[-1]) <= tol["theta"] and np.all(np.abs(err[:-1]) <= tol["joints"])
    return "converged" if ok else "not_converged"


#: (overrides, key) of every superseded entry: what the current code must still reproduce
SUPERSEDED = [
    (tuple(s["overrides"]), group, key)
    for s in BASELINE.get("superseded", [])
    for group in ("runs", "batches")
    for key in s[group]
]


def _superseded(overrides: tuple, group: str, key: str) -> dict:
    for s in BASELINE["superseded"]:
        if tuple(s["overrides"]) == overrides and key in s[group]:
            return s[group][key]
    raise KeyError(key)


def _control_period(name: str, model: str, overrides=()) -> float | None:
    """A MuJoCo run decides its switches at control instants: its times may move by one."""
    if model != "mujoco":
        return None
    return 1.0 / float(load_config(name, list(overrides)).mujoco["control_rate"])


def _perturbed(name: str, sign: int, overrides=()) -> list[str]:
    """Overrides that move every initial coordinate by ``sign`` ULPS (relative, 1 at least)."""
    cfg = load_config(name, list(overrides))
    q0 = cfg.q0()
    return [
        f"initial.{c}={float(q + sign * ULPS * max(abs(q), 1.0))!r}"
        for c, q in zip(cfg.coordinates, q0, strict=True)
    ]


# -- single runs ---------------------------------------------------------------------------


def _run_comparison(ref: dict, res, period: float | None) -> Comparison:
    """Every pinned number of a run against ``ref`` (the recorded entry or another run's)."""
    m = res.metrics()
    cmp = Comparison([])
    for c, v in ref["final_state"].items():
        cmp.add(f"final_state.{c}", coordinate_kind(c), m["final_state"][c], v)
    for c, v in ref["peak_input"].items():
        cmp.add(f"peak_input.{c}", Kind.RATE, m["peak_input"][c], v)
    cmp.add("n_samples", Kind.COUNT, len(res.t), ref["n_samples"])
    cmp.add("switch_times.count", Kind.COUNT, len(m["switch_times"]), len(ref["switch_times"]))
    if len(m["switch_times"]) == len(ref["switch_times"]):
        cmp.add("switch_times", Kind.TIME, m["switch_times"], ref["switch_times"], period)
    for k, v in ref.items():
        if k in RUN_KINDS and isinstance(v, float | int) and not isinstance(v, bool):
            if k != "n_samples":
                cmp.add(k, RUN_KINDS[k], float(m[k]), float(v), period)
    return cmp


def _check_run(
    name: str, model: str, ref: dict, res, overrides: tuple = (), bounds: Comparison | None = None
) -> Comparison:
    m = res.metrics()
    q_final = [ref["final_state"][c] for c in res.coordinates]
    assert m["status"] == _expected_status(ref["status"], name, q_final, overrides)
    if ref["status"] != "ok":
        assert m["reason"] == ref["reason"]
    cmp = _run_comparison(ref, res, _control_period(name, model, overrides))
    cmp = cmp if bounds is None else bounds
    assert not cmp.failures(), cmp.failures()
    return cmp


def _as_ref(res) -> dict:
    """A run's own numbers in the recorded entry's form (to compare two runs here)."""
    m = res.metrics()
    ref = {k: m[k] for k in RUN_KINDS if isinstance(m.get(k), float | int) and k in m}
    ref.update(
        final_state=m["final_state"],
        peak_input=m["peak_input"],
        switch_times=m["switch_times"],
        n_samples=len(res.t),
        status=m["status"],
        reason=m["reason"],
    )
    return ref


@pytest.mark.parametrize("key", RUNS)
def test_bundled_scenarios_give_their_recorded_metrics(key: str) -> None:
    name, model = key.split("/")
    _check_run(name, model, BASELINE["runs"][key], bundled_run(name, model))


@pytest.mark.slow
@pytest.mark.parametrize("sign", [1, -1])
@pytest.mark.parametrize("key", RUNS)
def test_a_run_from_a_start_a_few_ulps_off_passes_its_pin(key: str, sign: int) -> None:
    """Rounding stands in as a start moved by 1e-13: the pin still holds, and no quantity moves
    by a tenth of its bound against the unperturbed run of this machine."""
    from vcc_mj.runner import simulate

    name, model = key.split("/")
    res = simulate(load_config(name, _perturbed(name, sign)), model)
    _check_run(name, model, BASELINE["runs"][key], res)
    moved = _run_comparison(_as_ref(bundled_run(name, model)), res, _control_period(name, model))
    assert not moved.failures(ROUNDING_SHARE), moved.failures(ROUNDING_SHARE)
    assert res.metrics()["status"] == bundled_run(name, model).metrics()["status"]


@pytest.mark.slow
@pytest.mark.parametrize("key", RUNS)
def test_a_change_of_behaviour_breaks_the_pin(key: str) -> None:
    """The tolerances are not so wide that a real change passes: lambda1 changed by 1e-5
    relative moves at least one pinned quantity beyond its bound. (lambda1 sets the decay of H,
    hence peak inputs and switch times; the converged schedules' final states are set by their
    tolerances H_tol and F_tol, and their pins move by < 1e-3 of a bound under lambda2, lambda3
    or J changed by 1e-5.)"""
    from vcc_mj.runner import simulate

    name, model = key.split("/")
    lam1 = float(load_config(name).gains["lambda1"])
    over = [f"gains.lambda1={lam1 * (1 + BEHAVIOUR_CHANGE)!r}"]
    res = simulate(load_config(name, over), model)
    cmp = _run_comparison(BASELINE["runs"][key], res, _control_period(name, model))
    assert cmp.failures(), f"{key}: lambda1 x (1 + 1e-5) stays within every bound"


@pytest.mark.slow
@pytest.mark.parametrize(("overrides", "group", "key"), SUPERSEDED)
def test_superseded_entries_are_what_their_overrides_give(overrides, group, key) -> None:
    """Behaviour changed on purpose (a config's default servo) is still the old behaviour under
    the overrides that undo the change: the change is the only difference.

    The old behaviour is the plain velocity servo, on which a converged schedule can be
    ill-conditioned: a start moved by 1e-13 moves the hopping robot's fourth cycle by a control
    instant or more (its switch by 0.13 s, theta by 6.5e-8 rad), and the space robot's momentum
    maximum of 1.8e-9 by 2 %. The policy's rule -- a bound at least 100 x the change such a start
    makes -- is applied to each quantity with the change measured here, from both sides."""
    ref = _superseded(overrides, group, key)
    if group == "batches":
        q0 = np.asarray(ref["q0"], float)
        nominal = _batch(key, q0, overrides)
        spread = [
            _batch_comparison(
                key,
                _batch_as_ref(nominal, ref),
                _batch(key, q0 + sign * ULPS * np.maximum(np.abs(q0), 1.0), overrides),
                overrides,
            )
            for sign in (1, -1)
        ]
        cmp = _batch_comparison(key, ref, nominal, overrides)
        # recorded when a batch took its momentum maximum apart from the single run's: for the
        # paper's start, reached within the first 0.6 s, the entries give 1.8458e-9 for the
        # batch and 1.8056e-9 for the single run; a batch now measures as the single run does
        # (1.8056e-9 both), and the single-run entries hold that number
        cmp.rows = [r for r in cmp.rows if not r[0].startswith("relative_momentum_drift")]
        _check_batch(key, ref, overrides, res=nominal, bounds=_conditioned(cmp, spread))
        return
    from vcc_mj.runner import simulate

    name, model = key.split("/")
    period = _control_period(name, model, overrides)
    nominal = simulate(load_config(name, list(overrides)), model)
    spread = [
        _run_comparison(
            _as_ref(nominal),
            simulate(load_config(name, [*overrides, *_perturbed(name, sign, overrides)]), model),
            period,
        )
        for sign in (1, -1)
    ]
    cmp = _run_comparison(ref, nominal, period)
    _check_run(name, model, ref, nominal, overrides, bounds=_conditioned(cmp, spread))


def _conditioned(cmp: Comparison, spreads: list[Comparison]) -> Comparison:
    """``cmp`` with each bound raised to CONDITIONING x the largest change of that quantity
    among ``spreads`` (runs from starts ULPS off against the unperturbed one)."""
    moved: dict[str, float] = {}
    for sp in spreads:
        for what, x, y, _ in sp.rows:
            moved[what] = max(moved.get(what, 0.0), abs(x - y))
    return Comparison(
        [(w, x, y, max(b, CONDITIONING * moved.get(w, 0.0))) for w, x, y, b in cmp.rows]
    )


# -- batches -------------------------------------------------------------------------------


def _batch(key: str, q0, extra: tuple = ()):
    from vcc_mj.simulation import simulate_batch_mujoco, simulate_batch_reduced

    name, model, overrides = key.split("/")
    cfg = load_config(name, (overrides.split() if overrides else []) + list(extra))
    sim = simulate_batch_reduced if model == "reduced" else simulate_batch_mujoco
    return sim(cfg, q0=np.asarray(q0, float))


def _batch_comparison(key: str, ref: dict, res, extra: tuple = ()) -> Comparison:
    name, model, overrides = key.split("/")
    over = (overrides.split() if overrides else []) + list(extra)
    period = _control_period(name, model, over)
    coords = load_config(name, over).coordinates
    cmp = Comparison([])
    q_final = np.asarray(ref["q_final"], float)
    for j, c in enumerate(coords):
        cmp.add(f"q_final.{c}", coordinate_kind(c), res.q_final[:, j], q_final[:, j])
    for k, kind in BATCH_KINDS.items():
        if k in ref:
            got = res.extra[k] if k in res.extra else getattr(res, k)
            cmp.add(k, kind, got, ref[k], period)
    return cmp


def _check_batch(
    key: str, ref: dict, extra: tuple = (), res=None, bounds: Comparison | None = None
) -> Comparison:
    res = _batch(key, ref["q0"], extra) if res is None else res
    name, _, overrides = key.split("/")
    over = (overrides.split() if overrides else []) + list(extra)
    # recorded at b3dc78a: "ok" or the reason a run was stopped; re-recorded: status and reason
    for i, recorded in enumerate(ref["status"]):
        if "reason" in ref:
            assert (res.status[i], res.reason_names()[i]) == (recorded, ref["reason"][i])
        elif recorded == "ok":
            assert res.status[i] == _expected_status("ok", name, ref["q_final"][i], over)
        else:
            assert res.status[i] == "failed" and res.reason[i] == recorded
    cmp = _batch_comparison(key, ref, res, extra) if bounds is None else bounds
    assert not cmp.failures(), cmp.failures()
    return cmp


def _batch_as_ref(res, ref: dict) -> dict:
    out = {"q0": ref["q0"], "q_final": res.q_final}
    for k in BATCH_KINDS:
        if k in ref:
            out[k] = res.extra[k] if k in res.extra else getattr(res, k)
    return out


#: batches over 20 s of RK4 at 1 ms take ~15 s: the full set runs with -m slow
FAST_BATCHES = [k for k in BASELINE["batches"] if "converged/reduced" not in k]
SLOW_BATCHES = [k for k in BASELINE["batches"] if k not in FAST_BATCHES]


@pytest.mark.parametrize("key", FAST_BATCHES)
def test_batches_give_their_recorded_results(key: str) -> None:
    _check_batch(key, BASELINE["batches"][key])


@pytest.mark.slow
@pytest.mark.parametrize("key", SLOW_BATCHES)
def test_long_batches_give_their_recorded_results(key: str) -> None:
    _check_batch(key, BASELINE["batches"][key])


@pytest.mark.slow
@pytest.mark.parametrize("key", sorted(BASELINE["batches"]))
def test_a_batch_from_starts_a_few_ulps_off_passes_its_pin(key: str) -> None:
    ref = BASELINE["batches"][key]
    q0 = np.asarray(ref["q0"], float)
    nominal = _batch(key, q0)
    for sign in (1, -1):
        res = _batch(key, q0 + sign * ULPS * np.maximum(np.abs(q0), 1.0))
        _check_batch(key, ref, res=res)
        moved = _batch_comparison(key, _batch_as_ref(nominal, ref), res)
        assert not moved.failures(ROUNDING_SHARE), moved.failures(ROUNDING_SHARE)
        np.testing.assert_array_equal(res.status, nominal.status)
