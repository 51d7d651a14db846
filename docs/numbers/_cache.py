"""Helpers of the generator modules: in-process memo and an on-disk cache for slow computations.

The disk cache lives in a folder under the system temporary directory and is keyed by a hash
of the source of the ``aerostate`` package and of ``docs/numbers``: any change of the code
recomputes, so a cached value can never hide drift.
"""

from __future__ import annotations

import hashlib
import json
import tempfile
from collections.abc import Callable
from functools import lru_cache
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


@lru_cache(maxsize=1)
def source_hash() -> str:
    """Hash of every ``.py`` file of ``aerostate/``, ``docs/numbers/`` and ``examples/``."""
    h = hashlib.sha256()
    for folder in ("aerostate", "docs/numbers", "examples", "tests/rayleigh_ritz.py"):
        base = ROOT / folder
        files = [base] if base.is_file() else sorted(base.rglob("*.py"))
        for f in files:
            h.update(str(f.relative_to(ROOT)).encode())
            h.update(f.read_bytes())
    return h.hexdigest()[:16]


def disk_cached(name: str, func: Callable[[], object]) -> object:
    """``func()`` (JSON-serialisable), cached on disk under the current source hash."""
    folder = Path(tempfile.gettempdir()) / "aerostate-docs-numbers"
    path = folder / f"{name}-{source_hash()}.json"
    if path.exists():
        try:
            return json.loads(path.read_text())
        except (OSError, ValueError):
            pass
    value = func()
    folder.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp")
    tmp.write_text(json.dumps(value))
    tmp.replace(path)
    return value


def pct(value: float, reference: float) -> float:
    """Relative difference in percent."""
    return 100.0 * (value / reference - 1.0)
