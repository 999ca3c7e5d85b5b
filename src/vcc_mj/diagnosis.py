"""What ``vcc-mj check`` tells before a run: the VCC design quantities at the start and their
verdicts (the P1 constraint H, the P2 singular curves, the design condition of eq. (47), the
joint speeds against the actuators' limit).

:func:`diagnose` is numbers only (the reduced model and the controller at q0 and q_r); it
simulates nothing unless ``predict=True``, which runs the reduced model once to predict the peak
joint speed a MuJoCo run will command.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from . import robots
from .config import Config, starts_at_target
from .core.control import reference_margin
from .errors import ConfigError
from .scenario import make_runs, make_system


@dataclass
class Diagnosis:
    """The numbers and warnings of one config (units in the field comments).

    Attributes
    ----------
    H0
        H(q0), the control constraint at the start [unit of the constrained coordinate].
    D0
        D(q0) of eqs. (43)/(54) (NaN for the chained form, which has none).
    margin_start, margin_target
        the P2 margin det(R1)/H at q0 and at the target (limit H -> 0).
    same_side
        whether q0 is on the target's side of the singular curves (the margins' signs agree).
    normalised_margin
        |margin at q0| / max(|at q0|, |at target|): the start's distance to a singular curve in
        the units of ``simulation.singular_threshold``.
    h1, h2
        the hopping robot's design condition (eq. 47) at l = 0: h1 > h2 keeps the singular
        curves away from the target (NaN for the other systems).
    u_start
        the first input u(q0) [rad/s or m/s], per input name.
    u_peak
        the reduced model's peak |u| over the run (``predict=True``), per input name.
    warnings
        one line per condition that fails; each names the condition.
    """

    scenario: str
    system: str
    coordinates: tuple[str, ...]
    q0: tuple[float, ...]
    qr: tuple[float, ...]
    at_target: bool
    H0: float
    D0: float
    margin_start: float
    margin_target: float
    same_side: bool
    normalised_margin: float
    singular_threshold: float
    h1: float = math.nan
    h2: float = math.nan
    u_start: dict[str, float] = field(default_factory=dict)
    u_peak: dict[str, float] = field(default_factory=dict)
    u_max: float | None = None
    prediction: dict[str, Any] = field(default_factory=dict)
    #: the reduced-model run of the prediction (``predict=True``), for its path on the map
    predicted_run: Any = field(default=None, repr=False, compare=False)
    warnings: list[str] = field(default_factory=list)
    #: the schedule passes through stage 1 (every kind but ``global``, whose joint legs have no
    #: stage 1: no P1 constraint to satisfy, no D = 0 curve on its path)
    stage1: bool = True
    schedule_kind: str = ""
    #: a bundled config that reaches this target from this start where ``cfg``'s schedule
    #: does not: {"name", "command", "status", "theta_error", "final_time"}
    alternative: dict[str, Any] = field(default_factory=dict)

    @property
    def predicted_to_converge(self) -> bool | None:
        """Whether the reduced model's run reached its target; None without a prediction."""
        if not self.prediction:
            return None
        return self.prediction.get("status") == "converged"

    def lines(self) -> list[str]:
        """The diagnosis as printed by ``vcc-mj check`` (warnings last)."""
        state = ", ".join(f"{c} = {v:.4g}" for c, v in zip(self.coordinates, self.q0, strict=True))
        target = ", ".join(f"{c} = {v:.4g}" for c, v in zip(self.coordinates, self.qr, strict=True))
        out = [
            f"scenario {self.scenario} ({self.system})",
            f"  start   q0 = ({state})",
            f"  target  qr = ({target})"
            + ("  [the start is within tolerance]" if self.at_target else ""),
        ]
        if not self.stage1:
            out.append(
                f"  schedule.kind: {self.schedule_kind}: joint legs only, no stage 1, so neither "
                "the P1 constraint H(q0) != 0 nor the P2 singular curves (D = 0) apply"
            )
            out += self._prediction_lines()
            out += [f"warning: {w}" for w in self.warnings]
            return out
        out.append(f"  H(q0) = {self.H0:.4g} (control constraint; stage 1 needs H(q0) != 0, P1)")
        if math.isfinite(self.D0):
            out.append(f"  D(q0) = {self.D0:.4g}")
        side = (
            "on the target's side of the singular curves"
            if self.same_side
            else "across a singular curve from the target"
        )
        out.append(
            f"  P2 margin det(R1)/H: {self.margin_start:.4g} at q0, {self.margin_target:.4g} at "
            f"the target: q0 is {side}; normalised margin "
            f"{self.normalised_margin:.3g} (simulation.singular_threshold = "
            f"{self.singular_threshold:g})"
        )
        if math.isfinite(self.h1):
            holds = "holds" if self.h1 > self.h2 else "FAILS"
            out.append(
                f"  design condition h1 > h2 (eq. 47, at l = 0): h1 = {self.h1:.4g}, h2 = "
                f"{self.h2:.4g}: {holds}"
            )
        if self.u_start:
            speeds = ", ".join(f"|{k}| = {abs(v):.3g}" for k, v in self.u_start.items())
            limit = f" (mujoco.u_max = {self.u_max:g})" if self.u_max is not None else ""
            out.append(f"  first input u(q0): {speeds}{limit}")
        out += self._prediction_lines()
        out += [f"warning: {w}" for w in self.warnings]
        return out

    def _prediction_lines(self) -> list[str]:
        if not self.u_peak:
            return []
        speeds = ", ".join(f"|{k}| = {v:.3g}" for k, v in self.u_peak.items())
        p = self.prediction
        limit = f" vs mujoco.u_max = {self.u_max:g}" if self.u_max is not None else ""
        reason = f" ({p['reason']})" if p.get("reason") else ""
        return [
            f"  predicted by the reduced model (schedule.kind: {self.schedule_kind}): peak "
            f"{speeds}{limit}; {p.get('status')}{reason}, |{self.coordinates[-1]} error| = "
            f"{p.get('theta_error', math.nan):.3g} at t = {p.get('final_time', math.nan):.4g} s"
        ]


def diagnose(cfg: Config, *, predict: bool = False) -> Diagnosis:
    """The design quantities of ``cfg`` at its start and target, with warnings.

    They are VCC's (its P2 margins, its first input): for a baseline (``controller.kind``) they
    describe what VCC would meet on the same start, and warn of nothing (the baselines invert
    no decoupling matrix). A ``gait:`` config has none: a ConfigError says so. A spatial
    robot has its own (:func:`vcc_mj.sim.spatial.diagnose_spatial`)."""
    if cfg.gait is not None:
        raise ConfigError(
            f"{cfg.scenario} is a gait config (a hopping gait in MuJoCo): it has no VCC stages "
            "to diagnose; its fields are valid, run it with vcc-mj run",
            fields=("gait",),
        )
    if robots.get(cfg.system).base_kind is robots.BaseKind.SPATIAL:  # its own check
        from .sim.spatial import diagnose_spatial

        return diagnose_spatial(cfg, predict=predict)  # type: ignore[return-value]
    vcc = cfg.controller["kind"] == "vcc"
    runs = make_runs(cfg if vcc else cfg.with_overrides(["controller.kind=vcc"]))
    ctl = runs.controller
    s = make_system(cfg)
    q0 = np.asarray(cfg.q0(), float)
    with np.errstate(all="ignore"):
        H0 = float(s.H(q0))
        D_of = getattr(s, "D", None)  # eqs. (43), (54); the chained form has none
        D0 = float(D_of(q0)) if D_of is not None else math.nan
        m0 = float(ctl.p2_margin(q0))
        mt = float(reference_margin(ctl))
    same = bool(np.sign(m0) == np.sign(mt)) if math.isfinite(m0) else True
    scale = max(abs(m0), abs(mt)) if math.isfinite(m0) else math.nan
    mu = abs(m0) / scale if scale and math.isfinite(scale) else math.nan
    thr = float(cfg.simulation["singular_threshold"])
    at_target = starts_at_target(s, q0, cfg.tolerance)
    u_max = float(cfg.mujoco["u_max"]) if robots.get(cfg.system).has_multibody else None
    kind = str(cfg.schedule["kind"])
    d = Diagnosis(
        scenario=cfg.scenario,
        system=cfg.system,
        coordinates=tuple(cfg.coordinates),
        q0=tuple(float(v) for v in q0),
        qr=tuple(float(v) for v in cfg.qr()),
        at_target=at_target,
        H0=H0,
        D0=D0,
        margin_start=m0,
        margin_target=mt,
        same_side=same,
        normalised_margin=mu,
        singular_threshold=thr,
        u_max=u_max,
        # only VCC's two-input law has a stage 1; the global schedule runs joint legs
        stage1=kind != "global" and len(s.inputs) == 2,
        schedule_kind=kind,
    )
    if hasattr(s, "h1_h2"):  # the hopping robot's h1, h2 of eq. (47)
        h1, h2 = s.h1_h2(0.0)
        d.h1, d.h2 = float(h1), float(h2)
    if d.stage1 and not at_target and abs(H0) > cfg.schedule["H_tol"]:
        with np.errstate(all="ignore"):
            u, _ = ctl.input(q0, 1)
        d.u_start = {n: float(v) for n, v in zip(s.inputs, np.asarray(u, float), strict=True)}
    d.warnings = design_warnings(d) if vcc else []
    if predict and not at_target:
        from .runner import simulate

        res = simulate(cfg, "reduced")
        d.predicted_run = res
        m = res.metrics()
        d.u_peak = dict(m["peak_input"])
        d.prediction = {
            k: m[k] for k in ("status", "reason", "message", "theta_error", "final_time")
        }
        if u_max is not None:
            over = {k: v for k, v in d.u_peak.items() if v > u_max}
            if over:
                names = ", ".join(f"|{k}| = {v:.3g}" for k, v in over.items())
                d.warnings.append(
                    f"peak joint speed > mujoco.u_max: the reduced model commands {names} "
                    f"beyond mujoco.u_max = {u_max:g}; on MuJoCo the servos saturate and the run "
                    "leaves the reduced model's path (raise mujoco.u_max or set schedule.u_limit)"
                )
        if not d.predicted_to_converge:
            d.alternative = _alternative(cfg)
            d.warnings.append(_prediction_warning(d))
    return d


def _prediction_warning(d: Diagnosis) -> str:
    p = d.prediction
    text = (
        f"the reduced model predicts that this run does not reach its target: {p['status']} "
        f"({p['reason']}) at t = {p['final_time']:.4g} s: {str(p['message']).rstrip('.')}"
    )
    alt = d.alternative
    if alt.get("status") == "converged":
        text += (
            f". The bundled {alt['name']} (schedule.kind: global, docs/global.md) reaches it on "
            f"the reduced model (|{d.coordinates[-1]} error| = {alt['theta_error']:.3g} at "
            f"t = {alt['final_time']:.4g} s): {alt['command']}"
        )
    return text


def _plain(v: Any) -> str:
    """A config value as a short ``--set`` literal (1.1, not 1.1000000000000001)."""
    if isinstance(v, float):
        return f"{v:g}" if float(f"{v:g}") == v else repr(v)
    return str(v)


def _alternative(cfg: Config) -> dict[str, Any]:
    """The bundled ``schedule.kind: global`` config of ``cfg``'s system given ``cfg``'s start,
    target and parameters, with its reduced-model outcome; {} if there is none or ``cfg`` is
    one already."""
    from .config import bundled_config_names, load_config
    from .errors import ConfigError
    from .runner import simulate

    if cfg.schedule["kind"] == "global":
        return {}
    names = [n for n in bundled_config_names() if n == f"{cfg.system}_global"]
    if not names:
        return {}
    base = load_config(names[0])
    sets = []
    for section in ("params", "initial", "target"):
        mine, theirs = cfg.raw.get(section) or {}, base.raw.get(section) or {}
        for key, v in mine.items():
            if theirs.get(key) != v:
                sets.append(f"{section}.{key}={_plain(v)}")
    for key, v in (cfg.plant.get("params") or {}).items():
        sets.append(f"plant.params.{key}={_plain(v)}")
    try:
        alt = base.with_overrides(sets)
    except ConfigError:  # e.g. a field that the global config has no use for
        return {}
    m = simulate(alt, "reduced").metrics()
    return {
        "name": names[0],
        "command": " ".join(["vcc-mj run", names[0], *(f"--set {s}" for s in sets)]),
        **{k: m[k] for k in ("status", "theta_error", "final_time")},
    }


def design_warnings(d: Diagnosis) -> list[str]:
    """The conditions of the paper that the start or the design violate (cheap: no run)."""
    out = []
    if not d.stage1:  # the paper's P1 and P2 are conditions of stage 1
        pass
    elif not d.at_target and not d.same_side:
        out.append(
            f"start across a singular curve (P2): det(R1)/H is {d.margin_start:.3g} at q0 and "
            f"{d.margin_target:.3g} at the target, of opposite signs, so a D = 0 curve lies "
            "between them and stage 1 cannot reach the target; choose a start between the "
            "singular curves that contain the target (vcc-mj check --plot draws them)"
        )
    elif not d.at_target and math.isfinite(d.normalised_margin):
        if d.normalised_margin < d.singular_threshold:
            out.append(
                f"start on a singular curve (P2): normalised margin {d.normalised_margin:.3g} < "
                f"simulation.singular_threshold = {d.singular_threshold:g}"
            )
    if d.stage1 and math.isfinite(d.h1) and not d.h1 > d.h2:
        out.append(
            f"design condition h1 > h2 (eq. 47) fails: h1 = {d.h1:.4g} <= h2 = {d.h2:.4g} at "
            "l = 0, so h1 + h2 cos(psi) vanishes for some psi and singular curves reach the "
            "target (P2): convergence is not guaranteed for every start (make params.r smaller)"
        )
    if d.u_max is not None:
        over = {k: abs(v) for k, v in d.u_start.items() if abs(v) > d.u_max}
        if over:
            names = ", ".join(f"|{k}| = {v:.3g}" for k, v in over.items())
            out.append(
                f"first joint speed > mujoco.u_max: u(q0) has {names} beyond mujoco.u_max = "
                f"{d.u_max:g} (the MuJoCo servos saturate)"
            )
    return out


__all__ = ["Diagnosis", "design_warnings", "diagnose"]
