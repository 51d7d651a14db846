"""A Lyapunov function that depends on the morphing rate as well as the span: ``P(L, r)``.

What enters: an LPV model, a rate box ``[r_lo, r_hi]`` (``r_lo < r_hi``), an acceleration bound
``a_max > 0``, a decay rate and an amplification bound (or None: minimise it), a certificate grid of
spans. What leaves: a :class:`RateCertificate`, proven over the whole box like every certificate.

Formulation
-----------
With ``u = (r - r_lo) / (r_hi - r_lo)`` in ``[0, 1]`` the Lyapunov matrix is

    P(L, r) = (1 - u) P_lo(L) + u P_hi(L),

``P_lo`` and ``P_hi`` piecewise affine on the grid (the matrices at the slowest and the fastest rate
of the box). Along a maneuver ``L' = r``, ``r' = a``, so ``V = z' P(L, r) z`` has

    V' = z' (A' P + P A + r dP/dL + a dP/dr) z,      dP/dr = (P_hi - P_lo) / (r_hi - r_lo),

and ``A = A0 + r A1 + r^2 A2 + a Aa``. The term ``a dP/dr`` is what a rate-independent ``P(L)`` cannot
have: it lets ``P`` absorb the acceleration term ``a (Aa' P + P Aa)`` that ``P(L)`` must dominate
at ``a = +-a_max``. The price: the condition is now cubic in ``r`` (``r^2 A2`` times the ``u P_hi``
part), so the triangle of :func:`aerostate.lmi.rate_vertices` no longer contains the problem.

- The bounds ``I <= P <= gamma I`` hold everywhere iff they hold for ``P_lo`` and ``P_hi`` at the
  grid spans (``P`` is a convex combination of them).
- The condition is affine in ``a`` at fixed ``(L, r)``: checking ``a = +-a_max`` is exact.
- The SDP imposes it at the certificate's sample spans (:func:`aerostate.lmi.sample_points`)
  times ``rate_samples`` rates of the box times ``+-a_max``.
- **Proof.** On each polynomial piece of the model the LMI matrix is an exact bivariate matrix
  polynomial ``M(s, u)`` (degree of the model plus one in the span, 3 in ``u``). On cells
  ``[s_c +- ds] x [u_c +- du]`` its Taylor expansion about the centre is exact. Its affine part
  ``T_00 + x T_10 + y T_01`` has a convex ``lambda_max``, largest at a corner of the cell (four
  eigenvalue problems, exact); by Weyl's inequality the rest adds at most ``sum_{m+n>=2} |T_mn|_F
  ds^m du^n``. (With the first-order terms bounded by their norms instead, as
  :mod:`aerostate.lmi.proof` does in one variable, the bound did not close on 20 000 cells where a
  centre value was -0.09.) Cells that do not close are halved along the direction whose first-order
  term dominates, until every cell closes, a centre violates the LMI, or the cell budget is spent.
  Where it does not close the rate samples and the grid are refined and the SDP solved again.

What the certificate covers: every maneuver in the span range whose rate stays in the box and is
continuous with ``|r'| <= a_max`` (a rate jump is an impulse of acceleration; unlike a ``P(L)``
certificate of acceleration 0, this one does not cover rate jumps, since ``V`` would jump with
``P``). Hence ``acceleration > 0`` is required.

Solver: Clarabel through cvxpy. A block of this SDP couples four matrices (``P_lo`` and ``P_hi`` at
two grid spans), outside the two-matrix block structure of :mod:`aerostate.sdp`'s structured
solver; the problem is small (the measured solve times are in docs/lpv.md section 4).
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from ..checks import integer, real
from ..errors import InvalidParameterError
from ..specification import describe_maneuvers
from .box import initial_grid, validate_box
from .formulation import sample_points
from .proof import _pieces, _polynomial
from .quality import representative

__all__ = ["RateCertificate", "RateProof", "certify_rate_dependent", "prove_rate_dependent"]

log = logging.getLogger(__name__)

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


@dataclass(frozen=True)
class RateCertificate:
    """Result of :func:`certify_rate_dependent` (``certify(..., lyapunov="span_rate")``).

    Attributes
    ----------
    status : str
        ``"feasible"`` (proven over the whole box), ``"infeasible"`` (the sampled SDP has no solution
        with the margin, or its solution is not proven after the refinements: ``message``),
        ``"solver_failed"`` or ``"model_not_representative"``.
    message : str
    rates, spans : (float, float)
    acceleration, decay, gamma : float
        The acceleration bound covered (m/s^2), the decay rate (1/s) and the amplification bound
        (``V``-ratio; amplitude ``sqrt(gamma)``) asked or minimised.
    grid : ndarray
        Spans of ``P_lo`` and ``P_hi`` (m).
    rate_samples : int
        Rates of the box at which the SDP imposed the LMI (the proof covers every rate).
    P_lo, P_hi : ndarray (g, f, f) or None
        Lyapunov matrices at the grid spans at ``r_lo`` and at ``r_hi``.
    gamma_proven : float
        ``max lambda_max(P) / min lambda_min(P)`` over the box (extremes at the grid spans and the
        box's ends: ``P`` is affine in ``r`` and piecewise affine in ``L``).
    worst_margin : float
        The proof's bound of the scaled LMI's ``lambda_max`` (negative: proven).
    decay_proven : float
        The decay rate proven: the one asked for when feasible; otherwise the smaller rate the bound
        still proves (``alpha - bound omega_ref / (2 min lambda_min P)``; negative: none).
    solver : dict
    """

    status: str
    message: str
    rates: tuple[float, float]
    spans: tuple[float, float]
    acceleration: float
    decay: float
    gamma: float
    grid: NDArray[np.float64]
    rate_samples: int
    worst_margin: float
    solver: dict
    P_lo: NDArray[np.float64] | None = field(default=None, repr=False)
    P_hi: NDArray[np.float64] | None = field(default=None, repr=False)
    gamma_proven: float = np.nan
    decay_proven: float = np.nan
    proof: str = "none"

    @property
    def feasible(self) -> bool:
        """``status == "feasible"``."""
        return self.status == "feasible"

    @property
    def success(self) -> bool:
        """The success flag every result has (here: :attr:`feasible`)."""
        return self.feasible

    @property
    def amplification(self) -> float:
        """The proven bound on ``|z(t)| / |z(0)|`` (``sqrt(gamma_proven)``; NaN when not feasible)."""
        return float(np.sqrt(self.gamma_proven)) if self.feasible else np.nan

    def statement(self) -> str:
        """What the certificate proves, in words (or why it proves nothing)."""
        if not self.feasible:
            return f"not certified ({self.status}): {self.message}"
        return (describe_maneuvers(self.spans, self.rates, self.decay, self.amplification, self.acceleration)
                + " (rate-dependent Lyapunov function P(L, r); the rate must be continuous)")

    def lyapunov(self, span: float, rate: float) -> tuple[NDArray, NDArray, NDArray]:
        """``(P, dP/dspan, dP/drate)`` at ``(span, rate)`` in the LPV model's coordinates.

        At a grid span the slope of the interval to its right is returned (the left one at the upper end).
        """
        where = "RateCertificate.lyapunov"
        if self.P_lo is None or self.P_hi is None:
            raise InvalidParameterError("certificate", self.status, "only a solved certificate has a Lyapunov "
                                        "matrix", where)
        g = self.grid
        L = real(span, "span", where, low=float(g[0]) - 1e-9, high=float(g[-1]) + 1e-9, unit="m")
        r_lo, r_hi = self.rates
        r = real(rate, "rate", where, low=r_lo, high=r_hi, unit="m/s")
        u = (r - r_lo) / (r_hi - r_lo)
        k = int(np.clip(np.searchsorted(g, L, side="right") - 1, 0, g.size - 2))
        t = (L - g[k]) / (g[k + 1] - g[k])
        lo = (1 - t) * self.P_lo[k] + t * self.P_lo[k + 1]
        hi = (1 - t) * self.P_hi[k] + t * self.P_hi[k + 1]
        dlo = (self.P_lo[k + 1] - self.P_lo[k]) / (g[k + 1] - g[k])
        dhi = (self.P_hi[k + 1] - self.P_hi[k]) / (g[k + 1] - g[k])
        return (1 - u) * lo + u * hi, (1 - u) * dlo + u * dhi, (hi - lo) / (r_hi - r_lo)


# ----------------------------------------------------------------------------------------------- the proof


def _bivariate(C: NDArray, Y: tuple, S: tuple, rates, accel: float, decay: float) -> NDArray:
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


def _piece_cells(M: NDArray, max_cells: int) -> tuple[float, float, int, bool]:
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
    for k, a, b in _pieces(g, np.asarray(knots, dtype=float)):
        C, ok = _polynomial(model, f, a, b, int(degree))
        if not ok:
            return RateProof("unknown_form", np.nan, np.nan)
        h = g[k + 1] - g[k]
        ta, tb = (a - g[k]) / h, (b - g[k]) / h
        Y = tuple((1 - t) * X[k] + t * X[k + 1] for X in (P_lo, P_hi) for t in (ta, tb))
        S = ((P_lo[k + 1] - P_lo[k]) / h, (P_hi[k + 1] - P_hi[k]) / h)
        M = _bivariate(C, Y, S, rates, float(acceleration), float(decay)) / w
        bound, lam, n, rl = _piece_cells(M, int(max_cells))
        per_interval[k] = max(per_interval[k], bound)
        sampled, total, rate_limited = max(sampled, lam), total + n, rate_limited or rl
    bound = float(per_interval.max())
    failing = tuple(int(i) for i in np.flatnonzero(per_interval >= 0))
    return RateProof("proven" if bound < 0 else "not_proven", bound, float(sampled), failing, total, rate_limited)


# ------------------------------------------------------------------------------------------------- the SDP


def _solve(model, rates, g: NDArray, decay: float, gamma: float | None, accel: float, rate_samples: int,
           margin: float, floor: float) -> dict:
    """One sampled SDP (Clarabel through cvxpy): ``{"status", "P_lo", "P_hi", "value", "time", "blocks"}``.

    The variables are the half-vectorised ``P_lo`` (rows ``0..g-1``) and ``P_hi`` (rows ``g..2g-1``); every
    block ``sum_q (B_q' X_q + X_q B_q)`` is one numpy linear map of them (as :mod:`aerostate.sdp.reference`).
    """
    import cvxpy as cp

    from ..sdp.problem import smat, svec_index
    from ..sdp.reference import clarabel_solve

    t0 = time.perf_counter()
    f, w, n = int(model.free_states), float(model.omega_ref), g.size
    r_lo, r_hi = rates
    dr = r_hi - r_lo
    a_s = decay / w
    iu, ju, scale = svec_index(f)
    ms = iu.size
    Sv = np.zeros((f * f, ms))                       # row-major vec of the symmetric matrix of an svec
    Sv[iu * f + ju, np.arange(ms)] = 1.0 / scale
    Sv[ju * f + iu, np.arange(ms)] = 1.0 / scale
    I = np.eye(f)
    p = cp.Variable((2 * n, ms))
    pv = cp.reshape(p, (2 * n * ms,), order="C")
    s = cp.Variable()
    minimise = gamma is None
    top = cp.Variable() if minimise else float(gamma)

    def mat(expr):
        M = cp.reshape(expr, (f, f), order="C")
        return 0.5 * (M + M.T)

    cons = []
    for q in range(2 * n):
        X = mat(Sv @ p[q])
        cons += [X >> I, top * I - X >> 0]
    us = np.linspace(0.0, 1.0, int(rate_samples))
    rows = []
    for L, k, t, sl in sample_points(g, 1):
        c = np.asarray(model.rate_polynomial(L), dtype=float)[:, :f, :f] / w
        wt = {k: 1.0} if t == 0 else {k: 1.0 - t, k + 1: t}
        for u in us:
            r = r_lo + u * dr
            for a in (-accel, accel):
                A = c[0] + r * c[1] + r * r * c[2] + a * c[3]
                for i, j in sl:
                    B: dict[int, NDArray] = {}

                    def add(q: int, mat_: NDArray, B=B) -> None:
                        B[q] = B.get(q, 0.0) + mat_

                    d = (r / w) / (g[j] - g[i])
                    e = a / (w * dr)
                    for kk, tw in wt.items():
                        add(kk, (1 - u) * tw * (A + a_s * I) - 0.5 * e * tw * I)
                        add(n + kk, u * tw * (A + a_s * I) + 0.5 * e * tw * I)
                    add(i, -0.5 * (1 - u) * d * I)
                    add(j, 0.5 * (1 - u) * d * I)
                    add(n + i, -0.5 * u * d * I)
                    add(n + j, 0.5 * u * d * I)
                    G = np.zeros((f * f, 2 * n * ms))
                    for q, Bq in B.items():
                        G[:, q * ms:(q + 1) * ms] = (np.kron(Bq.T, I) + np.kron(I, Bq.T)) @ Sv
                    rows.append(G)
    for G in rows:
        M = mat(G @ pv)
        cons.append((-margin * I if minimise else s * I) - M >> 0)
    blocks = len(rows)
    if minimise:
        prob = cp.Problem(cp.Minimize(top), cons)
    else:
        cons.append(s >= -floor)
        prob = cp.Problem(cp.Minimize(s), cons)
    try:
        clarabel_solve(prob)
    except cp.error.SolverError as exc:
        return {"status": "solver_failed", "message": f"Clarabel raised: {exc}", "time": time.perf_counter() - t0,
                "blocks": blocks}
    out = {"time": time.perf_counter() - t0, "blocks": blocks, "clarabel": prob.status}
    if prob.status in (cp.INFEASIBLE, cp.INFEASIBLE_INACCURATE):
        return {**out, "status": "infeasible", "message": "no rate-dependent P on this grid and these rate samples "
                "(Clarabel: infeasible)"}
    if prob.status not in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE) or p.value is None:
        return {**out, "status": "solver_failed", "message": f"Clarabel status {prob.status}"}
    P = smat(np.asarray(p.value), iu, ju, scale, f)
    value = float(top.value) if minimise else float(s.value)
    if not minimise and value >= -margin:
        return {**out, "status": "infeasible", "value": value, "message": f"the sampled SDP's best margin {value:.3g} "
                f"is not below -{margin:g}: no rate-dependent P on this grid proves the box"}
    return {**out, "status": "feasible", "P_lo": P[:n], "P_hi": P[n:], "value": value, "message": ""}


def certify_rate_dependent(model, rates: tuple[float, float], acceleration: float, decay: float = 0.0,
                           gamma: float | None = 1000.0, spans: tuple[float, float] | None = None,
                           grid: NDArray | None = None, rate_samples: int = 3, refinements: int = 3,
                           margin: float = 1e-6, floor: float = 1.0, check_model: bool = True) -> RateCertificate:
    """Certify a rate box with a rate-dependent Lyapunov function ``P(L, r)`` (module docstring).

    Parameters
    ----------
    model : LPVModel
    rates : (float, float)
        The box ``r_lo < r_hi`` (m/s, extension positive).
    acceleration : float
        Bound on ``|r'|`` (m/s^2, > 0): the certificate covers continuous rate profiles with it.
    decay : float
        Required decay rate (1/s).
    gamma : float or None
        Bound ``I <= P <= gamma I`` (amplitude ``sqrt(gamma)``), or None: minimise it.
    spans : (float, float), optional
        Span range (default the model's).
    grid : array, optional
        Spans of ``P_lo``, ``P_hi`` (default the model's grid inside ``spans``).
    rate_samples : int
        Rates (>= 2, ends included) at which the SDP imposes the LMI; doubled (less one) where the
        proof is limited by the rate.
    refinements : int
        How many times the rate samples or the failing grid intervals are refined and the SDP solved
        again when the proof does not close.
    margin, floor : float
        As :func:`aerostate.certify`.
    check_model : bool
        The model-quality guard first (:mod:`aerostate.lmi.quality`).

    Returns
    -------
    RateCertificate
    """
    where = "certify_rate_dependent"
    rates, spans = validate_box(model, rates, spans, decay, 1.0 if gamma is None else gamma, acceleration)
    if not rates[0] < rates[1]:
        raise InvalidParameterError("rates", rates, "a rate-dependent P needs a box r_lo < r_hi (a single rate has no "
                                    "rate to depend on: use certify)", where)
    acceleration = real(acceleration, "acceleration", where, low=0.0, low_open=True, unit="m/s^2",
                        allowed="it must be > 0 (m/s^2): a rate-dependent V jumps with a rate jump, so the certificate "
                        "covers bounded accelerations only; for acceleration 0 use certify")
    rate_samples = integer(rate_samples, "rate_samples", where, low=2)
    refinements = integer(refinements, "refinements", where, low=0)
    margin = real(margin, "margin", where, low=0.0, low_open=True)
    g = initial_grid(model, spans) if grid is None else np.asarray(grid, dtype=float)
    if g.ndim != 1 or g.size < 2 or np.any(np.diff(g) <= 0) or g[0] < spans[0] - 1e-9 or g[-1] > spans[1] + 1e-9:
        raise InvalidParameterError("grid", grid, "need >= 2 increasing spans covering the span range", where)
    nan = np.nan
    quality = representative(model, check_model, where)
    if quality is not None and not quality.ok:
        return RateCertificate("model_not_representative", quality.message, rates, spans, acceleration, decay,
                               nan if gamma is None else float(gamma), g, rate_samples, nan,
                               {"model_quality": quality.as_dict()})
    args = (model, rates, spans, float(acceleration), float(decay), rate_samples, refinements, float(margin),
            float(floor))
    if gamma is not None:
        return _refined(*args, g, float(gamma))
    # gamma=None: the bound minimised on the sampled SDP, then proven at a few slightly larger bounds
    # (the minimiser sits on the edge of the sampled conditions and is rarely proven between them)
    sol = _solve(model, rates, g, float(decay), None, float(acceleration), rate_samples, float(margin), float(floor))
    if sol["status"] != "feasible":
        return RateCertificate(sol["status"], sol["message"], rates, spans, acceleration, decay, nan, g, rate_samples,
                               nan, {"solver": "clarabel", "time": sol["time"], "total_time": sol["time"]})
    gmin = max(float(sol["value"]), 1.0)
    total, cert = sol["time"], None
    for factor in RELAX:
        cert = _refined(*args, g, gmin * factor)
        total += cert.solver.get("total_time", 0.0)
        cert.solver.update({"gamma_min": gmin, "factor": factor, "total_time": total})
        if cert.feasible:
            break
    return cert


#: Factors on the minimised bound at which ``gamma=None`` tries to prove a certificate (those of
#: :func:`aerostate.amplification_curve` for P(L)).
RELAX = (1.02, 1.05, 1.15, 1.4, 2.0)


def _refined(model, rates, spans, acceleration: float, decay: float, rate_samples: int, refinements: int,
             margin: float, floor: float, g: NDArray, gamma: float) -> RateCertificate:
    """The margin-form SDP at ``gamma``, proven, with the rate samples or the grid refined where the proof
    does not close (at most ``refinements`` times)."""
    nan = np.nan
    total, history = 0.0, []
    for it in range(refinements + 1):
        sol = _solve(model, rates, g, decay, gamma, acceleration, rate_samples, margin, floor)
        total += sol["time"]
        info = {"solver": "clarabel", "time": sol["time"], "total_time": total, "blocks": sol["blocks"],
                "refinements": it, "history": history, "grid_margin": sol.get("value", nan)}
        if sol["status"] != "feasible":
            return RateCertificate(sol["status"], sol["message"], rates, spans, acceleration, decay, gamma, g,
                                   rate_samples, nan, info)
        t0 = time.perf_counter()
        proof = prove_rate_dependent(model, g, sol["P_lo"], sol["P_hi"], rates, acceleration, decay)
        total += time.perf_counter() - t0
        info["total_time"] = total
        info["proof_cells"] = proof.cells
        history.append((g.size, rate_samples, proof.bound))
        ev = np.linalg.eigvalsh(np.concatenate([sol["P_lo"], sol["P_hi"]]))
        lam_min = float(ev[:, 0].min())
        gp = float(ev[:, -1].max() / lam_min) if lam_min > 0 else np.inf
        if proof.status == "unknown_form":
            return RateCertificate("infeasible", "the model's span dependence is not a known polynomial: a "
                                   "rate-dependent certificate cannot be proven", rates, spans, acceleration, decay,
                                   gamma, g, rate_samples, nan, info, sol["P_lo"], sol["P_hi"], gp)
        if proof.proven:
            return RateCertificate("feasible", "", rates, spans, acceleration, decay, gamma, g, rate_samples,
                                   proof.bound, info, sol["P_lo"], sol["P_hi"], gp, decay, "proven")
        decay_proven = decay - proof.bound * float(model.omega_ref) / (2 * lam_min) if lam_min > 0 else -np.inf
        if it == refinements:
            words = (f"it proves decay {decay_proven:.4g} 1/s only (asked {decay:g})" if decay_proven >= 0
                     else "it proves no decay")
            return RateCertificate("infeasible", f"the sampled SDP is feasible but its LMI is not proven between the "
                                   f"samples after {refinements} refinements (bound {proof.bound:.3g} > 0): not a "
                                   f"certificate; {words}", rates, spans, acceleration, decay, gamma, g, rate_samples,
                                   proof.bound, info, sol["P_lo"], sol["P_hi"], gp, decay_proven, "not_proven")
        if proof.rate_failing or not proof.failing:
            rate_samples = 2 * rate_samples - 1
        if proof.failing:
            mids = 0.5 * (g[1:] + g[:-1])
            g = np.sort(np.concatenate([g, mids[np.asarray(proof.failing, dtype=int)]]))
        log.info("rate-dependent certificate not proven (bound %.3g): %d spans, %d rate samples", proof.bound,
                 g.size, rate_samples)
    raise AssertionError("unreachable")
