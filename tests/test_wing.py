"""Wing description: Section / Wing data, derived quantities, validation, TOML files.

References: docs/model.md section 1 (definitions of e, S, a, I_cg and the EA-move rule) and
the Goland data of docs/model.md section 8; validation rules from the issue.
"""

from __future__ import annotations

import dataclasses
import math

import pytest

import aerostate
from aerostate import Section, Wing
from aerostate.errors import InvalidParameterError, WingFileError
from aerostate.wing import wing_from_mapping

GOLAND = dict(length=6.096, chord=1.8288, mass=35.71, pitch_inertia=8.64, elastic_axis=0.33,
              center_of_gravity=0.43, EI=9.77e6, GJ=9.87e5)


def section(**changes) -> Section:
    data = dict(GOLAND, elements=4)
    data.update(changes)
    return Section(**data)


# --------------------------------------------------------------------------------------
# Derived section data (docs/model.md section 1)
# --------------------------------------------------------------------------------------

def test_goland_preset_matches_published_data():
    w = aerostate.goland()
    (s,) = w.sections
    for k, v in GOLAND.items():
        assert getattr(s, k) == pytest.approx(v, rel=1e-15), k
    assert s.elements == 20
    assert w.density == pytest.approx(1.225)
    assert aerostate.goland(elements=8, density=0.5).sections[0].elements == 8
    assert aerostate.goland(elements=8, density=0.5).density == 0.5


def test_patil_hale_preset_matches_published_data():
    w = aerostate.patil_hale()
    (s,) = w.sections
    expected = dict(length=16.0, chord=1.0, mass=0.75, pitch_inertia=0.1, elastic_axis=0.5,
                    center_of_gravity=0.5, EI=2.0e4, GJ=1.0e4)
    for k, v in expected.items():
        assert getattr(s, k) == pytest.approx(v, rel=1e-15), k
    assert w.density == pytest.approx(0.0889)


def test_section_derived_quantities():
    s = section()
    c = GOLAND["chord"]
    e = (0.43 - 0.33) * c  # positive: CG aft of EA
    assert s.semichord == pytest.approx(c / 2)
    assert s.offset == pytest.approx(e)
    assert s.static_moment == pytest.approx(35.71 * e)
    assert s.static_moment > 0
    # Theodorsen a = (x_ea - b)/b in semichords
    b = c / 2
    assert s.theodorsen_a == pytest.approx((0.33 * c - b) / b)
    assert s.cg_inertia == pytest.approx(8.64 - 35.71 * e**2)


def test_with_elastic_axis_keeps_cg_inertia():
    s = section()
    c, m = GOLAND["chord"], GOLAND["mass"]
    I_cg = 8.64 - m * (0.1 * c) ** 2  # docs/model.md section 1
    moved = s.with_elastic_axis(0.13)
    assert moved.elastic_axis == 0.13
    assert moved.center_of_gravity == s.center_of_gravity
    assert moved.pitch_inertia == pytest.approx(I_cg + m * (0.30 * c) ** 2, rel=1e-12)
    assert moved.cg_inertia == pytest.approx(I_cg, rel=1e-12)
    # everything else unchanged
    for k in ("length", "elements", "chord", "mass", "EI", "GJ", "telescoping"):
        assert getattr(moved, k) == getattr(s, k)
    # moving back recovers the original
    assert moved.with_elastic_axis(0.33).pitch_inertia == pytest.approx(8.64, rel=1e-12)
    # EA at the CG: pitch inertia is the CG inertia
    assert s.with_elastic_axis(0.43).pitch_inertia == pytest.approx(I_cg, rel=1e-12)
    with pytest.raises(InvalidParameterError) as exc:
        s.with_elastic_axis(1.2)
    assert "elastic_axis" in str(exc.value) and "1.2" in str(exc.value)


def test_wing_properties_and_copies():
    a = section(length=2.0, elements=3, telescoping=True)
    b = section(length=1.5, elements=5)
    w = Wing(sections=(a, b), name="two")
    assert w.span == pytest.approx(3.5)
    assert w.total_elements == 8
    assert w.with_density(0.4).density == 0.4
    assert w.with_density(0.4).sections == w.sections
    g = aerostate.goland()
    g8 = g.with_elements(8)
    assert g8.total_elements == 8 and g8.span == pytest.approx(6.096)
    assert g8.sections[0] == dataclasses.replace(g.sections[0], elements=8)
    with pytest.raises(InvalidParameterError) as exc:
        w.with_elements(10)
    assert exc.value.field == "elements"
    assert "10" in str(exc.value)


def test_frozen():
    s = section()
    w = Wing(sections=(s,))
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.mass = 1.0  # type: ignore[misc]
    with pytest.raises(dataclasses.FrozenInstanceError):
        w.density = 1.0  # type: ignore[misc]


# --------------------------------------------------------------------------------------
# Validation: each rule raises InvalidParameterError naming field and value
# --------------------------------------------------------------------------------------

BAD_SECTION_VALUES = [
    ("length", 0.0), ("length", -1.0), ("length", float("nan")),
    ("chord", 0.0), ("chord", -0.5),
    ("mass", 0.0), ("mass", -35.71),
    ("pitch_inertia", 0.0), ("pitch_inertia", -1.0),
    ("EI", 0.0), ("EI", -9.77e6), ("EI", float("inf")),
    ("GJ", 0.0), ("GJ", -1.0),
    ("elements", 0), ("elements", -3), ("elements", 2.5), ("elements", True), ("elements", "4"),
    ("elastic_axis", -0.01), ("elastic_axis", 1.01),
    ("center_of_gravity", -0.2), ("center_of_gravity", 1.5),
]


def _check_message(exc: InvalidParameterError, field: str, value) -> None:
    msg = str(exc)
    assert exc.field == field
    assert field in msg
    assert repr(value) in msg or str(value) in msg
    assert isinstance(exc.allowed, str) and exc.allowed and exc.allowed in msg
    assert isinstance(exc, ValueError)


@pytest.mark.parametrize("field,value", BAD_SECTION_VALUES)
def test_section_rejects_bad_values(field, value):
    with pytest.raises(InvalidParameterError) as exc:
        section(**{field: value})
    _check_message(exc.value, field, value)
    if field != "elements" or not isinstance(value, (bool, str)):
        assert exc.value.value == value or (isinstance(value, float) and math.isnan(value))


def test_section_accepts_edge_fractions():
    # [0, 1] is closed: the edges are kept as given, with the derived data of docs/model.md section 1
    c = GOLAND["chord"]
    lead = section(elastic_axis=0.0, center_of_gravity=0.0)
    assert (lead.elastic_axis, lead.center_of_gravity, lead.offset, lead.theodorsen_a) == (0.0, 0.0, 0.0, -1.0)
    trail = section(elastic_axis=1.0, center_of_gravity=1.0)
    assert trail.theodorsen_a == 1.0 and trail.static_moment == 0.0
    across = section(elastic_axis=0.0, center_of_gravity=1.0, pitch_inertia=1.1 * GOLAND["mass"] * c**2)
    assert across.offset == pytest.approx(c) and across.cg_inertia == pytest.approx(0.1 * GOLAND["mass"] * c**2)
    one = section(elements=1)
    assert one.elements == 1 and Wing(sections=(one,)).total_elements == 1


def test_indefinite_section_mass_rejected():
    m, c = GOLAND["mass"], GOLAND["chord"]
    m_e2 = m * (0.1 * c) ** 2  # 1.1943 kg m
    section(pitch_inertia=1.001 * m_e2)  # just positive definite
    for bad in (0.999 * m_e2, 0.5 * m_e2):
        with pytest.raises(InvalidParameterError) as exc:
            section(pitch_inertia=bad)
        _check_message(exc.value, "pitch_inertia", bad)
        assert "indefinite" in str(exc.value) or "mass" in str(exc.value)


def test_wing_validation():
    s = section()
    with pytest.raises(InvalidParameterError) as exc:
        Wing(sections=())
    assert exc.value.field == "sections" and "section" in str(exc.value)
    with pytest.raises(InvalidParameterError) as exc:
        Wing(sections=(s, "not a section"))
    assert "sections" in exc.value.field and "sections" in str(exc.value)
    assert "str" in str(exc.value) and "Section" in str(exc.value)
    for rho in (0.0, -1.225):
        with pytest.raises(InvalidParameterError) as exc:
            Wing(sections=(s,), density=rho)
        _check_message(exc.value, "density", rho)
    with pytest.raises(InvalidParameterError) as exc:
        aerostate.goland().with_density(-1.0)
    _check_message(exc.value, "density", -1.0)
    t = dataclasses.replace(s, telescoping=True)
    Wing(sections=(t, s))  # one telescoping section is fine
    with pytest.raises(InvalidParameterError) as exc:
        Wing(sections=(t, t))
    assert exc.value.field == "telescoping" and "telescop" in str(exc.value)
    # docs/model.md section 3: only the inboard (root) section changes length
    with pytest.raises(InvalidParameterError) as exc:
        Wing(sections=(s, t))
    assert exc.value.field == "telescoping"


# --------------------------------------------------------------------------------------
# TOML wing files
# --------------------------------------------------------------------------------------

GOLAND_TOML = """\
name = "goland"
density = 1.225

[[section]]
length = 6.096
elements = 20
chord = 1.8288
mass = 35.71
pitch_inertia = 8.64
elastic_axis = 0.33
center_of_gravity = 0.43
EI = 9.77e6
GJ = 9.87e5
telescoping = false
"""


def test_toml_reproduces_goland(tmp_path):
    p = tmp_path / "goland.toml"
    p.write_text(GOLAND_TOML)
    w = aerostate.load_wing(p)
    assert w == aerostate.goland()
    assert aerostate.load_wing(str(p)) == aerostate.goland()
    f1 = aerostate.modes(w, 4).frequencies
    f2 = aerostate.modes(aerostate.goland(), 4).frequencies
    assert (f1 == f2).all()


def test_toml_integer_values_and_optional_keys(tmp_path):
    text = GOLAND_TOML.replace("EI = 9.77e6", "EI = 9770000").replace("GJ = 9.87e5", "GJ = 987000")
    text = text.replace("density = 1.225\n", "").replace("telescoping = false\n", "")
    p = tmp_path / "w.toml"
    p.write_text(text)
    w = aerostate.load_wing(p)
    assert w.sections[0].EI == 9.77e6 and w.sections[0].GJ == 9.87e5
    assert w.density == pytest.approx(1.225)  # default
    assert w.sections[0].telescoping is False


def test_toml_multi_section(tmp_path):
    inner = GOLAND_TOML.split("[[section]]")[1].replace("length = 6.096", "length = 4.282")
    inner = inner.replace("telescoping = false", "telescoping = true")
    outer = GOLAND_TOML.split("[[section]]")[1].replace("length = 6.096", "length = 1.8288")
    outer = outer.replace("elements = 20", "elements = 6").replace("elastic_axis = 0.33", "elastic_axis = 0.13")
    outer = outer.replace("pitch_inertia = 8.64", "pitch_inertia = 18.195")  # I_cg + m (0.3 c)^2
    p = tmp_path / "asapp.toml"
    p.write_text('name = "asapp"\ndensity = 1.0\n[[section]]' + inner + "[[section]]" + outer)
    w = aerostate.load_wing(p)
    assert w.name == "asapp" and w.density == 1.0
    assert len(w.sections) == 2
    assert w.sections[0].telescoping and not w.sections[1].telescoping
    assert w.span == pytest.approx(4.282 + 1.8288)
    assert w.total_elements == 26
    assert w.sections[1].elastic_axis == 0.13


def test_toml_unknown_top_level_key(tmp_path):
    p = tmp_path / "w.toml"
    p.write_text("speed = 3\n" + GOLAND_TOML)
    with pytest.raises(WingFileError) as exc:
        aerostate.load_wing(p)
    msg = str(exc.value)
    assert "speed" in msg
    for k in ("name", "density", "section"):
        assert k in msg


def test_toml_unknown_section_key(tmp_path):
    p = tmp_path / "w.toml"
    p.write_text(GOLAND_TOML.replace("EI = 9.77e6", "EI = 9.77e6\nei = 1.0"))
    with pytest.raises(WingFileError) as exc:
        aerostate.load_wing(p)
    msg = str(exc.value)
    assert "'ei'" in msg
    for k in ("length", "elements", "chord", "mass", "pitch_inertia", "elastic_axis", "center_of_gravity",
              "EI", "GJ", "telescoping"):
        assert k in msg


def test_toml_missing_key(tmp_path):
    p = tmp_path / "w.toml"
    p.write_text(GOLAND_TOML.replace("GJ = 9.87e5\n", ""))
    with pytest.raises(WingFileError) as exc:
        aerostate.load_wing(p)
    assert "GJ" in str(exc.value)


def test_toml_no_sections_and_malformed(tmp_path):
    p = tmp_path / "w.toml"
    p.write_text('name = "empty"\n')
    with pytest.raises(WingFileError):
        aerostate.load_wing(p)
    p.write_text("this is = = not toml")
    with pytest.raises(WingFileError):
        aerostate.load_wing(p)
    with pytest.raises(WingFileError):
        aerostate.load_wing(tmp_path / "does_not_exist.toml")


def test_toml_out_of_range_names_section(tmp_path):
    second = GOLAND_TOML.split("[[section]]")[1].replace("mass = 35.71", "mass = -2.0")
    p = tmp_path / "w.toml"
    p.write_text(GOLAND_TOML + "[[section]]" + second)
    with pytest.raises(InvalidParameterError) as exc:
        aerostate.load_wing(p)
    msg = str(exc.value)
    assert exc.value.field == "mass"
    assert "section 2" in msg and "mass" in msg and "-2.0" in msg


def test_wing_from_mapping():
    sec = dict(GOLAND, elements=20)
    assert wing_from_mapping({"name": "goland", "section": [sec]}) == aerostate.goland()
    with pytest.raises(WingFileError) as exc:
        wing_from_mapping({"name": "x", "section": [dict(sec, span=1.0)]})
    assert "span" in str(exc.value) and "pitch_inertia" in str(exc.value)
    with pytest.raises(WingFileError):
        wing_from_mapping({"name": "x", "sections": [sec]})
    with pytest.raises(InvalidParameterError) as exc:
        wing_from_mapping({"section": [dict(sec, elastic_axis=1.5)]})
    assert "section 1" in str(exc.value) and "elastic_axis" in str(exc.value) and "1.5" in str(exc.value)
