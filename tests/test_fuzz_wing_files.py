"""Fuzz the wing-file path: generated TOML wing files, valid and broken, through the CLI.

Every file gives a result (exit 0) or exactly one line with exit status 2; never a traceback.
The generator is seeded (reproducible) and mixes valid wings with every kind of damage a
hand-written file has: missing and unknown keys, booleans, strings, arrays, NaN and infinities,
zeros and negatives, wrong tables, syntax errors, non-UTF-8 bytes.
"""

import random

import pytest

from aerostate.cli import main

KEYS = {"length": 2.0, "elements": 3, "chord": 0.5, "mass": 1.0, "pitch_inertia": 0.01, "elastic_axis": 0.4,
        "center_of_gravity": 0.45, "EI": 100.0, "GJ": 50.0}
BAD_VALUES = ["true", "false", '"1.0"', "[1.0, 2.0]", "nan", "inf", "-inf", "0", "-1.0", "1e400", "{ a = 1 }",
              "0.5", "3.0", "1e-300", '""', "2026-12-15"]


def _toml(rng: random.Random) -> bytes:
    kind = rng.random()
    if kind < 0.05:
        return bytes(rng.randrange(256) for _ in range(40))                      # not text
    if kind < 0.10:
        return b'name = "w"\n[[section]\nlength = 2\n'                              # broken syntax
    lines = [f'name = "{rng.choice(["w", "wing 2"])}"']
    if rng.random() < 0.3:
        lines.append(f"density = {rng.choice(['1.2', '0.0889', *BAD_VALUES])}")
    if rng.random() < 0.05:
        lines.append(f"{rng.choice(['span', 'Density', 'sections'])} = 1.0")     # unknown top-level key
    for _ in range(rng.choice([0, 1, 1, 1, 2, 3])):
        lines.append("[[section]]")
        values = {k: repr(v) for k, v in KEYS.items()}
        values["elements"] = str(rng.randint(1, 4))
        values["length"] = repr(round(rng.uniform(0.5, 3.0), 3))
        if rng.random() < 0.5:
            values[rng.choice(list(KEYS))] = rng.choice(BAD_VALUES)
        if rng.random() < 0.15:
            values.pop(rng.choice(list(KEYS)))
        if rng.random() < 0.1:
            values[rng.choice(["telescoping", "Mass", "ea"])] = rng.choice(["true", "1", '"yes"'])
        lines += [f"{k} = {v}" for k, v in values.items()]
    return ("\n".join(lines) + "\n").encode()


@pytest.mark.parametrize("seed", range(60))
def test_a_generated_wing_file_gives_a_result_or_one_line(seed, tmp_path, capsys):
    path = tmp_path / "wing.toml"
    path.write_bytes(_toml(random.Random(seed)))
    rc = main(["modes", "--wing", str(path), "--count", "2", "--json"])
    out = capsys.readouterr()
    assert rc in (0, 2), (rc, out.err)
    assert "Traceback" not in out.err
    if rc == 2:
        assert out.err.count("\n") == 1 and "error" in out.err
    else:
        assert out.out.startswith("{")
