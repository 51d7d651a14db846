"""A structured interior-point solver for the rate-limit certificate SDPs (:mod:`aerostate.lmi.formulation`).

:func:`solve_structured` solves an :class:`~aerostate.sdp.SDPProblem` with a primal-dual
interior-point method on the homogeneous self-dual embedding (Nesterov-Todd scaling per
block, Mehrotra predictor-corrector) whose Newton systems are reduced to the Schur complement
``M`` on the unknowns ``(svec P_k, s)``. ``M`` is formed from Kronecker-structured products of
``f x f`` matrices (numpy stacks, one matrix product per pair of grid spans), is block
tridiagonal in the grid spans with one dense border row for ``s``, and is factorised by a
block Cholesky. docs/sdp-solver.md describes the method, the measurements behind the design
and its limits. It returns an :class:`~aerostate.sdp.SDPResult` and never falls back to
another solver: a caller that wants a fallback looks at ``status`` and says so.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray
from scipy.linalg.lapack import dpotrf as _potrf
from scipy.linalg.lapack import dtrtrs as _trtrs

from ..errors import InvalidParameterError
from ..threads import blas_threads
from .problem import (SHIFTS, SQRT2, STALL, TINY_STEP, SDPProblem, SDPResult, all_blocks, rigorous_dual_bound, primal_residual, smat, svec_index, verdict_of)

__all__ = ["solve_structured"]

log = logging.getLogger(__name__)


class _Kernel:
    """The linear maps of one problem: ``G x``, ``G' Z`` and the Schur complement ``G' (V (x) V) G``.

    Conic form (as CVXOPT's ``conelp``): minimise ``c' x`` subject to ``G x + S = h``,
    ``S >= 0`` blockwise, with ``x = (svec P_0, ..., svec P_{g-1}, s)``, ``h_b = C_b`` and
    ``G_b x = sum_q (B_bq' P_q + P_q B_bq) - s E_b``.
    """

    def __init__(self, problem: SDPProblem) -> None:
        idx, B, C, E, n_cond = all_blocks(problem)
        f, g = problem.f, problem.g
        self.f, self.g = f, g
        self.iu, self.ju, self.scale = svec_index(f)
        self.m = m = self.iu.size
        self.n = g * m + 1
        self.idx, self.B, self.C, self.E, self.n_cond = idx, B, C, E, n_cond
        self.Bt = np.swapaxes(B, 2, 3).copy()
        self.nb = nb = idx.shape[0]
        self.withE = np.flatnonzero(np.any(E != 0, axis=(1, 2)))
        self.degree = nb * f
        # scatter of the 2 nb terms onto the variables (row g collects the empty terms)
        flat = np.where(idx >= 0, idx, g).ravel()
        self.onehot = np.zeros((g + 1, 2 * nb))
        self.onehot[flat, np.arange(2 * nb)] = 1.0
        self.onehot = self.onehot[:g]
        self.term_q = idx
        # pairs of terms within a block, oriented so that the row variable <= the column variable
        pairs = []
        for b in range(nb):
            terms = [j for j in (0, 1) if idx[b, j] >= 0]
            for ia, a in enumerate(terms):
                for c in terms[ia:]:
                    qa, qc = int(idx[b, a]), int(idx[b, c])
                    pairs.append((qa, qc, b, a, c) if qa <= qc else (qc, qa, b, c, a))
        pairs.sort()
        pr = np.array(pairs, dtype=np.intp).reshape(-1, 5)
        self.pair_block = pr[:, 2]
        self.B1 = B[pr[:, 2], pr[:, 3]]
        self.B2T = self.Bt[pr[:, 2], pr[:, 4]]
        keys = pr[:, :2]
        self.targets = []  # (row q, col q, slice of pairs)
        start = 0
        for i in range(1, len(pairs) + 1):
            if i == len(pairs) or tuple(keys[i]) != tuple(keys[start]):
                self.targets.append((int(keys[start, 0]), int(keys[start, 1]), slice(start, i)))
                start = i
        self.tridiagonal = all(c - r <= 1 for r, c, _ in self.targets)
        # flat indices (i, j) and (j, i) of the svec entries, and the svec weights (see schur)
        i, j = self.iu, self.ju
        self.ij, self.ji = i * f + j, j * f + i
        cvec = np.where(i == j, 0.5, 1.0 / SQRT2)
        self.cc2 = 2.0 * cvec[:, None] * cvec[None, :]
        self.c = np.zeros(self.n)
        self.c[-1] = 1.0
        self.hnorm = np.linalg.norm(C, axis=(1, 2))

    # -- vectors ------------------------------------------------------------------
    def smat(self, v: NDArray) -> NDArray:
        return smat(v, self.iu, self.ju, self.scale, self.f)

    def svec(self, X: NDArray) -> NDArray:
        return X[..., self.iu, self.ju] * self.scale

    def G(self, x: NDArray) -> NDArray:
        """``G x`` as a stack (nb, f, f)."""
        f, g = self.f, self.g
        Pe = np.concatenate([self.smat(x[:-1].reshape(g, self.m)), np.zeros((1, f, f))])
        out = -x[-1] * self.E
        for j in range(2):
            T = self.Bt[:, j] @ Pe[np.where(self.idx[:, j] >= 0, self.idx[:, j], g)]
            out = out + T + np.swapaxes(T, 1, 2)
        return out

    def Gt_P(self, Z: NDArray) -> NDArray:
        """The ``P`` part of ``G' Z`` as matrices (g, f, f)."""
        f = self.f
        T = self.B @ Z[:, None]  # (nb, 2, f, f): B_bj Z_b
        T = T + np.swapaxes(T, 2, 3)
        return (self.onehot @ T.reshape(2 * self.nb, f * f)).reshape(self.g, f, f)

    def Gt(self, Z: NDArray) -> tuple[NDArray, NDArray]:
        """``G' Z`` as a vector, and its ``P`` part as matrices."""
        GP = self.Gt_P(Z)
        return np.concatenate([self.svec(GP).ravel(), [-np.einsum("bij,bij->", self.E, Z)]]), GP

    # -- Schur complement ---------------------------------------------------------
    def schur(self, V: NDArray) -> NDArray:
        """``M = G' (V (x) V) G``: ``sum_b <G_b e_i, V_b (G_b e_j) V_b>``.

        For terms ``B1`` (row variable) and ``B2`` (column variable) of one block, the map
        ``P -> B1 Y + Y B1'`` with ``Y = V (B2' P + P B2) V`` is, on column-major ``vec``,
        ``V (x) U + U (x) V + Q2' (x) Q1 + Q1 (x) Q2'`` with ``Q1 = B1 V``, ``Q2' = V B2'``,
        ``U = B1 V B2'``; on the symmetric subspace ``S' (X (x) Y) S = S' (Y (x) X) S``, so
        the (q, q') block of ``M`` is ``2 S' (sum V (x) U + Q1 (x) Q2') S``, entry
        ``((i,j), (k,l))`` of ``S' (X (x) Y) S`` being
        ``c_ij c_kl (Y_ik X_jl + Y_il X_jk + Y_jk X_il + Y_jl X_ik)``. The sums over all pairs
        of a (q, q') target are one matrix product ``T = sum_t vec(Y_t) vec(X_t)'``
        ((f^2 x pairs) by (pairs x f^2), entries ``T[(i,k), (j,l)]``); one transposed copy
        puts it in the order ``[(i,j), (k,l)]``, and the four terms are two column and two
        row selections.
        """
        f, m = self.f, self.m
        Vp = V[self.pair_block]
        Q1 = self.B1 @ Vp
        Q2t = Vp @ self.B2T
        U = Q1 @ self.B2T
        ff = f * f
        Vr, Ur, Q1r, Q2r = (a.reshape(-1, ff) for a in (Vp, U, Q1, Q2t))
        ij, ji = self.ij, self.ji
        M = np.zeros((self.n, self.n))
        for r, c, sl in self.targets:
            T = Ur[sl].T @ Vr[sl] + Q2r[sl].T @ Q1r[sl]
            W1 = T.reshape(f, f, f, f).transpose(0, 2, 1, 3).reshape(ff, ff)
            C1 = np.take(W1, ij, axis=1) + np.take(W1, ji, axis=1)
            blk = self.cc2 * (np.take(C1, ij, axis=0) + np.take(C1, ji, axis=0))
            M[r * m:(r + 1) * m, c * m:(c + 1) * m] += blk
            if r != c:
                M[c * m:(c + 1) * m, r * m:(r + 1) * m] += blk.T
        # the border (scalar s): G_b e_s = -E_b
        we = self.withE
        if we.size:
            Y = V[we] @ self.E[we] @ V[we]
            Yfull = np.zeros_like(V)
            Yfull[we] = Y
            col = -self.svec(self.Gt_P(Yfull)).ravel()
            M[:-1, -1] = col
            M[-1, :-1] = col
            M[-1, -1] = np.einsum("bij,bij->", self.E[we], Y)
        return M


class _Factor:
    """Cholesky factor of ``M``: block tridiagonal in the grid spans with a dense border row (s).

    ``M = [[A, b], [b', d]]`` with ``A`` block tridiagonal (g blocks of m x m): ``A = L L'`` by
    the block recursion ``L_kk L_kk' = A_kk - L_k,k-1 L_k,k-1'``, ``L_k,k-1 = A_k,k-1 L_k-1,k-1^-T``,
    then ``l = L^-1 b``, ``delta = d - l' l``. Raises ``numpy.linalg.LinAlgError`` when ``M`` is
    not numerically positive definite. A problem with other coupling uses a dense Cholesky.
    LAPACK is called directly (``potrf``, ``trtrs``): the checks of the scipy wrappers cost
    more than the small triangular solves themselves.
    """

    def __init__(self, M: NDArray, g: int, m: int, tridiagonal: bool) -> None:
        self.g, self.m, self.tri = g, m, tridiagonal
        self.n = M.shape[0]
        if not tridiagonal:
            L, info = _potrf(M, lower=1, clean=1, overwrite_a=0)
            if info != 0:
                raise np.linalg.LinAlgError(f"dense Cholesky: leading minor {info} not positive")
            self.L = L
            return
        Ld, Lo = [], []
        for k in range(g):
            sk = slice(k * m, (k + 1) * m)
            Akk = M[sk, sk].copy()
            if k:
                # L_k,k-1 = A_k,k-1 L_k-1^-T, i.e. L_k-1 L_k,k-1' = A_k,k-1'
                X, info = _trtrs(Ld[-1], np.asfortranarray(M[sk, (k - 1) * m:k * m].T), lower=1)
                Lk = X.T
                Lo.append(Lk)
                Akk -= Lk @ Lk.T
            L, info = _potrf(Akk, lower=1, clean=1, overwrite_a=1)
            if info != 0:
                raise np.linalg.LinAlgError(f"block {k}: leading minor {info} not positive")
            Ld.append(L)
        self.Ld, self.Lo = Ld, Lo
        self.l = self._fwd(M[:-1, -1].copy())
        delta = M[-1, -1] - self.l @ self.l
        if not (delta > 1e-14 * max(1.0, abs(M[-1, -1]))):
            raise np.linalg.LinAlgError("border pivot not positive")
        self.sd = math.sqrt(delta)

    def _fwd(self, y: NDArray) -> NDArray:
        m = self.m
        for k in range(self.g):
            sk = slice(k * m, (k + 1) * m)
            if k:
                y[sk] -= self.Lo[k - 1] @ y[(k - 1) * m:k * m]
            y[sk] = _trtrs(self.Ld[k], y[sk], lower=1)[0]
        return y

    def _bwd(self, y: NDArray) -> NDArray:
        m = self.m
        for k in range(self.g - 1, -1, -1):
            sk = slice(k * m, (k + 1) * m)
            if k < self.g - 1:
                y[sk] -= self.Lo[k].T @ y[(k + 1) * m:(k + 2) * m]
            y[sk] = _trtrs(self.Ld[k], y[sk], lower=1, trans=1)[0]
        return y

    def solve(self, rhs: NDArray) -> NDArray:
        if not self.tri:
            y = _trtrs(self.L, rhs, lower=1)[0]
            return _trtrs(self.L, y, lower=1, trans=1)[0]
        y = self._fwd(rhs[:-1].copy())
        ys = (rhs[-1] - self.l @ y) / self.sd
        xs = ys / self.sd
        x = self._bwd(y - self.l * xs)
        return np.concatenate([x, [xs]])


def _sym(X: NDArray) -> NDArray:
    return 0.5 * (X + np.swapaxes(X, -1, -2))


def _scaling(s: NDArray, z: NDArray) -> tuple[NDArray, NDArray, NDArray]:
    """NT scaling ``R`` (``R' z R = R^-1 s R^-T = diag(lam)``), its inverse, and ``lam`` (nb, f)."""
    Ls = np.linalg.cholesky(s)
    Lz = np.linalg.cholesky(z)
    _, lam, Vt = np.linalg.svd(np.swapaxes(Lz, 1, 2) @ Ls)
    V = np.swapaxes(Vt, 1, 2)
    R = (Ls @ V) / np.sqrt(lam)[:, None, :]
    Rinv = np.sqrt(lam)[:, :, None] * (Vt @ np.linalg.inv(Ls))
    return R, Rinv, lam


def _max_step(lam: NDArray, X: NDArray) -> float:
    """Largest ``a`` with ``diag(lam) + a X >= 0`` for every block (inf if unbounded)."""
    d = 1.0 / np.sqrt(lam)
    ev = np.linalg.eigvalsh(d[:, :, None] * X * d[:, None, :])[:, 0]
    lo = float(ev.min())
    return np.inf if lo >= 0 else -1.0 / lo


def solve_structured(problem: SDPProblem, *, max_iterations: int = 100, feastol: float = 1e-7,
                     abstol: float = 1e-7, reltol: float = 1e-6,
                     accept: Callable[[NDArray], bool] | None = None, stop_above: float | None = None,
                     accept_residual: float = 1e-3, refine: int = 2) -> SDPResult:
    """Solve the SDP with the structured primal-dual interior-point method.

    Homogeneous self-dual embedding of ``min c'x, G x + S = h, S >= 0`` (the formulation of
    CVXOPT's ``conelp``), Nesterov-Todd scaling per block, Mehrotra predictor-corrector;
    each Newton system reduces to the Schur complement ``M = G' (V (x) V) G`` on the unknowns
    ``(svec P_k, s)``, formed from Kronecker products of ``f x f`` matrices and factorised by a
    block Cholesky (docs/sdp-solver.md). Runs with one BLAS thread.

    Parameters
    ----------
    problem : SDPProblem
    max_iterations : int
    feastol, abstol, reltol : float
        Optimal when the primal residual and the dual residual are below ``feastol`` and the
        gap ``<S, Z>`` is below ``abstol`` or ``reltol`` times ``max(1, |objective|)``. The primal
        residual is the largest block residual ``|G x + S - h|_F`` relative to ``1 + |C_b|_F``
        (margin form: absolute in the conditions, the units of the margin) or, in the gamma
        form, to ``1 + |C_b|_F + |G_b x|_F`` (the form is homogeneous in ``P`` and its objective
        a relative quantity; the conditions there carry terms of order ``t |B|``). Infeasible
        (gamma form) when a dual ray certifies it to ``feastol``.
    accept : callable, optional
        Margin form only: ``accept(P) -> bool`` is called with the current primal iterate's
        ``P`` stack (g, f, f) whenever its objective is below ``-margin`` and its primal
        residual below ``accept_residual``; True stops with verdict ``"certified"`` (the caller's
        own check, e.g. the dense eigenvalue re-check, is what proves it).
    stop_above : float, optional
        Stop with verdict ``"not certified"`` as soon as the proven dual lower bound on the
        objective exceeds this (e.g. ``-margin``).
    accept_residual : float
        See ``accept``.
    refine : int
        Iterative-refinement steps per Newton solve.

    Returns
    -------
    SDPResult
        ``"optimal"``, ``"infeasible"``, ``"stopped"`` or ``"failed"`` (the ``message`` says why:
        iteration limit, a Cholesky failure away from the optimum, numerical breakdown). Near
        the (degenerate) optimum the solve keeps the best *usable* iterate, primal residual
        below 1e-6 and relative gap (to ``max(1, |objective|)``) below 1e-5, and returns it as
        ``"optimal"``, saying so in ``message``, when the Cholesky of ``M`` fails, when the
        primal residual grows 100-fold over it, when a step is shorter than 0.01, or after six
        iterations without a better one.
        Without a usable iterate a failed Cholesky is retried with small diagonal shifts of
        ``M`` before the solve is reported failed.

    Examples
    --------
    >>> import aerostate
    >>> from functools import partial
    >>> m = aerostate.lpv(partial(aerostate.asapp, outboard_ea=0.33), 150.0, modes=2, lags=1, points=3)
    >>> from aerostate.lmi.formulation import build_problem
    >>> p = build_problem(m, (0.0, 5.0), m.grid, decay=0.0, gamma=1000.0, acceleration=0.0)
    >>> p.f, p.g, p.blocks, p.variables
    (6, 3, 17, 64)
    >>> r = solve_structured(p)
    >>> r.status, r.verdict, r.P.shape, bool(r.dual_bound <= r.value < -p.margin)
    ('optimal', 'certified', (3, 6, 6), True)
    """
    where = "solve_structured"
    if not isinstance(problem, SDPProblem):
        raise InvalidParameterError("problem", type(problem).__name__, "pass an SDPProblem", where)
    if accept is not None and (problem.form != "margin" or not callable(accept)):
        raise InvalidParameterError("accept", accept, "a callable P -> bool, for the margin form only", where)
    if stop_above is not None and not np.isfinite(stop_above):
        raise InvalidParameterError("stop_above", stop_above, "a finite threshold or None", where)
    if isinstance(max_iterations, bool) or not isinstance(max_iterations, (int, np.integer)) or max_iterations < 1:
        raise InvalidParameterError("max_iterations", max_iterations, "an integer >= 1", where)
    for name, v in (("feastol", feastol), ("abstol", abstol), ("reltol", reltol), ("accept_residual", accept_residual)):
        if not (np.isfinite(v) and v > 0):
            raise InvalidParameterError(name, v, "it must be finite and > 0", where)
    t0 = time.perf_counter()
    d = _equilibration(problem)
    scaled = problem if d is None else problem.congruence(d)
    acc = accept
    if d is not None and accept is not None:
        def acc(Q: NDArray) -> bool:
            return bool(accept(d[:, None] * Q * d[None, :]))
    with blas_threads(1):
        res = _ipm(scaled, int(max_iterations), float(feastol), float(abstol), float(reltol), acc, stop_above,
                   float(accept_residual), int(refine), t0)
    from dataclasses import replace

    if d is not None and res.P is not None:
        res = replace(res, P=d[:, None] * res.P * d[None, :],
                      message=res.message + f"; equilibrated (state scales {d.min():.1e} .. {d.max():.1e})")
    if res.P is not None and np.isfinite(res.value):
        idx, B, C, E, _ = all_blocks(problem)
        res = replace(res, primal_residual=primal_residual(idx, B, C, E, res.P, res.value, problem.f))
    else:
        res = replace(res, primal_residual=np.nan)
    return res


def _equilibration(problem: SDPProblem) -> NDArray | None:
    """Diagonal state scaling ``d`` that gives the lower bound blocks a unit diagonal, or None.

    The interior-point method is not invariant under a congruence ``P -> D P D`` of the
    data (its starting point and the identity it shifts by are not), and measured with
    state scales from 1e-4 to 1e4 it failed without this; solving in ``Q = D^-1 P D^-1`` with
    ``D = diag(-bound_C)^(1/2)`` (geometric mean over the lower bound blocks) undoes such a
    scaling. None when the lower bounds are already unit (the certificate SDPs: ``P >= I``)
    or have no positive diagonal.
    """
    lo = problem.bound_sign > 0
    diag = -np.diagonal(problem.bound_C[lo], axis1=1, axis2=2)
    if not np.all(diag > 0):
        return None
    d = np.sqrt(np.exp(np.mean(np.log(diag), axis=0)))
    if np.max(np.abs(np.log(d))) < 1e-12:
        return None
    return d


def _ipm(problem: SDPProblem, max_it: int, feastol: float, abstol: float, reltol: float, accept, stop_above,
         accept_residual: float, refine: int, t0: float) -> SDPResult:
    """The interior-point iterations of :func:`solve_structured`.

    Long because the iteration's state (iterate, scalings, best usable iterate, stall counters)
    is shared by the predictor, the corrector and the stopping tests of each pass.
    """
    K = _Kernel(problem)
    f, g, m, nb = K.f, K.g, K.m, K.nb
    h, c = K.C, K.c
    I = np.eye(f)
    eye = np.broadcast_to(I, (nb, f, f))
    best_bound = -np.inf
    state = {"it": 0, "shifted": 0}

    def result(status, verdict, value, P, message, pres=np.nan, gap=np.nan) -> SDPResult:
        if state["shifted"]:
            message += f"; {state['shifted']} factorisation(s) of M needed a diagonal shift"
        return SDPResult(status, verdict, float(value), P, float(best_bound), state["it"], time.perf_counter() - t0,
                         message, "structured", float(pres), float(gap))

    # ---- starting point (CVXOPT conelp): least-squares primal and least-norm dual with W = I, shifted
    try:
        F0 = _Factor(K.schur(eye), g, m, K.tridiagonal)
    except np.linalg.LinAlgError as exc:
        return result("failed", None, np.nan, None, f"G'G is singular ({exc}): a P_k without bound blocks?")
    x = F0.solve(K.Gt(h)[0])
    s = h - K.G(x)
    z = K.G(F0.solve(-c))
    for X in (s, z):
        a = -float(np.linalg.eigvalsh(X)[:, 0].min())
        if a >= 0:
            X += (1.0 + a) * I
    tau, kappa = 1.0, 1.0
    R, Rinv, lam = _scaling(_sym(s), _sym(z))
    N = K.degree
    relative_residual = problem.form == "gamma"
    best = None  # (iteration, objective, primal residual, gap, relative gap, x / tau) of the best usable iterate
    for it in range(max_it + 1):
        state["it"] = it
        s = R @ (lam[:, :, None] * np.swapaxes(R, 1, 2))
        z = np.swapaxes(Rinv, 1, 2) @ (lam[:, :, None] * Rinv)
        Gx = K.G(x)
        Gtz, GtzP = K.Gt(z)
        rx = Gtz + c * tau
        rz = s + Gx - h * tau
        cx, hz = float(c @ x), float(np.einsum("bij,bij->", h, z))
        rt = kappa + cx + hz
        gap = float(np.sum(lam * lam))
        mu = (gap + tau * kappa) / (N + 1)
        pcost, dcost = cx / tau, -hz / tau
        scale = tau * (1.0 + K.hnorm)
        if relative_residual:  # gamma form: relative to the size of the block's terms (see docstring)
            scale = scale + np.linalg.norm(Gx, axis=(1, 2))
        pres = float(np.max(np.linalg.norm(rz, axis=(1, 2)) / scale))
        dres = float(np.linalg.norm(rx)) / tau
        gap_abs = gap / tau**2
        relgap = gap_abs / max(1.0, min(abs(pcost), abs(dcost)))
        bound = rigorous_dual_bound(problem, K.idx, h, K.E, z, GtzP, K.n_cond)
        best_bound = max(best_bound, bound)
        log.debug("it %2d pcost %.9g dcost %.9g bound %.9g gap %.2e pres %.2e dres %.2e tau %.2e kappa %.2e",
                  it, pcost, dcost, bound, gap_abs, pres, dres, tau, kappa)
        if pres <= feastol and dres <= feastol and (gap_abs <= abstol or relgap <= reltol):
            return result("optimal", verdict_of(problem, pcost), pcost, K.smat(x[:-1].reshape(g, m) / tau),
                          f"converged in {it} iterations", pres, gap_abs)
        usable = pres < 1e-6 and relgap < 1e-5
        if usable and (best is None or pres + gap_abs < best[2] + best[3]):
            best = (it, pcost, pres, gap_abs, relgap, x / tau)
        if best is not None and it - best[0] >= STALL:
            return result("optimal", verdict_of(problem, best[1]), best[1],
                          K.smat(best[5][:-1].reshape(g, m)),
                          f"no progress in {STALL} iterations after iteration {best[0]} (primal residual "
                          f"{best[2]:.1e}, relative gap {best[4]:.1e}); returned it", best[2], best[3])
        if best is not None and it > best[0] and pres > 100 * max(best[2], 1e-12):
            # the residuals grew again: the Newton directions lost accuracy near a degenerate optimum
            return result("optimal", verdict_of(problem, best[1]), best[1],
                          K.smat(best[5][:-1].reshape(g, m)),
                          f"stopped at iteration {it}: the primal residual grew to {pres:.1e}; returned iteration "
                          f"{best[0]} (primal residual {best[2]:.1e}, relative gap {best[4]:.1e})", best[2], best[3])
        if stop_above is not None and best_bound > stop_above:
            return result("stopped", "not certified", np.nan, None,
                          f"dual bound {best_bound:.6g} > {stop_above:.6g} after {it} iterations", pres, gap_abs)
        if accept is not None and pcost < -problem.margin and pres <= accept_residual:
            P_now = K.smat(x[:-1].reshape(g, m) / tau)
            if accept(P_now.copy()):
                return result("stopped", "certified", pcost, P_now,
                              f"accepted by the caller's check after {it} iterations", pres, gap_abs)
        if hz < 0:
            pinf = float(np.linalg.norm(Gtz)) / (-hz)
            if pinf <= feastol and problem.form == "margin":
                return result("failed", None, np.nan, None,
                              f"a dual ray (residual {pinf:.2e}, iteration {it}) in the margin form, which is "
                              f"always feasible: numerical breakdown or malformed data", pres, gap_abs)
            if pinf <= feastol:
                return result("infeasible", "not certified", np.nan, None,
                              f"primal infeasible: a dual ray with residual {pinf:.2e} (iteration {it})",
                              pres, gap_abs)
        if cx < 0:
            dinf = float(np.max(np.linalg.norm(Gx + s, axis=(1, 2)) / (1 + K.hnorm))) / (-cx)
            if dinf <= feastol:
                return result("failed", None, np.nan, None,
                              f"the problem looks unbounded (primal ray residual {dinf:.2e}): malformed bounds?",
                              pres, gap_abs)
        if it == max_it:
            break
        # ---- factor the Schur complement
        V = np.swapaxes(Rinv, 1, 2) @ Rinv
        M = K.schur(V)
        F, err = None, None
        # with a usable iterate in hand a failed Cholesky ends the solve (below); without one,
        # shifted factorisations let the iteration go on towards one
        for shift in (SHIFTS if best is None else SHIFTS[:1]):
            try:
                F = _Factor(M if shift == 0 else M + np.diag(shift * np.diag(M)), g, m, K.tridiagonal)
            except np.linalg.LinAlgError as exc:
                err = exc
                continue
            if shift:
                state["shifted"] += 1
                log.debug("   Cholesky of M needed a relative diagonal shift %.0e", shift)
            break
        if F is None:
            exc = err
            if best is not None:
                return result("optimal", verdict_of(problem, best[1]), best[1], K.smat(best[5][:-1].reshape(g, m)),
                              f"Cholesky of M failed near the optimum (iteration {it}); accepted iteration "
                              f"{best[0]} (primal residual {best[2]:.1e}, relative gap {best[4]:.1e})",
                              best[2], best[3])
            return result("failed", None, np.nan, None,
                          f"Cholesky of M failed at iteration {it} ({exc}); primal residual {pres:.1e}, "
                          f"relative gap {relgap:.1e}", pres, gap_abs)

        RinvT = np.swapaxes(Rinv, 1, 2)

        def Winv(v: NDArray) -> NDArray:  # W^-1 v = R^-T v R^-1
            return RinvT @ v @ Rinv

        def WinvT(u: NDArray) -> NDArray:  # W^-T u = R^-1 u R^-T
            return Rinv @ u @ RinvT

        def kkt(bx: NDArray, bzt: NDArray) -> tuple[NDArray, NDArray]:
            """``[0 G'; G -W'W] [ux; uz] = [bx; bz]`` in scaled form: given ``W^-T bz``, return ``ux, W uz``.

            ``M ux = bx + G' W^-1 (W^-T bz)``, ``W uz = W^-T (G ux) - W^-T bz``; each solve is refined
            ``refine`` times on the scaled system ``[0 G' W^-1; W^-T G -I]`` (working in the scaled
            quantities avoids multiplying by the ill-conditioned ``R`` and ``R^-1`` in turn).
            """
            ux = F.solve(bx + K.Gt(Winv(bzt))[0])
            uzt = WinvT(K.G(ux)) - bzt  # the second block row holds by construction
            for _ in range(refine):  # correct the residual of the first, bx - G' W^-1 (W uz)
                vx = F.solve(bx - K.Gt(Winv(uzt))[0])
                ux = ux + vx
                uzt = uzt + WinvT(K.G(vx))
            return ux, uzt

        x1, z1t = kkt(-c, WinvT(h))
        z1t = _sym(z1t)
        denom = -(float(np.sum(z1t * z1t)) + kappa / tau)
        rzt = WinvT(rz)
        lam_m = lam[:, :, None] + lam[:, None, :]
        lamsq = np.zeros((nb, f, f))
        lamsq[:, np.arange(f), np.arange(f)] = lam * lam
        ds_a = dz_a = None
        dtau_a = dkappa_a = 0.0
        sigma = 0.0
        step = 0.0
        for phase in (0, 1):
            if phase == 0:
                ds = -lamsq
                dk = -tau * kappa
                eta = 1.0
            else:
                corr = ds_a @ dz_a
                ds = -lamsq + sigma * mu * eye - 0.5 * (corr + np.swapaxes(corr, 1, 2))
                dk = -tau * kappa + sigma * mu - dtau_a * dkappa_a
                eta = 1.0 - sigma
            lds = 2.0 * ds / lam_m  # lam \ ds (lam diagonal)
            ux, uzt = kkt(-eta * rx, -eta * rzt - lds)
            # h' uz = <W^-T h, W uz>
            dtau = (-eta * rt - dk / tau - float(c @ ux) - float(np.sum(WinvT(h) * uzt))) / denom
            dx = ux + dtau * x1
            dzt = _sym(uzt + dtau * z1t)
            dkappa = (dk - kappa * dtau) / tau
            dst = _sym(lds) - dzt
            amax = min(_max_step(lam, dst), _max_step(lam, dzt))
            if dtau < 0:
                amax = min(amax, -tau / dtau)
            if dkappa < 0:
                amax = min(amax, -kappa / dkappa)
            if phase == 0:
                step_a = min(1.0, amax)
                sigma = (1.0 - step_a) ** 3
                ds_a, dz_a, dtau_a, dkappa_a = dst, dzt, dtau, dkappa
            else:
                step = min(1.0, 0.99 * amax)
        if best is not None and step < TINY_STEP:
            return result("optimal", verdict_of(problem, best[1]), best[1], K.smat(best[5][:-1].reshape(g, m)),
                          f"step {step:.1e} at iteration {it}: stalled near the optimum; returned iteration "
                          f"{best[0]} (primal residual {best[2]:.1e}, relative gap {best[4]:.1e})", best[2], best[3])
        if not np.isfinite(step) or step <= 0:
            return result("failed", None, np.nan, None, f"no step possible at iteration {it}", pres, gap_abs)
        if log.isEnabledFor(logging.DEBUG):
            e_p = dst + WinvT(K.G(dx) - h * dtau + eta * rz)
            e_d = K.Gt(Winv(dzt))[0] + c * dtau + eta * rx
            log.debug("   step %.3g (affine %.3g, sigma %.2e) scaled newton residuals primal %.2e dual %.2e", step,
                      step_a, sigma, float(np.max(np.linalg.norm(e_p, axis=(1, 2)))), float(np.linalg.norm(e_d)))
        x = x + step * dx
        tau += step * dtau
        kappa += step * dkappa
        lamd = np.zeros((nb, f, f))
        lamd[:, np.arange(f), np.arange(f)] = lam
        try:
            L1 = np.linalg.cholesky(_sym(lamd + step * dst))
            L2 = np.linalg.cholesky(_sym(lamd + step * dzt))
        except np.linalg.LinAlgError:
            return result("failed", None, np.nan, None, f"scaling update lost definiteness at iteration {it}",
                          pres, gap_abs)
        _, lam_new, Vt = np.linalg.svd(np.swapaxes(L2, 1, 2) @ L1)
        R = R @ (L1 @ np.swapaxes(Vt, 1, 2)) / np.sqrt(lam_new)[:, None, :]
        Rinv = np.sqrt(lam_new)[:, :, None] * (Vt @ np.linalg.inv(L1)) @ Rinv
        lam = lam_new
    return result("failed", None, np.nan, None, f"no convergence in {max_it} iterations "
                  f"(primal residual {pres:.1e}, gap {gap_abs:.1e})", pres, gap_abs)
