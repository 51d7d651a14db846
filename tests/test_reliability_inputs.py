"""Impossible inputs are refused with one message naming the field, never taken as something else.

Issue class "impossible inputs accepted": booleans are not numbers, strings and arrays are not
scalars, NaN and infinities are not finite values, 0 does not silently mean "the default", a
count above what exists is an error, a negative end time is not a backwards integration.
The same layer (aerostate.checks) serves the Python API, the TOML files and the CLI.
"""

import functools

import numpy as np
import pytest

import aerostate
from aerostate.cli import main
from aerostate.errors import InvalidParameterError
from aerostate.schedule import ramp

GOLAND = aerostate.goland(elements=4)
FAM = functools.partial(aerostate.asapp, outboard_ea=0.33, elements=(4, 2))


@pytest.mark.parametrize("call, field", [
    (lambda: aerostate.flutter(GOLAND, "1.225"), "density"),
    (lambda: aerostate.flutter(GOLAND, True), "density"),
    (lambda: aerostate.flutter(GOLAND, float("nan")), "density"),
    (lambda: aerostate.flutter(GOLAND, np.array([1.2, 1.3])), "density"),
    (lambda: aerostate.flutter(GOLAND, max_speed=-1.0), "max_speed"),
    (lambda: aerostate.flutter(GOLAND, modes=2.0), "modes"),
    (lambda: aerostate.flutter("goland"), "wing"),
    (lambda: aerostate.divergence(GOLAND, "1.0"), "density"),
    (lambda: aerostate.modes(GOLAND, count=1000), "count"),
    (lambda: aerostate.modes(GOLAND, count=True), "count"),
    (lambda: aerostate.statespace(GOLAND, np.array([100.0, 110.0])), "speed"),
    (lambda: aerostate.statespace("goland", 100.0), "wing"),
    (lambda: aerostate.statespace(GOLAND, 100.0, lags=0), "lags"),
    (lambda: aerostate.build_model(GOLAND, modes=100), "modes"),
    (lambda: aerostate.asapp(6.111, spring_gj=0.0), "spring_gj"),
    (lambda: aerostate.asapp("6.111"), "span"),
    (lambda: aerostate.asapp(6.111, elements=(4, 2.5)), "elements"),
    (lambda: aerostate.Section(**{**aerostate.wing.GOLAND, "elements": 4, "mass": True}), "mass"),
    (lambda: aerostate.Section(**{**aerostate.wing.GOLAND, "elements": 4.0}), "elements"),
    (lambda: ramp(6.096, 7.62, float("nan")), "rate"),
    (lambda: ramp(6.096, 7.62, 0.0), "rate"),
    (lambda: aerostate.simulate(FAM, 120.0, ramp(6.3, 6.4, 10.0), t_end=-1.0, method="magnus4", step=1e-3), "t_end"),
    (lambda: aerostate.simulate(FAM, 120.0, ramp(6.3, 6.4, 10.0), t_end=0.0, method="magnus4", step=1e-3), "t_end"),
    (lambda: aerostate.simulate(FAM, "120", ramp(6.3, 6.4, 10.0)), "speed"),
    (lambda: aerostate.simulate(FAM, 120.0, ramp(6.3, 6.4, 10.0), method="euler"), "method"),
    (lambda: aerostate.lpv(FAM, True), "speed"),
    (lambda: aerostate.lpv(FAM, 90.0, spans=np.linspace(6.111, 7.605, 5)), "spans"),
])
def test_api_refuses_impossible_values(call, field):
    with pytest.raises(InvalidParameterError) as err:
        call()
    assert err.value.field == field
    assert "\n" not in str(err.value) and "is not allowed" in str(err.value)


def test_a_span_grid_given_as_spans_says_to_use_grid():
    with pytest.raises(InvalidParameterError, match="grid="):
        aerostate.lpv(FAM, 90.0, spans=np.linspace(6.111, 7.605, 5))


def test_toml_booleans_are_not_numbers(tmp_path):
    text = """name = "w"
[[section]]
length = 2.0
elements = 2
chord = 0.5
mass = true
pitch_inertia = 0.01
elastic_axis = 0.4
center_of_gravity = 0.4
EI = 100.0
GJ = 50.0
"""
    (tmp_path / "w.toml").write_text(text)
    with pytest.raises(InvalidParameterError, match="mass = True"):
        aerostate.load_wing(tmp_path / "w.toml")


@pytest.mark.parametrize("argv, flag", [
    (["flutter", "--wing", "goland", "--rate", "nan"], "--rate"),
    (["flutter", "--wing", "goland", "--density", "0"], "--density"),
    (["flutter", "--wing", "goland", "--density", "inf"], "--density"),
    (["flutter", "--wing", "goland", "--modes", "0"], "--modes"),
    (["flutter", "--wing", "goland", "--elements", "4.5"], "--elements"),
    (["modes", "--wing", "goland", "--count", "1000"], "--count"),
    (["modes", "--wing", "goland", "--count", "0"], "--count"),
    (["simulate", "--speed", "120", "--t-end", "-1", "--out", "x.csv"], "--t-end"),
    (["simulate", "--speed", "120", "--t-end", "0", "--out", "x.csv"], "--t-end"),
    (["simulate", "--speed", "nan", "--out", "x.csv"], "--speed"),
    (["study", "--out", "s", "--rates", "nan:1:3"], "--rates"),
    (["study", "--out", "s", "--rates", "-inf:inf:3"], "--rates"),
    (["study", "--out", "s", "--spring-gj", "0"], "--spring-gj"),
    (["study", "--out", "s", "--workers", "0"], "--workers"),
    (["study", "--out", "s", "--outboard-ea", "1.5"], "--outboard-ea"),
    (["rate-limits", "--speeds", "100:90:3"], "--speeds"),
    (["rate-limits", "--speeds", "100", "--gamma", "0"], "--gamma"),
    (["rate-limits", "--speeds", "100", "--spans", "7:6"], "--spans"),
    (["statespace", "--wing", "goland", "--speed", "-5", "--out", "m.npz"], "--speed"),
])
def test_cli_refuses_impossible_values_in_one_line(argv, flag, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert f"{flag} = " in err and "is not allowed" in err


def test_an_absurd_element_count_is_refused_before_allocating():
    with pytest.raises(InvalidParameterError, match="GiB"):
        aerostate.modes(aerostate.goland(elements=100000), count=3)


def test_values_starting_with_a_dash_reach_their_option(capsys, tmp_path):
    assert main(["study", "--out", str(tmp_path / "s"), "--rates", "-inf:inf:3"]) == 2
    assert "--rates = '-inf:inf:3'" in capsys.readouterr().err          # parsed as the option's value
