"""Messages name what the user passed; each exit status has one meaning (README's table is the code's);
no traceback and no solver chatter on the terminal; search limits are never reported as the wing's."""

import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

import aerostate
from aerostate.cli import EXIT_STATUSES, main

README = Path(__file__).resolve().parents[1] / "README.md"


def test_readme_exit_status_table_is_the_code():
    text = README.read_text()
    table = text[text.index("### Exit statuses"):].split("\n\n")[1]
    rows = [re.match(r"^\| (\d+) \| (.*) \|$", r) for r in table.splitlines()]
    documented = {int(m.group(1)): m.group(2) for m in rows if m}
    assert set(documented) == set(EXIT_STATUSES)
    for code, meaning in EXIT_STATUSES.items():
        assert documented[code].lower().startswith(meaning.split()[0]), (code, documented[code])
    cli_doc = sys.modules["aerostate.cli"].__doc__
    assert all(re.search(rf"^{code}\s", cli_doc, re.M) for code in EXIT_STATUSES)


@pytest.mark.parametrize("argv, names, hides", [
    (["flutter", "--wing", "goland", "--elements", "1"], ["--modes", "element"], []),
    (["flutter", "--wing", "goland", "--method", "ss", "--rfa", "minimum-state", "--lags", "0"], ["--lags"],
     ["n_states"]),
    (["flutter", "--wing", "asapp", "--span", "1e9"], ["frequency"], ["start_speed"]),
    (["modes", "--wing", "goland", "--count", "61"], ["--count", "60"], []),
])
def test_messages_name_what_the_user_passed(argv, names, hides, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    for n in names:
        assert n in err
    for h in hides:
        assert h not in err


def test_version(capsys):
    assert main(["--version"]) == 0
    assert capsys.readouterr().out.strip() == f"aerostate {aerostate.__version__}"


def test_modes_accepts_the_asapp_options(capsys):
    assert main(["modes", "--wing", "asapp", "--span", "6.858", "--count", "3", "--json"]) == 0
    assert len(json.loads(capsys.readouterr().out)["frequencies"]) == 3


def test_an_unreachable_or_malformed_scheduler_is_one_line(capsys, tmp_path):
    pytest.importorskip("distributed")
    assert main(["study", "--out", str(tmp_path / "s"), "--scheduler", "not an address"]) == 2
    assert "HOST:PORT" in capsys.readouterr().err


def test_wing_files_that_are_not_toml_files_are_one_line(tmp_path, capsys):
    (tmp_path / "bin.toml").write_bytes(b"\xff\xfe\x00garbage")
    (tmp_path / "dir.toml").mkdir()
    for path in (tmp_path / "bin.toml", tmp_path / "dir.toml", tmp_path / "missing.toml"):
        assert main(["modes", "--wing", str(path)]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "Traceback" not in err


def test_a_closed_pipe_is_quiet():
    p = subprocess.Popen([sys.executable, "-m", "aerostate", "modes", "--wing", "goland", "--count", "60"],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    p.stdout.close()          # nobody reads: the first write hits a closed pipe
    err = p.stderr.read().decode()
    assert p.wait(timeout=60) in (0, 141) and "Traceback" not in err and "BrokenPipe" not in err


def test_an_internal_error_is_one_line_and_status_1(monkeypatch, capsys):
    def bug(*a, **k):
        raise ZeroDivisionError("a bug")

    monkeypatch.setattr("aerostate.cli.commands.build_model", bug)
    assert main(["flutter", "--wing", "goland"]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "internal error" in err and "report it" in err


def test_the_sweep_end_is_not_reported_as_the_end_of_an_instability(capsys):
    """Goland: the torsion mode flutters at 137 m/s and is still unstable at the last speed searched."""
    r = aerostate.flutter(aerostate.goland())
    rng = [x for x in r.unstable_ranges if x.mode == r.flutter_mode][0]
    assert rng.end_reason == "sweep_end" and not rng.end_known
    assert main(["flutter", "--wing", "goland"]) == 0
    out = capsys.readouterr().out
    assert re.search(r"unstable from 137 to at least \d+(\.\d+)? m/s \(the end of the sweep\)", out)
    assert main(["flutter", "--wing", "goland", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    ours = [x for x in d["unstable_ranges"] if x["mode"] == d["flutter_mode"]][0]
    assert ours["end"] == "sweep_end" and ours["to_speed_is_a_bound"] is True


def test_a_range_that_restabilises_has_a_known_end():
    """Far past flutter with a high max speed, a hump mode can restabilise; whatever ends, says how."""
    r = aerostate.flutter(aerostate.goland(), continue_past=0.5)
    for x in r.unstable_ranges:
        assert x.end_reason in ("restabilised", "sweep_end", "mode_lost")
        if x.end_reason == "restabilised":
            assert x.end < r.speeds[-1]


def test_solver_warnings_do_not_reach_the_terminal(tmp_path):
    """A rate-limit search whose SDPs end "inaccurate" prints its table, not cvxpy's warnings."""
    p = subprocess.run([sys.executable, "-m", "aerostate", "rate-limits", "--no-model-check", "--speeds", "100", "--spans", "6.096:6.6",
                        "--gamma", "1000", "--search-limit", "2", "--tolerance", "0.5", "--modes", "2", "--lags", "1",
                        "--points", "3", "--no-pk", "--workers", "1"], capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    assert "Solution may be inaccurate" not in p.stderr and "UserWarning" not in p.stderr
