"""LPV model of a span-morphing wing, scheduled on the span and the morphing rate.

On a fixed modal basis (so every state means the same at every span) the frozen-time
first-order matrix is, exactly, a polynomial in the morphing rate ``r`` and linear in the
acceleration ``a`` (docs/statespace.md section 2)::

    A(L, r, a) = A0(L) + r A1(L) + r^2 A2(L) + a Aa(L)

:func:`lpv` evaluates the coefficients exactly on a span grid and interpolates them
between grid spans (cubic spline by default; the error at the mid-points is measured on
construction and kept in :attr:`LPVModel.interpolation_error`).

State coordinates
-----------------
The states are *energy coordinates* of the reference (middle) span, the same at every
span: ``z = [R_K q, R_M qdot, c * aero, gust]`` with ``K = R_K' R_K`` and ``M = R_M' R_M``
the Cholesky factors of the reduced stiffness and mass of the reference wing, so at that
span ``|z_struct|^2 / 2`` is the structural energy. Each aerodynamic state is scaled by
``c_k = |A_kk| / |A[k, struct]|`` (for a Roger lag state ``x' = qdot - p x`` this is ``p``:
the scaled state has the size of the velocity that drives it). ``LPVModel.transform``
maps them to the coordinates of :func:`aerostate.lti.system_matrices` on the same
basis (``x = T z``). Without this scaling (raw modal coordinates, lag states of other
units, frequencies from 38 to 3179 rad/s) Clarabel failed outright (docs/model.md section 7).
Span-wise energy coordinates (Cholesky factors at each span, with the exact extra rate
term ``-r T^-1 dT/dL``) were tried and rejected: they made the matrices vary faster with
the span (mid-point error of A 7.7 % against 0.06 %; docs/lpv.md).
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from functools import cached_property
from typing import Any

import numpy as np
import scipy.linalg
from numpy.typing import NDArray
from scipy.interpolate import CubicSpline

from ..aero.rfa import DEFAULT_K_MAX, fit_theodorsen
from ..checks import choice, integer, interval, real, reals, density as check_density
from ..errors import InvalidParameterError
from ..lti.basis import ModalBasis, modal_basis, model_on_basis
from ..lti.coordinates import energy_transform
from ..lti.signals import load_vectors
from ..lti.system import rate_polynomial, system_matrices
from ..model import rate_matrices
from ..wing import Wing

__all__ = ["DEFAULT_LPV_LAGS", "DEFAULT_LPV_MODES", "LPVModel", "lpv"]

log = logging.getLogger(__name__)

#: Defaults sized for the LMIs: 3 modes x (2 + 2 Roger lags) = 12 aeroelastic states (+2 gust).
DEFAULT_LPV_MODES = 3
DEFAULT_LPV_LAGS = 2


@dataclass(frozen=True)
class LPVModel:
    """Rate-polynomial LPV model on a span grid (see the module docstring).

    ``z' = A(L, r, a) z + B(L) u``, ``y = C(L) z + D u`` with ``A = A0 + r A1 + r^2 A2 + a Aa``:
    :meth:`A`, :meth:`B` and :meth:`C` are functions of the span (interpolated between grid
    spans, exact at them); the grids are :attr:`coefficients_grid`, :attr:`B_grid`,
    :attr:`C_grid`. A closed loop (:meth:`with_feedback`) is an ``LPVModel`` too, whose every
    matrix is the closed loop's, exact between grid spans as well.

    Attributes
    ----------
    spans : ndarray (K,)
        Grid spans (m), increasing.
    speed, density : float
        Airspeed (m/s) and air density (kg/m^3).
    coefficients_grid : ndarray (K, 4, N, N)
        ``A0, A1, A2, Aa`` at the grid spans, in the LPV state coordinates.
    B_grid, C_grid, D : ndarray (K, N, m), (K, p, N), (p, m)
        Input and output matrices at the grid spans (they do not depend on the rate).
    states, inputs, outputs : tuple of str
    transform_matrix : ndarray (N, N)
        ``x_statespace = T z`` (the same at every span; :meth:`transform`).
    free_states : int
        Number of leading states of the free response (structure, aerodynamic lags, and the
        states of a dynamic controller); the trailing gust-filter states are driven by the
        gust input only and are not fed back.
    omega_ref : float
        Lowest in-vacuo frequency of the reference span on the basis (rad/s), the time
        scale used inside the LMI solver.
    interpolation : str
        ``"cubic"`` (spline) or ``"linear"`` between grid spans.
    interpolation_error : dict
        Measured at the interval mid-points against the exact matrices: ``"A"`` the
        largest ``|A_interp - A_exact|_2 / |A_exact|_2`` over the rates ``0, +-rate_scale``,
        ``"eig"`` the largest eigenvalue shift of the free-response matrix relative to
        the eigenvalue's modulus, ``"spans"`` the mid-points.
    family : callable
        ``span -> Wing`` the model was built from.
    basis : ModalBasis
    feedback : object or None
        The feedback of a closed loop (:mod:`aerostate.lmi.feedback`); None for the open loop.
    """

    spans: NDArray[np.float64]
    speed: float
    density: float
    coefficients_grid: NDArray[np.float64]
    B_grid: NDArray[np.float64]
    C_grid: NDArray[np.float64]
    D: NDArray[np.float64]
    states: tuple[str, ...]
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    transform_matrix: NDArray[np.float64]
    free_states: int
    omega_ref: float
    interpolation: str
    interpolation_error: dict
    family: Callable[[float], Wing] = field(repr=False)
    basis: ModalBasis = field(repr=False)
    rfa: str = "roger"
    lags: int = DEFAULT_LPV_LAGS
    feedback: Any = field(default=None, repr=False)

    @property
    def size(self) -> int:
        """Number of states ``N``."""
        return int(self.coefficients_grid.shape[-1])

    @property
    def A_grid(self) -> NDArray[np.float64]:
        """``coefficients_grid``: ``A0, A1, A2, Aa`` at the grid spans (K, 4, N, N)."""
        return self.coefficients_grid

    @cached_property
    def _interp(self) -> tuple:
        """Splines of the grids (built from the fields, so ``dataclasses.replace`` stays consistent)."""
        if self.interpolation != "cubic":
            return ()
        return tuple(CubicSpline(self.spans, x, axis=0) for x in (self.coefficients_grid, self.B_grid, self.C_grid))

    def _check(self, span: float) -> float:
        lo, hi = self.spans[0], self.spans[-1]
        span = float(span)
        if not (np.isfinite(span) and lo - 1e-9 * hi <= span <= hi * (1 + 1e-9)):
            raise InvalidParameterError("span", span, f"it must lie in the model's span range [{lo}, {hi}] m",
                                        "LPVModel")
        return min(max(span, lo), hi)

    def _grid_value(self, index: int, grid: NDArray, span: float) -> NDArray[np.float64]:
        if self.interpolation == "cubic":
            return self._interp[index](span)
        return _lerp(self.spans, grid, span)

    def rate_polynomial(self, span: float) -> NDArray[np.float64]:
        """``(A0, A1, A2, Aa)`` at ``span``, stacked (4, N, N): ``A(L, r, a) = A0 + r A1 + r^2 A2 + a Aa``."""
        span = self._check(span)
        if self.feedback is not None:
            return self.feedback.rate_polynomial(span)
        return self._grid_value(0, self.coefficients_grid, span)

    def coefficients(self, span: float) -> tuple[NDArray, NDArray, NDArray]:
        """``(A0, A1, A2)`` at ``span`` with ``A(L, r) = A0 + r A1 + r^2 A2`` (constant rate)."""
        c = self.rate_polynomial(span)
        return c[0], c[1], c[2]

    def acceleration_matrix(self, span: float) -> NDArray[np.float64]:
        """``Aa`` at ``span``: the term ``a Aa`` of a morphing acceleration ``a`` (m/s^2)."""
        return self.rate_polynomial(span)[3]

    def A(self, span: float, rate: float = 0.0, acceleration: float = 0.0) -> NDArray[np.float64]:
        """The first-order matrix ``A(L, r, a)``."""
        c = self.rate_polynomial(span)
        return c[0] + rate * c[1] + rate * rate * c[2] + acceleration * c[3]

    def B(self, span: float) -> NDArray[np.float64]:
        """Input matrix ``B(L)`` (columns :attr:`inputs`)."""
        span = self._check(span)
        if self.feedback is not None:
            return self.feedback.B(span)
        return self._grid_value(1, self.B_grid, span)

    def C(self, span: float) -> NDArray[np.float64]:
        """Output matrix ``C(L)`` (rows :attr:`outputs`)."""
        span = self._check(span)
        if self.feedback is not None:
            return self.feedback.C(span)
        return self._grid_value(2, self.C_grid, span)

    def input_matrix(self, span: float) -> NDArray[np.float64]:
        """:meth:`B` (the earlier name)."""
        return self.B(span)

    def output_matrix(self, span: float) -> NDArray[np.float64]:
        """:meth:`C` (the earlier name)."""
        return self.C(span)

    def at(self, span: float, rate: float = 0.0, acceleration: float = 0.0):
        """Frozen-time ``control.StateSpace`` at ``(span, rate)``, named signals, LPV coordinates."""
        import control

        sys = control.StateSpace(self.A(span, rate, acceleration), self.B(span), self.C(span), self.D,
                                 inputs=list(self.inputs), outputs=list(self.outputs), states=list(self.states),
                                 name="lpv" if self.feedback is None else "lpv_closed_loop")
        sys.aerostate = {"span": float(span), "rate": float(rate), "acceleration": float(acceleration),
                         "speed": self.speed, "density": self.density, "wing": self.family(float(span)).name,
                         "coordinates": "LPV energy coordinates", "closed_loop": self.feedback is not None}
        return sys

    def transform(self, span: float) -> NDArray[np.float64]:
        """``T`` with ``x_statespace = T z`` at ``span`` (the coordinates are the same at every span)."""
        self._check(span)
        return self.transform_matrix

    def frozen_eigenvalues(self, span: float, rate: float = 0.0) -> NDArray[np.complex128]:
        """Eigenvalues of the free-response block of ``A(L, r)``."""
        f = self.free_states
        return np.linalg.eigvals(self.A(span, rate)[:f, :f])

    def with_feedback(self, controller, input: str | tuple[str, ...] = "torque",
                      measurements: tuple[str, ...] | None = None) -> "LPVModel":
        """The closed loop with state feedback ``u = -K(L) z`` or a dynamic controller (see
        :func:`aerostate.lmi.feedback.with_feedback`)."""
        from .feedback import with_feedback

        return with_feedback(self, controller, input=input, measurements=measurements)


def _lerp(x: NDArray, y: NDArray, xi: float) -> NDArray:
    k = int(np.clip(np.searchsorted(x, xi) - 1, 0, x.size - 2))
    w = (xi - x[k]) / (x[k + 1] - x[k])
    return (1 - w) * y[k] + w * y[k + 1]


def _exact(family, basis, L: float, speed: float, rho: float, tf) -> tuple[NDArray, NDArray, NDArray, tuple]:
    """Exact ``(A0, A1, A2, Aa)``, ``B``, ``C`` and the rate-0 system at span ``L`` (statespace coordinates)."""
    wing = family(float(L))
    rm = rate_matrices(wing, slope_reference=basis.slope_reference)  # assembled once for all rates
    loads = load_vectors(model_on_basis(wing, basis, matrices=rm))

    def system_at(r: float, a: float):
        return system_matrices(model_on_basis(wing, basis, r, a, matrices=rm), speed, rho, theodorsen_fit=tf,
                               loads=loads)

    co, s0 = rate_polynomial(system_at)
    return co, s0.B, s0.C, s0


def _to_lpv(co: NDArray, T: NDArray, Ti: NDArray) -> NDArray:
    """Rate-polynomial coefficients in the LPV coordinates ``z = T^-1 x`` (``T`` fixed: no extra rate term)."""
    return np.einsum("ij,ajl,lm->aim", Ti, co, T)


def lpv(family: Callable[[float], Wing], speed: float, spans: tuple[float, float] = (6.096, 7.62),
        density: float | None = None, modes: int = DEFAULT_LPV_MODES, lags: int = DEFAULT_LPV_LAGS,
        points: int = 5, grid: NDArray | None = None, basis: ModalBasis | None = None,
        interpolation: str = "cubic", k_max: float = DEFAULT_K_MAX, rate_scale: float = 10.0) -> LPVModel:
    """Build the rate-polynomial LPV model of a wing family at one airspeed.

    Parameters
    ----------
    family : callable
        ``span -> Wing``, e.g. ``functools.partial(aerostate.asapp, outboard_ea=0.13)``.
    speed : float
        Airspeed (m/s).
    spans : (float, float)
        Span range (m).
    density : float, optional
        Air density (kg/m^3); default that of the family's wings.
    modes : int
        Size of the fixed modal basis (default 3; built from the modes at the ends and the
        middle of the range, shape coordinates: :func:`aerostate.lti.modal_basis`).
    lags : int
        Roger lag terms of the Theodorsen fit (default 2: ``2 * modes`` aerodynamic states).
    points : int
        Number of equally spaced grid spans (>= 2), unless ``grid`` gives them.
    basis : ModalBasis, optional
        A fixed basis to use instead (any scaling: the energy coordinates undo it).
    interpolation : {"cubic", "linear"}
    rate_scale : float
        Rate (m/s) at which the mid-point interpolation error is measured.

    Examples
    --------
    >>> import aerostate
    >>> from functools import partial
    >>> m = aerostate.lpv(partial(aerostate.asapp, outboard_ea=0.33), 110.0, points=3)
    >>> m.size, m.free_states, m.states[:2], m.states[6]
    (14, 12, ('z_q1', 'z_q2'), 'z_lag1_q1')
    >>> A0, A1, A2 = m.coefficients(6.5)
    >>> bool(abs(A0 + 2.0 * A1 + 4.0 * A2 - m.A(6.5, 2.0)).max() < 1e-12)
    True
    """
    if not callable(family):
        raise InvalidParameterError("family", family, "give a wing family span -> Wing, e.g. "
                                    "functools.partial(aerostate.asapp, outboard_ea=0.33)", "lpv")
    speed = real(speed, "speed", "lpv", low=0.0, low_open=True, unit="m/s")
    choice(interpolation, "interpolation", ("cubic", "linear"), "lpv")
    modes = integer(modes, "modes", "lpv", low=1)
    lags = integer(lags, "lags", "lpv", low=1, high=16)
    k_max = real(k_max, "k_max", "lpv", low=0.0, low_open=True)
    rate_scale = real(rate_scale, "rate_scale", "lpv", low=0.0, low_open=True, unit="m/s")
    grid = _grid(spans, points, grid)
    lo, hi = float(grid[0]), float(grid[-1])
    ref_span = 0.5 * (lo + hi)
    ref = family(ref_span)
    if not ref.morphing:
        raise InvalidParameterError("family", ref.name, "the family's wings must have a telescoping section", "lpv")
    rho = ref.density if density is None else check_density(density, "density", "lpv")
    if basis is None:
        basis = modal_basis(ref, modes, family=family, spans=(lo, ref_span, hi))
    tf = fit_theodorsen(int(lags), k_max)
    K_ref, M_ref = _structural(family, basis, ref_span)
    T = _aero_scaling_transform(family, basis, ref_span, speed, rho, tf, K_ref, M_ref)
    Ti = np.linalg.inv(T)
    coz, Bz, Cz = [], [], []
    s0 = None
    for L in grid:
        c, B, C, s0 = _exact(family, basis, L, speed, rho, tf)
        coz.append(_to_lpv(c, T, Ti))
        Bz.append(Ti @ B)
        Cz.append(C @ T)
    coz, Bz, Cz = np.asarray(coz), np.asarray(Bz), np.asarray(Cz)
    omega_ref = float(np.sqrt(scipy.linalg.eigh(K_ref, M_ref, eigvals_only=True)[0]))
    n = basis.size
    names = tuple(f"z_{s}" for s in s0.states)
    free = 2 * n + s0.aero_states
    model = LPVModel(grid, float(speed), rho, coz, Bz, Cz, s0.D, names, s0.inputs, s0.outputs, T, free,
                     omega_ref, interpolation, {}, family, basis, "roger", int(lags))
    err = _interpolation_error(model, tf, rate_scale)
    log.info("LPV model: %d states on %d spans, mid-point error A %.2e, eig %.2e", model.size, grid.size,
             err["A"], err["eig"])
    return replace(model, interpolation_error=err)


def _grid(spans, points, grid) -> NDArray[np.float64]:
    """The LPV grid: ``points`` equal spans over ``spans``, or ``grid`` as given (validated)."""
    if grid is None:
        lo, hi = interval(spans, "spans", "lpv", low=0.0, low_open=True, unit="m",
                          grid_hint="for a grid of spans use grid=")
        return np.linspace(lo, hi, integer(points, "points", "lpv", low=2, allowed="need at least 2 grid spans"))
    return np.asarray(reals(grid, "grid", "lpv", min_size=2, increasing=True, low=0.0, low_open=True, unit="m"))


def _structural(family, basis, L: float) -> tuple[NDArray, NDArray]:
    """Reduced stiffness and mass of the frozen wing at span ``L`` on the basis."""
    m = model_on_basis(family(float(L)), basis)
    return m.stiffness, m.mass


def _aero_scaling_transform(family, basis, ref_span, speed, rho, tf, K: NDArray, M: NDArray) -> NDArray:
    """The energy coordinates of the reference span (:func:`aerostate.lti.coordinates.energy_transform`)."""
    A = system_matrices(model_on_basis(family(ref_span), basis), speed, rho, theodorsen_fit=tf).A
    return energy_transform(A, K, M, n_gust=tf.lags.size)


def _interpolation_error(model: LPVModel, tf, rate_scale: float) -> dict:
    """Interpolated against exact matrices at the interval mid-points."""
    mids = 0.5 * (model.spans[1:] + model.spans[:-1])
    f = model.free_states
    Ti = np.linalg.inv(model.transform_matrix)
    worst_A, worst_eig = 0.0, 0.0
    for L in mids:
        co, _, _, _ = _exact(model.family, model.basis, L, model.speed, model.density, tf)
        co = _to_lpv(co, model.transform_matrix, Ti)
        for r in (0.0, rate_scale, -rate_scale):
            Ae = co[0] + r * co[1] + r * r * co[2]
            Ai = model.A(L, r)
            worst_A = max(worst_A, np.linalg.norm(Ai - Ae, 2) / np.linalg.norm(Ae, 2))
            le = np.linalg.eigvals(Ae[:f, :f])
            li = np.linalg.eigvals(Ai[:f, :f])
            d = np.abs(li[:, None] - le[None, :])
            worst_eig = max(worst_eig, float(np.max(d.min(axis=1) / np.maximum(np.abs(le[d.argmin(axis=1)]), 1e-12))))
    return {"A": float(worst_A), "eig": float(worst_eig), "spans": tuple(float(x) for x in mids),
            "rates": (0.0, rate_scale, -rate_scale)}
