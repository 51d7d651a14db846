"""Escape past flutter: the minimum morphing rate that brings the wing back to its stable spans.

What enters: an LPV model (or a wing family and an airspeed), the span ``start`` the wing is at,
the direction of the escape (retraction by default), an amplification bound ``B`` and the largest
rate the actuator has. What leaves: an :class:`EscapeRate`: ``stable_span`` (where the frozen wing
becomes stable, ``max Re lambda(L, 0) = 0``), the certified minimum rate (every maneuver from
``start`` to ``stable_span`` whose rate stays in ``[r_min, max_rate]`` grows by at most ``B``: a
Lyapunov function on the travelled span range for the box ``(-max_rate, -r_min)``, proven as every
certificate), the simulated minimum beside it (one-way constant-rate transits from ``start`` to
``stable_span``, worst initial state) and the statement in words.

Why the box keeps away from rate 0: between the long and the short span's frozen flutter speeds
the frozen wing is unstable on the spans between ``stable_span`` and ``start``, so no Lyapunov
function decreases there at rate 0. With ``r <= -r_min < 0`` the term ``r dP/dL`` credits the
motion: ``P`` may fall along the travel faster than the frozen wing makes ``V`` grow. The bound
``|z(t)| <= sqrt(gamma) |z(0)|`` holds until the wing reaches ``stable_span`` (decay 0: growth is
what is bounded; a decay can be asked as well).

How: the certified amplification of the box ``(-max_rate, -r)`` falls as ``r`` rises (nested
boxes); it is the gamma-minimising SDP proven by :func:`aerostate.certify` at 1.02 times its
bound or a few larger ones (as :func:`aerostate.amplification_curve`), and ``r_min`` is bracketed
by bisection to ``tolerance``. The simulated minimum is bracketed the same way on the transit's
growth. Soundness: the constant-rate transit at the certified ``r_min`` lies in the certified box,
so the simulated minimum is at most the certified one.

Extension: the same with the box ``(r_min, max_rate)`` towards the long end; it exists only where
the frozen wing is stable at longer spans than ``start``, i.e. where the frozen flutter speed
rises with span. Whether a direction has a stable band at an airspeed, without an escape and
without an exception: :func:`stable_band` (status ``"no_stable_span"`` where :func:`escape_rate`
raises).
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import brentq

from ..checks import choice, integer, real
from ..errors import InvalidParameterError
from ..lmi.box import initial_grid
from ..lmi.quality import representative
from .curve import proven_amplification

__all__ = ["DEFAULT_ESCAPE_AMPLIFICATION", "DEFAULT_ESCAPE_MAX_RATE", "EscapeRate", "StableBand", "escape_rate",
           "stable_band"]

log = logging.getLogger(__name__)

#: Default bound ``B`` on ``|z(t)| / |z(0)|`` until the stable spans are reached.
DEFAULT_ESCAPE_AMPLIFICATION = 20.0
#: Default largest rate of an escape (m/s).
DEFAULT_ESCAPE_MAX_RATE = 30.0


@dataclass(frozen=True)
class EscapeRate:
    """Result of :func:`escape_rate`.

    Attributes
    ----------
    status : str
        ``"certified"`` (a minimum rate is proven), ``"not_certified_to_max_rate"`` (even
        ``max_rate`` alone is not proven within ``B``: ``certified`` None), ``"start_stable"`` (the
        frozen wing is stable at ``start``: no escape is needed, both rates 0).
    direction : str
    speed, start, stable_span : float
        Airspeed (m/s), start span and the span where the frozen wing becomes stable (m).
    amplification : float
        The bound ``B`` on ``|z(t)| / |z(0)|`` until ``stable_span`` is reached.
    max_rate, tolerance, decay : float
    certified : float or None
        The certified minimum rate (m/s, a magnitude): every maneuver at rates in
        ``[certified, max_rate]`` stays within ``B``.
    certified_amplification : float
        The amplification proven at ``certified``.
    simulated : float or None
        The smallest constant rate whose transit stays within ``B`` (None: not even ``max_rate``).
    simulated_growth : float
        The transit's growth at the certified rate (NaN when there is none).
    certificate : Certificate or None
    evaluations : tuple of (str, float, float)
        ``("certified" | "simulated", rate, amplification)`` of every evaluation.
    wall_time : float
    """

    status: str
    direction: str
    speed: float
    start: float
    stable_span: float
    amplification: float
    max_rate: float
    tolerance: float
    decay: float
    certified: float | None
    certified_amplification: float
    simulated: float | None
    simulated_growth: float
    certificate: object = field(default=None, repr=False)
    evaluations: tuple = field(default=(), repr=False)
    wall_time: float = 0.0

    @property
    def success(self) -> bool:
        """A minimum rate is certified, or none is needed."""
        return self.status in ("certified", "start_stable")

    def statement(self) -> str:
        """The result in words."""
        verb = "retracting" if self.direction == "retraction" else "extending"
        side = "<=" if self.direction == "retraction" else ">="
        where = f"at {self.speed:g} m/s from {self.start:.4g} m"
        if self.status == "start_stable":
            return f"{where} the frozen wing is stable: no escape rate is needed"
        sim = (f"simulated constant-rate transits need >= {self.simulated:.3g} m/s" if self.simulated is not None
               else f"no simulated transit up to {self.max_rate:g} m/s stays within {self.amplification:g}x")
        if self.status != "certified":
            return (f"{where}: no {self.direction} rate up to {self.max_rate:g} m/s is proven to reach the stable "
                    f"spans ({side} {self.stable_span:.4g} m) within {self.amplification:g}x growth; {sim}")
        return (f"{where}: {verb} at any rate between {self.certified:.3g} and {self.max_rate:g} m/s reaches the "
                f"stable spans ({self.stable_span:.4g} m) with at most {self.certified_amplification:.3g}x "
                f"(<= {self.amplification:g}x) growth, constant-rate segments only (acceleration 0); {sim}")


@dataclass(frozen=True)
class StableBand:
    """Result of :func:`stable_band`: where, going from ``start`` in ``direction``, the frozen wing is stable.

    Attributes
    ----------
    status : str
        ``"start_stable"`` (the frozen wing is stable at ``start``), ``"stable_band"`` (unstable at
        ``start``, stable from ``stable_span`` on the way to ``end``) or ``"no_stable_span"`` (unstable on
        the whole way: no escape in this direction at this airspeed).
    direction : str
    speed, start, end : float
        Airspeed (m/s), start span and the far end in this direction (m).
    stable_span : float
        ``start`` when it is stable, the first span where ``max Re lambda(L, 0)`` crosses 0 on the way
        (m), NaN when none.
    start_max_real, end_max_real : float
        ``max Re lambda(L, 0)`` of the frozen model at ``start`` and at ``end`` (1/s).
    """

    status: str
    direction: str
    speed: float
    start: float
    end: float
    stable_span: float
    start_max_real: float
    end_max_real: float

    @property
    def exists(self) -> bool:
        """A stable span is reached (or the start is stable)."""
        return self.status != "no_stable_span"

    def statement(self) -> str:
        """The result in words."""
        where = f"at {self.speed:g} m/s from {self.start:.4g} m"
        if self.status == "start_stable":
            return f"{where} the frozen wing is stable: no escape is needed"
        if self.status == "stable_band":
            return (f"{where}: the frozen wing is unstable there and stable from {self.stable_span:.4g} m on the way "
                    f"to {self.end:.4g} m: an escape by {self.direction} exists")
        return (f"{where}: the frozen wing is unstable at every span on the way to {self.end:.4g} m (max Re lambda "
                f"{self.start_max_real:.3g} 1/s at the start, {self.end_max_real:.3g} 1/s at the end): no escape by "
                f"{self.direction} at this airspeed")


def _stable_span(model, sign: int, start: float, lo: float, hi: float, points: int) -> tuple[float, bool, float, float]:
    """``(span where max Re lambda(L, 0) crosses 0 on the way from start (NaN: none), start is stable,
    max Re lambda at start, at the far end)``."""
    def worst(L: float) -> float:
        return float(np.max(model.frozen_eigenvalues(float(L)).real))

    end = lo if sign < 0 else hi
    w0 = worst(start)
    if w0 < 0:
        return start, True, w0, worst(end)
    path = np.linspace(start, end, points)
    vals = np.array([w0] + [worst(L) for L in path[1:]])
    k = np.flatnonzero(vals < 0)
    if k.size == 0:
        return np.nan, False, w0, float(vals[-1])
    i = int(k[0])
    return float(brentq(worst, path[i - 1], path[i], xtol=1e-5)), False, w0, float(vals[-1])


def _model(model_or_family, speed, spans, lpv_options: dict, where: str):
    """``(LPV model, airspeed)``: the model given, or one built from a wing family at ``speed``."""
    from ..lpvmodel import lpv

    if callable(model_or_family) and not hasattr(model_or_family, "coefficients_grid"):
        if speed is None:
            raise InvalidParameterError("speed", speed, "give the airspeed (m/s) at which to build the LPV model",
                                        where)
        speed = real(speed, "speed", where, low=0.0, low_open=True, unit="m/s")
        return lpv(model_or_family, speed, **({"spans": spans} if spans is not None else {}), **lpv_options), speed
    if lpv_options:
        raise InvalidParameterError("lpv_options", sorted(lpv_options), "LPV options need a wing family, "
                                    "not a built model", where)
    speed = float(getattr(model_or_family, "speed", np.nan)) if speed is None else real(
        speed, "speed", where, low=0.0, low_open=True, unit="m/s")
    return model_or_family, speed


def _model_start(model_or_family, speed, start, sign: int, spans, lpv_options: dict, where: str):
    """``(model, airspeed, start, lo, hi)``: the model (:func:`_model`), its span range and the start checked in it
    (default the far end from the stable spans: the long end for a retraction, the short end for an extension)."""
    model, speed = _model(model_or_family, speed, spans, lpv_options, where)
    lo, hi = (float(model.grid[0]), float(model.grid[-1])) if spans is None else (float(spans[0]), float(spans[1]))
    if start is None:
        start = hi if sign < 0 else lo
    start = real(start, "start", where, low=lo, high=hi, unit="m",
                 allowed=f"it must be a span inside the span range [{lo:g}, {hi:g}] m")
    return model, speed, start, lo, hi


def stable_band(model_or_family, speed: float | None = None, start: float | None = None,
                direction: str = "retraction", spans: tuple[float, float] | None = None, points: int = 65,
                **lpv_options) -> StableBand:
    """Whether the frozen wing, going from ``start`` in ``direction``, reaches a span where it is stable at this
    airspeed: the question :func:`escape_rate` asks first, answered by a status instead of an exception.

    ``max Re lambda(L, 0)`` of the frozen LPV model on ``points`` equally spaced spans from ``start`` to the far
    end, the first crossing of 0 refined by Brent's method (``model_or_family``, ``speed``, ``start``, ``spans``
    and ``lpv_options`` as for :func:`escape_rate`; no model-quality guard: the answer is the model's).
    """
    where = "stable_band"
    direction = choice(direction, "direction", ("retraction", "extension"), where)
    sign = -1 if direction == "retraction" else 1
    points = integer(points, "points", where, low=2)
    model, speed, start, lo, hi = _model_start(model_or_family, speed, start, sign, spans, lpv_options, where)
    stable, start_stable, w0, w1 = _stable_span(model, sign, start, lo, hi, points)
    status = "start_stable" if start_stable else "stable_band" if np.isfinite(stable) else "no_stable_span"
    return StableBand(status, direction, float(speed), float(start), lo if sign < 0 else hi, float(stable), w0, w1)


def _smallest_passing(passes, max_rate: float, tolerance: float) -> float | None:
    """The smallest rate in ``(0, max_rate]``, to ``tolerance``, at which ``passes(rate)`` holds, by bisection
    (the boxes are nested, so a rate that passes makes every larger one pass); None when ``max_rate`` fails."""
    if not passes(max_rate):
        return None
    lo_r, hi_r = 0.0, max_rate
    while hi_r - lo_r > tolerance:
        mid = 0.5 * (lo_r + hi_r)
        lo_r, hi_r = (lo_r, mid) if passes(mid) else (mid, hi_r)
    return hi_r


def _simulated_minimum(model, sign: int, travelled, decay: float, amplification: float, max_rate: float,
                       tolerance: float, cert: float | None, evals: list) -> tuple[float | None, float]:
    """``(smallest constant rate whose transit stays within the bound, or None; the transit's growth at the
    certified rate)``, bracketed by bisection to ``tolerance``; every transit is appended to ``evals``."""
    from ..lpvmodel import transit_growth

    def growth(r: float) -> float:
        v = transit_growth(model, sign * r, travelled, decay).value
        evals.append(("simulated", r, v))
        return v

    sim = _smallest_passing(lambda r: growth(r) <= amplification, max_rate, tolerance)
    return sim, (transit_growth(model, sign * cert, travelled, decay).value if cert is not None else np.nan)


def escape_rate(model_or_family, speed: float | None = None, start: float | None = None,
                amplification: float = DEFAULT_ESCAPE_AMPLIFICATION, direction: str = "retraction",
                max_rate: float = DEFAULT_ESCAPE_MAX_RATE,
                tolerance: float = 0.25, decay: float = 0.0, spans: tuple[float, float] | None = None,
                grid: int | None = None, simulate: bool = True, check_model: bool = True,
                **lpv_options) -> EscapeRate:
    """The certified and simulated minimum rate from ``start`` into the stable spans (module docstring).

    Parameters
    ----------
    model_or_family : LPVModel or callable
        An LPV model, or a wing family ``span -> Wing`` (an LPV model is built at ``speed`` with
        ``spans`` and ``lpv_options``).
    speed : float, optional
        Airspeed (m/s); required with a family (with a model: its airspeed, for the statement).
    start : float
        Span the escape starts from (m), inside the span range; default the far end (the long end
        for a retraction).
    amplification : float
        Bound ``B`` on ``|z(t)| / |z(0)|`` until the stable spans are reached.
    direction : {"retraction", "extension"}
    max_rate : float
        Largest rate of the maneuvers (m/s).
    tolerance : float
        Width (m/s) to which both minima are bracketed.
    decay : float
        Decay rate (1/s) also asked of the certificate (0: growth bounded only).
    spans : (float, float), optional
        Span range (default the model's).
    grid : int, optional
        Spans of the Lyapunov matrix on the travelled range (default: the model's grid spans in it and
        its ends).
    simulate : bool
        Also the simulated minimum.
    check_model : bool
        The model-quality guard first (:mod:`aerostate.lmi.quality`).
    """
    where = "escape_rate"
    t0 = time.perf_counter()
    direction = choice(direction, "direction", ("retraction", "extension"), where)
    sign = -1 if direction == "retraction" else 1
    amplification = real(amplification, "amplification", where, low=1.0, low_open=True,
                         allowed="it must be a finite bound > 1 on |z(t)|/|z(0)|")
    max_rate = real(max_rate, "max_rate", where, low=0.0, low_open=True, unit="m/s")
    tolerance = real(tolerance, "tolerance", where, low=0.0, low_open=True, high=max_rate, unit="m/s")
    decay = real(decay, "decay", where, low=0.0, unit="1/s")
    for flag, v in (("simulate", simulate), ("check_model", check_model)):
        if not isinstance(v, (bool, np.bool_)):
            raise InvalidParameterError(flag, v, "it must be True or False", where)
    model, speed, start, lo, hi = _model_start(model_or_family, speed, start, sign, spans, lpv_options, where)
    if grid is not None:
        grid = integer(grid, "grid", where, low=2)
    quality = representative(model, check_model, where)
    if quality is not None and not quality.ok:
        raise InvalidParameterError("model", "not representative", "it does not represent the wing: "
                                    + quality.message, where)
    stable, start_stable, _, _ = _stable_span(model, sign, start, lo, hi, 65)
    common = {"direction": direction, "speed": float(speed), "start": float(start), "amplification": amplification,
              "max_rate": max_rate, "tolerance": tolerance, "decay": decay}
    if start_stable:
        return EscapeRate("start_stable", stable_span=float(stable), certified=0.0, certified_amplification=1.0,
                          simulated=0.0, simulated_growth=1.0, wall_time=time.perf_counter() - t0, **common)
    if not np.isfinite(stable):
        end = lo if sign < 0 else hi
        raise InvalidParameterError("speed", speed, f"no span between the start {start:g} m and {end:g} m is "
                                    "stable at this airspeed (the frozen wing is unstable on the whole way): "
                                    f"an escape by {direction} needs an airspeed below the far end's flutter speed "
                                    "(stable_band says so without an exception)", where)
    travelled = (min(stable, start), max(stable, start))
    g = (initial_grid(model, travelled) if grid is None else np.linspace(*travelled, grid))
    evals: list[tuple[str, float, float]] = []

    seen: dict[float, tuple] = {}

    def proven(r: float) -> bool:
        box = (-max_rate, -r) if sign < 0 else (r, max_rate)
        seen[r] = proven_amplification(model, box, travelled, decay, 0.0, g)
        evals.append(("certified", r, seen[r][0]))
        return bool(np.isfinite(seen[r][0]) and seen[r][0] <= amplification)

    cert = _smallest_passing(proven, max_rate, tolerance)   # rate 0 is never proven: the frozen wing grows there
    cert_amp, cert_c = seen[cert] if cert is not None else (np.nan, None)
    sim, sim_growth = (_simulated_minimum(model, sign, travelled, decay, amplification, max_rate, tolerance, cert,
                                          evals) if simulate else (None, np.nan))
    status = "certified" if cert is not None else "not_certified_to_max_rate"
    log.info("escape at %.4g m/s from %.4g m: stable from %.4g m, certified %s, simulated %s", speed, start, stable,
             cert, sim)
    return EscapeRate(status, stable_span=float(stable), certified=cert, certified_amplification=float(cert_amp),
                      simulated=sim, simulated_growth=float(sim_growth), certificate=cert_c, evaluations=tuple(evals),
                      wall_time=time.perf_counter() - t0, **common)
