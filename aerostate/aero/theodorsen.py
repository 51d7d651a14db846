"""Theodorsen unsteady strip theory (docs/model.md section 4).

Per unit span, plunge ``h`` down, pitch ``alpha`` nose up, about the elastic axis::

    L = pi rho b^2 (hddot + V alphadot - b a alphaddot)
        + 2 pi rho V b C(k) (hdot + V alpha + b (1/2 - a) alphadot)
    M = pi rho b^2 (b a hddot - V b (1/2 - a) alphadot - b^2 (1/8 + a^2) alphaddot)
        + 2 pi rho V b^2 (a + 1/2) C(k) (hdot + V alpha + b (1/2 - a) alphadot)

By virtual work the generalised force on the DOF is ``Q = int N' [-L, M] dX``. With
the rho- and V-free matrices assembled here it reads, for motion ``q``::

    Q = rho * ( -M_nc qddot - V B_nc qdot + sum_g C(k_g) (V D_g qdot + V^2 K_g q) )

where the circulatory part is split into groups ``g`` of elements with equal semi-
chord ``b_g`` (each with its own reduced frequency ``k_g = omega b_g / V``). The
circulatory load of a strip is rank one: a lift/moment distribution vector times the
three-quarter-chord downwash ``hdot + V alpha + b (1/2 - a) alphadot``; the later
rational-function approximation fits the scalar ``C(k)`` for this reason.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.special import hankel2

from ..structure.fe import GAUSS_XI, Mesh, assemble, integrate, shape_functions, to_reference

__all__ = ["theodorsen", "AeroMatrices", "aero_matrices"]


def theodorsen(k: ArrayLike) -> NDArray[np.complex128]:
    """Theodorsen's function ``C(k) = H1(k) / (H1(k) + i H0(k))``, exact.

    ``H_n`` are Hankel functions of the second kind. Vectorised over ``k``; ``k = 0``
    gives the quasi-steady limit 1.

    Parameters
    ----------
    k : array_like
        Reduced frequency ``omega b / V`` (>= 0).

    Examples
    --------
    >>> complex(np.round(theodorsen(0.1), 4))
    (0.8319-0.1723j)
    """
    k = np.asarray(k, dtype=float)
    out = np.ones(k.shape, dtype=complex)
    pos = k > 0
    kp = k[pos]
    h1 = hankel2(1, kp)
    h0 = hankel2(0, kp)
    out[pos] = h1 / (h1 + 1j * h0)
    return out


@dataclass(frozen=True)
class AeroMatrices:
    """Density- and speed-free strip-theory matrices on the free DOF.

    ``Q = rho (-noncirc_mass qddot - V noncirc_damping qdot - V r rate_noncirc q
    + sum_g C(omega b_g / V) (V circ_damping[g] qdot + V^2 circ_stiffness[g] q
    + V r rate_circ[g] q))`` with ``r`` the morphing rate (m/s): the rate terms come
    from the Eulerian rate ``N qdot + E q`` of the moving mesh in the downwash.

    Attributes
    ----------
    noncirc_mass : ndarray (n, n)
        Apparent mass ``M_nc`` (units m^2 times the DOF units).
    noncirc_damping : ndarray (n, n)
        ``B_nc``.
    semichords : ndarray (G,)
        Semi-chord of each circulatory group (m).
    circ_damping, circ_stiffness : ndarray (G, n, n)
        ``D_g`` and ``K_g``.
    rate_noncirc : ndarray (n, n)
        ``B_E`` per unit morphing rate (zero for a fixed-span wing).
    rate_circ : ndarray (G, n, n)
        ``D_E,g`` per unit morphing rate.
    rate_mass, rate2_mass : ndarray (n, n) or None
        ``M_E1 = int N' A_m E1 dX`` and ``M_E2 = int N' A_m E2 dX``: the apparent mass ``A_m``
        against the Eulerian rate rows ``E1`` and the second Eulerian rate rows ``E2`` (per unit
        rate squared), so that the full Eulerian acceleration ``N qdd + 2 r E1 qd + (a E1 + r^2
        E2) q`` gives the apparent-mass force ``-rho (M_nc qdd + 2 r M_E1 qd + (a M_E1 + r^2 M_E2)
        q)`` (optional term ``eulerian_apparent_mass``, docs/time-varying.md section 7). None for
        a fixed-span wing or when not assembled.
    lag_convection : ndarray (n, n) or None
        ``H_E = int N' m E1 dX`` with the section mass operator ``m`` (the kinetic-energy form
        of docs/model.md section 1): ``M^-1 H_E`` is the mass-weighted projection of the
        Eulerian rate on the coordinates, which convects the lag states with the air station
        (optional term ``convected_lags``, docs/time-varying.md section 7). None when not assembled.
    """

    noncirc_mass: NDArray[np.float64]
    noncirc_damping: NDArray[np.float64]
    semichords: NDArray[np.float64]
    circ_damping: NDArray[np.float64]
    circ_stiffness: NDArray[np.float64]
    rate_noncirc: NDArray[np.float64]
    rate_circ: NDArray[np.float64]
    rate_mass: NDArray[np.float64] | None = None
    rate2_mass: NDArray[np.float64] | None = None
    lag_convection: NDArray[np.float64] | None = None

    def project(self, basis: NDArray[np.float64]) -> "AeroMatrices":
        """Ritz projection ``basis' A basis`` of every matrix."""
        def pr(A: NDArray | None) -> NDArray | None:
            return None if A is None else basis.T @ A @ basis

        return AeroMatrices(pr(self.noncirc_mass), pr(self.noncirc_damping), self.semichords,
                            pr(self.circ_damping), pr(self.circ_stiffness), pr(self.rate_noncirc),
                            pr(self.rate_circ), pr(self.rate_mass), pr(self.rate2_mass), pr(self.lag_convection))

    def optional(self, name: str) -> NDArray[np.float64]:
        """An optional matrix (``rate_mass``, ``rate2_mass``, ``lag_convection``), zeros when absent."""
        A = getattr(self, name)
        return np.zeros_like(self.noncirc_mass) if A is None else A

    @property
    def quasi_steady_stiffness(self) -> NDArray[np.float64]:
        """``A_0``: generalised force per dynamic pressure at ``k -> 0``, ``Q = q_dyn A_0 q``."""
        return 2.0 * self.circ_stiffness.sum(axis=0)


def _strip_matrix(N: dict, rows: tuple[tuple, tuple], l, right: dict | None = None) -> NDArray:
    """``int N_w' A R_w dX`` for a 2x2 per-element coefficient matrix A (entries (ne,) or scalar).

    ``R_w`` are the right-hand shape rows (default ``N_w`` itself; the Eulerian rate
    rows ``E_w`` for the morphing terms).
    """
    left = (N["h"], N["a"])
    rgt = left if right is None else (right["h"], right["a"])
    nq = GAUSS_XI.size
    out = 0.0
    for i in range(2):
        for j in range(2):
            c = np.broadcast_to(np.asarray(rows[i][j], dtype=float), l.shape)
            if np.any(c != 0):
                out = out + integrate(left[i], rgt[j], np.repeat(c[:, None], nq, axis=1), l)
    return out


def aero_matrices(m: Mesh, eulerian: dict | None = None, eulerian2: dict | None = None) -> AeroMatrices:
    """Assemble the strip-theory matrices of a mesh (element-EA frame, then rigid link).

    Parameters
    ----------
    m : Mesh
    eulerian : dict, optional
        Eulerian rate rows ``E_h``, ``E_a`` per unit morphing rate at the Gauss points
        (keys ``"h"``, ``"a"``, arrays (ne, nq, 6)); when given, the rate terms
        ``rate_noncirc`` and ``rate_circ`` are assembled (docs/model.md section 4), and
        ``rate_mass`` (the apparent mass against ``E1``).
    eulerian2 : dict, optional
        Second Eulerian rate rows ``E2`` (same layout, per unit rate squared): when given,
        ``rate2_mass`` is assembled too (docs/time-varying.md section 7).

    Examples
    --------
    >>> from aerostate import goland
    >>> from aerostate.structure import mesh
    >>> A = aero_matrices(mesh(goland(elements=4)))
    >>> A.circ_stiffness.shape
    (1, 12, 12)
    """
    N = shape_functions(GAUSS_XI, m.length)
    b, a, l = m.semichord, m.theodorsen_a, m.length
    zero = np.zeros_like(b)
    pib2 = np.pi * b**2
    # apparent mass: f = -rho M_nc wddot, rows [-L, M]
    Am_rows = ((pib2, -pib2 * b * a), (-pib2 * b * a, pib2 * b**2 * (1 / 8 + a**2)))
    Mnc = _strip_matrix(N, Am_rows, l)
    Bnc_rows = ((zero, pib2), (zero, pib2 * b * (0.5 - a)))
    Bnc = _strip_matrix(N, Bnc_rows, l)
    # circulatory: distribution c = 2 pi b [-1, b (a + 1/2)], downwash rows r_d = [1, b(1/2-a)], r_s = [0, 1]
    c_h, c_a = -2 * np.pi * b, 2 * np.pi * b**2 * (a + 0.5)
    r_d = (np.ones_like(b), b * (0.5 - a))
    D_rows = ((c_h * r_d[0], c_h * r_d[1]), (c_a * r_d[0], c_a * r_d[1]))
    D_el = _strip_matrix(N, D_rows, l)
    K_el = _strip_matrix(N, ((zero, c_h), (zero, c_a)), l)
    groups = np.unique(b)
    n = m.n_dof

    def grouped(el: NDArray) -> NDArray:
        out = []
        for bg in groups:
            sel = (b == bg)[:, None, None]
            out.append(assemble(m, to_reference(m, np.where(sel, el, 0.0))))
        return np.asarray(out)

    Mg = assemble(m, to_reference(m, Mnc))
    rate_noncirc = np.zeros((n, n))
    rate_circ = np.zeros((groups.size, n, n))
    rate_mass = rate2_mass = None
    if eulerian is not None:
        rate_noncirc = assemble(m, to_reference(m, _strip_matrix(N, Bnc_rows, l, eulerian)))
        rate_circ = grouped(_strip_matrix(N, D_rows, l, eulerian))
        rate_mass = assemble(m, to_reference(m, _strip_matrix(N, Am_rows, l, eulerian)))
    if eulerian2 is not None:
        rate2_mass = assemble(m, to_reference(m, _strip_matrix(N, Am_rows, l, eulerian2)))
    return AeroMatrices(
        noncirc_mass=0.5 * (Mg + Mg.T),
        noncirc_damping=assemble(m, to_reference(m, Bnc)),
        semichords=groups,
        circ_damping=grouped(D_el),
        circ_stiffness=grouped(K_el),
        rate_noncirc=rate_noncirc,
        rate_circ=rate_circ,
        rate_mass=rate_mass,
        rate2_mass=rate2_mass,
    )
