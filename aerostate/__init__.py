"""aerostate: control-oriented aeroelastic models of span-morphing wings.

Units are SI throughout (m, kg, s, N, rad); angular frequencies are in rad/s.
"""
from .wing import Section, Wing, asapp, goland, load_wing, patil_hale
from . import structure  # noqa: F401  (aerostate.structure for users and benchmarks)
from .modes import Modes, modes

__version__ = "0.1.0"
__all__ = ["Section", "Wing", "asapp", "goland", "patil_hale", "load_wing", "modes", "Modes"]
from .model import AeroelasticModel, build_model
from .stability import FlutterResult, DivergenceResult, PKOptions, divergence, flutter

__all__ += ["AeroelasticModel", "build_model", "FlutterResult", "DivergenceResult", "PKOptions",
            "divergence", "flutter"]
from .statespace import modal_basis, statespace

__all__ += ["statespace", "modal_basis"]
from .aero import rfa

__all__ += ["rfa"]
from . import schedule  # noqa: F401  (aerostate.schedule.ramp, ...)
from .maneuver import Simulation, aero_family
from .maneuver import simulate_family as simulate

__all__ += ["simulate", "Simulation", "aero_family", "schedule"]
from .lpvmodel import LPVModel, lpv
from .lmi import Certificate, RateLimits, certify, rate_limits
from .envelope import morphing_envelope

__all__ += ["lpv", "LPVModel", "certify", "Certificate", "rate_limits", "RateLimits", "morphing_envelope"]
