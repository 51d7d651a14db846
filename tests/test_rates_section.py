"""The report's rates section (issue 23, sections 2-3) on a tiny configuration.

References: soundness of the records it prints (every proven amplification at least the simulated
growth of the same box; every certified minimum escape rate at least the simulated one, and the
transit at the certified rate within the proven bound), the cache (a rerun computes nothing), a
record without a number said in words, and the registration after "lpv".
"""

from __future__ import annotations

import json
from dataclasses import asdict

import numpy as np
import pytest

from aerostate.errors import InvalidParameterError
from aerostate.report import SECTIONS
from aerostate.report.rate_plots import curve_pairs
from aerostate.report.rates_section import (
    escape_table,
    extension_lines,
    goal_lines,
    rates_section,
)
from aerostate.studies.rates import (
    RatesConfig,
    RatesRun,
    _case_tasks,
    extension_band,
    run_rates,
)
from aerostate.studies.runner import json_plain

#: 3-span, 1-lag models over the long part of the span range, two rates, one escape with a loose tolerance.
TINY = RatesConfig(fractions=(0.85,), rates=(0.0, 2.0), grid=3, escape_wings=((0.33, 1.0),), escape_points=1,
                   escape_tolerance=8.0, escape_amplification=5.0, spans=(6.858, 7.62), lags=1, points=3,
                   check_model=False, pk_spans=2)


def test_the_section_runs_and_its_records_are_sound(tmp_path):
    lines = rates_section(tmp_path, TINY, workers=1)
    text = "\n".join(lines)
    assert "### Amplification against rate" in text and "### Escape past flutter" in text
    assert (tmp_path / "rates" / "amplification.png").stat().st_size > 0
    assert (tmp_path / "rates" / "escape.png").stat().st_size > 0
    run = run_rates(tmp_path / "rates", TINY, workers=1)               # the cache: nothing recomputed
    assert run.computed == 0 and run.reused == 4
    pairs = curve_pairs(list(run.curves))
    assert set(pairs) == {(0.85, "extension"), (0.85, "retraction")}
    for r, ce, si in pairs.values():
        assert list(r) == [0.0, 2.0] and np.all(np.isfinite(ce))
        assert np.all(ce >= si)                                             # soundness, every row
    [e] = run.escapes
    assert e["status"] == "certified" and 6.858 < e["stable_span"] < 7.62
    assert e["simulated"] <= e["certified"]                                 # soundness
    assert e["simulated_growth"] <= e["certified_amplification"] <= 5.0
    assert "4 of 4 proven rows" in text and "1 of 1 escapes" in text and "violation" not in text
    assert "Goal at 0.85 V_f" in text and "Goal at 0.98 V_f" in text and "not computed" in text
    assert e["direction"] == "retraction" and "| retraction, 7.62 |" in text
    a, b = run.flutter[(0.33, 1.0)]["rows"]                                # the extension sentence: its numbers
    assert a["flutter_speed"] > b["flutter_speed"]                          # falls with span: no extension case
    assert (f"falls with span at every one of the 2 spans checked ({a['flutter_speed']:.1f} m/s at 6.858 m to "
            f"{b['flutter_speed']:.1f} m/s at 7.62 m)") in text


def test_records_without_numbers_are_said_in_words():
    labels = {(0.33, 1.0): "EA 0.33c"}
    run = RatesRun(TINY, (), ({"ea": 0.33, "gj": 1.0, "speed": 140.0, "status": "no_stable_span"},
                              {"ea": 0.33, "gj": 1.0, "speed": 130.0, "status": "not_certified_to_max_rate",
                               "stable_span": 7.0, "certified": None, "simulated": 12.0}), {}, 0, 0, 0.0)
    rows = escape_table(run, labels)[2:]
    assert "no span stable" in rows[0] and "unstable on the whole way" in rows[0]
    assert "nothing certified up to the largest rate" in rows[1] and "| 12 |" in rows[1]
    assert not any(c.strip()[:1].isdigit() for c in rows[0].split("|")[3:7])


def test_a_goal_with_nothing_proven_is_not_met():
    curves = ({"fraction": 0.85, "speed": 100.0, "direction": "extension", "rates": [0.0, 5.0],
               "certified": [10.0, None], "simulated": [9.0, 9.5]},)
    run = RatesRun(TINY, curves, (), {}, 0, 0, 0.0)
    [line] = [x for x in goal_lines(run) if "0.85" in x]
    assert "**not met**" in line and "nothing proven at 5 m/s extension" in line


def test_registered_after_lpv():
    names = list(SECTIONS)
    assert names.index("rates") == names.index("lpv") + 1


@pytest.mark.parametrize("kw, field", [({"rates": (1.0, 2.0)}, "rates"), ({"rates": (0.0, 2.0, 1.0)}, "rates"),
                                       ({"escape_start": 8.0}, "escape_start"), ({"grid": 1}, "grid"),
                                       ({"escape_points": 0}, "escape_points")])
def test_config_is_validated(kw, field):
    with pytest.raises(InvalidParameterError) as exc:
        RatesConfig(**kw)
    assert exc.value.field == field


def test_extension_is_decided_from_the_p_k_scan():
    """A falling scan: no extension, the numbers of its ends in words; a rising one: the band, and extension
    escape cases from its start at airspeeds strictly between its start's and the highest flutter speed beyond."""
    falling = {"rows": [{"span": 6.096, "flutter_speed": 136.99}, {"span": 6.858, "flutter_speed": 128.11},
                        {"span": 7.62, "flutter_speed": 119.71}]}
    rising = {"rows": [{"span": 3.0, "flutter_speed": 106.2}, {"span": 3.4, "flutter_speed": 139.9},
                       {"span": 3.8, "flutter_speed": 152.3}, {"span": 4.2, "flutter_speed": None}]}
    assert extension_band(falling)["start"] is None and extension_band(falling)["rising"] == []
    b = extension_band(rising)
    assert (b["start"], b["top"], b["top_speed"], b["no_flutter"]) == (3.0, 3.8, 152.3, [4.2])
    assert b["rising"] == [[3.0, 3.4, 106.2, 139.9], [3.4, 3.8, 139.9, 152.3]]
    cfg = RatesConfig(escape_wings=((0.33, 1.0), (0.45, 1.0)), escape_points=2, spans=(3.0, 7.62))
    plain = json.loads(json.dumps(asdict(cfg), default=json_plain))
    tasks, kinds = _case_tasks(cfg, plain, {(0.33, 1.0): {**falling, "lowest": 119.71},
                                            (0.45, 1.0): {**rising, "lowest": 106.2}})
    ext = [t.args for t, k in zip(tasks, kinds) if k == "escape" and t.args[5] == "extension"]
    assert [(a[1], a[3], a[6]) for a in ext] == [(0.45, round(106.2 + (152.3 - 106.2) / 3, 2), 3.0),
                                                 (0.45, round(106.2 + 2 * (152.3 - 106.2) / 3, 2), 3.0)]
    labels = {(0.33, 1.0): "EA 0.33c", (0.45, 1.0): "EA 0.45c"}
    run = RatesRun(cfg, (), (), {(0.33, 1.0): falling, (0.45, 1.0): rising}, 0, 0, 0.0)
    fall, rise = extension_lines(run, labels)
    assert "falls with span at every one of the 3 spans checked (137.0 m/s at 6.096 m to 119.7 m/s at 7.62 m)" in fall
    assert "the escape past flutter is a retraction" in fall
    assert "rises with span on 3-3.4 m (106.2 to 139.9 m/s), 3.4-3.8 m" in rise and "no flutter found" in rise
    assert "from 3 m (106.2 m/s) towards 3.8 m (152.3 m/s)" in rise and "0 extension escapes" in rise
