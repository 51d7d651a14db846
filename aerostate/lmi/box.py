"""The box of a certificate: the rate interval, the span range and the initial grid of spans.

What enters: an LPV model and the rates, spans, decay, amplification bound and acceleration a
certificate is asked for. What leaves: the validated ``(rates, spans)`` (spans clipped to the
model's range) and the initial certificate grid (the model's grid spans inside the range).
Shared by the stability certificate, the synthesis and the L2-gain bound.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ..checks import interval, real
from ..errors import InvalidParameterError
from ..lpvmodel import LPVModel

__all__ = ["initial_grid", "validate_box"]


def validate_box(model: LPVModel, rates, spans, decay: float, gamma: float, acceleration: float):
    """Check a certificate's inputs; returns ``(rates, spans)`` with the spans clipped to the model's range."""
    if not all(hasattr(model, k) for k in ("coefficients_grid", "free_states", "omega_ref")):
        raise InvalidParameterError("model", type(model).__name__, "pass an aerostate.lpv.LPVModel (aerostate.lpv(...))",
                                    "certify")
    r_lo, r_hi = interval(rates, "rates", "certify", strict=False, unit="m/s",
                          allowed="give (r_lo, r_hi) finite rates (m/s; extension positive) with r_lo <= r_hi")
    if spans is None:
        spans = (model.grid[0], model.grid[-1])
    L_lo, L_hi = interval(spans, "spans", "certify", unit="m", grid_hint="for a grid of certificate spans use grid=")
    if not (model.grid[0] - 1e-9 <= L_lo < L_hi <= model.grid[-1] + 1e-9):
        raise InvalidParameterError("spans", spans, f"need L_lo < L_hi inside the model's range "
                                    f"[{model.grid[0]}, {model.grid[-1]}] m", "certify")
    real(decay, "decay", "certify", low=0.0, unit="1/s")
    if gamma is not None:
        real(gamma, "gamma", "certify", low=1.0, allowed="it must be a finite amplification bound >= 1, or None "
             "(find the smallest)")
    real(acceleration, "acceleration", "certify", low=0.0, unit="m/s^2")
    return (r_lo, r_hi), (max(L_lo, float(model.grid[0])), min(L_hi, float(model.grid[-1])))


def initial_grid(model: LPVModel, spans: tuple[float, float]) -> NDArray:
    """The model's grid spans inside ``spans``, with its ends."""
    inner = model.grid[(model.grid > spans[0] + 1e-9) & (model.grid < spans[1] - 1e-9)]
    return np.concatenate([[spans[0]], inner, [spans[1]]])
