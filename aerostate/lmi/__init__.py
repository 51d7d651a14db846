"""LMI certificates of a morphing wing's LPV model: formulation, certificate, gain and synthesis.

What enters: an :class:`~aerostate.lpvmodel.LPVModel` (open or closed loop), a rate box and a
specification (:class:`Spec`: decay, amplification, acceleration or ramp time). What leaves:
Lyapunov certificates of decay and amplification over the box (:func:`certify`,
:class:`Certificate`, re-checked densely), the decay rate a box proves (:func:`decay_rate`), the
rate-bounded L2 gain (:func:`l2_gain`) and gain-scheduled state feedback that is certified with
the closed loop (:func:`synthesize`, :class:`Synthesis`; output feedback through a scheduled
observer: :mod:`.observer`; scheduled on span and airspeed: :func:`synthesize_speed`, :mod:`.speed`), checked on a bigger model of the same wing (:func:`check_controller`,
:class:`FullOrderCheck`: :mod:`.full_order`). The SDPs are stated once
(:mod:`.formulation`) and solved by the generic layer (:mod:`aerostate.sdp`: the structured
interior-point method, Clarabel as its reference), chosen in :mod:`.solver`. The searches over
certificates (rate limits, envelopes) are in :mod:`aerostate.envelope`; the LPV model and the
simulated truth in :mod:`aerostate.lpvmodel`.

The names that lived here before the split (``aerostate.lmi.lpv``, ``aerostate.lmi.rate_limits``,
...) still resolve, with a DeprecationWarning naming their new home, for one release.
"""

import importlib
import warnings

from ..specification import Spec, ramp_acceleration
from .certificate import DEFAULT_DECAY, DEFAULT_GAMMA, Certificate, DecayRate, certify, decay_rate
from .formulation import build_problem, rate_vertices, sample_points
from .full_order import FullOrderCheck, check_controller, default_check_model
from .gain import GainCertificate, l2_gain
from .proof import Proof, prove
from .rate_lyapunov import RateCertificate, certify_rate_dependent
from .rate_proof import RateProof, prove_rate_dependent
from .solver import SDPSolution, solve_sdp
from .speed import SpeedSynthesis, certify_vertices, frozen_speed_check, synthesize_speed
from .synthesis import Synthesis, synthesize
from .verify import DenseCheck, check_certificate

__all__ = ["DEFAULT_DECAY", "DEFAULT_GAMMA", "Certificate", "DecayRate", "DenseCheck", "FullOrderCheck", "GainCertificate",
           "Proof", "RateCertificate", "RateProof", "SDPSolution", "Spec", "SpeedSynthesis", "Synthesis", "build_problem", "certify", "certify_vertices", "certify_rate_dependent", "check_certificate", "check_controller",
           "default_check_model", "decay_rate", "frozen_speed_check", "l2_gain", "prove", "prove_rate_dependent", "ramp_acceleration",
           "rate_vertices", "sample_points", "solve_sdp", "synthesize", "synthesize_speed"]

#: Names moved out of ``aerostate.lmi``: old name -> (module, new name).
MOVED = {
    **{n: ("aerostate.lpvmodel", n) for n in (
        "DEFAULT_LPV_LAGS", "DEFAULT_LPV_MODES", "DynamicFeedback", "Growth", "LPVModel", "Limit", "Profile",
        "StateFeedback", "floquet_limit", "lpv", "profile_limit", "transit_growth", "transit_limit", "with_feedback",
        "worst_profile")},
    "floquet": ("aerostate.lpvmodel.truth", "floquet"),
    **{n: ("aerostate.envelope", n) for n in (
        "DEFAULT_DECAY_FRACTION", "DEFAULT_GAMMA_FACTOR", "Envelope", "RateLimits", "envelope_row", "frozen_limits",
        "morphing_envelope", "pk_flutter_table", "pk_limits", "rate_limits")},
    "sdp_pool": ("aerostate.workers", "sdp_pool"),
    "solve_clarabel": ("aerostate.sdp", "solve_clarabel"),
}


def __getattr__(name: str):
    """One release of deprecation for the names that moved in the split of ``aerostate.lmi``."""
    if name not in MOVED:
        raise AttributeError(f"module 'aerostate.lmi' has no attribute {name!r}")
    module, new = MOVED[name]
    hint = (" (it now solves an SDPProblem; for a certificate SDP use aerostate.lmi.solve_sdp(..., "
            "solver='clarabel'))" if name == "solve_clarabel" else
            " (it returns a tuple; aerostate.lpvmodel.floquet_multipliers returns a result)" if name == "floquet" else "")
    warnings.warn(f"aerostate.lmi.{name} is deprecated; use {module}.{new}{hint}", DeprecationWarning, stacklevel=2)
    return getattr(importlib.import_module(module), new)
