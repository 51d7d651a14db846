"""Growth in five norms: the amplitude estimator against closed forms, and every norm at constant span.

Oracles: a damped sinusoid and a chirped one with known growth (the estimator fits the trend of
``ln(y^2 + (ydot/omega)^2)`` with harmonics of its oscillation); at constant span every norm must grow
at the frozen eigenvalue's real part and the flutter mode's modal amplitude exactly as ``exp(lambda T)``;
the multi-norm root finder on functions with known roots.
"""

from __future__ import annotations

from functools import partial

import numpy as np
import pytest

import aerostate
from aerostate.schedule import from_callable
from aerostate.threads import blas_threads
from aerostate.timedomain import NORMS, aero_family, flutter_reference, norm_boundaries, norm_growth, trend_slope


@pytest.mark.parametrize("sigma", [-0.8, 0.0, 0.37])
def test_amplitude_estimator_recovers_a_damped_sinusoid(sigma):
    omega, phase = 70.0, 0.4
    t = np.linspace(0.0, 6 * 2 * np.pi / omega, 1500)
    y = np.exp(sigma * t) * np.cos(omega * t + phase)
    yd = np.exp(sigma * t) * (sigma * np.cos(omega * t + phase) - omega * np.sin(omega * t + phase))
    N = y * y + (yd / omega) ** 2
    growth = 0.5 * trend_slope(t, np.log(N), np.full(t.size, omega), 2)
    assert growth == pytest.approx(sigma, abs=1e-5)
    # over one cycle a straight line through ln N is biased (the oscillation of relative size sigma/omega)
    short = t <= 2 * np.pi / omega
    line = 0.5 * trend_slope(t[short], np.log(N[short]), np.full(short.sum(), omega), 0)
    fit = 0.5 * trend_slope(t[short], np.log(N[short]), np.full(short.sum(), omega), 2)
    assert abs(fit - sigma) < 1e-4 and (sigma == 0.0 or abs(line - sigma) > 10 * abs(fit - sigma))


def test_amplitude_estimator_follows_a_chirp():
    """Frequency drifting by 20 % over the window, amplitude exp(sigma t): the growth is still sigma."""
    sigma, w0, T = 0.25, 60.0, 1.2
    t = np.linspace(0.0, T, 4000)
    omega = w0 * (1 + 0.2 * t / T)
    phi = w0 * (t + 0.1 * t * t / T)
    a = np.exp(sigma * t)
    y, yd = a * np.cos(phi), a * (sigma * np.cos(phi) - omega * np.sin(phi))
    growth = 0.5 * trend_slope(t, np.log(y * y + (yd / omega) ** 2), omega, 2)
    assert growth == pytest.approx(sigma, abs=2e-4)


@pytest.fixture(scope="module")
def small():
    fam = aero_family(partial(aerostate.asapp, outboard_ea=0.33, spring_gj=1.0, elements=(8, 3)), (6.0, 6.3),
                      modes=6, points=5)
    L = float(fam.spans[2])
    return fam, L, flutter_reference(fam, L, 140.0)


def test_constant_span_growth_is_the_frozen_eigenvalue_in_every_norm(small):
    fam, L, ref = small
    sched = from_callable(lambda t: L, duration=0.5, bounds=(L, L))
    with blas_threads(1):
        g = norm_growth(fam, 140.0, sched, ref, step=1e-3)
    lam = np.linalg.eigvals(fam.system(140.0, 1.225).A(L))
    sigma = g.frozen_growth_rate
    assert np.min(np.abs(lam.real - sigma)) < 1e-9                  # the tracked root is an eigenvalue
    assert g.status == "ok" and set(g.growth_rate) == set(NORMS)
    for k, v in g.growth_rate.items():
        assert v == pytest.approx(sigma, abs=0.02), k               # the others modes decay away
    assert np.log(g.modal_amplification) == pytest.approx(sigma * 0.5, abs=1e-6)   # exact: exp(lambda T)
    assert g.endpoint_amplification["action"] == pytest.approx(g.endpoint_amplification["energy"], rel=1e-12)


def test_norm_boundaries_finds_every_root_with_shared_evaluations():
    roots = {"a": 101.3, "b": 99.2, "c": 100.05}
    calls = []

    def f(V):
        calls.append(V)
        return {k: (V - r) * (1 + 0.02 * (V - r)) for k, r in roots.items()}

    nb = norm_boundaries(f, lambda d: d, dict(roots, a=101.0), 100.0, xtol=1e-4)
    assert all(nb.statuses[k] == "boundary" and nb.speeds[k] == pytest.approx(r, abs=1e-4) for k, r in roots.items())
    assert nb.evaluations == len(calls) <= 6
    below = norm_boundaries(lambda V: {"x": V - 10.0}, lambda d: d, {"x": 100.0}, 100.0, widest=(0.6, 1.6))
    assert below.statuses["x"] == "below_range" and below.speeds["x"] is None
