"""Time-domain measures of morphing maneuvers: growth of the flutter mode, simulated and frozen-time.

- :func:`maneuver_amplification`: simulate a maneuver from the frozen flutter-mode shape
  at its start and compare the growth of the structural action ``E/omega`` (as an
  amplitude ratio ``sqrt(action_end / action_start)``) with what the frozen-time
  eigenvalues predict along the same maneuver, ``exp(int sigma_frozen dt)``.
- :func:`time_domain_boundary`: the airspeed where the maneuver amplification is 1.

These start from the least-damped frozen root (the flutter mode near and above the
flutter speed). :func:`tracked_growth`, :func:`local_growth` and :func:`frozen_growth` (used
by the time-domain study, :mod:`aerostate.studies.timedomain`) instead follow the flutter
mode by MAC from its shape at the rate-0 p-k point, which also works well below the
flutter speed, where the least-damped root is often a lightly damped high mode.

At constant span both reduce to the frozen LTI model, whose amplification is
``exp(sigma T)``: the time-domain boundary is then the state-space flutter speed (tested
against p-k).
"""

from __future__ import annotations

from dataclasses import dataclass

import math

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import brentq

from ..aero.rfa import DEFAULT_K_MAX, DEFAULT_LAGS, fit_theodorsen
from ..compat import LegacyTuple
from ..errors import InvalidParameterError
from ..lti.system import system_matrices
from ..schedule import Schedule, from_callable, ramp
from ..stability.ss import match_roots
from ..wing import SEA_LEVEL_DENSITY
from .family import AeroFamily
from .maneuver import Simulation, simulate

__all__ = ["Boundary", "LocalGrowth", "ManeuverBoundary", "ManeuverResult", "TrackedGrowth", "action_slope", "flutter_reference", "frozen_growth",
           "frozen_mode", "least_damped_mode", "local_growth", "local_growth_rate", "local_window",
           "maneuver_amplification", "time_domain_boundary", "tracked_growth"]


def _frozen_eig(fam: AeroFamily, speed: float, span: float, rate: float, density: float, acceleration: float,
                lags: int) -> tuple[NDArray, NDArray]:
    """Eigen-decomposition of the frozen first-order matrix at one instant."""
    A = system_matrices(fam.at(span, rate, acceleration), speed, density,
                        theodorsen_fit=fit_theodorsen(lags, DEFAULT_K_MAX), loads=fam.loads(span)).A
    return np.linalg.eig(A)


def frozen_mode(fam: AeroFamily, speed: float, span: float, rate: float, reference: NDArray, density: float = 1.225,
                acceleration: float = 0.0, lags: int = DEFAULT_LAGS) -> tuple[complex, NDArray, float]:
    """Frozen-time eigenvalue and eigenvector of the mode closest (MAC on ``q``) to ``reference``.

    Returns ``(lambda, eigenvector, mac)``; only upper-half-plane roots are candidates.
    """
    lam, vec = _frozen_eig(fam, speed, span, rate, density, acceleration, lags)
    best, mac = match_roots(lam, vec, reference[:, None], fam.size, oscillatory_only=True)
    j = int(best[0])
    return complex(lam[j]), vec[:, j], float(mac[0])


@dataclass(frozen=True)
class ManeuverResult:
    """Growth over a maneuver, simulated and frozen-time predicted.

    Attributes
    ----------
    status : str
        ``"ok"``, or ``"solver_failed"`` / ``"tracking_failed"`` with ``message``.
    amplification : float
        ``exp(s T / 2)`` with ``s`` the least-squares slope of ``log(action)`` over the
        simulation (an amplitude ratio; the action oscillates within a cycle, the fit
        averages that out; for maneuvers of under two cycles this is a coarse measure).
    frozen_amplification : float
        ``exp(int_0^T Re lambda_frozen(t) dt)`` along the same schedule.
    tip_twist_ratio, root_moment_ratio : float
        Largest |value| in the last tenth of the maneuver over the largest in the first tenth.
    simulation : Simulation
    sigma : ndarray
        Frozen-time real part of the tracked mode at the simulation times.
    """

    status: str
    message: str
    speed: float
    amplification: float
    frozen_amplification: float
    tip_twist_ratio: float
    root_moment_ratio: float
    simulation: Simulation
    sigma: NDArray


def action_slope(t: NDArray, log_action: NDArray, omega: NDArray, harmonics: int) -> float:
    """Slope ``s`` of ``log(action) ~ c + s t + sum_h (a_h cos 2h phi + b_h sin 2h phi)``, ``phi = int omega dt``.

    The structural action of an aeroelastic mode oscillates at twice the mode's frequency
    (the energy exchange with the air within a cycle); fitting that oscillation with the
    trend removes the bias a plain straight-line fit has over runs of one or two cycles
    (measured at constant span, ASAPP EA 0.33, GJ 100 %: over 0.1 s the straight line puts
    the boundary 2.2 m/s below the flutter speed, the fit with ``harmonics=2`` 0.01 m/s).
    ``harmonics=0`` is a straight line.
    """
    phi = np.concatenate([[0.0], np.cumsum(0.5 * (omega[1:] + omega[:-1]) * np.diff(t))])
    cols = [np.ones_like(t), t - t[0]]
    for h in range(1, harmonics + 1):
        cols += [np.cos(2 * h * phi), np.sin(2 * h * phi)]
    coef = np.linalg.lstsq(np.stack(cols, axis=1), log_action, rcond=None)[0]
    return float(coef[1])


def least_damped_mode(fam: AeroFamily, speed: float, span: float, rate: float, density: float = 1.225,
                      acceleration: float = 0.0, lags: int = DEFAULT_LAGS) -> tuple[complex, NDArray]:
    """The oscillatory, structure-dominated frozen-time root with the largest real part."""
    lam, vec = _frozen_eig(fam, speed, span, rate, density, acceleration, lags)
    n = fam.size
    share = np.linalg.norm(vec[:2 * n], axis=0) / np.linalg.norm(vec, axis=0)
    ok = (lam.imag > 1e-6 * np.abs(lam)) & (share > 0.5)
    j = int(np.argmax(np.where(ok, lam.real, -np.inf)))
    return complex(lam[j]), vec[:, j]


def maneuver_amplification(fam: AeroFamily, speed: float, schedule: Schedule, mode: int | None = None,
                           density: float = 1.225, step: float = 5e-4, t_end: float | None = None,
                           frozen_points: int = 41) -> ManeuverResult:
    """Simulate a maneuver from a frozen mode shape at its start and measure its growth.

    The initial state is the real part of the frozen-time eigenvector, at the schedule's
    start, of basis mode ``mode`` (MAC-matched) or by default of the least-damped
    oscillatory structural root (the flutter mode near and above the flutter speed); the
    frozen prediction tracks the same root by MAC along the schedule.
    """
    if not (np.isfinite(speed) and speed > 0):
        raise InvalidParameterError("speed", speed, "it must be a finite airspeed > 0 (m/s)", "maneuver_amplification")
    n = fam.size
    T = schedule.duration if t_end is None else float(t_end)
    L0, v0, a0 = schedule(0.0)
    if mode is None:
        lam0, vec0 = least_damped_mode(fam, speed, L0, v0, density, a0)
    else:
        ref = np.zeros(n, dtype=complex)
        ref[mode] = 1.0
        lam0, vec0, _ = frozen_mode(fam, speed, L0, v0, ref, density, a0)
    k0 = int(np.argmax(np.abs(vec0[n:2 * n])))
    y0 = np.real(vec0 / vec0[n + k0]) * 1e-3
    track = k0 if mode is None else mode
    sim = simulate(fam, speed, schedule, density=density, initial=y0, t_end=T, method="magnus4", step=step,
                   tracked_mode=track)
    if not sim.success:
        return ManeuverResult("solver_failed", sim.message, speed, np.nan, np.nan, np.nan, np.nan, sim,
                              np.full(sim.t.size, np.nan))
    # frozen-time real part along the maneuver, tracked by MAC
    tf = np.linspace(0.0, T, frozen_points)
    sig = np.empty(tf.size)
    om = np.empty(tf.size)
    r = vec0[:n]
    worst = 1.0
    for i, t in enumerate(tf):
        L, v, a = schedule(t)
        lam, vec, mac = frozen_mode(fam, speed, L, v, r, density, a)
        sig[i], om[i] = lam.real, abs(lam.imag)
        r = vec[:n]
        worst = min(worst, mac)
    frozen = float(np.exp(np.trapezoid(sig, tf)))
    k = max(1, sim.t.size // 10)
    tw, rb = np.abs(sim.outputs["tip_twist"]), np.abs(sim.outputs["root_bending_moment"])
    status, msg = ("ok", "") if worst > 0.8 else ("tracking_failed", f"frozen-mode MAC fell to {worst:.2f}")
    # the structural action oscillates at twice the mode frequency (the energy exchange with the
    # air within a cycle): fit the trend together with two harmonics of that oscillation
    slope = action_slope(sim.t, np.log(sim.action), np.interp(sim.t, tf, om), 2)
    amp = float(np.exp(0.5 * slope * T))
    return ManeuverResult(status, msg, float(speed), amp, frozen, float(tw[-k:].max() / tw[:k].max()),
                          float(rb[-k:].max() / rb[:k].max()), sim, np.interp(sim.t, tf, sig))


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
    at : TrackedGrowth, ManeuverResult or None
        The evaluation at ``speed`` (:class:`ManeuverBoundary`: the one nearest to it).
    """

    status: str
    speed: float | None
    evaluations: int
    message: str
    at: "TrackedGrowth | ManeuverResult | None"


@dataclass(frozen=True)
class ManeuverBoundary(Boundary, LegacyTuple):
    """The result of :func:`time_domain_boundary`: a :class:`Boundary` whose ``at`` is the
    :class:`ManeuverResult` evaluated nearest to ``speed``.

    ``status, speed = time_domain_boundary(...)`` (the tuple it used to return) works for one
    release, with a DeprecationWarning.
    """

    _legacy_fields = ("status", "speed")


def time_domain_boundary(fam: AeroFamily, schedule: Schedule, speeds: tuple[float, float], mode: int | None = None,
                         density: float = 1.225, step: float = 5e-4, xtol: float = 0.01) -> ManeuverBoundary:
    """Airspeed in ``speeds`` where :func:`maneuver_amplification` equals 1.

    Returns a :class:`ManeuverBoundary`: status ``"boundary"`` with the ``speed``, or
    ``"below_range"`` / ``"above_range"`` (``speed`` None) when the amplification is above / below 1
    over the whole range.
    """
    runs: dict[float, ManeuverResult] = {}

    def f(V: float) -> float:
        runs[V] = maneuver_amplification(fam, V, schedule, mode, density, step)
        return float(np.log(runs[V].amplification))

    lo, hi = float(min(speeds)), float(max(speeds))
    flo, fhi = f(lo), f(hi)
    if flo > 0:
        return ManeuverBoundary("below_range", None, len(runs), f"the maneuver amplifies already at {lo:g} m/s "
                                f"({np.exp(flo):.4g}x)", runs[lo])
    if fhi < 0:
        return ManeuverBoundary("above_range", None, len(runs), f"the maneuver still decays at {hi:g} m/s "
                                f"({np.exp(fhi):.4g}x)", runs[hi])
    root = float(brentq(f, lo, hi, xtol=xtol))
    nearest = runs[min(runs, key=lambda V: abs(V - root))]
    return ManeuverBoundary("boundary", root, len(runs), f"amplification 1 at {root:.4g} m/s (xtol {xtol:g} m/s)",
                            nearest)


@dataclass(frozen=True)
class LocalGrowth:
    """Growth rate of the action over a short constant-rate window around a span.

    Attributes
    ----------
    growth_rate : float
        Amplitude growth rate (1/s): half the slope of ``log(action)``.
    frozen_growth_rate : float
        Mean frozen-time real part of the tracked root over the same window.
    window : float
        Window duration (s); ``window_span_fraction`` = span change over the window / span.
    """

    status: str
    speed: float
    span: float
    rate: float
    growth_rate: float
    frozen_growth_rate: float
    window: float
    window_span_fraction: float


def local_growth_rate(fam: AeroFamily, speed: float, span: float, rate: float, cycles: float = 6.0,
                      density: float = 1.225, step: float = 1e-3) -> LocalGrowth:
    """Time-domain growth rate over ``cycles`` cycles of the least-damped mode, passing ``span`` at ``rate``.

    The window is centred on ``span``; it is meaningful when the span changes little over it
    (``window_span_fraction`` small, e.g. below a few percent), i.e. for slow rates.
    """
    lam, _ = least_damped_mode(fam, speed, span, rate, density)
    T = cycles * 2 * np.pi / max(abs(lam.imag), 1e-9)
    if rate == 0:
        sched = from_callable(lambda t: span, duration=T, bounds=(span, span))
    else:
        a, b = span - 0.5 * rate * T, span + 0.5 * rate * T
        if min(a, b) < fam.spans[0] or max(a, b) > fam.spans[-1]:
            raise InvalidParameterError("rate", rate, f"the {T:.3g} s window spans [{min(a, b):.4g}, "
                                        f"{max(a, b):.4g}] m, outside the family's range", "local_growth_rate")
        sched = ramp(a, b, abs(rate))
    r = maneuver_amplification(fam, speed, sched, density=density, step=step)
    g = float(np.log(r.amplification) / T)
    return LocalGrowth(r.status, float(speed), float(span), float(rate), g, float(np.mean(r.sigma)), float(T),
                       float(abs(rate) * T / span))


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
    of its within-cycle oscillation (:func:`action_slope`).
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
