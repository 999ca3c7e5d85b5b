"""The paper's claims and their measurements: numbers in, :class:`~.claims.Claim` out
(:func:`claims_from_measurements` is pure), and the runs and integrations that give the numbers
(:func:`measure`)."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from .claims import Check, Claim, Criterion

if TYPE_CHECKING:
    from ..config import Config
    from ..result import SimulationResult

#: (scenario, models it runs on)
SCENARIOS: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("chained_form", ("reduced",)),
    ("hopping_robot", ("reduced", "mujoco")),
    ("hopping_robot_literal", ("reduced",)),
    ("space_robot", ("reduced", "mujoco")),
)

#: The only settling precision the paper states ("a settling error of less than 1e-4", Fig. 1):
#: the tolerance of every "converges to q_r" criterion at the end of a finite run.
SETTLING_TOL = 1e-4
#: Agreement of a printed closed form with the one computed from the model (relative).
FORMULA_RTOL = 1e-9
#: eq. (28) against the simulated u1: the integration tolerances allow this (relative).
EQ28_RTOL = 1e-6
#: MuJoCo against the reduced model: largest final-state difference [rad or m] ...
MODEL_AGREEMENT_TOL = 1e-3
#: ... and relative drift of the angular momentum about the centre of mass ("momentum
#: conservation", the reduced model's premise).
MOMENTUM_DRIFT_TOL = 1e-6
#: Stage index in SimulationResult.stage (0 departure, 1, 2).
_STAGE_1 = 1


#: coordinate names as the report writes them
SYMBOL = {"psi": "ψ", "theta": "θ", "psi1": "ψ1", "psi2": "ψ2"}


def _f(x: Any) -> float:
    """A measured number (JSON may hold a NaN as "nan", or None)."""
    return float("nan") if x is None else float(x)


def _rate(start: float, end: float, duration: float) -> float:
    """Exponential growth rate [1/s] of |x| from ``start`` to ``end`` over ``duration``."""
    with np.errstate(divide="ignore", invalid="ignore"):
        return float(np.log(abs(_f(end)) / abs(_f(start))) / _f(duration))


def _joints_and_body(m: Mapping[str, Any]) -> tuple[dict[str, float], float]:
    fe = {k: _f(v) for k, v in m["final_error"].items()}
    body = fe.pop(m["body_angle"])
    return fe, body


def _convergence_checks(m: Mapping[str, Any]) -> tuple[Check, Check]:
    joints, body = _joints_and_body(m)
    sym = [SYMBOL.get(k, k) for k in (*joints, m["body_angle"])]
    names = ", ".join(f"|{c} − {c}r|" for c in sym[:-1])
    return (
        Check(
            Criterion(f"max({names}) at T", "<", SETTLING_TOL),
            max(abs(v) for v in joints.values()),
        ),
        Check(Criterion(f"|{sym[-1]} − {sym[-1]}r| at T [rad]", "<", SETTLING_TOL), abs(body)),
    )


def _claim_chained_settling(m: Mapping[str, Any]) -> Claim:
    fe = {k: _f(v) for k, v in m["final_error"].items()}
    worst = max(abs(v) for v in fe.values())
    dF = abs(_f(m["F_error_at_Ts"]))
    return Claim(
        "chained_settling",
        f"Chained form, Fig. 1: settling error at Ts = {_f(m['Ts']):g} s",
        "“Choice of Ts = 2 (sec) results in a settling error of less than 1e-4.”",
        f"|q3 − q3r| = {abs(fe['q3']):.2e} at T = {_f(m['T']):g} s (largest over q1, q2, q3: "
        f"{worst:.2e}); |F − F0| at Ts = {dF:.2e}",
        (
            Check(Criterion("max_i |q_i − q_ir| at T", "<", SETTLING_TOL), worst),
            Check(Criterion("|F − F0| at Ts", "<", SETTLING_TOL), dF),
        ),
        f"At the switch H(Ts) = {_f(m['H_at_Ts']):.2e} is not zero, and in stage 2 the first "
        "integral drifts (Ḟ = H u1), which moves q3 after the switch; "
        "tests/test_paper_scenarios.py checks the closed form of this drift against the "
        f"simulation. Switching at Ts = {_f(m['late_Ts']):g} s brings every coordinate within "
        f"{_f(m['late_max_final_error']):.1e}.",
    )


def _claim_chained_p1(m: Mapping[str, Any]) -> Claim:
    l1, l2 = _f(m["lambda1"]), _f(m["lambda2"])
    s1, s2 = _f(m["swapped_lambda1"]), _f(m["swapped_lambda2"])
    rate = _rate(m["u1_at_0"], m["u1_at_Ts"], m["Ts"])
    swapped = _rate(m["swapped_u1_start"], m["swapped_u1_end"], m["swapped_duration"])
    growth = abs(_f(m["swapped_u1_end"])) / abs(_f(m["swapped_u1_start"]))

    def rate_criterion(a1: float, a2: float) -> Criterion:
        # eq. (28): |u1| ~ exp(-(lambda2 - lambda1) t): decays iff lambda2 > lambda1
        op = "<" if a2 > a1 else ">"
        return Criterion(f"growth rate of |u1| in stage 1 at λ2 = {a2:g}, λ1 = {a1:g} [1/s]", op, 0)

    return Claim(
        "chained_p1",
        "Chained form, eq. (28)-(29): λ2 > λ1 keeps u1 bounded (P1)",
        "u1 = −λ2 e^{−(λ2−λ1)t}(F(q0) − F0)/H(q0) converges iff λ2 > λ1.",
        f"λ2 = {l2:g}, λ1 = {l1:g}: |u1| = {abs(_f(m['u1_at_0'])):.3g} at t = 0, "
        f"{abs(_f(m['u1_at_Ts'])):.3g} at Ts = {_f(m['Ts']):g} s (rate {rate:+.3f} /s, eq. (28): "
        f"{l1 - l2:+.3f} /s), within {_f(m['eq28_max_rel_dev']):.1e} of eq. (28) over stage 1; "
        f"λ2 = {s2:g}, λ1 = {s1:g}: |u1| ×{growth:.3g} in {_f(m['swapped_duration']):g} s (rate "
        f"{swapped:+.3f} /s, eq. (28): {s1 - s2:+.3f} /s)",
        (
            Check(
                Criterion("max |u1 − eq. (28)| / |eq. (28)| over stage 1", "<", EQ28_RTOL),
                _f(m["eq28_max_rel_dev"]),
            ),
            Check(rate_criterion(l1, l2), rate),
            Check(rate_criterion(s1, s2), swapped),
        ),
        "The second run integrates stage 1 alone with the gains swapped (a config refuses λ2 ≤ "
        "λ1), from the same q(0).",
    )


def _claim_hopping_eq43(m: Mapping[str, Any]) -> Claim:
    l_probe = _f(m["l_probe"])
    dev0, dev_p = _f(m["D_rel_dev_l0"]), _f(m["D_rel_dev_probe"])
    checks = (
        Check(Criterion("rel. difference as l → 0", "<", FORMULA_RTOL), dev0),
        Check(Criterion(f"rel. difference at l = {l_probe:g} m", "<", FORMULA_RTOL), dev_p),
    )
    at_l0 = (
        "The difference vanishes as l → 0, so L(ψ) of eq. (45) and the design condition (47) "
        "are unaffected."
        if checks[0].holds
        else "The printed form differs even as l → 0, where it decides L(ψ) of eq. (45)."
    )
    return Claim(
        "hopping_eq43",
        "Hopping robot, eq. (43): D = −m1 l (h1 + h2 cos ψ)",
        "D = a ĉ − â c = −m1 l (h1 + h2 cos ψ), h2 = Mrd{(m2+M)(2m1+M) l + …} + Mr{…}",
        f"a ĉ − â c from eq. (34) against the printed −m1 l (h1 + h2 cos ψ) over ψ ∈ [−π, π]: "
        f"largest relative difference {dev0:.1e} as l → 0 and {dev_p:.3g} at l = {l_probe:g} m "
        f"(h2 there: {_f(m['h2_at_probe']):.4g} from eq. (34), {_f(m['h2_printed_at_probe']):.4g} "
        "printed)",
        checks,
        "The h2 that fits eq. (34) has the l-term (m2+M)(2m1+m2) l where the paper prints "
        f"(m2+M)(2m1+M) l (tests/test_hopping_formulas.py, symbolically). {at_l0} The code "
        "computes D from a and c, never from h1, h2.",
    )


def _claim_hopping_eq47(m: Mapping[str, Any]) -> Claim:
    h1, h2 = _f(m["h1_l0"]), _f(m["h2_l0"])
    return Claim(
        "hopping_eq47",
        "Hopping robot, eq. (47): the paper's robot satisfies h1 > h2",
        "M = 2, J = 2/3, r = 1, m2 = 0.1, d = 1, m1 = 0.5 “satisfies (47)”.",
        f"h1 = {h1:.4g}, h2 = {h2:.4g} at l = 0 (ratio {h1 / h2:.3f}); along stage 1 det(R1)/H "
        f"starts at {_f(m['margin_t0']):.3g}, smallest |det(R1)/H| = "
        f"{_f(m['margin_min_abs']):.3g}",
        (
            Check(Criterion("h1 − h2 at l = 0", ">", 0), h1 - h2),
            Check(
                Criterion("min over stage 1 of det(R1)/H × sign at t = 0 (no P2 crossing)", ">", 0),
                _f(m["margin_min_signed"]),
            ),
        ),
    )


def _claim_hopping_fig3(m: Mapping[str, Any]) -> Claim:
    fe = {k: _f(v) for k, v in m["final_error"].items()}
    th = abs(fe["theta"])
    return Claim(
        "hopping_fig3",
        f"Hopping robot, Fig. 3: convergence with Ts = {_f(m['Ts']):g} s, λ1 = "
        f"{_f(m['lambda1']):g}",
        "The response of Fig. 3 converges to q_r.",
        f"|θ − θr| = {th:.3f} rad ({np.degrees(th):.1f}°) at T = {_f(m['T']):g} s; |l| = "
        f"{abs(fe['l']):.1e} m, |ψ − ψr| = {abs(fe['psi']):.1e} rad",
        _convergence_checks(m),
        f"With λ1 = {_f(m['lambda1']):g} /s, l has decayed only to {_f(m['H_at_Ts']):.3f} m at "
        f"Ts = {_f(m['Ts']):g} s, so H = 0 — which F's invariance needs — is far from holding "
        f"when stage 2 starts, and F drifts by {abs(_f(m['F_drift_stage2'])):.3f} rad in stage 2. "
        f"With Ts = {_f(m['long_Ts']):g} s and λ1 = {_f(m['long_lambda1']):g} /s the same law ends "
        f"within {_f(m['long_theta_error']):.1e} rad.",
    )


def _claim_hopping_reading(m: Mapping[str, Any]) -> Claim:
    lit, reo = _f(m["literal_l_r"]), _f(m["reordered_l_r"])
    return Claim(
        "hopping_reading",
        "Hopping robot: the printed q(0), q_r against the text's l_r = 0",
        "q = (l, ψ, θ), q(0) = (π/6, 2, π/3), q_r = (π/2, 0, 0), “l_r = 0”.",
        f"read as printed, (l, ψ, θ): l_r = {lit:.4g}, the start is u2 = "
        f"{_f(m['literal_u2_0']):.1f} rad/s (peak {_f(m['literal_peak_u2']):.0f} rad/s) and the "
        f"run ends {_f(m['literal_theta_error']):.2f} rad off; read as (θ, ψ, l): l_r = {reo:.4g}, "
        f"the start is u2 = {_f(m['reordered_u2_0']):.2f} rad/s",
        (
            Check(Criterion("|lr| read as (l, ψ, θ)", "<=", 1e-12), abs(lit)),
            Check(Criterion("|lr| read as (θ, ψ, l)", "<=", 1e-12), abs(reo)),
        ),
        "We ship the (θ, ψ, l) reading as configs/hopping_robot.yaml and the literal one as "
        "configs/hopping_robot_literal.yaml.",
    )


def _claim_space_fig6(m: Mapping[str, Any]) -> Claim:
    fe = {k: _f(v) for k, v in m["final_error"].items()}
    th = abs(fe["theta"])
    return Claim(
        "space_fig6",
        f"Space robot, Figs. 6-7: convergence with Ts = {_f(m['Ts']):g} s",
        "The response of Fig. 6 converges to q_r = (−0.45π, 0.45π, 0).",
        f"|θ − θr| = {th:.2e} rad at T = {_f(m['T']):g} s; |ψ1 − ψ1r| = {abs(fe['psi1']):.1e}, "
        f"|ψ2 − ψ2r| = {abs(fe['psi2']):.1e}; peak |u2| = {_f(m['peak_u2']):.1f} rad/s",
        _convergence_checks(m),
        f"θ settles {th * 1e3:.1f} mrad off: at Ts, H = {_f(m['H_at_Ts']):.3f} rad and F drifts "
        f"by {abs(_f(m['F_drift_stage2'])):.1e} rad in stage 2, as in the other systems. The start "
        "lies close to a singular curve, which is why the first joint speed is so high.",
    )


def _claim_space_fig5(m: Mapping[str, Any]) -> Claim:
    D0, Dn = _f(m["D_q0"]), _f(m["D_near_target"])
    m0, mn = _f(m["margin_t0"]), _f(m["margin_min_abs"])
    return Claim(
        "space_fig5",
        "Space robot, Fig. 5: start between the singular curves",
        "q(0) must lie between the two D = 0 curves for ψ1r = −0.45π, ψ2r = 0.45π.",
        f"D(q0) = {D0:.3g}, D next to the target on the start's side = {Dn:.3g}; along stage 1 "
        f"det(R1)/H starts at {m0:.3g}, smallest |det(R1)/H| = {mn:.3g} ({mn / abs(m0):.2f} × its "
        "value at t = 0)",
        (
            Check(Criterion("D(q0) × D(next to q_r)", ">", 0), D0 * Dn),
            Check(
                Criterion("min over stage 1 of det(R1)/H × sign at t = 0 (no P2 crossing)", ">", 0),
                _f(m["margin_min_signed"]),
            ),
        ),
        "The two D = 0 curves are the line ψ1 = ψ1r (D's factor H: the P1 zero that λ2 > λ1 "
        "handles) and the curve where D/H = 0 (P2), drawn in fig5_singular_curves.png. D next to "
        "the target is taken 1e-3 of the way from ψ1r towards ψ1(0), the side ψ1 approaches from.",
    )


def _claim_mujoco(key: str, m: Mapping[str, Any]) -> Claim:
    angles = set(m.get("angles", ()))
    red = {k: _f(v) for k, v in m["final_error_reduced"].items()}
    mj = {k: _f(v) for k, v in m["final_error_mujoco"].items()}
    diffs = {}
    for k in red:
        d = mj[k] - red[k]
        diffs[k] = abs((d + math.pi) % (2 * math.pi) - math.pi) if k in angles else abs(d)
    worst = max(diffs.values())
    drift = _f(m.get("relative_momentum_drift"))
    return Claim(
        key,
        f"MuJoCo multibody model: {m['scenario']}",
        "(not in the paper) the reduced model's prediction holds for the real multibody robot "
        "under momentum conservation",
        f"|θ − θr|: MuJoCo {_f(m['theta_error_mujoco']):.3e} rad vs reduced "
        f"{_f(m['theta_error_reduced']):.3e} rad; largest final-state difference {worst:.1e}; "
        f"relative momentum drift {drift:.1e}; centre-of-mass drift {_f(m.get('com_drift')):.1e} m",
        (
            Check(
                Criterion("max_i |q_i(T) MuJoCo − q_i(T) reduced|", "<", MODEL_AGREEMENT_TOL), worst
            ),
            Check(Criterion("relative momentum drift", "<", MOMENTUM_DRIFT_TOL), drift),
        ),
        f"{m.get('integrator', '?')} at {_f(m.get('timestep')):g} s, kv = {_f(m.get('kv')):g}, "
        f"control at {_f(m.get('control_rate')):g} Hz",
    )


#: claim key -> builder, in report order (MuJoCo claims, keyed "mujoco:<scenario>", follow)
CLAIM_BUILDERS: dict[str, Callable[[Mapping[str, Any]], Claim]] = {
    "chained_settling": _claim_chained_settling,
    "chained_p1": _claim_chained_p1,
    "hopping_eq43": _claim_hopping_eq43,
    "hopping_eq47": _claim_hopping_eq47,
    "hopping_fig3": _claim_hopping_fig3,
    "hopping_reading": _claim_hopping_reading,
    "space_fig6": _claim_space_fig6,
    "space_fig5": _claim_space_fig5,
}


#: what each claim is about, for a claim the reproduction was interrupted before measuring
CLAIM_TITLES: dict[str, str] = {
    "chained_settling": "Chained form, Fig. 1: settling error at Ts",
    "chained_p1": "Chained form, eq. (28)-(29): λ2 > λ1 keeps u1 bounded (P1)",
    "hopping_eq43": "Hopping robot, eq. (43): D = −m1 l (h1 + h2 cos ψ)",
    "hopping_eq47": "Hopping robot, eq. (47): the paper's robot satisfies h1 > h2",
    "hopping_fig3": "Hopping robot, Fig. 3: convergence",
    "hopping_reading": "Hopping robot: the printed q(0), q_r against the text's l_r = 0",
    "space_fig6": "Space robot, Figs. 6-7: convergence",
    "space_fig5": "Space robot, Fig. 5: start between the singular curves",
}


def expected_claim_keys(models: Sequence[str]) -> list[str]:
    """The claims a complete reproduction on ``models`` judges, in report order."""
    keys = list(CLAIM_BUILDERS)
    if "mujoco" in models:
        keys += sorted(f"mujoco:{n}" for n, ms in SCENARIOS if "mujoco" in ms)
    return keys


def interrupted_claim(key: str, why: str) -> Claim:
    """The placeholder of a claim that was not measured because the reproduction stopped."""
    title = CLAIM_TITLES.get(key) or f"MuJoCo multibody model: {key.partition(':')[2]}"
    return Claim(key, title, "", f"not measured: {why}", (), interrupted=why)


def claims_from_measurements(measurements: Mapping[str, Mapping[str, Any]]) -> list[Claim]:
    """The claims, and so the verdicts, that the measured numbers support.

    ``measurements`` maps a claim key (see :data:`CLAIM_BUILDERS`, plus ``"mujoco:<scenario>"``)
    to that claim's numbers, as :func:`measure` returns them; keys that are absent give no claim.
    Pure: no simulation, no file.
    """
    claims = [build(measurements[k]) for k, build in CLAIM_BUILDERS.items() if k in measurements]
    claims += [
        _claim_mujoco(k, measurements[k]) for k in sorted(measurements) if k.startswith("mujoco:")
    ]
    unknown = set(measurements) - set(CLAIM_BUILDERS) - {c.key for c in claims}
    if unknown:
        raise KeyError(f"measurements for no known claim: {sorted(unknown)}")
    return claims


# ---------------------------------------------------------------------------------------------
# measurements: from the runs (and a few more integrations)
def system_of(cfg: Config):
    from ..scenario import make_system

    return make_system(cfg)


def _stage1_end(res: SimulationResult) -> int:
    return int(np.flatnonzero(res.stage == _STAGE_1)[-1])


def _margin_stats(res: SimulationResult) -> dict[str, float]:
    margin = np.asarray(res.p2_margin[res.stage == _STAGE_1], float)
    m0 = float(margin[0])
    with np.errstate(invalid="ignore"):
        return {
            "margin_t0": m0,
            "margin_min_signed": float(np.nanmin(np.sign(m0) * margin)),
            "margin_min_abs": float(np.nanmin(np.abs(margin))),
        }


def _floats(d: Mapping[str, Any]) -> dict[str, float]:
    return {k: float(v) for k, v in d.items()}


class ReproductionInterrupted(KeyboardInterrupt):
    """A run of the reproduction was interrupted (Ctrl-C, SIGTERM): the reproduction stops."""

    def __init__(self, message: str) -> None:
        super().__init__(message)
        self.message = message


def stop_if_interrupted(res: SimulationResult, what: str) -> None:
    # the closed loop turns Ctrl-C / SIGTERM into a run with status "interrupted" and returns;
    # the reproduction must stop there instead of judging the partial run as a finding
    if res.status == "interrupted":
        raise ReproductionInterrupted(f"{what}: {res.message or 'interrupted'}")


def _run_reduced(name: str, overrides: Sequence[str] = ()) -> SimulationResult:
    from ..config import load_config
    from ..runner import simulate

    res = simulate(load_config(name, list(overrides)), "reduced")
    stop_if_interrupted(res, f"{name} [reduced] {' '.join(overrides)}".strip())
    return res


def measure_chained(res: SimulationResult, cfg: Config) -> dict[str, dict[str, Any]]:
    from scipy.integrate import solve_ivp

    k = _stage1_end(res)
    g = cfg.gains
    st1 = res.stage == _STAGE_1
    t1 = res.t[st1]
    eq28 = -g["lambda2"] * np.exp(-(g["lambda2"] - g["lambda1"]) * t1) * (res.F[0] - res.F0)
    eq28 = eq28 / res.H[0]
    # P1 with the gains swapped (lambda2 < lambda1): stage 1 alone, from the same start
    from ..core.control import Gains, VCCController

    s = system_of(cfg)
    swapped = Gains(g["lambda2"], g["lambda1"], g["lambda3"])
    ctl = VCCController(s, swapped)
    q0 = np.asarray(cfg.q0(), float)
    duration = 3.0
    sol = solve_ivp(
        lambda t, q: s.B(q) @ ctl.input(q, _STAGE_1)[0],
        (0, duration),
        q0,
        method="DOP853",
        rtol=1e-11,
        atol=1e-13,
    )
    late_Ts = 5.0
    late = _run_reduced("chained_form", [f"schedule.Ts={late_Ts:g}", "simulation.T=9"])
    return {
        "chained_settling": {
            "T": float(res.t[-1]),
            "Ts": float(res.t[k]),
            "final_error": _floats(res.final_error()),
            "F_error_at_Ts": float(res.F[k] - res.F0),
            "H_at_Ts": float(res.H[k]),
            "late_Ts": late_Ts,
            "late_max_final_error": max(abs(v) for v in late.final_error().values()),
        },
        "chained_p1": {
            "lambda1": float(g["lambda1"]),
            "lambda2": float(g["lambda2"]),
            "Ts": float(res.t[k]),
            "u1_at_0": float(res.u[0, 0]),
            "u1_at_Ts": float(res.u[k, 0]),
            "eq28_max_rel_dev": float(np.max(np.abs(res.u[st1, 0] - eq28) / np.abs(eq28))),
            "swapped_lambda1": float(swapped.lambda1),
            "swapped_lambda2": float(swapped.lambda2),
            "swapped_duration": duration,
            "swapped_u1_start": float(ctl.input(q0, _STAGE_1)[0][0]),
            "swapped_u1_end": float(ctl.input(sol.y[:, -1], _STAGE_1)[0][0]),
        },
    }


def measure_hopping(
    res: SimulationResult, cfg: Config, literal: SimulationResult
) -> dict[str, dict[str, Any]]:
    s = system_of(cfg)
    k = _stage1_end(res)
    l_probe = 0.5
    # eq. (43) as printed against D = a c_hat - a_hat c from a and c of eq. (34), over psi, as
    # the bracket k = D / (-m1 l). k is affine in l (D is quadratic in l with D(0) = 0), so its
    # l -> 0 limit, which decides L(psi) of eq. (45), is exactly 2 k(l/2) - k(l).
    psi = np.linspace(-np.pi, np.pi, 361)

    def bracket(l: float) -> np.ndarray:
        q = np.stack([np.full_like(psi, l), psi, np.zeros_like(psi)], axis=-1)
        return s.D(q) / (-s.params["m1"] * l)

    def printed(l: float) -> np.ndarray:
        h1p, h2p = s.h1_h2(l, printed=True)
        return h1p + h2p * np.cos(psi)

    def rel_dev(k: np.ndarray, l: float) -> float:
        return float(np.max(np.abs(printed(l) - k) / np.abs(k)))

    k0 = 2 * bracket(l_probe / 2) - bracket(l_probe)
    h1, h2 = s.h1_h2(0.0)
    long_Ts, long_lambda1 = 6.0, 2.0
    long = _run_reduced(
        "hopping_robot",
        [f"schedule.Ts={long_Ts:g}", f"gains.lambda1={long_lambda1:g}", "simulation.T=12"],
    )
    i_l = literal.coordinates.index("l")
    return {
        "hopping_eq43": {
            "l_probe": l_probe,
            "h2_at_probe": float(s.h1_h2(l_probe)[1]),
            "h2_printed_at_probe": float(s.h1_h2(l_probe, printed=True)[1]),
            "D_rel_dev_l0": rel_dev(k0, 0.0),
            "D_rel_dev_probe": rel_dev(bracket(l_probe), l_probe),
        },
        "hopping_eq47": {"h1_l0": float(h1), "h2_l0": float(h2), **_margin_stats(res)},
        "hopping_fig3": {
            "T": float(res.t[-1]),
            "Ts": float(res.t[k]),
            "lambda1": float(cfg.gains["lambda1"]),
            "final_error": _floats(res.final_error()),
            "body_angle": res.body_angle,
            "H_at_Ts": float(res.H[k]),
            "F_drift_stage2": float(res.F[-1] - res.F[k]),
            "long_Ts": long_Ts,
            "long_lambda1": long_lambda1,
            "long_theta_error": float(long.metrics()["theta_error"]),
        },
        "hopping_reading": {
            "literal_l_r": float(literal.q_target[i_l]),
            "reordered_l_r": float(res.q_target[res.coordinates.index("l")]),
            "literal_u2_0": float(literal.u[0, 1]),
            "literal_peak_u2": float(literal.metrics()["peak_input"]["psi_dot"]),
            "literal_theta_error": float(literal.metrics()["theta_error"]),
            "reordered_u2_0": float(res.u[0, 1]),
        },
    }


def measure_space(res: SimulationResult, cfg: Config) -> dict[str, dict[str, Any]]:
    s = system_of(cfg)
    k = _stage1_end(res)
    q0 = np.asarray(cfg.q0(), float)
    # D next to the target, on the side of psi1r the start is on (psi1 approaches psi1r
    # monotonically in stage 1, so that is the side the run stays on)
    near = np.array([s.qr[0] + 1e-3 * (q0[0] - s.qr[0]), s.qr[1], s.qr[2]])
    return {
        "space_fig6": {
            "T": float(res.t[-1]),
            "Ts": float(res.t[k]),
            "final_error": _floats(res.final_error()),
            "body_angle": res.body_angle,
            "peak_u2": float(res.metrics()["peak_input"]["psi2_dot"]),
            "H_at_Ts": float(res.H[k]),
            "F_drift_stage2": float(res.F[-1] - res.F[k]),
        },
        "space_fig5": {
            "D_q0": float(s.D(q0)),
            "D_near_target": float(s.D(near)),
            **_margin_stats(res),
        },
    }


def measure_mujoco(pairs: Mapping[str, Mapping[str, SimulationResult]]) -> dict[str, dict]:
    out = {}
    for name, runs in pairs.items():
        if "mujoco" not in runs:
            continue
        red, mj = runs["reduced"].metrics(), runs["mujoco"].metrics()
        out[f"mujoco:{name}"] = {
            "scenario": name,
            "angles": list(runs["reduced"].angles),
            "final_error_reduced": _floats(red["final_error"]),
            "final_error_mujoco": _floats(mj["final_error"]),
            "theta_error_reduced": float(red["theta_error"]),
            "theta_error_mujoco": float(mj["theta_error"]),
            "relative_momentum_drift": _f(mj.get("relative_momentum_drift")),
            "com_drift": _f(mj.get("com_drift")),
            "integrator": str(mj.get("integrator", "?")),
            "timestep": _f(mj.get("timestep")),
            "kv": _f(mj.get("kv")),
            "control_rate": _f(mj.get("control_rate")),
        }
    return out


def measure(
    results: Mapping[str, Mapping[str, SimulationResult]],
    into: dict[str, dict[str, Any]] | None = None,
) -> dict[str, dict[str, Any]]:
    """Every number the claims need, from the scenario runs (reduced runs of chained_form,
    hopping_robot, hopping_robot_literal and space_robot; MuJoCo runs where present).

    ``into`` receives each system's numbers as soon as they are measured, so that an
    interruption (:class:`ReproductionInterrupted`) keeps the claims measured before it.
    """
    from ..config import load_config

    m = {} if into is None else into
    m |= measure_chained(results["chained_form"]["reduced"], load_config("chained_form"))
    m |= measure_hopping(
        results["hopping_robot"]["reduced"],
        load_config("hopping_robot"),
        results["hopping_robot_literal"]["reduced"],
    )
    m |= measure_space(results["space_robot"]["reduced"], load_config("space_robot"))
    m |= measure_mujoco(results)
    return m
