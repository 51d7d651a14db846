"""The specification a morphing maneuver must meet, stated once, and its statement in words.

What enters: the span range, the rate box (when there is one), the decay rate, the amplification
bound and the accelerations a maneuver may use, absolute or relative to the frozen wing. What
leaves: a :class:`Spec`, the one object that :func:`aerostate.certify`, :func:`aerostate.synthesize`,
:func:`aerostate.rate_limits`, :func:`aerostate.morphing_envelope` and the simulated truth
(:mod:`aerostate.lpvmodel`) take, and the sentences printed with every certificate and limit
(:meth:`Spec.statement`, :func:`describe_maneuvers`, :func:`spec_words`).

A relative part (``decay=None`` or ``amplification=None``) is resolved at each airspeed against
the frozen wing (``decay_fraction`` of its decay rate, ``sqrt(gamma_factor)`` times its smallest
certified growth bound) by :func:`aerostate.rate_limits`; a certificate needs absolute numbers.

Accelerations are part of the specification. A maneuver that reaches its rate ``r`` in a
stated time ``ramp_time`` (an actuator property; the half-sine ramp of
:func:`aerostate.schedule.ramp` with ``smoothing=ramp_time``) has ``|a| <= (pi / 2) r / ramp_time``,
so the certificate of the box up to ``r`` assumes that bound; a fixed bound ``max_acceleration``
is the alternative, and ``max_acceleration = 0`` certifies constant-rate segments only. (The
name says it is a bound: ``acceleration`` in :func:`aerostate.build_model` is the signed value.)

Examples
--------
>>> s = Spec(spans=(6.096, 7.62), decay=0.5, amplification=20.0, ramp_time=0.1)
>>> s.gamma, s.kind, round(s.acceleration_at(4.0), 2)
(400.0, 'absolute', 62.83)
>>> s.statement((0.0, 4.0))
'every extension in 6.096-7.62 m at up to 4 m/s, accelerating at up to 62.8 m/s^2 (full rate reached in 0.1 s), decays at >= 0.5 1/s with at most 20x transient growth'
>>> Spec(decay=-1.0)
Traceback (most recent call last):
...
aerostate.errors.InvalidParameterError: Spec: decay = -1.0 is not allowed; it must be a finite number >= 0 (1/s)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

from .checks import interval, real
from .compat import warn_deprecated
from .errors import InvalidParameterError

__all__ = ["DEFAULT_DECAY_FRACTION", "DEFAULT_GAMMA_FACTOR", "SPEC_FIELDS", "Spec", "describe_maneuvers", "from_spec",
           "ramp_acceleration", "search_shortcuts", "spec_words"]

#: Default of the relative growth bound: ``gamma = 4 gamma_frozen``, i.e. at most 2x the frozen
#: wing's own transient-growth bound in amplitude.
DEFAULT_GAMMA_FACTOR = 4.0
#: Default of the relative decay: half the frozen wing's decay rate.
DEFAULT_DECAY_FRACTION = 0.5


def ramp_acceleration(rate: float, ramp_time: float) -> float:
    """Peak ``|a|`` (m/s^2) of the half-sine ramp reaching ``rate`` (m/s) in ``ramp_time`` (s): ``(pi / 2) r / t``.

    >>> round(ramp_acceleration(10.0, 0.1), 3)
    157.08
    """
    return 0.5 * math.pi * abs(float(rate)) / float(ramp_time)


@dataclass(frozen=True)
class Spec:
    """What every maneuver of a box must meet (see the module docstring). Validated on construction.

    Attributes
    ----------
    spans : (float, float) or None
        Span range of the maneuvers (m); None: the model's range.
    rates : (float, float) or None
        The rate box ``[r_lo, r_hi]`` (m/s, extension positive) for a certificate, a synthesis or
        a simulated growth; None where the rate is what is searched (rate limits, envelopes).
    decay : float or None
        Required decay rate ``alpha`` of ``|z|`` (1/s); None: ``decay_fraction`` times the frozen
        wing's.
    amplification : float or None
        Bound on the transient growth ``|z(t)| / |z(0)|`` (``gamma = amplification^2``); None:
        ``sqrt(gamma_factor)`` times the frozen wing's smallest certified bound.
    max_acceleration : float
        Fixed bound on ``|a|`` (m/s^2) when ``ramp_time`` is None; 0: constant-rate segments only.
    ramp_time : float or None
        Time to reach the full rate (s): the bound is :func:`ramp_acceleration` of the rate.
    decay_fraction, gamma_factor : float
        The relative parts (used only when ``decay`` resp. ``amplification`` is None).
    note : str
        What the relative parts were resolved against, with the numbers (set by the search).
    """

    spans: tuple[float, float] | None = None
    rates: tuple[float, float] | None = None
    decay: float | None = None
    amplification: float | None = None
    max_acceleration: float = 0.0
    ramp_time: float | None = None
    decay_fraction: float = DEFAULT_DECAY_FRACTION
    gamma_factor: float = DEFAULT_GAMMA_FACTOR
    note: str = ""

    def __post_init__(self) -> None:
        w = "Spec"
        put = object.__setattr__
        if self.spans is not None:
            put(self, "spans", interval(self.spans, "spans", w, low=0.0, low_open=True, unit="m"))
        if self.rates is not None:
            put(self, "rates", interval(self.rates, "rates", w, strict=False, unit="m/s"))
        if self.decay is not None:
            put(self, "decay", real(self.decay, "decay", w, low=0.0, unit="1/s"))
        if self.amplification is not None:
            amp = real(self.amplification, "amplification", w, low=1.0, finite=False,
                       allowed="it must be a bound >= 1 on |z(t)|/|z(0)|")
            put(self, "amplification", amp)
        put(self, "max_acceleration", real(self.max_acceleration, "max_acceleration", w, low=0.0, unit="m/s^2"))
        if self.ramp_time is not None:
            put(self, "ramp_time", real(self.ramp_time, "ramp_time", w, low=0.0, low_open=True, unit="s"))
            if self.max_acceleration != 0:
                raise InvalidParameterError("ramp_time", self.ramp_time, "give ramp_time or a fixed "
                                            "max_acceleration, not both", w)
        put(self, "decay_fraction", real(self.decay_fraction, "decay_fraction", w, low=0.0, high=1.0))
        put(self, "gamma_factor", real(self.gamma_factor, "gamma_factor", w, low=1.0))

    @property
    def kind(self) -> str:
        """``"absolute"`` (decay and amplification given) or ``"relative"`` (resolved against the
        frozen wing: :attr:`note` says how)."""
        return "relative" if (self.decay is None or self.amplification is None or self.note) else "absolute"

    @property
    def gamma(self) -> float:
        """Bound on ``P`` (``I <= P <= gamma I``): ``amplification^2`` (NaN while relative)."""
        return math.nan if self.amplification is None else self.amplification ** 2

    @property
    def acceleration(self) -> float:
        """:attr:`max_acceleration` (the earlier name)."""
        return self.max_acceleration

    def acceleration_at(self, rate: float) -> float:
        """The acceleration bound (m/s^2) of the box up to ``|rate|``."""
        if self.ramp_time is None:
            return float(self.max_acceleration)
        return ramp_acceleration(rate, self.ramp_time)

    def resolved(self, decay: float, amplification: float, note: str = "") -> "Spec":
        """This specification with absolute numbers (the relative parts resolved)."""
        return replace(self, decay=decay, amplification=amplification, note=note)

    def require_absolute(self, where: str) -> "Spec":
        """Itself, if decay and amplification are numbers; else one line saying what is missing."""
        missing = [n for n in ("decay", "amplification") if getattr(self, n) is None]
        if missing:
            raise InvalidParameterError("spec", f"{'/'.join(missing)} = None", "a certificate needs an absolute "
                                        "decay and amplification (a relative spec is resolved per airspeed by "
                                        "rate_limits)", where)
        return self

    def statement(self, rates: tuple[float, float] | None = None) -> str:
        """The specification in words: for the box ``rates`` (default :attr:`rates`) "every extension
        in ... decays at >= ... with at most ...x transient growth"; without a box (or while it is
        relative) "absolute spec: spans ..., decay >= A 1/s, transient growth <= B x, accelerations ..."."""
        rates = self.rates if rates is None else rates
        if rates is None or self.spans is None or self.decay is None or self.amplification is None:
            return self._without_rate()
        r = max(abs(rates[0]), abs(rates[1]))
        text = describe_maneuvers(self.spans, rates, self.decay, self.amplification, self.acceleration_at(r),
                                  self.ramp_time)
        return text + (f" ({self.note})" if self.note else "")

    def describe(self, rates: tuple[float, float] | None = None) -> str:
        """Deprecated: :meth:`statement` (one spelling of "in words")."""
        warn_deprecated("Spec.describe", "Spec.statement(rates)")
        return self.statement(rates)

    def words(self) -> str:
        """Deprecated: :meth:`statement` without a box."""
        warn_deprecated("Spec.words", "Spec.statement()")
        return self._without_rate()

    def _without_rate(self) -> str:
        if self.ramp_time is not None:
            acc = f"full rate reached in {self.ramp_time:.3g} s (|a| <= (pi/2) r / {self.ramp_time:.3g} s)"
        elif self.max_acceleration:
            acc = f"accelerations up to {self.max_acceleration:.3g} m/s^2"
        else:
            acc = "constant-rate segments only (acceleration 0)"
        spans = "the model's span range" if self.spans is None else f"spans {self.spans[0]:.4g}-{self.spans[1]:.4g} m"
        dec = f"{self.decay:.3g} 1/s" if self.decay is not None else f"{self.decay_fraction:g} x the frozen wing's rate"
        amp = (f"{self.amplification:.3g}x" if self.amplification is not None else
               f"{math.sqrt(self.gamma_factor):.3g}x the frozen wing's bound")
        head = f"{self.kind} spec: {spans}, decay >= {dec}, transient growth <= {amp}, {acc}"
        return head + (f" ({self.note})" if self.note else "")


#: The keyword shortcuts a :class:`Spec` stands for (``acceleration`` is the shortcut's name of
#: ``max_acceleration``; ``gamma`` of ``amplification^2``).
SPEC_FIELDS = tuple(f.name for f in fields(Spec) if f.name != "note")


def describe_maneuvers(spans, rates, decay: float, amplification: float, acceleration: float | None,
                       ramp_time: float | None = None) -> str:
    """A certificate's (or a specification's) statement in words.

    >>> describe_maneuvers((6.096, 7.62), (0.0, 4.0), 0.5, 12.0, 0.0)
    'every extension in 6.096-7.62 m at up to 4 m/s, constant-rate segments only (acceleration 0), decays at >= 0.5 1/s with at most 12x transient growth'
    >>> describe_maneuvers((6.096, 7.62), (-4.0, 0.0), 0.5, 12.0, 98.2, ramp_time=0.064)
    'every retraction in 6.096-7.62 m at up to 4 m/s, accelerating at up to 98.2 m/s^2 (full rate reached in 0.064 s), decays at >= 0.5 1/s with at most 12x transient growth'
    """
    lo, hi = float(rates[0]), float(rates[1])
    where = f"{spans[0]:.4g}-{spans[1]:.4g} m"
    if lo == hi == 0:
        what = f"the frozen wing at every span in {where}"
    elif lo == 0 or hi == 0:
        what = f"every {'extension' if hi > 0 else 'retraction'} in {where} at up to {max(-lo, hi):.3g} m/s"
    else:
        what = f"every maneuver in {where} at rates {lo:.3g} to {hi:.3g} m/s"
    if lo == hi == 0:
        how = ""
    elif not acceleration:
        how = ", constant-rate segments only (acceleration 0),"
    else:
        how = f", accelerating at up to {acceleration:.3g} m/s^2" + (
            f" (full rate reached in {ramp_time:.3g} s)," if ramp_time else ",")
    return f"{what}{how} decays at >= {decay:.3g} 1/s with at most {amplification:.3g}x transient growth"


def spec_words(spans, decay: float | None, decay_fraction: float, gamma: float | None, gamma_factor: float,
               acceleration: float = 0.0, ramp_time: float | None = None) -> str:
    """A specification in words before it is resolved at an airspeed (titles of envelopes).

    >>> spec_words((6.096, 7.62), 0.5, 0.5, 400.0, 4.0, ramp_time=0.1)
    'every maneuver in 6.096-7.62 m decays at >= 0.5 1/s with at most 20x transient growth, full rate reached in 0.1 s'
    >>> spec_words((6.096, 7.62), None, 0.5, None, 4.0)
    "every maneuver in 6.096-7.62 m decays at >= 0.5 x the frozen wing's rate with at most 2x the frozen wing's transient-growth bound, constant-rate segments only (acceleration 0)"
    """
    dec = f"{decay:.3g} 1/s" if decay is not None else f"{decay_fraction:g} x the frozen wing's rate"
    amp = (f"{math.sqrt(gamma):.3g}x transient growth" if gamma is not None else
           f"{math.sqrt(gamma_factor):.3g}x the frozen wing's transient-growth bound")
    if ramp_time is not None:
        acc = f"full rate reached in {ramp_time:.3g} s"
    elif acceleration:
        acc = f"accelerations up to {acceleration:.3g} m/s^2"
    else:
        acc = "constant-rate segments only (acceleration 0)"
    return f"every maneuver in {spans[0]:.4g}-{spans[1]:.4g} m decays at >= {dec} with at most {amp}, {acc}"


def _differs(value, default) -> bool:
    if value is None or default is None:
        return (value is None) != (default is None)
    try:
        return bool(value != default) if not hasattr(value, "__len__") else tuple(value) != tuple(default)
    except (TypeError, ValueError):
        return True


def from_spec(spec: Spec | None, where: str, **shortcuts: tuple) -> dict:
    """The keyword shortcuts of an entry point, taken from ``spec`` when one is given.

    Each shortcut is ``name=(value, default)``; without ``spec`` the values are returned as
    given. With ``spec``, a shortcut given with a value other than its default conflicts with
    it (one line naming both); the others are taken from the spec: ``spans``, ``rates``,
    ``decay``, ``amplification``, ``gamma`` (``amplification^2``), ``acceleration``
    (``max_acceleration``), ``ramp_time``, ``decay_fraction``, ``gamma_factor``. A spec field
    that is None keeps the shortcut's value (e.g. ``spans=None``: the model's range).

    >>> from_spec(Spec(decay=0.5, amplification=20.0), "certify", decay=(0.0, 0.0), gamma=(1e3, 1e3))
    {'decay': 0.5, 'gamma': 400.0}
    >>> from_spec(Spec(decay=0.5), "certify", decay=(1.0, 0.0))
    Traceback (most recent call last):
    ...
    aerostate.errors.InvalidParameterError: certify: decay = 1.0 is not allowed; give it in spec= or as a keyword, not both
    """
    if spec is None:
        return {k: v for k, (v, _) in shortcuts.items()}
    if not isinstance(spec, Spec):
        raise InvalidParameterError("spec", type(spec).__name__, "pass an aerostate.Spec", where)
    for name, (value, default) in shortcuts.items():
        if _differs(value, default):
            raise InvalidParameterError(name, value, "give it in spec= or as a keyword, not both", where)
    values = {"spans": spec.spans, "rates": spec.rates, "decay": spec.decay, "amplification": spec.amplification,
              "gamma": None if spec.amplification is None else spec.gamma, "acceleration": spec.max_acceleration,
              "ramp_time": spec.ramp_time, "decay_fraction": spec.decay_fraction, "gamma_factor": spec.gamma_factor}
    out = {}
    for name, (value, default) in shortcuts.items():
        v = values.get(name)
        out[name] = value if v is None and name in ("spans", "rates") else v
    return out


def search_shortcuts(spec: Spec | None, where: str, spans, decay, decay_fraction, gamma, amplification, gamma_factor,
                     acceleration, ramp_time) -> tuple:
    """The specification shortcuts of a rate-limit search (:func:`aerostate.rate_limits`,
    :func:`aerostate.morphing_envelope`) from ``spec`` or as given; a spec's amplification comes
    back as ``gamma`` (``amplification`` None) and its rates are not used."""
    kw = from_spec(spec, where, spans=(spans, (6.096, 7.62)), decay=(decay, None),
                   decay_fraction=(decay_fraction, DEFAULT_DECAY_FRACTION), gamma=(gamma, None),
                   amplification=(amplification, None), gamma_factor=(gamma_factor, DEFAULT_GAMMA_FACTOR),
                   acceleration=(acceleration, 0.0), ramp_time=(ramp_time, None))
    if spec is not None:
        kw["amplification"] = None
    return tuple(kw[k] for k in ("spans", "decay", "decay_fraction", "gamma", "amplification", "gamma_factor",
                                 "acceleration", "ramp_time"))
