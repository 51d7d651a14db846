"""Magnus integrators and the transition matrix against closed forms and a second method."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.linalg import expm

from aerostate.errors import InvalidParameterError
from aerostate.schedule import periodic, ramp, round_trip, sine
from aerostate.timedomain import transition_matrix


def test_commuting_family_matches_the_closed_form():
    """A(t) = f(t) A0 commutes with itself at all times: Phi(T) = expm(A0 int_0^T f)."""
    A0 = np.array([[0.0, 1.0, 0.0], [-9.0, -0.3, 0.5], [0.0, 0.2, -1.0]])
    f = lambda t: 1.0 + 0.5 * np.sin(3.0 * t)  # noqa: E731
    T = 2.0
    integral = T + 0.5 * (1 - np.cos(3.0 * T)) / 3.0
    tr = transition_matrix(lambda t: f(t) * A0, T, 0.01)
    assert tr.success
    assert np.allclose(tr.matrix, expm(integral * A0), atol=1e-10)


def test_time_varying_matches_dop853_and_converges_at_fourth_order():
    """A non-commuting A(t): Magnus against DOP853 on the matrix ODE; error falls like h^4."""
    A = lambda t: np.array([[0.0, 1.0], [-(4.0 + 2.0 * np.sin(t)), -0.1 * t]])  # noqa: E731
    T = 3.0
    ref = solve_ivp(lambda t, y: (A(t) @ y.reshape(2, 2)).ravel(), (0, T), np.eye(2).ravel(), method="DOP853",
                    rtol=1e-12, atol=1e-14).y[:, -1].reshape(2, 2)
    errs = [np.abs(transition_matrix(A, T, h).matrix - ref).max() for h in (0.04, 0.02)]
    assert errs[1] < 1e-6
    assert 12 < errs[0] / errs[1] < 20            # 2^4 = 16


def test_norm_history_is_the_worst_amplification_over_initial_states():
    A = np.array([[-0.1, 5.0], [0.0, -0.2]])      # non-normal: transient growth
    tr = transition_matrix(lambda t: A, 4.0, 0.01)
    sample = np.array([np.linalg.norm(expm(t * A), 2) for t in tr.t])
    assert np.allclose(tr.norms, sample, rtol=1e-10)
    g, t = tr.worst_growth()
    assert g == pytest.approx(sample.max()) and g > 1
    W = np.diag([1.0, 10.0])
    trw = transition_matrix(lambda t: A, 4.0, 0.01, weight=W)
    assert trw.norms[-1] == pytest.approx(np.linalg.norm(W @ expm(4.0 * A) @ np.linalg.inv(W), 2))


def test_bad_input_is_refused():
    with pytest.raises(InvalidParameterError, match="T"):
        transition_matrix(lambda t: np.eye(2), -1.0, 0.1)
    with pytest.raises(InvalidParameterError, match="step"):
        transition_matrix(lambda t: np.eye(2), 1.0, 0.0)


def test_schedules_peaks_and_closure():
    r = ramp(6.096, 7.62, 10.0, smoothing=0.02)
    assert r.peak_rate == 10.0 and r.peak_acceleration == pytest.approx(np.pi / 2 * 10.0 / 0.02)
    t = np.linspace(0, r.duration, 20001)
    assert np.abs(r.acceleration(t)).max() == pytest.approx(r.peak_acceleration, rel=1e-6)
    # the span is the integral of the rate, the rate that of the acceleration
    assert np.trapezoid(r.rate(t), t) == pytest.approx(7.62 - 6.096, rel=1e-7)
    rt = round_trip(6.096, 7.62, 5.0, smoothing=0.05)
    t = np.linspace(0, rt.duration, 40001)
    assert float(rt.span(rt.duration)) == pytest.approx(6.096, abs=1e-12)
    assert np.trapezoid(rt.rate(t), t) == pytest.approx(0.0, abs=1e-9)
    assert np.abs(np.diff(rt.rate(t))).max() < 1e-2        # continuous rate through the turn
    pr = periodic(rt, 3)
    assert pr.duration == pytest.approx(3 * rt.duration)
    assert float(pr.span(rt.duration + 0.3)) == pytest.approx(float(rt.span(0.3)))
    with pytest.raises(InvalidParameterError, match="schedule"):
        periodic(r, 2)                                   # a ramp does not close
    s = sine(6.096, 7.62, 0.8, periods=2)
    t = np.linspace(0, s.duration, 20001)
    assert np.abs(s.rate(t)).max() == pytest.approx(s.peak_rate, rel=1e-6)
    assert np.abs(s.acceleration(t)).max() == pytest.approx(s.peak_acceleration, rel=1e-6)
    assert s.peaks() == (s.peak_rate, s.peak_acceleration)
