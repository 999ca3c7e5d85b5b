"""`vcc-mj reproduce`: every verdict is computed from measured numbers against a stated criterion.

The pure part (measurements -> claims -> verdicts) is tested on fabricated measurements: moving
one measured number across a criterion must move the verdict. The end-to-end test runs the
reduced-model reproduction once and checks that the report is exactly the claims of the numbers
its own runs measured.
"""

from __future__ import annotations

import contextlib
import copy
import dataclasses
import io
import json
import math
import signal

import pytest

from vcc_mj.cli import EXIT_INTERRUPTED, EXIT_USAGE, main
from vcc_mj.reproduce import (
    CLAIM_BUILDERS,
    Check,
    Claim,
    Criterion,
    Verdict,
    claims_from_measurements,
    claims_table,
    reproduce,
    verdict_of,
)

YES, PARTLY, NO = Verdict.YES, Verdict.PARTLY, Verdict.NO

#: Fabricated measurements shaped like measure()'s, with numbers near the paper runs' ones.
MEASURED = {
    "chained_settling": {
        "T": 5.0,
        "Ts": 2.0,
        "final_error": {"q1": 1.4e-7, "q2": -6.1e-7, "q3": 1.5e-3},
        "F_error_at_Ts": 9.1e-5,
        "H_at_Ts": -5.0e-3,
        "late_Ts": 5.0,
        "late_max_final_error": 1.9e-7,
    },
    "chained_p1": {
        "lambda1": 3.0,
        "lambda2": 5.0,
        "Ts": 2.0,
        "u1_at_0": 5.0,
        "u1_at_Ts": 0.0916,
        "eq28_max_rel_dev": 8.9e-10,
        "swapped_lambda1": 5.0,
        "swapped_lambda2": 3.0,
        "swapped_duration": 3.0,
        "swapped_u1_start": 3.0,
        "swapped_u1_end": 1210.0,
    },
    "hopping_eq43": {
        "l_probe": 0.5,
        "h2_at_probe": 17.72,
        "h2_printed_at_probe": 21.71,
        "D_rel_dev_l0": 7.4e-15,
        "D_rel_dev_probe": 0.424,
    },
    "hopping_eq47": {
        "h1_l0": 24.05,
        "h2_l0": 15.41,
        "margin_t0": -0.208,
        "margin_min_signed": 0.208,
        "margin_min_abs": 0.208,
    },
    "hopping_fig3": {
        "T": 8.0,
        "Ts": 0.2,
        "lambda1": 1.0,
        "final_error": {"l": 3.5e-4, "psi": 6.6e-14, "theta": 0.354},
        "body_angle": "theta",
        "H_at_Ts": 0.857,
        "F_drift_stage2": 0.307,
        "long_Ts": 6.0,
        "long_lambda1": 2.0,
        "long_theta_error": 4.9e-6,
    },
    "hopping_reading": {
        "literal_l_r": math.pi / 2,
        "reordered_l_r": 0.0,
        "literal_u2_0": -72.8,
        "literal_peak_u2": 104.0,
        "literal_theta_error": 1.97,
        "reordered_u2_0": 2.35,
    },
    "space_fig6": {
        "T": 4.0,
        "Ts": 0.5,
        "final_error": {"psi1": -3.9e-6, "psi2": 1.4e-9, "theta": -3.8e-3},
        "body_angle": "theta",
        "peak_u2": 65.7,
        "H_at_Ts": -0.14,
        "F_drift_stage2": 3.2e-3,
    },
    "space_fig5": {
        "D_q0": 5.31,
        "D_near_target": 3.8e-3,
        "margin_t0": -0.0197,
        "margin_min_signed": 0.0197,
        "margin_min_abs": 0.0197,
    },
    "mujoco:space_robot": {
        "scenario": "space_robot",
        "angles": ["psi1", "psi2", "theta"],
        "final_error_reduced": {"psi1": -3.86e-6, "psi2": 1.4e-9, "theta": -3.79e-3},
        "final_error_mujoco": {"psi1": -3.76e-6, "psi2": -1.3e-9, "theta": -3.31e-3},
        "theta_error_reduced": 3.79e-3,
        "theta_error_mujoco": 3.31e-3,
        "relative_momentum_drift": 1.8e-9,
        "com_drift": 9.1e-8,
        "integrator": "RK4",
        "timestep": 5e-5,
        "kv": 500.0,
        "control_rate": 1000.0,
    },
}

#: (claim, measurement path, new value, verdict before, verdict after): each moves one measured
#: number across one criterion of the claim
FLIPS = [
    ("chained_settling", ("final_error", "q3"), 5e-5, PARTLY, YES),
    ("chained_settling", ("F_error_at_Ts",), -2e-4, PARTLY, NO),
    ("chained_p1", ("eq28_max_rel_dev",), 1e-3, YES, PARTLY),
    ("chained_p1", ("u1_at_Ts",), 6.0, YES, PARTLY),  # |u1| grows although lambda2 > lambda1
    ("chained_p1", ("swapped_u1_end",), 1.0, YES, PARTLY),  # decays although lambda2 < lambda1
    ("hopping_eq43", ("D_rel_dev_probe",), 1e-12, PARTLY, YES),
    ("hopping_eq43", ("D_rel_dev_l0",), 1e-3, PARTLY, NO),
    ("hopping_eq47", ("h2_l0",), 30.0, YES, PARTLY),
    ("hopping_eq47", ("margin_min_signed",), -1e-3, YES, PARTLY),
    ("hopping_fig3", ("final_error", "l"), 5e-5, NO, PARTLY),
    ("hopping_fig3", ("final_error", "theta"), -5e-5, NO, PARTLY),
    ("hopping_reading", ("literal_l_r",), 0.0, PARTLY, YES),
    ("hopping_reading", ("reordered_l_r",), 0.5, PARTLY, NO),
    ("space_fig6", ("final_error", "theta"), -5e-5, PARTLY, YES),
    ("space_fig6", ("final_error", "psi1"), 2e-4, PARTLY, NO),
    ("space_fig5", ("D_near_target",), -3.8e-3, YES, PARTLY),
    ("space_fig5", ("margin_min_signed",), -1e-3, YES, PARTLY),
    ("mujoco:space_robot", ("final_error_mujoco", "theta"), -6e-3, YES, PARTLY),
    ("mujoco:space_robot", ("relative_momentum_drift",), 1e-4, YES, PARTLY),
    ("mujoco:space_robot", ("relative_momentum_drift",), "nan", YES, PARTLY),  # unmeasured
]


def _claim(measurements: dict, key: str) -> Claim:
    (claim,) = [c for c in claims_from_measurements(measurements) if c.key == key]
    return claim


def _perturbed(key: str, path: tuple[str, ...], value) -> dict:
    m = copy.deepcopy(MEASURED)
    d = m[key]
    for p in path[:-1]:
        d = d[p]
    d[path[-1]] = value
    return m


# ---------------------------------------------------------------------------------------------
def test_verdict_rule():
    ok, bad = Check(Criterion("x", "<", 1.0), 0.5), Check(Criterion("x", "<", 1.0), 2.0)
    assert verdict_of([ok, ok]) is YES
    assert verdict_of([ok, bad]) is verdict_of([bad, ok]) is PARTLY
    assert verdict_of([bad]) is verdict_of([bad, bad]) is NO
    with pytest.raises(ValueError, match="at least one criterion"):
        verdict_of([])


@pytest.mark.parametrize(
    ("op", "value", "holds"),
    [("<", 0.999, True), ("<", 1.0, False), ("<=", 1.0, True), ("<=", 1.001, False)]
    + [(">", 1.001, True), (">", 1.0, False), (">=", 1.0, True), (">=", 0.999, False)]
    + [(op, math.nan, False) for op in ("<", "<=", ">", ">=")],
)
def test_criterion_compares_the_value_with_its_bound(op, value, holds):
    assert Criterion("x", op, 1.0).holds(value) is holds


def test_criterion_refuses_an_unknown_comparison():
    with pytest.raises(ValueError, match="op must be"):
        Criterion("x", "==", 1.0)


def test_a_claim_has_no_verdict_to_write_by_hand():
    assert "verdict" not in {f.name for f in dataclasses.fields(Claim)}
    for c in claims_from_measurements(MEASURED):
        assert c.checks, c.key
        assert c.verdict is verdict_of(c.checks)


def test_every_claim_kind_is_built_from_measurements():
    keys = [c.key for c in claims_from_measurements(MEASURED)]
    assert keys == [*CLAIM_BUILDERS, "mujoco:space_robot"]
    with pytest.raises(KeyError, match="no known claim"):
        claims_from_measurements({**MEASURED, "not_a_claim": {}})


@pytest.mark.parametrize(("key", "path", "value", "before", "after"), FLIPS)
def test_moving_a_measurement_across_its_criterion_moves_the_verdict(
    key, path, value, before, after
):
    claim = _claim(MEASURED, key)
    moved = _claim(_perturbed(key, path, value), key)
    assert claim.verdict is before
    assert moved.verdict is after
    # the report row says so, with the criterion that decided it
    row = claims_table([moved])[-1]
    assert row.endswith(f"| **{after.value}** |")
    assert ("✓" in row) == (after is not NO) and ("✗" in row) == (after is not YES)


def test_every_criterion_of_every_claim_is_flipped_by_some_case():
    flipped: dict[str, set[int]] = {}
    for key, path, value, _, _ in FLIPS:
        a, b = _claim(MEASURED, key), _claim(_perturbed(key, path, value), key)
        changed = {
            i for i, (x, y) in enumerate(zip(a.checks, b.checks, strict=True)) if x.holds != y.holds
        }
        assert changed, (key, path)
        flipped.setdefault(key, set()).update(changed)
    for c in claims_from_measurements(MEASURED):
        assert flipped.get(c.key) == set(range(len(c.checks))), c.key


def test_every_criterion_failing_gives_no():
    rank = {NO: 0, PARTLY: 1, YES: 2}
    m = copy.deepcopy(MEASURED)
    for key, path, value, before, after in FLIPS:
        if rank[after] < rank[before]:  # this move makes a criterion fail: make them all
            d = m[key]
            for p in path[:-1]:
                d = d[p]
            d[path[-1]] = value
    assert {c.key: c.verdict for c in claims_from_measurements(m)} == dict.fromkeys(MEASURED, NO)


def test_the_measured_column_shows_the_measured_numbers():
    claim = _claim(MEASURED, "hopping_fig3")
    assert "|θ − θr| = 0.354 rad" in claim.measured
    assert "0.354 < 1e-4 ✗" in claim.criterion_text()
    moved = _claim(_perturbed("hopping_fig3", ("final_error", "theta"), 0.123), "hopping_fig3")
    assert "|θ − θr| = 0.123 rad" in moved.measured
    assert "0.123 < 1e-4 ✗" in moved.criterion_text()


# ---------------------------------------------------------------------------------------------
TRACKED_REPORT = "tracked report: must not change unless --update-docs is given\n"


@pytest.fixture(scope="module")
def reduced_reproduction(tmp_path_factory):
    """A reduced reproduction run from inside a (fake) checkout, without --update-docs."""
    checkout = tmp_path_factory.mktemp("checkout")
    (checkout / "pyproject.toml").write_text('[project]\nname = "vcc-mj"\n')
    (checkout / "docs").mkdir()
    (checkout / "docs" / "reproduction.md").write_text(TRACKED_REPORT)
    out = tmp_path_factory.mktemp("repro")
    printed = io.StringIO()
    with pytest.MonkeyPatch.context() as mp, contextlib.redirect_stdout(printed):
        mp.chdir(checkout)
        code = reproduce(out, models=("reduced",), video=False, run_figures=False)
    assert (checkout / "docs" / "reproduction.md").read_text() == TRACKED_REPORT
    assert not (checkout / "docs" / "img").exists()
    # the "report:" line names the file it wrote, and only that
    assert f"report: {out / 'reproduction.md'} (" in printed.getvalue()
    chained = [r for r in printed.getvalue().splitlines() if r.startswith("chained_form ")]
    assert chained and "θ" not in chained[0] and "|q3 − q3r| = " in chained[0]
    summary = json.loads((out / "summary.json").read_text())
    return code, out, summary, (out / "reproduction.md").read_text()


def _metrics(out, name: str) -> dict:
    return json.loads((out / name / "reduced" / "metrics.json").read_text())


def test_reproduce_writes_report_figures_and_summary(reduced_reproduction):
    code, out, summary, text = reduced_reproduction
    assert code == 0
    for fig in (
        "fig1_chained_form",
        "fig3_hopping_robot",
        "fig5_singular_curves",
        "fig6_space_robot",
        "fig7_space_trajectory",
    ):
        assert (out / "figures" / f"{fig}.png").stat().st_size > 10_000
    assert text.startswith("# Reproduction report")
    # every run's theta error in the report is the one in that run's metrics.json
    for name, by_model in summary["runs"].items():
        for model, m in by_model.items():
            on_disk = json.loads((out / name / model / "metrics.json").read_text())
            assert on_disk["theta_error"] == m["theta_error"]
            assert on_disk["status"] == m["status"] == "not_converged"  # the paper's fixed Ts
            row = next(r for r in text.splitlines() if r.startswith(f"| {name} | {model} |"))
            assert f"| {m['status']} |" in row and f"= {m['theta_error']:.2e}" in row
            if name == "chained_form":  # the chained form has no theta: its body coordinate is q3
                assert "θ" not in row and "q3 − q3r" in row


def test_report_is_the_claims_of_its_own_measurements(reduced_reproduction):
    _, _, summary, text = reduced_reproduction
    claims = claims_from_measurements(summary["measurements"])
    assert [c.key for c in claims] == list(CLAIM_BUILDERS)  # no MuJoCo runs, no MuJoCo claims
    for line in claims_table(claims):
        assert line in text
    for c, written in zip(claims, summary["claims"], strict=True):
        assert written["verdict"] == c.verdict.value
        assert [d["value"] for d in written["criteria"]] == [k.value for k in c.checks]
    # the markdown table survives the |x| notation inside its cells: 6 columns
    rows = [r for r in text.splitlines() if r.startswith("| 1 |")]
    assert rows and rows[0].replace("\\|", "").count("|") == 7


def test_measurements_are_the_numbers_of_the_runs(reduced_reproduction):
    _, out, summary, text = reduced_reproduction
    m = summary["measurements"]
    for key, name in (
        ("chained_settling", "chained_form"),
        ("hopping_fig3", "hopping_robot"),
        ("space_fig6", "space_robot"),
    ):
        run = _metrics(out, name)
        assert m[key]["final_error"] == run["final_error"], key
        assert m[key]["T"] == run["final_time"]
        assert m[key]["Ts"] == run["switch_time"]
    literal = _metrics(out, "hopping_robot_literal")
    assert m["hopping_reading"]["literal_theta_error"] == literal["theta_error"]
    assert m["hopping_reading"]["literal_peak_u2"] == literal["peak_input"]["psi_dot"]
    assert m["hopping_reading"]["literal_l_r"] == literal["target_state"]["l"]
    assert m["space_fig6"]["peak_u2"] == _metrics(out, "space_robot")["peak_input"]["psi2_dot"]
    # and the report prints them
    theta = abs(_metrics(out, "hopping_robot")["final_error"]["theta"])
    assert f"\\|θ − θr\\| = {theta:.3f} rad" in text


def test_report_states_its_own_wall_time_and_machine(reduced_reproduction):
    _, _, summary, text = reduced_reproduction
    assert summary["complete"] is True and summary["wall_time_s"] > 0
    assert f"in {summary['wall_time_s']:.0f} s of wall time on " in text
    assert "CPUs" in text and "MuJoCo" in text


# ---- options checked before anything runs ---------------------------------------------------
def _user_error(capsys, argv) -> str:
    assert main(argv) == EXIT_USAGE
    err = capsys.readouterr().err
    assert err.startswith("vcc-mj: error: ") and err.count("\n") == 1, err
    assert "Traceback" not in err
    return err


@pytest.mark.parametrize("models", ["foo", "reduced,foo", "mujoco", ","])
def test_unknown_or_insufficient_models_are_refused_before_anything_runs(models, tmp_path, capsys):
    out = tmp_path / "r"
    err = _user_error(capsys, ["reproduce", "--out", str(out), "--models", models, "--no-video"])
    assert "--models" in err and "reduced" in err and "mujoco" in err
    assert not out.exists()  # no empty folder left behind


def test_a_non_empty_out_is_refused_without_force(tmp_path, capsys):
    out = tmp_path / "r"
    out.mkdir()
    (out / "mine.txt").write_text("keep")
    err = _user_error(capsys, ["reproduce", "--out", str(out), "--models", "reduced"])
    assert "not empty" in err and "--force" in err and "mine.txt" in err
    assert sorted(p.name for p in out.iterdir()) == ["mine.txt"]


def test_update_docs_outside_a_checkout_is_refused(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    err = _user_error(capsys, ["reproduce", "--out", "r", "--models", "reduced", "--update-docs"])
    assert "--update-docs" in err and "checkout" in err
    assert not (tmp_path / "r").exists()


def test_sigterm_stops_the_whole_reproduction_and_judges_nothing(tmp_path, capsys, monkeypatch):
    """SIGTERM in the second scenario's run: no later run starts, no claim of an unfinished
    measurement is "no", the partial report says it is incomplete, exit 130."""
    import vcc_mj.runner as runner

    real_run, started = runner.run, []

    def run(cfg, model, out, **kwargs):
        started.append(cfg.scenario)

        def progress(t: float) -> None:  # the signal arrives at a known simulated time
            if cfg.scenario == "hopping_robot" and t >= 1.0:
                signal.raise_signal(signal.SIGTERM)

        return real_run(cfg, model, out, **{**kwargs, "figures": False, "progress": progress})

    monkeypatch.setattr(runner, "run", run)
    out = tmp_path / "r"
    assert main(["reproduce", "--out", str(out), "--models", "reduced"]) == EXIT_INTERRUPTED
    assert started == ["chained_form", "hopping_robot"]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["complete"] is False and "SIGTERM" in summary["interrupted"]
    assert summary["runs"]["hopping_robot"]["reduced"]["status"] == "interrupted"
    verdicts = {c["key"]: c["verdict"] for c in summary["claims"]}
    assert list(verdicts) == list(CLAIM_BUILDERS)
    assert set(verdicts.values()) == {"interrupted"}
    text = (out / "reproduction.md").read_text()
    assert "Incomplete" in text and "| **no** |" not in text
    assert "incomplete" in capsys.readouterr().out
