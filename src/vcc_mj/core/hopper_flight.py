"""The hopper in flight with angular momentum: the momentum map with its drift, the ballistic
centre of mass, the touchdown time, the foot-placement angle and the flight plan.

The robot (``vcc_mj.robots.hopper``) is the paper's hopping robot -- a body (mass M, inertia J)
with the waist hinge psi at (0, -r) from its centre of gravity, and point masses on the leg
line -- with the paper's m1 split between the lower leg's tip (distance 2d + l from the waist)
and a foot on a spring slide s (distance 2d + l + s). With point masses m_i at distances rho_i
along the leg (unit vector e at the absolute leg angle phi = theta + psi), the pairwise form of
the angular momentum about the centre of mass,
m0 L = m0 J theta_dot + sum_{i<j} m_i m_j (p_i - p_j) x (p_i_dot - p_j_dot), gives

    m0 L = a theta_dot + c psi_dot + sum_i b_i rho_i_dot,
    a   = m0 J + M sum_i m_i (r^2 + 2 r rho_i cos psi + rho_i^2) + P,
    P   = sum_{i<j} m_i m_j (rho_i - rho_j)^2
    c   = M sum_i m_i (r rho_i cos psi + rho_i^2) + P
    b_i = M m_i r sin psi

(m0 the total mass), which for m2 at d and m1 at 2d + l is eq. (34) exactly (a, b, c of
:class:`~vcc_mj.core.systems.HoppingRobot`; tests/test_hopper.py). In flight L is constant
(gravity is uniform: no torque about the centre of mass), and the body turns at

    theta_dot = (m0 L - c psi_dot - sum_i b_i rho_i_dot) / a,

the paper's reduced model with the drift term m0 L / a. Pure numpy; no MuJoCo.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

#: Gauss-Legendre nodes and weights on [0, 1]: the flight's body turn is a smooth integral
#: over the path parameter; 64 nodes integrate it to rounding (tests/test_hopper.py compares
#: with a 4x finer rule)
_GL_X, _GL_W = np.polynomial.legendre.leggauss(64)
_NODES = 0.5 * (_GL_X + 1.0)
_WEIGHTS = 0.5 * _GL_W


def _loop_norm() -> float:
    s = np.linspace(0.0, 0.5, 20001)
    return float(1.0 / np.max(s**2 * (1 - s) ** 2 * (1 - 2 * s)))


#: scale of the antisymmetric bump sigma^2 (1 - sigma)^2 (1 - 2 sigma): its peak is 1
_LOOP_K = _loop_norm()


@dataclass(frozen=True)
class HopperBody:
    """The hopper's mass distribution (paper notation; masses [kg], lengths [m]).

    Attributes
    ----------
    M, J, r, m2, d
        body mass, body inertia about its CG [kg m^2], waist offset, upper-leg point mass at d
        from the waist, half length of the upper leg.
    m_leg, m_foot
        the paper's m1 split: the lower leg's tip (2d + l from the waist) and the foot (2d + l + s).
    """

    M: float
    J: float
    r: float
    m2: float
    d: float
    m_leg: float
    m_foot: float

    @classmethod
    def from_params(cls, params: dict[str, float], m_foot: float) -> HopperBody:
        """From the paper's parameters (M, J, r, m1, m2, d) and the foot's share of m1 [kg]."""
        p = {k: float(v) for k, v in params.items()}
        if not 0.0 < m_foot < p["m1"]:
            raise ValueError(f"m_foot = {m_foot}: must be in (0, m1 = {p['m1']})")
        return cls(p["M"], p["J"], p["r"], p["m2"], p["d"], p["m1"] - m_foot, m_foot)

    @property
    def m0(self) -> float:
        """Total mass [kg]."""
        return self.M + self.m2 + self.m_leg + self.m_foot

    @property
    def leg_masses(self) -> tuple[float, float, float]:
        return (self.m2, self.m_leg, self.m_foot)

    def rho(self, l: ArrayLike, s: ArrayLike = 0.0) -> tuple[Any, Any, Any]:
        """Distances of the leg's masses from the waist [m]: d, 2d + l, 2d + l + s."""
        return self.d, 2 * self.d + l, 2 * self.d + l + s

    def coefficients(
        self, l: ArrayLike, psi: ArrayLike, s: ArrayLike = 0.0
    ) -> tuple[Any, Any, Any, Any]:
        """(a, c, b_l, b_s) of m0 L = a theta_dot + c psi_dot + b_l l_dot + b_s s_dot
        [kg^2 m^2] (the module's formula; b_l = b of the tip and of the foot, which l moves)."""
        M, r = self.M, self.r
        ms = self.leg_masses
        rs = self.rho(l, s)
        cp, sp = np.cos(psi), np.sin(psi)
        pair = 0.0
        for i in range(3):
            for j in range(i + 1, 3):
                pair = pair + ms[i] * ms[j] * (rs[i] - rs[j]) ** 2
        sum_r = sum(m * p for m, p in zip(ms, rs, strict=True))
        sum_r2 = sum(m * p**2 for m, p in zip(ms, rs, strict=True))
        m_leg = sum(ms)
        a = self.m0 * self.J + M * (m_leg * r**2 + 2 * r * cp * sum_r + sum_r2) + pair
        c = M * (r * cp * sum_r + sum_r2) + pair
        b_s = M * self.m_foot * r * sp
        b_l = M * (self.m_leg + self.m_foot) * r * sp
        return a, c, b_l, b_s

    def theta_rate(
        self,
        L: ArrayLike,
        l: ArrayLike,
        psi: ArrayLike,
        l_dot: ArrayLike,
        psi_dot: ArrayLike,
        s: ArrayLike = 0.0,
        s_dot: ArrayLike = 0.0,
    ) -> Any:
        """The body's rate [rad/s] under the angular momentum L about the centre of mass
        [kg m^2/s]: (m0 L - c psi_dot - b_l l_dot - b_s s_dot) / a."""
        a, c, b_l, b_s = self.coefficients(l, psi, s)
        return (self.m0 * L - c * psi_dot - b_l * l_dot - b_s * s_dot) / a

    def angular_momentum(
        self,
        l: ArrayLike,
        psi: ArrayLike,
        theta_dot: ArrayLike,
        l_dot: ArrayLike,
        psi_dot: ArrayLike,
        s: ArrayLike = 0.0,
        s_dot: ArrayLike = 0.0,
    ) -> Any:
        """L about the centre of mass [kg m^2/s] of a state and its rates."""
        a, c, b_l, b_s = self.coefficients(l, psi, s)
        return (a * theta_dot + c * psi_dot + b_l * l_dot + b_s * s_dot) / self.m0

    def points(
        self, l: ArrayLike, psi: ArrayLike, theta: ArrayLike, s: ArrayLike = 0.0
    ) -> dict[str, np.ndarray]:
        """Positions relative to the body's CG [m] (shape (..., 2)): waist, the leg's masses
        (``m2``, ``tip``, ``foot``) and the centre of mass ``com``."""
        theta = np.asarray(theta, float)
        phi = theta + np.asarray(psi, float)
        w = self.r * np.stack([np.sin(theta), -np.cos(theta)], axis=-1)
        e = np.stack([np.sin(phi), -np.cos(phi)], axis=-1)
        out = {"waist": w}
        for name, rho in zip(("m2", "tip", "foot"), self.rho(l, s), strict=True):
            out[name] = w + np.asarray(rho, float)[..., None] * e
        com = sum(m * out[k] for m, k in zip(self.leg_masses, ("m2", "tip", "foot"), strict=True))
        out["com"] = com / self.m0
        return out

    def foot_from_com(
        self, l: ArrayLike, psi: ArrayLike, theta: ArrayLike, s: ArrayLike = 0.0
    ) -> np.ndarray:
        """The foot's centre relative to the centre of mass [m], shape (..., 2)."""
        p = self.points(l, psi, theta, s)
        return p["foot"] - p["com"]


def touchdown_time(
    y_com: float, vy_com: float, gravity: float, foot_dy: float, foot_radius: float, ground: float
) -> float:
    """Time [s] from now until the foot (centre ``foot_dy`` [m] from the centre of mass,
    vertically, held there) touches the ground at height ``ground`` [m], the centre of mass
    flying ballistically from height ``y_com`` [m] at vertical speed ``vy_com`` [m/s]: the later
    root of y_com + vy t - g t^2 / 2 + foot_dy - foot_radius = ground. NaN if it never does."""
    c = y_com + foot_dy - foot_radius - ground
    disc = vy_com**2 + 2.0 * gravity * c
    if disc < 0.0:
        return math.nan
    return (vy_com + math.sqrt(disc)) / gravity


def placement_angle(
    body: HopperBody, l: float, theta: float, x_foot: float, s: float = 0.0
) -> float:
    """The absolute leg angle phi = theta + psi [rad] that puts the foot ``x_foot`` [m] ahead
    (+x) of the centre of mass with the body at ``theta`` and the leg at ``l``: Newton on the
    smooth horizontal offset, from phi = 0 (the leg hanging straight down)."""
    phi = 0.0
    for _ in range(50):
        f = float(body.foot_from_com(l, phi - theta, theta, s)[0]) - x_foot
        h = 1e-7
        df = (float(body.foot_from_com(l, phi + h - theta, theta, s)[0]) - x_foot - f) / h
        step = f / df
        phi -= step
        if abs(step) < 1e-14:
            break
    return phi


def _hermite(sig: np.ndarray) -> tuple[np.ndarray, ...]:
    """Cubic Hermite basis h00, h10, h01 and their derivatives in sigma."""
    s2, s3 = sig**2, sig**3
    h00, h10, h01 = 2 * s3 - 3 * s2 + 1, s3 - 2 * s2 + sig, -2 * s3 + 3 * s2
    d00, d10, d01 = 6 * s2 - 6 * sig, 3 * s2 - 4 * sig + 1, -6 * s2 + 6 * sig
    return h00, h10, h01, d00, d10, d01


def _loop(sig: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The antisymmetric bump k sigma^2 (1 - sigma)^2 (1 - 2 sigma) (peak 1) and its slope."""
    u = sig * (1 - sig)
    return _LOOP_K * u**2 * (1 - 2 * sig), _LOOP_K * (2 * u * (1 - 2 * sig) ** 2 - 2 * u**2)


@dataclass(frozen=True)
class FlightPlan:
    """Joint paths from lift-off (``t0``) to the touchdown posture at ``t0 + tau`` (held from
    then until the touchdown time ``t_land``), sigma = (t - t0) / tau:

    l(sigma)   = Hermite(l0, tau l0_dot; l_T, 0) - retract 16 sigma^2 (1 - sigma)^2
    psi(sigma) = Hermite(psi0, tau psi0_dot; psi_T, 0) + loop k sigma^2 (1 - sigma)^2 (1 - 2 sigma)

    The two bumps make a closed loop in the joint plane whose holonomy, with the drift of L,
    sets the body's angle at touchdown (``loop`` is solved for it, :func:`plan_flight`); both
    joints arrive at rest, so the posture at touchdown is (l_T, psi_T) whenever it comes.
    A :class:`Correction` made later in the flight adds to it.
    """

    t0: float
    tau: float
    l0: float
    l0_dot: float
    psi0: float
    psi0_dot: float
    l_T: float
    psi_T: float
    retract: float
    loop: float
    #: the body's angle at touchdown the plan gives [rad] (the target when ``solved``)
    theta_T: float = math.nan
    solved: bool = False
    #: the touchdown time [s] (NaN: the motion's end); the posture is held from t_end to it
    land: float = math.nan

    @property
    def t_end(self) -> float:
        """The end of the joints' motion [s]."""
        return self.t0 + self.tau

    @property
    def t_land(self) -> float:
        """The touchdown time [s]: the motion's end or later."""
        return self.t_end if math.isnan(self.land) else self.land

    def path(self, t: ArrayLike) -> tuple[np.ndarray, ...]:
        """(l, psi, l_dot, psi_dot) at times t [s] (m, rad, m/s, rad/s); after the touchdown
        time the touchdown posture at rest."""
        tt = np.asarray(t, float)
        sig = np.clip((tt - self.t0) / self.tau, 0.0, 1.0)
        h00, h10, h01, d00, d10, d01 = _hermite(sig)
        bump = 16 * sig**2 * (1 - sig) ** 2
        dbump = 32 * sig * (1 - sig) * (1 - 2 * sig)
        loop, dloop = _loop(sig)
        T = self.tau
        l = self.l0 * h00 + T * self.l0_dot * h10 + self.l_T * h01 - self.retract * bump
        dl = self.l0 * d00 + T * self.l0_dot * d10 + self.l_T * d01 - self.retract * dbump
        p = self.psi0 * h00 + T * self.psi0_dot * h10 + self.psi_T * h01 + self.loop * loop
        dp = self.psi0 * d00 + T * self.psi0_dot * d10 + self.psi_T * d01 + self.loop * dloop
        live = tt < self.t_end
        return l, p, np.where(live, dl / T, 0.0), np.where(live, dp / T, 0.0)


@dataclass(frozen=True)
class Correction:
    """What a plan made at ``t_c`` adds to a :class:`FlightPlan` until its touchdown time:
    the measured joints' offsets from the plan (``e_l`` [m], ``e_psi`` [rad]) fading out as
    h00(sigma) (zero slope at both ends), and another loop (``loop`` [rad]) on the ψ path over
    the time left, sigma = (t - t_c) / (t_end - t_c)."""

    t_c: float
    t_end: float
    e_l: float
    e_psi: float
    loop: float

    def path(self, t: ArrayLike) -> tuple[np.ndarray, ...]:
        tt = np.asarray(t, float)
        T = self.t_end - self.t_c
        sig = np.clip((tt - self.t_c) / T, 0.0, 1.0)
        h00, _, _, d00, _, _ = _hermite(sig)
        loop, dloop = _loop(sig)
        live = tt < self.t_end
        return (
            self.e_l * h00,
            self.e_psi * h00 + self.loop * loop,
            np.where(live, self.e_l * d00 / T, 0.0),
            np.where(live, (self.e_psi * d00 + self.loop * dloop) / T, 0.0),
        )


@dataclass(frozen=True)
class Flight:
    """A flight plan with its latest correction: the joint set points from now to touchdown."""

    plan: FlightPlan
    correction: Correction | None = None

    def path(self, t: ArrayLike) -> tuple[np.ndarray, ...]:
        """(l, psi, l_dot, psi_dot) at times t [s]."""
        out = self.plan.path(t)
        if self.correction is None:
            return out
        return tuple(a + b for a, b in zip(out, self.correction.path(t), strict=True))


def gauss_nodes(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Gauss-Legendre nodes and weights on [0, 1] (``n`` of them), for :func:`body_turn`."""
    x, w = np.polynomial.legendre.leggauss(n)
    return 0.5 * (x + 1.0), 0.5 * w


def body_turn(
    body: HopperBody,
    L: float,
    flight: Flight | FlightPlan,
    t_a: float,
    t_b: float,
    s: float = 0.0,
    nodes: tuple[np.ndarray, np.ndarray] | None = None,
) -> float:
    """theta(t_b) - theta(t_a) [rad] along the joint paths of ``flight`` under the angular
    momentum L [kg m^2/s]: the integral of (m0 L - c psi_dot - b_l l_dot) / a over [t_a, t_b]
    (the foot spring held at s), by Gauss-Legendre quadrature up to the motion's end and in
    closed form, m0 L (t_b - t_end) / a, while the posture is held after it."""
    sig, w = (_NODES, _WEIGHTS) if nodes is None else nodes
    plan = flight.plan if isinstance(flight, Flight) else flight
    t_m = min(t_b, plan.t_end)
    turn = 0.0
    if t_m > t_a:
        t = t_a + (t_m - t_a) * sig
        l, p, dl, dp = flight.path(t)
        a, c, b_l, _ = body.coefficients(l, p, s)
        turn = float((t_m - t_a) * np.sum(w * (body.m0 * L - c * dp - b_l * dl) / a))
    if t_b > t_m:
        l, p, _, _ = flight.path(plan.t_end)
        a = body.coefficients(float(l), float(p), s)[0]
        turn += body.m0 * L * (t_b - max(t_m, t_a)) / float(a)
    return turn


def foot_clearance(
    body: HopperBody,
    L: float,
    flight: Flight | FlightPlan,
    t_a: float,
    theta_a: float,
    com_a: tuple[float, float],
    gravity: float,
    foot_radius: float,
    *,
    t_b: float | None = None,
    ground: float = 0.0,
    s: float = 0.0,
    n: int = 400,
) -> tuple[np.ndarray, np.ndarray]:
    """Times [s] from t_a to t_b (the touchdown time by default) and the height [m] of the
    foot's lowest point above ``ground`` along the flight's joint paths: the centre of mass
    ballistic from (y, vy) = ``com_a`` [m, m/s] at t_a, the body's angle from ``theta_a``
    [rad] by the drift model (trapezoids on ``n`` intervals)."""
    if t_b is None:
        t_b = (flight.plan if isinstance(flight, Flight) else flight).t_land
    t = np.linspace(t_a, t_b, n + 1)
    l, p, dl, dp = flight.path(t)
    a, c, b_l, _ = body.coefficients(l, p, s)
    rate = (body.m0 * L - c * dp - b_l * dl) / a
    theta = theta_a + np.concatenate([[0.0], np.cumsum(0.5 * (rate[1:] + rate[:-1]) * np.diff(t))])
    dy = body.foot_from_com(l, p, theta, s)[..., 1]
    tau = t - t_a
    y = com_a[0] + com_a[1] * tau - 0.5 * gravity * tau**2
    return t, y + dy - foot_radius - ground


def _secant(residual: Any, x0: float, x1: float, bound: float) -> tuple[float, bool]:
    """A root of ``residual`` by the secant method within [-bound, bound], to 1e-12."""
    f0, f1 = residual(x0), residual(x1)
    for _ in range(40):
        if abs(f1) < 1e-12:
            return x1, True
        if f1 == f0:
            break
        x2 = max(-bound, min(bound, x1 - f1 * (x1 - x0) / (f1 - f0)))
        x0, f0 = x1, f1
        x1, f1 = x2, residual(x2)
    return x1, abs(f1) < 1e-12


def largest_retraction(l0: float, dl0: float, l_T: float, l_min: float) -> float:
    """The largest retraction r [m] for which the leg's path of :class:`FlightPlan`,
    Hermite(l0, dl0; l_T, 0) - r 16 sigma^2 (1 - sigma)^2, stays >= ``l_min`` [m] on
    sigma in [0, 1] (``dl0`` the initial slope in sigma, tau l0_dot [m]); 0 if the Hermite part
    alone dips below it. On a grid of 2001 points (the bound is approached, not crossed, to
    ~1e-6 m)."""
    sig = np.linspace(0.0, 1.0, 2001)[1:-1]
    h00, h10, h01, _, _, _ = _hermite(sig)
    base = l0 * h00 + dl0 * h10 + l_T * h01
    return max(0.0, float(np.min((base - l_min) / (16 * sig**2 * (1 - sig) ** 2))))


def plan_flight(
    body: HopperBody,
    L: float,
    t0: float,
    tau: float,
    q0: tuple[float, float, float],
    rates0: tuple[float, float],
    target: tuple[float, float, float],
    *,
    retract: float,
    s: float = 0.0,
    loop_max: float = 3.0,
    hold: float = 0.0,
    l_min: float | None = None,
) -> FlightPlan:
    """The flight plan from the state q0 = (l, psi, theta) with joint rates (l_dot, psi_dot)
    at time t0 [s] that lands, tau [s] later, at target = (l_T, psi_T, theta_T) under the
    angular momentum L [kg m^2/s], for a retraction ``retract`` [m] of the leg.

    The loop amplitude [rad] is found by the secant method on the body's turn (smooth and
    monotone in it near the solution) to 1e-12 rad; ``solved`` is False if that needs
    |loop| > ``loop_max`` [rad] (the plan then has the bound's loop). The joints reach the
    target ``hold`` [s] before touchdown and hold it (the foot's approach is the centre of
    mass's fall, and a touchdown that comes early finds the posture already there).
    With ``l_min`` [m], the retraction is reduced where needed so that the leg's path stays at
    or above it (a leg still shortening at lift-off would otherwise be driven into its joint
    stop at l = 0, and the holonomy flown would not be the plan's).
    """
    l0, p0, th0 = (float(v) for v in q0)
    lT, pT, thT = (float(v) for v in target)
    if l_min is not None and retract > 0.0:
        retract = min(retract, largest_retraction(l0, rates0[0] * (tau - hold), lT, l_min))

    def make(x: float) -> FlightPlan:
        return FlightPlan(
            t0, tau - hold, l0, rates0[0], p0, rates0[1], lT, pT, retract, x, land=t0 + tau
        )

    def residual(x: float) -> float:
        return th0 + body_turn(body, L, make(x), t0, t0 + tau, s) - thT

    x, solved = _secant(residual, 0.0, 0.05, loop_max)
    return replace(
        make(x), theta_T=th0 + body_turn(body, L, make(x), t0, t0 + tau, s), solved=solved
    )


def correct_flight(
    body: HopperBody,
    L: float,
    plan: FlightPlan,
    t: float,
    q: tuple[float, float, float],
    theta_T: float,
    *,
    s: float = 0.0,
    loop_max: float = 1.0,
    previous: Correction | None = None,
) -> tuple[Flight, bool]:
    """The flight from the measured state q = (l, psi, theta) at time t [s] on: ``plan`` plus
    the :class:`Correction` that takes the joints from q back onto it and lands the body at
    ``theta_T`` [rad] (its loop solved as in :func:`plan_flight`). Returns the flight and
    whether the loop was solved."""
    l, p, _, _ = plan.path(t)
    e_l, e_p = q[0] - float(l), q[1] - float(p)

    def make(x: float) -> Flight:
        return Flight(plan, Correction(t, plan.t_end, e_l, e_p, x))

    # the paths at the quadrature nodes: the plan's and the fading offsets' parts do not depend
    # on the loop, which only adds x (loop, dloop); one evaluation of a, c, b per trial
    sig, w = _NODES, _WEIGHTS
    T = plan.t_end - t
    l0, p0, dl0, dp0 = make(0.0).path(t + T * sig)
    loop, dloop = _loop(sig)
    dloop = dloop / T
    m0L = body.m0 * L

    a_T = float(body.coefficients(plan.l_T, plan.psi_T, s)[0])
    held = m0L * (plan.t_land - plan.t_end) / a_T  # the turn while the posture is held

    def residual(x: float) -> float:
        a, c, b_l, _ = body.coefficients(l0, p0 + x * loop, s)
        turn = T * float(np.sum(w * (m0L - c * (dp0 + x * dloop) - b_l * dl0) / a))
        return q[2] + turn + held - theta_T

    x0 = 0.0 if previous is None else previous.loop * 0.0
    x, solved = _secant(residual, x0, x0 + 1e-3, loop_max)
    return make(x), solved


__all__ = [
    "Correction",
    "Flight",
    "FlightPlan",
    "HopperBody",
    "body_turn",
    "correct_flight",
    "foot_clearance",
    "gauss_nodes",
    "largest_retraction",
    "placement_angle",
    "plan_flight",
    "touchdown_time",
]
