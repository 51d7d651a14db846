"""The proof of a rate-dependent certificate's LMI over its whole box (:mod:`aerostate.lmi.rate_lyapunov`).

What enters: an LPV model, a certificate grid with ``P_lo``, ``P_hi`` (the Lyapunov matrices at the
box's slowest and fastest rate) at its spans, the box, the acceleration bound and the decay rate. What
leaves: a :class:`RateProof`, a rigorous upper bound of the scaled ``lambda_max`` of

    A(L, r, a)' P + P A + r dP/dL + a dP/dr + 2 alpha P,     P(L, r) = (1 - u) P_lo(L) + u P_hi(L),

over every span, rate and acceleration of the box. How: on each polynomial piece of the model the
matrix is an exact bivariate polynomial in the span and ``u`` (:func:`bivariate`); adaptive cells
bound it (:func:`piece_cells`: the affine part of the Taylor expansion exactly at the cell's corners,
the rest by Weyl's inequality). See the :mod:`aerostate.lmi.rate_lyapunov` docstring.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .proof import piece_polynomial, pieces

__all__ = ["MAX_CELLS", "RateProof", "bivariate", "piece_cells", "prove_rate_dependent"]

#: Largest number of (span x rate) cells of one polynomial piece in the proof.
MAX_CELLS = 20000


@dataclass(frozen=True)
class RateProof:
    """Result of :func:`prove_rate_dependent`.

    Attributes
    ----------
    status : str
        ``"proven"`` (bound < 0), ``"not_proven"`` or ``"unknown_form"`` (the model's span dependence
        is not a known polynomial).
    bound : float
        Rigorous upper bound of the scaled ``lambda_max`` of the LMI over the box (NaN: unknown form).
    sampled : float
        Largest value at a cell centre (a lower bound of the true maximum).
    failing : tuple of int
        Certificate intervals where the bound is not negative.
    cells : int
        Cells evaluated in all.
    rate_failing : bool
        Some cell that did not close is narrower in span than in rate (rate samples would help more
        than spans).
    """

    status: str
    bound: float
    sampled: float
    failing: tuple[int, ...] = ()
    cells: int = 0
    rate_failing: bool = False

    @property
    def proven(self) -> bool:
        """``status == "proven"``."""
        return self.status == "proven"



def bivariate(C: NDArray, Y: tuple, S: tuple, rates, accel: float, decay: float) -> NDArray:
    """Exact coefficients ``M[v, i, j]`` (``s^i u^j``, v over ``a = -a_max, +a_max``) of the LMI matrix
    ``A'P + PA + r dP/dL + a dP/dr + 2 alpha P`` on one piece (unscaled time).

    ``C`` (d+1, 4, f, f): the piece's coefficients in ``s`` of ``A0, A1, A2, Aa``; ``Y = (lo_a, lo_b,
    hi_a, hi_b)`` the matrices ``P_lo``, ``P_hi`` at the piece's ends; ``S = (S_lo, S_hi)`` their span
    slopes.
    """
    r_lo, r_hi = rates
    dr = r_hi - r_lo
    d1, f = C.shape[0], C.shape[-1]
    lo_a, lo_b, hi_a, hi_b = Y
    P = np.zeros((2, 2, f, f))                       # P[i, j]: s^i u^j
    P[0, 0], P[1, 0] = lo_a, lo_b - lo_a
    P[0, 1], P[1, 1] = hi_a - lo_a, (hi_b - hi_a) - (lo_b - lo_a)
    dPdr = np.zeros((2, f, f))                       # in s only
    dPdr[0], dPdr[1] = (hi_a - lo_a) / dr, ((hi_b - lo_b) - (hi_a - lo_a)) / dr
    rS = np.zeros((3, f, f))                         # r dP/dL in u (s-degree 0)
    rS[0] = r_lo * S[0]
    rS[1] = dr * S[0] + r_lo * (S[1] - S[0])
    rS[2] = dr * (S[1] - S[0])
    out = np.zeros((2, d1 + 1, 4, f, f))
    for v, a in enumerate((-accel, accel)):
        A = np.zeros((d1, 3, f, f))                  # A[i, j]: s^i u^j
        A[:, 0] = C[:, 0] + r_lo * C[:, 1] + r_lo ** 2 * C[:, 2] + a * C[:, 3]
        A[:, 1] = dr * C[:, 1] + 2 * r_lo * dr * C[:, 2]
        A[:, 2] = dr ** 2 * C[:, 2]
        M = out[v]
        for i1 in range(d1):
            for j1 in range(3):
                At = A[i1, j1].T
                for i2 in range(2):
                    for j2 in range(2):
                        AP = At @ P[i2, j2]
                        M[i1 + i2, j1 + j2] += AP + AP.T
        M[0, :3] += rS
        M[:2, 0] += a * dPdr
        M[:2, :2] += 2 * decay * P
    return 0.5 * (out + np.swapaxes(out, -1, -2))


def _taylor(M: NDArray, sc: NDArray, uc: NDArray) -> NDArray:
    """Taylor coefficients ``T[c, v, m, n]`` of ``M[v, i, j]`` about the cell centres ``(sc[c], uc[c])``."""
    ds1, du1 = M.shape[1], M.shape[2]
    cs = np.zeros((ds1, ds1, sc.size))
    for m in range(ds1):
        for i in range(m, ds1):
            cs[m, i] = math.comb(i, m) * sc ** (i - m)
    cu = np.zeros((du1, du1, uc.size))
    for n in range(du1):
        for j in range(n, du1):
            cu[n, j] = math.comb(j, n) * uc ** (j - n)
    return np.einsum("mic,njc,vijpq->cvmnpq", cs, cu, M, optimize=True)


def piece_cells(M: NDArray, max_cells: int) -> tuple[float, float, int, bool]:
    """``(bound, largest centre value, cells, a failing cell is rate-limited)`` of ``lambda_max(M(s, u))``
    over ``[0, 1]^2`` by adaptive Taylor cells.

    On a cell ``M = T_00 + x T_10 + y T_01 + R(x, y)`` (``|x| <= ds``, ``|y| <= du``). The affine part's
    ``lambda_max`` is convex in ``(x, y)``, so it is largest at one of the four corners: those are
    evaluated exactly. By Weyl's inequality the remainder adds at most ``sum_{m+n>=2} |T_mn|_F ds^m du^n``.
    Cells that do not close are halved along the direction whose first-order term is larger.
    """
    ds1, du1 = M.shape[1], M.shape[2]
    cells = np.array([[0.5, 0.5, 0.5, 0.5]])          # centre s, centre u, half-width s, half-width u
    powers_m = np.arange(ds1)[None, :, None]
    powers_n = np.arange(du1)[None, None, :]
    second = (powers_m + powers_n) >= 2
    worst, sampled, used = -np.inf, -np.inf, 0
    while cells.size:
        used += cells.shape[0]
        T = _taylor(M, cells[:, 0], cells[:, 1])      # (c, v, m, n, f, f)
        ds, du = cells[:, 2, None, None, None], cells[:, 3, None, None, None]
        centre = np.linalg.eigvalsh(T[:, :, 0, 0])[..., -1].max(axis=1)
        corner = np.max([np.linalg.eigvalsh(T[:, :, 0, 0] + a * ds * T[:, :, 1, 0] + b * du * T[:, :, 0, 1])[..., -1]
                         for a in (-1.0, 1.0) for b in (-1.0, 1.0)], axis=0).max(axis=1)
        fro = np.linalg.norm(T, axis=(-2, -1)).max(axis=1)       # (c, m, n)
        powers = cells[:, 2, None, None] ** powers_m * cells[:, 3, None, None] ** powers_n
        bound = corner + (fro * powers * second).sum(axis=(1, 2))
        sampled = max(sampled, float(centre.max()))
        open_ = bound >= 0
        if (~open_).any():
            worst = max(worst, float(bound[~open_].max()))
        if not open_.any():
            break
        by_rate = fro[:, 0, 1] * cells[:, 3] > fro[:, 1, 0] * cells[:, 2]
        if centre.max() >= 0 or used + 2 * int(open_.sum()) > max_cells:   # violated at a centre, or out of budget
            return max(worst, float(bound[open_].max())), sampled, used, bool(np.any(by_rate[open_]))
        c, br = cells[open_], by_rate[open_]
        halves = []
        for sign in (-1.0, 1.0):
            h = c.copy()
            h[br, 3] *= 0.5
            h[br, 1] += sign * h[br, 3]
            h[~br, 2] *= 0.5
            h[~br, 0] += sign * h[~br, 2]
            halves.append(h)
        cells = np.concatenate(halves)
    return worst, sampled, used, False


def prove_rate_dependent(model, grid: NDArray, P_lo: NDArray, P_hi: NDArray, rates, acceleration: float,
                         decay: float, max_cells: int = MAX_CELLS) -> RateProof:
    """Bound the LMI of a rate-dependent ``P(L, r)`` over the whole box (module docstring).

    Parameters
    ----------
    model : LPVModel
        Needs ``rate_polynomial``, ``free_states``, ``omega_ref`` and ``polynomial()``.
    grid : ndarray (g,)
        Certificate grid spans; ``P_lo``, ``P_hi`` (g, f, f) the matrices there at ``r_lo`` and ``r_hi``.
    rates : (float, float)
        The box, ``r_lo < r_hi`` (m/s).
    acceleration : float
        Bound on ``|a|`` (m/s^2).
    decay : float
        The decay rate of the LMI (1/s).
    max_cells : int
        Cells per polynomial piece at most.
    """
    f, w = int(model.free_states), float(model.omega_ref)
    g = np.asarray(grid, dtype=float)
    knots, degree = model.polynomial()
    if degree is None:
        return RateProof("unknown_form", np.nan, np.nan)
    per_interval = np.full(g.size - 1, -np.inf)
    sampled, total, rate_limited = -np.inf, 0, False
    for k, a, b in pieces(g, np.asarray(knots, dtype=float)):
        C, ok = piece_polynomial(model, f, a, b, int(degree))
        if not ok:
            return RateProof("unknown_form", np.nan, np.nan)
        h = g[k + 1] - g[k]
        ta, tb = (a - g[k]) / h, (b - g[k]) / h
        Y = tuple((1 - t) * X[k] + t * X[k + 1] for X in (P_lo, P_hi) for t in (ta, tb))
        S = ((P_lo[k + 1] - P_lo[k]) / h, (P_hi[k + 1] - P_hi[k]) / h)
        M = bivariate(C, Y, S, rates, float(acceleration), float(decay)) / w
        bound, lam, n, rl = piece_cells(M, int(max_cells))
        per_interval[k] = max(per_interval[k], bound)
        sampled, total, rate_limited = max(sampled, lam), total + n, rate_limited or rl
    bound = float(per_interval.max())
    failing = tuple(int(i) for i in np.flatnonzero(per_interval >= 0))
    return RateProof("proven" if bound < 0 else "not_proven", bound, float(sampled), failing, total, rate_limited)
