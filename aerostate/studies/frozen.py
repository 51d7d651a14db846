"""The reference paper's parametric study: frozen-time flutter against morphing rate.

For every span, outboard elastic axis and spring stiffness (a *group*), the ASAPP
model is assembled once on its rate-0 modal basis; the flutter point of the mode
that flutters at rate 0 is then followed along the rate axis (continuation: the
rate-0 flutter mode is the one reported at every rate, and the MAC of its flutter
eigenvector with the neighbouring rate's is recorded so a mode change would show).
Other modes' frozen-time instabilities (e.g. at low speed under retraction) are
counted separately, never reported as the flutter speed.

Groups run on any ``concurrent.futures.Executor`` (processes by default, a
dask.distributed cluster via its executor). Each finished group is written to
``DIR/cases/<key>.json`` atomically, so an interrupted study resumes without
recomputing finished groups and never leaves a half-written CSV.

All results here are frozen-time quantities (docs/model.md section 3): see
docs/morphing.md.
"""

from __future__ import annotations

import csv
import logging
import os
import time
from concurrent.futures import Executor
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Iterable, Sequence

import numpy as np

from ..errors import InvalidParameterError
from ..aero.dlm import DEFAULT_PANELS, DLM
from ..model import DEFAULT_MODES, build_model
from ..stability.pk import modal_assurance, pk_flutter
from ..checks import choice, integer, is_number, real, reals, density as check_density
from ..wing import ASAPP_ELEMENTS, ASAPP_OUTBOARD, SEA_LEVEL_DENSITY, asapp
from .runner import Task, identity_key, run_cached

__all__ = ["CSV_COLUMNS", "StudyConfig", "StudyResult", "default_rates", "read_csv", "run_group", "run_study",
           "summarize", "write_csv"]

log = logging.getLogger(__name__)

#: Study format version: bump when the computation changes so stale cases are recomputed.
STUDY_VERSION = 1

CSV_COLUMNS = ("span", "outboard_ea", "spring_gj", "rate", "status", "flutter_speed", "flutter_frequency",
               "flutter_mode", "flutter_mode_label", "rate0_flutter_speed", "relative_change",
               "other_unstable_ranges", "low_speed_unstable_to", "continuity_mac", "message")


def default_rates(count: int = 41, limit: float = 10.0) -> tuple[float, ...]:
    """Rates from ``-limit`` to ``+limit`` (m/s), quadratically spaced so they are dense near zero.

    Examples
    --------
    >>> r = default_rates()
    >>> len(r), r[0], r[20], r[-1], round(r[21], 4)
    (41, -10.0, 0.0, 10.0, 0.025)
    """
    if count < 3 or count % 2 == 0:
        raise InvalidParameterError("count", count, "an odd number >= 3 (zero is included)", "default_rates")
    pos = limit * np.linspace(0.0, 1.0, count // 2 + 1) ** 2
    return tuple(float(x) for x in np.concatenate([-pos[:0:-1], pos]))


@dataclass(frozen=True)
class StudyConfig:
    """Inputs of the parametric study (defaults: the reference paper's).

    Attributes
    ----------
    spans : tuple of float
        Half spans (m): 1 %, 50 % and 99 % of the 6.096 -> 7.620 m maneuver.
    rates : tuple of float
        Morphing rates (m/s), positive = extension.
    outboard_ea : tuple of float
        Elastic axis of spring and outboard section (chord fractions).
    spring_gj : tuple of float
        Spring GJ as fractions of Goland's GJ.
    elements : (int, int)
        Inboard and outboard element counts.
    modes : int
        Modal basis size.
    density : float
        Air density (kg/m^3).
    max_speed : float
        Highest speed searched (m/s).
    aero : {"strip", "dlm"}
        Aerodynamics (docs/dlm.md); the doublet lattice with ``panels`` and ``mach``. The
        DLM's frozen-time rate terms are strip theory's Eulerian terms (a stated correction,
        docs/dlm.md section 7).
    panels : (int, int)
    mach : float
    """

    spans: tuple[float, ...] = (6.111, 6.858, 7.605)
    rates: tuple[float, ...] = field(default_factory=default_rates)
    outboard_ea: tuple[float, ...] = (0.13, 0.18, 0.23, 0.28, 0.33)
    spring_gj: tuple[float, ...] = (0.01, 0.1, 1.0)
    elements: tuple[int, int] = ASAPP_ELEMENTS
    modes: int = DEFAULT_MODES
    density: float = SEA_LEVEL_DENSITY
    max_speed: float = 340.0
    aero: str = "strip"
    panels: tuple[int, int] = DEFAULT_PANELS
    mach: float = 0.0

    def __post_init__(self) -> None:
        where = "StudyConfig"
        choice(self.aero, "aero", ("strip", "dlm"), where)
        settings = DLM(panels=self.panels, mach=self.mach)          # validated even for strip theory
        object.__setattr__(self, "panels", settings.panels)
        object.__setattr__(self, "mach", settings.mach)
        checks = {"spans": dict(low=ASAPP_OUTBOARD, low_open=True, unit="m"), "rates": dict(unit="m/s"),
                  "outboard_ea": dict(low=0.0, high=1.0), "spring_gj": dict(low=0.0, low_open=True)}
        for name, kw in checks.items():
            vals = reals(getattr(self, name), name, where, **kw)
            object.__setattr__(self, name, tuple(sorted(set(vals))))
        el = self.elements
        if is_number(el):
            el = (el, el)
        if not (isinstance(el, (list, tuple)) and len(el) == 2):
            raise InvalidParameterError("elements", self.elements, "give (inboard, outboard) element counts", where)
        object.__setattr__(self, "elements", tuple(integer(e, "elements", where, low=1) for e in el))
        n_dof = 3 * (self.elements[0] + 1 + self.elements[1])
        object.__setattr__(self, "modes", integer(self.modes, "modes", where, low=1, high=n_dof))
        object.__setattr__(self, "density", check_density(self.density, "density", where))
        object.__setattr__(self, "max_speed", real(self.max_speed, "max_speed", where, low=0.0, low_open=True,
                                                   unit="m/s"))
        if 0.0 not in self.rates:
            object.__setattr__(self, "rates", tuple(sorted(self.rates + (0.0,))))

    def groups(self) -> list[tuple[float, float, float]]:
        """``(span, outboard_ea, spring_gj)`` of every group."""
        return [(s, e, g) for s in self.spans for g in self.spring_gj for e in self.outboard_ea]

    @property
    def n_points(self) -> int:
        return len(self.groups()) * len(self.rates)


def _group_identity(cfg: StudyConfig, span: float, ea: float, gj: float) -> dict:
    """What a cached group must carry: the format version, the group and every setting that changes its rows."""
    identity = {"v": STUDY_VERSION, "span": span, "ea": ea, "gj": gj, "rates": list(cfg.rates),
                "elements": list(cfg.elements), "modes": cfg.modes, "density": cfg.density,
                "max_speed": cfg.max_speed}
    if cfg.aero != "strip":   # strip-theory keys stay those of earlier versions (their caches stay valid)
        identity.update(aero=cfg.aero, panels=list(cfg.panels), mach=cfg.mach)
    return identity


def _group_key(cfg: StudyConfig, span: float, ea: float, gj: float) -> str:
    return identity_key(_group_identity(cfg, span, ea, gj))


def run_group(span: float, outboard_ea: float, spring_gj: float, rates: Sequence[float],
              elements: tuple[int, int] = ASAPP_ELEMENTS, modes: int = DEFAULT_MODES,
              density: float = SEA_LEVEL_DENSITY, max_speed: float = 340.0, aero: str = "strip",
              panels: tuple[int, int] = DEFAULT_PANELS, mach: float = 0.0) -> list[dict[str, Any]]:
    """Frozen-time flutter of one ASAPP configuration at every rate (one CSV row per rate).

    The rate-0 flutter mode is identified first; rates are then visited outward from
    zero so each case's flutter eigenvector is compared (MAC) with its neighbour's.
    """
    model = build_model(asapp(span, outboard_ea, spring_gj, elements=elements, density=density), modes=modes,
                        aero="strip" if aero == "strip" else DLM(panels=tuple(panels), mach=mach))
    base = pk_flutter(model, density, max_speed=max_speed)
    j0 = base.flutter_mode
    rates_sorted = sorted(set(float(r) for r in rates) | {0.0})
    order = [0.0] + [r for r in rates_sorted if r > 0] + [r for r in sorted(rates_sorted, reverse=True) if r < 0]
    results: dict[float, dict[str, Any]] = {}
    neighbour_vec: dict[int, np.ndarray | None] = {1: base.flutter_shape, -1: base.flutter_shape}
    for r in order:
        res = base if r == 0.0 else pk_flutter(model.at_rate(r), density, max_speed=max_speed, flutter_mode=j0)
        side = 1 if r > 0 else -1
        mac = None
        if r != 0.0 and res.flutter_shape is not None and neighbour_vec[side] is not None:
            mac = float(modal_assurance(neighbour_vec[side], res.flutter_shape))
        if r != 0.0:
            neighbour_vec[side] = res.flutter_shape
        others = [rng for rng in res.unstable_ranges
                  if not (rng[0] == res.flutter_mode and res.flutter_speed is not None
                          and abs(rng[1] - res.flutter_speed) <= 1e-6 * res.flutter_speed)]
        # ends that are limits of the search (mode lost, end of the sweep) are not where a mode restabilises
        low = [rng.end for rng in others if rng.end_known and (res.flutter_speed is None
                                                              or rng.end < res.flutter_speed)]
        v0 = base.flutter_speed
        results[r] = {
            "span": span, "outboard_ea": outboard_ea, "spring_gj": spring_gj, "rate": r, "status": res.status,
            "flutter_speed": res.flutter_speed, "flutter_frequency": res.flutter_frequency,
            "flutter_mode": res.flutter_mode, "flutter_mode_label": res.flutter_mode_label,
            "rate0_flutter_speed": v0,
            "relative_change": (res.flutter_speed / v0 - 1.0) if (v0 and res.flutter_speed) else None,
            "other_unstable_ranges": len(others), "low_speed_unstable_to": max(low) if low else None,
            "continuity_mac": mac, "message": res.message,
        }
    return [results[r] for r in rates_sorted]


@dataclass(frozen=True)
class StudyResult:
    """Outcome of :func:`run_study`.

    Attributes
    ----------
    rows : list of dict
        One row per (span, EA, GJ, rate), keys ``CSV_COLUMNS``.
    csv_path : Path
    computed, reused : int
        Groups computed in this run and groups reused from an earlier run.
    wall_time : float
        Seconds.
    """

    rows: list[dict[str, Any]]
    csv_path: Path
    computed: int
    reused: int
    wall_time: float
    config: StudyConfig


def run_study(out: str | Path, config: StudyConfig | None = None, executor: Executor | None = None,
              workers: int | None = 2, progress: bool | None = None) -> StudyResult:
    """Run (or resume) the parametric study and write ``DIR/study.csv``.

    Parameters
    ----------
    out : path
        Output folder; finished groups are cached in ``out/cases``.
    config : StudyConfig
    executor : concurrent.futures.Executor, optional
        Where groups run (e.g. ``distributed.Client(...).get_executor()``); default a
        ``ProcessPoolExecutor(workers)`` (``workers=1`` or 0: in this process).
    progress : bool, optional
        Progress bar on stderr; default when stderr is a terminal.
    """
    cfg = config or StudyConfig()
    out = Path(out)
    t0 = time.perf_counter()
    kwargs = dict(rates=cfg.rates, elements=cfg.elements, modes=cfg.modes, density=cfg.density,
                  max_speed=cfg.max_speed)
    if cfg.aero != "strip":
        kwargs.update(aero=cfg.aero, panels=cfg.panels, mach=cfg.mach)
    tasks = [Task(_group_key(cfg, *g), (*g, kwargs, _config_json(cfg)), _group_identity(cfg, *g), len(cfg.rates))
             for g in cfg.groups()]
    done, computed, reused = run_cached(tasks, _group_task, out / "cases", executor, workers, progress, "study",
                                        "groups")
    rows = [row for t in tasks for row in done[t.key]["rows"]]
    csv_path = out / "study.csv"
    write_csv(rows, csv_path)
    return StudyResult(rows, csv_path, computed, reused, time.perf_counter() - t0, cfg)


def _group_task(span: float, outboard_ea: float, spring_gj: float, kwargs: dict, config: dict) -> dict:
    """One cached study group (a module-level function, so process pools can pickle it)."""
    return {"group": [span, outboard_ea, spring_gj], "config": config,
            "rows": run_group(span, outboard_ea, spring_gj, **kwargs)}


def _config_json(cfg: StudyConfig) -> dict:
    return {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(cfg).items()}


def write_csv(rows: Iterable[dict[str, Any]], path: Path) -> None:
    """Write study rows as CSV atomically (a temporary file renamed into place)."""
    tmp = path.with_name(path.name + f".tmp{os.getpid()}")
    with tmp.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=CSV_COLUMNS)
        w.writeheader()
        for row in rows:
            w.writerow({k: ("" if row.get(k) is None else row.get(k)) for k in CSV_COLUMNS})
    os.replace(tmp, path)


def read_csv(path: str | Path) -> list[dict[str, Any]]:
    """Read a study CSV back (numbers as float, empty cells as None)."""
    out = []
    with Path(path).open(newline="") as fh:
        for row in csv.DictReader(fh):
            parsed: dict[str, Any] = {}
            for k, v in row.items():
                if v == "":
                    parsed[k] = None
                elif k in ("status", "flutter_mode_label", "message"):
                    parsed[k] = v
                else:
                    parsed[k] = float(v)
            out.append(parsed)
    return out


# ----------------------------------------------------------------------------------------------
# Figures and summary
# ----------------------------------------------------------------------------------------------

#: The reference paper's reported drop of the highest flutter speed per spring GJ, relative to the
#: 6.111 m span (its sections 3.2 and 3.3).
PAPER_SPAN_DROP = {6.858: {0.01: 7.6, 0.1: 4.5, 1.0: 4.8}, 7.605: {0.01: 11.02, 0.1: 7.91, 1.0: 10.34}}
#: The paper's extremes of the rate effect (conclusions): +19 % (extension), -24 % (retraction).
PAPER_EXTREMES = (19.0, -24.0)


def _fmt(v: float | None, spec: str = ".2f") -> str:
    return "-" if v is None else format(v, spec)


def summarize(rows: list[dict[str, Any]]) -> list[str]:
    """Markdown summary of study rows: rate effect per case, extremes and span trend vs the paper."""
    spans = sorted({r["span"] for r in rows})
    gjs = sorted({r["spring_gj"] for r in rows})
    eas = sorted({r["outboard_ea"] for r in rows})
    rates = sorted({r["rate"] for r in rows})
    lo, hi = rates[0], rates[-1]
    idx = {(r["span"], r["outboard_ea"], r["spring_gj"], r["rate"]): r for r in rows}
    lines = ["All flutter speeds here are **frozen-time** quantities: the eigenvalues of the equations "
             "frozen at one span and a constant rate, as the reference paper defines them. They are not "
             "growth rates of the morphing wing (docs/morphing.md, docs/model.md section 3).", ""]
    for s in spans:
        lines += [f"### Span {s:g} m", "",
                  f"| spring GJ | EA | V_F at rate 0 (m/s) | f at 0 (rad/s) | V_F at {lo:g} m/s | change | "
                  f"V_F at {hi:g} m/s | change | mode |", "|---|---|---|---|---|---|---|---|---|"]
        for g in gjs:
            for e in eas:
                r0, rl, rh = (idx.get((s, e, g, x)) for x in (0.0, lo, hi))
                if r0 is None:
                    continue
                ch = lambda r: None if r is None or r["relative_change"] is None else 100 * r["relative_change"]  # noqa: E731
                lines.append(f"| {100 * g:g} % | {e:.2f}c | {_fmt(r0['flutter_speed'])} | "
                             f"{_fmt(r0['flutter_frequency'])} | {_fmt(rl and rl['flutter_speed'])} | "
                             f"{_fmt(ch(rl), '+.2f')} % | {_fmt(rh and rh['flutter_speed'])} | "
                             f"{_fmt(ch(rh), '+.2f')} % | {r0['flutter_mode_label'] or '-'} |")
        lines.append("")
    changes = [100 * r["relative_change"] for r in rows if r["relative_change"] is not None]
    if changes:
        lines += ["### Extremes of the rate effect", "",
                  f"Over all cases and rates in [{lo:g}, {hi:g}] m/s: largest increase {max(changes):+.2f} %, "
                  f"largest decrease {min(changes):+.2f} % (reference paper: {PAPER_EXTREMES[0]:+g} % and "
                  f"{PAPER_EXTREMES[1]:+g} %).", ""]
    # span trend of the highest flutter speed per GJ
    best = {}
    for r in rows:
        if r["flutter_speed"] is not None:
            k = (r["span"], r["spring_gj"])
            best[k] = max(best.get(k, 0.0), r["flutter_speed"])
    if spans and spans[0] in [k[0] for k in best]:
        lines += ["### Highest flutter speed against span (drop relative to the first span)", "",
                  "| span | spring GJ | highest V_F (m/s) | drop (ours) | drop (paper) |", "|---|---|---|---|---|"]
        for s in spans:
            for g in gjs:
                if (s, g) not in best or (spans[0], g) not in best:
                    continue
                drop = 100 * (1 - best[(s, g)] / best[(spans[0], g)])
                paper = PAPER_SPAN_DROP.get(round(s, 3), {}).get(g)
                lines.append(f"| {s:g} | {100 * g:g} % | {best[(s, g)]:.2f} | {drop:.2f} % | "
                             f"{'-' if paper is None else f'{paper:g} %'} |")
        lines.append("")
    # smoothness at zero rate (the paper's 'MRFT' jump)
    small = [x for x in rates if x > 0]
    if small and -small[0] in rates and hi > small[0]:
        eps = small[0]
        ratios = []
        for s in spans:
            for g in gjs:
                for e in eas:
                    a, b = idx.get((s, e, g, eps)), idx.get((s, e, g, -eps))
                    c, d = idx.get((s, e, g, hi)), idx.get((s, e, g, -hi))
                    if all(x is not None and x["flutter_speed"] is not None for x in (a, b, c, d)):
                        near = (a["flutter_speed"] - b["flutter_speed"]) / (2 * eps)
                        far = (c["flutter_speed"] - d["flutter_speed"]) / (2 * hi)
                        ratios.append(near / far)
        if ratios:
            lines += ["### Behaviour near zero rate", "",
                      f"Slope dV_F/d(rate) at +/-{eps:g} m/s divided by the mean slope over +/-{hi:g} m/s: "
                      f"{min(ratios):.3f} to {max(ratios):.3f} over all cases. A value near 1 means the curve is "
                      "smooth through zero: no sudden jump (the paper's 'MRFT region') appears, as expected "
                      "from equations whose damping is linear and stiffness quadratic in the rate.", ""]
    n_low = sum(1 for r in rows if r["other_unstable_ranges"])
    lines += [f"Cases with other modes' frozen-time instabilities (listed in the CSV, not reported as flutter): "
              f"{n_low} of {len(rows)}; they occur under retraction at low airspeed, where the frozen-time "
              "structural rate terms give every mode a real part of about +|rate|/(2 L_in).", ""]
    return lines
