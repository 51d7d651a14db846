"""Certified morphing-rate limits and envelopes: searches over certificates, beside p-k and the truth.

What enters: an LPV model or a wing family with airspeeds, a specification (decay, amplification,
acceleration or ramp time: :class:`aerostate.lmi.Spec`). What leaves: the largest certified
extension and retraction rates per airspeed (:func:`rate_limits`, :class:`RateLimits`), and the
morphing envelope beside the frozen-time, p-k and simulated limits (:func:`morphing_envelope`,
:class:`Envelope`, :func:`envelope_row`, :func:`frozen_limits`, :func:`pk_flutter_table`,
:func:`pk_limits`); the certified and simulated amplification against the rate
(:func:`amplification_curve`); the certified and simulated minimum rate that brings the wing back
to its stable spans past flutter (:func:`escape_rate`, :class:`EscapeRate`; whether a direction has a
stable band at an airspeed: :func:`stable_band`, :class:`StableBand`).
"""

from .curve import AmplificationCurve, amplification_curve
from .envelope import TRUTHS, Envelope, envelope_row, frozen_limits, morphing_envelope, pk_flutter_table, pk_limits
from .escape import EscapeRate, StableBand, escape_rate, stable_band
from .limits import DEFAULT_DECAY_FRACTION, DEFAULT_GAMMA_FACTOR, RateLimits, rate_limits
from .search import DEFAULT_GRID_BUDGET

__all__ = ["DEFAULT_DECAY_FRACTION", "DEFAULT_GAMMA_FACTOR", "DEFAULT_GRID_BUDGET", "TRUTHS", "AmplificationCurve", "Envelope",
           "EscapeRate", "StableBand", "amplification_curve", "escape_rate", "stable_band", "RateLimits", "envelope_row",
           "frozen_limits", "morphing_envelope", "pk_flutter_table", "pk_limits", "rate_limits"]
