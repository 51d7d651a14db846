"""A certificate's LMI proven everywhere in its box, not only at sample points.

What enters: an LPV model, a certificate grid with the Lyapunov matrices ``P_k`` at its spans
(piecewise affine between them), the rate box, the acceleration bound and the decay rate.
What leaves: a :class:`Proof`: a rigorous upper bound of

    lambda_max( (A(L, r, a)' P(L) + P(L) A(L, r, a) + r dP/dL + 2 alpha P(L)) / omega_ref )

over every span of the range, every rate of the box and every acceleration ``|a| <= a_max``,
and the decay rate that bound proves when it is not negative.

How the bound is made
---------------------
- **Rate and acceleration.** At a fixed span the matrix is affine in ``(r, r^2, a)``, and
  ``lambda_max`` of an affine matrix function is convex, so over the triangle that contains the
  arc ``{(r, r^2)}`` (:func:`aerostate.lmi.rate_vertices`) times ``[-a_max, a_max]`` it is largest at
  a vertex: the vertices are checked, and nothing between them is missed.
- **Span.** Between the model's knots (its grid spans, and a feedback gain's) the matrices of the
  model are polynomials in the span of a known degree (:meth:`aerostate.LPVModel.polynomial`: 3 for
  the cubic spline). On each piece the polynomial is recovered exactly from ``degree + 1`` samples
  (checked at one more point); with ``P`` affine the LMI matrix is then an exact matrix polynomial
  ``M(s)`` of one degree more, with its cancellations (``A'P + PA``) done in the coefficients. About
  each of ``n`` cell centres its Taylor expansion ``sum_m T_m x^m`` is exact (``delta`` the
  half-width). The affine part ``T_0 + x T_1`` has a convex ``lambda_max``, largest at an end
  ``x = +-delta`` (two eigenvalue problems, exact); by Weyl's inequality the rest adds at most
  ``sum_{m>=2} |T_m| delta^m``. (Bounding the first-order term by ``|T_1| delta`` as well, as before
  2026-12-22, proved the same boxes with more samples: one amplification curve of 7 rates took 14.8 s
  against 11.0 s, and at 7.5 m/s it proved 9.84 against 9.99.) ``n`` is doubled on the pieces where that does not close,
  up to ``max_samples``. (A global Lipschitz bound from ``|A| |P|`` was tried first: on the 14-state
  model at 100 m/s it was 4 orders of magnitude too loose to close at any sampling.)
- **Decay proven.** If the bound ``beta`` is not negative, ``A'P + PA + r dP/dL + 2 alpha' P <= 0``
  still holds for ``alpha' = alpha - beta omega_ref / (2 min lambda_min(P))`` (``lambda_min`` of an
  affine ``P`` is concave: its minimum is at a grid span), a decay proven; :func:`proven_decay`
  tightens it by bisection on the proof itself.

A model whose span dependence is not known to be polynomial (a feedback gain given as an arbitrary
callable) cannot be proven this way: the proof says so (status ``"unknown_form"``) and the
certificate keeps its sampled check, stated as such.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from .formulation import rate_vertices

__all__ = ["RELAX_FACTORS", "Proof", "piece_polynomial", "pieces", "prove", "proven_decay"]

#: Largest number of span samples per polynomial piece.
MAX_SAMPLES = 1024
#: Bounds tried, relative to a minimised one, when its minimiser (on the edge of the sampled
#: conditions) is not proven between the samples: by the amplification curve, the escape rate and
#: the rate-dependent certificate's ``gamma=None``.
RELAX_FACTORS = (1.02, 1.05, 1.15, 1.4, 2.0)
#: Relative mismatch allowed at the extra point that checks a piece's recovered polynomial.
FIT_TOLERANCE = 1e-8


@dataclass(frozen=True)
class Proof:
    """Result of :func:`prove`.

    Attributes
    ----------
    status : str
        ``"proven"`` (``bound < 0``: the LMI holds everywhere in the box), ``"not_proven"``
        (the bound did not close: ``failing`` lists the certificate intervals) or
        ``"unknown_form"`` (the model's span dependence is not a known polynomial).
    bound : float
        Rigorous upper bound of the scaled ``lambda_max`` over the box (NaN for unknown form).
    sampled : float
        Largest value at the samples (a lower bound of the true maximum).
    decay_proven : float
        The decay rate (1/s) the bound proves: the one asked for when proven, less otherwise
        (negative: no decay is proven). NaN for unknown form.
    failing : tuple of int
        Certificate intervals where the bound is not negative.
    samples : int
        Span samples used in all.
    """

    status: str
    bound: float
    sampled: float
    decay_proven: float
    failing: tuple[int, ...] = ()
    samples: int = 0
    per_interval: NDArray[np.float64] | None = field(default=None, repr=False)

    @property
    def proven(self) -> bool:
        """``status == "proven"``."""
        return self.status == "proven"

    @property
    def success(self) -> bool:
        """The success flag every result has (here: :attr:`proven`)."""
        return self.proven


def pieces(grid: NDArray, knots: NDArray) -> list[tuple[int, float, float]]:
    """``(certificate interval, L_a, L_b)`` pieces: every certificate interval split at the knots."""
    out = []
    for k in range(grid.size - 1):
        lo, hi = float(grid[k]), float(grid[k + 1])
        inner = [float(x) for x in knots if lo + 1e-12 * hi < x < hi - 1e-12 * hi]
        edges = [lo, *inner, hi]
        out += [(k, a, b) for a, b in zip(edges[:-1], edges[1:])]
    return out


def piece_polynomial(model, f: int, a: float, b: float, degree: int) -> tuple[NDArray, bool]:
    """Coefficients ``C[i]`` (i = 0..degree) of ``rate_polynomial`` on ``[a, b]`` in ``s = (L - a) / (b - a)``,
    recovered from ``degree + 1`` Chebyshev samples, and whether one extra sample confirms them."""
    s = 0.5 - 0.5 * np.cos(np.pi * (np.arange(degree + 1) + 0.5) / (degree + 1))
    values = np.asarray([model.rate_polynomial(a + t * (b - a))[:, :f, :f] for t in s])
    V = np.vander(s, degree + 1, increasing=True)
    C = np.linalg.solve(V, values.reshape(degree + 1, -1)).reshape((degree + 1,) + values.shape[1:])
    t = 0.5 * (s[0] + s[1]) if degree else 0.5
    want = model.rate_polynomial(a + t * (b - a))[:, :f, :f]
    got = np.tensordot(t ** np.arange(degree + 1), C, axes=1)
    ok = bool(np.max(np.abs(got - want)) <= FIT_TOLERANCE * max(1.0, float(np.max(np.abs(want)))))
    return C, ok


def _vertices(rates, acceleration: float) -> NDArray[np.float64]:
    """``(v1, v2, a)`` of the rate triangle times the acceleration interval."""
    accs = (0.0,) if acceleration == 0 else (-float(acceleration), float(acceleration))
    return np.asarray([(v1, v2, acc) for v1, v2 in rate_vertices(*rates) for acc in accs])


def _matrix_polynomial(C: NDArray, Pa: NDArray, D: NDArray, S: NDArray, verts: NDArray, decay: float) -> NDArray:
    """Exact coefficients ``M[v, i]`` of ``M_v(s) = A_v' P + P A_v + v1 S + 2 alpha P`` on a piece, with
    ``A_v(s) = sum_i s^i C_v[i]`` and ``P(s) = Pa + s D`` (degree of ``A`` plus one)."""
    Cv = np.einsum("vj,ijpq->vipq", np.column_stack([np.ones(len(verts)), verts]), C)
    nv, d1, f = Cv.shape[0], Cv.shape[1], Cv.shape[2]
    M = np.zeros((nv, d1 + 1, f, f))
    CP = np.swapaxes(Cv, 2, 3) @ Pa
    M[:, :d1] += CP + np.swapaxes(CP, 2, 3)
    CD = np.swapaxes(Cv, 2, 3) @ D
    M[:, 1:] += CD + np.swapaxes(CD, 2, 3)
    M[:, 0] += verts[:, 0, None, None] * S + 2 * decay * Pa
    M[:, 1] += 2 * decay * D
    return 0.5 * (M + np.swapaxes(M, 2, 3))


def _piece_bound(M: NDArray, w: float, start: int, max_samples: int, tight: bool) -> tuple[float, float, int]:
    """``(bound, sampled max, samples)`` of the scaled ``lambda_max`` of the polynomial ``M`` on ``s in [0, 1]``.

    Around each of ``n`` cell centres ``s_j`` (half-width ``delta = 1 / (2n)``) the Taylor expansion
    ``M(s) = sum_m T_m (s - s_j)^m`` is exact, so ``lambda_max(M(s)) <= max_{+-} lambda_max(T_0 +- delta T_1)
    + sum_{m>=2} |T_m|_F delta^m`` (convexity of the affine part, then Weyl); ``n`` grows (to the count at which the first-order tail fits under the margin, at least doubling)
    until the bound is negative, a sample itself violates the LMI, or ``max_samples`` is reached.
    """
    M = M / w
    deg = M.shape[1] - 1
    n = max(int(start), 1)
    while True:
        sj = (np.arange(n) + 0.5) / n
        delta = 0.5 / n
        # T_m(s_j) = sum_{i>=m} binom(i, m) s_j^(i-m) M_i
        coef = np.zeros((deg + 1, deg + 1, n))
        for m in range(deg + 1):
            for i in range(m, deg + 1):
                coef[m, i] = math.comb(i, m) * sj ** (i - m)
        T = np.einsum("min,vipq->nvmpq", coef, M)
        ev = np.linalg.eigvalsh(T[:, :, :2])
        lam = ev[:, :, 0, -1]
        norm1 = np.abs(ev[:, :, 1]).max(axis=-1)                   # spectral norm of T_1
        higher = np.linalg.norm(T[:, :, 2:], axis=(-2, -1))        # Frobenius (>= spectral) of T_2 ..
        tail = (higher * delta ** np.arange(2, deg + 1)).sum(axis=-1)
        # lambda_max of the affine part T_0 + x T_1 is convex in x: largest at x = +-delta (exact)
        ends = np.maximum(np.linalg.eigvalsh(T[:, :, 0] - delta * T[:, :, 1])[..., -1],
                          np.linalg.eigvalsh(T[:, :, 0] + delta * T[:, :, 1])[..., -1])
        bound = float((ends + tail).max())
        violated = lam.max() >= 0 and not tight
        if bound < 0 or violated or n >= max_samples:   # proven, violated at a sample, or out of budget
            return bound, float(lam.max()), n
        # the first-order tail |T_1| delta must fit under -lambda_max: jump to the cell count that gives it
        need = float(np.max(norm1 / np.maximum(-lam, 1e-3 * norm1 / max_samples))) * 0.5 * 1.25
        n = int(min(max_samples, max(2 * n, math.ceil(need))))


def prove(model, grid: NDArray, P: NDArray, rates, acceleration: float, decay: float, start: int = 8,
          max_samples: int = MAX_SAMPLES, tight: bool = False) -> Proof:
    """Bound the certificate LMI over the whole box (see the module docstring).

    Parameters
    ----------
    model : LPVModel
        Needs ``rate_polynomial``, ``free_states``, ``omega_ref`` and ``polynomial()``.
    grid : ndarray (g,)
        Certificate grid spans; ``P`` (g, f, f) the Lyapunov matrices there.
    rates : (float, float)
    acceleration : float
        Bound on ``|a|`` (m/s^2).
    decay : float
        The decay rate ``alpha`` of the LMI (1/s).
    start, max_samples : int
        Span samples per piece at the start and at most.
    tight : bool
        Also refine the pieces where a sample violates the LMI (for a tight ``bound`` and
        ``decay_proven``); by default such a piece ends its refinement at once (not proven).
    """
    f, w = int(model.free_states), float(model.omega_ref)
    g = np.asarray(grid, dtype=float)
    lam_min = float(np.linalg.eigvalsh(P)[:, 0].min())
    knots, degree = model.polynomial()
    if degree is None:
        return Proof("unknown_form", np.nan, np.nan, np.nan)
    verts = _vertices(rates, acceleration)
    per_interval = np.full(g.size - 1, -np.inf)
    sampled, total = -np.inf, 0
    for k, a, b in pieces(g, np.asarray(knots, dtype=float)):
        C, ok = piece_polynomial(model, f, a, b, int(degree))
        if not ok:
            return Proof("unknown_form", np.nan, np.nan, np.nan)
        h = g[k + 1] - g[k]
        ta, tb = (a - g[k]) / h, (b - g[k]) / h
        Pa, Pb = (1 - ta) * P[k] + ta * P[k + 1], (1 - tb) * P[k] + tb * P[k + 1]
        M = _matrix_polynomial(C, Pa, Pb - Pa, (P[k + 1] - P[k]) / h, verts, float(decay))
        bound, lam, n = _piece_bound(M, w, start, max_samples, tight)
        per_interval[k] = max(per_interval[k], bound)
        sampled, total = max(sampled, lam), total + n
    if lam_min <= 0:
        return Proof("not_proven", math.inf, sampled, -math.inf, tuple(range(g.size - 1)), total, per_interval)
    bound = float(per_interval.max())
    failing = tuple(int(i) for i in np.flatnonzero(per_interval >= 0))
    decay_proven = float(decay) if bound < 0 else float(decay) - bound * w / (2 * lam_min)
    return Proof("proven" if bound < 0 else "not_proven", bound, float(sampled), decay_proven, failing, total,
                 per_interval)


def proven_decay(model, grid: NDArray, P: NDArray, rates, acceleration: float, decay: float,
                 relative_tolerance: float = 0.02, at: Proof | None = None) -> float:
    """The largest decay rate (1/s, to ``relative_tolerance`` of ``decay``) that ``P`` proves over
    the box, by bisection on :func:`prove` (each step a proof). Below ``decay`` when the proof at
    ``decay`` does not close; ``-inf`` when not even decay 0 is proven.

    The closed-form start ``alpha - beta omega_ref / (2 min lambda_min(P))`` is rigorous but
    assumes the worst ``P`` direction everywhere; the bisection tightens it. ``at``: the tight
    proof at ``decay`` when the caller already has it (``prove(..., tight=True)``).
    """
    if at is None:
        at = prove(model, grid, P, rates, acceleration, decay, tight=True)
    if at.proven:
        return float(decay)
    lo = max(at.decay_proven, 0.0)
    if not prove(model, grid, P, rates, acceleration, lo).proven:
        return at.decay_proven if at.decay_proven < 0 else -math.inf
    hi = float(decay)
    while hi - lo > relative_tolerance * max(float(decay), 1e-12):
        mid = 0.5 * (lo + hi)
        if prove(model, grid, P, rates, acceleration, mid).proven:
            lo = mid
        else:
            hi = mid
    return lo
