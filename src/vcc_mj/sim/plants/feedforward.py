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

import functools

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
        self._torque_one_source = _elimination_source(
            self._aa_list, self._ab_list, self._bb_list, self._a_list, self._b_list, nM
        )
        #: :meth:`torque` of one state on plain floats, ``torque_one(M, bias, u_dot)`` with M
        #: (nM,), bias (nv,) and u_dot (na,) as lists -> [tau_i]: the same formula without
        #: numpy's ~1 us per operation on arrays of one run (the single run pays it at every
        #: control instant). M_bb is symmetric positive definite, so Gaussian elimination needs
        #: no pivoting; it is written out once per model as straight-line Python on local
        #: variables (:func:`_elimination_source`: ~10 us a call as loops over lists, ~1 us
        #: written out). tests/test_feedforward.py holds it to :meth:`torque`.
        self.torque_one = _compile(self._torque_one_source)
        self._torque_columns_source = _elimination_source(
            self._aa_list, self._ab_list, self._bb_list, self._a_list, self._b_list, nM,
            arrays=True,
        )  # fmt: skip
        self._torque_columns = _compile(self._torque_columns_source)

    def __getstate__(self) -> dict:  # the generated functions are written anew
        return {
            k: v for k, v in self.__dict__.items() if k not in ("torque_one", "_torque_columns")
        }

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self.torque_one = _compile(self._torque_one_source)
        self._torque_columns = _compile(self._torque_columns_source)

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
        """tau_ff = M_eff u_dot + c_eff (B, na) [N m or N] for joint accelerations u_dot (B, na):
        :meth:`torque_one`'s elimination on the columns of B states (a batch's 3 x 3 solves
        through ``np.linalg.solve`` cost ~1 us each; this is ~50 numpy operations for all B),
        bit for bit what :meth:`torque_one` gives each state."""
        cols = self._torque_columns(
            np.ascontiguousarray(M.T), np.ascontiguousarray(bias.T), np.ascontiguousarray(u_dot.T)
        )
        return np.stack(cols, axis=1)


def _elimination_source(
    aa: list[list[int]],
    ab: list[list[int]],
    bb: list[list[int]],
    a: list[int],
    b: list[int],
    nM: int,
    *,
    arrays: bool = False,
) -> str:
    """Python source of ``torque_one(M, bias, u_dot)`` for one model: tau_ff = M_eff u_dot +
    c_eff with X = M_bb^-1 [M_ba, c_b] by Gaussian elimination of the augmented rows (no
    pivoting: M_bb is SPD) and back substitution, every operation in the order a loop over the
    rows and columns does it (so the result is the loop's to the bit), with the entries M does
    not store as 0.0. ``aa``, ``ab``, ``bb``: addresses in M of the blocks (nM: no entry).
    ``arrays``: the same operations on arrays of B states (M[k], bias[k], u_dot[c] columns):
    without the test that skips a zero factor (a zero factor subtracts 0.0, which leaves the
    row's finite entries as they are), so each state's result is the floats' to the bit."""
    nb, na = len(bb), len(ab)
    w = nb + na + 1  # augmented row: M_bb | M_ba | c_b

    def m(k: int) -> str:
        return "0.0" if k == nM else f"M[{k}]"

    lines = ["def torque_one(M, bias, u_dot):"]
    emit = lines.append
    for i in range(nb):
        row = [m(k) for k in bb[i]] + [m(ab[c][i]) for c in range(na)] + [f"bias[{b[i]}]"]
        for j, v in enumerate(row):
            emit(f"    r{i}_{j} = {v}")
    for k in range(nb):  # eliminate column k below the pivot (column k itself is not read again)
        if k + 1 < nb:
            emit(f"    inv = 1.0 / r{k}_{k}")
        for i in range(k + 1, nb):
            emit(f"    f = r{i}_{k} * inv")
            pad = "    " if arrays else "        "
            if not arrays:
                emit("    if f:")
            for j in range(k + 1, w):
                emit(f"{pad}r{i}_{j} = r{i}_{j} - f * r{k}_{j}")
    for i in reversed(range(nb)):  # back substitution: x{i}_{c} = X[i][c]
        for c in range(na + 1):
            terms = "".join(f" - r{i}_{j} * x{j}_{c}" for j in range(i + 1, nb))
            emit(f"    x{i}_{c} = (r{i}_{nb + c}{terms}) / r{i}_{i}")
    out = []
    for i in range(na):

        def reduced(c: int, i: int = i) -> str:  # sum over the base dofs, as sum() adds them
            return "(0.0" + "".join(f" + {m(ab[i][j])} * x{j}_{c}" for j in range(nb)) + ")"

        emit(f"    t{i} = bias[{a[i]}] - {reduced(na)}")
        for c in range(na):
            emit(f"    t{i} = t{i} + ({m(aa[i][c])} - {reduced(c)}) * u_dot[{c}]")
        out.append(f"t{i}")
    emit(f"    return [{', '.join(out)}]")
    return "\n".join(lines) + "\n"


@functools.lru_cache(maxsize=64)
def _compile(source: str):
    """The function ``torque_one`` of the source (one per model's source: compiling costs
    ~0.4 ms, a run's setup; the function keeps no state, so runs share it)."""
    namespace: dict = {}
    exec(compile(source, "<torque_one>", "exec"), namespace)
    return namespace["torque_one"]


def _padded(M: np.ndarray) -> np.ndarray:
    """M (B, nM) with a zero appended to each row: the value of the entries M does not store."""
    return np.concatenate([M, np.zeros((M.shape[0], 1))], axis=1)


__all__ = ["EffectiveDynamics"]
