"""Every number marked in README.md and docs/*.md agrees with the code that produces it (docs/numbers)."""

import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from docs import numbers  # noqa: E402

REG = numbers.load()
MARKS = numbers.marks()


def test_every_mark_has_a_generator_and_every_generator_a_mark():
    used = {k for _, k, _ in MARKS}
    assert not [k for k in used if k not in REG], "marked numbers without a generator"
    assert not [k for k in REG if k not in used], "generators not used in any document"


@pytest.mark.parametrize("path, key, written",
                         [pytest.param(p, k, v, id=f"{p.name}:{k}",
                                       marks=[pytest.mark.slow] if k in REG and REG[k].slow else [])
                          for p, k, v in MARKS])
def test_marked_number_agrees_with_the_code(path, key, written):
    entry = REG[key]
    assert entry.agrees(written), f"{path.name}: {key} is written {written!r}; the code gives {entry.text()!r}"


def test_the_checker_catches_drift():
    entry = numbers.Entry("x", lambda: 136.817, "{:.2f}", 0.0, 0.0, False)
    assert entry.agrees("136.82") and not entry.agrees("136.80") and not entry.agrees("abc")
    assert numbers.Entry("y", lambda: 2.3e-7, "{:.1e}", 0.0, 0.0, False).agrees("2.3e-07")
