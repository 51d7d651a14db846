"""Rate-bounded L2 gain of an LPV model: a proven bound on gust -> load over all maneuvers in a box.

What enters: an LPV model (open or closed loop), a rate box, the performance input and outputs
(e.g. ``("gust", "root_bending_moment")``). What leaves: a :class:`GainCertificate` with a
proven bound ``gamma_l2`` such that ``||y||_2 <= gamma_l2 ||w||_2`` from rest, for every
maneuver in the span range with ``r(t)`` in the box (and ``|a| <= a_max``), beside the frozen
H-infinity norms at the grid spans (each a lower bound of the rate-0 gain).

Formulation (bounded-real lemma with a span-dependent ``P``; docs/control.md). With
``V = x' P(L) x`` on the *whole* state (the gust-filter states carry the input), ``dV/dt + |y|^2 -
g^2 |w|^2 <= 0`` for all ``x, w`` if

    [[A'P + PA + r dP/dL + C'C/g,   P B],
     [B'P,                        -g I]]  <= 0,

equivalently (Schur) the LMI ``[[A'P + PA + r dP/dL, PB, C'], [B'P, -g I, D'], [C, D, -g I]] <= 0``,
affine in ``(P, g)`` and in ``(r, r^2, a)``; integrating from rest gives ``||y|| <= g ||w||``.
``P`` is piecewise affine on the grid, the LMI is imposed at the sample points and the rate
vertices, the smallest ``g`` certified on the grid is found (to ``rtol``) as the root of the
margin ``s(g)`` of the always-feasible margin form, convex and non-increasing in ``g`` (Brent's
method, a few Clarabel solves of one compiled problem), the solution is re-checked densely
(spans between grid spans, rates inside the box) by eigenvalues; where it fails the grid is
refined, as for :func:`aerostate.certify`, and on the last grid the bound is raised by up to
20 % to give the dense check room. Time is scaled by ``omega_ref`` and the outputs by the largest
frozen norm (both leave the gain's value unchanged after undoing them).
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from ..checks import integer
from ..errors import InvalidParameterError
from ..lpvmodel import LPVModel
from ..lti.hinf import hinf_norm
from ..sdp import clarabel_solve
from .box import initial_grid, validate_box
from .formulation import rate_vertices, sample_points

__all__ = ["GainCertificate", "l2_gain"]

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class GainCertificate:
    """Result of :func:`l2_gain`.

    Attributes
    ----------
    status : str
        ``"feasible"`` (a verified bound), ``"infeasible"`` (no bound on this grid, e.g. the
        model is not stable over the box) or ``"solver_failed"``.
    message : str
    gamma_l2 : float or None
        The proven bound ``||y||_2 / ||w||_2`` (output units per input unit, e.g. N m per m/s of
        gust), over every maneuver in the box from rest.
    frozen_hinf : ndarray (K,)
        H-infinity norms of the frozen systems at the grid spans, rate 0 (lower bounds of the
        rate-0 gain; ``inf`` where a frozen system is unstable).
    inputs, outputs : tuple of str
    rates, spans : (float, float)
    acceleration : float
    grid : ndarray
    worst_margin : float
        Largest eigenvalue of the (scaled) bounded-real matrix over the dense re-check
        (negative: verified).
    solver : dict
    P : ndarray (K, N, N) or None
        The Lyapunov matrices at the grid spans of a feasible bound.
    """

    status: str
    message: str
    gamma_l2: float | None
    frozen_hinf: NDArray[np.float64]
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    rates: tuple[float, float]
    spans: tuple[float, float]
    acceleration: float
    grid: NDArray[np.float64]
    worst_margin: float
    solver: dict = field(default_factory=dict)
    P: NDArray[np.float64] | None = field(default=None, repr=False)

    @property
    def feasible(self) -> bool:
        """``status == "feasible"``."""
        return self.status == "feasible"

    @property
    def success(self) -> bool:
        """The success flag every result has (here: :attr:`feasible`)."""
        return self.feasible


def _performance(model: LPVModel, performance) -> tuple[list[int], list[int]]:
    if not (isinstance(performance, (tuple, list)) and len(performance) == 2):
        raise InvalidParameterError("performance", performance, "give (inputs, outputs), e.g. "
                                    "('gust', 'root_bending_moment')", "l2_gain")
    ins, outs = ((p,) if isinstance(p, str) else tuple(p) for p in performance)
    bad = [i for i in ins if i not in model.inputs] + [o for o in outs if o not in model.outputs]
    if bad or not ins or not outs:
        raise InvalidParameterError("performance", performance, f"inputs from {list(model.inputs)}, outputs from "
                                    f"{list(model.outputs)}", "l2_gain")
    return [model.inputs.index(i) for i in ins], [model.outputs.index(o) for o in outs]


def _blocks(model: LPVModel, L: float, cols, rows):
    return model.B(L)[:, cols], model.C(L)[rows], model.D[np.ix_(rows, cols)]


def l2_gain(model: LPVModel, rates: tuple[float, float] = (0.0, 0.0), performance=("gust", "root_bending_moment"),
            spans: tuple[float, float] | None = None, acceleration: float = 0.0, grid: NDArray | None = None,
            refinements: int = 2, margin: float = 1e-6, dense_spans: int = 6, dense_rates: int = 7,
            rtol: float = 2e-3) -> GainCertificate:
    """Proven L2-gain bound from ``performance[0]`` to ``performance[1]`` over every maneuver in the box.

    Examples
    --------
    >>> import aerostate
    >>> from functools import partial
    >>> m = aerostate.lpv(partial(aerostate.asapp, outboard_ea=0.33), 90.0, spans=(6.096, 6.858), modes=2, lags=1,
    ...                   points=3)
    >>> g = l2_gain(m, rates=(0.0, 0.0))
    >>> g.status, bool(g.gamma_l2 >= g.frozen_hinf.max())
    ('feasible', True)
    """
    rates, spans = validate_box(model, rates, spans, 0.0, None, acceleration)
    refinements = integer(refinements, "refinements", "l2_gain", low=0)
    cols, rows = _performance(model, performance)
    g = initial_grid(model, spans) if grid is None else np.asarray(grid, dtype=float)
    frozen = np.array([hinf_norm(model.A(L), *_blocks(model, L, cols, rows)) for L in model.grid
                       if spans[0] - 1e-9 <= L <= spans[1] + 1e-9])
    scale = float(np.max(frozen[np.isfinite(frozen)], initial=0.0)) or 1.0
    names = (tuple(model.inputs[c] for c in cols), tuple(model.outputs[r] for r in rows))
    if not np.all(np.isfinite(frozen)):
        return GainCertificate("infeasible", "a frozen system in the span range is unstable: no finite L2 gain",
                               None, frozen, *names, rates, spans, acceleration, g, np.nan)
    total = 0.0
    # with rate 0 in the box the bound is at least the largest frozen norm (1 in scaled units)
    lower, guess = (1.0, 1.1) if rates[0] <= 0.0 <= rates[1] else (0.0, 1.0)
    for it in range(refinements + 1):
        t0 = time.perf_counter()
        form = _MarginForm(model, rates, g, acceleration, cols, rows, scale)
        res = _solve_brl(form, margin, rtol, lower=lower, guess=guess)
        total += time.perf_counter() - t0
        if res[0] != "feasible":
            return GainCertificate(res[0], res[1], None, frozen, *names, rates, spans, acceleration, g, np.nan,
                                   {**res[3], "total_time": total, "refinements": it})
        _, _, (P, gam), info = res
        guess = gam                            # the next (refined) grid starts its bracket here

        def check(P, gam, g=g):
            return _recheck(model, rates, g, acceleration, cols, rows, scale, P, gam, dense_spans, dense_rates)

        worst, bad = check(P, gam)
        P, gam, worst, bad, total = _raise_margin(form, check, margin, rtol, (P, gam, worst, bad), info, total)
        # the root's bound is tight on the grid: on the last grid, a little room for the dense check
        # (on earlier grids refining is what helps: measured, bumps up to 1.2x failed on 5 and 9 spans)
        for bump in ((1.01, 1.05, 1.2) if it == refinements else ()):
            if worst < 0:
                break
            st, sv, P2, _ = form(gam * bump)
            if st == "ok" and sv < -margin:
                w2, b2 = check(P2, gam * bump)
                if w2 < 0:
                    P, gam, worst, bad = P2, gam * bump, w2, b2
                    info["bound_raised_for_the_dense_check"] = bump
        if worst < 0:
            info.update(total_time=total, refinements=it)
            return GainCertificate("feasible", "", gam * scale, frozen, *names, rates, spans, acceleration, g, worst,
                                   info, P)
        mids = 0.5 * (g[1:] + g[:-1])
        g = np.sort(np.concatenate([g, mids[bad]]))
        log.info("L2-gain certificate failed the dense check (%.3g); refining to %d spans", worst, g.size)
    return GainCertificate("infeasible", f"the grid conditions were feasible but the dense re-check failed after "
                           f"{refinements} refinements (worst {worst:.3g}): no bound proven", None, frozen, *names,
                           rates, spans, acceleration, g, worst, info)


def _brl(A, Bw, Cz, Dz, P, dP, v1, gam, w, scale):
    """The bounded-real matrix in scaled time and outputs (numpy or cvxpy expressions).

    ``A`` is already divided by ``w`` (the time scale); ``Bw`` and the rate term are divided here.
    """
    import cvxpy as cp

    symbolic = any(isinstance(x, cp.Expression) for x in (P, dP, gam))
    top = A.T @ P + P @ A + (v1 / w) * dP
    blk = (cp.bmat if symbolic else np.block)([[top, P @ (Bw / w), (Cz / scale).T],
                    [(Bw / w).T @ P, -gam * np.eye(Bw.shape[1]), (Dz / scale).T],
                    [Cz / scale, Dz / scale, -gam * np.eye(Cz.shape[0])]])
    return blk


class _MarginForm:
    """The margin form at a bound ``gam``: minimise ``s`` with every bounded-real matrix ``<= s I`` (always feasible).

    ``gam`` is certified on the grid iff ``s < 0`` (by a margin). The problem is stated once with
    ``gam`` a cvxpy parameter (it enters affinely), so the solves of a root search reuse one
    compilation. Calling it with ``gam`` returns ``(status, s, P, info)``. ``s(gam)`` is convex
    and non-increasing in ``gam`` (a partial minimum of a function jointly convex in ``(P, s,
    gam)``), which :func:`_solve_brl` uses to find its root in few solves.
    """

    def __init__(self, model, rates, g, acceleration, cols, rows, scale, p_max=1e4) -> None:
        import cvxpy as cp

        N, w = model.size, model.omega_ref
        self.gam = cp.Parameter(nonneg=True, value=1.0)
        P = [cp.Variable((N, N), symmetric=True) for _ in g]
        s = cp.Variable()
        cons = [c for Pk in P for c in (Pk >> np.eye(N) / p_max, Pk << p_max * np.eye(N))] + [s >= -1.0]
        accs = (0.0,) if acceleration == 0 else (-acceleration, acceleration)
        count = 0
        for L, k, t, sl in sample_points(g):
            co = model.rate_polynomial(L) / w
            Bw, Cz, Dz = _blocks(model, L, cols, rows)
            Ps = P[k] if t == 0 else (1 - t) * P[k] + t * P[k + 1]
            slopes = [(P[j] - P[i]) / (g[j] - g[i]) for i, j in sl]
            for v1, v2 in rate_vertices(*rates):
                for a in accs:
                    A = co[0] + v1 * co[1] + v2 * co[2] + a * co[3]
                    for dP in (slopes if v1 != 0 else slopes[:1]):
                        M = _brl(A, Bw, Cz, Dz, Ps, dP, v1, self.gam, w, scale)
                        cons.append(0.5 * (M + M.T) << s * np.eye(M.shape[0]))
                        count += 1
        self.P, self.s = P, s
        self.problem = cp.Problem(cp.Minimize(s), cons)
        self.info = {"solver": "CLARABEL", "lmis": count, "grid_spans": int(g.size), "states": N}

    def __call__(self, gam: float):
        import cvxpy as cp

        self.gam.value = float(gam)
        info = dict(self.info)
        try:
            info["warnings"] = [str(x.message) for x in clarabel_solve(self.problem)]
        except cp.error.SolverError as exc:
            return "solver_failed", np.nan, None, {**info, "status": "SolverError", "message": str(exc)}
        prob, s = self.problem, self.s
        if prob.status not in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE) or s.value is None:
            return "solver_failed", np.nan, None, {**info, "status": str(prob.status)}
        return "ok", float(s.value), np.asarray([Pk.value for Pk in self.P]), {**info, "status": str(prob.status)}


def _solve_brl(form: _MarginForm, margin: float, rtol: float = 2e-3, lower: float = 0.0, guess: float = 1.0):
    """The smallest bound certified on the grid: root of the convex, non-increasing ``s(gam) + margin``.

    Minimising the bound directly ended in numerical errors (Clarabel, measured on 3 and 5 grid
    spans), so every solve is the always-feasible margin form. A bracket ``[lo, hi]`` with
    ``s(lo) >= -margin > s(hi)`` is found from ``guess`` (``lower`` is a known lower bound, e.g.
    the largest frozen norm when rate 0 is in the box), then Brent's method (scipy) narrows it
    to ``rtol``; the certified bound is the smallest ``gam`` solved with ``s < -margin``.
    Returns ``(status, message, (P, bound), info)`` with the bound in scaled units.
    """
    from scipy.optimize import brentq

    t0 = time.perf_counter()
    best: list = [None]
    solves = [0]

    class _Failed(Exception):
        pass

    seen: dict[float, float] = {}

    def h(gam: float) -> float:
        if gam in seen:                               # brentq evaluates the bracket's ends again
            return seen[gam]
        st, sv, P, info = form(gam)
        solves[0] += 1
        if st != "ok":
            raise _Failed(f"Clarabel failed at bound {gam:.4g} (scaled): {info.get('message', info.get('status'))}")
        if sv < -margin and (best[0] is None or gam < best[0][1]):
            best[0] = (P, gam, info)
        seen[gam] = sv + margin
        return sv + margin

    try:
        hi = max(guess, lower * 1.05, 1e-6)
        lo = lower if lower > 0 else None
        h_hi = h(hi)
        while h_hi >= 0:                              # not certified: raise the bound
            lo = hi
            hi *= 2.0
            if hi > 1e6:
                return "infeasible", "no bound below 1e6 times the largest frozen norm is certified on this grid", \
                    None, {"solves": solves[0], "solve_time": time.perf_counter() - t0}
            h_hi = h(hi)
        if lo is None:                                # certified at the guess: find a bound that is not
            lo = hi
            while h(lo / 2.0) < 0 and lo > 1e-6:
                lo /= 2.0
            lo /= 2.0
        if hi / lo - 1 > rtol and h(lo) >= 0:
            brentq(h, lo, hi, xtol=1e-12, rtol=rtol, maxiter=30)
    except _Failed as exc:
        return "solver_failed", str(exc), None, {**form.info, "solves": solves[0]}
    P, gam, info = best[0]
    info.update(solves=solves[0], solve_time=time.perf_counter() - t0, rtol=rtol)
    return "feasible", "", (P, gam), info


def _raise_margin(form, check, margin, rtol, current, info, total, tries=2):
    """Room for the dense check on the same grid: re-root ``s(gam) = -m`` with ``m`` from the failure.

    At the root of ``s(gam) = -margin`` the grid conditions hold with no room, and between the
    sample points the bounded-real matrix can exceed them by the interpolation error (measured on
    the 14-state closed loop of examples/gain_scheduled_morphing.py at +-1 m/s: 6e-6 on every grid
    of 5, 7 and 10 spans, so refining alone never passed). The failure's size says how much room
    is needed: the root of ``s(gam) = -2 (worst + m)`` is searched (``s`` is non-increasing, so the
    new root lies above the old one) and re-checked by ``check(P, gam) -> (worst, bad)`` (the dense
    check on the form's grid), up to ``tries`` times. Returns the updated ``(P, gam, worst, bad)``
    and the total time; ``info`` records the margin used.
    """
    gam, worst = current[1], current[2]
    m = margin
    for _ in range(tries):
        if worst < 0:
            break
        t0 = time.perf_counter()
        m = 2.0 * (worst + m)
        res = _solve_brl(form, m, rtol, lower=gam, guess=gam * 1.05)
        total += time.perf_counter() - t0
        if res[0] != "feasible":
            break
        _, _, (P2, gam2), _ = res
        w2, b2 = check(P2, gam2)
        log.info("L2 gain: margin %.3g on %d spans gives bound %.4g (scaled), dense check %.3g", m, len(P2), gam2, w2)
        if w2 < 0:
            info["margin_raised_for_the_dense_check"] = m
            return P2, gam2, w2, b2, total
        gam, worst = gam2, w2                          # the next root lies above this one
    return (*current, total)


def _recheck(model, rates, g, acceleration, cols, rows, scale, P, gam, dense_spans, dense_rates):
    """Largest eigenvalue of the bounded-real matrix on dense spans and rates (negative: verified)."""
    w = model.omega_ref
    rs = np.linspace(rates[0], rates[1], max(dense_rates, 2))
    accs = (0.0,) if acceleration == 0 else (-acceleration, acceleration)
    worst, bad = -np.inf, []
    for k in range(g.size - 1):
        dP = (P[k + 1] - P[k]) / (g[k + 1] - g[k])
        wk = -np.inf
        for s in np.linspace(0.0, 1.0, max(dense_spans, 2)):
            L = g[k] + s * (g[k + 1] - g[k])
            Ps = (1 - s) * P[k] + s * P[k + 1]
            if np.linalg.eigvalsh(Ps)[0] <= 0:
                wk = np.inf
                continue
            co = model.rate_polynomial(L) / w
            Bw, Cz, Dz = _blocks(model, L, cols, rows)
            for r in rs:
                for a in accs:
                    A = co[0] + r * co[1] + r * r * co[2] + a * co[3]
                    M = _brl(A, Bw, Cz, Dz, Ps, dP, r, gam, w, scale)
                    wk = max(wk, float(np.linalg.eigvalsh(0.5 * (M + M.T))[-1]))
        if wk >= 0:
            bad.append(k)
        worst = max(worst, wk)
    return float(worst), bad
