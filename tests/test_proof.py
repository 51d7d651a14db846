"""A certificate is a proof, not a sample (issue 23, section 0): aerostate.lmi.prove against references.

References: closed-form matrix polynomials whose maximum between samples is known; dense
eigenvalue checks computed here (thousands of spans at every rate vertex), which a proven
bound must never be below; the LMI re-evaluated with the stated proven decay; and the case an
independent recheck found (a certificate violating its LMI between the dense check's samples).
"""

from __future__ import annotations

from functools import partial

import numpy as np
import pytest

import aerostate
from aerostate.lmi import certify, prove, rate_vertices
from aerostate.lmi.proof import proven_decay

FAM = partial(aerostate.asapp, outboard_ea=0.33, spring_gj=1.0)


class Toy:
    """A 1-state 'model' with ``A0(L) = a(L)`` a polynomial of known degree: the LMI matrix at
    ``P = 1``, rate 0 and decay 0 is ``2 a(L)``, so its maximum over the span is known in closed form."""

    free_states, omega_ref = 1, 1.0

    def __init__(self, coefficients, knots=(0.0, 1.0)):
        self.c = np.asarray(coefficients, dtype=float)   # a(L) = sum c_i L^i
        self.knots = np.asarray(knots, dtype=float)

    def rate_polynomial(self, L):
        out = np.zeros((4, 1, 1))
        out[0, 0, 0] = np.polynomial.polynomial.polyval(L, self.c)
        return out

    def polynomial(self):
        return self.knots, self.c.size - 1


def _parabola(peak, width, at):
    """Coefficients of ``peak - width (L - at)^2``."""
    return [peak - width * at ** 2, 2 * width * at, -width]


def test_a_violation_between_the_samples_is_caught():
    """``2 a(L)`` peaks at +0.001 at L = 0.3 but is negative at every cell centre of 8 cells: a
    sampled check passes, the proof does not, and its bound lies above the true maximum."""
    toy = Toy(_parabola(0.0005, 50.0, 0.3))
    centres = (np.arange(8) + 0.5) / 8
    assert max(2 * np.polynomial.polynomial.polyval(centres, toy.c)) < 0
    p = prove(toy, np.array([0.0, 1.0]), np.ones((2, 1, 1)), (0.0, 0.0), 0.0, 0.0, tight=True)
    assert p.status == "not_proven" and p.failing == (0,)
    assert p.bound >= 0.001 and p.bound < 0.0011        # above the true maximum, and tight
    assert p.sampled <= 0.001


def test_a_negative_polynomial_is_proven_with_a_bound_above_its_maximum():
    toy = Toy(_parabola(-0.002, 50.0, 0.37) + [0.01])    # a cubic: -0.002 - 50 (L - 0.37)^2 + 0.01 L^3
    L = np.linspace(0.0, 0.5, 20001)
    true_max = float(max(2 * np.polynomial.polynomial.polyval(L, toy.c)))
    p = prove(toy, np.array([0.0, 0.5]), np.ones((2, 1, 1)), (0.0, 0.0), 0.0, 0.0)
    assert true_max < 0 and p.status == "proven"
    assert true_max <= p.bound < 0


def test_a_model_whose_form_is_unknown_is_not_claimed_proven():
    class Wrong(Toy):
        def polynomial(self):
            return self.knots, 1                          # claims linear, is quadratic

    p = prove(Wrong(_parabola(-1.0, 5.0, 0.5)), np.array([0.0, 1.0]), np.ones((2, 1, 1)), (0.0, 0.0), 0.0, 0.0)
    assert p.status == "unknown_form" and not p.proven


@pytest.fixture(scope="module")
def small():
    return aerostate.lpv(FAM, 100.0, spans=(6.096, 6.858), modes=2, lags=1, points=3)


def _dense(model, grid, P, rates, acceleration, decay, per_interval=400):
    """Largest scaled eigenvalue at every rate-triangle vertex and acceleration, ``per_interval`` spans per interval."""
    f, w = model.free_states, model.omega_ref
    accs = (0.0,) if acceleration == 0 else (-acceleration, acceleration)
    worst = -np.inf
    for k in range(grid.size - 1):
        h = grid[k + 1] - grid[k]
        S = (P[k + 1] - P[k]) / h
        for t in np.linspace(0.0, 1.0, per_interval):
            Pk = (1 - t) * P[k] + t * P[k + 1]
            c = model.rate_polynomial(grid[k] + t * h)[:, :f, :f]
            for v1, v2 in rate_vertices(*rates):
                for a in accs:
                    A = c[0] + v1 * c[1] + v2 * c[2] + a * c[3]
                    M = A.T @ Pk + Pk @ A + v1 * S + 2 * decay * Pk
                    worst = max(worst, float(np.linalg.eigvalsh(0.5 * (M + M.T) / w)[-1]))
    return worst


def test_a_certificate_is_proven_and_its_bound_lies_above_a_dense_check(small):
    c = certify(small, (-3.0, 0.0), decay=0.5, gamma=1e3, acceleration=20.0, check_model=False)
    assert c.status == "feasible" and c.proof == "proven" and c.decay_proven == 0.5
    dense = _dense(small, c.grid, c.P, c.rates, c.acceleration, c.decay)
    assert dense <= c.worst_margin < 0


def test_the_decay_stated_as_proven_holds_where_the_asked_one_does_not(small):
    """A P certified for decay 0.5 is asked for decay 5: the bound is positive, and the decay it
    says it proves makes the LMI negative at a dense check computed here."""
    c = certify(small, (-3.0, 0.0), decay=0.5, gamma=1e3, check_model=False)
    p = prove(small, c.grid, c.P, c.rates, 0.0, 5.0, tight=True)
    assert p.status == "not_proven" and p.bound > 0
    assert p.decay_proven < 5.0                       # the closed form: rigorous, conservative
    d = proven_decay(small, c.grid, c.P, c.rates, 0.0, 5.0)
    assert 0.5 - 0.02 * 5.0 <= d < 5.0               # P was certified for 0.5: that, to the bisection's tolerance
    assert _dense(small, c.grid, c.P, c.rates, 0.0, d, per_interval=200) < 0
    assert _dense(small, c.grid, c.P, c.rates, 0.0, 5.0, per_interval=50) > 0


@pytest.mark.slow
def test_the_certificate_found_violating_its_lmi_is_refused_or_reproven():
    """Issue 23: at 100 m/s, decay 2.0, gamma 1055, the 17-span model's retraction box (-39.8, 0)
    was certified while its LMI was +0.0016 between the dense check's samples (found at 16 per
    interval). Now it is either refused, stating the decay it does prove, or proven everywhere."""
    m = aerostate.lpv(FAM, 100.0, points=17)
    c = certify(m, (-39.8, 0.0), decay=2.0, gamma=1055.0, check_model=False)
    if c.feasible:
        assert c.proof == "proven" and _dense(m, c.grid, c.P, c.rates, 0.0, 2.0, per_interval=64) < 0
    else:
        assert c.status == "infeasible" and "not proven between the samples" in c.message
        assert c.decay_proven < 2.0 and "proves" in c.message
