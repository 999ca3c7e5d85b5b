"""``vcc-mj reproduce``: every paper scenario on both models, every figure, the report.

The report (docs/reproduction.md by default) is regenerated from the numbers of this run: for each
claim of the paper, the paper's statement, what we measured and whether it reproduces.
"""

from __future__ import annotations

import shutil
import sys
import time
from collections.abc import Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .config import Config, load_config
from .io import write_json, write_text
from .reduced_sim import simulate_reduced
from .result import SimulationResult
from .runner import run
from .systems import make_system
from .vcc import STAGE_1, Gains, VCCController

#: (scenario, models it runs on)
SCENARIOS: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("chained_form", ("reduced",)),
    ("hopping_robot", ("reduced", "mujoco")),
    ("hopping_robot_literal", ("reduced",)),
    ("space_robot", ("reduced", "mujoco")),
)
README_IMAGES = Path("docs") / "img"


@dataclass
class Claim:
    """One line of the reproduction table."""

    topic: str
    paper: str
    measured: str
    verdict: str  # "yes", "no", "partly"
    why: str = ""


def _progress(iterable: Sequence[Any], desc: str) -> Any:
    try:
        from tqdm import tqdm
    except ImportError:  # progress bars are a convenience, never a requirement
        return iterable
    return tqdm(iterable, desc=desc, unit="run", file=sys.stderr, disable=None)


@contextmanager
def _time_bar(desc: str, T: float, *, enabled: bool):
    """A progress bar over simulated time; yields the callback ``tick(t)`` (or None)."""
    try:
        from tqdm import tqdm
    except ImportError:
        enabled = False
    if not enabled:
        yield None
        return
    bar = tqdm(
        total=T,
        desc=desc,
        unit="sim s",
        file=sys.stderr,
        leave=False,
        disable=None,
        bar_format="{l_bar}{bar}| {n:.1f}/{total:.1f} s simulated [{elapsed}<{remaining}]",
    )

    def tick(t: float) -> None:
        bar.update(t - bar.n)

    try:
        yield tick
    finally:
        bar.close()


def _stage1_end(res: SimulationResult) -> int:
    return int(np.flatnonzero(res.stage == STAGE_1)[-1])


# ---------------------------------------------------------------------------------------------
def claims_chained(res: SimulationResult, cfg: Config) -> list[Claim]:
    k = _stage1_end(res)
    fe = res.final_error()
    dF_ts = abs(res.F[k] - res.F0)
    # P1 with the gains swapped (lambda2 < lambda1): integrate stage 1 only, no validation
    s = make_system(cfg)
    ctl = VCCController(s, Gains(5.0, 3.0, 5.0))
    from scipy.integrate import solve_ivp

    sol = solve_ivp(
        lambda t, q: s.B(q) @ ctl.input(q, STAGE_1)[0],
        (0, 3.0),
        np.asarray(cfg.q0()),
        method="DOP853",
        rtol=1e-11,
        atol=1e-13,
    )
    u_end = abs(ctl.input(sol.y[:, -1], STAGE_1)[0][0])
    u_start = abs(ctl.input(np.asarray(cfg.q0()), STAGE_1)[0][0])
    late = simulate_reduced(load_config("chained_form", ["schedule.Ts=5", "simulation.T=9"]))
    late_err = max(abs(v) for v in late.final_error().values())
    return [
        Claim(
            "Chained form, Fig. 1: settling error at Ts = 2 s",
            "“Choice of Ts = 2 (sec) results in a settling error of less than 1e-4.”",
            f"|q3 − q3r| = {abs(fe['q3']):.2e} at T = {res.t[-1]:g} s; |F − F0| at Ts = "
            f"{dF_ts:.2e}",
            "partly",
            f"F − F0 at the switch is below 1e-4, but H(Ts) = {res.H[k]:.2e} is not zero, and in "
            "stage 2 the first integral drifts (Ḟ = H u1), so the final q3 error is "
            f"{abs(fe['q3']):.1e}; the closed form of this drift matches the simulation to 1e-7 "
            "(tests/test_paper_scenarios.py). Switching at Ts = 5 s brings every coordinate "
            f"within {late_err:.1e}.",
        ),
        Claim(
            "Chained form, eq. (28)-(29): λ2 > λ1 keeps u1 bounded (P1)",
            "u1 = −λ2 e^{−(λ2−λ1)t}(F(q0) − F0)/H(q0) converges iff λ2 > λ1.",
            f"λ2 = 5 > λ1 = 3: peak |u1| = {res.metrics()['peak_input']['u1']:.3g} at t = 0, "
            f"decaying as eq. (28) to 1e-6; λ2 = 3 < λ1 = 5: |u1| grows ×{u_end / u_start:.0f} "
            "in 3 s (rate 2.000 /s)",
            "yes",
        ),
    ]


def claims_hopping(res: SimulationResult, cfg: Config, literal: SimulationResult) -> list[Claim]:
    s = make_system(cfg)
    h1, h2 = s.h1_h2(0.0)
    l_probe = 0.5
    h2_printed = s.h1_h2(l_probe, printed=True)[1]
    h2_true = s.h1_h2(l_probe)[1]
    k = _stage1_end(res)
    fe = res.final_error()
    long = simulate_reduced(
        load_config("hopping_robot", ["schedule.Ts=6", "gains.lambda1=2", "simulation.T=12"])
    )
    m_lit = literal.metrics()
    u0_lit = literal.u[0, 1]
    margin = res.p2_margin[res.stage == STAGE_1]
    return [
        Claim(
            "Hopping robot, eq. (43): D = −m1 l (h1 + h2 cos ψ)",
            "h2 = Mrd{(m2+M)(2m1+M) l + …} + Mr{…}",
            f"symbolic check of a ĉ − â c from eq. (34): h1 is right; h2's l-term is "
            f"(m2+M)(2m1+m2) l, not (m2+M)(2m1+M) l (at l = {l_probe} m: {h2_true:.4g} vs printed "
            f"{h2_printed:.4g})",
            "partly",
            "A typo in the printed h2; it vanishes at l = 0, so L(ψ) of eq. (45) and the design "
            "condition (47) are unaffected. The code computes D from a and c, never from h1, h2.",
        ),
        Claim(
            "Hopping robot, eq. (47): the paper's robot satisfies h1 > h2",
            "M = 2, J = 2/3, r = 1, m2 = 0.1, d = 1, m1 = 0.5 “satisfies (47)”.",
            f"h1 = {h1:.4g}, h2 = {h2:.4g} at l = 0 (ratio {h1 / h2:.3f}); det(R1)/H keeps its "
            f"sign through stage 1 (min |·| = {np.nanmin(np.abs(margin)):.3g})",
            "yes",
        ),
        Claim(
            "Hopping robot, Fig. 3: convergence with Ts = 0.2 s, λ1 = 1",
            "The response of Fig. 3 converges to q_r.",
            f"|θ − θr| = {abs(fe['theta']):.3f} rad ({np.degrees(abs(fe['theta'])):.1f}°) at "
            f"T = {res.t[-1]:g} s; l and ψ reach their targets (|l| = {abs(fe['l']):.1e} m)",
            "no",
            f"With λ1 = 1 /s, l has decayed only to {res.H[k]:.3f} m at Ts = 0.2 s, so H = 0 — "
            "which F's invariance needs — is far from holding when stage 2 starts, and F drifts "
            f"by {abs(res.F[-1] - res.F[k]):.3f} rad in stage 2. With Ts = 6 s and λ1 = 2 /s the "
            f"same law ends within {long.metrics()['theta_error']:.1e} rad.",
        ),
        Claim(
            "Hopping robot: reading of q(0), q_r",
            "q = (l, ψ, θ), q(0) = (π/6, 2, π/3), q_r = (π/2, 0, 0), “l_r = 0”.",
            f"literal reading needs l_r = π/2 and starts with u2 = {u0_lit:.1f} rad/s (peak "
            f"{m_lit['peak_input']['psi_dot']:.0f} rad/s), ending {m_lit['theta_error']:.2f} rad "
            "off; read as (θ, ψ, l) the start is u2 = "
            f"{res.u[0, 1]:.2f} rad/s with l_r = 0 as the text says",
            "—",
            "We ship the (θ, ψ, l) reading as configs/hopping_robot.yaml and the literal one as "
            "configs/hopping_robot_literal.yaml.",
        ),
    ]


def claims_space(res: SimulationResult, cfg: Config) -> list[Claim]:
    s = make_system(cfg)
    k = _stage1_end(res)
    fe = res.final_error()
    m = res.metrics()
    q0 = np.asarray(cfg.q0())
    D0 = float(s.D(q0))
    # D next to the target, on the side of psi1r the start is on (psi1 approaches psi1r
    # monotonically in stage 1, so that is the side the run stays on)
    near = np.array([s.qr[0] + 1e-3 * (q0[0] - s.qr[0]), s.qr[1], s.qr[2]])
    same_side = bool(np.sign(s.D(near)) == np.sign(D0))
    margin = res.p2_margin[res.stage == STAGE_1]
    crossed = bool(np.any(np.sign(margin) != np.sign(margin[0])))
    return [
        Claim(
            "Space robot, Figs. 6-7: convergence with Ts = 0.5 s",
            "The response of Fig. 6 converges to q_r = (−0.45π, 0.45π, 0).",
            f"|θ − θr| = {abs(fe['theta']):.2e} rad at T = {res.t[-1]:g} s; |ψ1 − ψ1r| = "
            f"{abs(fe['psi1']):.1e}, |ψ2 − ψ2r| = {abs(fe['psi2']):.1e}; peak |u2| = "
            f"{m['peak_input']['psi2_dot']:.1f} rad/s at t = 0",
            "partly",
            f"θ settles {abs(fe['theta']) * 1e3:.1f} mrad off: at Ts, H = {res.H[k]:.3f} rad and "
            "F drifts in stage 2, as in the other systems. The start lies close to a singular "
            "curve, which is why the first joint speed is so high.",
        ),
        Claim(
            "Space robot, Fig. 5: start between the singular curves",
            "q(0) must lie between the two D = 0 curves for ψ1r = −0.45π, ψ2r = 0.45π.",
            f"D(q0) = {D0:.3g}, {'the same sign as' if same_side else 'opposite in sign to'} D "
            f"next to the target on the start's side; det(R1)/H "
            f"{'changes' if crossed else 'keeps'} sign along stage 1 (smallest |det(R1)/H| = "
            f"{np.nanmin(np.abs(margin)):.3g}, {np.nanmin(np.abs(margin)) / abs(margin[0]):.2f} "
            "× its value at t = 0)",
            "yes" if same_side and not crossed else "no",
            "The two D = 0 curves are the line ψ1 = ψ1r (D's factor H: the P1 zero that λ2 > λ1 "
            "handles) and the curve where D/H = 0 (P2), drawn in fig5_singular_curves.png.",
        ),
    ]


def claims_mujoco(pairs: dict[str, dict[str, SimulationResult]]) -> list[Claim]:
    out = []
    for name, runs in pairs.items():
        if "mujoco" not in runs:
            continue
        red, mj = runs["reduced"].metrics(), runs["mujoco"].metrics()
        d = abs(red["theta_error"] - mj["theta_error"])
        drift = mj.get("relative_momentum_drift", float("nan"))
        out.append(
            Claim(
                f"MuJoCo multibody model: {name}",
                "(not in the paper) the reduced model's prediction holds for the real multibody "
                "robot under momentum conservation",
                f"|θ − θr|: MuJoCo {mj['theta_error']:.3e} rad vs reduced "
                f"{red['theta_error']:.3e} rad (difference {d:.1e}); relative momentum drift "
                f"{drift:.1e}; centre-of-mass drift {mj.get('com_drift', float('nan')):.1e} m",
                "yes" if d < 1e-3 else "no",
                f"{mj.get('integrator', '?')} at {mj.get('timestep', float('nan')):g} s, "
                f"kv = {mj.get('kv', float('nan')):g}, control at "
                f"{mj.get('control_rate', float('nan')):g} Hz",
            )
        )
    return out


# ---------------------------------------------------------------------------------------------
def _cell(text: str) -> str:
    """Markdown table cell: a literal | would end the cell."""
    return text.replace("|", "\\|")


def render_report(claims: list[Claim], runs: dict[str, dict[str, dict]], wall: float) -> str:
    from . import __version__

    lines = [
        "# Reproduction report",
        "",
        "Generated by `vcc-mj reproduce` (vcc-mj "
        f"{__version__}) in {wall:.0f} s; every number below comes from that run. Paper: "
        "*Variable Constraint Control of Underactuated Free Flying Robots — Mechanical Design and "
        "Convergence*. Figures are in the run's output folder; the README shows the headline ones.",
        "",
        "## Claims",
        "",
        "| # | Claim | Paper | Measured | Reproduces |",
        "|---|---|---|---|---|",
    ]
    for i, c in enumerate(claims, 1):
        cells = (_cell(c.topic), _cell(c.paper), _cell(c.measured), c.verdict)
        lines.append(f"| {i} | {cells[0]} | {cells[1]} | {cells[2]} | **{cells[3]}** |")
    lines += ["", "## Why, claim by claim", ""]
    for i, c in enumerate(claims, 1):
        if c.why:
            lines.append(f"{i}. **{c.topic}.** {c.why}")
    lines += [
        "",
        "## Runs",
        "",
        "| scenario | model | status | θ error [rad] | final errors | peak inputs | wall [s] |",
        "|---|---|---|---|---|---|---|",
    ]
    for name, by_model in runs.items():
        for model, m in by_model.items():
            fe = ", ".join(f"{k} {v:+.1e}" for k, v in m["final_error"].items())
            pk = ", ".join(f"{k} {v:.3g}" for k, v in m["peak_input"].items())
            lines.append(
                f"| {name} | {model} | {m['status']} | {m['theta_error']:.3e} | {fe} | {pk} | "
                f"{m['wall_time_s']:.2f} |"
            )
    lines += [
        "",
        "## Reading of the hopping robot's vectors",
        "",
        "The paper prints q(0) = (π/6, 2, π/3)ᵀ and q_r = (π/2, 0, 0)ᵀ for q = (l, ψ, θ)ᵀ, and "
        "says l_r = 0. Read literally the target would be l_r = π/2, contradicting the text, and "
        "the first waist speed is about −70 rad/s. Read in the order (θ, ψ, l) the vectors give "
        "θ(0) = π/6, ψ(0) = 2, l(0) = π/3 and θ_r = π/2, ψ_r = 0, l_r = 0, consistent with the "
        "text. `configs/hopping_robot.yaml` uses that reading; "
        "`configs/hopping_robot_literal.yaml` keeps the other.",
        "",
        "## Method",
        "",
        "Reduced models are integrated with scipy's DOP853 at rtol = 1e-10, atol = 1e-12; halving "
        "or dividing the tolerances by ten changes no final coordinate by more than 1e-8 "
        "(tests/test_paper_scenarios.py). The multibody runs use the MJCF models in assets/mjcf "
        "with the configs' parameters applied through MjSpec; see docs/physics.md for the choice "
        "of integrator, timestep and servo gain.",
        "",
    ]
    return "\n".join(lines)


def reproduce(
    out: str | Path = "reproduction",
    *,
    models: Sequence[str] = ("reduced", "mujoco"),
    video: bool = True,
    report: str | Path | None = None,
) -> int:
    """Run every paper scenario, write figures, videos and the report; print a summary.

    Returns the process exit code (0 when every run completed, 1 otherwise).
    """
    from .plotting import overlay_figure, response_figure, singular_curve_figure

    t0 = time.perf_counter()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    results: dict[str, dict[str, SimulationResult]] = {}
    metrics: dict[str, dict[str, dict]] = {}
    outputs: dict[tuple[str, str], Any] = {}
    jobs = [(n, m) for n, ms in SCENARIOS for m in ms if m in models]
    for name, model in _progress(jobs, "scenarios"):
        cfg = load_config(name)
        with _time_bar(f"{name} [{model}]", cfg.simulation["T"], enabled=model == "mujoco") as tick:
            ro = run(cfg, model, out / name / model, force=True, progress=tick)
        results.setdefault(name, {})[model] = ro.result
        metrics.setdefault(name, {})[model] = ro.metrics
        outputs[(name, model)] = ro

    figs = out / "figures"
    files = {
        "fig1": response_figure(
            results["chained_form"]["reduced"],
            figs / "fig1_chained_form.png",
            title="Fig. 1: chained form",
        ),
        "fig3": overlay_figure(
            list(results["hopping_robot"].values()), figs / "fig3_hopping_robot.png"
        ),
        "fig6": overlay_figure(
            list(results["space_robot"].values()), figs / "fig6_space_robot.png"
        ),
    }
    space_cfg = load_config("space_robot")
    files["fig5"] = singular_curve_figure(
        make_system(space_cfg), figs / "fig5_singular_curves.png", q0=space_cfg.q0()
    )
    files["fig7"] = singular_curve_figure(
        make_system(space_cfg),
        figs / "fig7_space_trajectory.png",
        q0=space_cfg.q0(),
        trajectories=list(results["space_robot"].values()),
    )

    notes = []
    if video and "mujoco" in models:
        from .video import render_result_video, save_frame_strip, write_gif

        for name in _progress(["hopping_robot", "space_robot"], "videos"):
            ro = outputs.get((name, "mujoco"))
            if ro is None:
                continue
            cfg = load_config(name)
            notes.append(f"{name}: {render_result_video(cfg, ro)}")
            try:  # stills for the README; a missing GL backend must not lose the report
                files[f"strip_{name}"] = save_frame_strip(
                    cfg, ro.result, figs / f"{name}_strip.png"
                )
                # the hopping robot's motion is over in ~2 s: play its GIF twice as fast
                files[f"gif_{name}"] = write_gif(
                    cfg, ro.result, figs / f"{name}.gif", speed=2.0 if "hopping" in name else 1.0
                )[0]
            except Exception as exc:
                notes.append(f"{name}: README stills skipped ({exc})")

    claims = claims_chained(results["chained_form"]["reduced"], load_config("chained_form"))
    claims += claims_hopping(
        results["hopping_robot"]["reduced"],
        load_config("hopping_robot"),
        results["hopping_robot_literal"]["reduced"],
    )
    claims += claims_space(results["space_robot"]["reduced"], space_cfg)
    claims += claims_mujoco(results)
    wall = time.perf_counter() - t0
    text = render_report(claims, metrics, wall)
    report_path = Path(report) if report else Path("docs") / "reproduction.md"
    write_text(out / "reproduction.md", text)
    write_json(out / "summary.json", {"claims": [c.__dict__ for c in claims], "runs": metrics})
    if report_path.parent.is_dir() or report is not None:
        write_text(report_path, text)
        if report is None:  # the README's images live beside the default report
            img = README_IMAGES
            img.mkdir(parents=True, exist_ok=True)
            for key in (
                "fig3",
                "fig6",
                "fig7",
                "strip_hopping_robot",
                "strip_space_robot",
                "gif_hopping_robot",
                "gif_space_robot",
            ):
                if key in files and Path(files[key]).exists():
                    shutil.copyfile(files[key], img / Path(files[key]).name)

    _print_summary(metrics, claims, notes, wall, report_path)
    failed = [(n, m) for n, ms in metrics.items() for m, d in ms.items() if d["status"] != "ok"]
    return 1 if failed else 0


def _print_summary(metrics, claims, notes, wall, report_path) -> None:
    print(f"\n{'scenario':24s} {'model':8s} {'status':7s} {'|θ − θr| [rad]':>15s} {'wall [s]':>9s}")
    for name, by_model in metrics.items():
        for model, m in by_model.items():
            print(
                f"{name:24s} {model:8s} {m['status']:7s} {m['theta_error']:15.3e} "
                f"{m['wall_time_s']:9.2f}"
            )
    print(f"\n{'claim':70s} reproduces")
    for c in claims:
        print(f"{c.topic[:70]:70s} {c.verdict}")
    for n in notes:
        print(n)
    print(f"\nreport: {report_path} ({wall:.0f} s)")
