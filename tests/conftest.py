"""Shared fixtures and independent reference solvers for the validation suite.

Everything here is written from the physics (docs/model.md sections 1-2), not from the
library's code, so that the tests compare aerostate against a second method:

* :func:`exact_frequencies` solves the continuous coupled bending-torsion cantilever
  (Euler-Bernoulli bending, St-Venant torsion, static unbalance ``S``) exactly, by a
  transfer matrix ``expm(A(omega) L)`` per section and a rigid chordwise rib at each
  section junction. It reproduces the published exact Goland frequencies 48.15 /
  95.70 / 243.7 / 347.6 rad/s (checked in test_structure.py), which validates it as
  an oracle for wings without published numbers.

Helpers are exposed as fixtures because the suite runs with ``--import-mode=importlib``
(tests cannot import conftest as a module).
"""

from __future__ import annotations

import dataclasses
import numpy as np
import pytest
import scipy.linalg
from scipy.optimize import brentq

import aerostate

# Goland wing (docs/model.md section 8, paper Table 1)
GOLAND_DATA = dict(length=6.096, chord=1.8288, mass=35.71, pitch_inertia=8.64, elastic_axis=0.33,
                   center_of_gravity=0.43, EI=9.77e6, GJ=9.87e5)


# --------------------------------------------------------------------------------------
# Exact continuous coupled bending-torsion cantilever (transfer matrix)
# --------------------------------------------------------------------------------------

def _field_matrix(omega: float, s: aerostate.Section) -> np.ndarray:
    """State y = [h, h', h'', h''', alpha, alpha'] on the section's own elastic axis.

    Harmonic free vibration (h down, alpha nose up, T' = 1/2 m hdot^2 + S hdot alphadot
    + 1/2 I alphadot^2):
        EI h'''' = omega^2 (m h + S alpha)
        GJ alpha'' = -omega^2 (S h + I alpha)
    """
    w2 = omega * omega
    A = np.zeros((6, 6))
    A[0, 1] = A[1, 2] = A[2, 3] = A[4, 5] = 1.0
    A[3, 0] = w2 * s.mass / s.EI
    A[3, 4] = w2 * s.static_moment / s.EI
    A[5, 4] = -w2 * s.pitch_inertia / s.GJ
    A[5, 0] = -w2 * s.static_moment / s.GJ
    return A


def _junction(s1: aerostate.Section, s2: aerostate.Section) -> np.ndarray:
    """Rigid chordwise rib between two sections whose elastic axes are d apart (d > 0: aft).

    Kinematics h2 = h1 + d alpha, h2' = h1', alpha2 = alpha1. Stationarity of the
    potential energy with these constraints gives continuity of the bending moment
    EI h'' and of the shear EI h''', and the torque balance
    GJ2 alpha2' = GJ1 alpha1' + d EI1 h1''' (the shear acting at an offset).
    """
    d = s2.elastic_axis * s2.chord - s1.elastic_axis * s1.chord
    J = np.zeros((6, 6))
    J[0, 0], J[0, 4] = 1.0, d
    J[1, 1] = 1.0
    J[2, 2] = J[3, 3] = s1.EI / s2.EI
    J[4, 4] = 1.0
    J[5, 5] = s1.GJ / s2.GJ
    J[5, 3] = d * s1.EI / s2.GJ
    return J


def _determinant(omega: float, sections) -> float:
    P = np.eye(6)
    for i, s in enumerate(sections):
        if i:
            P = _junction(sections[i - 1], s) @ P
        P = scipy.linalg.expm(_field_matrix(omega, s) * s.length) @ P
    # clamped root: y(0) = [0, 0, c1, c2, 0, c3]; free tip: h'' = h''' = alpha' = 0
    idx = [2, 3, 5]
    return float(np.linalg.det(P[np.ix_(idx, idx)]))


def exact_frequencies(wing: aerostate.Wing, omega_max: float, samples: int = 1500) -> list[float]:
    """Exact natural frequencies (rad/s) of the continuous wing below omega_max."""
    secs = wing.sections
    w = np.linspace(1e-2, omega_max, samples)
    d = np.array([_determinant(x, secs) for x in w])
    return [brentq(_determinant, w[i], w[i + 1], args=(secs,), xtol=1e-12)
            for i in range(samples - 1) if np.sign(d[i]) != np.sign(d[i + 1])]


# --------------------------------------------------------------------------------------
# Fixtures
# --------------------------------------------------------------------------------------

@pytest.fixture(scope="session")
def exact_modes():
    """The exact continuous frequency solver (a second method, see module docstring)."""
    return exact_frequencies


@pytest.fixture(scope="session")
def goland_section() -> aerostate.Section:
    return aerostate.Section(elements=20, **GOLAND_DATA)


@pytest.fixture(scope="session")
def goland_flutter():
    """p-k flutter of the 20-element Goland wing, default reduced basis (8 modes)."""
    return aerostate.flutter(aerostate.goland(20))


@pytest.fixture(scope="session")
def goland_halves(goland_section) -> aerostate.Wing:
    """Goland as two identical 3.048 m sections of 10 elements each."""
    half = dataclasses.replace(goland_section, length=3.048, elements=10)
    return aerostate.Wing(sections=(half, half), name="goland-halves")


@pytest.fixture(scope="session")
def patil_hale_flutter():
    return aerostate.flutter(aerostate.patil_hale())



# --------------------------------------------------------------------------------------
# Independent dense check of an LMI certificate (written here, not from the library)
# --------------------------------------------------------------------------------------

def dense_lmi_check(model, grid, P, rates, acceleration=0.0, decay=0.0, per_interval=9, n_rates=9, scale=1.0):
    """The rate-bounded Lyapunov condition checked densely, from the model's public ``A(L, r, a)``.

    ``P`` are the Lyapunov matrices at the grid spans ``grid`` (``P(L)`` piecewise linear between
    them, interpolated here). Returns the largest eigenvalue of
    ``(A'P + PA + r dP/dL + 2 decay P) / scale`` over ``per_interval`` spans per grid interval (its
    ends included), ``n_rates`` rates of the box ``rates`` and the accelerations ``0`` or
    ``+-acceleration``, and the smallest and largest eigenvalue of ``P`` (at the grid spans: the
    extremes of a piecewise-linear ``P``). A certificate is sound where the first is < 0.
    """
    f = model.free_states
    P = np.asarray(P, dtype=float)
    accs = (0.0,) if acceleration == 0 else (-acceleration, acceleration)
    worst = -np.inf
    for k in range(len(grid) - 1):
        h = grid[k + 1] - grid[k]
        dP = (P[k + 1] - P[k]) / h
        for t in np.linspace(0.0, 1.0, per_interval):
            L = grid[k] + t * h
            Pk = (1 - t) * P[k] + t * P[k + 1]
            Ms = []
            for r in np.linspace(rates[0], rates[1], n_rates):
                for a in accs:
                    A = model.A(L, r, a)[:f, :f]
                    X = A.T @ Pk + Pk @ A + r * dP + 2 * decay * Pk
                    Ms.append(0.5 * (X + X.T) / scale)
            worst = max(worst, float(np.linalg.eigvalsh(np.asarray(Ms))[:, -1].max()))
    ev = np.linalg.eigvalsh(P)
    return worst, float(ev[:, 0].min()), float(ev[:, -1].max())


@pytest.fixture(scope="session")
def dense_check():
    """:func:`dense_lmi_check` (fixtures, since the suite cannot import conftest)."""
    return dense_lmi_check
