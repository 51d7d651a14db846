"""Finite-element structure and in-vacuo modes (docs/model.md sections 1, 2, 8).

Independent references used here:
* closed-form uniform-cantilever frequencies (bending beta_n L = 1.8751, 4.6941;
  torsion (2n-1) pi/2) for an uncoupled section (CG = EA);
* the published exact Goland frequencies 48.15 / 95.70 / 243.7 / 347.6 rad/s;
* an exact continuous transfer-matrix solution (conftest.exact_frequencies), itself
  checked against the published Goland numbers, for wings with moved elastic axes;
* textbook closed-form Hermite / linear element matrices assembled independently;
* closed-form energies of fields the elements represent exactly.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import aerostate
from aerostate import Section, Wing
from aerostate.errors import InvalidParameterError
from aerostate.structure import structural_matrices

BETA1, BETA2 = 1.87510407, 4.69409113  # cantilever bending eigenvalues beta_n L
GOLAND_MODES = (48.15, 95.70, 243.7, 347.6)  # rad/s, exact transfer-matrix solution


# --------------------------------------------------------------------------------------
# Uncoupled uniform cantilever: closed forms
# --------------------------------------------------------------------------------------

UNCOUPLED = dict(length=2.0, chord=0.4, mass=3.0, pitch_inertia=0.02, elastic_axis=0.4,
                 center_of_gravity=0.4, EI=500.0, GJ=40.0)


def _uncoupled_closed_forms(d=UNCOUPLED):
    L = d["length"]
    wb = math.sqrt(d["EI"] / (d["mass"] * L**4))
    wt = math.sqrt(d["GJ"] / (d["pitch_inertia"] * L**2))
    return {"1st bending": BETA1**2 * wb, "2nd bending": BETA2**2 * wb,
            "1st torsion": math.pi / 2 * wt, "2nd torsion": 3 * math.pi / 2 * wt}


def test_uncoupled_cantilever_closed_forms():
    wing = Wing(sections=(Section(elements=50, **UNCOUPLED),))
    m = aerostate.modes(wing, count=6)
    ref = _uncoupled_closed_forms()
    for label, w_ref in ref.items():
        assert label in m.labels, (label, m.labels)
        w = m.frequencies[m.labels.index(label)]
        assert w == pytest.approx(w_ref, rel=1e-3), label
    # ascending, interleaved as the closed forms predict: b1 < t1 < b2 < t2
    assert np.all(np.diff(m.frequencies) > 0)
    assert m.labels[:4] == ("1st bending", "1st torsion", "2nd bending", "2nd torsion")
    # uncoupled: bending modes have no twist, torsion modes no plunge
    h, a = m.nodal("h"), m.nodal("alpha")
    for j, lab in enumerate(m.labels[:4]):
        if "bending" in lab:
            assert np.max(np.abs(a[:, j])) < 1e-8 * np.max(np.abs(h[:, j]))
            assert m.bending_fraction[j] == pytest.approx(1.0, abs=1e-10)
        else:
            assert np.max(np.abs(h[:, j])) < 1e-8 * np.max(np.abs(a[:, j]))
            assert m.bending_fraction[j] == pytest.approx(0.0, abs=1e-10)


def test_torsion_converges_at_second_order():
    """Linear torsion elements: frequency error ~ n^-2 (and Hermite bending much faster)."""
    ref = _uncoupled_closed_forms()
    err_t, err_b = [], []
    for n in (10, 20, 40):
        m = aerostate.modes(Wing(sections=(Section(elements=n, **UNCOUPLED),)), count=6)
        err_t.append(m.frequencies[m.labels.index("2nd torsion")] / ref["2nd torsion"] - 1)
        err_b.append(m.frequencies[m.labels.index("2nd bending")] / ref["2nd bending"] - 1)
    assert all(e > 0 for e in err_t)  # consistent mass, conforming elements: upper bounds
    orders = [math.log2(err_t[i] / err_t[i + 1]) for i in range(2)]
    assert all(1.8 < p < 2.2 for p in orders), orders
    assert abs(err_b[0]) < 1e-4  # cubic Hermite bending, 10 elements


def test_patil_hale_frequencies():
    """Patil-Hodges-Cesnik HALE wing (EA = CG): 2.24 / 14.06 / 31.05 rad/s."""
    m = aerostate.modes(aerostate.patil_hale(), count=5)
    L, mass, I, EI, GJ = 16.0, 0.75, 0.1, 2.0e4, 1.0e4
    wb = math.sqrt(EI / (mass * L**4))
    ref = {"1st bending": BETA1**2 * wb, "2nd bending": BETA2**2 * wb,
           "1st torsion": math.pi / 2 * math.sqrt(GJ / (I * L**2))}
    assert ref["1st bending"] == pytest.approx(2.24, abs=0.005)
    assert ref["2nd bending"] == pytest.approx(14.06, abs=0.005)
    assert ref["1st torsion"] == pytest.approx(31.05, abs=0.005)
    assert m.labels[:3] == ("1st bending", "2nd bending", "1st torsion")
    for j, (label, w_ref) in enumerate(ref.items()):
        assert m.frequencies[j] == pytest.approx(w_ref, rel=2e-3), label


# --------------------------------------------------------------------------------------
# Goland coupled modes
# --------------------------------------------------------------------------------------

def test_exact_oracle_reproduces_published_goland(exact_modes):
    """The transfer-matrix oracle used below reproduces the published exact numbers."""
    ex = exact_modes(aerostate.goland(), 400.0)
    assert len(ex) == 4
    for w, ref, half_digit in zip(ex, GOLAND_MODES, (0.005, 0.005, 0.05, 0.05)):
        assert abs(w - ref) <= half_digit  # agrees to every published digit


def test_goland_coupled_modes_20_elements():
    m = aerostate.modes(aerostate.goland(20), count=4)
    for w, ref in zip(m.frequencies, GOLAND_MODES):
        assert w == pytest.approx(ref, rel=5e-3)
    assert m.labels[:2] == ("1st bending", "1st torsion")


def test_goland_modes_converge_to_exact(exact_modes):
    ex = np.array(exact_modes(aerostate.goland(), 400.0))
    errs = []
    for n in (10, 20, 40):
        f = aerostate.modes(aerostate.goland(n), count=4).frequencies
        errs.append(np.abs(f / ex - 1))
    assert np.all(errs[2] < 5e-4)
    # second order (linear torsion) on the torsion-dominated coupled modes
    for j in (1, 2, 3):
        p = math.log2(errs[1][j] / errs[2][j])
        assert 1.7 < p < 2.3, (j, p)


def test_mode1_twist_sign_follows_static_unbalance():
    """Sign of the S coupling (docs/model.md section 1: T' has + S hdot alphadot).

    Harmonic torsion equation: -GJ alpha'' - omega^2 I alpha = omega^2 S h. Below the
    first uncoupled torsion frequency (Goland mode 1: 48 < 87 rad/s) the operator on the
    left is positive definite with a positive Green's function, so in the 1st bending
    mode (h > 0 along the span) alpha has the sign of S everywhere: CG aft of the EA
    (S > 0) gives nose up with plunge down; CG ahead (S < 0) nose down.
    """
    g = aerostate.goland()
    fwd = Wing(sections=(dataclasses.replace(g.sections[0], center_of_gravity=0.23),))
    for wing, sign in ((g, +1.0), (fwd, -1.0)):
        m = aerostate.modes(wing, count=2)
        assert m.labels[0] == "1st bending"
        h, a = m.nodal("h")[1:, 0], m.nodal("alpha")[1:, 0]
        h_sign = np.sign(h[-1])
        assert np.all(np.sign(h) == h_sign)
        assert np.all(np.sign(a) * h_sign == sign), (wing.sections[0].center_of_gravity, a)


def test_cg_ahead_same_frequencies(exact_modes):
    """Frequencies depend on S^2 only: CG 0.1c ahead gives the Goland frequencies."""
    g = aerostate.goland()
    fwd = Wing(sections=(dataclasses.replace(g.sections[0], center_of_gravity=0.23),))
    f1 = aerostate.modes(g, 6).frequencies
    f2 = aerostate.modes(fwd, 6).frequencies
    np.testing.assert_allclose(f2, f1, rtol=1e-7)  # exact in theory; eigensolver round-off


# --------------------------------------------------------------------------------------
# Moving elastic axes and the nodal rigid link (docs/model.md section 2)
# --------------------------------------------------------------------------------------

def test_single_section_ea_move_changes_frequencies(exact_modes):
    g = aerostate.goland()
    moved = Wing(sections=(dataclasses.replace(g.sections[0].with_elastic_axis(0.13), elements=40),))
    ex = exact_modes(moved, 300.0)[:4]
    f = aerostate.modes(moved, 4).frequencies
    np.testing.assert_allclose(f, ex, rtol=2e-3)
    f0 = aerostate.modes(g, 4).frequencies
    assert np.all(np.abs(f / f0 - 1) > 0.05)  # 40.8 / 104.4 / 180.0 / 279.3 vs 48.2 / 95.7 / 244 / 348


@pytest.fixture(scope="module")
def outboard_ea_wing():
    """Inboard half of Goland (EA 0.33c), outboard half with its EA at 0.13c."""
    s = aerostate.goland().sections[0]
    inner = dataclasses.replace(s, length=3.048, elements=10)
    outer = dataclasses.replace(s.with_elastic_axis(0.13), length=3.048, elements=10)
    return Wing(sections=(inner, outer), name="outboard-ea")


def test_outboard_ea_matches_exact_rigid_rib(exact_modes, outboard_ea_wing):
    """Two sections with different EAs joined by a rigid rib: FE -> exact continuous.

    Guards the "EA changes nothing" bug of docs/model.md section 2 (pointwise map inside
    the element): the exact answer differs from Goland by 4 % in mode 1.
    """
    ex = np.array(exact_modes(outboard_ea_wing, 400.0)[:4])
    g = np.array(exact_modes(aerostate.goland(), 400.0)[:4])
    assert np.all(np.abs(ex / g - 1) > 0.02)
    errs = []
    for n in (10, 20, 40):
        w = Wing(sections=tuple(dataclasses.replace(s, elements=n) for s in outboard_ea_wing.sections))
        errs.append(np.abs(aerostate.modes(w, 4).frequencies / ex - 1))
    assert np.all(errs[0] < 6e-3)
    assert np.all(errs[1] < 1.5e-3)
    assert np.all(errs[2] < 4e-4)
    for j in (2, 3):
        p = math.log2(errs[1][j] / errs[2][j])
        assert 1.7 < p < 2.3, (j, p)


def test_two_identical_halves_equal_single_section(goland_halves):
    f1 = aerostate.modes(aerostate.goland(20), count=None)
    f2 = aerostate.modes(goland_halves, count=None)
    np.testing.assert_allclose(f2.frequencies, f1.frequencies, rtol=1e-9)
    s1, s2 = structural_matrices(aerostate.goland(20)), structural_matrices(goland_halves)
    np.testing.assert_allclose(s2.mass, s1.mass, rtol=1e-9, atol=1e-9 * np.abs(s1.mass).max())
    np.testing.assert_allclose(s2.stiffness, s1.stiffness, rtol=1e-9, atol=1e-9 * np.abs(s1.stiffness).max())
    np.testing.assert_allclose(s2.mesh.node_x, s1.mesh.node_x, rtol=1e-12, atol=1e-12)


# --------------------------------------------------------------------------------------
# Matrices: properties and an independent assembly
# --------------------------------------------------------------------------------------

def _independent_matrices(wing: Wing):
    """Textbook element matrices (closed forms), nodal rigid link T' A T, clamped root."""
    x_ref = wing.sections[0].elastic_axis * wing.sections[0].chord
    elems = []
    for s in wing.sections:
        elems += [(s, s.length / s.elements)] * s.elements
    n = 3 * len(elems)
    M, K = np.zeros((n, n)), np.zeros((n, n))
    for e, (s, l) in enumerate(elems):
        kb = s.EI / l**3 * np.array([[12, 6 * l, -12, 6 * l], [6 * l, 4 * l * l, -6 * l, 2 * l * l],
                                     [-12, -6 * l, 12, -6 * l], [6 * l, 2 * l * l, -6 * l, 4 * l * l]])
        mb = s.mass * l / 420 * np.array([[156, 22 * l, 54, -13 * l], [22 * l, 4 * l * l, 13 * l, -3 * l * l],
                                          [54, 13 * l, 156, -22 * l], [-13 * l, -3 * l * l, -22 * l, 4 * l * l]])
        kt = s.GJ / l * np.array([[1, -1], [-1, 1]])
        mt = s.pitch_inertia * l / 6 * np.array([[2, 1], [1, 2]])
        # int_0^1 N_h,i N_a,j dxi, N_a = [1 - xi, xi]
        cpl = s.static_moment * l * np.array([[7 / 20, 3 / 20], [l / 20, l / 30], [3 / 20, 7 / 20],
                                              [-l / 30, -l / 20]])
        ih, ia = [0, 1, 3, 4], [2, 5]
        Ke, Me = np.zeros((6, 6)), np.zeros((6, 6))
        Ke[np.ix_(ih, ih)] = kb
        Ke[np.ix_(ia, ia)] = kt
        Me[np.ix_(ih, ih)] = mb
        Me[np.ix_(ia, ia)] = mt
        Me[np.ix_(ih, ia)] = cpl
        Me[np.ix_(ia, ih)] = cpl.T
        d = s.elastic_axis * s.chord - x_ref
        T = np.eye(6)
        T[0, 2] = T[3, 5] = d
        Ke, Me = T.T @ Ke @ T, T.T @ Me @ T
        glob = np.arange(6) + 3 * e - 3  # free DOF index, < 0 for the clamped root node
        keep = glob >= 0
        K[np.ix_(glob[keep], glob[keep])] += Ke[np.ix_(keep, keep)]
        M[np.ix_(glob[keep], glob[keep])] += Me[np.ix_(keep, keep)]
    return M, K


@pytest.mark.parametrize("which", ["goland4", "three_sections"])
def test_matrices_match_independent_assembly(which):
    if which == "goland4":
        wing = aerostate.goland(4)
    else:
        s = aerostate.goland().sections[0]
        wing = Wing(sections=(
            dataclasses.replace(s, length=4.282, elements=3, telescoping=True),
            dataclasses.replace(s.with_elastic_axis(0.18), length=0.1, elements=1, GJ=0.1 * s.GJ),
            dataclasses.replace(s.with_elastic_axis(0.18), length=1.7288, elements=2, chord=1.5,
                                mass=30.0, EI=5e6)))
    st = structural_matrices(wing)
    M, K = _independent_matrices(wing)
    assert st.mesh.n_dof == 3 * wing.total_elements == M.shape[0]
    np.testing.assert_allclose(st.mass, M, rtol=1e-10, atol=1e-12 * np.abs(M).max())
    np.testing.assert_allclose(st.stiffness, K, rtol=1e-10, atol=1e-12 * np.abs(K).max())
    np.testing.assert_allclose(st.bending_stiffness + st.torsion_stiffness, st.stiffness,
                               rtol=1e-12, atol=1e-12 * np.abs(K).max())


@pytest.mark.parametrize("wing", [aerostate.goland(8), aerostate.patil_hale(6)], ids=["goland", "patil_hale"])
def test_matrix_definiteness(wing):
    st = structural_matrices(wing)
    for A in (st.mass, st.stiffness, st.bending_stiffness, st.torsion_stiffness):
        np.testing.assert_allclose(A, A.T, rtol=1e-13, atol=1e-13 * np.abs(A).max())
    assert np.linalg.eigvalsh(st.mass).min() > 0
    # clamped root: no rigid-body modes, K positive definite (in particular PSD)
    assert np.linalg.eigvalsh(st.stiffness).min() > 0
    for A in (st.bending_stiffness, st.torsion_stiffness):
        lam = np.linalg.eigvalsh(A)
        assert lam.min() >= -1e-10 * lam.max()


def test_energies_of_exactly_represented_fields():
    """u' M v and u' K u for fields the clamped elements reproduce exactly (h = X^2, alpha = X/L)."""
    g = aerostate.goland(5)
    s = g.sections[0]
    L, m, S, I, EI, GJ = s.length, s.mass, s.static_moment, s.pitch_inertia, s.EI, s.GJ
    st = structural_matrices(g)
    X = st.mesh.node_x[1:]
    n = st.mesh.n_dof
    uh, ua = np.zeros(n), np.zeros(n)
    uh[0::3], uh[1::3] = X**2, 2 * X     # h = X^2 (zero value and slope at the root)
    ua[2::3] = X / L                     # alpha = X / L
    M, K = st.mass, st.stiffness
    assert uh @ M @ uh == pytest.approx(m * L**5 / 5, rel=1e-12)
    assert uh @ M @ ua == pytest.approx(S * L**3 / 4, rel=1e-12)
    assert ua @ M @ ua == pytest.approx(I * L / 3, rel=1e-12)
    assert uh @ K @ uh == pytest.approx(4 * EI * L, rel=1e-12)
    assert ua @ K @ ua == pytest.approx(GJ / L, rel=1e-12)
    assert abs(uh @ K @ ua) < 1e-9 * EI  # bending and torsion stiffness uncoupled


def test_mesh():
    st = structural_matrices(aerostate.goland(4))
    np.testing.assert_allclose(st.mesh.node_x, [0.0, 1.524, 3.048, 4.572, 6.096], rtol=1e-12)
    assert st.mesh.n_dof == 12
    assert st.mass.shape == st.stiffness.shape == (12, 12)


# --------------------------------------------------------------------------------------
# Modes object
# --------------------------------------------------------------------------------------

def test_modes_normalisation_and_nodal():
    wing = aerostate.goland(10)
    st = structural_matrices(wing)
    m = aerostate.modes(wing, count=5)
    phi = m.shapes
    assert phi.shape == (30, 5)
    np.testing.assert_allclose(phi.T @ st.mass @ phi, np.eye(5), atol=1e-10)
    np.testing.assert_allclose(phi.T @ st.stiffness @ phi, np.diag(m.frequencies**2), rtol=1e-9,
                               atol=1e-9 * m.frequencies[-1] ** 2)
    np.testing.assert_allclose(m.frequencies_hz, m.frequencies / (2 * np.pi))
    for c, comp in enumerate(("h", "slope", "alpha")):
        nod = m.nodal(comp)
        assert nod.shape == (11, 5)
        np.testing.assert_array_equal(nod[0], 0.0)  # clamped root node
        np.testing.assert_array_equal(nod[1:], phi[c::3])
    with pytest.raises(InvalidParameterError) as exc:
        m.nodal("theta")
    assert "theta" in str(exc.value)
    # all modes
    assert aerostate.modes(wing, count=None).frequencies.size == 30
