"""Span schedules ``L(t)`` of morphing maneuvers: an input, like the wing.

A schedule gives the total span and its first two time derivatives. Only the
telescoping root section changes length, so ``L_in(t) = L(t) - (fixed outboard length)``
and ``Ldot`` is the morphing rate.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from .checks import real, reals
from .errors import InvalidParameterError

__all__ = ["MANEUVER_SPANS", "Schedule", "from_callable", "maneuver_schedule", "periodic", "ramp", "round_trip",
           "sine"]

#: The reference paper's maneuver: half span 6.096 m (100 %) to 7.620 m (125 %).
MANEUVER_SPANS = (6.096, 7.62)


@dataclass(frozen=True)
class Schedule:
    """A span history. Call it: ``schedule(t) -> (L, Ldot, Lddot)``.

    Attributes
    ----------
    span, rate, acceleration : callable
        ``L(t)`` (m), ``dL/dt`` (m/s), ``d2L/dt2`` (m/s^2), vectorised over ``t``.
    duration : float
        Time at which the maneuver ends (s); the span stays constant afterwards.
    bounds : (float, float)
        Smallest and largest span reached (m).
    peak_rate, peak_acceleration : float or None
        Largest ``|Ldot|`` (m/s) and ``|Lddot|`` (m/s^2) over the schedule, exact for the
        schedules built here (None for :func:`from_callable`: see :meth:`peaks`). A
        certificate that covers a maneuver must assume at least these (docs/lpv.md).
    """

    span: Callable[[np.ndarray], np.ndarray]
    rate: Callable[[np.ndarray], np.ndarray]
    acceleration: Callable[[np.ndarray], np.ndarray]
    duration: float
    bounds: tuple[float, float]
    peak_rate: float | None = None
    peak_acceleration: float | None = None

    def __call__(self, t: float) -> tuple[float, float, float]:
        return float(self.span(t)), float(self.rate(t)), float(self.acceleration(t))

    def peaks(self, samples: int = 4001) -> tuple[float, float]:
        """``(max |Ldot|, max |Lddot|)``: exact when known, else sampled on ``samples`` points of [0, duration]."""
        if self.peak_rate is not None and self.peak_acceleration is not None:
            return self.peak_rate, self.peak_acceleration
        t = np.linspace(0.0, self.duration, int(samples))
        return float(np.max(np.abs(self.rate(t)))), float(np.max(np.abs(self.acceleration(t))))


def ramp(start: float, end: float, rate: float, smoothing: float = 0.0, t0: float = 0.0) -> Schedule:
    """Constant-rate ramp from span ``start`` to ``end`` at ``|rate|`` m/s, starting at ``t0``.

    With ``smoothing > 0`` (s) the rate rises and falls smoothly: the acceleration is a
    half-sine pulse of that duration at each end, so ``Lddot`` is continuous and the
    ramp reaches ``end`` exactly.

    Examples
    --------
    >>> s = ramp(6.096, 7.620, 10.0)
    >>> round(s.duration, 4), s(0.05)
    (0.1524, (6.596, 10.0, 0.0))
    """
    start = real(start, "start", "ramp", low=0.0, low_open=True, unit="m")
    end = real(end, "end", "ramp", low=0.0, low_open=True, unit="m")
    rate = real(rate, "rate", "ramp", allowed="it must be a finite, non-zero rate (m/s)")
    if rate == 0:
        raise InvalidParameterError("rate", rate, "it must be a finite, non-zero rate (m/s)", "ramp")
    smoothing = real(smoothing, "smoothing", "ramp", low=0.0, unit="s")
    t0 = real(t0, "t0", "ramp", unit="s")
    direction = np.sign(end - start) if end != start else 0.0
    v = abs(rate) * direction
    distance = abs(end - start)
    ts = float(smoothing)
    # with half-sine acceleration pulses of length ts at each end, the average rate over each pulse is v/2
    t_const = distance / abs(rate) - ts if direction else 0.0
    if t_const < 0:
        raise InvalidParameterError("smoothing", smoothing, f"it must not exceed the ramp time {distance / abs(rate):.4g} s",
                                    "ramp")
    T = 2 * ts + t_const if direction else 0.0
    amax = np.pi * v / (2 * ts) if ts > 0 else 0.0

    def phase(t):
        return np.asarray(t, dtype=float) - t0

    def rate_f(t):
        tau = phase(t)
        out = np.where((tau >= 0) & (tau <= T), v, 0.0)
        if ts > 0:
            up = (tau >= 0) & (tau < ts)
            down = (tau > T - ts) & (tau <= T)
            out = np.where(up, 0.5 * v * (1 - np.cos(np.pi * tau / ts)), out)
            out = np.where(down, 0.5 * v * (1 - np.cos(np.pi * (T - tau) / ts)), out)
        return out

    def accel_f(t):
        tau = phase(t)
        out = np.zeros_like(tau)
        if ts > 0:
            up = (tau >= 0) & (tau < ts)
            down = (tau > T - ts) & (tau <= T)
            out = np.where(up, amax * np.sin(np.pi * tau / ts), out)
            out = np.where(down, -amax * np.sin(np.pi * (T - tau) / ts), out)
        return out

    def span_f(t):
        tau = np.clip(phase(t), 0.0, T)
        if ts == 0:
            return start + v * tau
        # integral of the rate profile
        up = np.minimum(tau, ts)
        s_up = 0.5 * v * (up - ts / np.pi * np.sin(np.pi * up / ts))
        mid = np.clip(tau - ts, 0.0, t_const)
        s_mid = v * mid
        dn = np.clip(tau - ts - t_const, 0.0, ts)
        # over the last pulse the rate is 0.5 v (1 + cos(pi s/ts)), s from 0
        s_dn = 0.5 * v * (dn + ts / np.pi * np.sin(np.pi * dn / ts))
        return start + s_up + s_mid + s_dn

    lo, hi = min(start, end), max(start, end)
    return Schedule(span=span_f, rate=rate_f, acceleration=accel_f, duration=t0 + T, bounds=(lo, hi),
                    peak_rate=abs(float(v)), peak_acceleration=abs(float(amax)))


def from_callable(span: Callable[[float], float], duration: float, bounds: tuple[float, float],
                  step: float = 1e-5) -> Schedule:
    """A schedule from any smooth ``L(t)``; rate and acceleration by central differences of step ``step`` (s)."""
    duration = real(duration, "duration", "from_callable", low=0.0, low_open=True, unit="s")
    bounds = reals(bounds, "bounds", "from_callable", size=2, low=0.0, low_open=True, unit="m")
    if not callable(span):
        raise InvalidParameterError("span", span, "give a function t -> L(t) (m)", "from_callable")

    def rate_f(t):
        return (np.vectorize(span)(np.asarray(t) + step) - np.vectorize(span)(np.asarray(t) - step)) / (2 * step)

    def accel_f(t):
        t = np.asarray(t)
        f = np.vectorize(span)
        return (f(t + step) - 2 * f(t) + f(t - step)) / step**2

    return Schedule(span=np.vectorize(span), rate=rate_f, acceleration=accel_f, duration=duration,
                    bounds=(float(bounds[0]), float(bounds[1])))


def maneuver_schedule(rate: float, spans: tuple[float, float] = MANEUVER_SPANS,
                      smoothing_fraction: float = 0.1) -> Schedule:
    """The whole maneuver at ``|rate|``: extension ``spans[0] -> spans[1]`` for rate > 0, retraction for < 0.

    The rate rises and falls over ``smoothing_fraction`` of the constant-rate time (half-sine
    acceleration pulses, :func:`ramp`).

    Examples
    --------
    >>> s = maneuver_schedule(-10.0)
    >>> s.bounds, round(float(s.span(0.0)), 3)
    ((6.096, 7.62), 7.62)
    """
    rate = real(rate, "rate", "maneuver_schedule", allowed="a maneuver needs a finite non-zero rate (m/s)")
    if rate == 0:
        raise InvalidParameterError("rate", rate, "a maneuver needs a finite non-zero rate (m/s)", "maneuver_schedule")
    a, b = (spans[0], spans[1]) if rate > 0 else (spans[1], spans[0])
    ts = smoothing_fraction * abs(b - a) / abs(rate)
    return ramp(a, b, abs(rate), smoothing=ts)


def round_trip(start: float, turn: float, rate: float, smoothing: float = 0.0) -> Schedule:
    """Out and back: ``start -> turn -> start`` at ``|rate|``, each leg a :func:`ramp` with ``smoothing``.

    The rate is continuous at the turn when ``smoothing > 0`` (it falls to zero and rises
    again over ``smoothing`` seconds on each side); the span returns exactly to ``start``.

    Examples
    --------
    >>> s = round_trip(6.096, 7.62, 10.0, smoothing=0.01)    # each leg 1.524 m / 10 m/s + 0.01 s
    >>> round(s.duration, 4), round(float(s.span(s.duration)), 6), s.bounds
    (0.3248, 6.096, (6.096, 7.62))
    """
    out = ramp(start, turn, rate, smoothing)
    back = ramp(turn, start, rate, smoothing, t0=out.duration)
    T1 = out.duration

    def pick(f_out, f_back):
        def f(t):
            t = np.asarray(t, dtype=float)
            return np.where(t <= T1, f_out(t), f_back(t))
        return f

    return Schedule(span=pick(out.span, back.span), rate=pick(out.rate, back.rate),
                    acceleration=pick(out.acceleration, back.acceleration), duration=back.duration,
                    bounds=out.bounds, peak_rate=out.peak_rate, peak_acceleration=out.peak_acceleration)


def periodic(schedule: Schedule, periods: int) -> Schedule:
    """``schedule`` repeated ``periods`` times; it must end at the span it starts from (e.g. a round trip).

    Examples
    --------
    >>> one = round_trip(6.096, 7.62, 10.0, smoothing=0.01)
    >>> s = periodic(one, 3)
    >>> round(s.duration, 4), round(float(s.span(1.5 * one.duration)), 3)
    (0.9744, 7.62)
    """
    if isinstance(periods, bool) or not isinstance(periods, (int, np.integer)) or periods < 1:
        raise InvalidParameterError("periods", periods, "it must be an integer >= 1", "periodic")
    P = schedule.duration
    if not (math.isfinite(P) and P > 0):
        raise InvalidParameterError("schedule", P, "a periodic schedule needs a duration > 0 (s)", "periodic")
    gap = abs(float(schedule.span(P)) - float(schedule.span(0.0)))
    if gap > 1e-9 * max(1.0, abs(float(schedule.span(0.0)))) or abs(float(schedule.rate(P)) - float(schedule.rate(0.0))) > 1e-9:
        raise InvalidParameterError("schedule", f"span gap {gap:.3g} m", "it must end at the span and rate it "
                                    "starts with (use round_trip or sine)", "periodic")

    def wrap(f):
        def g(t):
            t = np.asarray(t, dtype=float)
            tau = np.clip(t, 0.0, periods * P)
            k = np.minimum(np.floor(tau / P), periods - 1)
            return f(tau - k * P)
        return g

    return Schedule(span=wrap(schedule.span), rate=wrap(schedule.rate), acceleration=wrap(schedule.acceleration),
                    duration=periods * P, bounds=schedule.bounds, peak_rate=schedule.peak_rate,
                    peak_acceleration=schedule.peak_acceleration)


def sine(low: float, high: float, period: float, periods: int = 1, phase: float = 0.0) -> Schedule:
    """Sinusoidal morphing between ``low`` and ``high``: ``L = mid + amp sin(2 pi t / period + phase)``.

    Peak rate ``2 pi amp / period``, peak acceleration ``(2 pi / period)^2 amp``.

    Examples
    --------
    >>> s = sine(6.096, 7.62, 1.0)
    >>> round(s.peak_rate, 4), round(float(s.span(0.25)), 3)
    (4.7878, 7.62)
    """
    low = real(low, "low", "sine", low=0.0, low_open=True, unit="m")
    high = real(high, "high", "sine", low=low, low_open=True, unit="m")
    period = real(period, "period", "sine", low=0.0, low_open=True, unit="s")
    phase = real(phase, "phase", "sine", unit="rad")
    if isinstance(periods, bool) or not isinstance(periods, (int, np.integer)) or periods < 1:
        raise InvalidParameterError("periods", periods, "it must be an integer >= 1", "sine")
    mid, amp, w = 0.5 * (low + high), 0.5 * (high - low), 2 * math.pi / period
    T = periods * period

    def clip(t):
        return np.clip(np.asarray(t, dtype=float), 0.0, T)

    return Schedule(span=lambda t: mid + amp * np.sin(w * clip(t) + phase),
                    rate=lambda t: np.where((np.asarray(t) >= 0) & (np.asarray(t) <= T),
                                            amp * w * np.cos(w * clip(t) + phase), 0.0),
                    acceleration=lambda t: np.where((np.asarray(t) >= 0) & (np.asarray(t) <= T),
                                                    -amp * w * w * np.sin(w * clip(t) + phase), 0.0),
                    duration=T, bounds=(float(low), float(high)), peak_rate=amp * w, peak_acceleration=amp * w * w)
