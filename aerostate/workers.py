"""Worker processes that behave: they leave Ctrl-C to their parent and exit when their parent dies.

:func:`process_pool` is the process pool every study and envelope uses. Its workers

- ignore SIGINT, so that a Ctrl-C in the terminal reaches only the parent, which keeps what
  has finished, cancels the rest and stops its workers (:mod:`aerostate.studies.runner`);
- exit as soon as their parent process is gone (``kill -9`` of the parent must not leave
  orphans computing for minutes): on Linux the kernel sends them SIGKILL when the parent dies
  (``prctl(PR_SET_PDEATHSIG)``), elsewhere a watchdog thread checks the parent every second.

Examples
--------
>>> with process_pool(1) as pool:
...     pool.submit(pow, 2, 10).result()
1024
"""

from __future__ import annotations

import ctypes
import multiprocessing
import os
import signal
import sys
import threading
import time
from concurrent.futures import ProcessPoolExecutor

__all__ = ["process_pool", "sdp_pool", "stop_pool", "worker_initializer"]

_PR_SET_PDEATHSIG = 1


def _watch_parent(parent: int) -> None:
    while True:
        time.sleep(1.0)
        if os.getppid() != parent:
            os._exit(1)


def worker_initializer(parent: int | None = None) -> None:
    """Run in every worker: ignore SIGINT, die with the parent."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    parent = os.getppid() if parent is None else parent
    if sys.platform.startswith("linux"):
        try:
            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
        except (OSError, AttributeError):  # pragma: no cover - no prctl
            pass
    if os.getppid() != parent:  # the parent died before the death signal was armed
        os._exit(1)
    threading.Thread(target=_watch_parent, args=(parent,), daemon=True).start()


def process_pool(workers: int, context: str | None = None) -> ProcessPoolExecutor:
    """A ``ProcessPoolExecutor`` of ``workers`` processes with :func:`worker_initializer`.

    ``context`` ``"spawn"`` for work after an SDP solve in the parent (a forked child can inherit
    a locked solver thread pool), else the platform default.
    """
    ctx = multiprocessing.get_context(context) if context else None
    return ProcessPoolExecutor(max_workers=int(workers), mp_context=ctx, initializer=worker_initializer,
                               initargs=(os.getpid(),))


def sdp_pool(workers: int = 2) -> ProcessPoolExecutor:
    """A process pool safe for SDP solves: workers are *spawned*, not forked.

    Clarabel's linear algebra runs on a thread pool; a process forked after the parent
    has solved an SDP inherits that pool's locks and can hang (seen here: a forked pool
    created after a solve in the parent never started its tasks). Spawned workers import
    aerostate afresh (about 2 s each) and are safe whatever the parent did. Like every pool of
    aerostate (:func:`aerostate.workers.process_pool`) they ignore Ctrl-C and exit with their parent.
    """
    return process_pool(workers, context="spawn")


def stop_pool(pool: ProcessPoolExecutor) -> None:
    """Cancel what has not started and terminate the workers now (after a Ctrl-C)."""
    from concurrent.futures import InvalidStateError

    procs = list((getattr(pool, "_processes", None) or {}).values())
    manager = getattr(pool, "_executor_manager_thread", None)
    previous = threading.excepthook

    def quiet(args: threading.ExceptHookArgs) -> None:
        # CPython < 3.12: the pool's manager thread sets an exception on futures we cancelled
        if not issubclass(args.exc_type, InvalidStateError):
            previous(args)

    threading.excepthook = quiet
    try:
        pool.shutdown(wait=False, cancel_futures=True)
        for proc in procs:
            try:
                proc.terminate()
            except (OSError, ValueError, AttributeError):  # pragma: no cover - already gone
                pass
        for proc in procs:
            proc.join(timeout=5)
        if manager is not None:
            manager.join(timeout=5)
    finally:
        threading.excepthook = previous
