"""Norm-independent measures: Floquet multipliers of periodic morphing and round trips back to the same span.

Oracles: at constant span the monodromy is ``expm(A T)`` (multipliers ``exp(lambda T)``, closed form); for
slow morphing the flutter multiplier tends to ``exp(int lambda0 dt)`` (adiabatic averaging: the first-order
rate terms integrate to zero over a closed cycle), and its boundary to the airspeed where the time average of
the frozen real part vanishes; for a fast, small wave the Floquet exponents tend to the eigenvalues of the
averaged system; the round-trip amplification of the flutter mode has no first-order rate term (fit over
four rates), and its boundary changes by O(r^2).
"""

from __future__ import annotations

from functools import partial

import numpy as np
import pytest
import scipy.linalg

import aerostate
from aerostate.errors import InvalidParameterError
from aerostate.schedule import from_callable, ramp, round_trip
from aerostate.studies.timedomain.periodic import round_trip_schedule
from aerostate.threads import blas_threads
from aerostate.timedomain import (adiabatic_profile, aero_family, averaged_system, floquet, flutter_reference,
                                  maneuver_step, norm_boundaries, norm_growth)

SMALL = partial(aerostate.asapp, outboard_ea=0.33, spring_gj=1.0, elements=(8, 3))


@pytest.fixture(scope="module")
def small():
    fam = aero_family(SMALL, (6.096, 7.62), modes=6, points=13)
    return fam, flutter_reference(fam, 6.111, 138.5)


def test_constant_span_multipliers_are_exp_lambda_t(small):
    fam, ref = small
    L, T = float(fam.spans[4]), 0.3
    res = floquet(fam, 125.0, from_callable(lambda t: L, duration=T, bounds=(L, L)), reference=ref)
    free, _ = fam.system(125.0, 1.225).free()
    A = free.A(L)
    assert res.success and np.allclose(res.monodromy, scipy.linalg.expm(A * T), rtol=1e-9, atol=1e-12)
    lam = np.linalg.eigvals(A)
    assert res.spectral_radius == pytest.approx(np.exp(lam.real.max() * T), rel=1e-9)
    assert np.sort(np.abs(res.multipliers)) == pytest.approx(np.sort(np.exp(lam.real * T)), rel=1e-6,
                                                             abs=1e-9 * res.spectral_radius)


def test_floquet_needs_one_closed_period(small):
    fam, _ = small
    with pytest.raises(InvalidParameterError, match="one period"):
        floquet(fam, 120.0, ramp(6.2, 6.5, 2.0))
    with pytest.raises(InvalidParameterError, match="speed"):
        floquet(fam, -1.0, round_trip(6.2, 6.5, 2.0, smoothing=0.01))


def test_slow_triangle_tends_to_the_span_averaged_frozen_growth(small):
    """Triangle waves over the whole span range at 1, 2, 4 m/s: the flutter multiplier's exponent against the
    time average of Re lambda0 over the period; the gap falls like r^2 (adiabatic averaging)."""
    fam, ref = small
    V = 128.0
    prof = adiabatic_profile(fam, ref, np.linspace(120.0, 136.0, 9), reference_speed=128.0)
    gaps = []
    for r in (1.0, 2.0, 4.0):
        sched = round_trip(6.096, 7.62, r, smoothing=0.1 * 1.524 / r)
        res = floquet(fam, V, sched, reference=ref, step=maneuver_step(r))
        exponent = np.log(abs(res.flutter_multiplier)) / sched.duration
        average = prof.schedule_log_amplification(V, sched) / sched.duration      # first order: norm-free, r-free
        assert res.success and abs(res.flutter_multiplier) == pytest.approx(res.spectral_radius, rel=1e-9)
        gaps.append(abs(exponent - average))
    assert gaps[0] < 5e-3 and gaps[1] / gaps[0] > 2.5 and gaps[2] / gaps[1] > 2.5      # ~ r^2


def test_fast_small_wave_tends_to_the_averaged_system(small):
    """Triangle waves of shrinking span excursion at 2 m/s (periods of 0.4 down to 0.1 flutter cycles): the
    Floquet exponents approach the eigenvalues of the averaged system A_bar (first Magnus term), like T^2."""
    fam, ref = small
    free, _ = fam.system(130.0, 1.225).free()
    errors = []
    for dL in (0.04, 0.02, 0.01):
        sched = round_trip(6.858 - dL / 2, 6.858 + dL / 2, 2.0, smoothing=0.1 * dL / 2.0)
        res = floquet(fam, 130.0, sched, reference=ref, step=sched.duration / 64)
        lam = np.linalg.eigvals(averaged_system(free, sched))
        mu = np.exp(lam * sched.duration)
        i = int(np.argmin(np.abs(mu - res.flutter_multiplier)))
        errors.append(abs(np.log(abs(res.flutter_multiplier)) / sched.duration - lam[i].real))
    assert errors[-1] < 1e-3 and errors[0] / errors[1] > 3 and errors[1] / errors[2] > 3


def test_round_trip_has_no_first_order_rate_term(small):
    """|r| ln A(r) of the flutter mode's round-trip amplification at a fixed airspeed, at r = +-2, +-4 m/s (sign:
    first leg): the term linear in r vanishes; the intercept is the first-order value 2 int sigma0 dL."""
    fam, ref = small
    V = 128.0
    prof = adiabatic_profile(fam, ref, np.linspace(120.0, 136.0, 9), reference_speed=128.0)
    rates = np.array([-4.0, -2.0, 2.0, 4.0])
    y, first = [], []
    with blas_threads(1):
        for r in rates:
            sched = round_trip_schedule(r, (6.096, 7.62), 0.1)
            g = norm_growth(fam, V, sched, ref, step=maneuver_step(r))
            y.append(abs(r) * np.log(g.modal_amplification))
            first.append(abs(r) * prof.schedule_log_amplification(V, sched))
    c2, c1, c0 = np.polyfit(rates, y, 2)
    one_way = abs(r) * abs(np.log(norm_growth(fam, V, ramp(6.096, 7.62, 4.0, smoothing=0.038), ref,
                                              step=maneuver_step(4.0)).endpoint_amplification["tip_plunge"]))
    assert c0 == pytest.approx(np.mean(first), rel=0.02)
    assert abs(c1) < 0.02 * one_way                      # a one-way measure has a first-order term of this size


@pytest.mark.slow
def test_round_trip_boundary_is_flat_to_first_order():
    """Default model, EA 0.33c, GJ 100 %: round-trip boundaries at +-1, +-2, +-3, +-5 m/s; the fitted
    V(r) = V0 + b r + c r^2 has |b| far below the one-way local slopes (0.18-1.19 m/s per m/s) and V0 at the
    first-order (span-averaged) value."""
    fam = aero_family(partial(aerostate.asapp, outboard_ea=0.33, spring_gj=1.0), (5.805, 7.62))
    v0 = aerostate.flutter(aerostate.asapp(6.111, 0.33, 1.0)).flutter_speed
    ref = flutter_reference(fam, 6.111, 1.01 * v0)
    prof = adiabatic_profile(fam, ref, np.linspace(0.85, 1.05, 9) * v0, reference_speed=1.01 * v0)
    rates = (-5.0, -3.0, -2.0, -1.0, 1.0, 2.0, 3.0, 5.0)
    V = []
    with blas_threads(1):
        for r in rates:
            sched = round_trip_schedule(r, (6.096, 7.62), 0.1)
            pred = prof.schedule_boundary(sched, "modal", endpoint=True)
            nb = norm_boundaries(lambda s: norm_growth(fam, s, sched, ref, step=maneuver_step(r)),
                                 lambda g: {"modal": np.log(g.modal_amplification)}, {"modal": pred}, v0, xtol=0.002)
            V.append(nb.speeds["modal"])
    c, b, v00 = np.polyfit(rates, V, 2)
    assert abs(b) < 0.01 and v00 == pytest.approx(prof.average_boundary(6.096, 7.62), abs=0.03)
    assert np.abs(np.array(V) - np.polyval([c, b, v00], rates)).max() < 0.02
