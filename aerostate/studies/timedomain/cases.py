"""The time-domain morphing study: growth measured in time simulations, beside the frozen-time p-k curves.

For each ASAPP case (span, outboard EA, spring GJ) two time-domain measures of the flutter
boundary are computed against the morphing rate (docs/model.md section 3: frozen-time
eigenvalues are not growth rates; the physical effect of the rate shows in the growth of
the action):

- **local** (slow rates): the amplitude growth rate of the flutter mode over a window of
  ``cycles`` cycles at constant rate centred on the span, from a simulation started on
  the frozen flutter-mode shape. The growth is that of the structural action
  ``E/omega`` (half the slope of its logarithm), i.e. the growth of the amplitude relative
  to its adiabatic envelope (the action is the adiabatic invariant). The *local
  time-domain boundary* is the airspeed where it crosses zero; beside it the
  *frozen-time local boundary*, where the mean frozen-time real part of the same root
  over the same window crosses zero. The window covers ``|rate| T`` of span; when that is
  more than ``max_window_fraction`` of the span the result is not a property of one span
  and the row says ``window_too_long`` instead of a number.
- **maneuver**: the whole telescoping maneuver 6.096 -> 7.620 m (positive rate, extension)
  or 7.620 -> 6.096 m (negative rate, retraction), with smoothed start and stop
  (``smoothing_fraction``). The *maneuver amplification* is ``exp(s T / 2)`` with ``s`` the
  trend of ``log(action)`` over the run, fitted together with its oscillation at twice the
  mode's frequency (a straight line alone is biased by up to 2 m/s in the boundary over
  runs of one or two cycles; :func:`aerostate.timedomain.measures.action_slope`); the *maneuver time-domain boundary*
  is the airspeed where it is 1, beside the *frozen-integrated boundary* where the
  frozen-time prediction ``exp(int sigma_frozen dt)`` along the same maneuver is 1. At
  10 m/s the maneuver lasts 0.15 s (0.17 s smoothed), under two cycles of the flutter
  mode: a "flutter speed" in the sense of sustained growth cannot be observed, only the
  speed of no net growth over that maneuver.

The flutter mode is followed by MAC from its shape at the rate-0 p-k flutter point (not
"the least-damped root", which below the flutter speed is often a lightly damped high
mode); the action uses the frozen-time frequency of that root (in vacuo it is the
mode's own frequency, whose action is the adiabatic invariant).

Cases run on any ``concurrent.futures.Executor`` (one task per case, with single-threaded
BLAS: :func:`aerostate.threads.blas_threads`); every finished case is cached in
``DIR/time_domain_cases/<key>.json`` so a rerun resumes. Everything here is computed on
the reduced fixed-basis family of :func:`aerostate.timedomain.aero_family` with Roger
aerodynamics; the p-k columns are the exact-Theodorsen frozen-time reference (at rate 0
the local boundaries match p-k within 0.05 % on the default model).
"""

from __future__ import annotations

import hashlib
import json
import math
import time
from collections.abc import Iterable
from dataclasses import asdict
from functools import partial
from typing import Any

import numpy as np

from ...errors import InvalidParameterError
from ...model import build_model
from ...schedule import maneuver_schedule
from ...stability.pk import pk_flutter
from ...threads import blas_threads
from ...timedomain.boundary import local_boundary, maneuver_boundary, maneuver_step
from ...timedomain.family import aero_family
from ...timedomain.measures import flutter_reference
from ...wing import asapp
from ..frozen import run_group
from .config import TD_COLUMNS, TD_VERSION, TimeDomainConfig

__all__ = ["case_identity", "case_key", "case_rows", "run_case", "timed_case"]


def _pk(span: float, ea: float, gj: float, rates: Iterable[float], cfg: TimeDomainConfig) -> dict[float, dict]:
    rows = run_group(span, ea, gj, sorted(set(rates) | {0.0}), elements=cfg.elements, modes=cfg.modes,
                     density=cfg.density, max_speed=cfg.max_speed)
    return {r["rate"]: r for r in rows}


def _rel(v: float | None, ref: float | None) -> float | None:
    return None if v is None or not ref else v / ref - 1.0


def _nan_to_none(x: Any) -> Any:
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


def run_case(span: float, outboard_ea: float, spring_gj: float, config: TimeDomainConfig) -> list[dict[str, Any]]:
    """All time-domain rows of one ASAPP case (local rows, then maneuver rows), each with status and message.

    Runs with single-threaded BLAS (:func:`blas_threads`): cases are the unit of parallelism.
    """
    with blas_threads(1):
        return _run_case(span, outboard_ea, spring_gj, config)


def _run_case(span: float, outboard_ea: float, spring_gj: float, cfg: TimeDomainConfig) -> list[dict[str, Any]]:
    fam_f = partial(asapp, outboard_ea=outboard_ea, spring_gj=spring_gj, elements=cfg.elements, density=cfg.density)
    pk = _pk(span, outboard_ea, spring_gj, cfg.local_rates + cfg.maneuver_rates, cfg)
    v0 = pk[0.0]["flutter_speed"]
    base = {"span": span, "outboard_ea": outboard_ea, "spring_gj": spring_gj}
    if v0 is None:
        msg = f"no rate-0 p-k flutter point below {cfg.max_speed} m/s: {pk[0.0]['message']}"
        rows = [dict(base, measure=measure, rate=r, status="no_pk_flutter", message=msg)
                for measure, rates in (("local", cfg.local_rates), ("maneuver", cfg.maneuver_rates)) for r in rates]
        return [{k: row.get(k) for k in TD_COLUMNS} for row in rows]
    fam = aero_family(fam_f, cfg.family_range(span), modes=cfg.modes, points=cfg.points)
    ref = flutter_reference(fam, span, 1.01 * v0, cfg.density)
    pk_ends = {L: pk_flutter(build_model(fam_f(L), modes=cfg.modes), cfg.density, max_speed=cfg.max_speed).flutter_speed
               for L in (cfg.maneuver_spans if cfg.maneuver_rates else ())}
    rows = _local_rows(fam, span, ref, pk, base, cfg) + _maneuver_rows(fam, ref, pk, pk_ends, base, cfg)
    return [{k: _nan_to_none(row.get(k)) for k in TD_COLUMNS} for row in rows]


def _outcome(td, fr) -> tuple[str, list[str]]:
    """Status and messages of a row from its time-domain and frozen boundaries."""
    status, messages = td.status, [m for m in (td.message, fr.message and f"frozen: {fr.message}") if m]
    if td.at is not None and td.at.status != "ok":
        status = td.at.status
        messages.append(td.at.message)
    return status, messages


def _local_rows(fam, span: float, ref, pk: dict, base: dict, cfg: TimeDomainConfig) -> list[dict[str, Any]]:
    """Local boundaries over constant-rate windows centred on ``span``, one row per local rate."""
    v0, omega_f = pk[0.0]["flutter_speed"], pk[0.0]["flutter_frequency"]
    opts = {"bracket": cfg.bracket, "xtol": cfg.xtol, "density": cfg.density, "harmonics": cfg.harmonics}
    rows: list[dict[str, Any]] = []
    local_td0 = None
    for r in sorted(cfg.local_rates, key=abs):
        row = dict(base, measure="local", rate=r, pk_flutter_speed=pk[r]["flutter_speed"], pk_rate0_flutter_speed=v0)
        T_est = cfg.cycles * 2 * np.pi / omega_f
        frac = abs(r) * T_est / span
        row.update(window=T_est, window_span_fraction=frac, start_span=span - 0.5 * r * T_est,
                   end_span=span + 0.5 * r * T_est, duration=T_est)
        rows.append(row)
        if frac > cfg.max_window_fraction:
            row.update(status="window_too_long", message=(
                f"a {cfg.cycles:g}-cycle window ({T_est:.3g} s at the flutter frequency {omega_f:.1f} rad/s) covers "
                f"{100 * frac:.1f} % of the span at {r:g} m/s, more than max_window_fraction "
                f"{100 * cfg.max_window_fraction:g} %: not a property of one span"))
            continue
        try:
            td = local_boundary(fam, span, r, ref, v0, cfg.cycles, step=cfg.local_step, **opts)
            fr = local_boundary(fam, span, r, ref, v0, cfg.cycles, frozen=True, **opts)
        except InvalidParameterError as exc:
            row.update(status="window_out_of_range", message=str(exc))
            continue
        row.update(td_boundary=td.speed, frozen_boundary=fr.speed, evaluations=td.evaluations + fr.evaluations)
        status, messages = _outcome(td, fr)
        if td.at is not None:
            T = td.at.duration
            row.update(frequency=td.at.frequency, window=T, window_span_fraction=abs(r) * T / span,
                       start_span=span - 0.5 * r * T, end_span=span + 0.5 * r * T, duration=T, min_mac=td.at.min_mac)
            if r == 0.0:
                local_td0 = td.speed
        row.update(status=status, message="; ".join(messages))
    frozen0 = next((x.get("frozen_boundary") for x in rows if x["rate"] == 0.0), None)
    for row in rows:
        row["td_change"] = _rel(row.get("td_boundary"), local_td0)
        row["frozen_change"] = _rel(row.get("frozen_boundary"), frozen0)
        # error of averaging over the window: the frozen-time window boundary's rate effect against p-k's
        fb, pr = row.get("frozen_boundary"), row.get("pk_flutter_speed")
        if fb is not None and frozen0 is not None and pr is not None:
            row["window_bias"] = (fb - frozen0) - (pr - v0)
    return sorted(rows, key=lambda x: x["rate"])


def _maneuver_rows(fam, ref, pk: dict, pk_ends: dict, base: dict, cfg: TimeDomainConfig) -> list[dict[str, Any]]:
    """Whole-maneuver boundaries, one row per maneuver rate (+ extension, - retraction)."""
    v0 = pk[0.0]["flutter_speed"]
    ms = cfg.maneuver_spans
    opts = {"bracket": cfg.bracket, "xtol": cfg.xtol, "density": cfg.density, "harmonics": cfg.harmonics,
            "frozen_points": cfg.frozen_points}
    rows = []
    for r in cfg.maneuver_rates:
        sched = maneuver_schedule(r, ms, cfg.smoothing_fraction)
        row = dict(base, measure="maneuver", rate=r, pk_flutter_speed=pk[r]["flutter_speed"],
                   pk_rate0_flutter_speed=v0, start_span=sched.span(0.0).item(),
                   end_span=sched.span(sched.duration).item(), duration=sched.duration,
                   pk_start_span_speed=pk_ends[ms[0] if r > 0 else ms[1]],
                   pk_end_span_speed=pk_ends[ms[1] if r > 0 else ms[0]])
        td = maneuver_boundary(fam, sched, ref, v0, step=maneuver_step(r, cfg.step, cfg.max_step), **opts)
        fr = maneuver_boundary(fam, sched, ref, v0, frozen=True, **opts)
        status, messages = _outcome(td, fr)
        row.update(td_boundary=td.speed, frozen_boundary=fr.speed, evaluations=td.evaluations + fr.evaluations,
                   td_change=_rel(td.speed, v0), frozen_change=_rel(fr.speed, v0))
        if td.at is not None:
            row.update(frequency=td.at.frequency, tip_twist_ratio=td.at.tip_twist_ratio,
                       root_moment_ratio=td.at.root_moment_ratio, min_mac=td.at.min_mac)
        row.update(status=status, message="; ".join(messages))
        rows.append(row)
    return rows


def timed_case(span: float, ea: float, gj: float, cfg: TimeDomainConfig) -> dict:
    """One cached case: its rows and its wall and CPU seconds."""
    t0, c0 = time.perf_counter(), time.process_time()
    rows = run_case(span, ea, gj, cfg)
    return {"case": [span, ea, gj], "config": _config_json(cfg), "rows": rows,
            "seconds": {"wall": time.perf_counter() - t0, "cpu": time.process_time() - c0}}


def case_identity(cfg: TimeDomainConfig, span: float, ea: float, gj: float) -> dict:
    """What a cached case must carry: the format version, the case and every setting that changes its rows."""
    d = _config_json(cfg)
    for k in ("spans", "outboard_ea", "spring_gj"):
        d.pop(k)
    return {"v": TD_VERSION, "span": span, "ea": ea, "gj": gj, **d}


def case_key(cfg: TimeDomainConfig, span: float, ea: float, gj: float) -> str:
    """Cache key of one case: a hash of :func:`case_identity`."""
    payload = json.dumps(case_identity(cfg, span, ea, gj), sort_keys=True)
    return hashlib.sha256(payload.encode()).hexdigest()[:16]


def case_rows(cfg: TimeDomainConfig) -> int:
    """Rows of one case: one per local rate and one per maneuver rate."""
    return len(cfg.local_rates) + len(cfg.maneuver_rates)


def _config_json(cfg: TimeDomainConfig) -> dict:
    return {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(cfg).items()}



