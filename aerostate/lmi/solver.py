"""The SDP behind a certificate, stated with cvxpy and solved by Clarabel.

What enters: an LPV model, a rate box, a certificate grid of spans, the decay rate, the
amplification bound (or None: minimise it) and the acceleration bound. What leaves: an
:class:`SDPSolution` (status, the Lyapunov matrices at the grid spans, the optimal margin
or bound, solver diagnostics). The conditions are those of
:mod:`aerostate.lmi.certificate` at the sample points described in :func:`solve_clarabel`;
:func:`aerostate.lmi.certify` turns a solution into a re-checked certificate.
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from .lpvmodel import LPVModel

__all__ = ["SDPSolution", "rate_vertices", "sample_points", "solve_clarabel"]


@dataclass(frozen=True)
class SDPSolution:
    """Outcome of one SDP solve (before the dense re-check).

    Attributes
    ----------
    status : str
        ``"feasible"`` (grid conditions satisfied with the margin), ``"infeasible"`` or
        ``"solver_failed"``.
    message : str
    gamma : float or None
        The amplification bound used (the minimised one in the gamma form).
    grid_margin : float
        The optimal margin ``s`` of the margin form when not feasible (NaN otherwise).
    info : dict
        Solver name, status, time, problem size, ``grid_margin`` / ``gamma_min``.
    P : ndarray (g, f, f) or None
        Lyapunov matrices at the grid spans of a feasible solve.
    """

    status: str
    message: str
    gamma: float | None
    grid_margin: float
    info: dict
    P: NDArray[np.float64] | None = field(default=None, repr=False)


def rate_vertices(r_lo: float, r_hi: float) -> NDArray[np.float64]:
    """Vertices ``(v1, v2)`` of a triangle containing ``{(r, r^2) : r in [r_lo, r_hi]}``.

    >>> rate_vertices(0.0, 2.0).tolist()
    [[0.0, 0.0], [2.0, 4.0], [1.0, 0.0]]
    """
    r_lo, r_hi = float(r_lo), float(r_hi)
    v = [(r_lo, r_lo**2), (r_hi, r_hi**2), (0.5 * (r_lo + r_hi), r_lo * r_hi)]
    out: list[tuple[float, float]] = []
    for p in v:
        if not any(abs(p[0] - q[0]) < 1e-15 and abs(p[1] - q[1]) < 1e-15 for q in out):
            out.append(p)
    return np.asarray(out, dtype=float)


def _sym_basis(f: int) -> NDArray[np.float64]:
    """``S`` with ``vec(P) = S p`` (row-major ``vec``) for the ``f (f+1)/2`` free entries of a symmetric ``P``."""
    iu = np.triu_indices(f)
    S = np.zeros((f * f, iu[0].size))
    j = np.arange(iu[0].size)
    S[iu[0] * f + iu[1], j] = 1.0
    S[iu[1] * f + iu[0], j] = 1.0
    return S


def _lyap_map(A: NDArray, S: NDArray) -> NDArray:
    """Matrix of ``p -> vec(A' P + P A)`` (row-major ``vec``)."""
    f = A.shape[0]
    I = np.eye(f)
    return (np.kron(A.T, I) + np.kron(I, A.T)) @ S


def sample_points(g: NDArray, interior: int = 1) -> list[tuple[float, int, float, list[tuple[int, int]]]]:
    """Where the LMIs of a piecewise-affine Lyapunov matrix on the grid ``g`` are imposed.

    Every grid span with each neighbouring slope, and ``interior`` points inside each interval
    (the matrix there is the affine combination of its two ends). Returns
    ``(span, k, t, slopes)``: the matrix is ``(1 - t) X_k + t X_{k+1}`` and ``slopes`` lists the
    ``(i, j)`` pairs whose ``(X_j - X_i) / (g_j - g_i)`` is ``dX/dL`` there.

    >>> [(L, k, t, sl) for L, k, t, sl in sample_points(np.array([0.0, 1.0]))]
    [(0.0, 0, 0.0, [(0, 1)]), (1.0, 1, 0.0, [(0, 1)]), (0.5, 0, 0.5, [(0, 1)])]
    """
    n_g = g.size
    samples = []
    for k in range(n_g):
        sl = ([(k - 1, k)] if k > 0 else []) + ([(k, k + 1)] if k < n_g - 1 else [])
        samples.append((float(g[k]), k, 0.0, sl))
    for k in range(n_g - 1):
        for t in np.arange(1, interior + 1) / (interior + 1):
            samples.append((float(g[k] + t * (g[k + 1] - g[k])), k, float(t), [(k, k + 1)]))
    return samples


def solve_clarabel(model: LPVModel, rates, g: NDArray, decay: float, gamma: float | None, acceleration: float,
                   margin: float, interior: int = 1, floor: float = 1.0) -> SDPSolution:
    """One SDP on the sample points (grid spans with each neighbouring slope, ``interior`` points per interval).

    With a given ``gamma``: minimise the margin ``s`` with every condition ``<= s I`` and
    ``s >= -floor`` (always feasible; certified iff ``s < -margin``). Posing the margin as the
    objective, rather than a pure feasibility problem, keeps Clarabel on a strictly feasible
    problem: the feasibility form ended in ``SolverError`` on most infeasible cases
    (measured: 8 of 8 ASAPP boxes beyond the limit) instead of a certificate of
    infeasibility. ``s`` also measures how far from a certificate a case is, which the
    rate-limit search uses. The floor stops the solver pushing ``P`` to extremes once a
    comfortable margin is reached (a smaller ``P`` swing between grid spans passes the
    dense re-check more often).

    With ``gamma=None``: minimise ``t`` with ``I <= P <= t I`` and the conditions
    ``<= -margin I`` (the smallest amplification bound on this grid, e.g. of the frozen wing).

    The conditions are numpy linear maps of the vectorised ``P`` so that cvxpy compiles one
    affine expression per LMI.
    """
    import cvxpy as cp

    f = model.free_states
    w = model.omega_ref
    n_g = g.size
    minimise = gamma is not None
    verts = rate_vertices(*rates)
    accs = (0.0,) if acceleration == 0 else (-acceleration, acceleration)
    S = _sym_basis(f)
    m = S.shape[1]
    p = cp.Variable((n_g, m))
    s = cp.Variable()
    I = np.eye(f)
    a_s = decay / w

    def mat(expr):
        M = cp.reshape(expr, (f, f), order="C")
        return 0.5 * (M + M.T)

    cons = []
    for k in range(n_g):
        Pk = mat(S @ p[k])
        cons += [Pk >> I, Pk << (gamma * I if minimise else s * I)]
    count = 0
    for L, k, t, sl in sample_points(g, interior):
        c = model.rate_polynomial(L)[:, :f, :f] / w
        pk = p[k] if t == 0 else (1 - t) * p[k] + t * p[k + 1]
        slopes = [S @ (p[j] - p[i]) / (g[j] - g[i]) for i, j in sl]
        for v1, v2 in verts:
            for a in accs:
                A = c[0] + v1 * c[1] + v2 * c[2] + a * c[3]
                base = (_lyap_map(A, S) + 2 * a_s * S) @ pk
                for Sl in (slopes if v1 != 0 else slopes[:1]):
                    cons.append(mat(base + (v1 / w) * Sl) << (s * I if minimise else -margin * I))
                    count += 1
    prob = cp.Problem(cp.Minimize(s), cons + ([s >= -floor] if minimise else []))
    info = {"solver": "CLARABEL", "states": f, "grid_spans": n_g, "lmis": count, "lmi_size": f,
            "variables": n_g * m + 1}
    t0 = time.perf_counter()
    try:
        with warnings.catch_warnings(record=True) as caught:   # kept in the result, not printed
            warnings.simplefilter("always")
            prob.solve(solver=cp.CLARABEL)
        info["warnings"] = [str(w.message) for w in caught]
    except cp.error.SolverError as exc:
        info.update(status="SolverError", solve_time=time.perf_counter() - t0, grid_margin=None)
        return SDPSolution("solver_failed", f"Clarabel raised: {exc}", gamma, np.nan, info)
    sval = None if s.value is None else float(s.value)
    info.update(status=str(prob.status), solve_time=time.perf_counter() - t0,
                grid_margin=sval if minimise else None, gamma_min=None if minimise else sval,
                formulation="minimise margin" if minimise else "minimise gamma")
    if not minimise and sval is not None:
        gamma = sval
    st = prob.status
    if st in (cp.INFEASIBLE, cp.INFEASIBLE_INACCURATE) and not minimise:
        return SDPSolution("infeasible", f"no piecewise-affine P on {n_g} grid spans with I <= P <= {gamma:g} I "
                           f"satisfies the conditions (solver status {st})", gamma, np.nan, info)
    if st not in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE) or p.value is None:
        return SDPSolution("solver_failed", f"solver status {st}", gamma, np.nan, info)
    if minimise and sval >= -margin:
        return SDPSolution("infeasible", f"no piecewise-affine P on {n_g} grid spans with I <= P <= {gamma:g} I "
                           f"satisfies the conditions: best grid margin {sval:.3g} >= 0", gamma, sval, info)
    Pv = np.asarray([(S @ p.value[k]).reshape(f, f) for k in range(n_g)])
    msg = "" if st == cp.OPTIMAL else "solver reported reduced accuracy; verified by the dense check"
    return SDPSolution("feasible", msg, gamma, np.nan, info, Pv)
