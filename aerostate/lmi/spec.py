"""The specification a certified rate limit guarantees, and its statement in words.

What enters: the decay rate, the amplification bound and the accelerations a maneuver may
use, absolute or relative to the frozen wing. What leaves: a :class:`Spec` (resolved numbers,
what they are relative to, the acceleration bound at each rate) and the sentences
printed with every limit (:meth:`Spec.describe`).

Accelerations are part of the specification. A maneuver that reaches its rate ``r`` in a
stated time ``ramp_time`` (an actuator property; the half-sine ramp of
:func:`aerostate.schedule.ramp` with ``smoothing=ramp_time``) has ``|a| <= (pi / 2) r / ramp_time``,
so the certificate of the box up to ``r`` assumes that bound; a fixed ``acceleration`` bound
is the alternative, and ``acceleration = 0`` certifies constant-rate segments only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .certificate import describe_maneuvers

__all__ = ["Spec", "ramp_acceleration", "spec_words"]


def ramp_acceleration(rate: float, ramp_time: float) -> float:
    """Peak ``|a|`` (m/s^2) of the half-sine ramp reaching ``rate`` (m/s) in ``ramp_time`` (s): ``(pi / 2) r / t``.

    >>> round(ramp_acceleration(10.0, 0.1), 3)
    157.08
    """
    return 0.5 * math.pi * abs(float(rate)) / float(ramp_time)


@dataclass(frozen=True)
class Spec:
    """A resolved specification (see the module docstring).

    Attributes
    ----------
    decay : float
        Required decay rate ``alpha`` of ``|z|`` (1/s).
    gamma : float
        Bound on ``P`` (``I <= P <= gamma I``); the amplitude bound is ``sqrt(gamma)``.
    acceleration : float
        Fixed bound on ``|a|`` (m/s^2) when ``ramp_time`` is None; 0: constant-rate segments only.
    ramp_time : float or None
        Time to reach the full rate (s): the bound is :func:`ramp_acceleration` of the rate.
    spans : (float, float)
    kind : str
        ``"absolute"`` (decay and amplification given) or ``"relative"`` (either derived from the
        frozen wing: ``note`` says how).
    note : str
        What the relative parts are relative to, with the numbers.
    """

    decay: float
    gamma: float
    acceleration: float
    ramp_time: float | None
    spans: tuple[float, float]
    kind: str = "absolute"
    note: str = ""

    @property
    def amplification(self) -> float:
        """Bound on ``|z(t)| / |z(0)|`` (``sqrt(gamma)``)."""
        return math.sqrt(self.gamma)

    def acceleration_at(self, rate: float) -> float:
        """The acceleration bound (m/s^2) of the box up to ``|rate|``."""
        if self.ramp_time is None:
            return float(self.acceleration)
        return ramp_acceleration(rate, self.ramp_time)

    def describe(self, rates: tuple[float, float]) -> str:
        """The statement for the box ``rates``, e.g. "every extension in 6.096-7.62 m at up to 4 m/s, ..."."""
        r = max(abs(rates[0]), abs(rates[1]))
        text = describe_maneuvers(self.spans, rates, self.decay, self.amplification, self.acceleration_at(r),
                                  self.ramp_time)
        return text + (f" ({self.note})" if self.note else "")

    def words(self) -> str:
        """The specification without a rate: "decay >= A 1/s, growth <= B x, accelerations ..."."""
        if self.ramp_time is not None:
            acc = f"full rate reached in {self.ramp_time:.3g} s (|a| <= (pi/2) r / {self.ramp_time:.3g} s)"
        elif self.acceleration:
            acc = f"accelerations up to {self.acceleration:.3g} m/s^2"
        else:
            acc = "constant-rate segments only (acceleration 0)"
        head = (f"{self.kind} spec: spans {self.spans[0]:.4g}-{self.spans[1]:.4g} m, decay >= {self.decay:.3g} 1/s, "
                "transient growth " + (f"<= {self.amplification:.3g}x" if math.isfinite(self.amplification) else
                                        "bound not resolved (the frozen wing fails the decay)") + f", {acc}")
        return head + (f" ({self.note})" if self.note else "")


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
