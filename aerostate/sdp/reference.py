"""The Clarabel reference solve of a certificate SDP given as data (:class:`~aerostate.sdp.SDPProblem`).

The structured solver (:mod:`aerostate.sdp.ipm`) is tested against this path: the same blocks
stated in cvxpy (one affine expression per block) and solved by Clarabel.
"""

from __future__ import annotations

import time
import warnings

import numpy as np

from ..errors import InvalidParameterError
from .problem import (
    SDPProblem,
    SDPResult,
    adjoint_P,
    all_blocks,
    primal_residual,
    rigorous_dual_bound,
    smat,
    svec_index,
    svec_map,
    verdict_of,
)

__all__ = ["CLARABEL_SETTINGS", "clarabel_solve", "solve_clarabel"]

#: Clarabel settings of every Clarabel solve in aerostate (the reference solve, the
#: synthesis, the L2-gain bound). One thread: on the 2-core development machine Clarabel's own
#: threads made the 12-state certificate 1.6x slower (6.1 s against 3.9 s, same margin to 4e-6)
#: and the synthesis 1.9x slower (5.1-5.3 s against 2.7-2.8 s, same effort bound to 3e-8);
#: measured 2026-12-18, docs/control.md section 7.
CLARABEL_SETTINGS: dict = {"max_threads": 1}


def clarabel_solve(problem, **settings) -> list[warnings.WarningMessage]:
    """Solve a ``cvxpy.Problem`` with Clarabel at :data:`CLARABEL_SETTINGS` (``settings`` over them),
    capturing the warnings it raises; returns them (the caller puts them in its result).

    Raises ``cvxpy.error.SolverError`` as cvxpy does.
    """
    import cvxpy as cp

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        problem.solve(solver=cp.CLARABEL, **{**CLARABEL_SETTINGS, **settings})
    return list(caught)


def solve_clarabel(problem: SDPProblem, **settings) -> SDPResult:
    """Solve the SDP with cvxpy and Clarabel (the reference path).

    The blocks are stated as numpy linear maps of the vectorised ``P_k`` (one affine cvxpy
    expression per block).

    Parameters
    ----------
    problem : SDPProblem
    **settings
        Passed to Clarabel through ``cvxpy.Problem.solve`` (over :data:`CLARABEL_SETTINGS`).

    Returns
    -------
    SDPResult
        ``"optimal"`` (Clarabel's optimal or reduced-accuracy optimal status, noted in
        ``message``), ``"infeasible"`` or ``"failed"`` (``SolverError`` or any other status).
        ``dual_bound`` comes from Clarabel's multipliers made exactly feasible.
    """
    import cvxpy as cp

    if not isinstance(problem, SDPProblem):
        raise InvalidParameterError("problem", type(problem).__name__, "pass an SDPProblem", "solve_clarabel")
    t0 = time.perf_counter()
    f, g = problem.f, problem.g
    iu, ju, scale = svec_index(f)
    m = iu.size
    S = svec_map(f)             # vec (row-major) of the symmetric matrix with svec p: S p
    p = cp.Variable((g, m))
    s = cp.Variable()
    idx, B, C, E, n_cond = all_blocks(problem)
    I = np.eye(f)

    def mat(expr):
        M = cp.reshape(expr, (f, f), order="C")
        return 0.5 * (M + M.T)

    cons = []
    for b in range(idx.shape[0]):
        expr = C[b].ravel() + (s * E[b].ravel() if np.any(E[b]) else 0)
        for j in range(2):
            q = idx[b, j]
            if q < 0:
                continue
            # row-major vec(B'P + PB) = (kron(B', I) + kron(I, B')) vec(P)
            K = (np.kron(B[b, j].T, I) + np.kron(I, B[b, j].T)) @ S
            expr = expr - K @ p[q]
        if problem.form == "margin" and b == idx.shape[0] - 1:
            cons.append(s >= -problem.floor)  # the floor block, stated as a scalar inequality
        else:
            cons.append(mat(expr) >> 0)
    prob = cp.Problem(cp.Minimize(s), cons)
    try:
        caught = clarabel_solve(prob, **settings)  # cvxpy's "may be inaccurate": in the status
        for w in caught:
            if not (issubclass(w.category, UserWarning) and "inaccurate" in str(w.message)):
                warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    except cp.error.SolverError as exc:
        return SDPResult("failed", None, np.nan, None, -np.inf, 0, time.perf_counter() - t0,
                         f"Clarabel raised: {exc}", "clarabel")
    st = prob.status
    iters = int(getattr(prob.solver_stats, "num_iters", 0) or 0)
    wall = time.perf_counter() - t0
    if st in (cp.INFEASIBLE, cp.INFEASIBLE_INACCURATE):
        return SDPResult("infeasible", "not_certified", np.nan, None, np.inf, iters, wall,
                         f"Clarabel status {st}", "clarabel")
    if st not in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE) or p.value is None or s.value is None:
        return SDPResult("failed", None, np.nan, None, -np.inf, iters, wall, f"Clarabel status {st}", "clarabel")
    P = smat(np.asarray(p.value), iu, ju, scale, f)
    val = float(s.value)
    # dual bound from Clarabel's multipliers (floor: a scalar multiplier times I/f on the f x f floor block)
    try:
        Z = np.empty_like(C)
        for b, con in enumerate(cons):
            dv = con.dual_value
            if problem.form == "margin" and b == idx.shape[0] - 1:
                Z[b] = float(dv) * I / f
            else:
                Z[b] = np.asarray(dv, dtype=float).reshape(f, f)
        GtZ = adjoint_P(idx, B, Z, g, f)
        bound = rigorous_dual_bound(problem, idx, C, E, Z, GtZ, n_cond)
    except (TypeError, ValueError):
        bound = -np.inf
    res = primal_residual(idx, B, C, E, P, val, f)
    verdict = verdict_of(problem, val)
    msg = "" if st == cp.OPTIMAL else f"Clarabel status {st} (reduced accuracy)"
    return SDPResult("optimal", verdict, val, P, bound, iters, wall, msg, "clarabel", res, val - bound)
