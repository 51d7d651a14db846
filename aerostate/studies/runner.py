"""Resumable runs of independent tasks on any ``concurrent.futures`` executor.

The frozen-time study (:mod:`aerostate.studies.frozen`) and the time-domain study
(:mod:`aerostate.studies.timedomain`) both split into independent cases, cache every finished case
as one JSON file (so an interrupted run resumes), and run the rest in this process, on a
process pool, or on any executor (e.g. ``distributed.Client(...).get_executor()``).
"""

from __future__ import annotations

import json
import logging
import os
import sys
from collections.abc import Callable, Sequence
from concurrent.futures import Executor, ProcessPoolExecutor, as_completed
from pathlib import Path

__all__ = ["atomic_write", "run_cached"]

log = logging.getLogger(__name__)


def atomic_write(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file renamed into place."""
    tmp = path.with_name(path.name + f".tmp{os.getpid()}")
    tmp.write_text(text)
    os.replace(tmp, path)


def run_cached(tasks: Sequence[tuple[str, tuple]], fn: Callable[..., dict], cache: Path,
               executor: Executor | None = None, workers: int | None = 2, progress: bool | None = None,
               desc: str = "study") -> tuple[dict[str, dict], int, int]:
    """Run ``fn(*args)`` for every ``(key, args)`` not yet cached as ``cache/key.json``.

    ``fn`` returns a JSON-serialisable dict (it must hold ``"rows"``), stored as it is.
    Returns ``(records by key, computed, reused)``. Unreadable cache files are recomputed
    (with a warning). ``executor`` default: a ``ProcessPoolExecutor(workers)``; ``workers``
    1 or 0: in this process. A tqdm progress bar on stderr when ``progress`` (default: when
    stderr is a terminal).
    """
    cache.mkdir(parents=True, exist_ok=True)
    done: dict[str, dict] = {}
    todo = []
    for key, args in tasks:
        path = cache / f"{key}.json"
        if path.exists():
            try:
                rec = json.loads(path.read_text())
                rec["rows"]
                done[key] = rec
                continue
            except (json.JSONDecodeError, KeyError, TypeError):
                log.warning("%s: discarding unreadable case file %s", desc, path.name)
        todo.append((key, args))
    reused = len(done)
    show = sys.stderr.isatty() if progress is None else progress
    bar = None
    if show and todo:
        from tqdm import tqdm

        bar = tqdm(total=len(todo), unit="case", desc=desc, file=sys.stderr)

    def store(key: str, rec: dict) -> None:
        atomic_write(cache / f"{key}.json", json.dumps(rec))
        done[key] = rec
        if bar is not None:
            bar.update(1)

    own = None
    if todo:
        if executor is None and (workers or 0) > 1:
            executor = own = ProcessPoolExecutor(max_workers=min(int(workers), len(todo)))
        try:
            if executor is None:
                for key, args in todo:
                    store(key, fn(*args))
            else:
                futures = {executor.submit(fn, *args): key for key, args in todo}
                for fut in as_completed(futures):
                    store(futures[fut], fut.result())
        finally:
            if own is not None:
                own.shutdown()
            if bar is not None:
                bar.close()
    return done, len(todo), reused


