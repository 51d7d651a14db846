"""The hostile trial of issue 22, kept: every case with its exit status and the first words of its message.

Cases run the CLI in this process (``aerostate.cli.main``) unless they need a process of their own
(Ctrl-C while the package loads). The cache-tamper cases are in tests/test_reliability_cache.py and
the model-quality cases in tests/test_model_quality.py. A seeded random part throws malformed
values at the numeric options.
"""

import csv
import json
import math
import random
import signal
import subprocess
import sys
import time
from functools import partial
from pathlib import Path

import numpy as np
import pytest

import aerostate
from aerostate.cli import main
from aerostate.errors import Interrupted, InvalidParameterError

LONG = "a" * 300
GOLAND_TOML = """name = "w"
[[section]]
length = 6.096
elements = {elements}
chord = 1.8288
mass = 35.71
pitch_inertia = 8.64
elastic_axis = 0.33
center_of_gravity = 0.43
EI = 9.77e6
GJ = 9.87e5
"""


def run(argv, capsys, code):
    """``main(argv)`` must return ``code``; returns (stdout, stderr), stderr at most one line."""
    got = main(argv)
    out, err = capsys.readouterr()
    assert got == code, (argv, got, err)
    assert err.count("\n") <= 1 and "Traceback" not in err, err
    return out, err


# ---- (exit status, first words of stderr) for argv: bad input, one line naming what was wrong ----------------
CASES = [
    # item 2: absurd densities, physically allowed but numerically meaningless, refused with the reason
    (["flutter", "--wing", "goland", "--density", "1e-30"], 2, "aerostate flutter: error: --density = 1e-30 is not "
     "allowed; the wing's mass ratio"),
    (["flutter", "--wing", "goland", "--density", "1e-15"], 2, "aerostate flutter: error: --density = 1e-15"),
    (["flutter", "--wing", "goland", "--density", "1e308"], 2, "aerostate flutter: error: --density = '1e308' is not "
     "allowed; it must be a finite number > 0 and <= 20000"),
    # tracebacks: names over 255 characters, refused at parse time
    (["flutter", "--wing", "goland", "--plot", LONG + ".png"], 2, "aerostate flutter: error: --plot = 'aaa"),
    (["rate-limits", "--out", LONG], 2, "aerostate rate-limits: error: --out = 'aaa"),
    (["rate-limits", "--plot", LONG + ".png"], 2, "aerostate rate-limits: error: --plot = 'aaa"),
    (["report", "--out", LONG], 2, "aerostate report: error: --out = 'aaa"),
    (["study", "--out", LONG], 2, "aerostate study: error: --out = 'aaa"),
    (["statespace", "--wing", "goland", "--speed", "100", "--out", LONG + ".npz"], 2,
     "aerostate statespace: error: --out = 'aaa"),
    (["simulate", "--speed", "100", "--out", LONG + ".csv"], 2, "aerostate simulate: error: --out = 'aaa"),
    (["simulate", "--speed", "100", "--out", "x.csv", "--plot", LONG + ".png"], 2,
     "aerostate simulate: error: --plot = 'aaa"),
    (["flutter", "--wing", "a" * 5000], 2, "aerostate flutter: error: --wing = 'aaa"),
    # unclear messages: the option, not a field deep inside
    (["simulate", "--speed", "100", "--t-end", "1e9", "--out", "x.csv"], 2,
     "aerostate simulate: error: --t-end = 1000000000.0 is not allowed; its"),
    (["simulate", "--speed", "100", "--start", "1.0", "--out", "x.csv"], 2,
     "aerostate simulate: error: --start = 1.0 is not allowed"),
    (["rate-limits", "--spans", "1:2"], 2, "aerostate rate-limits: error: --spans = '1:2' is not allowed"),
    # cosmetics: conflicting options refused, duplicates refused, an extension without a name
    (["rate-limits", "--decay", "1", "--decay-fraction", "0.3"], 2, "aerostate rate-limits: error: --decay-fraction"),
    (["rate-limits", "--amplification", "5", "--gamma-factor", "2"], 2,
     "aerostate rate-limits: error: --gamma-factor"),
    (["rate-limits", "--gamma", "25", "--gamma-factor", "2"], 2, "aerostate rate-limits: error: --gamma-factor"),
    (["flutter", "--wing", "goland", "--rfa", "minimum-state"], 2, "aerostate flutter: error: --rfa"),
    (["rate-limits", "--speeds", "90 90"], 2, "aerostate rate-limits: error: --speeds = '90 90'"),
    (["rate-limits", "--speeds", "90:90:3"], 2, "aerostate rate-limits: error: --speeds = '90:90:3'"),
    (["statespace", "--wing", "goland", "--speed", "100", "--out", ".npz"], 2,
     "aerostate statespace: error: --out = '.npz' is not allowed; give a file name before the extension"),
    (["simulate", "--speed", "100", "--start", "7", "--end", "7", "--out", "x.csv"], 2,
     "aerostate simulate: error: --end = 7.0"),
]


@pytest.mark.parametrize("argv, code, first", CASES, ids=[" ".join(c[0])[:60] for c in CASES])
def test_hostile_case(argv, code, first, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    _, err = run(argv, capsys, code)
    assert err.startswith(first), err


# ---- silent wrong answers -------------------------------------------------------------------------------------

@pytest.mark.parametrize("max_speed", ["1e8", "1e9"])
def test_a_huge_max_speed_finds_the_same_flutter_point(max_speed, capsys):
    """Goland flutters at 137 m/s in 1st torsion (Goland's published 137.2 m/s; docs/validation.md)."""
    out, _ = run(["flutter", "--wing", "goland", "--max-speed", max_speed, "--json"], capsys, 0)
    d = json.loads(out)
    ref = aerostate.flutter(aerostate.goland())                       # the default 340 m/s sweep
    assert d["flutter_mode_label"] == "1st torsion" == ref.flutter_mode_label
    assert d["flutter_speed"] == pytest.approx(ref.flutter_speed, rel=1e-4)
    assert abs(d["flutter_speed"] - 137.2) < 0.5


def test_an_overflowing_simulation_stops_with_status_overflow_and_exit_4(capsys, tmp_path):
    """The issue's run was --t-end 6 at the default step; 4.5 s at 1 ms overflows the same way, faster."""
    out_csv = tmp_path / "overflow.csv"
    out, err = run(["simulate", "--speed", "400", "--t-end", "4.5", "--step", "1e-3", "--out", str(out_csv)], capsys, 4)
    assert out.startswith("simulate: status overflow (the state overflowed") and err == ""   # no RuntimeWarning
    with out_csv.open() as fh:
        rows = list(csv.reader(fh))[1:]
    assert rows and all(math.isfinite(float(x)) for row in rows for x in row)      # 8302 nan/inf cells before
    assert "diverged" in out


def test_a_growing_run_says_it_diverged():
    fam = partial(aerostate.asapp, outboard_ea=0.33, spring_gj=1.0)
    from aerostate.schedule import ramp

    sim = aerostate.simulate(fam, 400.0, ramp(6.096, 7.62, 10.0), method="magnus4", step=1e-3, t_end=0.3)
    z = np.linalg.norm(sim.states, axis=0)
    grown = z > 1e6 * z[0]                                     # the stated bound, measured here independently
    assert grown.any() and sim.stats["diverged_at"] == pytest.approx(sim.t[np.argmax(grown)])
    assert "diverged" in sim.message and sim.status == "ok"


def test_an_upper_case_extension_writes_the_file_named(capsys, tmp_path):
    argv = ["statespace", "--wing", "goland", "--elements", "6", "--modes", "4", "--speed", "100", "--out"]
    out, _ = run(argv + [str(tmp_path / "UP.NPZ")], capsys, 0)
    assert (tmp_path / "UP.NPZ").is_file() and not (tmp_path / "UP.NPZ.npz").exists()
    assert out.rstrip().endswith(str(tmp_path / "UP.NPZ"))
    run(argv + [str(tmp_path / "UP.MAT")], capsys, 0)
    assert (tmp_path / "UP.MAT").is_file() and not (tmp_path / "UP.MAT.mat").exists()
    import scipy.io

    with np.load(tmp_path / "UP.NPZ") as z:
        assert np.array_equal(z["A"], scipy.io.loadmat(tmp_path / "UP.MAT")["A"])


def test_an_interrupted_rate_limits_run_without_out_keeps_and_names_its_folder(capsys, monkeypatch):
    seen = {}

    def interrupted(folder, *a, **k):
        (Path(folder) / "cases").mkdir(parents=True)
        (Path(folder) / "cases" / "one.json").write_text("{}")
        seen["folder"] = Path(folder)
        raise Interrupted(2, 4, "airspeeds")

    monkeypatch.setattr("aerostate.studies.envelope.run_envelopes", interrupted)
    _, err = run(["rate-limits", "--speeds", "80 84 88 92", "--quiet"], capsys, 130)
    folder = seen["folder"]
    try:
        assert err.startswith(f"aerostate rate-limits: interrupted: 2 of 4 airspeeds saved in {folder}; rerun "
                              f"with --out {folder}")
        assert (folder / "cases" / "one.json").is_file()
    finally:
        import shutil

        shutil.rmtree(folder, ignore_errors=True)


@pytest.mark.parametrize("gain", [lambda f: np.ones((1, f)) * (1 + 1j), lambda f: "abc", lambda f: [[1.0, 2.0], [3.0]]])
def test_a_non_real_or_malformed_gain_is_an_error_naming_the_controller(gain):
    lpv = aerostate.lpv(partial(aerostate.asapp, outboard_ea=0.33, elements=(4, 2)), 90.0, spans=(6.096, 6.858),
                        modes=2, lags=1)
    with pytest.raises(InvalidParameterError, match="with_feedback: controller = "):
        lpv.with_feedback(gain(lpv.free_states))


# ---- wing files: the file, the section and the key -------------------------------------------------------------

def test_an_error_in_a_wing_file_names_the_file_section_and_key(capsys, tmp_path):
    (tmp_path / "elements_zero.toml").write_text(GOLAND_TOML.format(elements=0))
    _, err = run(["flutter", "--wing", str(tmp_path / "elements_zero.toml")], capsys, 2)
    assert err.startswith("aerostate flutter: error: elements_zero.toml: section 1: elements = 0 is not allowed")
    (tmp_path / "dens.toml").write_text("density = 0.0\n" + GOLAND_TOML.format(elements=4))
    _, err = run(["flutter", "--wing", str(tmp_path / "dens.toml")], capsys, 2)
    assert err.startswith("aerostate flutter: error: dens.toml: density = 0.0 is not allowed")


def test_a_byte_order_mark_is_accepted(capsys, tmp_path):
    (tmp_path / "bom.toml").write_bytes(b"\xef\xbb\xbf" + GOLAND_TOML.format(elements=8).encode())
    out, _ = run(["modes", "--wing", str(tmp_path / "bom.toml"), "--count", "2", "--json"], capsys, 0)
    ref = aerostate.modes(aerostate.goland(elements=8), count=2).frequencies
    assert json.loads(out)["frequencies"] == pytest.approx(ref.tolist())


# ---- outputs ---------------------------------------------------------------------------------------------------

class _Full:
    """A stdout whose writes fail like ``> /dev/full``."""

    def write(self, text):
        raise OSError(28, "No space left on device")

    def flush(self):
        pass

    def fileno(self):
        raise OSError(9, "no file descriptor")


def test_a_full_stdout_says_it_was_stdout(capsys, monkeypatch):
    monkeypatch.setattr(sys, "stdout", _Full())
    assert main(["modes", "--wing", "goland", "--elements", "4", "--count", "2"]) == 2
    assert capsys.readouterr().err.startswith("aerostate modes: error: cannot write to standard output: No space")


def test_errors_stay_off_stdout_when_stderr_is_closed(capsys, monkeypatch):
    monkeypatch.setattr(sys, "stderr", None)          # what Python sets when started with 2>&-
    assert main(["modes", "--wing", "goland", "--count", "0"]) == 2
    assert main(["modes", "--wing", "goland", "--elements", "0"]) == 2
    assert capsys.readouterr().out == ""


def test_ctrl_c_while_the_package_loads_is_one_line_and_130():
    """Through the console script's entry (outside the package), SIGINT restored to its default."""
    p = subprocess.Popen([sys.executable, "-c", "import sys, aerostate_entry; sys.exit(aerostate_entry.run())",
                          "flutter", "--wing", "goland"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    time.sleep(0.3)
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=120)
    assert p.returncode == 130, err
    assert err.decode().strip() in ("aerostate: interrupted", "aerostate flutter: interrupted")


# ---- seeded: malformed numbers on every numeric option of flutter and rate-limits -------------------------------

def _malformed(rng: random.Random) -> str:
    return rng.choice(["nan", "inf", "-inf", "1e400", "", " ", "1,5", "0x10", "--", "1e", "+-1", "1/2", "ten"])


@pytest.mark.parametrize("seed", range(6))
def test_seeded_malformed_numbers_are_one_line_naming_the_option(seed, capsys):
    rng = random.Random(22_000 + seed)
    cmd, opts = rng.choice([("flutter", ["--density", "--max-speed", "--rate", "--span", "--spring-gj"]),
                            ("rate-limits", ["--decay", "--amplification", "--tolerance", "--search-limit",
                                             "--ramp-time"])])
    opt = rng.choice(opts)
    value = _malformed(rng)
    argv = [cmd, *(["--wing", "asapp"] if cmd == "flutter" else []), f"{opt}={value}"]
    _, err = run(argv, capsys, 2)
    assert err.startswith(f"aerostate {cmd}: error: {opt}") or err.startswith(f"aerostate {cmd}: error: argument")
