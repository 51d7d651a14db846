"""A Lyapunov function of span and rate, P(L, r) (issue 23, section 1): certificate and proof against references.

References: a one-state model whose LMI is a cubic in the rate with its maximum found here on a
fine grid (the proof must bound it from above and close when it is negative); the LMI matrix
polynomial against the matrices multiplied out directly at random points; the theorem that every
P(L) solution is a P(L, r) solution (P_lo = P_hi), so the minimised bound of P(L, r) on the same
grid can only be smaller; a dense eigenvalue check of the certificate over spans, rates and both
accelerations computed here; and the Lyapunov function integrated along a smooth maneuver with
bounded acceleration (DOP853), which must decrease at the certified decay rate.
"""

from __future__ import annotations

import math
from functools import partial

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import aerostate
from aerostate.errors import InvalidParameterError
from aerostate.lmi import (
    RateCertificate,
    certify,
    certify_rate_dependent,
    prove_rate_dependent,
)
from aerostate.lmi.certificate import solve_grid
from aerostate.lmi.proof import piece_polynomial, pieces
from aerostate.lmi.rate_lyapunov import _solve
from aerostate.lmi.rate_proof import bivariate

FAM = partial(aerostate.asapp, outboard_ea=0.33, spring_gj=1.0)
BOX, DECAY = (0.0, 2.0), 0.1
ACC = 0.5 * math.pi * 2.0 / 0.2           # a half-sine ramp to 2 m/s in 0.2 s


class Toy:
    """One state: ``A(L, r, a) = a0 + c1 r + c2 r^2`` (no span or acceleration dependence)."""

    free_states, omega_ref = 1, 1.0

    def __init__(self, a0: float, c1: float, c2: float):
        self.c = (a0, c1, c2)

    def rate_polynomial(self, L):
        out = np.zeros((4, 1, 1))
        out[:3, 0, 0] = self.c
        return out

    def polynomial(self):
        return np.array([0.0, 1.0]), 0


def _toy_max(toy: Toy, p_lo: float, p_hi: float, rates, acc: float) -> float:
    """max over r and a = +-acc of 2 A P + a dP/dr, with P = p_lo + u (p_hi - p_lo), on 20001 rates."""
    r = np.linspace(*rates, 20001)
    u = (r - rates[0]) / (rates[1] - rates[0])
    A = toy.c[0] + toy.c[1] * r + toy.c[2] * r ** 2
    P = p_lo + u * (p_hi - p_lo)
    return float((2 * A * P + acc * abs(p_hi - p_lo) / (rates[1] - rates[0])).max())


@pytest.mark.parametrize("a0, c1, c2, acc", [(-3.0, 1.0, 0.5, 0.4), (-1.0, -2.0, 1.5, 2.0), (-0.05, 0.3, -0.2, 0.1)])
def test_proof_bounds_a_cubic_in_the_rate_from_above(a0, c1, c2, acc):
    toy, rates = Toy(a0, c1, c2), (-1.0, 2.0)
    P_lo, P_hi = np.full((2, 1, 1), 1.0), np.full((2, 1, 1), 3.0)
    true = _toy_max(toy, 1.0, 3.0, rates, acc)
    proof = prove_rate_dependent(toy, np.array([0.0, 1.0]), P_lo, P_hi, rates, acc, 0.0)
    assert proof.bound >= true - 1e-12
    assert proof.proven == (true < 0)
    if proof.proven:
        assert proof.bound <= 0 and proof.sampled <= true + 1e-12


@pytest.fixture(scope="module")
def model():
    return aerostate.lpv(FAM, 100.0, spans=(6.858, 7.62), modes=3, lags=1, points=3)


def test_matrix_polynomial_is_the_lmi_multiplied_out(model):
    f, g = model.free_states, model.grid
    rng = np.random.default_rng(1)

    def spd():
        X = rng.normal(size=(g.size, f, f))
        return X @ np.swapaxes(X, 1, 2) + f * np.eye(f)

    P_lo, P_hi, rates, acc, decay = spd(), spd(), (-5.0, 3.0), 40.0, 0.7
    knots, degree = model.polynomial()
    k, a, b = pieces(g, np.asarray(knots))[0]
    C, ok = piece_polynomial(model, f, a, b, degree)
    assert ok
    h = g[k + 1] - g[k]
    ta, tb = (a - g[k]) / h, (b - g[k]) / h
    Y = tuple((1 - t) * X[k] + t * X[k + 1] for X in (P_lo, P_hi) for t in (ta, tb))
    S = ((P_lo[k + 1] - P_lo[k]) / h, (P_hi[k + 1] - P_hi[k]) / h)
    M = bivariate(C, Y, S, rates, acc, decay)
    for _ in range(10):
        s, u = rng.random(2)
        v = int(rng.integers(2))
        L, r, aa = a + s * (b - a), rates[0] + u * (rates[1] - rates[0]), (-acc, acc)[v]
        t = (L - g[k]) / h
        lo, hi = (1 - t) * P_lo[k] + t * P_lo[k + 1], (1 - t) * P_hi[k] + t * P_hi[k + 1]
        P = (1 - u) * lo + u * hi
        A = model.A(L, r, aa)[:f, :f]
        direct = (A.T @ P + P @ A + r * ((1 - u) * S[0] + u * S[1]) + aa * (hi - lo) / (rates[1] - rates[0])
                  + 2 * decay * P)
        poly = sum(M[v, i, j] * s ** i * u ** j for i in range(M.shape[1]) for j in range(M.shape[2]))
        assert np.abs(poly - direct).max() <= 1e-12 * np.abs(direct).max()


def test_rate_dependent_bound_is_at_most_the_span_only_bound_on_the_same_grid(model):
    g = model.grid
    span_only = solve_grid(model, BOX, g, DECAY, None, ACC, 1e-6).solver["gamma_min"]
    rate_dep = _solve(model, BOX, g, DECAY, None, ACC, 3, 1e-6, 1.0)
    assert rate_dep["status"] == "feasible"
    assert rate_dep["value"] <= span_only * (1 + 1e-5)


def _dense_max(model, cert, spans: int, rates: int) -> float:
    """Largest eigenvalue of A'P + PA + r dP/dL + a dP/dr + 2 alpha P (unscaled) on a grid of spans x rates
    x the two acceleration bounds, from the model's public A(L, r, a) and the certificate's lyapunov()."""
    f, worst = model.free_states, -np.inf
    for L in np.linspace(cert.grid[0], cert.grid[-1], spans):
        for r in np.linspace(*cert.rates, rates):
            P, dL, dr = cert.lyapunov(L, r)
            for a in (-cert.acceleration, cert.acceleration):
                A = model.A(L, r, a)[:f, :f]
                M = A.T @ P + P @ A + r * dL + a * dr + 2 * cert.decay * P
                worst = max(worst, float(np.linalg.eigvalsh(M)[-1]))
    return worst


@pytest.fixture(scope="module")
def cert(model):
    c = certify(model, rates=BOX, decay=DECAY, gamma=200.0, acceleration=ACC, lyapunov="span_rate",
                check_model=False)
    assert isinstance(c, RateCertificate)
    return c


def test_certificate_is_proven_and_a_dense_check_agrees(model, cert):
    assert cert.feasible and cert.proof == "proven" and cert.worst_margin < 0
    assert cert.solver["solver"] == "clarabel"
    worst = _dense_max(model, cert, 61, 13) / model.omega_ref
    assert worst <= cert.worst_margin + 1e-12            # the proof bounds every sample from above
    lam = [np.linalg.eigvalsh(cert.lyapunov(L, r)[0])[[0, -1]] for L in cert.grid for r in BOX]
    assert max(x[1] for x in lam) / min(x[0] for x in lam) == pytest.approx(cert.gamma_proven, rel=1e-9)
    assert cert.gamma_proven <= 200.0 * (1 + 1e-6)
    assert "rate-dependent" in cert.statement()


def test_lyapunov_function_decreases_along_a_smooth_maneuver(model, cert):
    """Rate r(t) = 1 - cos(pi t / T) in the box with |r'| <= ACC: V(t) exp(2 alpha t) must not grow."""
    f = model.free_states
    T = 0.25                                                  # |r'| = pi / T sin(.) <= ACC
    assert math.pi / T <= ACC
    L0, t_end = cert.grid[0], 0.6

    def rate(t):
        return 1.0 - math.cos(math.pi * t / T), math.pi / T * math.sin(math.pi * t / T)

    def rhs(t, y):
        r, a = rate(t)
        L = min(max(y[0], cert.grid[0]), cert.grid[-1])       # an integrator stage may step a hair outside
        return np.concatenate([[r], model.A(L, r, a)[:f, :f] @ y[1:]])

    P0 = cert.lyapunov(L0, 0.0)[0]
    z0 = np.linalg.eigh(P0)[1][:, 0]                          # the direction V grows most from
    sol = solve_ivp(rhs, (0.0, t_end), np.concatenate([[L0], z0]), method="DOP853", rtol=1e-10, atol=1e-12,
                    dense_output=True)
    assert sol.success and sol.y[0, -1] <= cert.grid[-1]
    ts = np.linspace(0.0, t_end, 201)
    V = []
    for t in ts:
        y = sol.sol(t)
        P = cert.lyapunov(min(y[0], cert.grid[-1]), min(max(rate(t)[0], 0.0), 2.0))[0]
        V.append(float(y[1:] @ P @ y[1:]) * math.exp(2 * DECAY * t))
    assert np.all(np.diff(V) <= 1e-9 * V[0])
    growth = [np.linalg.norm(sol.sol(t)[1:]) for t in ts]
    assert max(growth) <= math.sqrt(cert.gamma_proven) * (1 + 1e-9)


def test_bad_input_is_one_line_naming_the_argument(model, cert):
    with pytest.raises(InvalidParameterError, match="acceleration"):
        certify_rate_dependent(model, BOX, 0.0, check_model=False)
    with pytest.raises(InvalidParameterError, match="rates"):
        certify_rate_dependent(model, (1.0, 1.0), ACC, check_model=False)
    with pytest.raises(InvalidParameterError, match="rate_samples"):
        certify_rate_dependent(model, BOX, ACC, rate_samples=1, check_model=False)
    with pytest.raises(InvalidParameterError, match="lyapunov"):
        certify(model, rates=BOX, acceleration=ACC, lyapunov="rate", check_model=False)
    with pytest.raises(InvalidParameterError, match="rate"):
        cert.lyapunov(7.0, 3.0)


def test_rate_limits_with_p_of_l_and_r_needs_an_acceleration_bound(model):
    with pytest.raises(InvalidParameterError, match="lyapunov"):
        aerostate.rate_limits(model, [100.0], spans=(6.858, 7.62), decay=0.1, amplification=8.4, lyapunov="span_rate",
                              simulate=False, check_model=False)
    with pytest.raises(InvalidParameterError, match="lyapunov"):
        aerostate.rate_limits(model, [100.0], spans=(6.858, 7.62), lyapunov="rate", simulate=False, check_model=False)


@pytest.mark.slow
def test_rate_limits_with_p_of_l_and_r_raise_the_p_of_l_limit():
    """100 m/s, decay 0.1, 8.4x, a 0.02 s ramp, the model's grid: P(L) proves 3.1 m/s of extension, P(L, r) the
    search limit (5 m/s); the certificate at that limit is a proven RateCertificate, rechecked here densely."""
    m = aerostate.lpv(FAM, 100.0, spans=(6.096, 7.62), modes=3, lags=1, points=5)
    kw = dict(spans=(6.096, 7.62), decay=0.1, amplification=8.4, ramp_time=0.02, search_limit=5.0, tolerance=0.5,
              simulate=False, check_model=False, grid_budget=None)
    [span_only] = aerostate.rate_limits(m, [100.0], **kw)
    [both] = aerostate.rate_limits(m, [100.0], lyapunov="span_rate", **kw)
    assert span_only.extension_limit < 5.0
    assert both.extension_limit >= span_only.extension_limit and both.retraction_limit >= span_only.retraction_limit
    assert both.extension_limit == 5.0
    c = both.certificates["extension"]
    assert isinstance(c, RateCertificate) and c.feasible and c.proof == "proven"
    assert c.amplification <= 8.4 * (1 + 1e-9) and "P(L, r)" in both.statement("extension")
    assert _dense_max(m, c, 41, 9) < 0
