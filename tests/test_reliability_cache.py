"""A cached case is reused only when it is the case asked for: key, identity and row count are checked."""

import json
import logging

import pytest

from aerostate.studies.frozen import StudyConfig, run_study
from aerostate.studies.runner import Task, run_cached

CFG = StudyConfig(spans=(6.111,), rates=(-1.0, 0.0, 1.0), outboard_ea=(0.13, 0.33), spring_gj=(1.0,),
                  elements=(4, 2))


def _task(i, rows=2):
    return Task(f"k{i}", (i, rows), {"case": i, "settings": [1, 2]}, rows)


def _fn(i, rows):
    return {"rows": [{"case": i, "row": r} for r in range(rows)]}


def test_trustworthy_records_are_reused(tmp_path):
    tasks = [_task(i) for i in range(3)]
    _, computed, reused = run_cached(tasks, _fn, tmp_path, workers=1)
    assert (computed, reused) == (3, 0)
    _, computed, reused = run_cached(tasks, _fn, tmp_path, workers=1)
    assert (computed, reused) == (0, 3)


@pytest.mark.parametrize("damage", ["fewer_rows", "other_case", "other_settings", "not_json", "no_rows", "list"])
def test_damaged_or_foreign_records_are_recomputed_with_a_warning(tmp_path, damage, caplog):
    tasks = [_task(0), _task(1)]
    run_cached(tasks, _fn, tmp_path, workers=1)
    path = tmp_path / "k0.json"
    rec = json.loads(path.read_text())
    if damage == "fewer_rows":
        rec["rows"] = rec["rows"][:1]
    elif damage == "other_case":
        rec = json.loads((tmp_path / "k1.json").read_text())      # another case's file copied over it
    elif damage == "other_settings":
        rec["identity"]["settings"] = [1, 3]
    path.write_text({"not_json": "{not json", "no_rows": json.dumps({"key": "k0"}),
                     "list": json.dumps([1, 2])}.get(damage) or json.dumps(rec))
    with caplog.at_level(logging.WARNING, logger="aerostate.studies.runner"):
        done, computed, reused = run_cached(tasks, _fn, tmp_path, workers=1)
    assert (computed, reused) == (1, 1)
    assert done["k0"]["rows"] == _fn(0, 2)["rows"]
    assert any("k0.json" in r.message and "recomputing" in r.message for r in caplog.records)


def test_a_study_does_not_trust_a_group_file_copied_from_another_group(tmp_path):
    first = run_study(tmp_path, CFG, workers=1, progress=False)
    files = sorted((tmp_path / "cases").glob("*.json"))
    files[0].write_text(files[1].read_text())                     # 41 duplicated rows and one group missing, before
    again = run_study(tmp_path, CFG, workers=1, progress=False)
    assert (again.computed, again.reused) == (1, 1)
    key = lambda r: (r["outboard_ea"], r["rate"])  # noqa: E731
    assert sorted(map(key, again.rows)) == sorted(map(key, first.rows))
    assert len({key(r) for r in again.rows}) == len(again.rows) == 6


def test_a_record_that_lost_rows_is_caught_without_a_stated_row_count(tmp_path):
    """Tasks whose row count is not known in advance: the count written with the record is checked."""
    tasks = [Task("k0", (0, 3), {"case": 0})]
    run_cached(tasks, _fn, tmp_path, workers=1)
    path = tmp_path / "k0.json"
    rec = json.loads(path.read_text())
    rec["rows"] = rec["rows"][:2]
    path.write_text(json.dumps(rec))
    _, computed, reused = run_cached(tasks, _fn, tmp_path, workers=1)
    assert (computed, reused) == (1, 0)


@pytest.mark.parametrize("edit", [
    lambda row: row.update(flutter_speed=row["flutter_speed"] * 1.1),
    lambda row: row.update(status="no_flutter"),
    lambda row: row.update(flutter_speed="fast"),
    lambda row: row.clear(),
])
def test_an_edited_study_record_is_recomputed_with_a_log_line(tmp_path, edit, caplog):
    """Issue 22 item 7: a cached flutter_speed x 1.1, a status set to no_flutter, "fast", an emptied row."""
    cfg = StudyConfig(spans=(6.111,), rates=(0.0, 1.0), outboard_ea=(0.33,), spring_gj=(1.0,), elements=(4, 2))
    first = run_study(tmp_path, cfg, workers=1, progress=False)
    [path] = (tmp_path / "cases").glob("*.json")
    rec = json.loads(path.read_text())
    edit(rec["rows"][0])
    path.write_text(json.dumps(rec))
    with caplog.at_level(logging.WARNING, logger="aerostate.studies.runner"):
        again = run_study(tmp_path, cfg, workers=1, progress=False)
    assert (again.computed, again.reused) == (1, 0)
    assert any(path.name in r.message and "checksum" in r.message for r in caplog.records)
    assert [r["flutter_speed"] for r in again.rows] == [r["flutter_speed"] for r in first.rows]


def test_rows_set_to_null_are_a_bad_record(tmp_path, caplog):
    tasks = [_task(0)]
    run_cached(tasks, _fn, tmp_path, workers=1)
    path = tmp_path / "k0.json"
    for rows in (None, [None, None]):
        rec = json.loads(path.read_text())
        rec["rows"] = rows
        path.write_text(json.dumps(rec))
        with caplog.at_level(logging.WARNING, logger="aerostate.studies.runner"):
            done, computed, reused = run_cached(tasks, _fn, tmp_path, workers=1)
        assert (computed, reused) == (1, 0) and done["k0"]["rows"] == _fn(0, 2)["rows"]
        assert "recomputing" in caplog.records[-1].message


def test_an_edited_rate_limit_record_is_recomputed(tmp_path, caplog):
    """extension_limit 1.0 -> 9.99 in a cached airspeed of rate-limits --out."""
    from aerostate.studies.runner import record_checksum

    tasks = [_task(0)]
    run_cached(tasks, _fn, tmp_path, workers=1)
    path = tmp_path / "k0.json"
    rec = json.loads(path.read_text())
    assert rec["checksum"] == record_checksum(rec)
    rec["rows"][0]["extension_limit"] = 9.99
    path.write_text(json.dumps(rec))
    with caplog.at_level(logging.WARNING, logger="aerostate.studies.runner"):
        done, computed, reused = run_cached(tasks, _fn, tmp_path, workers=1)
    assert (computed, reused) == (1, 0) and "extension_limit" not in done["k0"]["rows"][0]
