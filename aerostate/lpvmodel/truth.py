"""The simulated truth beside a certificate: transits, worst searched rate profiles, periodic morphing.

What enters: an LPV model (open or closed loop), a rate, the span range, the decay rate
``alpha`` of the specification. What leaves: the worst amplification over all initial states
``max_t |Phi(t, 0)| e^{alpha t}`` of the LPV model along a maneuver, in the certificate's
coordinates (the transition matrix by fourth-order Magnus steps,
:func:`aerostate.timedomain.transition_matrix`), and the limits these give:

- :func:`transit_growth`, :func:`transit_limit`: one constant-rate transit through the whole
  span range (extension from the short end, retraction from the long end);
- :func:`worst_profile`, :func:`profile_limit`: a search over bang-bang rate profiles in the
  box (moves at the full rate, stops with dwells, acceleration-limited ramps when the
  certificate bounds the acceleration) for the largest ``max_t |Phi| e^{alpha t}``;
- :func:`floquet_multipliers`, :func:`floquet_limit`: the triangle wave between the span limits at
  ``+-r``, repeated: Floquet multipliers of the monodromy matrix (norm-independent).

A certificate for a box proves ``|z(t)| <= sqrt(gamma) e^{-alpha t} |z(0)|`` for every
maneuver in it, so each of these limits is an upper bound for the certified one (soundness)
and their ratio is the conservatism (docs/lpv.md section 5). Each is a *search*: a
simulated limit is where a simulated maneuver breaks the specification, an upper bound of
the true limit of the LPV model.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.linalg import expm

from ..checks import integer, real
from ..compat import warn_deprecated
from ..errors import InvalidParameterError
from ..specification import Spec, from_spec
from ..threads import blas_threads
from ..timedomain.integrators import transition_matrix

__all__ = ["DIRECTIONS", "Growth", "Limit", "Multipliers", "check_spec", "direction_sign", "floquet_limit",
           "floquet_multipliers", "frozen_transient", "scan_limit", "segment_system", "span_range", "transit_growth", "truth_shortcuts",
           "transit_limit"]

log = logging.getLogger(__name__)

#: Largest Magnus step (s) of the truth simulations; each step is halved until the commutator guard passes.
#: Measured on the 12-state model at 100 m/s (transits at 0.5-2 m/s against a step of 0.25 ms):
#: 1 ms gives ``max_t |Phi| e^{alpha t}`` within 0.3 %, 2 ms within 1.8 %.
MAX_STEP = 1e-3


@dataclass(frozen=True)
class Growth:
    """The worst amplification of one simulated maneuver over all initial states.

    Attributes
    ----------
    value : float
        ``max_t |Phi(t, 0)|_2 e^{alpha t}`` (the smallest ``B`` of a bound
        ``|z(t)| <= B e^{-alpha t} |z(0)|`` along this maneuver), sampled at the integration
        steps and refined between them around the largest peaks.
    time : float
        Where the maximum is (s).
    duration : float
        Length of the maneuver (s).
    step : float
        Magnus step used (s).
    what : str
        The maneuver in words.
    """

    value: float
    time: float
    duration: float
    step: float
    what: str


@dataclass(frozen=True)
class Limit:
    """A simulated rate limit: the smallest searched rate at which the specification breaks.

    Attributes
    ----------
    status : str
        ``"limited"`` (bracketed to ``tolerance``) or ``"meets_spec_to_search_limit"`` (no
        searched rate up to the search limit broke it: ``value`` is the search limit, a
        lower bound of this limit).
    value : float
        The largest rate (m/s, a magnitude) at which every searched rate up to it meets the
        specification (within ``tolerance``).
    broken : float or None
        The smallest rate found to break it (m/s).
    evaluations : list of (float, float)
        ``(rate, growth)`` of every simulation.
    """

    status: str
    value: float
    broken: float | None
    evaluations: tuple[tuple[float, float], ...]


def _free(model):
    f = int(model.free_states)
    return f, lambda L, r, a: np.asarray(model.A(L, r, a), dtype=float)[:f, :f]


def _clip(model, L: float) -> float:
    return float(min(max(L, model.grid[0]), model.grid[-1]))


def segment_system(model, L0: float, r0: float, a: float):
    """``t -> A(L(t), r(t), a)`` of the free response on the segment ``r = r0 + a t``, ``L = L0 + r0 t + a t^2 / 2``."""
    _, A = _free(model)
    return lambda t: A(_clip(model, L0 + r0 * t + 0.5 * a * t * t), r0 + a * t, a)


def _transition(model, L0: float, r0: float, a: float, T: float, step: float | None):
    """``Phi`` of a segment over ``[0, T]`` (:func:`segment_system`), halving the step on a guard trip."""
    system = segment_system(model, L0, r0, a)
    h = MAX_STEP if step is None else float(step)
    for _ in range(6):
        tr = transition_matrix(system, T, min(h, T))
        if tr.success:
            return tr, h
        h *= 0.5
    raise InvalidParameterError("step", h, f"the Magnus guard still trips at step {h:.2g} s: {tr.message}",
                                "aerostate.lpvmodel.truth")


def _refined_max(system, tr, decay: float, peaks: int = 4, samples: int = 8) -> tuple[float, float]:
    """``max_t |Phi(t)| e^{decay t}`` between the steps around the largest sampled peaks.

    The norm has sharp peaks (the stiff basis vector oscillates at about 3000 rad/s); sampled
    at 1 ms the maximum of a transit was 3 % low. Around each of the ``peaks`` largest local
    maxima the transition is resumed from the step before and sampled ``samples`` times per
    step (one Magnus step from that point to each sample time).
    """
    g = tr.norms * np.exp(decay * tr.t)
    best_k = int(np.argmax(g))
    best = (float(g[best_k]), float(tr.t[best_k]))
    inner = np.flatnonzero((g[1:-1] >= g[:-2]) & (g[1:-1] >= g[2:])) + 1
    cand = sorted(int(k) for k in inner[np.argsort(-g[inner])][:peaks])
    h = float(tr.t[1] - tr.t[0])
    Phi, t_at = np.eye(tr.matrix.shape[0]), 0.0  # resumed from one candidate to the next: one pass in all
    for k in cand:
        t0 = float(tr.t[k - 1])
        if t0 > t_at:
            Phi = transition_matrix(lambda s, a=t_at: system(a + s), t0 - t_at, h * (1 + 1e-9)).matrix @ Phi
            t_at = t0
        for tau in np.linspace(0.0, 2 * h, 2 * samples + 1)[1:]:
            P = transition_matrix(lambda s, t0=t0: system(t0 + s), tau, tau).matrix @ Phi
            v = float(np.linalg.norm(P, 2) * math.exp(decay * (t0 + tau)))
            if v > best[0]:
                best = (v, t0 + tau)
    return best


def truth_shortcuts(spec: Spec | None, where: str, spans, decay: float, amplification: float) -> tuple:
    """``(spans, decay, amplification)`` of a truth function from ``spec`` (absolute numbers) or as given."""
    if spec is not None:
        spec.require_absolute(where)
    kw = from_spec(spec, where, spans=(spans, None), decay=(decay, 0.0), amplification=(amplification, np.inf))
    return kw["spans"], kw["decay"], kw["amplification"]


def check_spec(where: str, decay: float = 0.0, amplification: float = np.inf, search_limit: float = 1.0,
               tolerance: float = 0.1, scan: int = 1, low: float | None = None, step: float | None = None) -> dict:
    """The validated common arguments of the truth functions (one line naming the field when one is wrong)."""
    out = {"decay": real(decay, "decay", where, low=0.0, unit="1/s"),
           "amplification": real(amplification, "amplification", where, low=0.0, low_open=True, finite=False),
           "tolerance": real(tolerance, "tolerance", where, low=0.0, low_open=True, unit="m/s"),
           "scan": integer(scan, "scan", where, low=1)}
    out["search_limit"] = real(search_limit, "search_limit", where, low=out["tolerance"], low_open=True, unit="m/s",
                               allowed=f"it must be a rate > tolerance = {out['tolerance']:g} (m/s)")
    out["low"] = None if low is None else real(low, "low", where, low=0.0, low_open=True, unit="m/s")
    out["step"] = None if step is None else real(step, "step", where, low=0.0, low_open=True, unit="s")
    return out


#: The two morphing directions, as the rate's sign.
DIRECTIONS = {"extension": 1, "retraction": -1}


def direction_sign(direction, where: str) -> int:
    """``+1`` for ``"extension"``, ``-1`` for ``"retraction"`` (the integers +1/-1 are deprecated)."""
    if isinstance(direction, str) and direction in DIRECTIONS:
        return DIRECTIONS[direction]
    if not isinstance(direction, bool) and direction in (1, -1):
        warn_deprecated(f"{where}: direction={direction}", 'direction="extension" or "retraction"', stacklevel=4)
        return int(direction)
    raise InvalidParameterError("direction", direction, '"extension" or "retraction"', where)


def span_range(model, spans) -> tuple[float, float]:
    """``spans`` as ``(lo, hi)`` inside the model's grid (the whole grid when None), validated."""
    lo, hi = (float(model.grid[0]), float(model.grid[-1])) if spans is None else (float(spans[0]), float(spans[1]))
    if not (model.grid[0] - 1e-9 <= lo < hi <= model.grid[-1] + 1e-9):
        raise InvalidParameterError("spans", spans, f"need lo < hi inside the model's range "
                                    f"[{model.grid[0]}, {model.grid[-1]}] m", "aerostate.lpvmodel.truth")
    return lo, hi


def transit_growth(model, rate: float, spans: tuple[float, float] | None = None, decay: float = 0.0,
                   step: float | None = None) -> Growth:
    """One constant-rate transit through the span range: ``max_t |Phi(t, 0)| e^{decay t}``.

    ``rate > 0`` extends from the short end to the long end, ``rate < 0`` retracts the other
    way; the transit ends on arrival. The initial state is the worst one at every instant
    (the spectral norm of the transition matrix of the free response, in the LPV
    coordinates, i.e. those of the certificates).

    Examples
    --------
    >>> import aerostate
    >>> from functools import partial
    >>> m = aerostate.lpv(partial(aerostate.asapp, outboard_ea=0.33), 90.0, spans=(6.096, 6.858), modes=2, lags=1)
    >>> g = transit_growth(m, 5.0, decay=0.5)
    >>> g.value >= 1.0, round(g.duration, 4)
    (True, 0.1524)
    """
    rate = real(rate, "rate", "transit_growth", allowed="a transit needs a finite non-zero rate (m/s)")
    if rate == 0:
        raise InvalidParameterError("rate", rate, "a transit needs a finite non-zero rate (m/s)", "transit_growth")
    decay, step = (check_spec("transit_growth", decay=decay, step=step)[k] for k in ("decay", "step"))
    lo, hi = span_range(model, spans)
    T = (hi - lo) / abs(rate)
    L0 = lo if rate > 0 else hi
    with blas_threads(1):
        tr, h = _transition(model, L0, float(rate), 0.0, T, step)
        value, t = _refined_max(segment_system(model, L0, float(rate), 0.0), tr, float(decay))
    what = f"{'extension' if rate > 0 else 'retraction'} {lo:g}-{hi:g} m at {abs(rate):.3g} m/s"
    return Growth(value, t, T, h, what)


def scan_limit(growth_at, amplification: float, search_limit: float, tolerance: float,
               scan: int = 5, low: float | None = None) -> Limit:
    """The smallest rate at which ``growth_at(rate) > amplification``: a scan upwards, then bisection.

    The scan visits ``low`` (default ``search_limit / scan``) and ``scan`` equally spaced rates up to
    ``search_limit``; the first breaking rate is bracketed with the last passing one (or 0) and
    the bracket halved to ``tolerance``. Rates below ``low`` are not simulated.
    """
    evals: list[tuple[float, float]] = []

    def breaks(r: float) -> bool:
        g = float(growth_at(r))
        evals.append((r, g))
        return not g <= amplification

    rates = np.linspace(search_limit / scan, search_limit, scan)
    if low is not None and low < rates[0]:
        rates = np.concatenate([[low], rates])
    lo = 0.0
    for r in rates:
        if breaks(float(r)):
            hi = float(r)
            while hi - lo > tolerance:
                mid = 0.5 * (lo + hi)
                if breaks(mid):
                    hi = mid
                else:
                    lo = mid
            return Limit("limited", lo, hi, tuple(evals))
        lo = float(r)
    return Limit("meets_spec_to_search_limit", float(search_limit), None, tuple(evals))


def transit_limit(model, direction: str, spans=None, decay: float = 0.0, amplification: float = np.inf,
                  search_limit: float = 10.0, tolerance: float = 0.25, scan: int = 5,
                  low: float | None = None, *, spec: Spec | None = None) -> Limit:
    """The simulated one-way limit: the smallest constant rate whose transit breaks the specification.

    ``direction`` ``"extension"`` or ``"retraction"``; the specification is met when
    ``max_t |Phi(t, 0)| e^{decay t} <= amplification`` (:func:`scan_limit`).
    """
    direction = direction_sign(direction, "transit_limit")
    spans, decay, amplification = truth_shortcuts(spec, "transit_limit", spans, decay, amplification)
    a = check_spec("transit_limit", decay, amplification, search_limit, tolerance, scan, low)
    return scan_limit(lambda r: transit_growth(model, direction * r, spans, a["decay"]).value, a["amplification"],
                      a["search_limit"], a["tolerance"], a["scan"], a["low"])


@dataclass(frozen=True)
class Multipliers:
    """Floquet multipliers of a periodic maneuver (:func:`floquet_multipliers`).

    Attributes
    ----------
    multipliers : ndarray of complex
        Eigenvalues of the monodromy matrix ``Phi(T, 0)`` (independent of the state norm).
    period : float
        ``T`` (s).
    """

    multipliers: NDArray[np.complex128]
    period: float

    @property
    def spectral_radius(self) -> float:
        """``max |mu|``: above 1 the periodic maneuver grows."""
        return float(np.max(np.abs(self.multipliers)))


def floquet_multipliers(model, rate: float, spans=None, step: float | None = None) -> Multipliers:
    """Floquet multipliers of the triangle wave between the span limits at ``+-rate`` and its period.

    One period: extension from the short to the long end at ``|rate|``, retraction back at
    ``|rate|`` (constant-rate segments; the rate reverses at the span limits). The multipliers
    are the eigenvalues of the monodromy matrix ``Phi(T, 0)``, independent of the state norm.
    (Of an LPV model; :func:`aerostate.floquet` is the same for the wing family's time-varying
    equations with any schedule.)
    """
    rate = real(rate, "rate", "floquet_multipliers", low=0.0, low_open=True,
                allowed="a periodic maneuver needs a finite rate > 0 (m/s)")
    step = check_spec("floquet_multipliers", step=step)["step"]
    lo, hi = span_range(model, spans)
    T = (hi - lo) / rate
    with blas_threads(1):
        out, _ = _transition(model, lo, float(rate), 0.0, T, step)
        back, _ = _transition(model, hi, -float(rate), 0.0, T, step)
        mu = np.linalg.eigvals(back.matrix @ out.matrix)
    return Multipliers(mu, 2 * T)


def floquet(model, rate: float, spans=None, step: float | None = None) -> tuple[NDArray[np.complex128], float]:
    """Deprecated: :func:`floquet_multipliers` (a result object; ``aerostate.floquet`` is another function)."""
    warn_deprecated("aerostate.lmi.floquet", "aerostate.lpvmodel.floquet_multipliers (it returns a Multipliers result)")
    res = floquet_multipliers(model, rate, spans, step)
    return res.multipliers, res.period


def floquet_limit(model, spans=None, decay: float = 0.0, search_limit: float = 10.0, tolerance: float = 0.25,
                  scan: int = 5, low: float | None = None, *, spec: Spec | None = None) -> Limit:
    """The largest ``r`` of the triangle wave at ``+-r`` whose spectral radius stays below ``exp(-decay T)``.

    Reported through :func:`scan_limit` on ``rho(r) e^{decay T(r)}`` against 1 (``evaluations``
    hold that ratio). A certificate of the box ``(-r, r)`` with decay ``alpha`` implies
    ``rho <= exp(-alpha T)``, so its rate lies below this limit.
    """
    spans, decay, _ = truth_shortcuts(spec, "floquet_limit", spans, decay, np.inf)
    a = check_spec("floquet_limit", decay, 1.0, search_limit, tolerance, scan, low)

    def ratio(r: float) -> float:
        res = floquet_multipliers(model, r, spans)
        return res.spectral_radius * math.exp(a["decay"] * res.period)

    return scan_limit(ratio, 1.0, a["search_limit"], a["tolerance"], a["scan"], a["low"])


def frozen_transient(model, spans=None, decay: float = 0.0, horizon: float = 0.5, step: float = 2e-3,
                  span_points: int = 9) -> Growth:
    """The frozen wing's own worst transient: ``max over spans and t of |e^{A(L, 0) t}| e^{decay t}``.

    (Of an LPV model, in its coordinates; :func:`aerostate.timedomain.frozen_growth` is the growth
    rate of the wing family's frozen-time equations.)"""
    lo, hi = span_range(model, spans)
    decay = check_spec("frozen_transient", decay=decay)["decay"]
    horizon = real(horizon, "horizon", "frozen_transient", low=0.0, low_open=True, unit="s")
    step = real(step, "step", "frozen_transient", low=0.0, low_open=True, high=horizon, unit="s")
    span_points = integer(span_points, "span_points", "frozen_transient", low=1)
    f, A = _free(model)
    best = (1.0, 0.0, lo)
    n = int(math.ceil(horizon / step))
    with blas_threads(1):
        for L in np.linspace(lo, hi, int(span_points)):
            E = expm(A(L, 0.0, 0.0) * step)
            Phi = np.eye(f)
            stack = np.empty((n, f, f))
            for k in range(n):
                Phi = E @ Phi
                stack[k] = Phi
            g = np.linalg.norm(stack, 2, axis=(1, 2)) * np.exp(decay * step * np.arange(1, n + 1))
            k = int(np.argmax(g))
            if g[k] > best[0]:
                best = (float(g[k]), step * (k + 1), float(L))
    return Growth(best[0], best[1], horizon, step, f"frozen wing at {best[2]:.4g} m")
