"""Theodorsen's function and the strip-theory aerodynamic matrices (docs/model.md section 4).

References: tabulated C(k) = F + iG (Theodorsen 1935; Bisplinghoff, Ashley & Halfman
table 5-1), the limits C(0) = 1 and C(inf) = 1/2, a second closed form through
modified Bessel functions, C(k) = K1(ik) / (K0(ik) + K1(ik)), and the per-span load
formulas of docs/model.md section 4 integrated in closed form for fields that the elements
represent exactly.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.special import kv

import aerostate
from aerostate.aero import aero_matrices, theodorsen
from aerostate.structure import mesh

TABLE = [(0.1, 0.8319 - 0.1723j), (0.4, 0.6250 - 0.1650j), (1.0, 0.5394 - 0.1003j), (2.0, 0.5130 - 0.0577j)]


@pytest.mark.parametrize("k,ref", TABLE)
def test_published_values(k, ref):
    c = complex(theodorsen(k))
    assert abs(c.real - ref.real) < 1e-3 and abs(c.imag - ref.imag) < 1e-3


def test_vectorised_table():
    k = np.array([t[0] for t in TABLE])
    ref = np.array([t[1] for t in TABLE])
    c = theodorsen(k)
    assert c.shape == k.shape and np.iscomplexobj(c)
    assert np.max(np.abs(c - ref)) < 1e-3
    grid = theodorsen(k.reshape(2, 2))
    assert grid.shape == (2, 2)
    np.testing.assert_array_equal(grid.ravel(), c)
    assert theodorsen(0.5).shape == ()


def test_limits():
    assert complex(theodorsen(0.0)) == 1.0
    c = complex(theodorsen(1e4))
    assert abs(c - 0.5) < 1e-3
    # asymptotically C ~ 1/2 - i/(8k)
    assert c.imag == pytest.approx(-1 / (8e4), rel=1e-2)
    small = complex(theodorsen(1e-6))
    assert abs(small - 1.0) < 1e-4


def test_modified_bessel_form():
    k = np.geomspace(1e-3, 50, 200)
    ref = kv(1, 1j * k) / (kv(0, 1j * k) + kv(1, 1j * k))
    np.testing.assert_allclose(theodorsen(k), ref, rtol=1e-10, atol=1e-12)


def test_shape_of_the_curve():
    k = np.geomspace(1e-3, 1e3, 400)
    c = theodorsen(k)
    assert np.all(np.diff(c.real) < 0)  # F decreases monotonically from 1 to 1/2
    assert np.all((c.real > 0.5) & (c.real < 1.0))
    assert np.all(c.imag < 0)  # lift lags the motion


# --------------------------------------------------------------------------------------
# Strip-theory matrices against the load formulas of docs/model.md section 4
# --------------------------------------------------------------------------------------

def _fields(m):
    """Nodal vectors of h = X^2 (with slope) and alpha = X / L, exact on the elements."""
    X = m.node_x[1:]
    L = m.node_x[-1]
    uh, ua = np.zeros(m.n_dof), np.zeros(m.n_dof)
    uh[0::3], uh[1::3] = X**2, 2 * X
    ua[2::3] = X / L
    return uh, ua, L


@pytest.mark.parametrize("ea", [0.33, 0.5, 0.2])
def test_aero_matrices_closed_forms(ea):
    """Per unit span (h down, alpha nose up), Q = int N' [-L, M_ea] dX with

    L = pi rho b^2 (hdd + V ad - b a add) + 2 pi rho V b C (hd + V alpha + b (1/2 - a) ad)
    M = pi rho b^2 (b a hdd - V b (1/2 - a) ad - b^2 (1/8 + a^2) add)
        + 2 pi rho V b^2 (a + 1/2) C (hd + V alpha + b (1/2 - a) ad)

    and Q = rho (-M_nc qdd - V B_nc qd + C (V D qd + V^2 K q)).
    Integrals: int h h = L^5/5, int h alpha = L^3/4, int alpha alpha = L/3.
    """
    s = aerostate.goland().sections[0].with_elastic_axis(ea)
    wing = aerostate.Wing(sections=(s,))
    m = mesh(wing.with_elements(5))
    A = aero_matrices(m)
    uh, ua, L = _fields(m)
    b, a = s.semichord, s.theodorsen_a
    Ihh, Iha, Iaa = L**5 / 5, L**3 / 4, L / 3
    pi = np.pi
    # apparent mass
    assert uh @ A.noncirc_mass @ uh == pytest.approx(pi * b**2 * Ihh, rel=1e-12)
    assert uh @ A.noncirc_mass @ ua == pytest.approx(-pi * b**3 * a * Iha, rel=1e-12)
    assert ua @ A.noncirc_mass @ uh == pytest.approx(-pi * b**3 * a * Iha, rel=1e-12)
    assert ua @ A.noncirc_mass @ ua == pytest.approx(pi * b**4 * (1 / 8 + a**2) * Iaa, rel=1e-12)
    # apparent damping: only alphadot terms
    assert abs(uh @ A.noncirc_damping @ uh) < 1e-12 * Ihh
    assert uh @ A.noncirc_damping @ ua == pytest.approx(pi * b**2 * Iha, rel=1e-12)
    assert abs(ua @ A.noncirc_damping @ uh) < 1e-12 * Ihh
    assert ua @ A.noncirc_damping @ ua == pytest.approx(pi * b**3 * (0.5 - a) * Iaa, rel=1e-12)
    # circulatory (one chord -> one group)
    assert A.semichords.size == 1 and A.semichords[0] == pytest.approx(b)
    D, K = A.circ_damping[0], A.circ_stiffness[0]
    assert uh @ D @ uh == pytest.approx(-2 * pi * b * Ihh, rel=1e-12)
    assert uh @ D @ ua == pytest.approx(-2 * pi * b**2 * (0.5 - a) * Iha, rel=1e-12)
    assert ua @ D @ uh == pytest.approx(2 * pi * b**2 * (a + 0.5) * Iha, rel=1e-12, abs=1e-12 * Iha)
    assert ua @ D @ ua == pytest.approx(2 * pi * b**3 * (a + 0.5) * (0.5 - a) * Iaa, rel=1e-12,
                                        abs=1e-12 * Iaa)
    assert abs(uh @ K @ uh) < 1e-12 * Ihh and abs(ua @ K @ uh) < 1e-12 * Ihh
    assert uh @ K @ ua == pytest.approx(-2 * pi * b * Iha, rel=1e-12)
    assert ua @ K @ ua == pytest.approx(2 * pi * b**2 * (a + 0.5) * Iaa, rel=1e-12, abs=1e-12 * Iaa)
    # quasi-steady stiffness per dynamic pressure: lift 2 pi c alpha, moment arm d = x_ea - c/4
    A0 = A.quasi_steady_stiffness
    d = (ea - 0.25) * s.chord
    assert uh @ A0 @ ua == pytest.approx(-2 * pi * s.chord * Iha, rel=1e-12)
    assert ua @ A0 @ ua == pytest.approx(2 * pi * s.chord * d * Iaa, rel=1e-12, abs=1e-12 * Iaa)


def test_aero_matrices_two_halves_equal_one_section(goland_halves):
    a1 = aero_matrices(mesh(aerostate.goland(20)))
    a2 = aero_matrices(mesh(goland_halves))
    for name in ("noncirc_mass", "noncirc_damping", "circ_damping", "circ_stiffness"):
        x1, x2 = getattr(a1, name), getattr(a2, name)
        np.testing.assert_allclose(x2, x1, rtol=1e-9, atol=1e-9 * np.abs(x1).max(), err_msg=name)
