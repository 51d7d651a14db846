"""Finite elements: mesh, shape functions, element matrices, assembly.

Euler-Bernoulli bending with cubic Hermite shape functions and uncoupled St-Venant
torsion with linear shape functions (docs/model.md section 2). Three degrees of freedom
per node, ``[h, h' = dh/dX, alpha]``, plunge ``h`` positive down, pitch ``alpha``
positive nose up. The root node is clamped (its three DOF removed), so global DOF
``3*(j-1) + c`` belongs to node ``j >= 1`` and component ``c``.

The nodal plunge DOF lives on one common reference axis (the root section's elastic
axis). Each element is built on its own elastic axis and joined to the reference by
the *nodal* rigid link ``[h, h', alpha]_ea = [h_ref + d alpha, h'_ref, alpha]`` at
both nodes, ``d = x_ea - x_ref``, i.e. ``K_ref = T' K_ea T`` (likewise every other
element matrix).

Element integrals use 4-point Gauss-Legendre quadrature, exact for the polynomial
degrees that occur (at most 6 in the mass matrix).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numpy.typing import NDArray

from ..checks import dense_memory
from ..wing import Wing

__all__ = ["DOF_PER_NODE", "GAUSS_W", "GAUSS_XI", "Mesh", "StructuralMatrices", "assemble", "assemble_vector", "integrate",
           "mesh", "section_energy", "shape_functions", "structural_matrices", "to_reference"]

DOF_PER_NODE = 3
_GAUSS_X, _GAUSS_W = np.polynomial.legendre.leggauss(4)
#: Gauss points and weights on [0, 1].
GAUSS_XI = 0.5 * (_GAUSS_X + 1.0)
GAUSS_W = 0.5 * _GAUSS_W


@dataclass(frozen=True)
class Mesh:
    """Element-wise data of a discretised wing (all arrays have one entry per element).

    Attributes
    ----------
    node_x : ndarray
        Spanwise node positions from the root (m), ``n_elements + 1`` entries.
    length : ndarray
        Element lengths (m).
    section : ndarray of int
        Index of the wing section each element belongs to.
    mass, static_moment, pitch_inertia, EI, GJ : ndarray
        Section data per element, about the element's own elastic axis.
    semichord, theodorsen_a : ndarray
        Aerodynamic section data ``b`` and ``a``.
    offset : ndarray
        Rigid-link offset ``d = x_ea - x_ref`` (m), positive aft.
    """

    node_x: NDArray[np.float64]
    length: NDArray[np.float64]
    section: NDArray[np.int64]
    mass: NDArray[np.float64]
    static_moment: NDArray[np.float64]
    pitch_inertia: NDArray[np.float64]
    EI: NDArray[np.float64]
    GJ: NDArray[np.float64]
    semichord: NDArray[np.float64]
    theodorsen_a: NDArray[np.float64]
    offset: NDArray[np.float64]
    telescoping: NDArray[np.bool_]

    @property
    def n_elements(self) -> int:
        return int(self.length.size)

    @property
    def n_dof(self) -> int:
        """Number of free DOF (root clamped)."""
        return DOF_PER_NODE * self.n_elements

    @cached_property
    def element_dofs(self) -> NDArray[np.int64]:
        """Global (free) DOF index of each element DOF, ``-1`` for clamped ones; shape (ne, 6)."""
        e = np.arange(self.n_elements)[:, None]
        local = np.arange(2 * DOF_PER_NODE)[None, :]
        return DOF_PER_NODE * e + local - DOF_PER_NODE

    @cached_property
    def scatter(self) -> tuple[NDArray[np.bool_], NDArray[np.int64]]:
        """Mask of free (row, col) element entries (ne, 6, 6) and their flat global indices."""
        d = self.element_dofs
        rows = np.broadcast_to(d[:, :, None], (d.shape[0], 6, 6))
        cols = np.broadcast_to(d[:, None, :], (d.shape[0], 6, 6))
        mask = (rows >= 0) & (cols >= 0)
        return mask, (rows * self.n_dof + cols)[mask]

    @cached_property
    def link(self) -> NDArray[np.float64]:
        """Nodal rigid-link matrices ``T`` (ne, 6, 6): element-EA DOF = ``T`` @ reference DOF."""
        T = np.tile(np.eye(2 * DOF_PER_NODE), (self.n_elements, 1, 1))
        T[:, 0, 2] = self.offset
        T[:, 3, 5] = self.offset
        return T


def mesh(wing: Wing) -> Mesh:
    """Discretise a wing into equal elements per section.

    Examples
    --------
    >>> from aerostate import goland
    >>> m = mesh(goland(elements=4))
    >>> m.node_x.round(3).tolist()
    [0.0, 1.524, 3.048, 4.572, 6.096]
    """
    dense_memory(DOF_PER_NODE * wing.total_elements, "elements", wing.total_elements, "mesh")
    x_ref = wing.sections[0].elastic_axis * wing.sections[0].chord
    cols: dict[str, list[float]] = {k: [] for k in (
        "length", "section", "mass", "static_moment", "pitch_inertia", "EI", "GJ",
        "semichord", "theodorsen_a", "offset", "telescoping")}
    for i, s in enumerate(wing.sections):
        n = s.elements
        cols["length"] += [s.length / n] * n
        cols["section"] += [i] * n
        cols["mass"] += [s.mass] * n
        cols["static_moment"] += [s.static_moment] * n
        cols["pitch_inertia"] += [s.pitch_inertia] * n
        cols["EI"] += [s.EI] * n
        cols["GJ"] += [s.GJ] * n
        cols["semichord"] += [s.semichord] * n
        cols["theodorsen_a"] += [s.theodorsen_a] * n
        cols["offset"] += [s.elastic_axis * s.chord - x_ref] * n
        cols["telescoping"] += [s.telescoping] * n
    length = np.asarray(cols["length"])
    arrays = {k: np.asarray(v, dtype=float) for k, v in cols.items()}
    arrays["section"] = np.asarray(cols["section"], dtype=np.int64)
    arrays["telescoping"] = np.asarray(cols["telescoping"], dtype=bool)
    node_x = np.concatenate([[0.0], np.cumsum(length)])
    return Mesh(node_x=node_x, **arrays)


def shape_functions(xi: NDArray[np.float64], length: NDArray[np.float64]) -> dict[str, NDArray[np.float64]]:
    """Element shape functions and their derivatives at local points ``xi`` in [0, 1].

    Parameters
    ----------
    xi : ndarray, shape (nq,)
        Local coordinate ``xi = (X - X_start)/l``.
    length : ndarray, shape (ne,)
        Element lengths ``l`` (m).

    Returns
    -------
    dict of ndarray, each of shape (ne, nq, 6)
        ``h``, ``h_X``, ``h_XX`` (plunge row ``N_h`` and its spanwise derivatives),
        ``a``, ``a_X`` (pitch row ``N_alpha``), ``h_xi``, ``a_xi`` (derivatives with
        respect to ``xi`` at fixed ``l``) and ``h_l`` (``dN_h/dl`` at fixed ``xi``; the
        pitch row does not depend on ``l``).
    """
    xi = np.asarray(xi, dtype=float)
    l = np.asarray(length)
    l = l if np.iscomplexobj(l) else l.astype(float)  # complex lengths: complex-step derivatives
    ne, nq = l.shape[0], xi.size
    x = xi
    dtype = np.result_type(l.dtype, np.float64)
    L = l[:, None]
    out = {k: np.zeros((ne, nq, 6), dtype=dtype) for k in ("h", "h_X", "h_XX", "h_xi", "h_l", "a", "a_X", "a_xi")}
    H = (1 - 3 * x**2 + 2 * x**3, x - 2 * x**2 + x**3, 3 * x**2 - 2 * x**3, -(x**2) + x**3)
    dH = (-6 * x + 6 * x**2, 1 - 4 * x + 3 * x**2, 6 * x - 6 * x**2, -2 * x + 3 * x**2)
    sH = (-6 + 12 * x, -4 + 6 * x, 6 - 12 * x, -2 + 6 * x)
    for col, (Hk, dk, sk, slope) in enumerate(zip(H, dH, sH, (False, True, False, True))):
        c = (0, 1, 3, 4)[col]
        if slope:  # slope columns scale with the element length
            out["h"][:, :, c] = L * Hk
            out["h_xi"][:, :, c] = L * dk
            out["h_X"][:, :, c] = dk
            out["h_XX"][:, :, c] = sk / L
            out["h_l"][:, :, c] = Hk
        else:
            out["h"][:, :, c] = Hk
            out["h_xi"][:, :, c] = dk
            out["h_X"][:, :, c] = dk / L
            out["h_XX"][:, :, c] = sk / L**2
    out["a"][:, :, 2] = 1 - x
    out["a"][:, :, 5] = x
    out["a_xi"][:, :, 2] = -1.0
    out["a_xi"][:, :, 5] = 1.0
    out["a_X"][:, :, 2] = -1.0 / L
    out["a_X"][:, :, 5] = 1.0 / L
    return out


def integrate(f: NDArray[np.float64], g: NDArray[np.float64], weight: NDArray[np.float64],
              length: NDArray[np.float64]) -> NDArray[np.float64]:
    """``int_element weight * f' g dX`` by Gauss quadrature; f, g (ne, nq, 6), weight (ne, nq) -> (ne, 6, 6)."""
    w = weight * GAUSS_W[None, :] * np.asarray(length)[:, None]
    return np.swapaxes(f * w[:, :, None], 1, 2) @ g


def to_reference(mesh_: Mesh, element_matrices: NDArray) -> NDArray:
    """Apply the nodal rigid link: ``T' A T`` for each element matrix."""
    T = mesh_.link
    return np.swapaxes(T, 1, 2) @ element_matrices @ T


def assemble(mesh_: Mesh, element_matrices: NDArray) -> NDArray:
    """Scatter element matrices (ne, 6, 6) into the global matrix of free DOF (vectorised)."""
    n = mesh_.n_dof
    mask, flat = mesh_.scatter
    vals = element_matrices[mask]
    if np.iscomplexobj(vals):
        out = (np.bincount(flat, weights=vals.real, minlength=n * n)
               + 1j * np.bincount(flat, weights=vals.imag, minlength=n * n))
    else:
        out = np.bincount(flat, weights=vals, minlength=n * n)
    return out.reshape(n, n)


def assemble_vector(mesh_: Mesh, element_vectors: NDArray) -> NDArray:
    """Scatter element load vectors (ne, 6) into the global vector of free DOF."""
    dofs = mesh_.element_dofs
    keep = dofs >= 0
    return np.bincount(dofs[keep], weights=element_vectors[keep], minlength=mesh_.n_dof)


@dataclass(frozen=True)
class StructuralMatrices:
    """Global structural matrices on the free DOF (reference axis), SI units.

    Attributes
    ----------
    mass, stiffness : ndarray, shape (n, n)
        Consistent mass ``M`` and elastic stiffness ``K_s``.
    """

    mesh: Mesh
    mass: NDArray[np.float64]
    stiffness: NDArray[np.float64]
    bending_stiffness: NDArray[np.float64]
    torsion_stiffness: NDArray[np.float64]


def section_energy(mesh_: Mesh, left: dict[str, NDArray], right: dict[str, NDArray],
                   length: NDArray | None = None) -> NDArray:
    """``int (m L_h'R_h + S (L_h'R_a + L_a'R_h) + I_a L_a'R_a) dX`` per element (element-EA frame).

    The section kinetic-energy weight of docs/model.md section 1 between left rows ``L`` and right
    rows ``R`` (dicts with ``"h"``, ``"a"``); with both the shape rows it is the consistent mass,
    with material-rate rows the morphing couplings. ``length`` may be complex (complex step).
    """
    l = mesh_.length if length is None else length
    ones = np.ones((mesh_.n_elements, GAUSS_XI.size))
    out = integrate(left["h"], right["h"], mesh_.mass[:, None] * ones, l)
    out = out + integrate(left["h"], right["a"], mesh_.static_moment[:, None] * ones, l)
    out = out + integrate(left["a"], right["h"], mesh_.static_moment[:, None] * ones, l)
    return out + integrate(left["a"], right["a"], mesh_.pitch_inertia[:, None] * ones, l)


def element_mass(mesh_: Mesh, N: dict[str, NDArray]) -> NDArray:
    """Consistent element mass in the element-EA frame: ``int m Nh'Nh + S(Nh'Na + Na'Nh) + I_a Na'Na``."""
    return section_energy(mesh_, N, N)


def element_stiffness(mesh_: Mesh, N: dict[str, NDArray]) -> tuple[NDArray, NDArray]:
    """Element elastic stiffness parts ``int EI Nh''Nh''`` and ``int GJ Na'Na'`` (element-EA frame)."""
    ones = np.ones((mesh_.n_elements, GAUSS_XI.size))
    l = mesh_.length
    return (integrate(N["h_XX"], N["h_XX"], mesh_.EI[:, None] * ones, l),
            integrate(N["a_X"], N["a_X"], mesh_.GJ[:, None] * ones, l))


def structural_matrices(wing_or_mesh: Wing | Mesh) -> StructuralMatrices:
    """Assemble the fixed-span mass and stiffness matrices.

    Examples
    --------
    >>> from aerostate import goland
    >>> s = structural_matrices(goland(elements=4))
    >>> s.mass.shape
    (12, 12)
    >>> bool(np.allclose(s.mass, s.mass.T))
    True
    """
    m = wing_or_mesh if isinstance(wing_or_mesh, Mesh) else mesh(wing_or_mesh)
    N = shape_functions(GAUSS_XI, m.length)
    M = assemble(m, to_reference(m, element_mass(m, N)))
    Kb, Kt = (assemble(m, to_reference(m, Ke)) for Ke in element_stiffness(m, N))
    Kb, Kt = 0.5 * (Kb + Kb.T), 0.5 * (Kt + Kt.T)
    return StructuralMatrices(mesh=m, mass=0.5 * (M + M.T), stiffness=Kb + Kt, bending_stiffness=Kb,
                              torsion_stiffness=Kt)
