"""p-k flutter (docs/model.md sections 4, 5, 8).

References: the exact continuous Goland flutter point 136.98 m/s / 70.03 rad/s, a
public FE convergence study (8/16/32/64 elements: 137.31/137.07/137.00/136.99 m/s),
the Patil-Hodges-Cesnik HALE wing (32.21 m/s, 22.61 rad/s, Peters inflow, so 1.5 %),
the ASAPP numbers of an independent nodal-link code quoted in docs/model.md section 2, an
independent solution of the harmonic flutter determinant (k-method, g = 0), and the
full-order FE model as a second method for the reduced basis.
"""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest
from scipy.optimize import fsolve

import aerostate
from aerostate import Wing
from aerostate.aero import theodorsen
from aerostate.errors import InvalidParameterError

V_F, W_F = 136.98, 70.03  # exact continuous Goland flutter point
FE_STUDY = {8: 137.31, 16: 137.07, 32: 137.00, 64: 136.99}


# --------------------------------------------------------------------------------------
# Goland
# --------------------------------------------------------------------------------------

def test_goland_flutter_point(goland_flutter):
    r = goland_flutter
    assert r.status == "flutter", r.message
    assert r.converged
    assert r.flutter_speed == pytest.approx(V_F, rel=3e-3)
    assert r.flutter_frequency == pytest.approx(W_F, rel=1e-2)
    assert r.flutter_mode == 1
    assert r.flutter_mode_label == "1st torsion"
    assert r.lost_modes == ()
    assert r.density == pytest.approx(1.225)


def test_goland_fe_convergence():
    speeds = {}
    for n, ref in FE_STUDY.items():
        r = aerostate.flutter(aerostate.goland(n))
        assert r.status == "flutter", (n, r.message)
        assert r.flutter_speed == pytest.approx(ref, rel=1e-3), n
        speeds[n] = r.flutter_speed
    v = [speeds[n] for n in sorted(speeds)]
    diffs = np.diff(v)
    assert np.all(diffs < 0)  # monotone from above, like the FE study
    orders = [math.log2(diffs[i] / diffs[i + 1]) for i in range(len(diffs) - 1)]
    assert all(1.7 < p < 2.3 for p in orders), orders
    # Richardson extrapolation of the FE limit against the exact continuous solution
    v_inf = v[-1] + diffs[-1] / 3
    assert v_inf == pytest.approx(V_F, rel=1e-3)


def test_reduced_basis_matches_full_order(goland_flutter):
    full = aerostate.flutter(aerostate.goland(20), modes=None)
    assert full.status == "flutter", full.message
    assert full.flutter_mode_label == "1st torsion"
    assert goland_flutter.flutter_speed == pytest.approx(full.flutter_speed, rel=5e-4)
    assert goland_flutter.flutter_frequency == pytest.approx(full.flutter_frequency, rel=5e-4)


def test_flutter_point_solves_harmonic_determinant(goland_flutter):
    """Second method: k-method condition at g = 0, solved directly for (V, omega).

    [K - w^2 (M + rho M_nc) + i w rho V B_nc - rho sum_g C(w b_g/V) (i w V D_g + V^2 K_g)] x = 0
    has a solution; found with fsolve from the published point, not from the p-k output.
    """
    model = aerostate.build_model(aerostate.goland(20))
    A, rho = model.aero, 1.225
    Meff_inv = np.linalg.inv(model.mass + rho * A.noncirc_mass)

    def residual(x):
        V, w = x
        C = theodorsen(w * A.semichords / V)
        Q = sum(c * (1j * w * V * D + V**2 * Kc) for c, D, Kc in zip(C, A.circ_damping, A.circ_stiffness))
        mu = np.linalg.eigvals(Meff_inv @ (model.stiffness + 1j * w * rho * V * A.noncirc_damping - rho * Q))
        r = mu[np.argmin(np.abs(mu - w**2))] / w**2 - 1.0
        return [r.real, r.imag]

    (V, w), info, ier, msg = fsolve(residual, [V_F, W_F], full_output=True, xtol=1e-12)
    assert ier == 1, msg
    assert np.max(np.abs(residual([V, w]))) < 1e-10
    assert goland_flutter.flutter_speed == pytest.approx(V, rel=1e-4)
    assert goland_flutter.flutter_frequency == pytest.approx(w, rel=1e-4)
    # the same model passed in directly gives the same answer
    r = aerostate.flutter(model)
    assert r.flutter_speed == pytest.approx(goland_flutter.flutter_speed, rel=1e-12)


def test_static_unbalance_sign():
    """CG aft of the EA (0.43c) flutters at ~137 m/s; moved the same distance ahead
    (0.23c, mass-balanced) the wing must flutter much later or not at all. A flipped
    sign of S in the kinetic energy would swap the two."""
    g = aerostate.goland()
    fwd = Wing(sections=(dataclasses.replace(g.sections[0], center_of_gravity=0.23),), name="cg-ahead")
    r = aerostate.flutter(fwd)
    assert r.status in ("flutter", "no_flutter"), r.message
    assert r.status == "no_flutter" or r.flutter_speed > 1.3 * V_F, r.message
    if r.status == "no_flutter":
        assert r.flutter_speed is None


def test_two_identical_halves_equal_goland(goland_flutter, goland_halves):
    r = aerostate.flutter(goland_halves)
    assert r.status == "flutter"
    assert r.flutter_speed == pytest.approx(goland_flutter.flutter_speed, rel=1e-9)
    assert r.flutter_frequency == pytest.approx(goland_flutter.flutter_frequency, rel=1e-9)
    assert r.flutter_mode == goland_flutter.flutter_mode


@pytest.mark.parametrize("spring_gj,ea,ref", [(0.01, 0.33, 80.7), (0.01, 0.13, 96.2),
                                              (1.0, 0.33, 136.8), (1.0, 0.13, 136.4)])
def test_asapp_against_independent_nodal_link_code(spring_gj, ea, ref):
    """docs/model.md section 2: span 6.111 m (inboard 4.282 m, 0.1 m torsional-spring element,
    outboard to 1.8288 m in all), rate 0. The spring element and the outboard section
    share the outboard EA (pitch inertia moved with I_cg fixed); the spring element has
    a fraction of Goland's GJ. Quoted numbers from an independent code, 3 digits."""
    s = aerostate.goland().sections[0]
    out = s.with_elastic_axis(ea)
    wing = Wing(sections=(
        dataclasses.replace(s, length=4.282, elements=14, telescoping=True),
        dataclasses.replace(out, length=0.1, elements=1, GJ=spring_gj * s.GJ),
        dataclasses.replace(out, length=1.8288 - 0.1, elements=6),
    ), name="asapp")
    r = aerostate.flutter(wing)
    assert r.status == "flutter", r.message
    assert r.flutter_speed == pytest.approx(ref, rel=3e-3)
    assert r.flutter_mode_label == "1st torsion"


# --------------------------------------------------------------------------------------
# Patil-Hodges-Cesnik HALE wing: mode tracking on a very flexible wing
# --------------------------------------------------------------------------------------

def test_patil_hale_flutter(patil_hale_flutter):
    r = patil_hale_flutter
    assert r.status == "flutter", r.message
    assert r.lost_modes == ()
    assert r.flutter_mode_label == "1st torsion"
    assert r.flutter_speed == pytest.approx(32.21, rel=1.5e-2)
    assert r.flutter_frequency == pytest.approx(22.61, rel=1.5e-2)
    assert r.density == pytest.approx(0.0889)
    # in-vacuo labels: bending modes on both sides of the first torsion mode
    assert r.mode_labels[:4] == ("1st bending", "2nd bending", "1st torsion", "3rd bending")


# --------------------------------------------------------------------------------------
# Result object, options, errors
# --------------------------------------------------------------------------------------

def test_no_flutter_below_max_speed():
    r = aerostate.flutter(aerostate.goland(), max_speed=100.0)
    assert r.status == "no_flutter", r.message
    assert r.converged
    assert r.flutter_speed is None and r.flutter_frequency is None
    assert r.flutter_mode is None and r.flutter_mode_label is None
    assert r.max_speed == 100.0
    assert r.speeds.max() == pytest.approx(100.0)
    assert np.all(r.eigenvalues.real[np.isfinite(r.eigenvalues.real)] < 0)
    json.dumps(r.to_dict())


def test_to_dict_is_json(goland_flutter, patil_hale_flutter):
    for r in (goland_flutter, patil_hale_flutter):
        d = r.to_dict()
        back = json.loads(json.dumps(d))
        assert back["status"] == "flutter"
        assert back["flutter_speed"] == pytest.approx(r.flutter_speed)
        assert back["flutter_frequency"] == pytest.approx(r.flutter_frequency)
        assert back["flutter_mode_label"] == r.flutter_mode_label


def test_branch_data(goland_flutter):
    r = goland_flutter
    ns = r.speeds.size
    nm = len(r.mode_labels)
    assert nm == 8
    assert r.eigenvalues.shape == (ns, nm)
    assert r.damping.shape == r.frequencies.shape == (ns, nm)
    assert np.all(np.diff(r.speeds) > 0)
    assert r.speeds[0] > 0 and r.speeds[-1] >= r.flutter_speed
    assert np.any(np.abs(r.speeds - r.flutter_speed) <= 1e-9 * r.flutter_speed)  # refined point included
    ev = r.eigenvalues
    np.testing.assert_allclose(r.damping, 2 * ev.real / np.abs(ev.imag), rtol=1e-12)
    np.testing.assert_allclose(r.frequencies, np.abs(ev.imag))
    # low speed: all modes damped, frequencies near the in-vacuo ones
    vac = aerostate.modes(aerostate.goland(20), count=8).frequencies
    assert np.all(ev[0].real < 0)
    np.testing.assert_allclose(r.frequencies[0], vac, rtol=0.05)
    # at the flutter point the fluttering mode is neutrally stable
    i = int(np.argmin(np.abs(r.speeds - r.flutter_speed)))
    assert abs(r.damping[i, r.flutter_mode]) < 1e-4
    assert r.frequencies[i, r.flutter_mode] == pytest.approx(r.flutter_frequency, rel=1e-9)
    assert np.all(ev[:i, r.flutter_mode].real < 0)
    # the reported unstable interval of the fluttering mode starts at the flutter point
    starts = [rng.start for rng in r.unstable_ranges if rng.mode == r.flutter_mode]
    assert starts and starts[0] == pytest.approx(r.flutter_speed, rel=1e-3)


def test_continue_past(goland_flutter):
    r = aerostate.flutter(aerostate.goland(20), continue_past=0.2)
    assert r.flutter_speed == pytest.approx(goland_flutter.flutter_speed, rel=1e-9)
    assert r.speeds[-1] == pytest.approx(1.2 * r.flutter_speed, rel=1e-6)
    j = r.flutter_mode
    after = r.speeds > r.flutter_speed * (1 + 1e-6)
    assert after.any() and np.all(r.eigenvalues[after, j].real > 0)
    starts = [rng.start for rng in r.unstable_ranges if rng.mode == j]
    assert starts and starts[0] == pytest.approx(r.flutter_speed, rel=1e-3)


def test_density_argument():
    a = aerostate.flutter(aerostate.goland(20), density=0.9)
    b = aerostate.flutter(aerostate.goland(20, density=0.9))
    assert a.density == b.density == 0.9
    assert a.flutter_speed == pytest.approx(b.flutter_speed, rel=1e-12)


def test_flutter_input_errors():
    g = aerostate.goland(8)
    with pytest.raises(InvalidParameterError) as exc:
        aerostate.flutter(g, density=0.0)
    assert exc.value.field == "density" and "density" in str(exc.value)
    with pytest.raises(InvalidParameterError) as exc:
        aerostate.flutter(g, method="no-such-method")
    assert exc.value.field == "method" and "no-such-method" in str(exc.value) and "pk" in str(exc.value)
    with pytest.raises(InvalidParameterError) as exc:
        aerostate.flutter(g, max_speed=-5.0)
    assert exc.value.field == "max_speed" and "-5.0" in str(exc.value)
    with pytest.raises(InvalidParameterError) as exc:
        aerostate.flutter(g, modes=0)
    assert exc.value.field == "modes"
    with pytest.raises(InvalidParameterError):
        aerostate.flutter("goland")
