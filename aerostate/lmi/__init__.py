"""LPV model and LMI certificates: the rate-bounded analysis of a morphing wing.

What enters: a wing family ``span -> Wing`` at an airspeed. What leaves: the LPV model
scheduled on span and rate, exact in the rate (:func:`lpv`, :class:`LPVModel`), Lyapunov
certificates of decay and amplification over a rate box (:func:`certify`,
:class:`Certificate`; the SDPs in :mod:`.solver`), certified extension and retraction rate
limits per airspeed (:func:`rate_limits`, :class:`RateLimits`) for a specification stated in
words (:class:`Spec`), the simulated truth beside them (one-way transits, worst searched rate
profiles, Floquet multipliers of periodic morphing: :mod:`.truth`, :mod:`.profiles`) and the
morphing envelope beside the frozen-time limits (:func:`morphing_envelope`). The SDPs are
stated once (:mod:`.sdp`) and solved by the structured interior-point method (:mod:`.ipm`) or
Clarabel (:mod:`.sdp_reference`), chosen in :mod:`.solver`.

The package is called ``lmi`` because ``aerostate.lpv`` is the function that builds the
model (a subpackage of that name would shadow it).
"""

from .certificate import DEFAULT_DECAY, DEFAULT_GAMMA, Certificate, certify, check_certificate, decay_rate
from .feedback import DynamicFeedback, StateFeedback, with_feedback
from .envelope import Envelope, envelope_row, frozen_limits, morphing_envelope, pk_flutter_table, pk_limits, sdp_pool
from .limits import DEFAULT_DECAY_FRACTION, DEFAULT_GAMMA_FACTOR, RateLimits, rate_limits
from .lpvmodel import DEFAULT_LPV_LAGS, DEFAULT_LPV_MODES, LPVModel, lpv
from .profiles import Profile, profile_limit, worst_profile
from .solver import SDPSolution, rate_vertices, solve_clarabel, solve_sdp
from .spec import Spec, ramp_acceleration
from .synthesis import Synthesis, synthesize
from .truth import Growth, Limit, floquet, floquet_limit, transit_growth, transit_limit

__all__ = ["DEFAULT_DECAY", "DEFAULT_DECAY_FRACTION", "DEFAULT_GAMMA", "DEFAULT_GAMMA_FACTOR", "DEFAULT_LPV_LAGS",
           "DEFAULT_LPV_MODES", "Certificate", "DynamicFeedback", "Envelope", "Growth", "LPVModel", "Limit", "Profile",
           "RateLimits", "SDPSolution", "Spec", "StateFeedback", "Synthesis", "certify", "check_certificate",
           "decay_rate", "envelope_row", "floquet", "floquet_limit", "frozen_limits", "lpv", "morphing_envelope",
           "pk_flutter_table", "pk_limits", "profile_limit", "ramp_acceleration", "rate_limits", "rate_vertices",
           "sdp_pool", "solve_clarabel", "solve_sdp", "synthesize", "transit_growth", "transit_limit", "with_feedback",
           "worst_profile"]
