"""The DDMPC's QP solvers behind one interface (no ROS): ``solve(g, b)`` of
``min 1/2 h'Ph + g'h``, ``A h = b``, ``lower <= C h <= upper``, with ``P``, ``A``, ``C`` and the
bounds fixed at construction (only the linear term and the equality right-hand side change from
step to step), warm started from the previous solve.
"""
from __future__ import annotations

import numpy as np
import proxsuite

__all__ = ["ProxsuiteSolver", "DaqpSolver", "SOLVERS"]


class ProxsuiteSolver:
    """proxsuite's dense ProxQP, warm started from the previous solution."""

    def __init__(self, P, A, C, lower, upper, *, eps_abs: float, max_iter: int):
        self.P, self.A, self.C, self.lower, self.upper = P, A, C, lower, upper
        self.qp = proxsuite.proxqp.dense.QP(P.shape[0], A.shape[0], C.shape[0])
        self.qp.settings.eps_abs = eps_abs
        self.qp.settings.eps_rel = 0.0
        self.qp.settings.max_iter = max_iter
        self.qp.settings.verbose = False
        self._solved_once = False

    def solve(self, g, b):
        """(h or None, solver status, iterations) of ``min 1/2 h'Ph + g'h``, ``A h = b``,
        ``lower <= C h <= upper``."""
        if not self._solved_once:
            # proxsuite 0.8 dense: update() before the first solve() with a warm start from the
            # previous result crashes; the first solve runs from init() without a guess.
            self.qp.settings.initial_guess = proxsuite.proxqp.InitialGuess.NO_INITIAL_GUESS
            self.qp.init(self.P, g, self.A, b, self.C, self.lower, self.upper)
            self.qp.solve()
            self._solved_once = True
            self.qp.settings.initial_guess = \
                proxsuite.proxqp.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
        else:
            self.qp.update(g=g, b=b)
            self.qp.solve()
        info = self.qp.results.info
        status = str(info.status).split(".")[-1]
        h = np.array(self.qp.results.x)
        ok = status == "PROXQP_SOLVED" and np.all(np.isfinite(h))
        return (h if ok else None), status, int(info.iter)


class DaqpSolver:
    """DAQP (dual active set) on the same QP: equalities and the two-sided inequalities as one
    constraint stack (equalities marked active and immutable); its workspace keeps the working
    set from solve to solve (the warm start)."""

    EQUALITY = 5  # DAQP's sense bits: ACTIVE (1) | IMMUTABLE (4)

    def __init__(self, P, A, C, lower, upper, *, eps_abs: float, max_iter: int):
        import daqp  # optional: only when selected

        self.m_eq = A.shape[0]
        self.A = np.vstack([A, C])
        self.lower = np.concatenate([np.zeros(self.m_eq), lower])
        self.upper = np.concatenate([np.zeros(self.m_eq), upper])
        sense = np.concatenate([np.full(self.m_eq, self.EQUALITY), np.zeros(C.shape[0])])
        self.model = daqp.Model()
        self.model.setup(P, np.zeros(P.shape[0]), self.A, self.upper, self.lower,
                         sense.astype(np.int32))
        self.model.settings = {"iter_limit": max_iter}  # eps_abs: DAQP's own

    def solve(self, g, b):
        self.lower[:self.m_eq] = b
        self.upper[:self.m_eq] = b
        self.model.update(f=g, bupper=self.upper, blower=self.lower)
        x, _, flag, info = self.model.solve()
        h = np.array(x)
        ok = flag == 1 and np.all(np.isfinite(h))
        status = "DAQP_SOLVED" if flag == 1 else f"DAQP_EXITFLAG_{flag}"
        return (h if ok else None), status, int(info["iterations"])


# DdmpcConfig.solver -> its adapter
SOLVERS = {"proxsuite": ProxsuiteSolver, "daqp": DaqpSolver}
