"""Escape past flutter (issue 23, section 3): the minimum retraction (or extension) rate into the stable spans.

References: soundness against an independent simulation (the constant-rate transit at the certified
rate lies in the certified box, so its growth, integrated here by DOP853 on the model's own A(L, r),
stays below B and below the proven amplification, and the simulated minimum is at most the
certified one); the stable span against the frozen eigenvalues on either side of it; a start that
is already stable says so; bad input is one line naming the argument. Extension: on a wing whose
frozen p-k flutter speed rises with span (EA 0.45c over 3.2-3.6 m, checked by p-k here) the same
soundness; on the report's EA 0.33c wing, whose flutter speed falls with span, ``stable_band``
says no stable span where ``escape_rate`` raises, checked against the frozen eigenvalues on the way.
"""

from __future__ import annotations

import math
from functools import partial

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import aerostate
from aerostate.envelope import pk_flutter_table
from aerostate.envelope.escape import escape_rate, stable_band
from aerostate.errors import InvalidParameterError

FAM = partial(aerostate.asapp, outboard_ea=0.33, spring_gj=1.0)
SPANS = (6.858, 7.62)
#: EA 0.45c, spring 100 % GJ: on 3.2-3.6 m its frozen p-k flutter speed rises with span (126.7 to 147.8 m/s).
RISING = partial(aerostate.asapp, outboard_ea=0.45, spring_gj=1.0)
RISING_SPANS = (3.2, 3.6)


@pytest.fixture(scope="module")
def small():
    """125 m/s: between the long span's and the short span's frozen flutter speeds."""
    return aerostate.lpv(FAM, 125.0, spans=SPANS, modes=3, lags=1, points=3)


def transit_dop853(model, start: float, end: float, rate: float) -> float:
    """``max_t |Phi(t, 0)|`` of the constant-rate transit from ``start`` to ``end`` (DOP853, dense in time)."""
    f = int(model.free_states)
    T = abs(end - start) / rate
    sign = 1.0 if end > start else -1.0

    def rhs(t, y):
        L = min(max(start + sign * rate * t, model.grid[0]), model.grid[-1])
        return (np.asarray(model.A(L, sign * rate), dtype=float)[:f, :f] @ y.reshape(f, f)).ravel()

    ts = np.linspace(0.0, T, 2001)
    sol = solve_ivp(rhs, (0.0, T), np.eye(f).ravel(), method="DOP853", rtol=1e-9, atol=1e-12, t_eval=ts)
    return max(float(np.linalg.norm(y.reshape(f, f), 2)) for y in sol.y.T)


def test_certified_minimum_rate_is_sound(small):
    e = escape_rate(small, amplification=5.0, max_rate=30.0, tolerance=1.0, check_model=False)
    assert e.status == "certified" and e.success and e.direction == "retraction"
    worst = [float(np.max(small.frozen_eigenvalues(L).real)) for L in (e.stable_span - 1e-3, e.stable_span + 1e-3)]
    assert worst[0] < 0 < worst[1] and SPANS[0] < e.stable_span < e.start == SPANS[1]
    assert e.simulated is not None and e.simulated <= e.certified + 1e-9          # soundness
    assert e.certified_amplification <= 5.0
    g = transit_dop853(small, e.start, e.stable_span, e.certified)                 # a second method
    assert g == pytest.approx(e.simulated_growth, rel=0.02)
    assert g <= e.certified_amplification * 1.001 and g <= 5.0
    assert "retracting at any rate between" in e.statement()


def test_a_stable_start_says_so(small):
    e = escape_rate(small, start=6.9, amplification=5.0, check_model=False)
    assert e.status == "start_stable" and e.certified == 0.0 and "no escape rate is needed" in e.statement()


def test_bad_input(small):
    with pytest.raises(InvalidParameterError, match="start"):
        escape_rate(small, start=7.9, check_model=False)
    with pytest.raises(InvalidParameterError, match="amplification"):
        escape_rate(small, amplification=1.0, check_model=False)
    with pytest.raises(InvalidParameterError, match="direction"):
        escape_rate(small, direction="sideways", check_model=False)
    with pytest.raises(InvalidParameterError, match="max_rate"):
        escape_rate(small, max_rate=0.0, check_model=False)
    fast = aerostate.lpv(FAM, 150.0, spans=SPANS, modes=3, lags=1, points=3)   # above the short span's flutter
    assert math.isfinite(float(np.max(fast.frozen_eigenvalues(SPANS[0]).real)))
    with pytest.raises(InvalidParameterError, match="speed"):
        escape_rate(fast, amplification=5.0, check_model=False)


def _worst(model, L: float) -> float:
    return float(np.max(model.frozen_eigenvalues(float(L)).real))


def test_an_extension_escape_where_the_flutter_speed_rises_with_span():
    vf = pk_flutter_table(RISING, np.array(RISING_SPANS), np.array([0.0]))[:, 0]
    assert vf[0] < 130.0 < vf[1]                                # p-k: unstable at 3.2 m, stable at 3.6 m
    m = aerostate.lpv(RISING, 130.0, spans=RISING_SPANS, modes=3, lags=1, points=3)
    e = escape_rate(m, start=3.2, direction="extension", amplification=5.0, tolerance=1.0, check_model=False)
    assert e.status == "certified" and e.direction == "extension" and e.start == 3.2
    assert _worst(m, e.stable_span - 1e-3) > 0 > _worst(m, e.stable_span + 1e-3)   # the frozen eigenvalues
    assert all(_worst(m, L) > 0 for L in np.linspace(3.2, e.stable_span - 1e-3, 9))  # unstable on the way
    assert e.simulated is not None and e.simulated <= e.certified + 1e-9            # soundness
    g = transit_dop853(m, e.start, e.stable_span, e.certified)                       # a second method
    assert g == pytest.approx(e.simulated_growth, rel=0.02) and g <= e.certified_amplification * 1.001 <= 5.0 * 1.001
    assert "from 3.2 m: extending at any rate between" in e.statement()
    b = stable_band(m, start=3.2, direction="extension")
    assert b.status == "stable_band" and b.exists and b.stable_span == pytest.approx(e.stable_span, abs=1e-4)
    with pytest.raises(InvalidParameterError, match="speed"):      # the other way: the short end is unstable
        escape_rate(m, start=3.2, direction="retraction", check_model=False)
    assert stable_band(m, start=3.2).status == "no_stable_span"


def test_no_extension_band_on_a_wing_whose_flutter_speed_falls_with_span(small):
    vf = pk_flutter_table(FAM, np.array(SPANS), np.array([0.0]))[:, 0]
    assert vf[0] > 125.0 > vf[1]                                # p-k: stable at the short end only
    assert all(_worst(small, L) > 0 for L in np.linspace(7.55, SPANS[1], 8))   # unstable from 7.55 m to the end
    b = stable_band(small, start=7.55, direction="extension")
    assert b.status == "no_stable_span" and not b.exists and math.isnan(b.stable_span) and b.end == SPANS[1]
    assert b.start_max_real == pytest.approx(_worst(small, 7.55)) and b.end_max_real > 0
    assert "no escape by extension" in b.statement()
    with pytest.raises(InvalidParameterError, match="speed") as exc:
        escape_rate(small, start=7.55, direction="extension", check_model=False)
    assert "by extension" in exc.value.allowed
    assert _worst(small, 7.0) < 0
    e = escape_rate(small, start=7.0, direction="extension", check_model=False)     # a stable start
    assert e.status == "start_stable" and e.certified == 0.0 and stable_band(small, start=7.0).status == "start_stable"
    b = stable_band(small, direction="retraction")                                   # default start: the long end
    assert b.status == "stable_band" and b.start == SPANS[1] and b.end == SPANS[0]
    assert _worst(small, b.stable_span - 1e-3) < 0 < _worst(small, b.stable_span + 1e-3)
    with pytest.raises(InvalidParameterError, match="points"):
        stable_band(small, points=1)
    with pytest.raises(InvalidParameterError, match="direction"):
        stable_band(small, direction="up")
