"""``aerostate rate-limits --escape-from SPAN`` (issue 23, section 3): the escape rate on the command line.

References: the escape's own soundness (simulated minimum <= certified, the transit at the certified rate
below the proven bound) in the fields ``--json`` prints, and the statement beside them; bad input is one line naming the option, exit 2.
"""

from __future__ import annotations

import json
import pytest

from aerostate.cli import main

#: A 3-span, 1-lag model over the long part of the span range at 125 m/s (between the long and the short
#: span's frozen flutter speeds), a loose bound and tolerance: a few seconds.
FAST = ["rate-limits", "--no-model-check", "--spans", "6.858:7.62", "--modes", "3", "--lags", "1", "--points", "3",
        "--tolerance", "2", "--escape-amplification", "5"]


def test_escape_prints_the_statement_and_its_fields_as_json(capsys):
    assert main(FAST + ["--speeds", "125", "--escape-from", "7.62", "--json"]) == 0
    [rec] = json.loads(capsys.readouterr().out)
    assert rec["status"] == "certified" and rec["direction"] == "retraction" and rec["speed"] == 125.0
    assert rec["start"] == 7.62 and 6.858 < rec["stable_span"] < 7.62 and rec["max_rate"] == 30.0
    assert rec["simulated"] <= rec["certified"] <= 30.0 and rec["amplification"] == 5.0       # soundness
    assert rec["certified_amplification"] <= 5.0 and rec["simulated_growth"] <= rec["certified_amplification"]
    assert f"between {rec['certified']:.3g} and 30 m/s" in rec["statement"]
    assert {ev["kind"] for ev in rec["evaluations"]} == {"certified", "simulated"}


def test_an_extension_escape_where_the_flutter_speed_rises_with_span(capsys):
    """EA 0.45c over 3.2-3.6 m: its frozen flutter speed rises with span (tests/test_escape_rate.py checks it by p-k)."""
    argv = [x if x != "6.858:7.62" else "3.2:3.6" for x in FAST] + [
        "--outboard-ea", "0.45", "--speeds", "130", "--escape-from", "3.2", "--escape-direction", "extension", "--json"]
    assert main(argv) == 0
    [rec] = json.loads(capsys.readouterr().out)
    assert rec["status"] == "certified" and rec["direction"] == "extension" and rec["start"] == 3.2
    assert 3.2 < rec["stable_span"] < 3.6 and rec["simulated"] <= rec["certified"] <= 30.0         # soundness
    assert "extending at any rate between" in rec["statement"]


def test_escape_from_a_stable_span_says_so(capsys):
    assert main(FAST + ["--speeds", "125", "--escape-from", "6.9"]) == 0
    out = capsys.readouterr().out.strip().splitlines()
    assert len(out) == 1 and "no escape rate is needed" in out[0] and "at 125 m/s from 6.9 m" in out[0]


@pytest.mark.parametrize("extra, flag", [
    (["--speeds", "125", "--escape-from", "7.9"], "--escape-from"),              # outside --spans
    (["--escape-from", "7.62"], "--speeds"),                                       # no airspeed
    (["--speeds", "150", "--escape-from", "7.62"], "--speeds"),                   # no span stable at 150 m/s
    (["--speeds", "125", "--escape-from", "7.62", "--amplification", "5"], "--amplification"),
    (["--speeds", "125", "--escape-from", "7.62", "--ramp-time", "0.2"], "--ramp-time"),
    (["--speeds", "125", "--escape-from", "7.62", "--escape-amplification", "1"], "--escape-amplification"),
    (["--speeds", "125", "--escape-from", "-1"], "--escape-from"),
    (["--speeds", "125", "--escape-from", "7.62", "--search-limit", "1"], "--tolerance"),
    (["--speeds", "125", "--escape-direction", "extension"], "--escape-direction"),        # no --escape-from
    (["--speeds", "125", "--escape-from", "7.62", "--escape-direction", "extension"], "--escape-direction"),
])
def test_escape_bad_input_is_one_line_with_status_2(extra, flag, capsys):
    assert main(FAST + extra) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and flag in err and err.startswith("aerostate rate-limits: error:")
    if "extension" in extra and "--escape-from" in extra:      # unstable beyond the start: names the airspeed too
        assert "--speeds = 125" in err and "unstable on the whole way" in err
