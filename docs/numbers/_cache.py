"""Helpers of the generator modules: in-process memo and an on-disk cache for slow computations.

The disk cache lives in a folder under the system temporary directory and is keyed by a hash
of the source of the ``aerostate`` package, the examples and test helpers the generators use,
and the generator module itself: any change of that code recomputes, so a cached value can
never hide drift.
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
from collections.abc import Callable
from functools import lru_cache
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


#: Sources every cached computation depends on (besides the generator module itself).
SOURCES = ("aerostate", "examples", "tests/rayleigh_ritz.py", "tests/test_rayleigh_ritz.py", "docs/numbers/_cache.py")


@lru_cache(maxsize=None)
def source_hash(module: str | None = None) -> str:
    """Hash of every ``.py`` file of ``SOURCES`` and of the generator ``module`` (a file path)."""
    h = hashlib.sha256()
    paths = [ROOT / s for s in SOURCES] + ([Path(module)] if module else [])
    for base in paths:
        files = [base] if base.is_file() else sorted(base.rglob("*.py"))
        for f in files:
            h.update(str(f.resolve().relative_to(ROOT)).encode())
            h.update(f.read_bytes())
    return h.hexdigest()[:16]


def disk_cached(name: str, func: Callable[[], object], module: str | None = None) -> object:
    """``func()`` (JSON-serialisable), cached on disk under the hash of the sources and of ``module``."""
    folder = Path(tempfile.gettempdir()) / "aerostate-docs-numbers"
    path = folder / f"{name}-{source_hash(module)}.json"
    if path.exists():
        try:
            return json.loads(path.read_text())
        except (OSError, ValueError):
            pass
    value = func()
    folder.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(f".tmp{os.getpid()}")
    tmp.write_text(json.dumps(value))
    tmp.replace(path)
    return value


def pct(value: float, reference: float) -> float:
    """Relative difference in percent."""
    return 100.0 * (value / reference - 1.0)
