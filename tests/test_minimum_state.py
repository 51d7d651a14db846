"""Minimum-state rational function approximation (Karpel), docs/model.md section 6.

The references are independent of the module's code:

* exact data from a known real realisation ``A0 + A1 p + A2 p^2 + D0 (pI - R)^-1 E0 p``,
  evaluated here with a linear solve per frequency (not the diagonal formula);
* Theodorsen's function written here from scipy's Hankel functions;
* a Roger fit (one full matrix coefficient per lag) solved here as one linear least-
  squares problem. With the same lags it contains every minimum-state model, so its
  error is a rigorous lower bound of the minimum-state error; with every lag repeated
  ``n`` times the minimum-state model *is* the Roger model, so the two must agree.

Why the Theodorsen-type bounds are what they are: ``F = C(p) (p Dm + Km)`` with random
full-rank ``Dm, Km`` has, per Roger lag, a full-rank (n x n) coefficient
``c_j (Km - beta_j Dm)``, while a minimum-state model gives each distinct lag a rank-one
term ``d_j e_j'``. With ``N ~ n`` distinct lags a 1 % fit is therefore out of reach (the
measured errors are 5-15 %); the tests check the decrease with ``N`` and the bounds
above, and reach the 1 % level with ``N = 3 n`` states (three lags, each ``n`` times).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy.special import hankel2

import aerostate.aero.minimum_state as ms
from aerostate.aero.minimum_state import MinimumStateFit, default_lags, fit_minimum_state
from aerostate.errors import InvalidParameterError


# --------------------------------------------------------------------------------------
# Independent references
# --------------------------------------------------------------------------------------

def theodorsen_ref(k: np.ndarray) -> np.ndarray:
    """C(k) = H1(2)(k) / (H1(2)(k) + i H0(2)(k)), C(0) = 1."""
    k = np.asarray(k, dtype=float)
    out = np.ones(k.shape, dtype=complex)
    pos = k > 0
    h1, h0 = hankel2(1, k[pos]), hankel2(0, k[pos])
    out[pos] = h1 / (h1 + 1j * h0)
    return out


def realisation(p: np.ndarray, lags, D0, E0, A0, A1, A2) -> np.ndarray:
    """A0 + A1 p + A2 p^2 + D0 (pI - R)^-1 E0 p with R = -diag(lags), by linear solves."""
    R = -np.diag(np.asarray(lags, dtype=float))
    out = []
    for pk in np.atleast_1d(p):
        x = np.linalg.solve(pk * np.eye(R.shape[0]) - R, E0 * pk)
        out.append(A0 + A1 * pk + A2 * pk**2 + D0 @ x)
    return np.array(out)


def roger_error(k, F, lags, A0) -> float:
    """Relative RMS error of the Roger fit A0 + A1 p + A2 p^2 + sum_j A_j p / (p + beta_j)."""
    p = 1j * np.asarray(k)
    V = np.stack([p, p**2] + [p / (p + b) for b in np.unique(lags)], axis=1)
    A = np.vstack([V.real, V.imag])
    Y = (F - A0).reshape(len(k), -1)
    B = np.vstack([Y.real, Y.imag])
    X = np.linalg.lstsq(A, B, rcond=None)[0]
    return float(np.linalg.norm(B - A @ X) / np.linalg.norm(F))


def theodorsen_data(n: int, seed: int, k: np.ndarray):
    rng = np.random.default_rng(seed)
    Dm, Km, De = (rng.standard_normal((n, n)) for _ in range(3))
    C = theodorsen_ref(k)[:, None, None]
    return C * (1j * k[:, None, None] * Dm + Km), C * De, Km, De


K_GRID = np.linspace(0.0, 2.0, 41)


# --------------------------------------------------------------------------------------
# 1. Exact recovery of a known realisation
# --------------------------------------------------------------------------------------

@pytest.mark.parametrize("n,m,lags,pin_A0,no_A2,k0", [
    (4, 3, [0.1, 0.5, 1.5], False, False, True),
    (3, 3, [0.05, 0.3, 0.9, 2.0], True, False, True),
    (5, 2, [0.2, 1.0], True, True, False),
    (3, 4, [0.2, 0.2, 0.8], False, False, True),     # a repeated lag (rank-2 block)
])
def test_exact_recovery(n, m, lags, pin_A0, no_A2, k0):
    rng = np.random.default_rng(7)
    N = len(lags)
    D0, E0 = rng.standard_normal((n, N)), rng.standard_normal((N, m))
    A0, A1, A2 = (rng.standard_normal((n, m)) for _ in range(3))
    A2 = 0 * A2 if no_A2 else A2
    k = np.linspace(0.0 if k0 else 0.05, 2.0, 25)
    F = realisation(1j * k, lags, D0, E0, A0, A1, A2)
    fit = fit_minimum_state(k, [F], lags, A0=[A0] if pin_A0 else None, fix_A2_zero=no_A2)
    assert fit.status == "converged" and fit.converged
    assert fit.errors[0] < 1e-8 and fit.max_errors[0] < 1e-8
    # the fitted function is the realisation off the grid too (a rational function of
    # bounded degree that matches on 25 points), and the polynomial terms are unique
    p_off = np.array([0.3 + 0.7j, 3.0j, -0.05 + 0.1j])
    ref = realisation(p_off, lags, D0, E0, A0, A1, A2)
    np.testing.assert_allclose(fit.evaluate(p_off), ref, atol=1e-7 * np.abs(ref).max())
    for got, want in ((fit.A0[0], A0), (fit.A1[0], A1), (fit.A2[0], A2)):
        np.testing.assert_allclose(got, want, atol=1e-7)
    # per distinct lag value the lag coefficient D_j E_j is unique
    for b in np.unique(lags):
        sel = np.asarray(lags) == b
        np.testing.assert_allclose(fit.D[:, sel] @ fit.E[0][sel], D0[:, sel] @ E0[sel], atol=1e-7)


def test_exact_recovery_two_datasets_from_random_start(monkeypatch):
    """Alternating steps alone (no Roger start) recover a shared-D realisation."""
    rng = np.random.default_rng(11)
    n, N, lags = 4, 3, np.array([0.1, 0.5, 1.5])
    D0 = rng.standard_normal((n, N))
    E0 = [rng.standard_normal((N, 3)), rng.standard_normal((N, 2))]   # m_s may differ
    A = [rng.standard_normal((3, n, e.shape[1])) for e in E0]
    k = np.linspace(0.0, 2.0, 30)
    data = [realisation(1j * k, lags, D0, e, *a) for e, a in zip(E0, A)]
    start = np.random.default_rng(123).standard_normal((n, N))
    monkeypatch.setattr(ms, "_initial_D", lambda beta, p, sets, n, rng: ms._normalise_columns(start, rng))
    fit = fit_minimum_state(k, data, lags, max_iter=1000)
    assert fit.converged and 0 < fit.iterations < 1000
    assert max(fit.errors) < 1e-8
    for s in range(2):
        for j in range(N):
            np.testing.assert_allclose(np.outer(fit.D[:, j], fit.E[s][j]),
                                       np.outer(D0[:, j], E0[s][j]), atol=1e-7)


# --------------------------------------------------------------------------------------
# 2. Theodorsen-type data
# --------------------------------------------------------------------------------------

@pytest.mark.parametrize("n,seed", [(4, 1), (6, 0)])
def test_theodorsen_error_decreases_with_states(n, seed):
    """Default lags, k in [0, 2], A0 pinned to Km; N = 2, 4, 6, 8.

    Asserted: strict decrease by at least 15 % per step (measured 30-50 %), the Roger
    lower bound, and err(N = 8) < 0.1 (measured 0.041 for n = 4, 0.072 for n = 6).
    """
    F, _, Km, _ = theodorsen_data(n, seed, K_GRID)
    errors = []
    for N in (2, 4, 6, 8):
        lags = default_lags(N, 2.0)
        fit = fit_minimum_state(K_GRID, [F], lags, A0=[Km])
        assert fit.errors[0] >= roger_error(K_GRID, F, lags, Km) * (1 - 1e-9)
        assert np.all(fit.A0[0] == Km)
        assert fit.max_errors[0] < 2.5 * fit.errors[0] + 1e-3
        errors.append(fit.errors[0])
    assert all(b < 0.85 * a for a, b in zip(errors, errors[1:])), errors
    assert errors[-1] < 0.1


def test_theodorsen_alternation_never_increases_the_error():
    F, _, Km, _ = theodorsen_data(4, 1, K_GRID)
    lags = default_lags(6, 2.0)
    total = []   # with unit weights the objective is sum_s errors_s^2
    for max_iter in (0, 1, 3, 10, 50):
        fit = fit_minimum_state(K_GRID, [F], lags, A0=[Km], max_iter=max_iter)
        assert fit.iterations == max_iter and fit.status == "max_iterations"
        total.append(fit.errors[0] ** 2)
    assert all(b <= a * (1 + 1e-12) for a, b in zip(total, total[1:]))
    assert total[-1] < 0.3 * total[0]     # the iteration matters: error 0.222 -> 0.070


def test_repeated_lags_reproduce_the_roger_fit():
    """Each of L lags repeated n times: the minimum-state model equals Roger's (N = L n)."""
    n = 4
    F1, F2, Km, De = theodorsen_data(n, 1, K_GRID)
    lag_values = np.array([0.1, 0.4, 1.2])
    fit = fit_minimum_state(K_GRID, [F1, F2], np.repeat(lag_values, n), A0=[Km, De])
    assert fit.n_states == 3 * n
    for err, F, A0 in zip(fit.errors, (F1, F2), (Km, De)):
        assert err == pytest.approx(roger_error(K_GRID, F, lag_values, A0), rel=1e-6)
        assert err < 1.5e-2    # measured 0.0093 and 0.0106


# --------------------------------------------------------------------------------------
# 3. Two data sets sharing D
# --------------------------------------------------------------------------------------

def test_two_datasets_share_D():
    """F1 = C (ik Dm + Km), F2 = C De, n = 4, fitted jointly with N = 8 and N = 12.

    Bounds: measured 0.063 / 0.060 (N = 8) and 0.026 / 0.026 (N = 12); asserted 0.09
    and 0.04. Each error is at least the data set's own Roger lower bound.
    """
    F1, F2, Km, De = theodorsen_data(4, 1, K_GRID)
    for N, bound in ((8, 0.09), (12, 0.04)):
        lags = default_lags(N, 2.0)
        fit = fit_minimum_state(K_GRID, [F1, F2], lags, A0=[Km, De])
        assert len(fit.E) == len(fit.errors) == 2 and fit.D.shape == (4, N)
        assert max(fit.errors) < bound
        for err, F, A0 in zip(fit.errors, (F1, F2), (Km, De)):
            assert err >= roger_error(K_GRID, F, lags, A0) * (1 - 1e-9)
        # one realisation: x' = R x + E_1 u1' + E_2 u2', both outputs through the same D
        p = 0.4j
        lag = fit.D @ np.linalg.solve(p * np.eye(N) - fit.R, fit.E[1]) * p
        np.testing.assert_allclose(fit.evaluate(p, dataset=1),
                                   fit.A0[1] + fit.A1[1] * p + fit.A2[1] * p**2 + lag, atol=1e-12)


def test_zero_dataset_is_fitted_by_zero():
    """e.g. the morphing-rate matrices of a fixed-span wing."""
    F1, _, Km, _ = theodorsen_data(4, 1, K_GRID)
    fit = fit_minimum_state(K_GRID, [F1, np.zeros_like(F1)], default_lags(4, 2.0), A0=[Km, None])
    assert fit.errors[1] == 0.0 and fit.max_errors[1] == 0.0
    assert not np.any(fit.evaluate(1j * K_GRID, dataset=1))


# --------------------------------------------------------------------------------------
# Options: pinned / fixed terms, weights
# --------------------------------------------------------------------------------------

def test_fixed_terms_per_dataset():
    F1, F2, Km, De = theodorsen_data(3, 2, K_GRID)
    fit = fit_minimum_state(K_GRID, [F1, F2], default_lags(4, 2.0), A0=[Km, None],
                            fix_A1_zero=[False, True], fix_A2_zero=[True, False])
    assert np.all(fit.A0[0] == Km) and np.all(fit.A2[0] == 0) and np.any(fit.A1[0] != 0)
    assert np.all(fit.A1[1] == 0) and np.any(fit.A2[1] != 0) and np.any(fit.A0[1] != 0)
    assert all(a.dtype == float for a in (fit.D, fit.R, *fit.E, *fit.A0, *fit.A1, *fit.A2))


def test_zero_weight_ignores_a_corrupted_point():
    rng = np.random.default_rng(5)
    lags = [0.2, 0.9]
    D0, E0 = rng.standard_normal((3, 2)), rng.standard_normal((2, 3))
    A0, A1, A2 = (rng.standard_normal((3, 3)) for _ in range(3))
    k = np.linspace(0.0, 1.5, 20)
    F = realisation(1j * k, lags, D0, E0, A0, A1, A2)
    F[7] += 10.0
    w = np.ones(k.size)
    w[7] = 0.0
    fit = fit_minimum_state(k, [F], lags, weights=w)
    clean = realisation(1j * k, lags, D0, E0, A0, A1, A2)
    np.testing.assert_allclose(fit.evaluate(1j * k), clean, atol=1e-8)
    assert fit.errors[0] > 0.1            # reported unweighted: the bad point counts
    # per-data-set weights of shape (S, K) are accepted too
    fit2 = fit_minimum_state(k, [F, F], lags, weights=np.vstack([w, w]))
    np.testing.assert_allclose(fit2.evaluate(1j * k, 1), clean, atol=1e-8)


# --------------------------------------------------------------------------------------
# 5. evaluate() and the result object
# --------------------------------------------------------------------------------------

def test_evaluate_reproduces_the_reported_errors():
    F1, F2, Km, De = theodorsen_data(4, 3, K_GRID)
    fit = fit_minimum_state(K_GRID, [F1, F2], default_lags(5, 2.0), A0=[Km, De])
    for s, F in enumerate((F1, F2)):
        G = fit.evaluate(1j * K_GRID, dataset=s)
        assert G.shape == F.shape and np.iscomplexobj(G)
        assert fit.errors[s] == pytest.approx(np.linalg.norm(G - F) / np.linalg.norm(F), rel=1e-10)
        per_k = np.linalg.norm(G - F, axis=(1, 2))
        ref = np.linalg.norm(F, axis=(1, 2)).max()
        assert fit.max_errors[s] == pytest.approx(per_k.max() / ref, rel=1e-10)
        np.testing.assert_array_equal(fit.evaluate(1j * K_GRID[4], dataset=s), G[4])
    assert fit.evaluate(0.5j).shape == (4, 4)
    assert fit.evaluate(np.ones((2, 3)) * 0.5j).shape == (2, 3, 4, 4)
    np.testing.assert_allclose(fit.evaluate(0.0, 1), De, atol=1e-12)   # A0 pinned: F(0)


def test_result_is_frozen_and_stable():
    F1, _, Km, _ = theodorsen_data(3, 0, K_GRID)
    lags = default_lags(3, 2.0)
    fit = fit_minimum_state(K_GRID, [F1], lags, A0=[Km])
    assert isinstance(fit, MinimumStateFit) and fit.n_states == 3
    np.testing.assert_array_equal(fit.R, -np.diag(lags))
    assert np.all(np.linalg.eigvals(fit.R).real < 0)
    np.testing.assert_allclose(np.linalg.norm(fit.D, axis=0), 1.0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        fit.status = "converged"
    with pytest.raises(ValueError):
        fit.D[0, 0] = 1.0
    with pytest.raises(InvalidParameterError):
        fit.evaluate(0.1j, dataset=1)


def test_default_lags():
    np.testing.assert_allclose(default_lags(4, 1.0), 1.7 * (np.arange(1, 5) / 5) ** 2)
    assert np.all(np.diff(default_lags(6, 2.0)) > 0)
    for bad in ((0, 1.0), (2.5, 1.0), (True, 1.0), (3, 0.0), (3, -1.0), (3, np.nan)):
        with pytest.raises(InvalidParameterError):
            default_lags(*bad)


# --------------------------------------------------------------------------------------
# 4. Bad input
# --------------------------------------------------------------------------------------

def _good():
    k = np.linspace(0.0, 1.0, 6)
    F = np.ones((6, 2, 3), dtype=complex)
    return dict(k=k, data=[F], lags=[0.2, 0.8])


@pytest.mark.parametrize("change,field", [
    (dict(lags=[0.2, -0.8]), "lags"),
    (dict(lags=[0.0]), "lags"),
    (dict(lags=[np.nan]), "lags"),
    (dict(lags=[]), "lags"),
    (dict(lags=[[0.1, 0.2]]), "lags"),
    (dict(data=[]), "data"),
    (dict(data=[np.ones((5, 2, 3))]), "data[0].shape"),          # K != len(k)
    (dict(data=[np.ones((6, 2))]), "data[0].shape"),
    (dict(data=[np.ones((6, 2, 3)), np.ones((6, 3, 3))]), "data[1].shape"),   # n differs
    (dict(data=[np.full((6, 2, 3), np.inf)]), "data[0]"),
    (dict(k=[0.0, 0.2, -0.4, 0.6, 0.8, 1.0]), "k"),
    (dict(k=np.zeros(6)), "k"),
    (dict(A0=[np.ones((3, 2))]), "A0[0].shape"),
    (dict(A0=[None, None]), "len(A0)"),
    (dict(A0=[np.ones((2, 3)) * 1j]), "A0[0]"),
    (dict(weights=-np.ones(6)), "weights"),
    (dict(weights=np.ones(5)), "weights.shape"),
    (dict(weights=np.zeros(6)), "weights[0]"),
    (dict(fix_A2_zero=[True, False]), "fix_A2_zero"),
    (dict(fix_A1_zero="yes"), "fix_A1_zero"),
    (dict(max_iter=-1), "max_iter"),
    (dict(max_iter=2.5), "max_iter"),
    (dict(tol=0.0), "tol"),
])
def test_bad_input(change, field):
    args = _good()
    args.update(change)
    with pytest.raises(InvalidParameterError) as info:
        fit_minimum_state(**args)
    assert info.value.field == field
    assert isinstance(info.value, ValueError)


def test_good_input_variants_accepted():
    args = _good()
    fit = fit_minimum_state(args["k"], args["data"][0], args["lags"], A0=np.ones((2, 3)))
    assert fit.errors[0] < 1e-12 and len(fit.E) == 1
