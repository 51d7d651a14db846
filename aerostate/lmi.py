"""LMI certificates of a morphing wing's LPV model: decay rate, amplification, rate limits.

Formulation (MODEL.md section 7, docs/lpv.md). With the LPV model
``z' = A(L, r, a) z``, ``A = A0 + r A1 + r^2 A2 + a Aa`` (:mod:`aerostate.lpv`) and
``L' = r``, a span-dependent Lyapunov function ``V = z' P(L) z`` proves

    |z(t)| <= sqrt(gamma) exp(-alpha t) |z(0)|

for every maneuver that stays in the span range with ``r(t)`` in ``[r_lo, r_hi]`` and
``|a(t)| <= a_max`` if

    I <= P(L) <= gamma I,
    A(L, r, a)' P(L) + P(L) A(L, r, a) + r dP/dL + 2 alpha P(L) <= 0

for all such ``(L, r, a)``. The condition is affine in ``(v1, v2, a) = (r, r^2, a)``, so it
suffices at the vertices of a polytope containing ``{(r, r^2)}`` x ``[-a_max, a_max]``: the
triangle ``(r_lo, r_lo^2), (r_hi, r_hi^2), ((r_lo + r_hi)/2, r_lo r_hi)`` contains the arc
(it lies below the chord and above both tangents). ``P`` is piecewise affine on a
certificate grid of spans (hat functions: one matrix per grid span, ``dP/dL`` constant on
each interval); the condition is imposed at every grid span with each neighbouring slope.
Between grid spans it is *not* implied, so every feasible solution is re-checked by
eigenvalues on a dense set of spans and rates (:attr:`Certificate.worst_margin`); where
the check fails the grid is refined there and the problem solved again. A certificate is
``"feasible"`` only after it passed that check.

Numerics: the LPV states are energy coordinates and time is measured in units of
``1 / omega_ref`` inside the solver (without such scaling Clarabel failed outright, MODEL.md
section 7); ``P`` is invariant under the time scaling and ``alpha`` is converted back, so
:meth:`Certificate.lyapunov` is in the coordinates and seconds of
:meth:`aerostate.lpv.LPVModel.at`.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from .errors import InvalidParameterError
from .lpvmodel import LPVModel

__all__ = [
    "DEFAULT_DECAY",
    "DEFAULT_DECAY_FRACTION",
    "DEFAULT_GAMMA",
    "DEFAULT_GAMMA_FACTOR",
    "Certificate",
    "RateLimits",
    "certify",
    "check_certificate",
    "decay_rate",
    "rate_limits",
    "rate_vertices",
]

log = logging.getLogger(__name__)

#: Default amplification bound of :func:`certify` (|z| at most sqrt(1000) ~ 32 times its start).
DEFAULT_GAMMA = 1000.0
#: Default required decay rate (1/s).
DEFAULT_DECAY = 0.0
#: Default ratio of the certificate's amplification bound to the frozen wing's own (rate_limits).
DEFAULT_GAMMA_FACTOR = 4.0
#: Default fraction of the frozen wing's decay rate that a maneuver must keep (rate_limits).
DEFAULT_DECAY_FRACTION = 0.5
#: Largest amplification bound tried when classifying a frozen wing that no P certifies.
_GAMMA_CAP = 1e6
_STATUSES = ("feasible", "infeasible", "solver_failed")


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


@dataclass(frozen=True)
class Certificate:
    """Result of :func:`certify`.

    Attributes
    ----------
    status : str
        ``"feasible"`` (a verified certificate), ``"infeasible"`` (no piecewise-affine ``P``
        on the grid proves it, or one that satisfied the grid conditions failed the dense
        re-check after the last refinement: see ``message``) or ``"solver_failed"``.
    message : str
    rates, spans : (float, float)
        The certified rate box (m/s) and span range (m).
    acceleration : float
        Bound on ``|Ldot_dot|`` (m/s^2) the certificate covers.
    alpha, gamma : float
        The proven decay rate (1/s) and amplification bound (``V``-ratio; amplitude
        ``sqrt(gamma)``).
    grid : ndarray
        Spans of the piecewise-affine ``P`` (m).
    gamma_proven : float
        ``max lambda_max(P) / min lambda_min(P)`` over the span range (at most ``gamma``): the
        amplification bound the Lyapunov matrix actually proves, ``|z(t)|^2 <= gamma_proven
        exp(-2 alpha t) |z(0)|^2``.
    worst_margin : float
        Largest eigenvalue of ``(A'P + PA + r dP/dL + 2 alpha P) / omega_ref`` over the dense
        re-check (negative: verified); NaN when there was nothing to check.
    solver : dict
        Solver name, status, solve time, problem size, refinements.
    """

    status: str
    message: str
    rates: tuple[float, float]
    spans: tuple[float, float]
    acceleration: float
    alpha: float
    gamma: float
    grid: NDArray[np.float64]
    worst_margin: float
    solver: dict
    _P: NDArray[np.float64] | None = field(default=None, repr=False)
    gamma_proven: float = np.nan

    @property
    def feasible(self) -> bool:
        return self.status == "feasible"

    def lyapunov(self, span: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``(P, dP/dspan)`` at ``span``, in the LPV model's coordinates (``dP`` per metre).

        At a grid span the slope of the interval to its right is returned (the left one at
        the upper end).
        """
        if self._P is None:
            raise InvalidParameterError("certificate", self.status, "only a feasible certificate has a "
                                        "Lyapunov matrix", "Certificate.lyapunov")
        return _interp_P(self.grid, self._P, float(span))


def _interp_P(grid: NDArray, P: NDArray, span: float) -> tuple[NDArray, NDArray]:
    if not grid[0] - 1e-9 <= span <= grid[-1] + 1e-9:
        raise InvalidParameterError("span", span, f"it must lie in the certified range [{grid[0]}, {grid[-1]}] m",
                                    "Certificate.lyapunov")
    k = int(np.clip(np.searchsorted(grid, span, side="right") - 1, 0, grid.size - 2))
    h = grid[k + 1] - grid[k]
    w = (span - grid[k]) / h
    return (1 - w) * P[k] + w * P[k + 1], (P[k + 1] - P[k]) / h


def _validate(model: LPVModel, rates, spans, decay: float, gamma: float, acceleration: float):
    if not all(hasattr(model, k) for k in ("coefficients_grid", "free_states", "omega_ref")):
        raise InvalidParameterError("model", type(model).__name__, "pass an aerostate.lpv.LPVModel (aerostate.lpv(...))",
                                    "certify")
    r_lo, r_hi = (float(x) for x in rates)
    if not (np.isfinite(r_lo) and np.isfinite(r_hi) and r_lo <= r_hi):
        raise InvalidParameterError("rates", rates, "need finite r_lo <= r_hi (m/s; extension positive)", "certify")
    if spans is None:
        spans = (model.spans[0], model.spans[-1])
    L_lo, L_hi = (float(x) for x in spans)
    if not (model.spans[0] - 1e-9 <= L_lo < L_hi <= model.spans[-1] + 1e-9):
        raise InvalidParameterError("spans", spans, f"need L_lo < L_hi inside the model's range "
                                    f"[{model.spans[0]}, {model.spans[-1]}] m", "certify")
    if not (np.isfinite(decay) and decay >= 0):
        raise InvalidParameterError("decay", decay, "it must be a finite decay rate >= 0 (1/s)", "certify")
    if gamma is not None and not (np.isfinite(gamma) and gamma >= 1):
        raise InvalidParameterError("gamma", gamma, "it must be a finite amplification bound >= 1, or None "
                                    "(find the smallest)", "certify")
    if not (np.isfinite(acceleration) and acceleration >= 0):
        raise InvalidParameterError("acceleration", acceleration, "it must be a finite bound >= 0 (m/s^2)",
                                    "certify")
    return (r_lo, r_hi), (max(L_lo, float(model.spans[0])), min(L_hi, float(model.spans[-1])))


def _initial_grid(model: LPVModel, spans: tuple[float, float]) -> NDArray:
    inner = model.spans[(model.spans > spans[0] + 1e-9) & (model.spans < spans[1] - 1e-9)]
    return np.concatenate([[spans[0]], inner, [spans[1]]])


def certify(model: LPVModel, rates: tuple[float, float] = (0.0, 0.0), spans: tuple[float, float] | None = None,
            decay: float = DEFAULT_DECAY, gamma: float | None = DEFAULT_GAMMA, acceleration: float = 0.0,
            grid: NDArray | None = None, refinements: int = 2, margin: float = 1e-6,
            dense_spans: int = 8, dense_rates: int = 11) -> Certificate:
    """Search a piecewise-affine Lyapunov matrix proving decay ``decay`` and bound ``gamma``.

    Parameters
    ----------
    model : LPVModel
    rates : (float, float)
        Morphing-rate box ``[r_lo, r_hi]`` (m/s, extension positive).
    spans : (float, float), optional
        Span range (default the model's).
    decay : float
        Required decay rate ``alpha`` (1/s) of ``|z|``.
    gamma : float or None
        Bound on ``P`` (``I <= P <= gamma I``): the amplitude grows at most ``sqrt(gamma)``.
        None: find the smallest bound for which a ``P`` exists on the grid (then reported
        in ``gamma``).
    acceleration : float
        Bound on the morphing acceleration (m/s^2); 0 covers constant-rate segments only (a
        jump of the rate is an impulse of acceleration that moves the state: see docs/lpv.md).
    grid : array, optional
        Spans of ``P`` (default the model's grid inside ``spans``).
    refinements : int
        How many times intervals that fail the dense re-check are halved and the problem
        solved again.
    margin : float
        Strictness of the grid conditions (``<= -margin I`` in the scaled problem).
    dense_spans, dense_rates : int
        Points per interval and rates of the dense re-check.

    Examples
    --------
    >>> import aerostate
    >>> from functools import partial
    >>> m = aerostate.lpv(partial(aerostate.asapp, outboard_ea=0.33), 90.0, spans=(6.096, 6.858),
    ...                   modes=2, lags=1)
    >>> c = certify(m, rates=(0.0, 2.0), gamma=1e3)
    >>> c.status, c.worst_margin < 0, c.gamma_proven <= 1e3
    ('feasible', True, True)
    >>> P, dP_dspan = c.lyapunov(6.5)
    """
    rates, spans = _validate(model, rates, spans, decay, gamma, acceleration)
    g = _initial_grid(model, spans) if grid is None else np.asarray(grid, dtype=float)
    if g.ndim != 1 or g.size < 2 or np.any(np.diff(g) <= 0) or g[0] < spans[0] - 1e-9 or g[-1] > spans[1] + 1e-9:
        raise InvalidParameterError("grid", grid, "need >= 2 increasing spans covering the span range", "certify")
    total = 0.0
    cert = None
    for it in range(int(refinements) + 1):
        t0 = time.perf_counter()
        cert = _solve(model, rates, g, decay, gamma, acceleration, margin)
        total += time.perf_counter() - t0
        cert.solver["refinements"] = it
        cert.solver["total_time"] = total
        if cert.status != "feasible":
            return cert
        worst, bad = check_certificate(model, cert, dense_spans, dense_rates, _raw=True)
        ev = np.linalg.eigvalsh(cert._P)  # lambda_max is convex, lambda_min concave: extremes at nodes
        cert = _with(cert, worst_margin=worst, gamma_proven=float(ev[:, -1].max() / ev[:, 0].min()))
        if worst < 0:
            return cert
        if it == int(refinements):
            break
        mids = 0.5 * (g[1:] + g[:-1])
        g = np.sort(np.concatenate([g, mids[np.asarray(bad, dtype=int)]]))
        log.info("certificate failed the dense check (margin %.3g); refining to %d spans", worst, g.size)
    return _with(cert, status="infeasible", _P=None,
                 message=f"the grid conditions were feasible but the dense re-check failed after {refinements} "
                 f"refinements (worst margin {cert.worst_margin:.3g} > 0): not a certificate")


def _with(cert: Certificate, **kw) -> Certificate:
    from dataclasses import replace

    return replace(cert, **kw)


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


def _solve(model: LPVModel, rates, g: NDArray, decay: float, gamma: float | None, acceleration: float,
           margin: float, interior: int = 1, floor: float = 1.0) -> Certificate:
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
    # sample points: every grid span with each neighbouring slope, and `interior` points
    # inside each interval (P there is the affine combination of its two ends)
    samples = []  # (span, k_left, weight of P_{k+1}, slopes as (k_lo, k_hi) pairs)
    for k in range(n_g):
        sl = ([(k - 1, k)] if k > 0 else []) + ([(k, k + 1)] if k < n_g - 1 else [])
        samples.append((g[k], k, 0.0, sl))
    for k in range(n_g - 1):
        for t in np.arange(1, interior + 1) / (interior + 1):
            samples.append((g[k] + t * (g[k + 1] - g[k]), k, float(t), [(k, k + 1)]))
    for L, k, t, sl in samples:
        c = model._coeffs(L)[:, :f, :f] / w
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
    span = (float(g[0]), float(g[-1]))
    try:
        prob.solve(solver=cp.CLARABEL)
    except cp.error.SolverError as exc:
        info.update(status="SolverError", solve_time=time.perf_counter() - t0, grid_margin=None)
        return Certificate("solver_failed", f"Clarabel raised: {exc}", rates, span, acceleration, decay,
                           gamma, g, np.nan, info)
    sval = None if s.value is None else float(s.value)
    info.update(status=str(prob.status), solve_time=time.perf_counter() - t0,
                grid_margin=sval if minimise else None, gamma_min=None if minimise else sval,
                formulation="minimise margin" if minimise else "minimise gamma")
    if not minimise and sval is not None:
        gamma = sval
    st = prob.status
    if st in (cp.INFEASIBLE, cp.INFEASIBLE_INACCURATE) and not minimise:
        return Certificate("infeasible", f"no piecewise-affine P on {n_g} grid spans with I <= P <= {gamma:g} I "
                           f"satisfies the conditions (solver status {st})", rates, span, acceleration, decay,
                           gamma, g, np.nan, info)
    if st not in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE) or p.value is None:
        return Certificate("solver_failed", f"solver status {st}", rates, span, acceleration, decay,
                           gamma, g, np.nan, info)
    if minimise and sval >= -margin:
        return Certificate("infeasible", f"no piecewise-affine P on {n_g} grid spans with I <= P <= {gamma:g} I "
                           f"satisfies the conditions: best grid margin {sval:.3g} >= 0", rates, span,
                           acceleration, decay, gamma, g, sval, info)
    Pv = np.asarray([(S @ p.value[k]).reshape(f, f) for k in range(n_g)])
    msg = "" if st == cp.OPTIMAL else "solver reported reduced accuracy; verified by the dense check"
    return Certificate("feasible", msg, rates, span, acceleration, decay, gamma, g, np.nan, info, Pv)


def check_certificate(model: LPVModel, cert: Certificate, dense_spans: int = 8, dense_rates: int = 11,
                      _raw: bool = False):
    """Re-check a certificate by eigenvalues, independently of the solver.

    On ``dense_spans`` points per grid interval (ends included), ``dense_rates`` rates in
    the box and the acceleration bounds: the largest eigenvalue of ``(A'P + PA + r dP/dL +
    2 alpha P) / omega_ref`` (with ``P`` and ``dP/dL`` of the interval), and that ``P > 0``
    (infinite margin if not). Returns the worst margin (``< 0``: verified), and with ``_raw``
    also the indices of the failing intervals. The amplification bound proven is
    :func:`proven_gamma`.
    """
    if cert._P is None:
        raise InvalidParameterError("certificate", cert.status, "only a solved certificate can be checked",
                                    "check_certificate")
    f = model.free_states
    w = model.omega_ref
    g, P = cert.grid, cert._P
    rs = np.linspace(cert.rates[0], cert.rates[1], max(int(dense_rates), 2))
    accs = (0.0,) if cert.acceleration == 0 else (-cert.acceleration, cert.acceleration)
    worst = -np.inf
    bad = []
    for k in range(g.size - 1):
        S = (P[k + 1] - P[k]) / (g[k + 1] - g[k])
        wk = -np.inf
        for s in np.linspace(0.0, 1.0, max(int(dense_spans), 2)):
            L = g[k] + s * (g[k + 1] - g[k])
            Pk = (1 - s) * P[k] + s * P[k + 1]
            if np.linalg.eigvalsh(Pk)[0] <= 0:
                wk = max(wk, np.inf)
            c = model._coeffs(L)[:, :f, :f]
            Ms = []
            for r in rs:
                for a in accs:
                    A = c[0] + r * c[1] + r * r * c[2] + a * c[3]
                    M = A.T @ Pk + Pk @ A + r * S + 2 * cert.alpha * Pk
                    Ms.append(0.5 * (M + M.T) / w)
            wk = max(wk, float(np.linalg.eigvalsh(np.asarray(Ms))[:, -1].max()))
        if wk >= 0:
            bad.append(k)
        worst = max(worst, wk)
    return (float(worst), bad) if _raw else float(worst)


def decay_rate(model: LPVModel, rates: tuple[float, float] = (0.0, 0.0), spans: tuple[float, float] | None = None,
               gamma: float = DEFAULT_GAMMA, acceleration: float = 0.0, tolerance: float = 0.02,
               upper: float | None = None) -> tuple[float | None, Certificate | None]:
    """Largest certified decay rate ``alpha`` (1/s) for a rate box, by bisection.

    Returns ``(alpha, certificate)``; ``(None, last_result)`` when even ``alpha = 0`` is not
    certified. ``tolerance`` is relative to ``upper`` (default: the largest frozen
    ``-Re(lambda)`` bound, ``min over spans of -max Re`` of the frozen eigenvalues).
    """
    c0 = certify(model, rates, spans, 0.0, gamma, acceleration)
    if not c0.feasible:
        return None, c0
    if upper is None:
        lo_, hi_ = c0.spans
        upper = min(-float(np.max(model.frozen_eigenvalues(L, 0.0).real)) for L in np.linspace(lo_, hi_, 9))
        upper = max(upper, 1e-6) * 1.05
    lo, hi, best = 0.0, float(upper), c0
    while hi - lo > tolerance * upper:
        mid = 0.5 * (lo + hi)
        c = certify(model, rates, spans, mid, gamma, acceleration)
        if c.feasible:
            lo, best = mid, c
        else:
            hi = mid
    return lo, best


@dataclass(frozen=True)
class RateLimits:
    """Certified extension and retraction rate limits at one airspeed.

    Attributes
    ----------
    speed : float
    extension_limit, retraction_limit : float or None
        Largest certified rate (m/s; retraction as a positive number). With status
        ``"certified to search limit"`` it is the search limit (a lower bound of the true
        limit); None with ``"no stable rate"``.
    extension_status, retraction_status : str
        ``"limited"`` (bracketed to ``tolerance``), ``"certified to search limit"``,
        ``"no stable rate"``, ``"frozen not certified"`` or ``"solver_failed"``.
    status : str
        ``"no stable rate"`` when a frozen eigenvalue (rate 0, dense spans) has
        ``Re >= -decay`` somewhere in the span range; ``"frozen not certified"`` when the frozen
        wing is stable but no Lyapunov matrix within ``gamma`` proves it (raise ``gamma``);
        ``"certified to search limit"`` when both directions are; ``"limited"`` when at least
        one limit was found; ``"solver_failed"`` when the frozen-wing solve failed. A failed
        solve during the search counts as "not certified" (the reported limit stays a proven
        lower bound): ``solver_failures`` counts them and ``message`` lists them.
    decay, gamma, acceleration, tolerance, search_limit : float
    gamma_frozen : float or None
        Smallest amplification bound certifying the frozen wing (when ``gamma`` was derived).
    frozen_growth : float
        Largest frozen real part over the span range at rate 0 (1/s).
    certified_decay : float or None
        Certified decay rate (1/s) at the box ``decay_box`` when asked.
    certificates : dict
        ``"extension"``/``"retraction"`` -> the certificate at the reported limit.
    solves : int
    wall_time : float
    """

    speed: float
    extension_limit: float | None
    retraction_limit: float | None
    extension_status: str
    retraction_status: str
    status: str
    decay: float
    gamma: float | None
    acceleration: float
    tolerance: float
    search_limit: float
    spans: tuple[float, float]
    certified_decay: float | None = None
    decay_box: tuple[float, float] | None = None
    gamma_frozen: float | None = None
    frozen_growth: float = np.nan
    message: str = ""
    solver_failures: int = 0
    certificates: dict = field(default_factory=dict, repr=False)
    solves: int = 0
    wall_time: float = 0.0

    def as_dict(self) -> dict:
        """The JSON record of ``aerostate rate-limits``."""
        return {"speed": self.speed, "extension_limit": self.extension_limit,
                "retraction_limit": self.retraction_limit, "status": self.status,
                "extension_status": self.extension_status, "retraction_status": self.retraction_status,
                "decay": self.decay, "gamma": self.gamma, "acceleration": self.acceleration,
                "tolerance": self.tolerance, "search_limit": self.search_limit, "spans": list(self.spans),
                "certified_decay": self.certified_decay, "gamma_frozen": self.gamma_frozen,
                "frozen_growth": self.frozen_growth, "message": self.message, "solves": self.solves,
                "solver_failures": self.solver_failures,
                "wall_time": self.wall_time}


def _score(c: Certificate) -> float:
    """A continuous feasibility measure of a solve: the grid margin (< 0: certified), +1 if unknown."""
    m = c.solver.get("grid_margin")
    if c.feasible:
        return min(m if m is not None else -1.0, -1e-12)
    if m is None or not np.isfinite(m):
        return 1.0
    return max(m, 1e-12)


def _limit(model, sign: int, spans, decay, gamma, acceleration, tolerance, search_limit, counter, frozen,
           failures: list):
    """Largest certified rate magnitude in one direction (the other bound 0).

    The grid margin ``s(r)`` of the SDP is continuous and increasing in the box size, so the
    limit is bracketed and the bracket shrunk by the Illinois variant of regula falsi on
    ``s`` (a bisection step whenever it would shrink the bracket by less than half), to
    ``tolerance``. A box counts as certified only when its certificate passed the dense check;
    a box whose solve failed counts as not certified (the limit stays a proven lower bound)
    and is listed in ``failures``.
    """
    def run(x: float) -> Certificate:
        counter[0] += 1
        c = certify(model, (0.0, x) if sign > 0 else (-x, 0.0), spans, decay, gamma, acceleration)
        if c.status == "solver_failed":  # not certified; the search goes on below it (counted, reported)
            failures.append(f"{x:.3g} m/s: {c.message}")
        return c

    top = run(search_limit)
    if top.feasible:
        return float(search_limit), "certified to search limit", top
    lo, hi = 0.0, float(search_limit)
    f_lo, f_hi = _score(frozen), _score(top)
    best, side = frozen, 0
    while hi - lo > tolerance:
        x = hi - f_hi * (hi - lo) / (f_hi - f_lo) if f_hi != f_lo else 0.5 * (lo + hi)
        if not (lo + 0.05 * (hi - lo) <= x <= hi - 0.05 * (hi - lo)):
            x = 0.5 * (lo + hi)
        c = run(x)
        fx = _score(c)
        if c.feasible:
            lo, f_lo, best = x, fx, c
            if side == -1:
                f_hi *= 0.5
            side = -1
        else:
            hi, f_hi = x, fx
            if side == +1:
                f_lo *= 0.5
            side = +1
    return lo, "limited", best


def rate_limits(model_or_family, speeds, spans: tuple[float, float] = (6.096, 7.62), decay: float | None = None,
                decay_fraction: float = DEFAULT_DECAY_FRACTION, gamma: float | None = None,
                gamma_factor: float = DEFAULT_GAMMA_FACTOR, acceleration: float = 0.0,
                tolerance: float = 0.25, search_limit: float = 10.0, decay_box: tuple[float, float] | None = None,
                executor=None, **lpv_options) -> list[RateLimits]:
    """Certified extension and retraction rate limits at each airspeed.

    Parameters
    ----------
    model_or_family : LPVModel or callable
        An LPV model (then ``speeds`` must be its airspeed) or a wing family
        ``span -> Wing`` (an LPV model is built per airspeed with ``lpv_options``).
    speeds : float or sequence of float
        Airspeeds (m/s).
    spans : (float, float)
        Span range of the maneuvers (m).
    decay : float, optional
        Required decay rate (1/s). Default ``decay_fraction`` times the frozen wing's own
        decay rate over the span range (``-max Re lambda`` at rate 0): the maneuver may
        use up the rest of the frozen margin. Near the flutter boundary the frozen margin
        goes to zero, and so do the limits (docs/lpv.md explains the choice).
    decay_fraction : float
        See ``decay``.
    acceleration : float
        As in :func:`certify`.
    gamma : float, optional
        Amplification bound of the certificates. Default: ``gamma_factor`` times the smallest
        bound that certifies the frozen wing (rate 0) over the span range, ``gamma_frozen``:
        the maneuver may cost at most ``sqrt(gamma_factor)`` in amplitude over what the
        frozen wing itself needs (docs/lpv.md explains the choice).
    gamma_factor : float
        See ``gamma``.
    tolerance : float
        Bisection tolerance on the rates (m/s).
    search_limit : float
        Largest rate searched (m/s).
    decay_box : (float, float), optional
        Also certify the largest decay rate for this rate box.
    executor : concurrent.futures.Executor, optional
        Runs the extension and the retraction search of each airspeed concurrently (e.g.
        :func:`aerostate.envelope.sdp_pool`; a *forked* pool created after this process
        solved an SDP can hang); default both in this process.

    Examples
    --------
    >>> import aerostate
    >>> from functools import partial
    >>> fam = partial(aerostate.asapp, outboard_ea=0.33)
    >>> [r] = rate_limits(fam, [90.0], spans=(6.096, 6.6), gamma=1e3, search_limit=2.0, tolerance=0.5,
    ...                   modes=2, lags=1, points=3)
    >>> r.status
    'certified to search limit'
    """
    from .lpvmodel import lpv

    speeds = np.atleast_1d(np.asarray(speeds, dtype=float))
    if speeds.ndim != 1 or speeds.size == 0 or not np.all(np.isfinite(speeds)) or np.any(speeds <= 0):
        raise InvalidParameterError("speeds", speeds, "need one or more finite airspeeds > 0 (m/s)", "rate_limits")
    if not (np.isfinite(tolerance) and tolerance > 0):
        raise InvalidParameterError("tolerance", tolerance, "it must be a rate > 0 (m/s)", "rate_limits")
    if not (np.isfinite(search_limit) and search_limit > tolerance):
        raise InvalidParameterError("search_limit", search_limit, "it must be a rate > tolerance (m/s)",
                                    "rate_limits")
    out = []
    for V in speeds:
        if hasattr(model_or_family, "coefficients_grid"):
            model = model_or_family
            if abs(model.speed - V) > 1e-9 * V:
                raise InvalidParameterError("speeds", float(V), f"an LPV model is built at one airspeed "
                                            f"({model.speed} m/s); pass the wing family for several", "rate_limits")
        elif callable(model_or_family):
            model = lpv(model_or_family, float(V), spans=spans, **lpv_options)
        else:
            raise InvalidParameterError("model_or_family", type(model_or_family).__name__,
                                        "pass an LPVModel or a wing family span -> Wing", "rate_limits")
        out.append(_limits_at(model, float(V), spans, decay, decay_fraction, gamma, gamma_factor, acceleration,
                              tolerance, search_limit, decay_box, executor))
    return out


def _direction(sign: int, model, spans, decay, gamma, acceleration, tolerance, search_limit, frozen):
    """One direction's search (module level, so that a process pool can run it)."""
    counter, failures = [0], []
    lim, st, cert = _limit(model, sign, spans, decay, gamma, acceleration, tolerance, search_limit, counter, frozen,
                           failures)
    return lim, st, cert, counter[0], failures


def _limits_at(model, V: float, spans, decay, decay_fraction, gamma, gamma_factor, acceleration, tolerance,
               search_limit, decay_box, executor=None) -> RateLimits:
    """:func:`rate_limits` at one airspeed for one LPV model."""
    t0 = time.perf_counter()
    counter = [0]
    lo_, hi_ = _validate(model, (0.0, 0.0), spans, 0.0 if decay is None else decay, 1.0, acceleration)[1]
    worst_re = max(float(np.max(model.frozen_eigenvalues(L).real)) for L in np.linspace(lo_, hi_, 33))
    requested = decay
    decay = max(0.0, -decay_fraction * worst_re) if requested is None else float(decay)
    common = {"decay": decay, "acceleration": acceleration, "tolerance": tolerance, "search_limit": search_limit,
              "spans": (lo_, hi_), "frozen_growth": worst_re}

    def stop(st: str, msg: str, g, certs: dict) -> RateLimits:
        return RateLimits(float(V), None, None, st, st, st, gamma=g, message=msg, certificates=certs,
                          solves=counter[0], wall_time=time.perf_counter() - t0, **common)

    if worst_re >= -decay and not (requested is None and worst_re < 0):
        return stop("no stable rate", f"a frozen eigenvalue reaches Re = {worst_re:.4g} 1/s >= -decay "
                    f"somewhere in [{lo_:g}, {hi_:g}] m", gamma, {})
    g, g0 = gamma, None
    if gamma is None:
        # the smallest bound on the grid (one SDP; the certificate at gamma_factor times it
        # is then solved and re-checked densely like any other)
        counter[0] += 1
        c0 = _solve(model, (0.0, 0.0), _initial_grid(model, (lo_, hi_)), decay, None, acceleration, 1e-6)
        g0 = c0.solver.get("gamma_min")
        if c0.status == "solver_failed" or g0 is None:
            # Clarabel does not always detect an infeasible gamma minimisation; classify with
            # the (always feasible) margin formulation at a generous bound
            counter[0] += 1
            big = certify(model, (0.0, 0.0), spans, decay, _GAMMA_CAP, acceleration)
            if big.status == "solver_failed":
                return stop("solver_failed", f"{c0.message}; {big.message}", None, {"frozen": big})
            if not big.feasible:
                return stop("frozen not certified", f"the frozen wing is stable (max Re {worst_re:.4g} 1/s) but no "
                            f"P with I <= P <= {_GAMMA_CAP:g} I proves it on this grid. {big.message}", None,
                            {"frozen": big})
            g0 = big.gamma_proven
        g = gamma_factor * max(g0, 1.0)
    counter[0] += 1
    frozen = certify(model, (0.0, 0.0), spans, decay, g, acceleration)
    common["gamma_frozen"] = g0
    if not frozen.feasible:
        st = "solver_failed" if frozen.status == "solver_failed" else "frozen not certified"
        return stop(st, f"the frozen wing is stable (max Re {worst_re:.4g} 1/s) but no P with "
                    f"I <= P <= {g:g} I proves it on this grid; raise gamma. {frozen.message}", g,
                    {"frozen": frozen})
    args = (model, spans, decay, g, acceleration, tolerance, search_limit, frozen)
    if executor is not None:  # the two directions are independent searches
        futs = [executor.submit(_direction, sign, *args) for sign in (+1, -1)]
        (ext, ext_st, ext_c, n1, f1), (ret, ret_st, ret_c, n2, f2) = (fu.result() for fu in futs)
    else:
        (ext, ext_st, ext_c, n1, f1), (ret, ret_st, ret_c, n2, f2) = (_direction(sign, *args) for sign in (+1, -1))
    counter[0] += n1 + n2
    failures = f1 + f2
    status = "certified to search limit" if {ext_st, ret_st} == {"certified to search limit"} else "limited"
    cd = None
    if decay_box is not None:
        cd, _ = decay_rate(model, decay_box, spans, g, acceleration)
    log.info("V = %.2f m/s: extension %s (%s), retraction %s (%s), %d solves", V, ext, ext_st, ret, ret_st,
             counter[0])
    msg = f"{len(failures)} solve(s) failed, counted as not certified: " + "; ".join(failures) if failures else ""
    return RateLimits(float(V), ext, ret, ext_st, ret_st, status, gamma=g, certified_decay=cd, decay_box=decay_box,
                      message=msg, solver_failures=len(failures),
                      certificates={"extension": ext_c or frozen, "retraction": ret_c or frozen},
                      solves=counter[0], wall_time=time.perf_counter() - t0, **common)
