"""Every reference from the code and the docs to a section of a document in docs/ can be followed.

A citation "docs/<file>.md section N" (also "sections N, M", "section N.M", "docs/<file>.md N.M")
must name a file that exists and a section that exists: a heading "## N." or "### N.M" (or
deeper). Nothing may cite the design specification MODEL.md, which is not part of the repository.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SOURCES = [ROOT / "README.md", ROOT / "CONTRIBUTING.md", *sorted((ROOT / "docs").glob("*.md")),
           *sorted((ROOT / "aerostate").rglob("*.py")), *sorted((ROOT / "tests").glob("*.py")),
           *sorted((ROOT / "examples").glob("*.py")), *sorted((ROOT / "benchmarks").glob("*.py")),
           *sorted((ROOT / "docs" / "numbers").glob("*.py"))]
NUM = r"\d+(?:\.\d+)*"
CITE = re.compile(rf"docs/(?P<file>[\w-]+\.md)(?:'s)?,?\s+(?:(?:sections?|§)\s+)?(?P<nums>{NUM}(?:\s*(?:,|and|-)\s*{NUM})*)")
DOC = re.compile(r"docs/(?P<file>[\w-]+\.md)")
HEADING = re.compile(rf"^#{{2,6}}\s+(?P<num>{NUM})\.?\s", re.M)


def _sections(path: Path) -> set[str]:
    return {m.group("num") for m in HEADING.finditer(path.read_text())}


def citations():
    out = []
    for src in SOURCES:
        if src.name == "test_docs_references.py":
            continue
        text = src.read_text()
        for m in CITE.finditer(text):
            line = text[: m.start()].count("\n") + 1
            for num in re.findall(NUM, m.group("nums")):
                out.append((f"{src.relative_to(ROOT)}:{line}", m.group("file"), num))
    return out


CITATIONS = citations()


def test_the_scan_finds_the_citations():
    assert len(CITATIONS) > 60
    assert any(f == "model.md" for _, f, _ in CITATIONS)


@pytest.mark.parametrize("where, file, num", CITATIONS, ids=[f"{w}->{f}:{n}" for w, f, n in CITATIONS])
def test_cited_section_exists(where, file, num):
    path = ROOT / "docs" / file
    assert path.exists(), f"{where} cites docs/{file}, which does not exist"
    assert num in _sections(path), f"{where} cites docs/{file} section {num}; its sections: {sorted(_sections(path))}"


def test_every_cited_document_exists():
    missing = []
    for src in SOURCES:
        for m in DOC.finditer(src.read_text()):
            if not (ROOT / "docs" / m.group("file")).exists():
                missing.append(f"{src.relative_to(ROOT)}: docs/{m.group('file')}")
    assert not missing


def test_nothing_cites_the_external_design_specification():
    bad = [str(src.relative_to(ROOT)) for src in SOURCES
           if src.name != "test_docs_references.py" and re.search(r"\bMODEL(?:\.md|'s)", src.read_text())]
    assert not bad
