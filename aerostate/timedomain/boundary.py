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

from numpy.typing import NDArray
from scipy.optimize import brentq

from ..schedule import Schedule
from ..wing import SEA_LEVEL_DENSITY
from .family import AeroFamily
from .measures import TrackedGrowth, frozen_growth, local_growth, tracked_growth

__all__ = ["Boundary", "local_boundary", "maneuver_boundary", "maneuver_step"]


@dataclass(frozen=True)
class Boundary:
    """A time-domain or frozen-time boundary speed.

    Attributes
    ----------
    status : str
        ``"boundary"``, ``"below_range"`` (growing at the lowest speed tried),
        ``"above_range"`` (decaying at the highest) or ``"failed"``; ``message`` says more.
    speed : float or None
        The airspeed (m/s) of no net growth.
    evaluations : int
        Growth evaluations (simulations, or frozen-time tracks) used.
    at : TrackedGrowth or None
        The evaluation at ``speed``.
    """

    status: str
    speed: float | None
    evaluations: int
    message: str
    at: TrackedGrowth | None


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


def maneuver_step(rate: float, step: float = 5e-4, max_step: float = 2e-3) -> float:
    """Magnus step (s) of a maneuver at ``rate``: ``step`` at 10 m/s, scaled by ``10/|rate|``, at most ``max_step``.

    The step error grows with how fast the matrices change, i.e. with the rate (measured on
    ASAPP EA 0.13, GJ 1 %: at 1 m/s steps of 0.5, 1 and 2 ms give boundaries within
    0.003 m/s of one another; at 10 m/s 0.5 and 1 ms differ by 0.016 m/s).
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
