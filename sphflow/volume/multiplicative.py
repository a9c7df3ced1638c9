"""Multiplicative fixed-point iteration for A V = b:  V_i <- V_i b_i / (A V)_i.

FORMULATION.md names it "worth offering": for a positive A (W >= 0) and b > 0 it keeps every
V_i > 0 (no negative volumes, whatever A's definiteness).  Near the solution the error obeys
e <- (I - diag(V / b) A) e.  The rows of A diag(V) sum to b_i there, so by Gershgorin the
eigenvalues of diag(V / b) A lie in [-1, 1] and, for a positive definite A and V > 0, in
(0, 1]: it converges (locally) whenever A is positive definite and the solution is
positive, with factor 1 - lambda_min(diag(V/b) A) set
by the zig-zag modes.  That is slower than damped Jacobi (whose step omega / W(0), omega 0.6 to
0.65, is about 1.6x larger than V on a 2D lattice at eta = 1.2): 358 against 139 (omega 0.6) and
142 (omega auto) iterations on the 100 x 100 perturbed test lattice.  For an indefinite A (M4 in 2D, eta >= 1.5), or when the
solution itself has negative entries, it cannot converge: V stays positive and the result
says "max_iter reached" or "diverged".
"""
from dataclasses import dataclass

import numpy as np
from numba import njit, prange

from ..registry import SOLVERS
from ._base import (DIVERGENCE, SolverConfig, VolumeSolver, as_vector, csr_arrays, finish,
                    max_abs, residual, row_dot)


@dataclass
class MultiplicativeConfig(SolverConfig):
    name: str = "multiplicative"
    max_iter: int = 2000


@njit(parallel=True, cache=True)
def multiplicative_kernel(indptr, indices, data, b, v, max_iter, tol, divergence, history):
    """Iterate in place; returns (iterations, status 0 / 1 max_iter / 2 diverged / 4 A V <= 0)."""
    n = b.size
    y = np.empty(n)
    r = np.empty(n)
    it = 0
    while True:
        bad = 0
        for i in prange(n):
            s = row_dot(indptr, indices, data, v, i)
            y[i] = s
            r[i] = b[i] - s
            if not s > 0.0:
                bad += 1
        res = max_abs(r)
        history[it] = res
        if res <= tol:
            return it, 0
        if not res <= divergence * history[0]:
            return it, 2
        if bad > 0:
            return it, 4
        if it == max_iter:
            return it, 1
        for i in prange(n):
            v[i] *= b[i] / y[i]
        it += 1


@SOLVERS.register("multiplicative", MultiplicativeConfig)
class Multiplicative(VolumeSolver):
    """V <- V b / (A V) (see the module docstring)."""

    def solve(self, problem, v0):
        cfg = self.cfg
        indptr, indices, data = csr_arrays(problem.A)
        v = as_vector(v0, problem.n)
        b = np.ascontiguousarray(problem.b, dtype=np.float64)
        if not ((v > 0).all() and (b > 0).all()):
            return finish(v, 0, 2, [residual(problem.A, v, b)], problem, cfg.tol,
                          reason="the multiplicative update needs V > 0 and b > 0")
        history = np.empty(int(cfg.max_iter) + 1)
        it, status = multiplicative_kernel(indptr, indices, data, b, v, int(cfg.max_iter),
                                           float(cfg.tol), DIVERGENCE, history)
        reason = "A V not positive (the kernel sum of a row vanished)" if status == 4 else None
        return finish(v, it, status, history[:it + 1], problem, cfg.tol, reason=reason)
