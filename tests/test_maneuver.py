"""Groundwork of the time-varying simulation with aerodynamics (issue 5, not complete).

At constant span the simulated response must equal the exact solution ``expm(A t) y0`` of
the frozen LTI state-space model at that span (an independent closed form)."""

from __future__ import annotations

from functools import partial

import numpy as np
import pytest
import scipy.linalg

import aerostate
from aerostate.aero.rfa import fit_theodorsen
from aerostate.timedomain import aero_family, simulate
from aerostate.schedule import from_callable
from aerostate.lti import system_matrices


def test_constant_span_matches_matrix_exponential():
    fam_f = partial(aerostate.asapp, outboard_ea=0.33, spring_gj=1.0, elements=(8, 3))
    fam = aero_family(fam_f, (6.2, 6.8), modes=6, points=7)
    L = float(fam.spans[3])          # a grid span: no interpolation error
    sched = from_callable(lambda t: L, duration=0.2, bounds=(L, L))
    res = simulate(fam, 120.0, sched, rtol=1e-10, atol=1e-14)
    assert res.success
    A = system_matrices(fam.at(L), 120.0, 1.225, theodorsen_fit=fit_theodorsen(4), loads=fam.loads(L)).A
    y_exact = scipy.linalg.expm(A * res.t[-1]) @ res.states[:, 0]
    assert np.abs(res.states[:, -1] - y_exact).max() < 1e-6 * np.abs(y_exact).max()
    assert set(res.outputs) >= {"tip_twist", "root_bending_moment", "joint_twist"}


def test_magnus_agrees_with_dop853_on_a_smooth_maneuver():
    from aerostate.schedule import ramp

    fam_f = partial(aerostate.asapp, outboard_ea=0.33, spring_gj=1.0, elements=(8, 3))
    fam = aero_family(fam_f, (6.2, 6.8), modes=6, points=7)
    sched = ramp(6.3, 6.7, 10.0, smoothing=0.01)
    ref = simulate(fam, 110.0, sched, rtol=1e-9, atol=1e-14)
    mag = simulate(fam, 110.0, sched, method="magnus4", step=2.5e-4)
    assert ref.success and mag.success
    scale = np.abs(ref.outputs["tip_twist"]).max()
    assert abs(mag.outputs["tip_twist"][-1] - ref.outputs["tip_twist"][-1]) < 2e-3 * scale
    assert mag.energy[-1] == pytest.approx(ref.energy[-1], rel=5e-3)


def test_rate_zero_time_domain_boundary_is_the_flutter_speed():
    """At constant span the simulated growth is the frozen eigenvalue's and the time-domain boundary
    is the p-k flutter speed (issue 5 verification item, groundwork)."""
    from aerostate.timedomain import maneuver_amplification, time_domain_boundary

    fam_f = partial(aerostate.asapp, outboard_ea=0.33, spring_gj=1.0, elements=(8, 3))
    fam = aero_family(fam_f, (6.0, 6.3), modes=6, points=5)
    L = float(fam.spans[2])
    sched = from_callable(lambda t: L, duration=0.6, bounds=(L, L))
    r = maneuver_amplification(fam, 140.0, sched, step=1e-3)
    assert r.status == "ok"
    assert np.log(r.amplification) == pytest.approx(np.log(r.frozen_amplification), abs=0.02)
    b = time_domain_boundary(fam, sched, (128.0, 146.0), step=1e-3, xtol=0.02)
    pk = aerostate.flutter(fam_f(L)).flutter_speed
    assert b.status == "boundary" and b.speed == pytest.approx(pk, rel=5e-3)
    assert b.evaluations >= 3 and abs(np.log(b.at.amplification)) < 0.05     # the run nearest the root: no growth
    with pytest.warns(DeprecationWarning, match="unpacking ManeuverBoundary"):
        status, vb = b                                                          # the old tuple, for one release
    assert (status, vb) == (b.status, b.speed)


def test_harmonic_torque_response_matches_exact_frequency_domain():
    """Rate 0: simulated steady-state response to a harmonic joint torque equals the direct
    frequency-domain solution with exact Theodorsen aerodynamics (within the RFA error)."""
    from aerostate.aero.theodorsen import theodorsen

    fam_f = partial(aerostate.asapp, outboard_ea=0.33, spring_gj=0.1, elements=(8, 3))
    fam = aero_family(fam_f, (6.0, 6.3), modes=6, points=5)
    L = float(fam.spans[2])
    V, rho, w = 100.0, 1.225, 45.0
    sm = system_matrices(fam.at(L), V, rho, theodorsen_fit=fit_theodorsen(4), loads=fam.loads(L))
    # start on the state-space steady state of u = sin(w t) so no transient has to decay
    X = np.linalg.solve(1j * w * np.eye(sm.A.shape[0]) - sm.A, sm.B[:, 1])
    x0 = np.imag(X)                       # response to sin(wt) at t = 0
    period = 2 * np.pi / w
    t_eval = np.linspace(2 * period, 3 * period, 400)
    sched = from_callable(lambda t: L, duration=3 * period, bounds=(L, L))
    res = simulate(fam, V, sched, density=rho, initial=x0, torque=lambda t: np.sin(w * t), rtol=1e-9,
                   atol=1e-14, t_eval=t_eval)
    sim_amp = np.abs(res.outputs["tip_twist"]).max()
    # exact: structure + Theodorsen at omega (same modal model)
    m, ld = fam.at(L), fam.loads(L)
    ae = m.aero
    C = theodorsen(w * ae.semichords / V)
    Z = -w**2 * (m.mass + rho * ae.noncirc_mass) + 1j * w * rho * V * ae.noncirc_damping + m.stiffness
    for g, cg in enumerate(C):
        Z = Z - rho * V * cg * (1j * w * ae.circ_damping[g] + V * ae.circ_stiffness[g])
    q = np.linalg.solve(Z, ld["torque"])
    exact_amp = abs(ld["rows"]["tip_twist"] @ q)
    assert sim_amp == pytest.approx(exact_amp, rel=1e-2)


def test_local_growth_rate_at_rate_zero_is_the_frozen_real_part():
    from aerostate.timedomain import local_growth_rate

    fam_f = partial(aerostate.asapp, outboard_ea=0.33, spring_gj=1.0, elements=(8, 3))
    fam = aero_family(fam_f, (6.0, 6.3), modes=6, points=5)
    g = local_growth_rate(fam, 140.0, float(fam.spans[2]), 0.0, step=1e-3)
    assert g.window_span_fraction == 0.0
    assert g.growth_rate == pytest.approx(g.frozen_growth_rate, rel=0.05)


def test_simulate_cli_writes_csv(tmp_path):
    from aerostate.cli import main

    out = tmp_path / "sim.csv"
    assert main(["simulate", "--speed", "100", "--start", "6.2", "--end", "6.4", "--rate", "10",
                 "--out", str(out), "--plot", str(tmp_path / "sim.png")]) == 0
    header = out.read_text().splitlines()[0].split(",")
    assert header[:3] == ["t", "span", "rate"] and "tip_twist" in header and "action" in header
    assert (tmp_path / "sim.png").exists()
