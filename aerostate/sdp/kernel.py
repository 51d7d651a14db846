"""The linear algebra of the structured interior-point method (:mod:`aerostate.sdp.ipm`).

What enters: an :class:`~aerostate.sdp.SDPProblem`. What leaves: its linear maps ``G x`` and
``G' Z`` and the Schur complement ``G' (V (x) V) G`` formed from Kronecker-structured products of
``f x f`` matrices (:class:`Kernel`), the block-tridiagonal Cholesky of that complement with its
dense border row (:class:`Factor`), and the Nesterov-Todd scaling helpers of one block stack
(:func:`scaling`, :func:`max_step`, :func:`sym`).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray
from scipy.linalg.lapack import dpotrf as _potrf
from scipy.linalg.lapack import dtrtrs as _trtrs

from .problem import SQRT2, SDPProblem, all_blocks, smat, svec_index

__all__ = ["Factor", "Kernel", "max_step", "scaling", "sym"]


class Kernel:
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


class Factor:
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


def sym(X: NDArray) -> NDArray:
    return 0.5 * (X + np.swapaxes(X, -1, -2))


def scaling(s: NDArray, z: NDArray) -> tuple[NDArray, NDArray, NDArray]:
    """NT scaling ``R`` (``R' z R = R^-1 s R^-T = diag(lam)``), its inverse, and ``lam`` (nb, f)."""
    Ls = np.linalg.cholesky(s)
    Lz = np.linalg.cholesky(z)
    _, lam, Vt = np.linalg.svd(np.swapaxes(Lz, 1, 2) @ Ls)
    V = np.swapaxes(Vt, 1, 2)
    R = (Ls @ V) / np.sqrt(lam)[:, None, :]
    Rinv = np.sqrt(lam)[:, :, None] * (Vt @ np.linalg.inv(Ls))
    return R, Rinv, lam


def max_step(lam: NDArray, X: NDArray) -> float:
    """Largest ``a`` with ``diag(lam) + a X >= 0`` for every block (inf if unbounded)."""
    d = 1.0 / np.sqrt(lam)
    ev = np.linalg.eigvalsh(d[:, :, None] * X * d[:, None, :])[:, 0]
    lo = float(ev.min())
    return np.inf if lo >= 0 else -1.0 / lo
