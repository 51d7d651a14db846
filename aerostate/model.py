"""The assembled aeroelastic model of a wing: structure and aerodynamics together.

What enters: a :class:`~aerostate.wing.Wing` (and optionally a modal basis size). What
leaves: :class:`RateMatrices` (the structural rate polynomial of
:mod:`aerostate.structure.morphing` with the strip-theory matrices of
:mod:`aerostate.aero`, the moving-mesh downwash included) and :class:`AeroelasticModel`
(the frozen-time model at one span, rate and acceleration, full order or on a Ritz basis
of in-vacuo modes). Flutter and divergence solvers, the state-space and LPV models and
the time simulations all start from these, so a model is assembled once and reused
across speeds and densities.
"""

from __future__ import annotations

from dataclasses import dataclass, fields, replace

import numpy as np
from numpy.typing import NDArray

from .aero.theodorsen import AeroMatrices, aero_matrices
from .checks import integer, real
from .errors import InvalidParameterError
from .structure.fe import (GAUSS_XI, Mesh, StructuralMatrices, assemble, section_energy, shape_functions,
                           to_reference)
from .structure.modes import Modes, modal_analysis
from .structure.morphing import StructuralRates, kinematics, scaling_diagonals, structural_rates
from .wing import Wing

__all__ = ["AeroelasticModel", "DEFAULT_MODES", "RateMatrices", "build_model", "check_rate",
           "eulerian_acceleration_rows", "rate_matrices"]

#: Default size of the modal basis of flutter analyses (converged: docs/validation.md).
DEFAULT_MODES = 8


@dataclass(frozen=True, kw_only=True)
class RateMatrices(StructuralRates):
    """Frozen-time matrices with their exact dependence on rate and acceleration, aerodynamics included.

    ``M qddot + r C1 qdot + (K_s + r^2 K2 + a Ka) q = Q_aero`` at morphing rate ``r``
    (m/s, positive = extension) and acceleration ``a`` (m/s^2), in some coordinates
    (FE DOF or a modal basis): the structural matrices of
    :class:`~aerostate.structure.morphing.StructuralRates` (its fields, :meth:`energy`,
    :meth:`damping`, :meth:`stiffness_at`) with the strip-theory matrices.

    Attributes
    ----------
    aero : AeroMatrices
        Strip-theory matrices with the Eulerian rate terms per unit rate.
    """

    aero: AeroMatrices

    def project(self, basis: NDArray[np.float64]) -> "RateMatrices":
        """Ritz projection ``basis' A basis`` of every matrix (a fixed basis for all rates)."""
        return replace(super().project(basis), aero=self.aero.project(basis))


def rate_matrices(wing: Wing, slope_reference: float | None = None) -> RateMatrices:
    """Assemble the frozen-time matrices and their rate polynomial on the FE DOF, with aerodynamics.

    The structural part is :func:`aerostate.structure.morphing.structural_rates`; the
    strip-theory matrices come from :func:`aerostate.aero.theodorsen.aero_matrices` with the
    Eulerian rate rows of the moving mesh in the downwash, transformed like the structure
    when ``slope_reference`` selects shape coordinates.

    Examples
    --------
    >>> import aerostate
    >>> rm = rate_matrices(aerostate.asapp(6.111))
    >>> bool(np.allclose(rm.mass_rate, rm.mass_rate.T)), float(np.trace(rm.mass_rate)) > 0
    (True, True)
    """
    st = structural_rates(wing, slope_reference=slope_reference)
    aero = aero_matrices(st.mesh, eulerian=st.eulerian,
                         eulerian2=None if st.eulerian is None else eulerian_acceleration_rows(st.mesh))
    if st.slope_reference is not None:
        aero = _shape_coordinates(aero, st.mesh, st.slope_reference)
    if st.eulerian is not None:   # the mass-weighted Eulerian coupling of the convected lag states
        N = shape_functions(GAUSS_XI, st.mesh.length)
        H_E = assemble(st.mesh, to_reference(st.mesh, section_energy(st.mesh, {"h": N["h"], "a": N["a"]},
                                                                     st.eulerian)))
        if st.slope_reference is not None:   # q = D q_hat: H_E_hat = D H_E D + D M D' = D H_E D + M_hat D^-1 D'
            d, d1, _ = scaling_diagonals(st.mesh, st.slope_reference)
            H_E = d[:, None] * H_E * d[None, :] + st.mass * (d1 / d)[None, :]
        aero = replace(aero, lag_convection=H_E)
    return RateMatrices(aero=aero, **{f.name: getattr(st, f.name) for f in fields(StructuralRates)})


def eulerian_acceleration_rows(m: Mesh) -> dict:
    """Second Eulerian rate rows ``E2`` per unit rate squared at the Gauss points (nodal coordinates).

    The acceleration of the surface at a fixed station is ``N qdd + 2 r E1 qd + (a E1 + r^2 E2) q``
    with ``E2 = ld^2 N_ll + 2 ld c (N_l)_X - 2 (ld/l) c N_X + c^2 N_XX``, ``c = -(Xs_dot + xi ld)``
    (per unit rate; ``N_ll = 0`` for Hermite cubics, the torsion row is linear):
    docs/time-varying.md section 7.
    """
    ld, xs, _ = kinematics(m)
    N = shape_functions(GAUSS_XI, m.length)
    l = m.length[:, None, None]
    c = -(xs[:, None, None] + GAUSS_XI[None, :, None] * ld[:, None, None])
    ldd = ld[:, None, None]
    slope = (N["h_l"] != 0).any(axis=(0, 1))[None, None, :]          # the slope columns scale with l
    h_lX = np.where(slope, N["h_X"] / l, 0.0)                        # d/dX of dN_h/dl
    return {"h": 2 * ldd * c * h_lX - 2 * (ldd / l) * c * N["h_X"] + c * c * N["h_XX"],
            "a": -2 * (ldd / l) * c * N["a_X"]}


def _shape_coordinates(aero: AeroMatrices, m: Mesh, slope_reference: float) -> AeroMatrices:
    """Strip-theory matrices in shape coordinates ``q = D(L) q_hat`` (the rate rows gain ``D'(L)`` terms).

    Rates: ``E1_hat = E1 D + N D'``; accelerations: ``E2_hat = E2 D + 2 E1 D' + N D''``.
    """
    d, d1, d2 = scaling_diagonals(m, slope_reference)
    sc = lambda A: np.einsum("i,...ij,j->...ij", d, A, d)  # noqa: E731
    sc1 = lambda A: np.einsum("i,...ij,j->...ij", d, A, d1)  # noqa: E731
    sc2 = lambda A: np.einsum("i,...ij,j->...ij", d, A, d2)  # noqa: E731
    opt = {}
    if aero.rate_mass is not None:
        opt["rate_mass"] = sc1(aero.noncirc_mass) + sc(aero.rate_mass)
        if aero.rate2_mass is not None:
            opt["rate2_mass"] = sc2(aero.noncirc_mass) + 2 * sc1(aero.rate_mass) + sc(aero.rate2_mass)
    return AeroMatrices(
        noncirc_mass=sc(aero.noncirc_mass), noncirc_damping=sc(aero.noncirc_damping),
        semichords=aero.semichords, circ_damping=sc(aero.circ_damping), circ_stiffness=sc(aero.circ_stiffness),
        rate_noncirc=sc1(aero.noncirc_damping) + sc(aero.rate_noncirc),
        rate_circ=sc1(aero.circ_damping) + sc(aero.rate_circ), **opt)


@dataclass(frozen=True)
class AeroelasticModel:
    """Frozen-time second-order aeroelastic model in generalised coordinates ``q``.

    ``M qddot + C qdot + K q = Q_aero(q)`` at one span, morphing rate and acceleration,
    with ``C = r C1`` and ``K = K_s + r^2 K2 + a Ka`` (docs/model.md section 3) and the
    aerodynamic force of :class:`~aerostate.aero.theodorsen.AeroMatrices`, whose
    Eulerian rate terms are scaled by ``rate``.

    Attributes
    ----------
    wing : Wing
    mass, damping, stiffness : ndarray
        Structural ``M``, ``C(r)``, ``K(r, a)`` in the model coordinates.
    aero : AeroMatrices
        Aerodynamic matrices in the model coordinates (rate terms per unit rate).
    rate, acceleration : float
        Morphing rate (m/s, positive = extension) and acceleration (m/s^2).
    basis : ndarray or None
        ``(n_dof, n_modes)`` Ritz basis (mass-normalised in-vacuo modes at rate 0), or
        None for the full-order model (coordinates = FE DOF).
    vacuum : Modes
        In-vacuo modes of the full-order model at rate 0 (labels, initial tracking data).
    rate_matrices : RateMatrices
        The rate polynomial in the model coordinates (for :meth:`at_rate`).
    """

    wing: Wing
    mass: NDArray[np.float64]
    damping: NDArray[np.float64]
    stiffness: NDArray[np.float64]
    aero: AeroMatrices
    basis: NDArray[np.float64] | None
    vacuum: Modes
    rate_matrices: RateMatrices
    rate: float = 0.0
    acceleration: float = 0.0

    @property
    def size(self) -> int:
        """Number of generalised coordinates."""
        return int(self.mass.shape[0])

    @property
    def reference_semichord(self) -> float:
        """Largest semi-chord (m), used for reduced frequencies reported to users."""
        return float(np.max(self.aero.semichords))

    def initial_vectors(self, count: int) -> NDArray[np.float64]:
        """Generalised-coordinate vectors of the ``count`` lowest in-vacuo modes."""
        if self.basis is None:
            return self.vacuum.shapes[:, :count]
        return np.eye(self.size)[:, :count]

    def to_dof(self, q: NDArray) -> NDArray:
        """Map generalised coordinates to FE DOF (identity for the full-order model)."""
        return q if self.basis is None else self.basis @ q

    def at_rate(self, rate: float, acceleration: float = 0.0) -> "AeroelasticModel":
        """The same wing, span and basis at another morphing rate / acceleration (cheap).

        Examples
        --------
        >>> import aerostate
        >>> m = build_model(aerostate.asapp(6.111), modes=6)
        >>> m.at_rate(5.0).rate
        5.0
        """
        check_rate(self.wing, rate, acceleration)
        rm = self.rate_matrices
        return replace(self, damping=rm.damping(rate), stiffness=rm.stiffness_at(rate, acceleration), rate=float(rate),
                       acceleration=float(acceleration))


def check_rate(wing: Wing, rate: float, acceleration: float) -> None:
    """Refuse a non-finite rate or acceleration, or a non-zero one on a wing that cannot morph."""
    for name, v in (("rate", rate), ("acceleration", acceleration)):
        v = real(v, name, "morphing", unit="m/s" if name == "rate" else "m/s^2")
        if v != 0 and not wing.morphing:
            raise InvalidParameterError(
                name, v, f"wing {wing.name!r} has no telescoping root section, so it cannot morph; use 0 or "
                "a wing whose first section has telescoping = true", "morphing")


def build_model(wing: Wing, modes: int | None = DEFAULT_MODES, rate: float = 0.0,
                acceleration: float = 0.0, slope_reference: float | None = None) -> AeroelasticModel:
    """Assemble the frozen-time aeroelastic model of a wing.

    Parameters
    ----------
    wing : Wing
    modes : int or None
        Size of the in-vacuo modal basis (Ritz projection on the rate-0 modes), or None
        for the full-order FE model.
    rate : float
        Morphing rate ``dL/dt`` of the telescoping section (m/s), positive = extension.
    acceleration : float
        Morphing acceleration (m/s^2).
    slope_reference : float, optional
        Use shape coordinates with this reference length (m) instead of nodal
        coordinates (see :func:`rate_matrices`). Frozen-time
        eigenvalues at a nonzero rate depend on this choice (docs/morphing.md); the
        default (nodal) is the reference paper's.

    Examples
    --------
    >>> import aerostate
    >>> from aerostate.model import build_model
    >>> build_model(aerostate.goland(), modes=6).size
    6
    """
    if not isinstance(wing, Wing):
        raise InvalidParameterError("wing", wing, "pass an aerostate.Wing (e.g. aerostate.goland())", "build_model")
    check_rate(wing, rate, acceleration)
    rm = rate_matrices(wing, slope_reference=slope_reference)
    n_dof = rm.mass.shape[0]
    if modes is not None:
        modes = integer(modes, "modes", "build_model", low=1, high=n_dof, allowed=(
            f"it must be None (full order) or an integer in [1, {n_dof}]: the wing has {wing.total_elements} "
            f"element(s), {n_dof} degrees of freedom (3 per element); use fewer modes or more elements"))
    structure = StructuralMatrices(mesh=rm.mesh, mass=rm.mass, stiffness=rm.stiffness,
                                   bending_stiffness=rm.bending_stiffness, torsion_stiffness=rm.torsion_stiffness)
    vacuum = modal_analysis(structure, n_dof if modes is None else int(modes))
    basis = None
    if modes is not None:
        basis = vacuum.shapes[:, :modes]
        rm = rm.project(basis)
    return AeroelasticModel(wing=wing, mass=rm.mass, damping=rm.damping(rate),
                            stiffness=rm.stiffness_at(rate, acceleration), aero=rm.aero, basis=basis,
                            vacuum=vacuum, rate_matrices=rm, rate=float(rate), acceleration=float(acceleration))
