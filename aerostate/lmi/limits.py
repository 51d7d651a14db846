"""Certified extension and retraction rate limits at each airspeed.

What enters: an LPV model (or a wing family and airspeeds) and the specification
(decay rate, amplification bound, acceleration bound, search limit). What leaves:
:class:`RateLimits` per airspeed, each limit a proven lower bound of the true one, with
its status (``"limited"``, ``"certified to search limit"``, ``"no stable rate"``,
``"frozen not certified"``, ``"solver_failed"``) and the certificates at the limits.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field

import numpy as np

from ..checks import interval, is_number, real, reals
from ..errors import InvalidParameterError
from .certificate import Certificate, certify, decay_rate, initial_grid, solve_grid, validate_box

__all__ = ["DEFAULT_DECAY_FRACTION", "DEFAULT_GAMMA_FACTOR", "RateLimits", "rate_limits"]

log = logging.getLogger(__name__)

#: Default ratio of the certificate's amplification bound to the frozen wing's own (rate_limits).
DEFAULT_GAMMA_FACTOR = 4.0
#: Default fraction of the frozen wing's decay rate that a maneuver must keep (rate_limits).
DEFAULT_DECAY_FRACTION = 0.5
#: Largest amplification bound tried when classifying a frozen wing that no P certifies.
_GAMMA_CAP = 1e6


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
        Width (m/s) to which the search brackets each rate limit (Illinois regula falsi with bisection steps).
    search_limit : float
        Largest rate searched (m/s).
    decay_box : (float, float), optional
        Also certify the largest decay rate for this rate box.
    executor : concurrent.futures.Executor, optional
        Runs the extension and the retraction search of each airspeed concurrently (e.g.
        :func:`aerostate.lmi.envelope.sdp_pool`; a *forked* pool created after this process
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
    from .lpvmodel import lpv  # the family path builds one model per airspeed

    speeds = np.asarray([real(speeds, "speeds", "rate_limits", low=0.0, low_open=True, unit="m/s")]
                        if is_number(speeds) else
                        reals(speeds, "speeds", "rate_limits", low=0.0, low_open=True, unit="m/s"))
    spans = interval(spans, "spans", "rate_limits", low=0.0, low_open=True, unit="m",
                     grid_hint="for an LPV grid pass points= or grid= (lpv options)")
    tolerance = real(tolerance, "tolerance", "rate_limits", low=0.0, low_open=True, unit="m/s")
    search_limit = real(search_limit, "search_limit", "rate_limits", low=tolerance, low_open=True, unit="m/s",
                        allowed=f"it must be a rate > tolerance = {tolerance:g} (m/s)")
    if decay is not None:
        decay = real(decay, "decay", "rate_limits", low=0.0, unit="1/s")
    decay_fraction = real(decay_fraction, "decay_fraction", "rate_limits", low=0.0, high=1.0)
    if gamma is not None:
        gamma = real(gamma, "gamma", "rate_limits", low=1.0)
    gamma_factor = real(gamma_factor, "gamma_factor", "rate_limits", low=1.0)
    acceleration = real(acceleration, "acceleration", "rate_limits", low=0.0, unit="m/s^2")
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
    lo_, hi_ = validate_box(model, (0.0, 0.0), spans, 0.0 if decay is None else decay, 1.0, acceleration)[1]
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
        c0 = solve_grid(model, (0.0, 0.0), initial_grid(model, (lo_, hi_)), decay, None, acceleration, 1e-6)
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
