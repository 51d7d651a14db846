"""The cost of a rate and the escape past flutter (issue 23, sections 2-3), cached per case like the other studies.

What enters: a :class:`RatesConfig` (the wing of the amplification curves and the airspeeds as fractions of
its lowest frozen p-k flutter speed, the rates, the decay as a fraction of the frozen wing's own, the
wings of the escape and how many airspeeds between the long and the short span's frozen flutter
speeds, the LPV model size). What leaves: a :class:`RatesRun`: one record per curve (airspeed and
direction: :func:`aerostate.amplification_curve`) and per escape (wing, direction and airspeed:
:func:`aerostate.escape_rate`), each cached as ``DIR/cases/<key>.json`` by
:func:`aerostate.studies.runner.run_cached` (an interrupted run resumes, a rerun reuses every case),
beside the p-k flutter speeds the airspeeds are scaled by (cached the same way). Where the model-quality
guard refuses a model or no span is stable, the record says so (status) and holds no number.

Extension: the p-k scan of each escape wing (``pk_spans`` spans) says where an extension escape
exists (:func:`extension_band`: the flutter speed rising with span between two scanned spans); only
there are extension escapes computed, from the span with the largest rise beyond it.
"""

from __future__ import annotations

import json
import time
from concurrent.futures import Executor
from dataclasses import asdict, dataclass
from functools import partial
from itertools import pairwise
from pathlib import Path

import numpy as np

from ..checks import integer, interval, real, reals
from ..envelope import amplification_curve, escape_rate, pk_flutter_table
from ..errors import InvalidParameterError
from ..lpvmodel import lpv
from ..wing import asapp
from ..workers import sdp_pool
from .runner import Task, identity_key, json_plain, owned_executor, run_cached

__all__ = ["RATES_VERSION", "RatesConfig", "RatesRun", "escape_speeds", "extension_band", "run_rates"]

#: Format version of the cached records: bump when the computation changes so stale ones are recomputed.
RATES_VERSION = 2


@dataclass(frozen=True)
class RatesConfig:
    """What a rates run computes (validated on construction).

    Attributes
    ----------
    curve_wing : (float, float)
        ``(outboard elastic axis, spring GJ fraction)`` of the amplification curves.
    fractions : tuple of float
        Airspeeds of the curves as fractions of that wing's lowest frozen p-k flutter speed over the spans.
    rates : tuple of float
        Rate magnitudes of the curves (m/s), increasing, starting at 0 (the frozen box, shared by both
        directions).
    decay_fraction : float
        The curves' decay: this fraction of the frozen wing's own decay rate at each airspeed (the relative
        specification's decay, as :func:`aerostate.rate_limits` uses by default).
    grid : int
        Spans of the curves' Lyapunov matrix (equally spaced).
    switching : bool
        The curves' truth also runs the direct search of chattering profiles
        (:func:`aerostate.lpvmodel.switching.worst_switching`; minutes per rate on the 12-state model).
    escape_wings : tuple of (float, float)
    escape_points : int
        Airspeeds of the escape strictly between the start span's and the other end's frozen p-k flutter speeds
        (an extension escape, where one exists: between its start's and the highest beyond it).
    escape_start, escape_amplification, escape_max_rate, escape_tolerance : float
        Options of :func:`aerostate.escape_rate` (start span in m; bound B; m/s).
    spans : (float, float)
    modes, lags, points : int
        LPV model size.
    pk_spans : int
        Spans of the p-k flutter speeds (rate 0) over the span range; also the scan that says whether the flutter
        speed rises with span anywhere, i.e. whether an extension escape exists (:func:`extension_band`).
    check_model : bool
        The model-quality guard on every model (:mod:`aerostate.lmi.quality`).
    """

    curve_wing: tuple[float, float] = (0.33, 1.0)
    fractions: tuple[float, ...] = (0.85, 0.95, 0.98)
    rates: tuple[float, ...] = (0.0, 2.5, 5.0, 10.0, 20.0, 30.0)
    decay_fraction: float = 0.5
    grid: int = 9
    switching: bool = False
    escape_wings: tuple[tuple[float, float], ...] = ((0.33, 1.0), (0.13, 0.01))
    escape_points: int = 4
    escape_start: float = 7.62
    escape_amplification: float = 20.0
    escape_max_rate: float = 30.0
    escape_tolerance: float = 0.5
    spans: tuple[float, float] = (6.096, 7.62)
    modes: int = 3
    lags: int = 2
    points: int = 5
    pk_spans: int = 13
    check_model: bool = True

    def __post_init__(self) -> None:
        where = "RatesConfig"
        wings = [tuple(reals(w, "escape_wings", where, size=2)) for w in self.escape_wings]
        if not wings:
            raise InvalidParameterError("escape_wings", self.escape_wings, "give at least one (outboard_ea, spring_gj)",
                                        where)
        object.__setattr__(self, "escape_wings", tuple(wings))
        object.__setattr__(self, "curve_wing", tuple(reals(self.curve_wing, "curve_wing", where, size=2)))
        object.__setattr__(self, "fractions", reals(self.fractions, "fractions", where, low=0.0, low_open=True))
        r = reals(self.rates, "rates", where, low=0.0, unit="m/s", increasing=True)
        if not r or r[0] != 0.0:
            raise InvalidParameterError("rates", self.rates, "increasing rates starting at 0 (the frozen box)", where)
        object.__setattr__(self, "rates", r)
        object.__setattr__(self, "spans", interval(self.spans, "spans", where, low=0.0, low_open=True, unit="m"))
        real(self.decay_fraction, "decay_fraction", where, low=0.0, high=1.0)
        for name, low in (("grid", 2), ("escape_points", 1), ("modes", 1), ("lags", 1), ("points", 2),
                          ("pk_spans", 2)):
            integer(getattr(self, name), name, where, low=low)
        real(self.escape_start, "escape_start", where, low=self.spans[0], high=self.spans[1], unit="m")
        real(self.escape_amplification, "escape_amplification", where, low=1.0, low_open=True)
        real(self.escape_max_rate, "escape_max_rate", where, low=0.0, low_open=True, unit="m/s")
        real(self.escape_tolerance, "escape_tolerance", where, low=0.0, low_open=True, high=self.escape_max_rate,
             unit="m/s")

    def lpv_options(self) -> dict:
        """The LPV model's size (``aerostate.lpv`` keywords)."""
        return {"spans": tuple(self.spans), "modes": self.modes, "lags": self.lags, "points": self.points}


@dataclass(frozen=True)
class RatesRun:
    """Result of :func:`run_rates`.

    ``curves``: one record per (airspeed, direction); ``escapes``: one per (wing, direction, airspeed), retraction
    first;
    ``flutter``: per wing ``(ea, gj)`` the p-k flutter speeds at rate 0 (``spans``, ``speeds``, ``lowest``).
    """

    config: RatesConfig
    curves: tuple[dict, ...]
    escapes: tuple[dict, ...]
    flutter: dict
    computed: int
    reused: int
    wall_time: float


def _pk_task(ea: float, gj: float, spans, count: int) -> dict:
    """The rate-0 p-k flutter speed of one wing at ``count`` spans (module level: picklable)."""
    L = np.linspace(spans[0], spans[1], count)
    v = pk_flutter_table(partial(asapp, outboard_ea=ea, spring_gj=gj), L, np.array([0.0]))[:, 0]
    return {"rows": [{"span": float(s), "flutter_speed": None if np.isnan(x) else float(x)} for s, x in zip(L, v)]}


def _curve_task(ea: float, gj: float, fraction: float, speed: float, direction: str, rates, cfg: dict) -> dict:
    """One amplification curve (module level: picklable); a refused model is a record without numbers."""
    c = RatesConfig(**cfg)
    rec = {"fraction": fraction, "speed": speed, "direction": direction, "rates": list(rates)}
    t0 = time.perf_counter()
    model = lpv(partial(asapp, outboard_ea=ea, spring_gj=gj), speed, **c.lpv_options())
    worst = max(float(np.max(model.frozen_eigenvalues(float(L)).real)) for L in np.linspace(*c.spans, 33))
    decay = max(0.0, -c.decay_fraction * worst)
    rec.update(frozen_max_real=worst, decay=decay)
    try:
        cur = amplification_curve(model, rates, direction, decay=decay, spans=tuple(c.spans), grid=c.grid,
                                  switching=c.switching, check_model=c.check_model)
    except InvalidParameterError as exc:
        if exc.field != "model":
            raise
        rec.update(status="model_not_representative", message=exc.allowed, wall_time=time.perf_counter() - t0)
        return {"rows": [rec]}
    rec.update(status=cur.status, message=cur.message, certified=[None if not np.isfinite(x) else float(x)
                                                                  for x in cur.certified],
               simulated=[float(x) for x in cur.simulated], searches=cur.searches, grid_spans=int(cur.grid.size),
               wall_time=time.perf_counter() - t0, simulation_time=cur.simulation_time)
    return {"rows": [rec]}


def _escape_task(ea: float, gj: float, speed: float, cfg: dict, direction: str = "retraction",
                 start: float | None = None) -> dict:
    """One escape (module level: picklable); no stable span or a refused model is a record without numbers.
    ``start`` default the configuration's ``escape_start``."""
    c = RatesConfig(**cfg)
    start = c.escape_start if start is None else float(start)
    rec: dict = {"ea": ea, "gj": gj, "speed": speed, "direction": direction, "start": start,
                 "amplification": c.escape_amplification}
    t0 = time.perf_counter()
    try:
        e = escape_rate(partial(asapp, outboard_ea=ea, spring_gj=gj), speed, start=start, direction=direction,
                        amplification=c.escape_amplification, max_rate=c.escape_max_rate,
                        tolerance=c.escape_tolerance, check_model=c.check_model, **c.lpv_options())
    except InvalidParameterError as exc:
        if exc.field not in ("speed", "model"):
            raise
        status = "no_stable_span" if exc.field == "speed" else "model_not_representative"
        rec.update(status=status, message=exc.allowed, wall_time=time.perf_counter() - t0)
        return {"rows": [rec]}
    rec.update(status=e.status, stable_span=e.stable_span, certified=e.certified,
               certified_amplification=e.certified_amplification, simulated=e.simulated,
               simulated_growth=e.simulated_growth, statement=e.statement(), evaluations=len(e.evaluations),
               wall_time=e.wall_time)
    return {"rows": [json.loads(json.dumps(rec, default=json_plain))]}


def escape_speeds(flutter: dict, start: float, points: int) -> tuple[float, ...]:
    """``points`` airspeeds strictly between the start span's and the far end's frozen flutter speeds."""
    rows = flutter["rows"]
    near = min(rows, key=lambda r: abs(r["span"] - start))
    far = max(rows, key=lambda r: abs(r["span"] - start))
    if near["flutter_speed"] is None or far["flutter_speed"] is None:
        return ()
    return _between(near["flutter_speed"], far["flutter_speed"], points)


def _between(a: float, b: float, points: int) -> tuple[float, ...]:
    """``points`` airspeeds equally spaced strictly between ``a`` and ``b`` (rounded to 0.01 m/s)."""
    return tuple(round(a + (b - a) * k / (points + 1), 2) for k in range(1, points + 1))


def extension_band(flutter: dict) -> dict:
    """Whether an extension escape exists on one wing's p-k scan (``flutter``: ``{"rows": [{"span",
    "flutter_speed"}, ...]}`` by increasing span, as :class:`RatesRun` holds it).

    An extension from span ``s`` at airspeed ``V`` reaches a stable span only if the frozen wing flutters at ``s``
    (``V_f(s) <= V``) and not at some longer span (``V < V_f(L)`` for an ``L > s``): only where the flutter
    speed rises with span. Returns ``rising`` (``[span_a, span_b, V_a, V_b]`` of every pair of neighbouring scanned
    spans where it rises), ``start`` / ``start_speed`` and ``top`` / ``top_speed`` (the scanned span with the
    largest rise to a longer one, and that longer span's flutter speed; None when nothing rises), ``spans``
    (scanned spans with a flutter speed) and ``no_flutter`` (scanned spans without one: left out, none found
    below the search limit).
    """
    rows = [r for r in flutter["rows"] if r["flutter_speed"] is not None]
    rising = [[a["span"], b["span"], a["flutter_speed"], b["flutter_speed"]] for a, b in pairwise(rows)
              if b["flutter_speed"] > a["flutter_speed"]]
    best = None
    for i, a in enumerate(rows[:-1]):
        top = max(rows[i + 1:], key=lambda r: r["flutter_speed"])
        gain = top["flutter_speed"] - a["flutter_speed"]
        if gain > 0 and (best is None or gain > best[0]):
            best = (gain, a, top)
    out = {"rising": rising, "spans": [r["span"] for r in rows],
           "no_flutter": [r["span"] for r in flutter["rows"] if r["flutter_speed"] is None],
           "start": None, "start_speed": None, "top": None, "top_speed": None}
    if best is not None:
        out.update(start=best[1]["span"], start_speed=best[1]["flutter_speed"], top=best[2]["span"],
                   top_speed=best[2]["flutter_speed"])
    return out


def run_rates(out: str | Path, config: RatesConfig | None = None, executor: Executor | None = None,
              workers: int = 2, progress: bool | None = False) -> RatesRun:
    """Compute (or resume) the curves and escapes of ``config`` with every case cached in ``out/cases``.

    ``executor`` default: ``workers`` spawned processes (``workers`` 1: in this process).
    """
    cfg = config or RatesConfig()
    out = Path(out)
    t0 = time.perf_counter()
    plain = json.loads(json.dumps(asdict(cfg), default=json_plain))
    wings = list(dict.fromkeys([tuple(cfg.curve_wing), *map(tuple, cfg.escape_wings)]))
    with owned_executor(executor, workers, sdp_pool) as ex:
        pk_tasks = {}
        for ea, gj in wings:
            ident = {"v": RATES_VERSION, "kind": "pk", "ea": ea, "gj": gj, "spans": list(cfg.spans),
                     "pk_spans": cfg.pk_spans}
            pk_tasks[(ea, gj)] = Task(identity_key(ident), (ea, gj, list(cfg.spans), cfg.pk_spans), ident, cfg.pk_spans)
        done, c1, r1 = run_cached(list(pk_tasks.values()), _pk_task, out / "cases", ex, 1, progress, "p-k", "wings")
        flutter = {}
        for w, t in pk_tasks.items():
            speeds = [r["flutter_speed"] for r in done[t.key]["rows"]]
            finite = [v for v in speeds if v is not None]
            flutter[w] = {"rows": done[t.key]["rows"], "lowest": min(finite) if finite else None}
        tasks, kinds = _case_tasks(cfg, plain, flutter)
        done, c2, r2 = run_cached(tasks, _dispatch, out / "cases", ex, 1, progress, "rates", "cases")
    curves = tuple(done[t.key]["rows"][0] for t, k in zip(tasks, kinds) if k == "curve")
    escapes = tuple(done[t.key]["rows"][0] for t, k in zip(tasks, kinds) if k == "escape")
    return RatesRun(cfg, curves, escapes, flutter, c1 + c2, r1 + r2, time.perf_counter() - t0)


def _dispatch(kind: str, *args) -> dict:
    """The task function of every case (module level: picklable)."""
    return _curve_task(*args) if kind == "curve" else _escape_task(*args)


def _case_tasks(cfg: RatesConfig, plain: dict, flutter: dict) -> tuple[list[Task], list[str]]:
    """Every curve and escape task, and their kinds."""
    tasks, kinds = [], []
    ea, gj = cfg.curve_wing
    vf = flutter[(ea, gj)]["lowest"]
    if vf is None:
        raise InvalidParameterError("curve_wing", cfg.curve_wing, "no frozen p-k flutter found over the span range "
                                    "to scale the airspeeds by", "run_rates")
    curve_keys = ("curve_wing", "rates", "decay_fraction", "grid", "switching", "spans", "modes", "lags", "points",
                  "check_model")
    for f in cfg.fractions:
        V = round(f * vf, 2)
        for d in ("extension", "retraction"):
            rates = list(cfg.rates) if d == "extension" else list(cfg.rates[1:])   # rate 0: one box for both
            if not rates:
                continue
            ident = {"v": RATES_VERSION, "kind": "curve", "speed": V, "direction": d,
                     **{k: plain[k] for k in curve_keys}}
            tasks.append(Task(identity_key(ident), ("curve", ea, gj, f, V, d, rates, plain), ident, 1))
            kinds.append("curve")
    escape_keys = ("escape_start", "escape_amplification", "escape_max_rate", "escape_tolerance", "spans", "modes",
                   "lags", "points", "check_model")
    cases = [(w, "retraction", cfg.escape_start, V) for w in cfg.escape_wings
             for V in escape_speeds(flutter[tuple(w)], cfg.escape_start, cfg.escape_points)]
    for w in cfg.escape_wings:                      # an extension only where the flutter speed rises with span
        band = extension_band(flutter[tuple(w)])
        if band["start"] is not None:
            cases += [(w, "extension", band["start"], V)
                      for V in _between(band["start_speed"], band["top_speed"], cfg.escape_points)]
    for w, d, start, V in cases:
        ident = {"v": RATES_VERSION, "kind": "escape", "ea": w[0], "gj": w[1], "speed": V, "direction": d,
                 "start": start, **{k: plain[k] for k in escape_keys}}
        tasks.append(Task(identity_key(ident), ("escape", w[0], w[1], V, plain, d, start), ident, 1))
        kinds.append("escape")
    return tasks, kinds
