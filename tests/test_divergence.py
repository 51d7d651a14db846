"""Static divergence (docs/model.md sections 5, 8).

Reference: the strip-theory closed form for a uniform clamped-free wing,
q_D = (pi/2)^2 GJ / (L^2 c d 2 pi), d = x_ea - c/4, V_D = sqrt(2 q_D / rho)
(Goland: 252.3 m/s), its absence when the EA is at or ahead of the quarter chord, and
the non-oscillatory root crossing seen by the p-k solver as a second method.
"""

from __future__ import annotations

import dataclasses
import json
import math

import pytest

import aerostate
from aerostate import Wing
from aerostate.errors import InvalidParameterError


def closed_form_q(s: aerostate.Section) -> float:
    d = (s.elastic_axis - 0.25) * s.chord
    return (math.pi / 2) ** 2 * s.GJ / (s.length**2 * s.chord * d * 2 * math.pi)


def test_goland_divergence():
    g = aerostate.goland(20)
    r = aerostate.divergence(g)
    assert r.status == "divergence", r.message
    q = closed_form_q(g.sections[0])
    assert math.sqrt(2 * q / 1.225) == pytest.approx(252.3, abs=0.05)  # the reference itself
    assert r.divergence_speed == pytest.approx(252.3, rel=5e-3)
    assert r.dynamic_pressure == pytest.approx(q, rel=5e-3)
    assert r.divergence_speed == pytest.approx(math.sqrt(2 * r.dynamic_pressure / 1.225), rel=1e-12)
    assert r.density == pytest.approx(1.225)
    json.dumps(r.to_dict())


def test_patil_hale_divergence():
    w = aerostate.patil_hale()
    r = aerostate.divergence(w)
    assert r.status == "divergence"
    q = closed_form_q(w.sections[0])
    assert r.divergence_speed == pytest.approx(math.sqrt(2 * q / 0.0889), rel=5e-3)
    # Patil et al. (Peters inflow, nonlinear-beam code) report 37.29 m/s
    assert r.divergence_speed == pytest.approx(37.29, rel=1e-2)


def test_divergence_converges_to_closed_form():
    s = aerostate.goland().sections[0]
    q_ref = closed_form_q(s)
    errs = []
    for n in (5, 10, 20):
        errs.append(aerostate.divergence(aerostate.goland(n)).dynamic_pressure / q_ref - 1)
    assert all(e > 0 for e in errs)  # linear torsion elements, consistent load: from above
    orders = [math.log2(errs[i] / errs[i + 1]) for i in range(2)]
    assert all(1.8 < p < 2.2 for p in orders), orders
    assert errs[-1] < 1e-3


def test_density_scaling():
    g = aerostate.goland(10)
    a = aerostate.divergence(g)
    b = aerostate.divergence(g, density=0.5)
    c = aerostate.divergence(g.with_density(0.5))
    assert b.dynamic_pressure == pytest.approx(a.dynamic_pressure, rel=1e-12)
    assert b.divergence_speed == pytest.approx(a.divergence_speed * math.sqrt(1.225 / 0.5), rel=1e-12)
    assert c.divergence_speed == pytest.approx(b.divergence_speed, rel=1e-12)
    with pytest.raises(InvalidParameterError) as exc:
        aerostate.divergence(g, density=-1.0)
    assert exc.value.field == "density" and "-1.0" in str(exc.value)


@pytest.mark.parametrize("ea", [0.25, 0.2, 0.1])
def test_no_divergence_with_ea_at_or_ahead_of_quarter_chord(ea):
    s = aerostate.goland(10).sections[0]
    w = Wing(sections=(dataclasses.replace(s, elastic_axis=ea, center_of_gravity=ea),))
    r = aerostate.divergence(w)
    assert r.status == "no_divergence", r.message
    assert r.divergence_speed is None and r.dynamic_pressure is None
    json.dumps(r.to_dict())


def test_two_halves_equal_goland(goland_halves):
    a = aerostate.divergence(aerostate.goland(20))
    b = aerostate.divergence(goland_halves)
    assert b.divergence_speed == pytest.approx(a.divergence_speed, rel=1e-9)


def test_pk_sees_the_same_divergence():
    """Second method: with the CG ahead of the EA the Goland wing does not flutter
    below 340 m/s, and p-k reports a non-oscillatory root crossing at V_D."""
    g = aerostate.goland(20)
    fwd = Wing(sections=(dataclasses.replace(g.sections[0], center_of_gravity=0.23),))
    v_d = aerostate.divergence(fwd).divergence_speed
    assert v_d == pytest.approx(aerostate.divergence(g).divergence_speed, rel=1e-9)  # no mass effect
    r = aerostate.flutter(fwd)
    assert r.divergence_crossings, r.message
    assert min(r.divergence_crossings) == pytest.approx(v_d, rel=5e-3)
