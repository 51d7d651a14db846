"""The morphing envelope: certified rate limits against airspeed, beside the frozen-time ones.

For each airspeed :func:`morphing_envelope` gives

- the LMI-certified extension and retraction limits (:func:`aerostate.lmi.rate_limits`);
- the frozen-time limits of the same LPV model: the smallest constant rate at which a
  frozen eigenvalue of ``A(L, r)`` reaches ``Re = -decay`` somewhere in the span range
  (:func:`frozen_limits`);
- the frozen-time p-k limits: the smallest rate at which the p-k flutter speed of the
  frozen wing, minimised over the grid spans, falls to the airspeed
  (:func:`pk_flutter_table`, :func:`pk_limits`) -- "the rate at which p-k says the frozen
  wing flutters".

The frozen-time limits say nothing about a maneuver (docs/time-varying.md); they are drawn
beside the certificate so the user sees its conservatism.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from concurrent.futures import Executor
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from ..errors import InvalidParameterError
from ..workers import process_pool
from ..stability import flutter
from ..wing import Wing
from .limits import DEFAULT_DECAY_FRACTION, DEFAULT_GAMMA_FACTOR, RateLimits, rate_limits
from .lpvmodel import LPVModel, lpv

__all__ = ["Envelope", "frozen_limits", "morphing_envelope", "pk_flutter_table", "pk_limits"]

log = logging.getLogger(__name__)


def frozen_limits(model: LPVModel, spans: tuple[float, float] | None = None, decay: float = 0.0,
                  search_limit: float = 20.0, rates: int = 81, span_points: int = 17) -> dict:
    """Frozen-time rate limits of an LPV model (eigenvalues at constant rate, no certificate).

    Returns ``{"extension": r or None, "retraction": r or None, "status": ...}``: the
    smallest rate magnitude (searched on ``rates`` points up to ``search_limit`` and refined
    linearly) at which ``max Re lambda(A(L, r)) >= -decay`` for some span; the search limit
    when none; None and status ``"no stable rate"`` when the frozen wing already fails at
    rate 0.
    """
    lo, hi = (model.spans[0], model.spans[-1]) if spans is None else spans
    Ls = np.linspace(lo, hi, span_points)

    def worst(r: float) -> float:
        return max(float(np.max(model.frozen_eigenvalues(L, r).real)) for L in Ls) + decay

    w0 = worst(0.0)
    if w0 >= 0:
        return {"extension": None, "retraction": None, "status": "no stable rate"}
    out = {"status": "limited"}
    for name, sign in (("extension", 1.0), ("retraction", -1.0)):
        prev_r, prev_w = 0.0, w0
        out[name] = float(search_limit)
        for r in np.linspace(0.0, search_limit, rates)[1:]:
            w = worst(sign * r)
            if w >= 0:
                out[name] = float(prev_r + (r - prev_r) * (-prev_w) / (w - prev_w))
                break
            prev_r, prev_w = r, w
    return out


def pk_flutter_table(family: Callable[[float], Wing], spans: NDArray, rates: NDArray) -> NDArray[np.float64]:
    """p-k flutter speed (m/s; NaN when none below the search limit) at each span and rate."""
    V = np.full((len(spans), len(rates)), np.nan)
    for i, L in enumerate(spans):
        wing = family(float(L))
        for j, r in enumerate(rates):
            res = flutter(wing, rate=float(r))
            if res.flutter_speed is not None:
                V[i, j] = res.flutter_speed
    return V


def pk_limits(table: NDArray, rates: NDArray, speed: float) -> dict:
    """Frozen-time p-k rate limits at ``speed`` from :func:`pk_flutter_table`.

    The frozen wing flutters at rate ``r`` when ``min over spans V_f(L, r) <= speed``; the
    limit in each direction is the smallest ``|r|`` where that happens (linear interpolation
    between tabulated rates), the largest tabulated ``|r|`` when never, None (status "no
    stable rate") when it does already at rate 0.
    """
    rates = np.asarray(rates, dtype=float)
    vmin = np.nanmin(np.where(np.isnan(table), np.inf, table), axis=0)
    i0 = int(np.argmin(np.abs(rates)))
    if vmin[i0] <= speed:
        return {"extension": None, "retraction": None, "status": "no stable rate"}
    out = {"status": "limited"}
    for name, idx in (("extension", range(i0 + 1, rates.size)), ("retraction", range(i0 - 1, -1, -1))):
        prev = i0
        out[name] = float(abs(rates[list(idx)[-1]])) if len(idx) else 0.0
        for j in idx:
            if vmin[j] <= speed:
                t = (vmin[prev] - speed) / (vmin[prev] - vmin[j])
                out[name] = float(abs(rates[prev] + t * (rates[j] - rates[prev])))
                break
            prev = j
    return out


@dataclass(frozen=True)
class Envelope:
    """Certified and frozen-time rate limits against airspeed (see the module docstring)."""

    speeds: NDArray[np.float64]
    certified: tuple[RateLimits, ...]
    frozen_ss: tuple[dict, ...]
    frozen_pk: tuple[dict, ...]
    spans: tuple[float, float]
    decay: float | None
    gamma: float | None
    search_limit: float
    label: str = ""
    gamma_factor: float = DEFAULT_GAMMA_FACTOR
    decay_fraction: float = DEFAULT_DECAY_FRACTION
    pk_rates: NDArray | None = field(default=None, repr=False)
    pk_table: NDArray | None = field(default=None, repr=False)

    def records(self) -> list[dict]:
        """One JSON-ready record per airspeed."""
        out = []
        for r, fs, fp in zip(self.certified, self.frozen_ss, self.frozen_pk):
            d = r.as_dict()
            d.update(frozen_ss_extension=fs["extension"], frozen_ss_retraction=fs["retraction"],
                     frozen_pk_extension=fp["extension"], frozen_pk_retraction=fp["retraction"])
            out.append(d)
        return out


def sdp_pool(workers: int = 2) -> Executor:
    """A process pool safe for SDP solves: workers are *spawned*, not forked.

    Clarabel's linear algebra runs on a thread pool; a process forked after the parent
    has solved an SDP inherits that pool's locks and can hang (seen here: a forked pool
    created after a solve in the parent never started its tasks). Spawned workers import
    aerostate afresh (about 2 s each) and are safe whatever the parent did. Like every pool of
    aerostate (:func:`aerostate.workers.process_pool`) they ignore Ctrl-C and exit with their parent.
    """
    return process_pool(workers, context="spawn")


def _one_speed(args) -> tuple[RateLimits, dict]:
    family, V, spans, decay, fraction, gamma, factor, acceleration, tolerance, search_limit, opts = args
    model = lpv(family, V, spans=spans, **opts)
    [res] = rate_limits(model, [V], spans=spans, decay=decay, decay_fraction=fraction, gamma=gamma,
                        gamma_factor=factor, acceleration=acceleration, tolerance=tolerance,
                        search_limit=search_limit)
    return res, frozen_limits(model, spans, res.decay, search_limit)


def morphing_envelope(family: Callable[[float], Wing], speeds, spans: tuple[float, float] = (6.096, 7.62),
                      decay: float | None = None, decay_fraction: float = DEFAULT_DECAY_FRACTION,
                      gamma: float | None = None,
                      gamma_factor: float = DEFAULT_GAMMA_FACTOR, acceleration: float = 0.0,
                      tolerance: float = 0.25, search_limit: float = 10.0, pk: bool = True,
                      pk_spans: int = 5, pk_rates: int = 17, executor: Executor | None = None, label: str = "",
                      **lpv_options) -> Envelope:
    """Certified and frozen-time rate limits of a wing family at each airspeed.

    ``executor`` (any ``concurrent.futures.Executor``, e.g. :func:`sdp_pool`: a process
    pool of spawned workers; a *forked* pool created after this process solved an SDP can
    hang) runs the airspeeds in parallel; ``pk=False`` skips the p-k table (``pk_spans`` x ``pk_rates``
    flutter solutions over ``[-search_limit, search_limit]``).
    """
    speeds = np.atleast_1d(np.asarray(speeds, dtype=float))
    if speeds.ndim != 1 or speeds.size == 0 or not np.all(np.isfinite(speeds)) or np.any(speeds <= 0):
        raise InvalidParameterError("speeds", speeds, "need one or more finite airspeeds > 0 (m/s)",
                                    "morphing_envelope")
    jobs = [(family, float(V), spans, decay, decay_fraction, gamma, gamma_factor, acceleration, tolerance,
             search_limit, lpv_options)
            for V in speeds]
    results = list(executor.map(_one_speed, jobs)) if executor is not None else [_one_speed(j) for j in jobs]
    rts = pk_tab = None
    frozen_pk = tuple({"extension": None, "retraction": None, "status": "not computed"} for _ in speeds)
    if pk:
        rts = np.linspace(-search_limit, search_limit, int(pk_rates))
        pk_tab = pk_flutter_table(family, np.linspace(spans[0], spans[1], int(pk_spans)), rts)
        frozen_pk = tuple(pk_limits(pk_tab, rts, float(V)) for V in speeds)
    return Envelope(speeds, tuple(r for r, _ in results), tuple(f for _, f in results), frozen_pk,
                    (float(spans[0]), float(spans[1])), decay, gamma, float(search_limit), label,
                    float(gamma_factor), float(decay_fraction), rts, pk_tab)
