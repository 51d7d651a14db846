"""The search of one certified rate limit, converged in the Lyapunov function's grid of spans.

What enters: an LPV model, a direction, the resolved specification (:class:`aerostate.Spec`), the
rate tolerance, the search limit, the frozen wing's certificate and the grid budget (the most
spans the Lyapunov matrix ``P`` may have). What leaves: a :class:`DirectionLimit`: the largest
rate whose box ``(0, r)`` or ``(-r, 0)`` is certified (every certificate a proof,
:func:`aerostate.certify`), the certificate, the grid of its ``P``, and whether refining that
grid further would still move the limit (``converged``).

Why a grid search: a piecewise-affine ``P`` on the model's 5 grid spans certified 12.7 m/s of
retraction at 100 m/s where one on 33 spans certifies 41 (docs/lpv.md section 7). The limit is a
property of the proof's resolution unless the grid is refined until it stops moving.

How: the limit is bracketed on a grid (bisection on the verdicts, or the Illinois variant,
:func:`bracket_limit`); then the intervals where the LMI binds at the smallest rate not certified
(:func:`binding_intervals`) are halved, and the limit is searched again upwards from the one
already proven (a certificate on a coarser grid stays a proof). It stops when a refinement moves
the limit by less than ``grid_tolerance`` (converged), when the limit reaches the search limit
(converged: a lower bound that no grid can raise past the search), or when the next grid would
exceed the budget (not converged: the limit so far, a proven lower bound, stated as such).
The refinement only chooses where ``P`` gets more freedom; soundness rests on the certificates.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from ..checks import choice
from ..errors import InvalidParameterError
from ..lmi.box import initial_grid
from ..lmi.certificate import Certificate, certify
from ..lmi.formulation import build_problem
from ..lmi.rate_lyapunov import LYAPUNOV_FORMS
from ..lmi.verify import DenseCheck
from ..sdp import solve_structured
from ..specification import Spec

__all__ = ["DEFAULT_GRID_BUDGET", "DirectionLimit", "binding_intervals", "bracket_limit", "converged_limit",
           "lyapunov_setting", "refine_grid"]

log = logging.getLogger(__name__)

#: Default largest number of spans of the Lyapunov matrix's grid in a converged search.
DEFAULT_GRID_BUDGET = 33
#: Default grid tolerance relative to the limit (the change below which a refinement has converged).
GRID_RELATIVE = 0.05


@dataclass(frozen=True)
class DirectionLimit:
    """The certified limit of one direction (:func:`converged_limit`).

    Attributes
    ----------
    value : float
        Largest certified rate magnitude (m/s), a proven lower bound of the true limit.
    status : str
        ``"limited"`` or ``"certified_to_search_limit"``.
    certificate : Certificate
        The certificate at ``value`` (the frozen wing's when nothing above rate 0 is certified).
    grid : ndarray
        Spans of the final grid searched (m); ``certificate.grid`` is that of the proof at ``value``.
    converged : bool
        The last refinement of the grid moved the limit by less than the grid tolerance, or the
        limit is the search limit; False when the budget ran out first (or no refinement was asked).
    history : tuple of (int, float)
        ``(grid spans, limit)`` after each search.
    solves : int
    failures : list of str
        Failed solves, counted as not certified.
    """

    value: float
    status: str
    certificate: Certificate
    grid: NDArray[np.float64]
    converged: bool
    history: tuple[tuple[int, float], ...]
    solves: int
    failures: list = field(default_factory=list)

    @property
    def success(self) -> bool:
        """A limit was certified (always: at worst the frozen wing's rate 0)."""
        return True

    def words(self) -> str:
        """``"converged at N spans"`` or ``"not converged at N spans"`` (the grid of the last search)."""
        return f"{'converged' if self.converged else 'not converged'} at {self.grid.size} spans"


def lyapunov_setting(lyapunov, settings: dict, where: str) -> dict:
    """``{"lyapunov": "span_rate"}`` when a rate-dependent ``P(L, r)`` is asked (it needs an acceleration bound:
    ``settings["acceleration"] > 0`` or ``settings["ramp_time"]``), ``{}`` for ``"span"`` (the settings of a P(L)
    search stay as they were)."""
    if choice(lyapunov, "lyapunov", LYAPUNOV_FORMS, where) == "span":
        return {}
    if settings.get("ramp_time") is None and not settings.get("acceleration"):
        raise InvalidParameterError("lyapunov", lyapunov, "a rate-dependent P(L, r) needs an acceleration bound: give "
                                    "acceleration > 0 or ramp_time (with acceleration 0 a rate may jump, and V with it)",
                                    where)
    return {"lyapunov": "span_rate"}


def score(c: Certificate) -> float:
    """A continuous feasibility measure of a solve: the grid margin (< 0: certified), +1 if unknown."""
    m = c.solver.get("grid_margin")
    if c.feasible:
        return min(m if m is not None else -1.0, -1e-12)
    if m is None or not np.isfinite(m):
        return 1.0
    return max(m, 1e-12)


def _certify(model, sign: int, x: float, spec: Spec, grid, counter, failures: list, options: dict) -> Certificate:
    counter[0] += 1
    box = (0.0, x) if sign > 0 else (-x, 0.0)
    c = certify(model, box, spec.spans, spec.decay, spec.gamma, spec.acceleration_at(x), grid=grid,
                solver=options.get("solver", "structured"), early=options.get("early", True),
                check_model=options.get("check_model", True), lyapunov=options.get("certify_lyapunov", "span"))
    if c.status == "solver_failed":  # not certified; the search goes on below it (counted, reported)
        failures.append(f"{x:.3g} m/s: {c.message}")
    return c


def bracket_limit(model, sign: int, spec: Spec, tolerance, search_limit, counter, frozen, failures: list,
                  options: dict, grid=None, low: float = 0.0, low_certificate: Certificate | None = None,
                  step: float | None = None) -> tuple[float, str, Certificate, float]:
    """Largest certified rate magnitude in one direction (the other bound 0) on one grid.

    Returns ``(limit, status, certificate, smallest rate found not certified)``. A box counts as
    certified only when its certificate is proven; a failed solve counts as not certified (the
    limit stays a proven lower bound) and is listed in ``failures``. The bracket ``[low, not
    certified]`` (``low`` proven by ``low_certificate``, default the frozen wing at 0) is halved
    (``search="bisection"``: the verdict is all an early-terminated solve settles) or shrunk by the
    Illinois variant of regula falsi on the margin (``"illinois"``, a bisection step whenever it
    would shrink the bracket by less than 5 %). With ``step``, ``low + step`` is tried first: not
    certified there, the limit is ``low`` (it moved by less than ``step``).
    """
    search = options.get("search", "bisection")
    top = _certify(model, sign, search_limit, spec, grid, counter, failures, options)
    if top.feasible:
        return float(search_limit), "certified_to_search_limit", top, np.inf
    best = frozen if low_certificate is None else low_certificate
    lo, hi = float(low), float(search_limit)
    f_lo, f_hi = score(best), score(top)
    if step is not None and lo + step < hi:
        c = _certify(model, sign, lo + step, spec, grid, counter, failures, options)
        if not c.feasible:
            return lo, "limited", best, lo + step
        lo, f_lo, best = lo + step, score(c), c
    side = 0
    while hi - lo > tolerance:
        x = 0.5 * (lo + hi)
        if search == "illinois" and f_hi != f_lo:
            x = hi - f_hi * (hi - lo) / (f_hi - f_lo)
            if not (lo + 0.05 * (hi - lo) <= x <= hi - 0.05 * (hi - lo)):
                x = 0.5 * (lo + hi)
        c = _certify(model, sign, x, spec, grid, counter, failures, options)
        fx = score(c)
        if c.feasible:
            lo, f_lo, best = x, fx, c
            f_hi *= 0.5 if side == -1 else 1.0
            side = -1
        else:
            hi, f_hi = x, fx
            f_lo *= 0.5 if side == +1 else 1.0
            side = +1
    return lo, "limited", best, hi


def binding_intervals(model, sign: int, rate: float, spec: Spec, grid: NDArray, margin: float = 1e-6) -> list[int]:
    """The grid intervals where the certificate LMI binds for the box up to ``rate`` (not certified).

    The margin form is solved to its optimum ``s`` (structured solver). If the grid conditions hold
    (``s < -margin``), the certificate failed between its samples: the intervals where the dense
    check is not negative. Otherwise the intervals whose dense maximum reaches ``s`` (to 5 %): the
    active ones. All intervals when the solve gives no ``P`` or nothing stands out.
    """
    g = np.asarray(grid, dtype=float)
    box = (0.0, rate) if sign > 0 else (-rate, 0.0)
    acc = spec.acceleration_at(rate)
    res = solve_structured(build_problem(model, box, g, spec.decay, spec.gamma, acc, margin))
    every = list(range(g.size - 1))
    if res.P is None or not np.isfinite(res.value):
        return every
    per = DenseCheck(model, g, box, acc, spec.decay).per_interval(res.P)
    s = float(res.value)
    bind = np.flatnonzero(per >= 0) if s < -margin else np.flatnonzero(per >= s - 0.05 * abs(s) - 1e-4)
    return [int(i) for i in bind] or every


def refine_grid(grid: NDArray, intervals) -> NDArray[np.float64]:
    """``grid`` with the listed intervals halved."""
    g = np.asarray(grid, dtype=float)
    k = np.asarray(sorted(set(int(i) for i in intervals)), dtype=int)
    return np.sort(np.concatenate([g, 0.5 * (g[k] + g[k + 1])]))


def converged_limit(model, sign: int, spec: Spec, tolerance: float, search_limit: float, frozen: Certificate,
                    options: dict, budget: int | None = DEFAULT_GRID_BUDGET,
                    grid_tolerance: float | None = None) -> DirectionLimit:
    """The limit of one direction, its grid refined where the LMI binds until it converges (module docstring).

    ``budget`` None: one search on the model's grid (not refined; ``converged`` False unless the
    search limit is certified). ``grid_tolerance`` (m/s) defaults to ``max(tolerance, 5 % of the limit)``.
    """
    counter, failures = [0], []
    g = initial_grid(model, spec.spans)
    lim, st, cert, hi = bracket_limit(model, sign, spec, tolerance, search_limit, counter, frozen, failures, options,
                                      grid=g)
    history = [(g.size, lim)]
    converged = st == "certified_to_search_limit"
    while not converged and budget is not None:
        new = refine_grid(g, binding_intervals(model, sign, min(hi, search_limit), spec, g))
        counter[0] += 1
        if new.size > budget:
            log.info("%s limit %.3g m/s not converged: the next grid has %d spans > budget %d",
                     "extension" if sign > 0 else "retraction", lim, new.size, budget)
            break
        prev = lim
        step = max(float(tolerance), GRID_RELATIVE * lim) if grid_tolerance is None else float(grid_tolerance)
        lim, st, cert, hi = bracket_limit(model, sign, spec, tolerance, search_limit, counter, frozen, failures,
                                          options, grid=new, low=lim, low_certificate=cert, step=step)
        g = new
        history.append((g.size, lim))
        converged = st == "certified_to_search_limit" or lim - prev < step
    if options.get("lyapunov", "span") == "span_rate" and st != "certified_to_search_limit":
        # P(L, r) on the final grid, searched upwards from the P(L) limit (a P(L) is a P(L, r) with
        # P_lo = P_hi, so the limit can only rise; docs/lpv.md section 4)
        lim2, st2, cert2, _ = bracket_limit(model, sign, spec, tolerance, search_limit, counter, frozen, failures,
                                            {**options, "certify_lyapunov": "span_rate"}, grid=g, low=lim,
                                            low_certificate=cert)
        if lim2 > lim:
            lim, st, cert = lim2, st2, cert2
            history.append((g.size, lim))
    return DirectionLimit(float(lim), st, cert, g, bool(converged), tuple(history), counter[0], failures)
