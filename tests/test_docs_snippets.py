"""Every Python snippet in README.md and the docs runs, and its printed output is what the page says.

Python blocks (```python fences) in the checked documents are doctest sessions (``>>>`` lines with
their output); this test runs each block as one doctest and fails on any difference. A block that
is not a doctest session is an error here, so no snippet can go unchecked. A block whose first line
is ``# slow`` runs only with ``-m slow``.
"""

from __future__ import annotations

import doctest
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: Documents whose snippets are checked (docs/time-varying.md and docs/lpv.md: see issue 12).
DOCUMENTS = ("README.md", "docs/model.md", "docs/validation.md", "docs/morphing.md", "docs/statespace.md")
FENCE = re.compile(r"^```python\n(.*?)^```", re.S | re.M)
FLAGS = doctest.NORMALIZE_WHITESPACE | doctest.ELLIPSIS


def blocks():
    out = []
    for doc in DOCUMENTS:
        text = (ROOT / doc).read_text()
        for m in FENCE.finditer(text):
            line = text[: m.start()].count("\n") + 2
            body = m.group(1)
            slow = body.lstrip().startswith("# slow")
            out.append(pytest.param(doc, line, body, id=f"{doc}:{line}",
                                    marks=[pytest.mark.slow] if slow else []))
    return out


def test_there_are_snippets():
    assert len(blocks()) >= 4


@pytest.mark.parametrize("doc, line, body", blocks())
def test_snippet_runs_and_prints_what_the_page_says(doc, line, body):
    parser = doctest.DocTestParser()
    test = parser.get_doctest(body, {"__name__": "__snippet__"}, f"{doc}:{line}", doc, line - 1)
    assert test.examples, f"{doc}:{line}: a ```python block must be a doctest session (>>> lines)"
    runner = doctest.DocTestRunner(optionflags=FLAGS)
    out = []
    runner.run(test, out=out.append)
    assert runner.failures == 0, "".join(out)
