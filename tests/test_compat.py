"""Result conventions and one release of backward compatibility (issue 19).

Statuses are snake_case words and the success flag is ``.success``; results that used to be
dicts or tuples are frozen dataclasses, and the old spellings still work for one release with a
``DeprecationWarning``. The mechanical energy, written once, is checked against a hand calculation.
"""

from __future__ import annotations

import inspect
import pickle
import warnings
from dataclasses import replace

import numpy as np
import pytest

import aerostate
from aerostate.compat import LegacyTuple, Status, renamed_parameter
from aerostate.errors import InvalidParameterError
from aerostate.schedule import ramp
from aerostate.structure.morphing import StructuralCoefficients, mechanical_energy
from aerostate.timedomain import SimulationOptions, matrix_family, simulate


def _section(length: float = 1.0) -> aerostate.Section:
    return aerostate.Section(length=length, elements=4, chord=0.1, mass=1.0, pitch_inertia=0.02, elastic_axis=0.5,
                             center_of_gravity=0.6, EI=1.0, GJ=0.5, telescoping=True)


def _family(L: float) -> aerostate.Wing:
    return aerostate.Wing(sections=(replace(_section(), length=L),))


def test_a_status_is_a_word_that_still_equals_its_old_integer_for_one_release():
    ok, bad = Status("ok", 0), Status("step_too_large", 1)
    assert ok == "ok" and bad != "ok" and isinstance(ok, str) and str(bad) == "step_too_large"
    assert {ok: 1}["ok"] == 1 and repr(bad) == "'step_too_large'"             # hashes and prints as the word
    with pytest.warns(DeprecationWarning, match="status 'step_too_large' with the integer 1"):
        assert bad == 1
    with pytest.warns(DeprecationWarning):
        assert not ok == 1 and ok != 1 and ok == np.int64(0)
    again = pickle.loads(pickle.dumps(bad))
    assert again == "step_too_large" and again.code == 1


def test_magnus_statuses_are_words():
    from aerostate.timedomain import magnus4, transition_matrix

    A = np.array([[0.0, 1.0], [-4.0, 0.0]])
    fine = magnus4(lambda t: A, np.array([1.0, 0.0]), 1.0, 0.01)
    def changing(t: float) -> np.ndarray:                  # A(t) that does not commute with itself
        return np.array([[0.0, 1.0 + 50.0 * t], [-4.0, 0.0]])

    coarse = transition_matrix(changing, 1.0, 0.5)       # fast-changing at a coarse step: the guard trips
    assert transition_matrix(changing, 1.0, 1e-3).status == "ok"
    assert fine.status == "ok" and fine.success
    assert coarse.status == "step_too_large" and not coarse.success and "reduce the step" in coarse.message


def test_mechanical_energy_against_a_hand_calculation():
    # M = diag(2, 1), H1 = [[0, 1], [0, 0]], R2 = I, K_s = diag(4, 9); q = (1, 2), qdot = (3, -1), r = 0.5:
    # T = 1/2 (2*9 + 1) + r * 3 * 2 + 1/2 r^2 (1 + 4) = 9.5 + 3 + 0.625, U = 1/2 (4 + 36) = 20
    m = StructuralCoefficients(mass=np.diag([2.0, 1.0]), damping_rate=np.zeros((2, 2)),
                               stiffness=np.diag([4.0, 9.0]), stiffness_rate2=np.zeros((2, 2)),
                               stiffness_accel=np.zeros((2, 2)), coupling=np.array([[0.0, 1.0], [0.0, 0.0]]),
                               coupling_quadratic=np.eye(2))
    q, qd = np.array([1.0, 2.0]), np.array([3.0, -1.0])
    assert float(mechanical_energy(m, q, qd, 0.5)) == pytest.approx(33.125, rel=1e-15)
    # columns are instants, and one set of matrices per instant: each instant as alone
    stacked = StructuralCoefficients.from_stack(np.stack([np.stack([getattr(m, k) * s for k in m.keys()])
                                                          for s in (1.0, 2.0)]))
    both = mechanical_energy(stacked, np.column_stack([q, q]), np.column_stack([qd, qd]), np.array([0.5, 0.5]))
    assert both == pytest.approx([33.125, 66.25], rel=1e-15)


def test_structural_matrices_are_attributes_and_the_old_dict_lookup_warns():
    fam = matrix_family(_family, (1.0, 1.2), points=5)
    m = fam(1.1)
    assert isinstance(m, StructuralCoefficients) and "mass" in m
    assert m.mass.shape == (fam.size, fam.size) and np.allclose(m.mass, m.mass.T)
    with pytest.warns(DeprecationWarning, match=r"StructuralCoefficients\['stiffness'\]"):
        assert m["stiffness"] is m.stiffness
    with pytest.raises(KeyError):
        m["not_a_matrix"]


def test_rate_matrices_are_structural_rates_with_aerodynamics():
    from aerostate.model import RateMatrices, rate_matrices
    from aerostate.structure.morphing import StructuralRates, structural_rates

    wing = _family(1.1)
    rm, st = rate_matrices(wing), structural_rates(wing)
    assert isinstance(rm, StructuralRates) and isinstance(rm, RateMatrices)
    for k in ("mass", "damping_rate", "stiffness_rate2", "axial", "bending_stiffness"):
        assert np.array_equal(getattr(rm, k), getattr(st, k))
    basis = np.linalg.qr(np.random.default_rng(0).standard_normal((rm.mass.shape[0], 3)))[0]
    small = rm.project(basis)
    assert np.allclose(small.mass, basis.T @ rm.mass @ basis)
    assert np.allclose(small.aero.noncirc_mass, basis.T @ rm.aero.noncirc_mass @ basis)


def test_a_renamed_keyword_still_works_with_a_warning():
    @renamed_parameter("family", "fam")
    def f(fam, speed):
        return fam, speed

    assert f(1, 2) == (1, 2)
    with pytest.warns(DeprecationWarning, match=r"f\(family=...\) is deprecated.*f\(fam=...\)"):
        assert f(family=1, speed=2) == (1, 2)
    with pytest.raises(TypeError, match="old spelling"):
        f(fam=1, family=1, speed=2)
    for func in (aerostate.simulate, aerostate.floquet, aerostate.adiabatic_slopes):
        assert next(iter(inspect.signature(func).parameters)) == "fam", func
    with pytest.warns(DeprecationWarning, match=r"aerostate\.simulate\(family=...\).*aerostate\.simulate\(fam=...\)"), \
            pytest.raises(InvalidParameterError, match="schedule"):
        aerostate.simulate(family=_family, speed=120.0, schedule="not a schedule")


def test_a_tuple_result_unpacks_with_a_warning():
    from aerostate.timedomain import ManeuverBoundary

    b = ManeuverBoundary("boundary", 131.5, 6, "amplification 1 at 131.5 m/s", None)
    assert isinstance(b, LegacyTuple)
    with pytest.warns(DeprecationWarning, match="unpacking ManeuverBoundary"):
        status, speed = b
    assert (status, speed) == ("boundary", 131.5)


def test_simulation_options_keep_the_keyword_api_and_refuse_what_they_do_not_know():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        opt = SimulationOptions(method="magnus4", step=1e-3)
    assert replace(opt, step=2e-3).step == 2e-3 and opt.method == "magnus4"
    with pytest.raises(InvalidParameterError, match="step"):
        SimulationOptions(method="magnus4")
    with pytest.raises(InvalidParameterError, match="step"):
        SimulationOptions(step=1e-3)                         # DOP853 chooses its own steps
    with pytest.raises(InvalidParameterError, match="magnus4 integrates free responses"):
        SimulationOptions(method="magnus4", step=1e-3, torque=np.sin)
    with pytest.raises(InvalidParameterError, match="keyword.*rtoll.*simulate takes"):
        simulate(None, 120.0, ramp(6.3, 6.4, 10.0), rtoll=1e-6)
    with pytest.raises(InvalidParameterError, match="options"):
        simulate(None, 120.0, ramp(6.3, 6.4, 10.0), options={"method": "RK45"})
