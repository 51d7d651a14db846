"""A wing family on a span grid: reduced matrices on one fixed basis, spline-interpolated in the span.

What enters: a family ``span -> Wing`` and a span range. What leaves: an
:class:`AeroFamily` whose structural and aerodynamic matrices, input vectors and output
rows at any span of the range come from cubic splines through exact values at the grid
spans (so a time simulation does no assembly), and its first-order system at an airspeed
as a rate polynomial over span (:meth:`AeroFamily.system`, a :class:`SystemSplines`).
The basis is built from several spans (shape coordinates: docs/morphing.md 6.1,
docs/statespace.md 3), so a state keeps its meaning while the span changes.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from types import SimpleNamespace
from typing import Callable

import numpy as np
from numpy.typing import NDArray
from scipy.interpolate import CubicSpline

from ..aero.rfa import DEFAULT_K_MAX, DEFAULT_LAGS, TheodorsenFit, fit_theodorsen
from ..aero.theodorsen import AeroMatrices
from ..errors import InvalidParameterError
from ..lti.basis import ModalBasis, modal_basis, model_on_basis
from ..lti.signals import load_vectors
from ..lti.system import rate_polynomial, system_matrices
from ..model import DEFAULT_MODES
from ..wing import Wing

__all__ = ["AeroFamily", "SystemSplines", "aero_family"]

_STRUCT = ("mass", "damping_rate", "stiffness", "stiffness_rate2", "stiffness_accel", "coupling", "coupling_quadratic")
_AERO = ("noncirc_mass", "noncirc_damping", "circ_damping", "circ_stiffness", "rate_noncirc", "rate_circ")


@dataclass(frozen=True)
class AeroFamily:
    """Spline-interpolated reduced matrices of a wing family on a fixed basis.

    Call ``fam.at(span)`` for the interpolated matrices (a namespace usable by
    :func:`aerostate.lti.system_matrices`), ``fam.loads(span)`` for the input and output
    vectors, ``fam.structure(span)`` for the structural matrices alone and
    ``fam.system(speed, density)`` for the first-order matrix as a rate polynomial over span.
    """

    spans: NDArray[np.float64]
    family: Callable[[float], Wing]
    basis: ModalBasis
    semichords: NDArray[np.float64]
    output_names: tuple[str, ...]
    _struct: CubicSpline = field(repr=False)
    _aero: tuple = field(repr=False)
    _loads: tuple = field(repr=False)

    @property
    def size(self) -> int:
        return self.basis.size

    def _check(self, span: float) -> None:
        lo, hi = self.spans[0], self.spans[-1]
        if not lo - 1e-9 * hi <= span <= hi * (1 + 1e-9):
            raise InvalidParameterError("span", span, f"it must lie in the precomputed range [{lo}, {hi}] m",
                                        "AeroFamily")

    def structure(self, span: float, derivative: int = 0) -> dict[str, NDArray]:
        """Interpolated structural matrices only, or their ``derivative``-th span derivative (per metre^k).

        Keys: ``mass``, ``damping_rate``, ``stiffness``, ``stiffness_rate2``, ``stiffness_accel``,
        ``coupling``, ``coupling_quadratic`` (the fields of :class:`aerostate.model.RateMatrices`).
        """
        self._check(span)
        if derivative not in (0, 1, 2):
            raise InvalidParameterError("derivative", derivative, "choose 0, 1 or 2 (cubic splines)",
                                        "AeroFamily.structure")
        return dict(zip(_STRUCT, self._struct(span, derivative)))

    def system(self, speed: float, density: float, theodorsen_fit: TheodorsenFit | None = None,
               lags: int = DEFAULT_LAGS, k_max: float = DEFAULT_K_MAX) -> "SystemSplines":
        """The first-order matrix at ``speed`` as splines over span of its exact rate polynomial.

        ``A(L, r, a) = A0(L) + r A1(L) + r^2 A2(L) + a Aa(L)`` (exact in ``r`` and ``a``, cubic
        splines between grid spans) and the input matrix ``B(L)``: what a maneuver simulation
        integrates.
        """
        tf = theodorsen_fit or fit_theodorsen(lags, k_max)
        As, Bs = [], []
        states = None
        for L in self.spans:
            co, s0 = rate_polynomial(lambda r, a, L=L: system_matrices(self.at(L, r, a), speed, density,
                                                                      theodorsen_fit=tf, loads=self.loads(L)))
            states = s0.states
            As.append(co)
            Bs.append(s0.B)
        return SystemSplines(CubicSpline(self.spans, np.asarray(As), axis=0),
                             CubicSpline(self.spans, np.asarray(Bs), axis=0), states, float(speed), float(density),
                             self)

    def at(self, span: float, rate: float = 0.0, acceleration: float = 0.0) -> SimpleNamespace:
        s = self.structure(span)
        a = {k: sp(span) for k, sp in zip(_AERO, self._aero)}
        aero = AeroMatrices(a["noncirc_mass"], a["noncirc_damping"], self.semichords, a["circ_damping"],
                            a["circ_stiffness"], a["rate_noncirc"], a["rate_circ"])
        return SimpleNamespace(mass=s["mass"], damping=rate * s["damping_rate"],
                               stiffness=s["stiffness"] + rate**2 * s["stiffness_rate2"]
                               + acceleration * s["stiffness_accel"], aero=aero, rate=rate, size=self.size)

    def loads(self, span: float) -> dict:
        gust, torque, rows = (sp(span) for sp in self._loads)
        return {"gust": list(gust), "torque": torque, "rows": dict(zip(self.output_names, rows))}


def aero_family(family: Callable[[float], Wing], spans: tuple[float, float], modes: int = DEFAULT_MODES,
                points: int = 13, reference: float | None = None, basis: ModalBasis | None = None) -> AeroFamily:
    """Precompute a family on ``points`` spans in ``[spans]`` on one fixed basis.

    The default basis is :func:`aerostate.lti.modal_basis` built from the lowest
    modes at the two ends and the middle of the range, reference wing at ``reference``
    (default the middle).
    """
    lo, hi = float(min(spans)), float(max(spans))
    if not 0 < lo < hi:
        raise InvalidParameterError("spans", spans, "need 0 < lower < upper span (m)", "aero_family")
    ref = 0.5 * (lo + hi) if reference is None else float(reference)
    if basis is None:
        basis = modal_basis(family(ref), modes, family=family, spans=(lo, ref, hi))
    grid = np.linspace(lo, hi, points)
    st, ae, gu, to, ro = [], [], [], [], []
    names = None
    for L in grid:
        m = model_on_basis(family(float(L)), basis)
        rm = m.rate_matrices
        st.append(np.stack([getattr(rm, k) for k in _STRUCT]))
        ae.append([getattr(m.aero, k) for k in _AERO])
        ld = load_vectors(m)
        names = tuple(ld["rows"])
        gu.append(np.asarray(ld["gust"]))
        to.append(ld["torque"])
        ro.append(np.stack([ld["rows"][k] for k in names]))
    aero_splines = tuple(CubicSpline(grid, np.asarray([a[i] for a in ae]), axis=0) for i in range(len(_AERO)))
    load_splines = tuple(CubicSpline(grid, np.asarray(x), axis=0) for x in (gu, to, ro))
    sc = model_on_basis(family(lo), basis).aero.semichords
    return AeroFamily(grid, family, basis, sc, names, CubicSpline(grid, np.asarray(st), axis=0), aero_splines,
                      load_splines)


@dataclass(frozen=True)
class SystemSplines:
    """First-order matrices of an :class:`AeroFamily` at one airspeed, as splines over span.

    ``A(span, rate, acceleration)`` and ``B(span)`` in the coordinates of
    :func:`aerostate.lti.system_matrices` on the family's basis (states ``states``).
    """

    coefficients: CubicSpline = field(repr=False)
    inputs: CubicSpline = field(repr=False)
    states: tuple[str, ...]
    speed: float
    density: float
    family: AeroFamily = field(repr=False)

    @property
    def size(self) -> int:
        """Number of states."""
        return len(self.states)

    def rate_polynomial(self, span: float) -> NDArray[np.float64]:
        """``(A0, A1, A2, Aa)`` at ``span``, stacked (4, N, N)."""
        return self.coefficients(span)

    def A(self, span: float, rate: float = 0.0, acceleration: float = 0.0) -> NDArray[np.float64]:
        """``A(L, r, a) = A0 + r A1 + r^2 A2 + a Aa`` at ``span``."""
        A0, A1, A2, Aa = self.coefficients(span)
        return A0 + rate * A1 + rate * rate * A2 + acceleration * Aa

    def B(self, span: float) -> NDArray[np.float64]:
        """Input matrix (columns ``gust``, ``torque``) at ``span``."""
        return self.inputs(span)
