"""Resumable runs of independent tasks on any ``concurrent.futures`` executor.

The frozen-time study (:mod:`aerostate.studies.frozen`) and the time-domain study
(:mod:`aerostate.studies.timedomain`) both split into independent cases, cache every finished
case as one JSON file (so an interrupted run resumes), and run the rest in this process, on a
process pool, or on any executor (e.g. ``distributed.Client(...).get_executor()``).

A cached case is trusted only when it is the case asked for: the record carries its key, its
identity (the case and every setting that changes its rows) and its rows, and a record whose
key or identity differs, whose row count is not the expected one, or whose content does not match
the SHA-256 checksum stored with it, is recomputed with a warning (a file copied from another case,
a truncated file, a file of another version, an edited value).

Ctrl-C stops promptly: what has finished is saved, the rest is cancelled, the workers are
stopped and :class:`~aerostate.errors.Interrupted` says how many units were saved.
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
import signal
import sys
import threading
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from concurrent.futures import Executor, as_completed
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..errors import Interrupted
from ..workers import process_pool, stop_pool

__all__ = ["Task", "atomic_write", "identity_key", "json_plain", "owned_executor", "record_checksum", "run_cached"]

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class Task:
    """One unit of a study: ``fn(*args)`` cached as ``key.json``.

    Attributes
    ----------
    key : str
        File name of the cached record (a hash of ``identity``).
    args : tuple
        Arguments of the task function.
    identity : dict
        JSON-serialisable description of the case and its settings; a cached record must
        carry exactly this to be reused.
    rows : int or None
        Number of rows the record must hold (None: the count it was written with, stored in the
        record, so a truncated file is still caught).
    """

    key: str
    args: tuple
    identity: dict = field(default_factory=dict)
    rows: int | None = None


def identity_key(identity: dict) -> str:
    """The cache key of a task: a hash of its identity (JSON with sorted keys)."""
    return hashlib.sha256(json.dumps(identity, sort_keys=True).encode()).hexdigest()[:16]


def json_plain(o: Any) -> Any:
    """``default=`` of :func:`json.dumps` for numpy scalars and arrays (records of the studies)."""
    import numpy as np

    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, np.bool_):
        return bool(o)
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(type(o).__name__)


@contextmanager
def owned_executor(executor: Executor | None, workers: int, make: Callable[[int], Executor]) -> Iterator[Executor | None]:
    """``executor`` if given; else ``make(workers)`` (at most 8) when ``workers > 1``, else None (this process).

    A pool made here is shut down on leaving, and stopped at once (workers terminated) when
    leaving by an exception, Ctrl-C included.
    """
    own = make(min(workers, 8)) if executor is None and workers > 1 else None
    try:
        yield executor or own
    except BaseException:
        if own is not None:
            stop_pool(own)
            own = None
        raise
    finally:
        if own is not None:
            own.shutdown()


def atomic_write(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file renamed into place."""
    tmp = path.with_name(path.name + f".tmp{os.getpid()}")
    tmp.write_text(text)
    os.replace(tmp, path)


def _normalised(obj: Any) -> Any:
    return json.loads(json.dumps(obj))


def record_checksum(rec: dict) -> str:
    """SHA-256 of a record's content (JSON with sorted keys), its ``"checksum"`` entry left out."""
    body = {k: v for k, v in rec.items() if k != "checksum"}
    return hashlib.sha256(json.dumps(body, sort_keys=True, default=json_plain).encode()).hexdigest()


def _cached(task: Task, path: Path, desc: str) -> dict | None:
    """The cached record of ``task`` if it is trustworthy, else None (with a warning saying why)."""
    try:
        rec = json.loads(path.read_text())
        rows = rec["rows"]
    except (OSError, UnicodeDecodeError, json.JSONDecodeError, KeyError, TypeError):
        log.warning("%s: cached case %s is unreadable; recomputing it", desc, path.name)
        return None
    if not isinstance(rec, dict) or not isinstance(rows, list):
        log.warning("%s: cached case %s is not a case record; recomputing it", desc, path.name)
        return None
    if rec.get("checksum") != record_checksum(rec):
        # an edited value (flutter_speed x 1.1, a status, a limit) or a record of a version without checksums
        log.warning("%s: cached case %s does not match its checksum (edited, damaged or written by an older "
                    "version); recomputing it", desc, path.name)
        return None
    if rec.get("key") != task.key:
        log.warning("%s: cached case %s belongs to another case (key %r); recomputing it", desc, path.name,
                    rec.get("key"))
        return None
    if rec.get("identity") != _normalised(task.identity):
        log.warning("%s: cached case %s was computed with other settings; recomputing it", desc, path.name)
        return None
    expected = task.rows if task.rows is not None else rec.get("row_count")
    if expected is None or len(rows) != expected:
        log.warning("%s: cached case %s holds %d rows instead of %s; recomputing it", desc, path.name, len(rows),
                    expected)
        return None
    return rec


@contextmanager
def _sigint_deferred() -> Iterator[None]:
    """Hold a Ctrl-C back until the block ends, then raise it as the SIGINT handler in force would.

    A Ctrl-C between writing a record and counting it would report one group fewer than the
    cache holds. The handler is swapped for one that only notes the signal (masking SIGINT with
    ``pthread_sigmask`` is not enough: it masks one thread, and the signal then lands on another
    and still interrupts the main one), so what :class:`~aerostate.errors.Interrupted` says is
    exactly what is on disk. Off the main thread, where no handler can be set, a no-op.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught: list[int] = []
    previous = signal.signal(signal.SIGINT, lambda signum, frame: caught.append(signum))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
        if caught and callable(previous):
            previous(signal.SIGINT, None)
        elif caught and previous == signal.SIG_DFL:
            signal.raise_signal(signal.SIGINT)


def run_cached(tasks: Sequence[Task | tuple[str, tuple]], fn: Callable[..., dict], cache: Path,
               executor: Executor | None = None, workers: int | None = 2, progress: bool | None = None,
               desc: str = "study", what: str = "groups") -> tuple[dict[str, dict], int, int]:
    """Run ``fn(*args)`` for every task not yet cached (and trustworthy) as ``cache/key.json``.

    ``fn`` returns a JSON-serialisable dict holding ``"rows"``; it is stored with the task's key
    and identity. Returns ``(records by key, computed, reused)``. ``executor`` default: a
    process pool of ``workers`` (:func:`aerostate.workers.process_pool`); ``workers`` 1 or 0:
    in this process. A tqdm progress bar on stderr when ``progress`` (default: when stderr is a
    terminal). Ctrl-C raises :class:`~aerostate.errors.Interrupted` after saving what finished.
    """
    tasks = [t if isinstance(t, Task) else Task(t[0], t[1]) for t in tasks]
    cache.mkdir(parents=True, exist_ok=True)
    done: dict[str, dict] = {}
    todo = []
    for task in tasks:
        path = cache / f"{task.key}.json"
        rec = _cached(task, path, desc) if path.exists() else None
        if rec is None:
            todo.append(task)
        else:
            done[task.key] = rec
    reused = len(done)
    show = sys.stderr.isatty() if progress is None else progress
    bar = None
    if show and todo:
        from tqdm import tqdm

        bar = tqdm(total=len(todo), unit=what.rstrip("s") or "case", desc=desc, file=sys.stderr)

    def store(task: Task, rec: dict) -> None:
        rec = _normalised({"key": task.key, "identity": _normalised(task.identity), "row_count": len(rec["rows"]),
                           **rec})
        rec["checksum"] = record_checksum(rec)
        with _sigint_deferred():  # the file on disk and the count said on Ctrl-C change together
            atomic_write(cache / f"{task.key}.json", json.dumps(rec))
            done[task.key] = rec
        if bar is not None:
            bar.update(1)

    own = None
    try:
        if todo:
            if executor is None and (workers or 0) > 1:
                executor = own = process_pool(min(int(workers), len(todo)))
            if executor is None:
                for task in todo:
                    store(task, fn(*task.args))
            else:
                futures = {executor.submit(fn, *task.args): task for task in todo}
                try:
                    for fut in as_completed(futures):
                        store(futures[fut], fut.result())
                except KeyboardInterrupt:
                    for fut in futures:
                        fut.cancel()
                    raise
    except KeyboardInterrupt:
        if own is not None:
            stop_pool(own)
            own = None
        raise Interrupted(len(done), len(tasks), what) from None
    finally:
        if own is not None:
            own.shutdown()
        if bar is not None:
            bar.close()
    return done, len(todo), reused
