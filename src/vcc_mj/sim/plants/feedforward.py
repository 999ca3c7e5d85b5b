"""Computed-torque feed-forward of the velocity servos (``mujoco.feedforward``).

A velocity servo kv (u - q_dot) moves its joint only through its speed error: to accelerate the
joint at u_dot against a load it needs the error (M_eff u_dot + c_eff) / kv, and that error,
integrated along the run, is a position error that changes the path of the joints and so the
body angle (docs/servo_fidelity.md). The feed-forward adds the force the joint needs:

    tau_ff = M_eff u_dot + c_eff

where, the base dofs b being unforced (free flight), the actuated dofs a obey

    M_eff qdd_a + c_eff = tau_a,    M_eff = M_aa - M_ab M_bb^-1 M_ba,
                                    c_eff = c_a - M_ab M_bb^-1 c_b

(the Schur complement of MuJoCo's joint-space inertia M over the base dofs; c = ``qfrc_bias``:
Coriolis, centrifugal and gravity forces). With it the speed error e = u - q_dot of a joint
obeys M_eff e_dot = -kv e: it decays instead of being held up by the load.

It uses the simulated robot's own M and c -- a servo drive with a model of its robot -- never the
controller's reduced model; passive forces (``plant.joint_damping``, ``plant.friction``) are
faults of the plant and are not compensated. The force is the plant's, computed at each control
instant (``vcc_mj.sim.plants.mujoco.MujocoPlant``): an exported MJCF has the servos, not it.
"""

from __future__ import annotations

import mujoco
import numpy as np


class EffectiveDynamics:
    """M_eff and c_eff of the actuated dofs of a model, for B states at once.

    Parameters
    ----------
    model
        the compiled robot (its sparse inertia layout ``M_rownnz``, ``M_rowadr``,
        ``M_colind`` is the same for every run of a batch).
    actuated
        dofs of the actuated joints in input order (in ``qvel``); every other dof is unforced.
    """

    def __init__(self, model: mujoco.MjModel, actuated: np.ndarray) -> None:
        nv = int(model.nv)
        rows, cols, adr = [], [], []
        for i in range(nv):
            start = int(model.M_rowadr[i])
            for j in range(int(model.M_rownnz[i])):
                rows.append(i)
                cols.append(int(model.M_colind[start + j]))
                adr.append(start + j)
        self.nv = nv
        self.a = np.asarray(actuated, np.intp)
        self.b = np.array([i for i in range(nv) if i not in set(self.a.tolist())], np.intp)
        # where each dense entry (i, j) lives in the sparse lower triangle; nM (one past the
        # end, a zero appended at run time) where M has no entry
        nM = int(model.nM)
        self._where = np.full((nv, nv), nM, np.intp)
        self._where[rows, cols] = adr
        self._where[cols, rows] = adr
        a, b = self.a, self.b
        self._aa, self._ab, self._bb = (
            self._where[np.ix_(a, a)],
            self._where[np.ix_(a, b)],
            self._where[np.ix_(b, b)],
        )

        # the same addresses as plain ints, for one state on floats (:meth:`torque_one`)
        self._aa_list, self._ab_list, self._bb_list = (
            w.tolist() for w in (self._aa, self._ab, self._bb)
        )
        self._a_list, self._b_list = self.a.tolist(), self.b.tolist()

    def dense(self, M: np.ndarray) -> np.ndarray:
        """Dense joint-space inertia (B, nv, nv) of MuJoCo's sparse lower triangle ``M`` (B, nM)
        (what :func:`mujoco.mj_fullM` gives for one MjData)."""
        return _padded(M)[:, self._where]

    def __call__(self, M: np.ndarray, bias: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """M_eff (B, na, na) and c_eff (B, na) of states with sparse inertia ``M`` (B, nM) and
        bias forces ``bias`` (B, nv)."""
        Mp = _padded(M)
        a, b = self.a, self.b
        M_aa, M_ab, M_bb = Mp[:, self._aa], Mp[:, self._ab], Mp[:, self._bb]
        rhs = np.concatenate([np.swapaxes(M_ab, 1, 2), bias[:, b, None]], axis=2)
        X = np.linalg.solve(M_bb, rhs)  # M_bb^-1 [M_ba, c_b]
        reduced = M_ab @ X
        na = len(a)
        return M_aa - reduced[:, :, :na], bias[:, a] - reduced[:, :, na]

    def torque(self, M: np.ndarray, bias: np.ndarray, u_dot: np.ndarray) -> np.ndarray:
        """tau_ff = M_eff u_dot + c_eff (B, na) [N m or N] for joint accelerations u_dot (B, na)."""
        M_eff, c_eff = self(M, bias)
        return np.einsum("bij,bj->bi", M_eff, u_dot) + c_eff

    def torque_one(self, M: list[float], bias: list[float], u_dot: list[float]) -> list[float]:
        """:meth:`torque` of one state on plain floats: M (nM,), bias (nv,) and u_dot (na,) as
        lists; the same formula, without numpy's ~1 us per operation on arrays of one run (the
        single run pays it at every control instant). M_bb is symmetric positive definite, so
        Gaussian elimination needs no pivoting. tests/test_feedforward.py holds it to
        :meth:`torque`."""
        Mp = [*M, 0.0]
        ab = [[Mp[k] for k in row] for row in self._ab_list]  # (na, nb)
        bb = [[Mp[k] for k in row] for row in self._bb_list]  # (nb, nb)
        nb, na = len(bb), len(ab)
        # X = M_bb^-1 [M_ba, c_b]: rows of the augmented system, eliminated in place
        rows = [[*bb[i], *(ab[j][i] for j in range(na)), bias[self._b_list[i]]] for i in range(nb)]
        for k in range(nb):
            pivot = rows[k]
            inv = 1.0 / pivot[k]
            for i in range(k + 1, nb):
                f = rows[i][k] * inv
                if f:
                    ri = rows[i]
                    for j in range(k, nb + na + 1):
                        ri[j] -= f * pivot[j]
        X = [[0.0] * (na + 1) for _ in range(nb)]
        for i in reversed(range(nb)):
            ri = rows[i]
            for c in range(na + 1):
                acc = ri[nb + c]
                for j in range(i + 1, nb):
                    acc -= ri[j] * X[j][c]
                X[i][c] = acc / ri[i]
        tau = []
        for i in range(na):
            abi = ab[i]
            c_eff = bias[self._a_list[i]] - sum(abi[j] * X[j][na] for j in range(nb))
            t = c_eff
            for c in range(na):
                m_eff = Mp[self._aa_list[i][c]] - sum(abi[j] * X[j][c] for j in range(nb))
                t += m_eff * u_dot[c]
            tau.append(t)
        return tau


def _padded(M: np.ndarray) -> np.ndarray:
    """M (B, nM) with a zero appended to each row: the value of the entries M does not store."""
    return np.concatenate([M, np.zeros((M.shape[0], 1))], axis=1)


__all__ = ["EffectiveDynamics"]
