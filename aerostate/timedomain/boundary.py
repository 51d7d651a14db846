"""Boundary speeds: the airspeed where a growth measure of the flutter mode crosses zero.

What enters: a growth measure (:mod:`aerostate.timedomain.measures`) as a function of the
airspeed. What leaves: a :class:`Boundary` with status (``"boundary"``, ``"below_range"``,
``"above_range"``, ``"failed"``), found by bracketing around a reference speed (e.g. the
rate-0 p-k flutter speed) and Brent's method: for whole maneuvers
(:func:`maneuver_boundary`) and for local constant-rate windows (:func:`local_boundary`),
simulated or frozen-time.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import brentq

from ..schedule import Schedule
from ..wing import SEA_LEVEL_DENSITY
from .family import AeroFamily
from .measures import Boundary, TrackedGrowth, frozen_growth, local_growth, tracked_growth

__all__ = ["Boundary", "NormBoundaries", "local_boundary", "maneuver_boundary", "maneuver_step", "norm_boundaries"]


class _GrowthUndefined(Exception):
    pass


def _boundary(f: Callable[[float], TrackedGrowth], value: Callable[[TrackedGrowth], float], v0: float,
              bracket: tuple[float, float], xtol: float, widest: tuple[float, float] = (0.6, 1.6)) -> Boundary:
    """Zero of ``value(f(V))`` (increasing in the speed ``V``) near ``v0``, bracket widened up to ``widest``."""
    cache: dict[float, tuple[float, TrackedGrowth]] = {}

    def g(V: float) -> float:
        if V not in cache:
            res = f(V)
            val = value(res)
            if not math.isfinite(val):
                raise _GrowthUndefined(f"the growth is not finite at {V:.2f} m/s ({res.status}: {res.message})")
            cache[V] = (val, res)
        return cache[V][0]

    lo, hi = bracket[0] * v0, bracket[1] * v0
    width = (bracket[1] - bracket[0]) * v0
    try:
        flo, fhi = g(lo), g(hi)
        while flo > 0 and lo > widest[0] * v0 * 1.0001:
            hi, fhi = lo, flo
            lo = max(widest[0] * v0, lo - width)
            flo = g(lo)
        while fhi < 0 and hi < widest[1] * v0 * 0.9999:
            lo, flo = hi, fhi
            hi = min(widest[1] * v0, hi + width)
            fhi = g(hi)
        if flo > 0:
            return Boundary("below_range", None, len(cache), f"growing already at {lo:.2f} m/s (lowest speed tried)",
                            None)
        if fhi < 0:
            return Boundary("above_range", None, len(cache), f"still decaying at {hi:.2f} m/s (highest speed "
                            "tried)", None)
        root = float(brentq(g, lo, hi, xtol=xtol))
    except _GrowthUndefined as exc:
        return Boundary("failed", None, len(cache), str(exc), None)
    nearest = min(cache, key=lambda V: abs(V - root))
    if abs(nearest - root) > xtol:
        g(root)
        nearest = root
    return Boundary("boundary", root, len(cache), "", cache[nearest][1])


def maneuver_step(rate: float, step: float = 2.5e-4, max_step: float = 1.25e-3) -> float:
    """Magnus step (s) of a maneuver at ``rate``: ``step`` at 10 m/s, scaled by ``10/|rate|``, at most ``max_step``.

    The step error grows with how fast the matrices change, i.e. with the rate and the acceleration
    of the smoothed starts and stops (the stiff basis vector, 11.9e3 rad/s, makes it large well
    below the step guard's limit). Measured on ASAPP EA 0.33c, GJ 100 % near the boundary, error of
    the action growth rate against a step 8 times smaller: 10 m/s maneuver at 5e-4 s: 0.012 1/s,
    at 2.5e-4 s: 4e-4 1/s; 2 m/s at 2.5e-3 s: 0.022 1/s, at 1.25e-3 s: 2.5e-3 1/s, at 6e-4 s: 1e-3;
    1 m/s at 2e-3 s: 2.5e-3 1/s, at 1e-3 s: 1.6e-4 1/s (the growth rate changes by about 0.3 1/s
    per m/s of airspeed near the boundary: 0.001 1/s is 0.003 m/s). docs/time-varying.md section 2.
    """
    return float(min(max_step, step * 10.0 / abs(rate)))


def maneuver_boundary(fam: AeroFamily, schedule: Schedule, reference: NDArray, around: float,
                      bracket: tuple[float, float] = (0.9, 1.1), xtol: float = 0.02, frozen: bool = False,
                      density: float = SEA_LEVEL_DENSITY, step: float = 5e-4, frozen_points: int = 41,
                      harmonics: int = 2) -> Boundary:
    """Airspeed where the maneuver amplification of the flutter mode is 1 (``frozen``: where ``exp(int sigma dt)`` is).

    The search starts from ``bracket`` times ``around`` (e.g. the rate-0 p-k flutter speed) and
    widens it up to ``(0.6, 1.6)`` times ``around``. ``step`` is the Magnus step (s).
    """
    if frozen:
        return _boundary(lambda V: frozen_growth(fam, V, schedule, reference, density, frozen_points),
                         lambda g: math.log(g.frozen_amplification), around, bracket, xtol)
    return _boundary(lambda V: tracked_growth(fam, V, schedule, reference, density, step, frozen_points,
                                              harmonics=harmonics),
                     lambda g: math.log(g.amplification), around, bracket, xtol)


def local_boundary(fam: AeroFamily, span: float, rate: float, reference: NDArray, around: float,
                   cycles: float = 6.0, bracket: tuple[float, float] = (0.9, 1.1), xtol: float = 0.02,
                   frozen: bool = False, density: float = SEA_LEVEL_DENSITY, step: float = 2e-3,
                   frozen_points: int = 21, harmonics: int = 2) -> Boundary:
    """Airspeed where the local growth rate over a ``cycles``-cycle window passing ``span`` at ``rate`` is 0.

    ``frozen``: where the mean frozen-time real part over the same window is 0. Raises
    :class:`InvalidParameterError` when the window leaves the family's span range.
    """
    def f(V: float) -> TrackedGrowth:
        return local_growth(fam, V, span, rate, reference, cycles, density, step, frozen_points,
                            simulated=not frozen, harmonics=harmonics)

    return _boundary(f, (lambda g: g.frozen_growth_rate) if frozen else (lambda g: g.growth_rate), around,
                     bracket, xtol)


@dataclass(frozen=True)
class NormBoundaries:
    """Zero-growth airspeeds of several measures found with shared simulations (:func:`norm_boundaries`).

    Attributes
    ----------
    speeds : dict
        Boundary airspeed (m/s) per key, None where not found (see ``statuses``).
    statuses : dict
        ``"boundary"``, ``"below_range"``, ``"above_range"`` or ``"failed"`` per key.
    errors : dict
        Estimated error of each speed (m/s): the change of the root between interpolating
        polynomials of two successive degrees through the evaluated speeds.
    evaluations : int
        Simulations used (for every key together).
    at : dict
        Airspeed -> evaluation (e.g. :class:`~aerostate.timedomain.norms.NormGrowth`) of every speed tried.
    """

    speeds: dict
    statuses: dict
    errors: dict
    evaluations: int
    message: str
    at: dict


def _interp_root(xs: list[float], ys: list[float], i: int, degree: int) -> float | None:
    """Root in ``[xs[i], xs[i+1]]`` of the polynomial of ``degree`` through the points nearest that interval."""
    lo = max(0, min(i - (degree - 1) // 2, len(xs) - degree - 1))
    sel = slice(lo, lo + degree + 1)
    x, y = np.asarray(xs[sel]), np.asarray(ys[sel])
    if x.size < degree + 1:
        return None
    c = np.polynomial.polynomial.Polynomial.fit(x, y, degree)
    roots = [r.real for r in c.roots() if abs(r.imag) < 1e-9 and xs[i] - 1e-9 <= r.real <= xs[i + 1] + 1e-9]
    return float(roots[0]) if roots else None


def norm_boundaries(f: Callable[[float], object], values: Callable[[object], dict], guesses: dict, around: float,
                    xtol: float = 0.002, spread: float = 0.004, widest: tuple[float, float] = (0.6, 1.6),
                    max_evaluations: int = 14, secondary: tuple[str, ...] = ()) -> NormBoundaries:
    """Zero crossings (from below, increasing speed) of several growth measures of one family of simulations.

    ``f(V)`` is one evaluation (a simulation), ``values(f(V))`` a dict key -> growth (finite, or NaN
    when undefined). The first speeds bracket ``guesses`` (key -> predicted boundary, e.g. the
    adiabatic prediction, or ``around``) by ``spread`` (relative); the bracket is widened up to
    ``widest`` times ``around`` for keys it misses. Each root is interpolated by polynomials through
    the evaluated speeds next to its sign change; a key converges when two successive degrees agree
    within ``xtol`` (m/s); otherwise the next speed is its best root estimate. Most keys converge
    together: the measures differ by a nearly speed-independent amount, so one set of simulations
    serves them all. ``secondary`` keys of ``values`` never ask for an evaluation of their own: their
    roots are interpolated between the speeds the other keys needed (status ``"outside_evaluations"``
    when those do not bracket it).
    """
    cache: dict[float, dict] = {}
    raw: dict[float, object] = {}

    def ev(V: float) -> None:
        V = float(V)
        if V not in cache:
            raw[V] = res = f(V)
            cache[V] = values(res)

    keys = list(guesses)
    g = [v for v in guesses.values() if v is not None and math.isfinite(v)] or [around]
    lim = (widest[0] * around, widest[1] * around)
    lo, hi = max(lim[0], min(g) * (1 - spread)), min(lim[1], max(g) * (1 + spread))
    for V in (lo, hi, 0.5 * (lo + hi)):
        ev(V)
    step = max(hi - lo, 0.01 * around)
    speeds, statuses, errors = {}, {}, {}
    while len(cache) < max_evaluations:
        xs = sorted(cache)
        pending = None
        for k in keys:
            ys = [cache[x][k] for x in xs]
            if not all(math.isfinite(y) for y in ys):
                statuses[k], speeds[k], errors[k] = "failed", None, None
                continue
            idx = [i for i in range(len(xs) - 1) if ys[i] <= 0 < ys[i + 1]]
            if not idx:
                if ys[0] > 0 and xs[0] > lim[0] * 1.0001:
                    pending = pending or max(lim[0], xs[0] - step)
                elif ys[-1] <= 0 and xs[-1] < lim[1] * 0.9999:
                    pending = pending or min(lim[1], xs[-1] + step)
                statuses[k], speeds[k], errors[k] = ("below_range" if ys[0] > 0 else "above_range"), None, None
                continue
            i = idx[0]
            roots = [r for r in (_interp_root(xs, ys, i, d) for d in (1, 2, 3)) if r is not None]
            best = roots[-1]
            err = abs(roots[-1] - roots[-2]) if len(roots) > 1 else math.inf
            speeds[k], errors[k], statuses[k] = best, err, "boundary"
            if err > xtol and pending is None:
                near = min(abs(best - x) for x in xs)
                pending = best if near > 0.1 * xtol else 0.5 * (xs[i] + xs[i + 1])
        if pending is None:
            break
        ev(pending)
    xs = sorted(cache)
    for k in secondary:
        ys = [cache[x].get(k, math.nan) for x in xs]
        idx = [i for i in range(len(xs) - 1) if ys[i] <= 0 < ys[i + 1]] if all(map(math.isfinite, ys)) else []
        if not idx:
            statuses[k], speeds[k], errors[k] = "outside_evaluations", None, None
            continue
        roots = [r for r in (_interp_root(xs, ys, idx[0], d) for d in (1, 2, 3)) if r is not None]
        speeds[k], statuses[k] = roots[-1], "boundary"
        errors[k] = abs(roots[-1] - roots[-2]) if len(roots) > 1 else math.inf
    unconverged = [k for k in keys if statuses.get(k) == "boundary" and errors[k] > xtol]
    msg = f"not converged to {xtol} m/s in {len(cache)} evaluations: {', '.join(unconverged)}" if unconverged else ""
    return NormBoundaries(speeds, statuses, errors, len(cache), msg, raw)
