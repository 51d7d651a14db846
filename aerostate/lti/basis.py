"""The fixed Ritz basis of in-vacuo modes shared by every span and rate of a wing family.

What enters: a reference :class:`~aerostate.wing.Wing` (and optionally the family
``span -> Wing`` and spans to draw modes from). What leaves: a :class:`ModalBasis` in
shape coordinates and the frozen-time :class:`~aerostate.model.AeroelasticModel` of any
wing of the family projected on it (:func:`model_on_basis`), so that a reduced state keeps
one meaning across spans (docs/model.md section 6, docs/statespace.md section 3).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg
from numpy.typing import NDArray

from ..errors import InvalidParameterError
from ..model import DEFAULT_MODES, AeroelasticModel, check_rate, rate_matrices, tabulated_aero
from ..structure.fe import StructuralMatrices
from ..structure.modes import Modes, modal_analysis
from ..structure.morphing import structural_rates
from ..wing import Wing

__all__ = ["ModalBasis", "modal_basis", "model_on_basis"]


@dataclass(frozen=True)
class ModalBasis:
    """A fixed Ritz basis: in-vacuo modes of a reference wing, in shape coordinates.

    Reuse it for every span and rate of a family so a state keeps one meaning
    (``vectors`` act on the coordinates of ``rate_matrices(wing, slope_reference)``).
    """

    vectors: NDArray[np.float64]
    slope_reference: float | None
    frequencies: NDArray[np.float64]
    labels: tuple[str, ...]
    reference_span: float

    @property
    def size(self) -> int:
        return int(self.vectors.shape[1])


def modal_basis(wing: Wing, modes: int = DEFAULT_MODES, family=None, spans=None,
                per_span: int | None = None, matrices=None) -> ModalBasis:
    """A fixed Ritz basis of in-vacuo modes, in shape coordinates if the wing morphs.

    Parameters
    ----------
    wing : Wing
        The reference wing (its telescoping length sets the slope reference).
    modes : int
        Number of basis vectors.
    family : callable, optional
        ``span -> Wing``; with ``spans``, the basis is built from the lowest ``per_span``
        modes at each of those spans, mass-orthonormalised at the reference wing and
        truncated by SVD to ``modes`` vectors, then re-diagonalised on the reference wing.
        One such basis serves the whole span range: the modes of a single span do not
        (the stretched inboard section and the fixed outboard one cannot both keep their
        shape, and the short spring element turns any slope mismatch into a stiff kink:
        measured on ASAPP, modes of 6.858 m used at 6.111 m put the first frequency at
        73 rad/s instead of 48). Default ``per_span = ceil(modes / 2)``.

    Examples
    --------
    >>> import aerostate
    >>> from functools import partial
    >>> fam = partial(aerostate.asapp, outboard_ea=0.33, spring_gj=0.1)
    >>> b = modal_basis(fam(6.858), modes=8, family=fam, spans=(6.111, 6.858, 7.605))
    >>> b.size, round(b.slope_reference, 3)
    (8, 5.029)
    """
    ref = wing.sections[0].length if wing.morphing else None
    rm = matrices if matrices is not None else rate_matrices(wing, slope_reference=ref)
    n_dof = rm.mass.shape[0]
    modes = int(modes)
    if not 1 <= modes <= n_dof:
        raise InvalidParameterError("modes", modes, f"it must lie in [1, {n_dof}]", "modal_basis")
    if family is None or spans is None:
        st = StructuralMatrices(rm.mesh, rm.mass, rm.stiffness, rm.bending_stiffness, rm.torsion_stiffness)
        m = modal_analysis(st, modes)
        return ModalBasis(m.shapes, ref, m.frequencies, m.labels, wing.span)
    per = int(per_span or -(-modes // 2))
    vecs = []
    for L in spans:
        other = structural_rates(family(float(L)), slope_reference=ref)
        if other.mass.shape[0] != n_dof:
            raise InvalidParameterError("family", L, "every span must have the same element counts", "modal_basis")
        _, phi = scipy.linalg.eigh(other.stiffness, other.mass, subset_by_index=[0, per - 1])
        vecs.append(phi)
    V = np.hstack(vecs)
    chol = np.linalg.cholesky(rm.mass)
    U, S, _ = np.linalg.svd(chol.T @ V, full_matrices=False)
    keep = min(modes, U.shape[1])
    B = np.linalg.solve(chol.T, U[:, :keep])
    w2, Z = scipy.linalg.eigh(B.T @ rm.stiffness @ B, B.T @ rm.mass @ B)
    B = B @ Z
    labels = tuple(f"basis {i + 1}" for i in range(keep))
    return ModalBasis(B, ref, np.sqrt(np.maximum(w2, 0.0)), labels, wing.span)


def model_on_basis(wing: Wing, basis: ModalBasis, rate: float = 0.0, acceleration: float = 0.0,
                   matrices=None, aero: object = "strip") -> AeroelasticModel:
    """The frozen-time model of ``wing`` projected on a fixed basis (possibly from another span).

    ``matrices`` may pass the wing's ``rate_matrices`` (in the basis' coordinates) if already assembled;
    ``aero`` as in :func:`aerostate.model.build_model` (the doublet-lattice table of this span).
    """
    check_rate(wing, rate, acceleration)
    rm = matrices if matrices is not None else rate_matrices(
        wing, slope_reference=basis.slope_reference if wing.morphing else None)
    if rm.mass.shape[0] != basis.vectors.shape[0]:
        raise InvalidParameterError("basis", basis.vectors.shape, f"the basis must act on {rm.mass.shape[0]} DOF "
                                    "(same element counts as the wing)", "model_on_basis")
    red = rm.project(basis.vectors)
    vac = Modes(frequencies=basis.frequencies, shapes=basis.vectors, labels=basis.labels,
                bending_fraction=np.full(basis.size, np.nan), mesh=rm.mesh)
    gaf = tabulated_aero(wing, aero, basis.vectors, rm.mesh, basis.slope_reference if wing.morphing else None)
    return AeroelasticModel(wing=wing, mass=red.mass, damping=red.damping(rate),
                            stiffness=red.stiffness_at(rate, acceleration), aero=red.aero, basis=basis.vectors,
                            vacuum=vac, rate_matrices=red, rate=float(rate), acceleration=float(acceleration),
                            gaf=gaf)
