"""Aeroelastic stability: flutter (p-k, or the state-space eigenvalues) and static divergence.

What enters: a :class:`~aerostate.wing.Wing` or an assembled
:class:`~aerostate.model.AeroelasticModel` (frozen at a span, rate and acceleration) and
the air density. What leaves: a :class:`FlutterResult` (status, flutter point, tracked
branches, other modes' instability ranges) or a :class:`DivergenceResult` (status and
speed); "no flutter" and "no divergence" are statuses, not fake numbers.

One public entry point per question, :func:`flutter` and :func:`divergence`, with a
``METHODS`` table behind :func:`flutter` (as ``scipy.integrate.solve_ivp`` does).
"""

from __future__ import annotations

from typing import Callable

from ..checks import choice, real, density as check_density
from ..errors import InvalidParameterError
from ..model import DEFAULT_MODES, AeroelasticModel, build_model
from ..wing import Wing
from .divergence import DivergenceResult, divergence_of_model
from .pk import pk_flutter
from .result import FlutterResult, PKOptions, UnstableRange
from .ss import ss_flutter

__all__ = ["DivergenceResult", "FlutterResult", "METHODS", "PKOptions", "UnstableRange", "divergence", "flutter"]

#: Flutter solvers by name.
METHODS: dict[str, Callable[..., FlutterResult]] = {"pk": pk_flutter, "ss": ss_flutter}


def _model(wing_or_model: Wing | AeroelasticModel, modes: int | None, rate: float | None = None,
           acceleration: float = 0.0, aero: object = "strip") -> AeroelasticModel:
    if isinstance(wing_or_model, AeroelasticModel):
        if not (isinstance(aero, str) and aero == "strip"):
            raise InvalidParameterError("aero", aero, "leave it out for an assembled model: its aerodynamics were "
                                        "chosen by build_model(wing, aero=...)", "flutter")
        if rate is None or (rate == wing_or_model.rate and acceleration == wing_or_model.acceleration):
            return wing_or_model
        return wing_or_model.at_rate(rate, acceleration)
    if isinstance(wing_or_model, Wing):
        return build_model(wing_or_model, modes=modes, rate=rate or 0.0, acceleration=acceleration, aero=aero)
    raise InvalidParameterError("wing", wing_or_model, "pass an aerostate.Wing (e.g. aerostate.goland()) or an "
                                "AeroelasticModel (aerostate.build_model)", "flutter")


def flutter(wing: Wing | AeroelasticModel, density: float | None = None, *, rate: float | None = None,
            acceleration: float = 0.0, method: str = "pk", modes: int | None = DEFAULT_MODES,
            max_speed: float | None = None, aero: object = "strip", **options) -> FlutterResult:
    """Find the first flutter point of a wing.

    Parameters
    ----------
    wing : Wing or AeroelasticModel
    density : float, optional
        Air density (kg/m^3); default the wing's own.
    rate : float, optional
        Frozen-time morphing rate of the telescoping section (m/s, positive =
        extension); default 0 (or the model's own rate). The result is a frozen-time
        quantity: see docs/morphing.md.
    acceleration : float
        Morphing acceleration (m/s^2).
    method : {"pk", "ss"}
        ``"pk"``: p-k with exact Theodorsen aerodynamics; ``"ss"``: eigenvalues of the
        frozen-time state-space matrix with rational aerodynamics (options ``rfa``,
        ``lags``, ``k_max``).
    modes : int or None
        In-vacuo modes in the Ritz basis (None: full-order FE model).
    max_speed : float, optional
        Highest speed searched (m/s), default 340 m/s.
    aero : {"strip", "dlm"} or DLM or TabulatedAero
        Aerodynamics (default strip theory): see :func:`aerostate.model.build_model`
        and docs/dlm.md. The doublet-lattice method with default settings is ``"dlm"``;
        ``aerostate.aero.dlm.DLM(panels=(nc, ns), mach=M)`` chooses the mesh and Mach number.
    **options
        Passed to the solver (``continue_past``, ``tracked_modes``, ``options=PKOptions(...)``).

    Returns
    -------
    FlutterResult
        With ``status`` ``"flutter"``, ``"no_flutter"`` or ``"tracking_failed"``.

    Examples
    --------
    >>> import aerostate
    >>> r = aerostate.flutter(aerostate.goland())
    >>> r.status, round(r.flutter_speed, 1), round(r.flutter_frequency, 1), r.flutter_mode_label
    ('flutter', 137.0, 70.0, '1st torsion')
    """
    choice(method, "method", sorted(METHODS), "flutter")
    if rate is not None:
        rate = real(rate, "rate", "flutter", unit="m/s")
    acceleration = real(acceleration, "acceleration", "flutter", unit="m/s^2")
    if max_speed is not None:
        max_speed = real(max_speed, "max_speed", "flutter", low=0.0, low_open=True, unit="m/s")
    model = _model(wing, modes, rate, acceleration, aero)
    rho = model.wing.density if density is None else check_density(density, "density", "flutter")
    return METHODS[method](model, rho, max_speed=max_speed, **options)


def divergence(wing: Wing | AeroelasticModel, density: float | None = None,
               aero: object = "strip") -> DivergenceResult:
    """Static divergence speed of a wing (full-order model).

    ``aero="dlm"`` (or a DLM settings object) uses the steady vortex-lattice limit of the
    doublet-lattice method (docs/dlm.md).

    Examples
    --------
    >>> import aerostate
    >>> d = aerostate.divergence(aerostate.goland())
    >>> d.status, round(d.divergence_speed, 1)
    ('divergence', 252.3)
    """
    model = _model(wing, None, aero=aero)
    rho = model.wing.density if density is None else real(density, "density", "divergence", low=0.0,
                                                           low_open=True, unit="kg/m^3")
    return divergence_of_model(model, rho)
