"""A hopping gait's laws, per hop and per instant (Raibert's three parts), pure numpy.

- Hop height by thrust: the thrust stroke of the next hop from the last apex error (an integral
  law: the apex height grows with the energy the stroke adds, about k_spring |s| stroke).
- Forward speed by foot placement: the foot at touchdown x_f = v T_s / 2 + k_v (v - v_cmd)
  ahead of the centre of mass (Raibert 1986: the neutral point plus a speed correction).
- Angular momentum by hip motion in stance: the waist's rate set point integrates the measured
  angular momentum about the centre of mass, so that the hip's reaction against the ground
  drives it towards zero (:class:`StanceMomentumLaw`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field


@dataclass(frozen=True)
class HopCommand:
    """What one hop is asked for.

    Attributes
    ----------
    apex_height
        height of the centre of mass above the ground at the flight's apex [m].
    forward_speed
        horizontal speed of the centre of mass [m/s].
    body_attitude
        the body angle theta at touchdown [rad].
    """

    apex_height: float
    forward_speed: float = 0.0
    body_attitude: float = 0.0


@dataclass(frozen=True)
class GaitGains:
    """Gains of the gait's laws (the ``gait.gains:`` config section, docs/hopping.md).

    Attributes
    ----------
    k_speed
        placement: the foot's offset per forward-speed error [s] (Raibert's k_xdot).
    k_speed_i
        placement: the integral term's growth per hop per speed error [s]; it removes the
        steady-state speed error that the neutral point v T_s / 2 of a point-mass model
        leaves on this robot.
    stance_time0
        the first placement's guess of the stance's duration T_s [s] (then the last one's).
    k_height
        hop height: the thrust's apex bias per apex error of the last flight [m/m].
    k_thrust
        thrust: the leg's extension rate per predicted apex error [1/s].
    thrust_speed
        the largest extension rate of the leg in the thrust phase [m/s].
    stroke0, stroke_max
        the first hop's apex bias and its bound [m].
    stance_law
        the stance's waist law: "momentum" (:class:`StanceMomentumLaw`, the angular momentum
        towards zero) or "attitude" (Raibert: the body held at its touchdown angle, gain
        ``k_attitude``).
    k_momentum, k_momentum_p
        stance: the waist-rate set point's growth [1/s^2] and proportional part [1/s] per
        angular momentum over the inertia J_e (:class:`StanceMomentumLaw`).
    k_attitude
        stance, "attitude" law: the body's rate per attitude error [1/s].
    touchdown_leg
        the leg's extension l at touchdown [m].
    retract
        flight: the leg's retraction at mid-flight [m] (the loop's l bump, and foot clearance).
    l_min
        flight: the leg's path stays at or above this [m] (its joint stop is at 0): a leg
        still shortening at lift-off gets a smaller retraction.
    replan_until
        flight: the plan is made again from the measured state at every control instant
        until this long before its motion ends [s]; then followed as it is.
    hold, hold_fraction
        flight: the touchdown posture is reached ``hold`` [s] before the touchdown time and
        held, or ``hold_fraction`` of the flight if longer (the Moon's flights); at most half
        of it.
    loop_max
        flight: the loop's largest amplitude [rad] (a 90 deg turn needs ~3.4).
    edge_tilt
        a foot contact whose normal is tilted from the vertical by more than this [rad] is on
        a step's edge (a flat top's normal is vertical); the controller remembers the edge.
    edge_margin
        the foothold keeps the foot's centre this far [m] onto a remembered edge's higher
        step, or the foot's radius plus this far from it over the lower one
        (:func:`foothold_shift`).
    """

    k_speed: float = 0.2
    k_speed_i: float = 0.02
    stance_time0: float = 0.3
    k_height: float = 0.5
    k_thrust: float = 30.0
    thrust_speed: float = 4.0
    stroke0: float = 0.0
    stroke_max: float = 0.3
    stance_law: str = "momentum"
    k_momentum: float = 400.0
    k_momentum_p: float = 0.0
    k_attitude: float = 20.0
    touchdown_leg: float = 1.0
    retract: float = 0.85
    l_min: float = 0.1
    replan_until: float = 0.03
    hold: float = 0.12
    hold_fraction: float = 0.15
    loop_max: float = 4.0
    edge_tilt: float = 0.05
    edge_margin: float = 0.02


def foot_placement(
    v: float, v_cmd: float, stance_time: float, k_speed: float, offset: float = 0.0
) -> float:
    """Raibert's foot placement [m]: the foot's distance ahead of the centre of mass at
    touchdown, v T_s / 2 + k (v - v_cmd) + offset, for speed v [m/s] and stance duration
    T_s [s]; ``offset`` [m] is the integral term's (:attr:`GaitGains.k_speed_i`)."""
    return 0.5 * v * stance_time + k_speed * (v - v_cmd) + offset


def foothold_shift(
    x_foot: float, edges: Sequence[tuple[float, int]], radius: float, margin: float
) -> float:
    """The shift [m] of a planned foothold ``x_foot`` [m] that keeps a round foot of ``radius``
    [m] off the step edges met so far, 0 if it is clear of them all.

    ``edges``: (x of the edge [m], +1 if the higher step is on its +x side else -1). A foot
    whose centre lands less than ``radius`` beyond an edge, over the lower step, meets the
    higher step's corner: a contact normal tilted towards the horizontal, which a leg pushing
    down cannot load within the friction cone (the foot slides off the corner). The foothold
    is clear when its centre is at least ``margin`` onto the higher step or ``radius + margin``
    out over the lower one; otherwise it moves to the nearer of the two.
    """
    shift = 0.0
    for x_e, side in edges:
        u = side * (x_foot + shift - x_e)  # + onto the higher step
        if -(radius + margin) < u < margin:
            up, down = margin - u, -(radius + margin) - u
            shift += side * (up if abs(up) <= abs(down) else down)
    return shift


def next_stroke(stroke: float, apex: float, apex_cmd: float, gains: GaitGains) -> float:
    """The next stance's apex bias [m] (what the thrust aims above the command to make up for
    the losses its energy balance does not see) from this one's and the apex error, within
    [-stroke_max, stroke_max]."""
    s = stroke + gains.k_height * (apex_cmd - apex)
    return min(max(s, -gains.stroke_max), gains.stroke_max)


@dataclass
class StanceMomentumLaw:
    """The waist's rate set point in stance [rad/s]: psi_dot = k_p L / J_e + integral, the
    integral growing at k_i L / J_e per second, L the angular momentum about the centre of
    mass [kg m^2/s] and J_e the inertia [kg m^2] through which the hip turns the body against
    the leg. With the foot held by friction, the leg's angle moves with the centre of mass, so
    a faster waist turns the body back: dL/dt = -J_e d(psi_dot)/dt + (the ground's torque),
    which the integral drives to zero."""

    k_p: float
    k_i: float
    integral: float = field(default=0.0)

    def rate(self, L: float, J_e: float, dt: float) -> float:
        self.integral += self.k_i * L / J_e * dt
        return self.integral + self.k_p * L / J_e


def apex_of(y: float, vy: float, gravity: float) -> float:
    """The apex height [m] of a ballistic centre of mass at height y [m] rising at vy [m/s]."""
    return y + max(vy, 0.0) ** 2 / (2.0 * gravity)


def flight_time_to(y: float, vy: float, gravity: float, y_end: float) -> float:
    """Time [s] until a ballistic point at (y, vy) falls to y_end (the later root), NaN if
    never."""
    disc = vy * vy + 2.0 * gravity * (y - y_end)
    return math.nan if disc < 0 else (vy + math.sqrt(disc)) / gravity


def speed_profile(n: int, apex: float = 3.6, v: float = 1.0) -> list[HopCommand]:
    """n hop commands at apex ``apex`` [m]: forward speed 0, then ``v`` [m/s], then 0 again,
    a third of the hops each."""
    k = n // 3
    return (
        [HopCommand(apex, 0.0)] * k
        + [HopCommand(apex, v)] * k
        + [HopCommand(apex, 0.0)] * (n - 2 * k)
    )


__all__ = [
    "GaitGains",
    "HopCommand",
    "StanceMomentumLaw",
    "apex_of",
    "flight_time_to",
    "foot_placement",
    "foothold_shift",
    "next_stroke",
    "speed_profile",
]
