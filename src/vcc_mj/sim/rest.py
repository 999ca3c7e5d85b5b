"""Runs that are done leave a batch: at rest in their final segment, a run's state is its state
at the end of the run.

A batch steps every run to ``simulation.T``; a run that converged within seconds and holds its
target would be stepped for the rest of it, and the whole batch with it. :class:`Settling`
watches the runs at every supervised instant (:func:`vcc_mj.sim.loop.run`'s ``settling``):

* **converged time**: the first instant from which a run holds its final segment (the schedule
  has nothing more to do: its last segment runs to T without an event, or it holds) with every
  coordinate within the supervisor's tolerance (:meth:`Tolerance.within`, the one definition of
  "at the target"), without leaving it again before the run ends (``converged_time``; NaN for
  a run that ends off target);
* **at rest**: a run in its final segment whose inputs and state rates are so small that over
  the time left to T they can move no coordinate by more than ``rest_tol``:
  ``max(max_i |u_i|, max_j |q_dot_j|) (T - t) <= rest_tol``. Its state at T is then its state
  now, to rest_tol (the final segment's law decays: the rates only fall from here), and the
  rest of its run would change none of its metrics (peak input, joint path, N excursion, P2
  margin, saturation count) by more than that. It leaves the batch now, at its state, with its
  end time T (``rest_time``: when it left), and the batch steps only the runs still going.

``rest_tol`` is 1e-10 [rad, m] by default, a tenth of the tolerance at which pinned angles and
lengths are compared (1e-9, tests/pins.py), so a row is the row of the same run stepped to T. It
cannot be much smaller: a fixed-step integrator's state stops changing once |u| h is below half
a spacing of floating-point numbers at q (|u| ~ 4e-13 rad/s at |q| ~ 5 rad and h = 1 ms), while
a coordinate near zero (the body angle at its target) still takes those steps, ~1e-11 rad over
the 30 s of a run.
A run carrying angular momentum keeps turning (its body rate is not zero): it never rests. The
rates are the plant's (``plant.rates``): q_dot = B(q) u on the reduced model; on MuJoCo every
velocity of ``qvel``, the free base's translation included, whose drift (MuJoCo's integration
error of the momentum) the centre-of-mass read-out integrates -- the MuJoCo runs measured so far
keep such a drift above the bound and are stepped to T.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .arrays import row_max
from .supervisor import Supervisor

#: largest move [rad or m] a run at rest could still make before T: a tenth of the pins' 1e-9
REST_TOL = 1e-10


class Settling:
    """Converged times and the runs at rest of one batch (see the module docstring).

    Parameters
    ----------
    B
        runs of the batch.
    rest_tol
        the largest move [rad or m] the runs leaving at rest could still make before T; None:
        no run leaves early (converged times are still recorded).
    """

    def __init__(self, B: int, rest_tol: float | None = REST_TOL) -> None:
        self.rest_tol = None if rest_tol is None else float(rest_tol)
        #: first instant of the run's final stretch within tolerance [s] (NaN: none)
        self.converged_time = np.full(B, np.nan)
        #: when the run left the batch at rest [s] (NaN: it was stepped to its end)
        self.rest_time = np.full(B, np.nan)
        self._key: tuple | None = None
        self._final_idx = np.zeros(0, int)

    def observe(
        self, plant: Any, sup: Supervisor, t: np.ndarray, q: np.ndarray, u: np.ndarray
    ) -> np.ndarray:
        """At one instant, after the inputs u (B, n_u) were applied at the true states q
        (B, n_q) and times t (B,): note the converged times of the active runs and return those
        at rest (indices), which the caller ends (:meth:`Plant.skip_to_end`, ``sup.finish``)."""
        idx = sup.active_indices()
        if not len(idx):
            return idx
        f = self._final(sup, idx)
        if not len(f):
            return f
        within = sup.tolerance.within(sup.errors(q[f]))
        ct = self.converged_time
        ct[f[within & np.isnan(ct[f])]] = t[f[within & np.isnan(ct[f])]]
        ct[f[~within]] = np.nan
        if self.rest_tol is None:
            return f[:0]
        left = sup.T - t[f]
        # a run at its end ends anyway (not "at rest"); the others when they cannot move
        cand = (left > 1e-12) & (row_max(np.abs(u[f])) * left <= self.rest_tol)
        if not cand.any():
            return f[:0]
        c = f[cand]
        rates = np.abs(plant.rates(c, u))
        rest = c[row_max(rates) * left[cand] <= self.rest_tol]
        self.rest_time[rest] = t[rest]
        return rest

    def _final(self, sup: Supervisor, idx: np.ndarray) -> np.ndarray:
        """The runs of idx in their final segment (holding, or running to T without an event),
        kept while the active runs, their segments and holds stay the same."""
        key = (idx, int(sup.segment_count.sum()), int(sup.holding.sum()))
        if self._key is not None and self._key[0] is key[0] and self._key[1:] == key[1:]:
            return self._final_idx
        final = sup.holding[idx] | (sup.t_end[idx] >= sup.T - 1e-12)
        f = idx[final]
        f = f[np.array([sup.segments[i].event is None or sup.holding[i] for i in f], bool)]
        self._key, self._final_idx = key, f
        return f

    def conclude(self, sup: Supervisor) -> None:
        """The converged times of runs that ended off target are NaN; the supervisor's
        ``converged_time`` takes them where it has none of its own (``stop_when_converged``)."""
        off = np.array([sup.outcome(i)[0] != "converged" for i in range(sup.B)], bool)
        self.converged_time[off] = np.nan
        own = np.isnan(sup.converged_time)
        sup.converged_time[own] = self.converged_time[own]


__all__ = ["REST_TOL", "Settling"]
