"""Rational aerodynamics and frozen-time state-space models (docs/model.md section 6).

References: the p-k solution with exact Theodorsen aerodynamics (a second method), the
exact generalised forces, the direct frequency-domain solution, closed-form static
loads of a cantilever, and python-control itself.
"""

from __future__ import annotations

import warnings

import control
import numpy as np
import pytest

import aerostate
from aerostate.aero.rfa import exact_gaf, fit, fit_theodorsen
from aerostate.aero.theodorsen import theodorsen
from aerostate.model import build_model
from aerostate.lti import load_vectors, modal_basis, model_on_basis, system_matrices


def _pk_and_ss(wing, rate=0.0, **kw):
    m0 = build_model(wing)
    j = aerostate.flutter(m0).flutter_mode
    m = m0.at_rate(rate) if rate else m0
    a = aerostate.flutter(m, flutter_mode=j)
    b = aerostate.flutter(m, method="ss", flutter_mode=j, **kw)
    return a, b


CASES = [
    (aerostate.goland(), 0.0),
    (aerostate.asapp(6.111, 0.13, 0.01), 0.0),
    (aerostate.asapp(6.111, 0.13, 0.01), 10.0),
    (aerostate.asapp(6.111, 0.33, 1.0), -10.0),
    (aerostate.asapp(6.858, 0.23, 0.1), 5.0),
    (aerostate.asapp(7.605, 0.33, 0.01), -10.0),
]


@pytest.mark.parametrize("wing, rate", CASES, ids=[f"{w.name}-r{r:g}" for w, r in CASES])
def test_state_space_flutter_matches_pk(wing, rate):
    pk, ss = _pk_and_ss(wing, rate)
    assert ss.status == "flutter" and ss.flutter_mode == pk.flutter_mode and ss.lost_modes == ()
    assert ss.flutter_speed == pytest.approx(pk.flutter_speed, rel=5e-3)
    assert ss.flutter_frequency == pytest.approx(pk.flutter_frequency, rel=1e-2)


def test_state_space_flutter_error_falls_with_lags():
    wing = aerostate.asapp(6.111, 0.13, 0.01)
    pk, _ = _pk_and_ss(wing)
    errs = [abs(_pk_and_ss(wing, lags=n)[1].flutter_speed / pk.flutter_speed - 1) for n in (1, 2, 4, 6)]
    assert errs[0] > errs[1] > errs[2]
    assert errs[3] < 1e-3


def test_theodorsen_fit_is_stable_and_converges():
    k = np.linspace(0.0, 2.0, 400)
    prev = np.inf
    for n in (2, 3, 4, 6):
        f = fit_theodorsen(n)
        assert f.stable and np.all(f.lags > 0)
        err = np.abs(f(1j * k) - theodorsen(k)).max()
        assert err < prev
        prev = err
    assert prev < 1e-3
    assert fit_theodorsen(4)(0.0) == pytest.approx(1.0)     # C(0) = 1 pinned: A0 exact


def test_rfa_reproduces_generalised_forces():
    model = build_model(aerostate.asapp(6.858, 0.18, 0.1), modes=6)
    r = fit(model, "roger", lags=4, rate_over_speed=10.0 / 100.0)
    assert r.error < 3e-3
    assert r.entry_error.max() < 1e-2
    # quasi-steady limit exact
    k0 = np.array([0.0])
    assert np.allclose(exact_gaf(model.aero, k0, 0.9144, 0.0)[0],
                       2 * 0 + model.aero.circ_stiffness.sum(axis=0))


def test_gust_frequency_response_matches_direct_solution():
    """Gust -> root bending moment: state-space (RFA) against structure + exact Theodorsen solved
    at each frequency, below the flutter speed."""
    wing = aerostate.asapp(6.111, 0.33, 1.0)
    V, rho = 100.0, 1.225
    basis = modal_basis(wing, 8)
    model = model_on_basis(wing, basis)
    sm = system_matrices(model, V, rho)
    sys = control.ss(sm.A, sm.B, sm.C, sm.D)
    loads = load_vectors(model)
    out = list(sm.outputs).index("root_bending_moment")
    ae = model.aero
    omegas = np.linspace(2.0, 200.0, 60)
    Hss = np.array([sys(1j * w)[out, 0] for w in omegas])
    Hd = []
    for w in omegas:
        C = theodorsen(w * ae.semichords / V)
        Z = (-w**2 * (model.mass + rho * ae.noncirc_mass) + 1j * w * (model.damping + rho * V * ae.noncirc_damping)
             + model.stiffness)
        f = np.zeros(model.size, dtype=complex)
        for g, cg in enumerate(C):
            Z = Z - rho * V * cg * (1j * w * ae.circ_damping[g] + V * ae.circ_stiffness[g])
            f = f + rho * V * cg * loads["gust"][g]
        q = np.linalg.solve(Z, f)
        Hd.append(loads["rows"]["root_bending_moment"] @ q)
    Hd = np.array(Hd)
    rel = np.abs(Hss - Hd) / np.abs(Hd).max()
    assert rel.max() < 1e-2


def test_static_loads_match_closed_forms():
    """Mode-displacement loads on the full basis: tip load P -> root moment P L, shear P; torque at the
    first node (one-section wing) -> root torque T; joint torque on ASAPP -> zero root torque."""
    wing = aerostate.goland(12)
    basis = modal_basis(wing, 36)          # all modes: the static response is exact
    model = model_on_basis(wing, basis)
    loads = load_vectors(model)
    n_dof = 36
    f_tip = np.zeros(n_dof)
    f_tip[n_dof - 3] = 1000.0               # 1 kN downward at the tip (reference axis)
    q = np.linalg.solve(model.stiffness, basis.vectors.T @ f_tip)
    assert loads["rows"]["root_bending_moment"] @ q == pytest.approx(1000.0 * 6.096, rel=1e-9)
    assert loads["rows"]["root_shear"] @ q == pytest.approx(1000.0, rel=1e-9)
    assert loads["rows"]["tip_plunge"] @ q == pytest.approx(1000.0 * 6.096**3 / (3 * 9.77e6), rel=1e-9)
    q_t = np.linalg.solve(model.stiffness, 500.0 * loads["torque"])
    assert loads["rows"]["root_torque"] @ q_t == pytest.approx(500.0, rel=1e-9)
    # ASAPP joint torque: equal and opposite across the spring: nothing reaches the root
    w2 = aerostate.asapp(6.111, 0.23, 0.1, elements=(8, 4))
    m2 = model_on_basis(w2, modal_basis(w2, 3 * 13))
    l2 = load_vectors(m2)
    q2 = np.linalg.solve(m2.stiffness, 100.0 * l2["torque"])
    assert abs(l2["rows"]["root_torque"] @ q2) < 1e-6
    assert l2["rows"]["joint_twist"] @ q2 == pytest.approx(100.0 * 0.1 / (0.1 * 9.87e5), rel=1e-6)


def test_rate_enters_A_polynomially():
    wing = aerostate.asapp(6.858, 0.13, 0.01)
    basis = modal_basis(wing, 6)
    A = {r: system_matrices(model_on_basis(wing, basis, r), 100.0, 1.225).A for r in (0.0, 4.0, 8.0)}
    second = A[8.0] - 2 * A[4.0] + A[0.0]         # = 2 * 16 * A2
    n = 6
    nz = np.abs(second) > 1e-9 * np.abs(A[0.0]).max()
    assert nz[n:2 * n, :n].any()                  # r^2 stiffness
    nz[n:2 * n, :n] = False
    assert not nz.any()                           # nowhere else: C and the lag coupling are linear in r


def test_fixed_basis_across_spans():
    """A basis of modes at one span fails at the far spans; one built from three spans (8 vectors)
    gives the full-order frequencies and the wing's own flutter point at every span."""
    from functools import partial

    fam = partial(aerostate.asapp, outboard_ea=0.33, spring_gj=0.1)
    single = modal_basis(fam(6.858), 8)
    multi = modal_basis(fam(6.858), 8, family=fam, spans=(6.111, 6.858, 7.605))
    for span in (6.111, 7.605):
        wing = fam(span)
        exact = aerostate.modes(wing, 4).frequencies
        own = aerostate.flutter(wing)
        for basis, tol in ((multi, 1e-3), (single, None)):
            m = model_on_basis(wing, basis)
            f = np.sqrt(np.sort(np.linalg.eigvals(np.linalg.solve(m.mass, m.stiffness)).real))[:4]
            if tol is None:
                assert np.abs(f / exact - 1).max() > 0.1       # documented failure of a one-span basis
            else:
                assert np.abs(f / exact - 1).max() < tol
                shared = aerostate.flutter(m, method="ss")
                assert shared.flutter_speed == pytest.approx(own.flutter_speed, rel=2e-3)


def test_python_control_interop():
    sys = aerostate.statespace(aerostate.asapp(6.111, 0.33, 1.0), 110.0, modes=6)
    assert sys.input_labels == ["gust", "torque"]
    assert "root_bending_moment" in sys.output_labels and "joint_twist" in sys.output_labels
    assert sys.state_labels[:2] == ["q1", "q2"]
    # feedback of joint twist to torque through a named interconnection
    K = control.ss([], [], [], [[-1e4]], inputs=["joint_twist"], outputs=["torque"], name="K")
    # signals are connected by name: K reads joint_twist and drives torque
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)   # the unused outputs of sys are intended
        cl = control.interconnect([sys, K], inputs=["gust"], outputs=["root_bending_moment", "tip_twist"])
    assert cl.output_labels == ["root_bending_moment", "tip_twist"] and cl.input_labels == ["gust"]
    # 1-cosine gust response
    t = np.linspace(0.0, 1.0, 401)
    Lg = 20.0
    w = np.where(t < Lg / 110.0, 0.5 * 5.0 * (1 - np.cos(2 * np.pi * 110.0 * t / Lg)), 0.0)
    resp = control.forced_response(cl, T=t, U=w)
    assert np.all(np.isfinite(resp.outputs)) and np.abs(resp.outputs[0]).max() > 0
    mag, phase, om = control.frequency_response(sys[sys.output_labels.index("root_bending_moment"), 0],
                                                np.logspace(0, 2.5, 50))
    assert np.all(np.isfinite(mag))
    resp_b = control.frequency_response(sys[0, 0], np.logspace(0, 2, 20))
    assert np.all(np.isfinite(resp_b.magnitude))
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    control.bode_plot(resp_b)          # a Bode plot of a named channel draws
    plt.close("all")
    # the loop closed by name equals the explicit feedback formula
    A_cl = sys.A + sys.B[:, [1]] @ (-1e4 * sys.C[[sys.output_labels.index("joint_twist")], :])
    assert np.allclose(np.sort_complex(np.linalg.eigvals(cl.A)), np.sort_complex(np.linalg.eigvals(A_cl)))


def test_bad_inputs():
    with pytest.raises(aerostate.errors.InvalidParameterError, match="speed"):
        aerostate.statespace(aerostate.goland(), -5.0)
    with pytest.raises(aerostate.errors.InvalidParameterError, match="rfa"):
        aerostate.statespace(aerostate.goland(), 50.0, rfa="pade")


def test_lqr_example_raises_flutter_speed():
    """examples/flutter_suppression_lqr.py: open-loop flutter at the p-k value, closed loop stable over
    the swept range and the simulated twist decays."""
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parent.parent / "examples" / "flutter_suppression_lqr.py"
    spec = importlib.util.spec_from_file_location("lqr_example", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    out = mod.main(quick=True)
    pk = aerostate.flutter(aerostate.asapp(6.096, 0.33, 1.0)).flutter_speed
    assert out["open"] == pytest.approx(pk, rel=0.02)        # 10-m/s grid, linear interpolation
    assert out["closed"] is None and out["closed_max_real"] < 0
    assert out["twist_end_closed"] < 1e-3 * out["twist_end_open"]


MS_CASES = [(aerostate.goland(), 0.0), (aerostate.asapp(6.111, 0.13, 0.01), 10.0),
            (aerostate.asapp(7.605, 0.33, 0.01), -10.0)]


@pytest.mark.parametrize("wing, rate", MS_CASES, ids=[f"{w.name}-r{r:g}" for w, r in MS_CASES])
def test_minimum_state_flutter_matches_pk(wing, rate):
    pk, ms = _pk_and_ss(wing, rate, rfa="minimum-state")
    assert ms.flutter_speed == pytest.approx(pk.flutter_speed, rel=5e-3)
    assert ms.flutter_frequency == pytest.approx(pk.flutter_frequency, rel=1e-2)


def test_minimum_state_has_far_fewer_aero_states():
    wing = aerostate.asapp(6.111, 0.13, 0.01)
    roger = aerostate.statespace(wing, 90.0)
    ms = aerostate.statespace(wing, 90.0, rfa="minimum-state")
    n_lag_r = sum(label.startswith("lag") for label in roger.state_labels)
    n_lag_m = sum(label.startswith("aero") for label in ms.state_labels)
    assert n_lag_r == 32 and n_lag_m == 12
    r = fit(build_model(wing), "minimum-state", rate_over_speed=0.1)
    assert r.aero_states == 12 and r.error < 0.02
    # the rate still enters A polynomially (lag input matrix E1 + (r/V) E2 is linear in r)
    basis = modal_basis(wing, 8)
    A = {x: system_matrices(model_on_basis(wing, basis, x), 90.0, 1.225, rfa="minimum-state").A
         for x in (0.0, 4.0, 8.0)}
    second = A[8.0] - 2 * A[4.0] + A[0.0]
    nz = np.abs(second) > 1e-9 * np.abs(A[0.0]).max()
    nz[8:16, :8] = False
    assert not nz.any()
