"""The time-domain study: simulated growth of the flutter mode against the morphing rate, norm by norm.

What enters: a :class:`TimeDomainConfig`. What leaves: one row per case, measure (local window,
whole maneuver, round trip, periodic wave), rate and norm (``time_domain.csv``, keys
:data:`TD_COLUMNS`; simulated, frozen-time and first-order adiabatic boundaries side by side),
cached per case so that a rerun resumes (:func:`run_time_domain`), the adiabatic prediction alone
without simulation (:func:`predict`), and markdown summaries (:mod:`.summary`). The figures are
drawn by :mod:`aerostate.report`.
"""

from __future__ import annotations

import csv
import os
import time
from concurrent.futures import Executor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..runner import Task, run_cached
from .cases import case_identity, case_key, predict_case, run_case, timed_case
from .config import TD_COLUMNS, TD_MEASURES, TD_VERSION, TimeDomainConfig
from .summary import describe, rate_effect, rate_effect_lines, round_trip_fit, statement, summarize_time_domain

__all__ = ["TD_COLUMNS", "TD_MEASURES", "TD_VERSION", "TimeDomainConfig", "TimeDomainResult", "describe", "rate_effect",
           "predict", "predict_case", "rate_effect_lines", "read_time_domain_csv", "round_trip_fit", "run_case", "run_time_domain", "statement",
           "summarize_time_domain"]


@dataclass(frozen=True)
class TimeDomainResult:
    """Outcome of :func:`run_time_domain`: rows (keys ``TD_COLUMNS``), CSV path, cases computed / reused, wall time."""

    rows: list[dict[str, Any]]
    csv_path: Path
    computed: int
    reused: int
    wall_time: float
    config: TimeDomainConfig


def run_time_domain(out: str | Path, config: TimeDomainConfig | None = None, executor: Executor | None = None,
                    workers: int | None = 2, progress: bool | None = None) -> TimeDomainResult:
    """Run (or resume) the time-domain study and write ``DIR/time_domain.csv``.

    One task per (span, EA, GJ) case on ``executor`` (default a ``ProcessPoolExecutor(workers)``;
    ``workers`` 1 or 0: in this process). Finished cases are cached in
    ``DIR/time_domain_cases``.
    """
    cfg = config or TimeDomainConfig()
    out = Path(out)
    t0 = time.perf_counter()
    tasks = [Task(case_key(cfg, *c), (*c, cfg), case_identity(cfg, *c)) for c in cfg.cases()]
    done, computed, reused = run_cached(tasks, timed_case, out / "time_domain_cases", executor, workers, progress,
                                        "time-domain", "cases")
    rows = [row for t in tasks for row in done[t.key]["rows"]]
    csv_path = out / "time_domain.csv"
    tmp = csv_path.with_name(csv_path.name + f".tmp{os.getpid()}")
    with tmp.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=TD_COLUMNS)
        w.writeheader()
        for row in rows:
            w.writerow({k: ("" if row.get(k) is None else row.get(k)) for k in TD_COLUMNS})
    os.replace(tmp, csv_path)
    return TimeDomainResult(rows, csv_path, computed, reused, time.perf_counter() - t0, cfg)


def predict(config: TimeDomainConfig | None = None) -> list[dict[str, Any]]:
    """The adiabatic prediction of the whole study, every case and rate, without simulation (seconds: a p-k point,
    a family and an adiabatic profile per case; docs/time-varying.md section 3)."""
    cfg = config or TimeDomainConfig()
    return [row for case in cfg.cases() for row in predict_case(*case, cfg)]


def read_time_domain_csv(path: str | Path) -> list[dict[str, Any]]:
    """Read ``time_domain.csv`` back (numbers as float, empty cells as None)."""
    out = []
    with Path(path).open(newline="") as fh:
        for row in csv.DictReader(fh):
            out.append({k: (None if v == "" else v if k in ("measure", "norm", "status", "message") else float(v))
                        for k, v in row.items()})
    return out
