"""The time-domain morphing study: growth measured in time simulations, beside the frozen-time p-k curves.

For each ASAPP case (span, outboard EA, spring GJ) two time-domain measures of the flutter
boundary are computed against the morphing rate (MODEL.md section 3: frozen-time
eigenvalues are not growth rates; the physical effect of the rate shows in the growth of
the action):

- **local** (slow rates): the amplitude growth rate of the flutter mode over a window of
  ``cycles`` cycles at constant rate centred on the span, from a simulation started on
  the frozen flutter-mode shape. The growth is that of the structural action
  ``E/omega`` (half the slope of its logarithm), i.e. the growth of the amplitude relative
  to its adiabatic envelope (the action is the adiabatic invariant). The *local
  time-domain boundary* is the airspeed where it crosses zero; beside it the
  *frozen-time local boundary*, where the mean frozen-time real part of the same root
  over the same window crosses zero. The window covers ``|rate| T`` of span; when that is
  more than ``max_window_fraction`` of the span the result is not a property of one span
  and the row says ``window_too_long`` instead of a number.
- **maneuver**: the whole telescoping maneuver 6.096 -> 7.620 m (positive rate, extension)
  or 7.620 -> 6.096 m (negative rate, retraction), with smoothed start and stop
  (``smoothing_fraction``). The *maneuver amplification* is ``exp(s T / 2)`` with ``s`` the
  trend of ``log(action)`` over the run, fitted together with its oscillation at twice the
  mode's frequency (a straight line alone is biased by up to 2 m/s in the boundary over
  runs of one or two cycles; :func:`aerostate.timedomain.action_slope`); the *maneuver time-domain boundary*
  is the airspeed where it is 1, beside the *frozen-integrated boundary* where the
  frozen-time prediction ``exp(int sigma_frozen dt)`` along the same maneuver is 1. At
  10 m/s the maneuver lasts 0.15 s (0.17 s smoothed), under two cycles of the flutter
  mode: a "flutter speed" in the sense of sustained growth cannot be observed, only the
  speed of no net growth over that maneuver.

The flutter mode is followed by MAC from its shape at the rate-0 p-k flutter point (not
"the least-damped root", which below the flutter speed is often a lightly damped high
mode); the action uses the frozen-time frequency of that root (in vacuo it is the
mode's own frequency, whose action is the adiabatic invariant).

Cases run on any ``concurrent.futures.Executor`` (one task per case, with single-threaded
BLAS: :func:`aerostate.threads.blas_threads`); every finished case is cached in
``DIR/time_domain_cases/<key>.json`` so a rerun resumes. Everything here is computed on
the reduced fixed-basis family of :func:`aerostate.maneuver.aero_family` with Roger
aerodynamics; the p-k columns are the exact-Theodorsen frozen-time reference (at rate 0
the local boundaries match p-k within 0.05 % on the default model).
"""

from __future__ import annotations

import csv
import hashlib
import json
import logging
import math
import os
import time
from collections.abc import Callable, Iterable
from concurrent.futures import Executor
from dataclasses import asdict, dataclass
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import brentq

from .errors import InvalidParameterError
from .maneuver import AeroFamily, aero_family, simulate
from .model import DEFAULT_MODES
from .schedule import Schedule, from_callable, ramp
from .runner import atomic_write, run_cached
from .threads import blas_threads
from .timedomain import action_slope, frozen_mode, least_damped_mode
from .wing import ASAPP_ELEMENTS, SEA_LEVEL_DENSITY, asapp

__all__ = ["MANEUVER_SPANS", "TD_COLUMNS", "Boundary", "TimeDomainConfig", "TimeDomainResult", "TrackedGrowth",
           "blas_threads", "flutter_reference", "frozen_growth", "local_boundary", "local_growth", "local_window",
           "maneuver_boundary", "maneuver_schedule", "maneuver_step",
           "rate_effect", "rate_effect_lines", "read_time_domain_csv", "run_case", "run_time_domain",
           "summarize_time_domain", "tracked_growth", "write_time_domain_outputs"]

log = logging.getLogger(__name__)

#: Format version of the cached cases: bump when the computation changes.
TD_VERSION = 1
#: The reference paper's maneuver (m).
MANEUVER_SPANS = (6.096, 7.62)

TD_COLUMNS = ("span", "outboard_ea", "spring_gj", "measure", "rate", "status", "pk_flutter_speed",
              "pk_rate0_flutter_speed", "td_boundary", "frozen_boundary", "td_change", "frozen_change",
              "frequency", "window", "window_span_fraction", "start_span", "end_span", "duration",
              "window_bias", "tip_twist_ratio", "root_moment_ratio", "min_mac", "evaluations",
              "pk_start_span_speed", "pk_end_span_speed", "message")


# ----------------------------------------------------------------------------------------------
# Configuration
# ----------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class TimeDomainConfig:
    """Inputs of the time-domain study.

    Attributes
    ----------
    spans : tuple of float
        Spans (m) of the local measure and of the frozen p-k curves (default 6.111 m, 1 % of
        the maneuver).
    outboard_ea, spring_gj : tuple of float
        Outboard elastic axes (chord fractions) and spring GJ (fractions of Goland's).
    maneuver_rates : tuple of float
        Rates (m/s) of whole maneuvers between ``maneuver_spans``: positive = extension
        (6.096 -> 7.62 m), negative = retraction (7.62 -> 6.096 m). Non-zero.
    local_rates : tuple of float
        Constant rates (m/s) of the local windows around each span (0 allowed).
    maneuver_spans : (float, float)
        Shorter and longer span of the maneuver (m).
    smoothing_fraction : float
        Rise and fall time of the maneuver rate as a fraction of ``distance / |rate|``.
    cycles : float
        Length of the local window in cycles of the flutter mode.
    max_window_fraction : float
        Largest span change over a local window, as a fraction of the span, for which a
        local result is reported (else status ``window_too_long``).
    bracket : (float, float)
        Initial root-finding bracket as fractions of the case's rate-0 p-k flutter speed;
        widened up to ``(0.6, 1.6)`` when it does not bracket the boundary.
    xtol : float
        Absolute tolerance of the boundary speeds (m/s).
    step, max_step : float
        Magnus step (s) of a 10 m/s maneuver; a maneuver at rate ``r`` uses
        ``step * 10 / |r|``, at most ``max_step`` (:func:`maneuver_step`).
    local_step : float
        Magnus step (s) of the local windows (slow rates).
    frozen_points : int
        Frozen-time eigen-solutions along a schedule (for ``exp(int sigma dt)``).
    harmonics : int
        Harmonics of the within-cycle oscillation of the action fitted with its trend
        (0: a straight line, as :func:`aerostate.timedomain.maneuver_amplification`).
    elements, modes, points, density, max_speed
        Model: element counts, basis size, grid spans of the aerodynamic family, air
        density (kg/m^3) and the highest p-k speed searched (m/s).
    """

    spans: tuple[float, ...] = (6.111,)
    outboard_ea: tuple[float, ...] = (0.13, 0.33)
    spring_gj: tuple[float, ...] = (0.01, 0.1, 1.0)
    maneuver_rates: tuple[float, ...] = (-10.0, -5.0, -2.0, -1.0, 1.0, 2.0, 5.0, 10.0)
    local_rates: tuple[float, ...] = (-1.0, -0.5, -0.25, 0.0, 0.25, 0.5, 1.0)
    maneuver_spans: tuple[float, float] = MANEUVER_SPANS
    smoothing_fraction: float = 0.1
    cycles: float = 6.0
    max_window_fraction: float = 0.05
    bracket: tuple[float, float] = (0.9, 1.1)
    xtol: float = 0.02
    step: float = 5e-4
    max_step: float = 2e-3
    local_step: float = 2e-3
    frozen_points: int = 41
    harmonics: int = 2
    elements: tuple[int, int] = ASAPP_ELEMENTS
    modes: int = DEFAULT_MODES
    points: int = 16
    density: float = SEA_LEVEL_DENSITY
    max_speed: float = 340.0

    def __post_init__(self) -> None:
        where = "TimeDomainConfig"
        for name in ("spans", "outboard_ea", "spring_gj", "maneuver_rates", "local_rates"):
            raw = getattr(self, name)
            try:
                vals = tuple(float(v) for v in raw)
            except (TypeError, ValueError):
                raise InvalidParameterError(name, raw, "give a sequence of numbers", where) from None
            if not all(math.isfinite(v) for v in vals):
                raise InvalidParameterError(name, raw, "all values must be finite", where)
            object.__setattr__(self, name, tuple(sorted(set(vals))))
        for name in ("spans", "outboard_ea", "spring_gj"):
            if not getattr(self, name):
                raise InvalidParameterError(name, getattr(self, name), "give at least one value", where)
        if not self.maneuver_rates and not self.local_rates:
            raise InvalidParameterError("maneuver_rates", self.maneuver_rates,
                                        "give maneuver_rates or local_rates (or both)", where)
        if 0.0 in self.maneuver_rates:
            raise InvalidParameterError("maneuver_rates", self.maneuver_rates, "a whole maneuver needs a non-zero "
                                        "rate (m/s; + extension, - retraction); rate 0 belongs in local_rates", where)
        ms = tuple(float(v) for v in self.maneuver_spans)
        if len(ms) != 2 or not (1.8288 < ms[0] < ms[1]):
            raise InvalidParameterError("maneuver_spans", self.maneuver_spans,
                                        "give (shorter, longer) spans, both > 1.8288 m (the fixed outboard part)", where)
        object.__setattr__(self, "maneuver_spans", ms)
        for s in self.spans:
            if not s > 1.8288 * 1.05:
                raise InvalidParameterError("spans", self.spans, "every span must exceed 1.92 m (the ASAPP "
                                            "outboard part is 1.8288 m)", where)
        for e in self.outboard_ea:
            if not 0.0 <= e <= 1.0:
                raise InvalidParameterError("outboard_ea", self.outboard_ea, "chord fractions in [0, 1]", where)
        for g in self.spring_gj:
            if not g > 0:
                raise InvalidParameterError("spring_gj", self.spring_gj, "fractions of Goland's GJ, > 0", where)
        checks: list[tuple[str, bool, str]] = [
            ("smoothing_fraction", 0.0 <= self.smoothing_fraction <= 0.5, "in [0, 0.5]"),
            ("cycles", math.isfinite(self.cycles) and self.cycles >= 1.0, ">= 1 cycle"),
            ("max_window_fraction", 0.0 < self.max_window_fraction <= 0.5, "in (0, 0.5]"),
            ("xtol", math.isfinite(self.xtol) and self.xtol > 0, "> 0 (m/s)"),
            ("step", math.isfinite(self.step) and 0 < self.step <= 0.01, "in (0, 0.01] s"),
            ("max_step", math.isfinite(self.max_step) and self.step <= self.max_step <= 0.01, "in [step, 0.01] s"),
            ("local_step", math.isfinite(self.local_step) and 0 < self.local_step <= 0.01, "in (0, 0.01] s"),
            ("frozen_points", int(self.frozen_points) >= 5, ">= 5"),
            ("harmonics", 0 <= int(self.harmonics) <= 4, "an integer in [0, 4]"),
            ("modes", int(self.modes) >= 2, ">= 2"),
            ("points", int(self.points) >= 5, ">= 5 grid spans"),
            ("density", math.isfinite(self.density) and self.density > 0, "> 0 (kg/m^3)"),
            ("max_speed", math.isfinite(self.max_speed) and self.max_speed > 0, "> 0 (m/s)"),
        ]
        for name, ok, allowed in checks:
            if not ok:
                raise InvalidParameterError(name, getattr(self, name), f"it must be {allowed}", where)
        b = tuple(float(v) for v in self.bracket)
        if len(b) != 2 or not (0.0 < b[0] < 1.0 < b[1]):
            raise InvalidParameterError("bracket", self.bracket, "give (lo, hi) fractions of the p-k flutter "
                                        "speed with 0 < lo < 1 < hi", where)
        object.__setattr__(self, "bracket", b)
        el = self.elements
        el = (int(el), int(el)) if isinstance(el, (int, np.integer)) else tuple(int(e) for e in el)
        if len(el) != 2 or min(el) < 1:
            raise InvalidParameterError("elements", self.elements, "(inboard, outboard) counts >= 1", where)
        object.__setattr__(self, "elements", el)
        for name in ("frozen_points", "harmonics", "modes", "points"):
            object.__setattr__(self, name, int(getattr(self, name)))

    def cases(self) -> list[tuple[float, float, float]]:
        """``(span, outboard_ea, spring_gj)`` of every case (one task each)."""
        return [(s, e, g) for s in self.spans for g in self.spring_gj for e in self.outboard_ea]

    def family_range(self, span: float) -> tuple[float, float]:
        """Span range of the aerodynamic family of a case: the maneuver and the local windows (with margin)."""
        lo = min(self.maneuver_spans[0], span * (1 - self.max_window_fraction)) if self.maneuver_rates else \
            span * (1 - self.max_window_fraction)
        hi = max(self.maneuver_spans[1], span * (1 + self.max_window_fraction)) if self.maneuver_rates else \
            span * (1 + self.max_window_fraction)
        if not self.maneuver_rates and self.local_rates == (0.0,):
            lo, hi = span * 0.98, span * 1.02
        return float(lo), float(hi)


def maneuver_schedule(rate: float, spans: tuple[float, float] = MANEUVER_SPANS,
                      smoothing_fraction: float = 0.1) -> Schedule:
    """The whole maneuver at ``|rate|``: extension ``spans[0] -> spans[1]`` for rate > 0, retraction for < 0."""
    if not (math.isfinite(rate) and rate != 0):
        raise InvalidParameterError("rate", rate, "a maneuver needs a finite non-zero rate (m/s)", "maneuver_schedule")
    a, b = (spans[0], spans[1]) if rate > 0 else (spans[1], spans[0])
    ts = smoothing_fraction * abs(b - a) / abs(rate)
    return ramp(a, b, abs(rate), smoothing=ts)


# ----------------------------------------------------------------------------------------------
# Growth of the flutter mode, simulated and frozen-time
# ----------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class TrackedGrowth:
    """Growth of the flutter mode along a schedule, simulated and frozen-time.

    Attributes
    ----------
    status : str
        ``"ok"``, ``"solver_failed"`` or ``"tracking_failed"`` (with ``message``).
    amplification : float
        Simulated amplitude ratio ``exp(s T / 2)`` (``s``: least-squares slope of
        ``log(action)``, action ``E / omega_frozen``); NaN when not simulated.
    growth_rate : float
        ``log(amplification) / T`` (1/s).
    frozen_amplification : float
        ``exp(int_0^T sigma_frozen dt)``; ``frozen_growth_rate`` its logarithm over ``T``.
    frequency : float
        Mean frozen-time frequency of the tracked root (rad/s).
    tip_twist_ratio, root_moment_ratio : float
        Peak |value| over the last cycle over the peak over the first cycle (cycles capped
        at half the duration); NaN when not simulated.
    min_mac : float
        Smallest MAC of the tracked root: with the reference at the start, then step to step.
    """

    status: str
    message: str
    speed: float
    duration: float
    amplification: float
    growth_rate: float
    frozen_amplification: float
    frozen_growth_rate: float
    frequency: float
    tip_twist_ratio: float
    root_moment_ratio: float
    min_mac: float
    rhs_calls: int


def flutter_reference(fam: AeroFamily, span: float, speed: float, density: float = SEA_LEVEL_DENSITY) -> NDArray:
    """Structural part ``q`` of the flutter-mode eigenvector (least-damped root just above the flutter speed)."""
    _, vec = least_damped_mode(fam, speed, span, 0.0, density)
    return vec[:fam.size]


def _track(fam: AeroFamily, speed: float, schedule: Schedule, reference: NDArray, density: float,
           points: int, T: float) -> tuple[NDArray, NDArray, NDArray, NDArray, float]:
    """Frozen-time root tracked by MAC along the schedule: times, real parts, frequencies, start vector, min MAC."""
    tf = np.linspace(0.0, T, points)
    sig, om = np.empty(points), np.empty(points)
    r = reference
    worst = 1.0
    vec0 = None
    for i, t in enumerate(tf):
        L, v, a = schedule(t)
        lam, vec, mac = frozen_mode(fam, speed, L, v, r, density, a)
        if vec0 is None:
            vec0 = vec
        sig[i], om[i] = lam.real, abs(lam.imag)
        r = vec[:fam.size]
        worst = min(worst, mac)
    return tf, sig, om, vec0, worst


_MAC_LIMIT = 0.8


def frozen_growth(fam: AeroFamily, speed: float, schedule: Schedule, reference: NDArray,
                  density: float = SEA_LEVEL_DENSITY, points: int = 41, t_end: float | None = None) -> TrackedGrowth:
    """Frozen-time prediction only (no simulation): ``exp(int sigma_frozen dt)`` of the tracked root."""
    T = schedule.duration if t_end is None else float(t_end)
    tf, sig, om, _, worst = _track(fam, speed, schedule, reference, density, points, T)
    integral = float(np.trapezoid(sig, tf))
    status, msg = ("ok", "") if worst > _MAC_LIMIT else ("tracking_failed", f"frozen-mode MAC fell to {worst:.2f}")
    nan = float("nan")
    return TrackedGrowth(status, msg, float(speed), T, nan, nan, math.exp(integral), integral / T,
                         float(np.mean(om)), nan, nan, worst, 0)


def _peak_ratio(t: NDArray, y: NDArray, period_start: float, period_end: float) -> float:
    T = t[-1] - t[0]
    a = np.abs(y[t <= t[0] + min(period_start, 0.5 * T)]).max()
    b = np.abs(y[t >= t[-1] - min(period_end, 0.5 * T)]).max()
    return float(b / a) if a > 0 else float("nan")


def tracked_growth(fam: AeroFamily, speed: float, schedule: Schedule, reference: NDArray,
                   density: float = SEA_LEVEL_DENSITY, step: float = 5e-4, frozen_points: int = 41,
                   t_end: float | None = None, harmonics: int = 2) -> TrackedGrowth:
    """Simulate the schedule from the frozen flutter-mode shape at its start and measure its growth.

    The initial state is the real part of the frozen-time eigenvector (all states, lag
    states included) of the root MAC-closest to ``reference`` at the schedule's start; the
    same root is followed along the schedule for the frozen prediction and its frequency.
    The growth is the trend of ``log(E / omega_frozen)`` fitted with ``harmonics`` harmonics
    of its within-cycle oscillation (:func:`aerostate.timedomain.action_slope`).
    """
    if not (math.isfinite(speed) and speed > 0):
        raise InvalidParameterError("speed", speed, "it must be a finite airspeed > 0 (m/s)", "tracked_growth")
    n = fam.size
    T = schedule.duration if t_end is None else float(t_end)
    tf, sig, om, vec0, worst = _track(fam, speed, schedule, reference, density, frozen_points, T)
    integral = float(np.trapezoid(sig, tf))
    k0 = int(np.argmax(np.abs(vec0[n:2 * n])))
    y0 = np.real(vec0 / vec0[n + k0]) * 1e-3
    sim = simulate(fam, speed, schedule, density=density, initial=y0, t_end=T, method="magnus4", step=step)
    nan = float("nan")
    calls = int(sim.stats["rhs_calls"])
    if not sim.success:
        return TrackedGrowth("solver_failed", sim.message, float(speed), T, nan, nan, math.exp(integral),
                             integral / T, float(np.mean(om)), nan, nan, worst, calls)
    omega = np.interp(sim.t, tf, om)
    action = sim.energy / omega
    if not np.all(action > 0):
        return TrackedGrowth("solver_failed", "the structural energy is not positive along the run", float(speed), T,
                             nan, nan, math.exp(integral), integral / T, float(np.mean(om)), nan, nan, worst, calls)
    slope = action_slope(sim.t, np.log(action), omega, harmonics)
    amp = math.exp(0.5 * slope * T)
    p0, p1 = 2 * np.pi / om[0], 2 * np.pi / om[-1]
    status, msg = ("ok", "") if worst > _MAC_LIMIT else ("tracking_failed", f"frozen-mode MAC fell to {worst:.2f}")
    return TrackedGrowth(status, msg, float(speed), T, amp, 0.5 * slope, math.exp(integral), integral / T,
                         float(np.mean(om)), _peak_ratio(sim.t, sim.outputs["tip_twist"], p0, p1),
                         _peak_ratio(sim.t, sim.outputs["root_bending_moment"], p0, p1), worst, calls)


def local_window(fam: AeroFamily, speed: float, span: float, rate: float, reference: NDArray, cycles: float = 6.0,
                 density: float = SEA_LEVEL_DENSITY) -> tuple[Schedule, float]:
    """Constant-rate window of ``cycles`` cycles of the tracked root, centred on ``span``; returns ``(schedule, T)``."""
    lam, _, _ = frozen_mode(fam, speed, span, rate, reference, density)
    T = cycles * 2 * np.pi / max(abs(lam.imag), 1e-9)
    if rate == 0:
        return from_callable(lambda t: span, duration=T, bounds=(span, span)), T
    a, b = span - 0.5 * rate * T, span + 0.5 * rate * T
    if min(a, b) < fam.spans[0] or max(a, b) > fam.spans[-1]:
        raise InvalidParameterError("rate", rate, f"the {T:.3g} s window spans [{min(a, b):.4g}, {max(a, b):.4g}] m, "
                                    "outside the family's range", "local_window")
    return ramp(a, b, abs(rate)), T


def local_growth(fam: AeroFamily, speed: float, span: float, rate: float, reference: NDArray, cycles: float = 6.0,
                 density: float = SEA_LEVEL_DENSITY, step: float = 2e-3, frozen_points: int = 21,
                 simulated: bool = True, harmonics: int = 2) -> TrackedGrowth:
    """Growth of the flutter mode over a window of ``cycles`` cycles passing ``span`` at constant ``rate``.

    ``growth_rate`` is the simulated one, ``frozen_growth_rate`` the mean frozen-time real part
    over the same window; ``simulated=False`` computes only the latter.
    """
    sched, _ = local_window(fam, speed, span, rate, reference, cycles, density)
    if simulated:
        return tracked_growth(fam, speed, sched, reference, density, step, frozen_points, harmonics=harmonics)
    return frozen_growth(fam, speed, sched, reference, density, frozen_points)


# ----------------------------------------------------------------------------------------------
# Boundaries and one case
# ----------------------------------------------------------------------------------------------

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


def _pk(span: float, ea: float, gj: float, rates: Iterable[float], cfg: TimeDomainConfig) -> dict[float, dict]:
    from .study import run_group

    rows = run_group(span, ea, gj, sorted(set(rates) | {0.0}), elements=cfg.elements, modes=cfg.modes,
                     density=cfg.density, max_speed=cfg.max_speed)
    return {r["rate"]: r for r in rows}


def _rel(v: float | None, ref: float | None) -> float | None:
    return None if v is None or not ref else v / ref - 1.0


def _nan_to_none(x: Any) -> Any:
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


def run_case(span: float, outboard_ea: float, spring_gj: float, config: TimeDomainConfig) -> list[dict[str, Any]]:
    """All time-domain rows of one ASAPP case (local rows, then maneuver rows), each with status and message.

    Runs with single-threaded BLAS (:func:`blas_threads`): cases are the unit of parallelism.
    """
    with blas_threads(1):
        return _run_case(span, outboard_ea, spring_gj, config)


def _run_case(span: float, outboard_ea: float, spring_gj: float, cfg: TimeDomainConfig) -> list[dict[str, Any]]:
    fam_f = partial(asapp, outboard_ea=outboard_ea, spring_gj=spring_gj, elements=cfg.elements, density=cfg.density)
    pk = _pk(span, outboard_ea, spring_gj, cfg.local_rates + cfg.maneuver_rates, cfg)
    v0 = pk[0.0]["flutter_speed"]
    base = {"span": span, "outboard_ea": outboard_ea, "spring_gj": spring_gj}
    rows: list[dict[str, Any]] = []
    if v0 is None:
        msg = f"no rate-0 p-k flutter point below {cfg.max_speed} m/s: {pk[0.0]['message']}"
        for measure, rates in (("local", cfg.local_rates), ("maneuver", cfg.maneuver_rates)):
            rows += [dict(base, measure=measure, rate=r, status="no_pk_flutter", message=msg) for r in rates]
        return rows
    lo, hi = cfg.family_range(span)
    fam = aero_family(fam_f, (lo, hi), modes=cfg.modes, points=cfg.points)
    ref = flutter_reference(fam, span, 1.01 * v0, cfg.density)
    ms = cfg.maneuver_spans
    pk_ends = {}
    if cfg.maneuver_rates:
        from .model import build_model
        from .stability.pk import pk_flutter

        for L in ms:
            pk_ends[L] = pk_flutter(build_model(fam_f(L), modes=cfg.modes), cfg.density,
                                    max_speed=cfg.max_speed).flutter_speed
    omega_f = pk[0.0]["flutter_frequency"]

    # local windows
    opts = {"bracket": cfg.bracket, "xtol": cfg.xtol, "density": cfg.density, "harmonics": cfg.harmonics}
    local_td0 = None
    for r in sorted(cfg.local_rates, key=abs):
        row = dict(base, measure="local", rate=r, pk_flutter_speed=pk[r]["flutter_speed"], pk_rate0_flutter_speed=v0)
        T_est = cfg.cycles * 2 * np.pi / omega_f
        frac = abs(r) * T_est / span
        row.update(window=T_est, window_span_fraction=frac, start_span=span - 0.5 * r * T_est,
                   end_span=span + 0.5 * r * T_est, duration=T_est)
        if frac > cfg.max_window_fraction:
            row.update(status="window_too_long", message=(
                f"a {cfg.cycles:g}-cycle window ({T_est:.3g} s at the flutter frequency {omega_f:.1f} rad/s) covers "
                f"{100 * frac:.1f} % of the span at {r:g} m/s, more than max_window_fraction "
                f"{100 * cfg.max_window_fraction:g} %: not a property of one span"))
            rows.append(row)
            continue
        try:
            td = local_boundary(fam, span, r, ref, v0, cfg.cycles, step=cfg.local_step, **opts)
            fr = local_boundary(fam, span, r, ref, v0, cfg.cycles, frozen=True, **opts)
        except InvalidParameterError as exc:
            row.update(status="window_out_of_range", message=str(exc))
            rows.append(row)
            continue
        row.update(td_boundary=td.speed, frozen_boundary=fr.speed, evaluations=td.evaluations + fr.evaluations)
        status, messages = td.status, [m for m in (td.message, fr.message and f"frozen: {fr.message}") if m]
        if td.at is not None:
            at = td.at
            row.update(frequency=at.frequency, window=at.duration, window_span_fraction=abs(r) * at.duration / span,
                       start_span=span - 0.5 * r * at.duration, end_span=span + 0.5 * r * at.duration,
                       duration=at.duration, min_mac=at.min_mac)
            if at.status != "ok":
                status = at.status
                messages.append(at.message)
            if r == 0.0:
                local_td0 = td.speed
        row.update(status=status, message="; ".join(messages))
        rows.append(row)
    frozen0 = next((x.get("frozen_boundary") for x in rows if x["rate"] == 0.0), None)
    for row in rows:
        row["td_change"] = _rel(row.get("td_boundary"), local_td0)
        row["frozen_change"] = _rel(row.get("frozen_boundary"), frozen0)
        # error of averaging over the window: the frozen-time window boundary's rate effect against p-k's
        fb, pr = row.get("frozen_boundary"), row.get("pk_flutter_speed")
        if fb is not None and frozen0 is not None and pr is not None:
            row["window_bias"] = (fb - frozen0) - (pr - v0)
    rows.sort(key=lambda x: x["rate"])

    # whole maneuvers
    man_rows = []
    for r in cfg.maneuver_rates:
        sched = maneuver_schedule(r, ms, cfg.smoothing_fraction)
        row = dict(base, measure="maneuver", rate=r, pk_flutter_speed=pk[r]["flutter_speed"],
                   pk_rate0_flutter_speed=v0, start_span=sched.span(0.0).item(),
                   end_span=sched.span(sched.duration).item(), duration=sched.duration,
                   pk_start_span_speed=pk_ends[ms[0] if r > 0 else ms[1]],
                   pk_end_span_speed=pk_ends[ms[1] if r > 0 else ms[0]])
        mopts = dict(opts, frozen_points=cfg.frozen_points)
        td = maneuver_boundary(fam, sched, ref, v0, step=maneuver_step(r, cfg.step, cfg.max_step), **mopts)
        fr = maneuver_boundary(fam, sched, ref, v0, frozen=True, **mopts)
        status, messages = td.status, [m for m in (td.message, fr.message and f"frozen: {fr.message}") if m]
        row.update(td_boundary=td.speed, frozen_boundary=fr.speed, evaluations=td.evaluations + fr.evaluations)
        if td.at is not None:
            at = td.at
            row.update(frequency=at.frequency, tip_twist_ratio=at.tip_twist_ratio,
                       root_moment_ratio=at.root_moment_ratio, min_mac=at.min_mac)
            if at.status != "ok":
                status = at.status
                messages.append(at.message)
        row.update(status=status, message="; ".join(messages))
        man_rows.append(row)
    for row in man_rows:
        row["td_change"] = _rel(row.get("td_boundary"), v0)
        row["frozen_change"] = _rel(row.get("frozen_boundary"), v0)
    out = rows + man_rows
    return [{k: _nan_to_none(row.get(k)) for k in TD_COLUMNS} for row in out]


# ----------------------------------------------------------------------------------------------
# The study: cache, executors, outputs
# ----------------------------------------------------------------------------------------------

def _timed_case(span: float, ea: float, gj: float, cfg: TimeDomainConfig) -> dict:
    """One cached case: its rows and its wall and CPU seconds."""
    t0, c0 = time.perf_counter(), time.process_time()
    rows = run_case(span, ea, gj, cfg)
    return {"case": [span, ea, gj], "config": _config_json(cfg), "rows": rows,
            "seconds": {"wall": time.perf_counter() - t0, "cpu": time.process_time() - c0}}


def _case_key(cfg: TimeDomainConfig, span: float, ea: float, gj: float) -> str:
    d = _config_json(cfg)
    for k in ("spans", "outboard_ea", "spring_gj"):
        d.pop(k)
    payload = json.dumps({"v": TD_VERSION, "span": span, "ea": ea, "gj": gj, **d}, sort_keys=True)
    return hashlib.sha256(payload.encode()).hexdigest()[:16]


def _config_json(cfg: TimeDomainConfig) -> dict:
    return {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(cfg).items()}



@dataclass(frozen=True)
class TimeDomainResult:
    """Outcome of :func:`run_time_domain`: rows (keys ``TD_COLUMNS``), CSV path, cases computed / reused, wall time."""

    rows: list[dict[str, Any]]
    csv_path: Path
    computed: int
    reused: int
    wall_time: float
    config: TimeDomainConfig


def run_time_domain(out: str | Path, config: TimeDomainConfig | None = None, executor: Executor | None = None,
                    workers: int | None = 2, progress: bool | None = None) -> TimeDomainResult:
    """Run (or resume) the time-domain study and write ``DIR/time_domain.csv``.

    One task per (span, EA, GJ) case on ``executor`` (default a ``ProcessPoolExecutor(workers)``;
    ``workers`` 1 or 0: in this process). Finished cases are cached in
    ``DIR/time_domain_cases``.
    """
    cfg = config or TimeDomainConfig()
    out = Path(out)
    t0 = time.perf_counter()
    tasks = [(_case_key(cfg, *c), (*c, cfg)) for c in cfg.cases()]
    done, computed, reused = run_cached(tasks, _timed_case, out / "time_domain_cases", executor, workers, progress,
                                        "time-domain")
    rows = [row for key, _ in tasks for row in done[key]["rows"]]
    csv_path = out / "time_domain.csv"
    tmp = csv_path.with_name(csv_path.name + f".tmp{os.getpid()}")
    with tmp.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=TD_COLUMNS)
        w.writeheader()
        for row in rows:
            w.writerow({k: ("" if row.get(k) is None else row.get(k)) for k in TD_COLUMNS})
    os.replace(tmp, csv_path)
    return TimeDomainResult(rows, csv_path, computed, reused, time.perf_counter() - t0, cfg)


def read_time_domain_csv(path: str | Path) -> list[dict[str, Any]]:
    """Read ``time_domain.csv`` back (numbers as float, empty cells as None)."""
    out = []
    with Path(path).open(newline="") as fh:
        for row in csv.DictReader(fh):
            out.append({k: (None if v == "" else v if k in ("measure", "status", "message") else float(v))
                        for k, v in row.items()})
    return out


def _f(v: float | None, spec: str = ".2f") -> str:
    return "-" if v is None else format(v, spec)


def summarize_time_domain(rows: list[dict[str, Any]], config: TimeDomainConfig | None = None) -> list[str]:
    """Markdown tables of the time-domain boundaries beside the frozen-time ones."""
    lines = [
        ("Time-domain boundaries: airspeeds where the flutter mode's action neither grows nor decays in a time "
         "simulation of the morphing wing (MODEL.md section 3), beside frozen-time quantities defined the same way. "
         "*Local*: over a window of a few cycles at constant rate centred on the span (time domain: the growth rate "
         "of the action, i.e. of the amplitude relative to its adiabatic envelope, crosses 0; frozen: the mean "
         "frozen-time real part over the same window crosses 0). *Maneuver*: the whole 6.096 <-> 7.62 m maneuver "
         "(+ extension, - retraction; time domain: amplification 1; frozen-integrated: exp(int sigma_frozen dt) = "
         "1). Local changes are relative to the rate-0 local boundary of the same kind; maneuver changes to the "
         "rate-0 p-k flutter speed at the span. *Window bias*: the frozen window boundary's rate effect minus "
         "p-k's, the error of averaging over the window's spans."),
        ""]
    spans = sorted({r["span"] for r in rows})
    for s in spans:
        sel = [r for r in rows if r["span"] == s]
        loc = [r for r in sel if r["measure"] == "local"]
        man = [r for r in sel if r["measure"] == "maneuver"]
        if loc:
            lines += [f"### Local boundaries at span {s:g} m", "",
                      ("| spring GJ | EA | rate (m/s) | frozen p-k (m/s) | local frozen (m/s) | change | "
                       "local time domain (m/s) | change | window (s; % of span) | window bias (m/s) | status |"),
                      "|---|---|---|---|---|---|---|---|---|---|---|"]
            for r in loc:
                fc = r["frozen_change"] if r["frozen_change"] is None else 100 * r["frozen_change"]
                tc = r["td_change"] if r["td_change"] is None else 100 * r["td_change"]
                wf = r["window_span_fraction"] if r["window_span_fraction"] is None else 100 * r["window_span_fraction"]
                lines.append(
                    f"| {100 * r['spring_gj']:g} % | {r['outboard_ea']:.2f}c | {r['rate']:+g} | "
                    f"{_f(r['pk_flutter_speed'])} | {_f(r['frozen_boundary'])} | {_f(fc, '+.3f')} % | "
                    f"{_f(r['td_boundary'])} | {_f(tc, '+.3f')} % | {_f(r['window'], '.3f')}; {_f(wf, '.2f')} % | "
                    f"{_f(r['window_bias'], '+.3f')} | {r['status']} |")
            lines.append("")
            limits = [config.max_window_fraction * s / r["window"] for r in loc
                      if config is not None and r["window"]]
            if limits:
                lines += [(f"Windows of {config.cycles:g} cycles of the flutter mode last "
                           f"{min(r['window'] for r in loc if r['window']):.3f} to "
                           f"{max(r['window'] for r in loc if r['window']):.3f} s here, so the local measure is "
                           f"reported for |rate| up to {min(limits):.2f} to {max(limits):.2f} m/s (window at most "
                           f"{100 * config.max_window_fraction:g} % of the span); faster rates: `window_too_long`, "
                           "see the whole-maneuver measure."), ""]
        if man:
            lines += [f"### Whole-maneuver boundaries (6.096 <-> 7.62 m; p-k at span {s:g} m for reference)", "",
                      ("| spring GJ | EA | rate (m/s) | duration (s) | frozen p-k at the span, this rate (m/s) | "
                       "p-k at rate 0, start / end span (m/s) | maneuver time domain (m/s) | frozen-integrated "
                       "(m/s) | tip twist / root moment growth at the TD boundary | status |"),
                      "|---|---|---|---|---|---|---|---|---|---|"]
            for r in man:
                lines.append(
                    f"| {100 * r['spring_gj']:g} % | {r['outboard_ea']:.2f}c | {r['rate']:+g} | "
                    f"{_f(r['duration'], '.3f')} | {_f(r['pk_flutter_speed'])} | {_f(r['pk_start_span_speed'])} / "
                    f"{_f(r['pk_end_span_speed'])} | {_f(r['td_boundary'])} | {_f(r['frozen_boundary'])} | "
                    f"{_f(r['tip_twist_ratio'], '.3f')} / {_f(r['root_moment_ratio'], '.3f')} | {r['status']} |")
            lines += ["", ("The tip-twist and root-moment columns are the peak over the last cycle over the peak "
                           "over the first, at the speed where the action neither grows nor decays: the change of "
                           "the raw amplitudes that the adiabatic envelope alone implies. Maneuvers of under two "
                           "cycles of the flutter mode (0.15 s at 10 m/s) cannot show sustained growth: the "
                           "boundary there is the speed of no net growth over that maneuver, not a flutter speed."),
                      ""]
    lines += rate_effect_lines(rows)
    bad = [r for r in rows if r["status"] not in ("boundary", "window_too_long")]
    if bad:
        lines += ["Rows without a clean boundary: " + "; ".join(
            f"{r['measure']} EA {r['outboard_ea']:.2f} GJ {r['spring_gj']:g} rate {r['rate']:+g}: {r['status']} "
            f"({r['message']})" for r in bad), ""]
    return lines


def rate_effect(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Direction of the rate effect per case: slopes of the local boundaries against rate (m/s per m/s),
    and extension-minus-retraction differences of the maneuver boundaries at each |rate|."""
    out = []
    for case in sorted({(r["span"], r["outboard_ea"], r["spring_gj"]) for r in rows}):
        sel = [r for r in rows if (r["span"], r["outboard_ea"], r["spring_gj"]) == case]
        loc = [r for r in sel if r["measure"] == "local" and r["td_boundary"] is not None
               and r["frozen_boundary"] is not None]
        item: dict[str, Any] = {"span": case[0], "outboard_ea": case[1], "spring_gj": case[2]}
        if len({r["rate"] for r in loc}) >= 2:
            x = np.array([r["rate"] for r in loc])
            item["local_rates"] = (float(x.min()), float(x.max()))
            item["local_td_slope"] = float(np.polyfit(x, [r["td_boundary"] for r in loc], 1)[0])
            item["local_frozen_slope"] = float(np.polyfit(x, [r["frozen_boundary"] for r in loc], 1)[0])
            pk = [r for r in loc if r["pk_flutter_speed"] is not None]
            if len(pk) >= 2:
                item["local_pk_slope"] = float(np.polyfit([r["rate"] for r in pk],
                                                          [r["pk_flutter_speed"] for r in pk], 1)[0])
        man = {r["rate"]: r for r in sel if r["measure"] == "maneuver"}
        diffs = {}
        for v in sorted({abs(k) for k in man}):
            a, b = man.get(v), man.get(-v)
            if a and b and None not in (a["td_boundary"], b["td_boundary"], a["frozen_boundary"],
                                        b["frozen_boundary"]):
                diffs[v] = (a["td_boundary"] - b["td_boundary"], a["frozen_boundary"] - b["frozen_boundary"])
        if diffs:
            item["maneuver_ext_minus_ret"] = diffs
        out.append(item)
    return out


def rate_effect_lines(rows: list[dict[str, Any]]) -> list[str]:
    """Markdown: does the time-domain boundary move with rate like the frozen-time one?"""
    eff = rate_effect(rows)
    lines = []
    loc = [e for e in eff if "local_td_slope" in e]
    if loc:
        lines += ["### Direction of the rate effect", "",
                  ("| span | spring GJ | EA | local rates (m/s) | dV/d(rate), p-k | frozen window | time domain | "
                   "maneuver: V(+r) - V(-r), time domain / frozen-integrated (m/s) |"), "|---|---|---|---|---|---|---|---|"]
        for e in eff:
            md = "; ".join(f"{v:g}: {d[0]:+.2f} / {d[1]:+.2f}" for v, d in e.get("maneuver_ext_minus_ret", {}).items())
            lr = e.get("local_rates")
            lines.append(f"| {e['span']:g} | {100 * e['spring_gj']:g} % | {e['outboard_ea']:.2f}c | "
                         f"{'-' if lr is None else f'{lr[0]:g}..{lr[1]:g}'} | {_f(e.get('local_pk_slope'), '+.3f')} | "
                         f"{_f(e.get('local_frozen_slope'), '+.3f')} | {_f(e.get('local_td_slope'), '+.3f')} | "
                         f"{md or '-'} |")
        opposite = sum(1 for e in loc if e["local_td_slope"] * e["local_frozen_slope"] < 0)
        lines += ["", (f"Local measure: the time-domain boundary moves with rate opposite to the frozen-time one in "
                       f"{opposite} of {len(loc)} cases (slopes in m/s per m/s of rate; + means extension raises "
                       "the boundary)."), ""]
    elif any("maneuver_ext_minus_ret" in e for e in eff):
        lines += ["### Direction of the rate effect (whole maneuvers)", ""]
        for e in eff:
            md = "; ".join(f"|rate| {v:g}: {d[0]:+.2f} / {d[1]:+.2f}" for v, d in
                           e.get("maneuver_ext_minus_ret", {}).items())
            if md:
                lines.append(f"- span {e['span']:g}, GJ {100 * e['spring_gj']:g} %, EA {e['outboard_ea']:.2f}c: "
                             f"extension minus retraction boundary, time domain / frozen-integrated (m/s): {md}")
        lines.append("")
    return lines


def _describe(result: TimeDomainResult) -> str:
    c = result.config
    return (f"{len(result.rows)} rows: spans {list(c.spans)} m, outboard EA {list(c.outboard_ea)}, spring GJ "
            f"{list(c.spring_gj)}; maneuver rates {list(c.maneuver_rates)} m/s, local rates {list(c.local_rates)} m/s "
            f"({c.cycles:g}-cycle windows, at most {100 * c.max_window_fraction:g} % of the span); elements "
            f"{c.elements}, {c.modes} modes, Magnus steps {c.step:g} / {c.local_step:g} s. Computed "
            f"{result.computed} cases, reused {result.reused}, in {result.wall_time:.1f} s.")


def write_time_domain_outputs(result: TimeDomainResult, out: str | Path,
                              frozen_rows: list[dict[str, Any]] | None = None) -> list[Path]:
    """Figures ``time_domain_span_<span>.png`` (beside the frozen-time p-k curves) and ``time_domain.md``."""
    from .plots import plot_time_domain

    out = Path(out)
    paths = []
    for s in result.config.spans:
        p = out / f"time_domain_span_{s:g}.png"
        plot_time_domain(result.rows, frozen_rows, span=s, path=p)
        paths.append(p)
    c = result.config
    md = ["# Morphing-rate study: time-domain boundaries", "", _describe(result), ""]
    md += summarize_time_domain(result.rows, c)
    md += [f"![span {s:g}](time_domain_span_{s:g}.png)" for s in c.spans]
    atomic_write(out / "time_domain.md", "\n".join(md) + "\n")
    paths.append(out / "time_domain.md")
    return paths
