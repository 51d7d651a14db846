"""Closed loops of the LPV model are closed loops everywhere: A - B K at any span, and python-control agrees."""

from dataclasses import replace
from functools import partial

import control
import numpy as np
import pytest

import aerostate
from aerostate.errors import InvalidParameterError

FAM = partial(aerostate.asapp, outboard_ea=0.33, elements=(8, 4))


@pytest.fixture(scope="module")
def open_loop():
    return aerostate.lpv(FAM, 110.0, spans=(6.096, 6.858), modes=2, lags=1, points=3)


def _gain(m, scale=1.0):
    rng = np.random.default_rng(3)
    return scale * rng.normal(size=(1, m.free_states))


@pytest.mark.parametrize("kind", ["constant", "grid", "callable"])
def test_closed_loop_A_is_A_minus_BK_at_grid_and_mid_spans(open_loop, kind):
    m = open_loop
    K0 = _gain(m, 20.0)
    K = {"constant": K0, "grid": np.stack([K0 * (1 + 0.1 * j * j) for j in range(m.grid.size)]),
         "callable": lambda L: K0 * (1 + (L - 6.096))}[kind]
    cl = m.with_feedback(K, input="torque")
    mids = 0.5 * (m.grid[1:] + m.grid[:-1])
    # the expected gain, not by the code's interpolation: a grid gain is the given gain at a grid span
    # and, piecewise linear, the mean of its two neighbours mid-way
    spans = np.concatenate([m.grid, mids] + ([] if kind == "grid" else [[6.3]]))
    if kind == "grid":
        expected = list(K) + [0.5 * (K[j] + K[j + 1]) for j in range(m.grid.size - 1)]
    else:
        expected = [K0 if kind == "constant" else K(L) for L in spans]
    for L, KL in zip(spans, expected, strict=True):
        Kfull = np.hstack([KL, np.zeros((1, m.size - m.free_states))])
        for r in (0.0, 4.0, -7.0):
            expect = m.A(L, r, 30.0) - m.B(L)[:, [1]] @ Kfull
            assert np.allclose(cl.A(L, r, 30.0), expect, rtol=1e-12, atol=1e-9 * np.abs(expect).max())
            assert np.allclose(cl.at(L, r).A, m.at(L, r).A - m.B(L)[:, [1]] @ Kfull, atol=1e-9 * np.abs(expect).max())
    assert cl.outputs[-1] == "u_torque"
    assert np.allclose(cl.C(6.3)[-1], -cl.feedback.K(6.3)[0])        # the command output is -K z


def test_replace_of_the_grid_rebuilds_the_interpolation(open_loop):
    """The earlier trap: dataclasses.replace(model, coefficients_grid=...) kept the old splines.
    The grids now live in the model's one source; replacing them there rebuilds the splines."""
    m = open_loop
    new = m.coefficients_grid.copy()
    new[:, 0] *= 2.0
    m2 = replace(m, source=replace(m.source, coefficients=new))
    L = 0.5 * (m.grid[0] + m.grid[1])
    assert np.allclose(m2.rate_polynomial(L)[0], 2.0 * m.rate_polynomial(L)[0])


def test_a_closed_loop_has_no_grids_to_replace_silently(open_loop):
    """A closed loop evaluates through its feedback: its grids are computed, not stored, so a
    replace of them is an error instead of being ignored (the circle of lpvmodel <-> feedback)."""
    m = open_loop
    K = np.zeros((1, m.free_states))
    K[0, 2] = 30.0
    cl = m.with_feedback(K)
    with pytest.raises(TypeError):
        replace(cl, coefficients_grid=cl.coefficients_grid * 0.0)
    L = 0.5 * (m.grid[0] + m.grid[1])
    assert cl.source is cl.feedback and cl.open_loop is m
    Bu = m.B(L)[:, [m.inputs.index("torque")]]
    Kz = np.pad(K, ((0, 0), (0, m.size - m.free_states)))
    assert np.allclose(cl.coefficients_grid[1, 0], m.A(float(m.grid[1])) - m.B(float(m.grid[1]))[:, [1]] @ Kz)
    assert np.allclose(cl.A(L), m.A(L) - Bu @ Kz)


@pytest.mark.parametrize("bad, words", [
    (np.array([[1j] * 12]), "complex"),
    ("abc", "array of real numbers"),
    ([[1.0, 2.0], [3.0]], "array of real numbers"),
])
def test_a_gain_that_is_not_real_numbers_is_refused_naming_the_controller(open_loop, bad, words):
    with pytest.raises(InvalidParameterError) as info:
        open_loop.with_feedback(bad)
    assert info.value.field == "controller" and words in str(info.value)


def test_dynamic_controller_matches_python_control_feedback(open_loop):
    """A first-order controller on the tip twist: closed-loop poles at a frozen span equal control.feedback's."""
    m = open_loop
    ctrl = control.ss([[-30.0]], [[1.0]], [[2.0e4]], [[5.0e3]])          # twist -> torque
    cl = m.with_feedback(ctrl, input="torque", measurements=("tip_twist",))
    L, r = 6.5, 2.0
    plant = m.at(L, r)
    iu, iy = plant.input_labels.index("torque"), plant.output_labels.index("tip_twist")
    ref = control.feedback(plant[iy, iu], ctrl)                            # negative feedback
    poles_ref = np.sort_complex(ref.poles())
    poles = np.sort_complex(np.linalg.eigvals(cl.A(L, r)))
    assert poles.size == poles_ref.size == m.size + 1
    assert np.allclose(poles, poles_ref, rtol=1e-8, atol=1e-8)
    assert cl.free_states == m.free_states + 1 and cl.states[m.free_states] == "xc1"


def test_static_output_feedback_equals_the_state_feedback_it_implies(open_loop):
    m = open_loop
    Dc = np.array([[3.0e3, -1.0e2]])
    meas = ("tip_twist", "tip_plunge")
    dyn = m.with_feedback(control.ss(np.zeros((0, 0)), np.zeros((0, 2)), np.zeros((1, 0)), Dc), measurements=meas)
    rows = [m.outputs.index(y) for y in meas]
    sf = m.with_feedback(lambda L: Dc @ m.C(L)[rows], input="torque")
    for L in (6.096, 6.4, 6.858):
        assert np.allclose(dyn.A(L, 1.0), sf.A(L, 1.0), rtol=1e-12, atol=1e-6)


def test_certify_takes_the_closed_loop(open_loop):
    cl = open_loop.with_feedback(np.zeros((1, open_loop.free_states)))
    c_open = aerostate.certify(open_loop, rates=(0.0, 1.0), gamma=1e3, check_model=False)
    c_cl = aerostate.certify(cl, rates=(0.0, 1.0), gamma=1e3, check_model=False)
    # a zero gain changes nothing: the same certificate (feasible here), the same proven bound and P
    assert c_open.status == c_cl.status == "feasible", (c_open.message, c_cl.message)
    assert c_cl.gamma_proven == pytest.approx(c_open.gamma_proven, rel=1e-6)
    assert c_cl.solver["grid_margin"] == pytest.approx(c_open.solver["grid_margin"], rel=1e-6, abs=1e-9)
    P_open, _ = c_open.lyapunov(6.5)
    P_cl, _ = c_cl.lyapunov(6.5)
    assert np.allclose(P_cl, P_open, rtol=1e-6, atol=1e-9 * np.abs(P_open).max())


def test_bad_controllers_are_refused(open_loop):
    m = open_loop
    with pytest.raises(InvalidParameterError, match="input"):
        m.with_feedback(np.zeros((1, m.free_states)), input="aileron")
    with pytest.raises(InvalidParameterError, match="shape"):
        m.with_feedback(np.zeros((1, 3)))
    with pytest.raises(InvalidParameterError, match="measurements"):
        m.with_feedback(control.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]]))
    with pytest.raises(InvalidParameterError, match="closed loop"):
        m.with_feedback(np.zeros((1, m.free_states))).with_feedback(np.zeros((1, m.free_states)))


def test_a_frozen_lpv_model_says_where_it_came_from_and_keeps_it_when_sliced(open_loop):
    L = float(0.5 * (open_loop.grid[0] + open_loop.grid[1]))
    sys = open_loop.at(L, 2.0)
    info = sys.aerostate
    assert (info.span, info.rate, info.closed_loop, info.coordinates) == (L, 2.0, False, "lpv_energy")
    assert np.allclose(sys.A, open_loop.A(L, 2.0))
    sub = sys["tip_twist", "torque"]
    assert sub.aerostate is info and sub.state_labels == sys.state_labels
    K = np.zeros((1, open_loop.free_states))
    assert open_loop.with_feedback(K).at(L).aerostate.closed_loop
