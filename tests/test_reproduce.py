"""`vcc-mj reproduce` writes a report whose numbers are the ones of its own runs."""

from __future__ import annotations

import json

import pytest

from vcc_mj.reproduce import reproduce


@pytest.fixture(scope="module")
def reduced_reproduction(tmp_path_factory):
    out = tmp_path_factory.mktemp("repro")
    code = reproduce(out, models=("reduced",), video=False, report=out / "report.md")
    return code, out


def test_reproduce_writes_report_figures_and_summary(reduced_reproduction):
    code, out = reduced_reproduction
    assert code == 0
    for fig in (
        "fig1_chained_form",
        "fig3_hopping_robot",
        "fig5_singular_curves",
        "fig6_space_robot",
        "fig7_space_trajectory",
    ):
        assert (out / "figures" / f"{fig}.png").stat().st_size > 10_000
    text = (out / "report.md").read_text()
    assert text.startswith("# Reproduction report")
    summary = json.loads((out / "summary.json").read_text())
    # every run's theta error in the report is the one in that run's metrics.json
    for name, by_model in summary["runs"].items():
        for model, m in by_model.items():
            on_disk = json.loads((out / name / model / "metrics.json").read_text())
            assert on_disk["theta_error"] == m["theta_error"]
            assert f"| {name} | {model} | ok | {m['theta_error']:.3e} |" in text


def test_report_states_the_verdicts_the_numbers_support(reduced_reproduction):
    _, out = reduced_reproduction
    claims = {c["topic"]: c for c in json.loads((out / "summary.json").read_text())["claims"]}
    hop = claims["Hopping robot, Fig. 3: convergence with Ts = 0.2 s, λ1 = 1"]
    assert hop["verdict"] == "no" and "0.354 rad" in hop["measured"]
    assert claims["Space robot, Fig. 5: start between the singular curves"]["verdict"] == "yes"
    # the markdown table survives the |x| notation inside its cells
    rows = [r for r in (out / "report.md").read_text().splitlines() if r.startswith("| 1 |")]
    assert rows and rows[0].replace("\\|", "").count("|") == 6
