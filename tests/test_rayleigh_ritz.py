"""aerostate's variable-domain (morphing) FE model against an independent Rayleigh-Ritz model.

The second discretisation lives in ``tests/rayleigh_ritz.py`` (assumed modes in
``xi = X/L(t)``, shifted-Legendre based polynomials, derivation in its docstring); it
imports nothing from aerostate. Both discretise the same Lagrangian (docs/model.md section 3,
check 4): a uniform cantilever extruded at constant speed ``v`` from a rigid sleeve.

Coordinates. aerostate's inboard nodes sit at fixed fractions ``xi_j = j/n`` of ``L(t)``,
so the nodal plunge and twist DOF are field values at fixed ``xi`` like the Ritz
coordinates, but the nodal *slope* DOF ``h'_j = dh/dX = (dh/dxi)/L`` is dimensional: at
fixed ``q`` the field changes as ``L`` grows (aerostate's ``N_l`` term). Hence

* the FE state with zero fixed-``xi`` rate (the Ritz ``c_dot = 0``) has
  ``hdot'_j = -(v/L) h'_j``, not ``qdot = 0`` (we use the exact mapping);
* frozen-time eigenvalues at ``v != 0`` are not invariant under the time-dependent change
  of coordinates ``q = S(L) p`` (``p`` = slopes in ``dh/dxi``). In ``p`` the FE and Ritz
  frozen real parts agree to ~1e-5; in aerostate's own ``q`` the FE frozen real parts
  differ by an O(h^2) amount (0.5-1.5 % at 8 elements) that vanishes with refinement.

Also: on the fields both models represent exactly (h in span{xi^2, xi^3}, alpha = xi)
aerostate's M, K_s, H1, R2, dM/dL and dH1/dL reproduce the independently derived Ritz
matrices to rounding (test_rate_matrices_exact_on_cubic_subspace).

Measured agreement (the numbers are quoted in each test's docstring): frozen-time
eigenvalues of the lowest four modes at v = +/-0.1 m/s, L = 1 and 1.3 m: real parts
-v/(2L) to 1.25e-4 (Ritz), FE in fixed-xi coordinates = Ritz to 2.3e-5, FE as assembled
within 1.7 % / 0.44 % / 0.11 % at 8 / 16 / 32 elements, imaginary parts 2.3e-4 at 64
elements. Time history (coupled, L = 1 -> 1.3 m at 0.1 m/s, 3 s): tip twist differs
by 11.7 % / 3.1 % / 0.79 % of its maximum at 4 / 8 / 16 elements, tip plunge by
0.18 % / 0.050 % / 0.015 %.
"""

from __future__ import annotations

import importlib.util
import pathlib
import sys
from dataclasses import replace
from functools import lru_cache

import numpy as np
import pytest
from scipy.optimize import brentq

import aerostate
from aerostate.model import build_model
from aerostate.model import rate_matrices
from aerostate.schedule import ramp
from aerostate.timedomain.invacuo import matrix_family, simulate_structure


def _load_ritz():
    name = "aerostate_tests_rayleigh_ritz"
    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.spec_from_file_location(name, pathlib.Path(__file__).with_name("rayleigh_ritz.py"))
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    spec.loader.exec_module(mod)
    return mod


rr = _load_ritz()

# uniform beam: m = 1 kg/m, I_a = 0.02 kg m, EI = 1 N m^2, GJ = 0.5 N m^2, chord 0.1 m
DATA = dict(chord=0.1, mass=1.0, pitch_inertia=0.02, elastic_axis=0.5, EI=1.0, GJ=0.5)
COUPLED, UNCOUPLED = 0.6, 0.5  # centre of gravity (chord fraction): e = 0.01 m (S = 0.01 kg) or 0
CASES = {"coupled": COUPLED, "uncoupled": UNCOUPLED}


def section(elements: int, length: float, cg: float) -> aerostate.Section:
    return aerostate.Section(length=length, elements=elements, center_of_gravity=cg, telescoping=True, **DATA)


@lru_cache(maxsize=None)
def ritz(cg: float, K: int) -> "rr.RitzBeam":
    s = section(1, 1.0, cg)
    return rr.RitzBeam(m=s.mass, S=s.static_moment, I_a=s.pitch_inertia, EI=s.EI, GJ=s.GJ, K=K)


def lowest(lam: np.ndarray, count: int = 4) -> np.ndarray:
    lam = lam[lam.imag > 0]
    return lam[np.argsort(lam.imag)][:count]


@lru_cache(maxsize=None)
def fe_matrices(elements: int, length: float, rate: float, cg: float):
    model = build_model(aerostate.Wing(sections=(section(elements, length, cg),)), modes=None, rate=rate)
    return model.mass, model.damping, model.stiffness


def fe_system(elements: int, length: float, rate: float, cg: float, fixed_xi: bool = False) -> np.ndarray:
    """aerostate's frozen first-order matrix, optionally in fixed-xi coordinates.

    ``fixed_xi``: slope DOF ``p = L h'`` (= dh/dxi). With ``q = S(L) p``, ``S = diag(1, 1/L, 1)``
    per node, ``[q; qdot] = P [p; pdot]``, ``P = [[S, 0], [v S_L, S]]``, and the frozen
    matrix becomes ``P^-1 A P - P^-1 dP/dt`` (constant rate: ``dP/dt = v dP/dL``).
    """
    M, C, K = fe_matrices(elements, length, rate, cg)
    n = M.shape[0]
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-np.linalg.solve(M, K), -np.linalg.solve(M, C)]])
    if not fixed_xi:
        return A
    slope = np.zeros(n, dtype=bool)
    slope[1::3] = True
    s = np.where(slope, 1.0 / length, 1.0)
    sL = np.where(slope, -1.0 / length**2, 0.0)
    sLL = np.where(slope, 2.0 / length**3, 0.0)
    Z = np.zeros((n, n))
    P = np.block([[np.diag(s), Z], [rate * np.diag(sL), np.diag(s)]])
    Pdot = np.block([[rate * np.diag(sL), Z], [rate**2 * np.diag(sLL), rate * np.diag(sL)]])
    Pinv = np.linalg.inv(P)
    return Pinv @ A @ P - Pinv @ Pdot


def fe_eigs(elements, length, rate, cg, fixed_xi=False):
    return lowest(np.linalg.eigvals(fe_system(elements, length, rate, cg, fixed_xi)))


def cantilever_betas(count: int) -> np.ndarray:
    f = lambda b: np.cosh(b) * np.cos(b) + 1.0  # noqa: E731
    return np.array([brentq(f, (k - 0.5) * np.pi - 0.5, (k - 0.5) * np.pi + 0.5, xtol=1e-14)
                     for k in range(1, count + 1)])


# ======================================================================================
# 1. v = 0: frequencies
# ======================================================================================

@pytest.mark.parametrize("length", [1.0, 1.3])
def test_ritz_matches_closed_form_uncoupled(length):
    """Ritz K = 8, uncoupled: bending ``beta_n^2 sqrt(EI/(m L^4))``, torsion
    ``(2n-1) pi/2 sqrt(GJ/(I_a L^2))``, all four within 1e-7 (measured <= 6e-9)."""
    s = section(1, length, UNCOUPLED)
    beta = cantilever_betas(2)
    bend = beta**2 * np.sqrt(s.EI / (s.mass * length**4))
    tors = np.array([1, 3]) * np.pi / 2 * np.sqrt(s.GJ / (s.pitch_inertia * length**2))
    exact = np.sort(np.concatenate([bend, tors]))
    got = ritz(UNCOUPLED, 8).eigenvalues(length, 0.0, 4)
    assert np.abs(got.real).max() < 1e-9
    np.testing.assert_allclose(got.imag, exact, rtol=1e-7)
    # 1.8751^2 sqrt(EI/(m L^4)) and (pi/2) sqrt(GJ/(I_a L^2)) as quoted in the brief
    assert got.imag[0] == pytest.approx(1.8751**2 / length**2, rel=1e-4)
    assert got.imag[1] == pytest.approx(np.pi / 2 * 5.0 / length, rel=1e-12)


@pytest.mark.parametrize("case", sorted(CASES))
def test_static_frequencies_fe_vs_ritz(case):
    """v = 0, L = 1: FE (8..64 elements) against Ritz K = 8 (itself converged to 1e-8: K = 8 vs 10).

    Bending (Hermite cubics) converges like h^4, torsion (linear elements) like h^2:
    measured worst relative error of the lowest four, coupled (uncoupled): 1.29e-2
    (1.45e-2) at 8 el, 3.2e-3 (3.6e-3) at 16, 7.9e-4 (9.0e-4) at 32, 2.0e-4 (2.3e-4) at 64,
    always in the second torsion mode; first bending mode 4.5e-6 at 8 el; Richardson
    ``(4 f_64 - f_32)/3`` agrees to < 1e-5 (measured 3.1e-7).
    """
    cg = CASES[case]
    ref = ritz(cg, 8).eigenvalues(1.0, 0.0, 4).imag
    np.testing.assert_allclose(ritz(cg, 10).eigenvalues(1.0, 0.0, 4).imag, ref, rtol=1e-7)
    f = {n: fe_eigs(n, 1.0, 0.0, cg).imag for n in (8, 16, 32, 64)}
    err = {n: np.abs(f[n] / ref - 1) for n in f}
    assert err[8].max() < 2e-2
    assert err[16].max() < 5e-3
    assert err[32].max() < 1.2e-3
    assert err[64].max() < 3e-4          # within 0.1 %, with margin
    assert err[8][0] < 1e-5              # first bending mode (Hermite cubic): converged already
    # second-order convergence of the worst (torsion) mode: error ratio 4 per halving
    worst = int(np.argmax(err[64]))
    for a, b in ((16, 32), (32, 64)):
        assert 3.7 < err[a][worst] / err[b][worst] < 4.3
    rich = (4 * f[64] - f[32]) / 3
    np.testing.assert_allclose(rich, ref, rtol=1e-5)


# ======================================================================================
# 2. frozen-time eigenvalues with rate
# ======================================================================================

RATE_CASES = [(L, v) for L in (1.0, 1.3) for v in (0.1, -0.1)]


@pytest.mark.parametrize("case", sorted(CASES))
@pytest.mark.parametrize("length,rate", RATE_CASES)
def test_frozen_eigenvalues_with_rate(length, rate, case):
    """Frozen-time eigenvalues of the lowest four modes, FE vs Ritz K = 8.

    * Ritz: every real part is ``-v/(2L)`` to < 1e-3 relative (measured <= 1.25e-4): the
      damping ``v M0 = (v/L) M`` is mass-proportional, ``H - H'`` gyroscopic.
    * FE in fixed-xi coordinates: real parts equal Ritz to < 1e-4 relative at every mesh
      (measured <= 2.3e-5).
    * FE as assembled (dimensional slope DOF): real parts within 2 % at 8 elements
      (measured <= 1.70 %, mode 3 = second bending), 0.5 % at 16 (measured 0.44 %),
      0.15 % at 32 (0.11 %), converging like h^2; mode 1 within 1 % of ``-v/(2L)`` at
      8 elements (measured 0.47 %).
    * Imaginary parts (the coordinate choice changes them by < 5e-6, measured 2.5e-6):
      within 0.1 % at 64 elements (measured <= 2.3e-4), error governed by the linear
      torsion elements.
    """
    cg = CASES[case]
    ref = ritz(cg, 8).eigenvalues(length, rate, 4)
    np.testing.assert_allclose(ritz(cg, 10).eigenvalues(length, rate, 4), ref, rtol=1e-7)
    target = -rate / (2 * length)
    np.testing.assert_allclose(ref.real, target, rtol=1e-3)

    raw = {n: fe_eigs(n, length, rate, cg) for n in (8, 16, 32, 64)}
    for n in (8, 16, 32):
        xi_c = fe_eigs(n, length, rate, cg, fixed_xi=True)
        np.testing.assert_allclose(xi_c.real, ref.real, rtol=1e-4)
        np.testing.assert_allclose(xi_c.imag, raw[n].imag, rtol=5e-6)
    re_err = {n: np.abs(raw[n].real / ref.real - 1) for n in raw}
    assert re_err[8].max() < 2e-2
    assert re_err[16].max() < 5e-3
    assert re_err[32].max() < 1.5e-3
    assert re_err[8].max() / re_err[16].max() > 3.5 and re_err[16].max() / re_err[32].max() > 3.5
    assert raw[8][0].real == pytest.approx(target, rel=1e-2)
    np.testing.assert_allclose(raw[64].imag, ref.imag, rtol=1e-3)


def test_frozen_rate_shifts_frequency_like_ritz():
    """The O(v^2) frequency shift (``-(v^2/L) R0`` stiffness, gyroscopic coupling) is the
    same in both models: ``omega(v) - omega(0)`` of modes 1-4 at L = 1, v = 0.1,
    FE 64 elements vs Ritz, within 2 % of the shift (shifts -1e-3 to -3e-3 rad/s,
    measured agreement 0.12 %)."""
    cg = COUPLED
    shift_rr = ritz(cg, 8).eigenvalues(1.0, 0.1, 4).imag - ritz(cg, 8).eigenvalues(1.0, 0.0, 4).imag
    shift_fe = fe_eigs(64, 1.0, 0.1, cg, fixed_xi=True).imag - fe_eigs(64, 1.0, 0.0, cg).imag
    assert np.all(np.abs(shift_rr) > 1e-3)
    np.testing.assert_allclose(shift_fe, shift_rr, rtol=2e-2)


# ======================================================================================
# 4a. every rate matrix exactly, on the polynomial fields both models represent exactly
# ======================================================================================

@pytest.mark.parametrize("case", sorted(CASES))
@pytest.mark.parametrize("elements,length", [(1, 1.0), (3, 1.3), (5, 0.7)])
def test_rate_matrices_exact_on_cubic_subspace(elements, length, case):
    """Hermite cubics reproduce ``h`` in span{xi^2, xi^3} and linear elements ``alpha = xi``
    exactly, so on that subspace the FE Lagrangian *is* the Ritz Lagrangian.

    With the Ritz coordinates ``c = [a1, a2, b1]`` (``phi1 = xi^2/2``,
    ``phi2 = xi^3/3 - xi^2/2``, ``psi1 = xi``) the FE nodal vector is ``q = T(L) c``,
    ``T = T0 + T1/L`` (slope rows ``phi'(xi_j)/L``), ``qdot = T c_dot + v T_L c``.
    Substituting in aerostate's ``T = 1/2 qdot'M qdot + v qdot'H1 q + 1/2 v^2 q'R2 q``:

        M_rr = T'MT,  H0 = T'M T_L + T'H1 T,  R0/L = T_L'M T_L + T_L'H1 T + T'H1'T_L + T'R2 T,
        K_rr = T'K_s T,  d/dL M_rr = M0 = T_L'M T + T'M T_L + T'(dM/dL) T,
        0 = d/dL H0  =>  T'(dH1/dL) T = -(T_L'M T_L + T'(dM/dL) T_L + T'M T_LL + T_L'H1 T + T'H1 T_L),

    with ``dH1/dL = stiffness_rate2 + coupling_quadratic``. All hold to rounding
    (measured <= 7e-15 relative).
    """
    cg = CASES[case]
    rm = rate_matrices(aerostate.Wing(sections=(section(elements, length, cg),)))
    beam = ritz(cg, 2)
    keep = np.ix_([0, 1, 2], [0, 1, 2])  # a1, a2, b1 (b2 = xi^2 - xi is not in the FE space)
    mats = {k: beam.matrices(length, 1.0)[k] for k in ("M", "H", "R", "K")}  # unit rate
    M0 = mats["M"][keep] / length
    H0, R0L, Krr = mats["H"][keep], mats["R"][keep], mats["K"][keep]
    xi = np.arange(1, elements + 1) / elements
    T0 = np.zeros((3 * elements, 3))
    T1 = np.zeros((3 * elements, 3))
    T0[0::3, 0], T1[1::3, 0] = xi**2 / 2, xi
    T0[0::3, 1], T1[1::3, 1] = xi**3 / 3 - xi**2 / 2, xi**2 - xi
    T0[2::3, 2] = xi
    # the Ritz basis is what we think it is (independent check of the module's polynomials)
    np.testing.assert_allclose(beam.fields(np.array([1.0, 0, 0, 0]), xi)[0], xi**2 / 2, atol=1e-14)
    np.testing.assert_allclose(beam.fields(np.array([0, 1.0, 0, 0]), xi)[0], xi**3 / 3 - xi**2 / 2, atol=1e-14)
    np.testing.assert_allclose(beam.fields(np.array([0, 0, 1.0, 0]), xi)[1], xi, atol=1e-14)
    T, TL, TLL = T0 + T1 / length, -T1 / length**2, 2 * T1 / length**3
    M, H1, R2, Ks, dM = rm.mass, rm.coupling, rm.coupling_quadratic, rm.stiffness, rm.mass_rate
    dH1 = rm.stiffness_rate2 + rm.coupling_quadratic

    def close(a, b):
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-12 * np.abs(b).max())

    close(T.T @ M @ T, length * M0)
    close(T.T @ Ks @ T, Krr)
    close(T.T @ M @ TL + T.T @ H1 @ T, H0)
    close(TL.T @ M @ TL + TL.T @ H1 @ T + T.T @ H1.T @ TL + T.T @ R2 @ T, R0L)
    close(TL.T @ M @ T + T.T @ M @ TL + T.T @ dM @ T, M0)
    close(T.T @ dH1 @ T, -(TL.T @ M @ TL + T.T @ dM @ TL + T.T @ M @ TLL + TL.T @ H1 @ T + T.T @ H1 @ TL))
    # the assembled frozen-time damping per unit rate is C1 = dM/dL + H1 - H1'
    np.testing.assert_allclose(rm.damping_rate, dM + H1 - H1.T, atol=1e-14 * np.abs(rm.damping_rate).max())


# ======================================================================================
# 3. time histories (and 4b: retraction, energy)
# ======================================================================================

_B1 = 1.8751040687119611
_SIG = (np.cosh(_B1) + np.cos(_B1)) / (np.sinh(_B1) + np.sin(_B1))
H0_TIP, A0_TIP = 0.01, 0.01  # initial tip plunge (m) and twist (rad)


def h_init(x):
    """First cantilever bending mode in xi, tip value 0.01 m."""
    return 0.5 * H0_TIP * (np.cosh(_B1 * x) - np.cos(_B1 * x) - _SIG * (np.sinh(_B1 * x) - np.sin(_B1 * x)))


def h_init_xi(x):
    return 0.5 * H0_TIP * _B1 * (np.sinh(_B1 * x) + np.sin(_B1 * x) - _SIG * (np.cosh(_B1 * x) - np.cos(_B1 * x)))


def a_init(x):
    """First torsion mode in xi, tip value 0.01 rad."""
    return A0_TIP * np.sin(0.5 * np.pi * x)


def fe_initial_state(elements: int, L0: float, v: float) -> tuple[np.ndarray, np.ndarray]:
    """Nodal interpolation of the initial field, and the FE rates of zero fixed-xi rate.

    ``h_j = f(xi_j)``, ``h'_j = f'(xi_j)/L``, ``alpha_j = g(xi_j)``; a field frozen in ``xi``
    has ``d/dt h'_j = -(v/L) h'_j`` (the other nodal rates zero): the Ritz ``c_dot = 0``.
    """
    xi = np.arange(1, elements + 1) / elements
    q0 = np.zeros(3 * elements)
    q0[0::3], q0[1::3], q0[2::3] = h_init(xi), h_init_xi(xi) / L0, a_init(xi)
    qd0 = np.zeros(3 * elements)
    qd0[1::3] = -(v / L0) * q0[1::3]
    return q0, qd0


#: magnus4 steps with omega_max * step < ~3 at the shortest span (8 el: omega_max = 3.8e3 rad/s)
_STEP = {4: 1e-3, 8: 5e-4}


def run_fe(elements: int, L0: float, L1: float, v: float, cg: float = COUPLED, method: str = "magnus4"):
    lo, hi = min(L0, L1), max(L0, L1)
    base = section(elements, lo, cg)
    fam = matrix_family(lambda L: aerostate.Wing(sections=(replace(base, length=L),)), (lo, hi), points=41)
    q0, qd0 = fe_initial_state(elements, L0, v)
    sched = ramp(L0, L1, abs(v))
    t_grid = np.linspace(0.0, sched.duration, 1501)
    if method == "magnus4":
        res = simulate_structure(fam, sched, q0, qd0, method="magnus4", step=_STEP[elements])
    else:
        res = simulate_structure(fam, sched, q0, qd0, t_eval=t_grid, rtol=1e-10, atol=1e-13)
    assert res.success
    interp = lambda y: np.interp(t_grid, res.t, y)  # noqa: E731  (magnus4 steps divide the grid)
    return t_grid, interp(res.tip_plunge), interp(res.tip_twist), interp(res.energy)


def run_ritz(L0: float, L1: float, v: float, cg: float = COUPLED, K: int = 6):
    beam = ritz(cg, K)
    c0 = beam.project(h_init, a_init)
    duration = abs(L1 - L0) / abs(v)
    sol = beam.simulate(L0, v, duration, c0, t_eval=np.linspace(0.0, duration, 1501))
    assert sol.success
    return sol


@pytest.fixture(scope="module", params=[(1.0, 1.3, 0.1), (1.3, 1.0, -0.1)], ids=["extension", "retraction"])
def histories(request):
    L0, L1, v = request.param
    sol = run_ritz(L0, L1, v)
    fe = {n: run_fe(n, L0, L1, v) for n in (4, 8)}
    return dict(L0=L0, L1=L1, v=v, ritz=sol, fe=fe)


def _rel_max(a, ref):
    return float(np.abs(a - ref).max() / np.abs(ref).max())


def test_ritz_time_history_converged(histories):
    """Ritz K = 6 against K = 8 over the ramp: tip plunge and twist within 0.05 % of their
    maxima (measured 1.8e-5 and 1.9e-4 extension, 1.7e-5 and 1.4e-4 retraction)."""
    h = histories
    fine = run_ritz(h["L0"], h["L1"], h["v"], K=8)
    assert _rel_max(h["ritz"].tip_plunge, fine.tip_plunge) < 5e-4
    assert _rel_max(h["ritz"].tip_twist, fine.tip_twist) < 5e-4


def test_ritz_energy_follows_sleeve_flux(histories):
    """The Ritz model follows the continuous energy law ``dE/dt = -1/2 v [EI h_XX(0)^2 +
    (GJ - I_a v^2) alpha_X(0)^2]`` (independent of aerostate): energy change equals the
    integrated flux to < 1e-3 of E(0) (measured 1.3e-5 / 2.1e-5 at K = 6, 4e-7 / 9e-7 at
    K = 8). Extension drains energy (E_end/E0 = 0.626), retraction feeds it (1.581)."""
    sol = histories["ritz"]
    e0 = sol.energy[0]
    assert np.abs((sol.energy - e0) - sol.flux_integral()).max() < 1e-3 * e0
    if histories["v"] > 0:
        assert sol.energy[-1] < 0.7 * e0
    else:
        assert sol.energy[-1] > 1.3 * e0


def test_time_history_fe_vs_ritz(histories):
    """Tip plunge and twist over the 3 s ramp, FE (magnus4) vs Ritz K = 6, coupled case.

    Same initial physical field (first bending and torsion mode shapes in xi, tip 0.01 m
    and 0.01 rad, zero fixed-xi rate). The twist difference is the phase drift of the
    linear torsion elements (first torsion frequency 0.16 % high at 8 elements, ~21 rad of
    phase): measured max difference / max amplitude, extension (retraction)
        plunge: 1.8e-3 (2.1e-3) at 4 el, 5.0e-4 (6.5e-4) at 8 el, 1.5e-4 at 16 el,
        twist:  1.17e-1 (1.25e-1) at 4 el, 3.1e-2 (3.2e-2) at 8 el, 7.9e-3 at 16 el,
    i.e. second-order convergence; Richardson ``(4 FE8 - FE4)/3`` of the twist agrees to
    < 1 % (measured 4.5e-3 / 3.1e-3). The energy ratio E(t)/E(0) agrees to < 1e-3 at
    8 elements (measured 1.1e-4 / 3.1e-4; 4.1e-4 / 1.2e-3 at 4 elements).
    """
    h = histories
    sol = h["ritz"]
    fe4, fe8 = h["fe"][4], h["fe"][8]
    np.testing.assert_allclose(fe8[0], sol.t, atol=1e-12)
    dh = {n: _rel_max(h["fe"][n][1], sol.tip_plunge) for n in (4, 8)}
    da = {n: _rel_max(h["fe"][n][2], sol.tip_twist) for n in (4, 8)}
    assert dh[8] < 1e-3 and da[8] < 4e-2
    assert dh[4] / dh[8] > 2.5            # plunge converges
    assert 3.0 < da[4] / da[8] < 5.0      # twist: second order (linear torsion elements)
    rich = (4 * fe8[2] - fe4[2]) / 3
    assert _rel_max(rich, sol.tip_twist) < 1e-2
    e_fe, e_rr = fe8[3] / fe8[3][0], sol.energy / sol.energy[0]
    assert np.abs(e_fe - e_rr).max() < 1e-3
    # the ramp really changes the dynamics: the energy moves by tens of percent
    assert np.abs(e_rr[-1] - 1) > 0.2


def test_fe_magnus_step_matches_dop853():
    """The magnus4 steps used above (omega_max * step ~ 1-2) do not limit the comparison:
    4 elements, extension, against aerostate's default DOP853 (rtol 1e-10): tip plunge and
    twist within 1e-4 of their maxima (measured 1.0e-6 and 5.5e-6; 1.4e-6 and 1.3e-6 at
    8 elements)."""
    _, hm, am, em = run_fe(4, 1.0, 1.3, 0.1)
    _, hd, ad, ed = run_fe(4, 1.0, 1.3, 0.1, method="DOP853")
    assert _rel_max(hm, hd) < 1e-4 and _rel_max(am, ad) < 1e-4
    np.testing.assert_allclose(em, ed, rtol=1e-5)


@pytest.mark.slow
def test_time_history_fe16_dop853():
    """16 elements with aerostate's default DOP853 (about 30 s): twist within 1 % of the Ritz
    history (measured 7.9e-3), plunge within 3e-4 (measured 1.5e-4)."""
    sol = run_ritz(1.0, 1.3, 0.1, K=8)
    t, hp, tw, _ = run_fe(16, 1.0, 1.3, 0.1, method="DOP853")
    assert _rel_max(hp, sol.tip_plunge) < 3e-4
    assert _rel_max(tw, sol.tip_twist) < 1e-2
