"""The parametric study: table contents, resumability, executors (processes, dask), CLI."""

from __future__ import annotations

import json

import numpy as np
import pytest

import aerostate
from aerostate.report.outputs import write_study_outputs
from aerostate.studies import frozen as st
from aerostate.cli import main

SMALL = st.StudyConfig(spans=(6.111,), rates=(-10.0, -1.0, 0.0, 1.0, 10.0), outboard_ea=(0.13, 0.33),
                       spring_gj=(0.01,), modes=6)


def _table(rows):
    return [(r["span"], r["outboard_ea"], r["spring_gj"], r["rate"], r["status"],
             None if r["flutter_speed"] is None else round(r["flutter_speed"], 9)) for r in rows]


def test_default_rates_dense_near_zero():
    r = np.array(st.default_rates())
    assert r.size >= 41 and r[0] == -10 and r[-1] == 10 and 0.0 in r
    assert np.allclose(r, -r[::-1])
    steps = np.diff(r)
    assert steps[len(steps) // 2] < 0.1 * steps[0]   # dense near zero


def test_study_rows_and_physics(tmp_path):
    res = st.run_study(tmp_path, SMALL, workers=1, progress=False)
    assert len(res.rows) == SMALL.n_points == 10
    rows = st.read_csv(res.csv_path)
    assert [tuple(rows[0].keys())] == [st.CSV_COLUMNS]
    by = {(r["outboard_ea"], r["rate"]): r for r in rows}
    for ea in SMALL.outboard_ea:
        # rate 0 is the fixed-span flutter point of the same wing
        direct = aerostate.flutter(aerostate.asapp(6.111, ea, 0.01), modes=6)
        assert by[(ea, 0.0)]["flutter_speed"] == pytest.approx(direct.flutter_speed, rel=1e-6)
        speeds = [by[(ea, r)]["flutter_speed"] for r in SMALL.rates]
        assert np.all(np.diff(speeds) > 0), "frozen-time: extension raises, retraction lowers V_F"
        assert by[(ea, -10.0)]["other_unstable_ranges"] > 0      # low-speed frozen-time instabilities
        assert by[(ea, -10.0)]["low_speed_unstable_to"] < by[(ea, -10.0)]["flutter_speed"]
        assert by[(ea, 10.0)]["continuity_mac"] > 0.99
    paths = write_study_outputs(res, tmp_path)
    assert all(p.exists() for p in paths)
    assert "frozen-time" in (tmp_path / "summary.md").read_text()


def test_study_resumes_without_recomputing(tmp_path, monkeypatch):
    first = st.run_study(tmp_path, SMALL, workers=1, progress=False)
    csv_before = first.csv_path.read_text()
    again = st.run_study(tmp_path, SMALL, workers=1, progress=False)
    assert again.computed == 0 and again.reused == 2
    # interrupted run: one group lost, the next group fails -> finished groups kept, CSV untouched
    cases = sorted((tmp_path / "cases").glob("*.json"))
    cases[0].unlink()
    calls = []

    def boom(*a, **k):
        calls.append(a)
        raise KeyboardInterrupt

    monkeypatch.setattr(st, "run_group", boom)
    with pytest.raises(KeyboardInterrupt):
        st.run_study(tmp_path, SMALL, workers=1, progress=False)
    assert len(calls) == 1
    assert first.csv_path.read_text() == csv_before
    assert not list(tmp_path.glob("*.tmp*")) and not list((tmp_path / "cases").glob("*.tmp*"))
    monkeypatch.undo()
    resumed = st.run_study(tmp_path, SMALL, workers=1, progress=False)
    assert resumed.computed == 1 and resumed.reused == 1
    assert _table(resumed.rows) == _table(first.rows)


def test_process_pool_gives_the_same_table(tmp_path):
    serial = st.run_study(tmp_path / "a", SMALL, workers=1, progress=False)
    pooled = st.run_study(tmp_path / "b", SMALL, workers=2, progress=False)
    assert _table(pooled.rows) == _table(serial.rows)


def test_dask_local_cluster_gives_the_same_table(tmp_path):
    distributed = pytest.importorskip("distributed")
    serial = st.run_study(tmp_path / "a", SMALL, workers=1, progress=False)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster, distributed.Client(cluster) as client:
        res = st.run_study(tmp_path / "b", SMALL, executor=client.get_executor(), progress=False)
    assert _table(res.rows) == _table(serial.rows)


def test_study_cli(tmp_path, capsys):
    out = tmp_path / "study"
    code = main(["study", "--out", str(out), "--spans", "6.111", "--rates", "-2:2:3", "--outboard-ea", "0.33",
                 "--spring-gj", "1", "--modes", "6", "--workers", "1", "--quiet"])
    assert code == 0
    assert (out / "study.csv").exists() and (out / "summary.md").exists() and (out / "study_span_6.111.png").exists()
    assert len(st.read_csv(out / "study.csv")) == 3


def test_flutter_cli_asapp_echoes_inputs(capsys):
    code = main(["flutter", "--wing", "asapp", "--span", "6.111", "--outboard-ea", "0.13", "--spring-gj", "0.01",
                 "--rate", "10", "--json"])
    assert code == 0
    d = json.loads(capsys.readouterr().out)
    assert d["status"] == "flutter" and d["rate"] == 10 and d["outboard_ea"] == 0.13 and d["spring_gj"] == 0.01
    assert d["span"] == pytest.approx(6.111)
    base = aerostate.flutter(aerostate.asapp(6.111, 0.13, 0.01)).flutter_speed
    assert d["flutter_speed"] > base        # frozen-time: extension raises V_F
    assert {"flutter_speed", "flutter_frequency", "flutter_mode", "divergence_speed", "status"} <= set(d)


def test_cli_rejects_asapp_options_for_other_wings(capsys):
    assert main(["flutter", "--wing", "goland", "--span", "6.0"]) == 2
    assert "--wing asapp" in capsys.readouterr().err


def test_bad_rate_range(capsys):
    assert main(["study", "--out", "x", "--rates", "5:1:3"]) == 2
    assert "LO < HI" in capsys.readouterr().err
