"""Markdown summaries of the time-domain study: boundary tables per norm and the direction of the rate effect.

Every statement of a direction names its measure: the tables carry one column per norm.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from ...compat import warn_deprecated
from .config import TimeDomainConfig

if TYPE_CHECKING:  # pragma: no cover
    from . import TimeDomainResult

__all__ = ["describe", "rate_effect", "rate_effect_lines", "round_trip_fit", "summarize_time_domain"]

_LABEL = {"action": "action", "energy": "energy", "tip_twist": "tip twist", "tip_plunge": "tip plunge",
          "root_bending_moment": "root moment", "modal": "flutter mode (modal)", "spectral_radius": "spectral radius"}


def _f(v: float | None, spec: str = ".2f") -> str:
    return "-" if v is None else format(v, spec)


def _cases(rows: list[dict]) -> list[tuple]:
    return sorted({(r["span"], r["spring_gj"], r["outboard_ea"]) for r in rows})


def _sel(rows: list[dict], case: tuple, measure: str) -> list[dict]:
    return [r for r in rows if (r["span"], r["spring_gj"], r["outboard_ea"]) == case and r["measure"] == measure]


def _norms(rows: list[dict]) -> list[str]:
    order = ["action", "energy", "tip_twist", "tip_plunge", "root_bending_moment"]
    present = {r["norm"] for r in rows}
    return [k for k in order if k in present]


def _by_rate(sel: list[dict]) -> dict[float, dict[str, dict]]:
    out: dict[float, dict[str, dict]] = {}
    for r in sel:
        out.setdefault(r["rate"], {})[r["norm"]] = r
    return dict(sorted(out.items()))


def _local_table(rows: list[dict], norms: list[str]) -> list[str]:
    lines = ["### Local boundaries (m/s): simulated / adiabatic prediction", "",
             "| spring GJ | EA | rate (m/s) | p-k | frozen window | " + " | ".join(_LABEL[k] for k in norms)
             + " | window (s; % of span) | status |",
             "|" + "---|" * (6 + len(norms))]
    for case in _cases(rows):
        for rate, by in _by_rate(_sel(rows, case, "local")).items():
            any_r = next(iter(by.values()))
            cells = [f"{_f(by[k]['td_boundary'])} / {_f(by[k]['adiabatic_boundary'])}" if k in by else "-"
                     for k in norms]
            status = ", ".join(sorted({x["status"] for x in by.values()}))
            wf = any_r["window_span_fraction"]
            lines.append(f"| {100 * case[1]:g} % | {case[2]:.2f}c | {rate:+g} | {_f(any_r['pk_flutter_speed'])} | "
                         f"{_f(any_r['frozen_boundary'])} | " + " | ".join(cells)
                         + f" | {_f(any_r['window'], '.3f')}; {_f(None if wf is None else 100 * wf, '.1f')} % | "
                         f"{status} |")
    return lines + [""]


def _maneuver_table(rows: list[dict], norms: list[str]) -> list[str]:
    lines = ["### Whole maneuvers 6.096 <-> 7.62 m (m/s): simulated / adiabatic prediction", "",
             "| spring GJ | EA | rate (m/s) | duration (s) | p-k rate 0, start / end span | frozen-integrated | "
             + " | ".join(_LABEL[k] for k in norms) + " |", "|" + "---|" * (6 + len(norms))]
    for case in _cases(rows):
        for rate, by in _by_rate(_sel(rows, case, "maneuver")).items():
            a = next(iter(by.values()))
            cells = [f"{_f(by[k]['td_boundary'])} / {_f(by[k]['adiabatic_boundary'])}" if k in by else "-"
                     for k in norms]
            lines.append(f"| {100 * case[1]:g} % | {case[2]:.2f}c | {rate:+g} | {_f(a['duration'], '.3f')} | "
                         f"{_f(a['pk_start_span_speed'])} / {_f(a['pk_end_span_speed'])} | {_f(a['frozen_boundary'])} | "
                         + " | ".join(cells) + " |")
    return lines + ["", ("Maneuvers of under two cycles of the flutter mode (0.17 s at 10 m/s) cannot show sustained "
                         "growth: a boundary there is the speed of no net growth of that measure over that maneuver, "
                         "not a flutter speed; the first-order adiabatic prediction is not meant for them."), ""]


def round_trip_fit(rows: list[dict], norm: str = "modal") -> dict[tuple, dict]:
    """Per case: least-squares ``V(r) = V0 + b r + c r^2`` of the round-trip boundaries (rate sign = first leg),
    with the number of rates and the adiabatic (first-order) value."""
    out = {}
    for case in _cases(rows):
        sel = [r for r in _sel(rows, case, "round_trip") if r["norm"] == norm and r["td_boundary"] is not None]
        if len({r["rate"] for r in sel}) >= 3:
            x = np.array([r["rate"] for r in sel])
            y = np.array([r["td_boundary"] for r in sel])
            c, b, v0 = np.polyfit(x, y, 2)
            out[case] = {"V0": float(v0), "linear": float(b), "curvature": float(c), "rates": int(x.size),
                         "adiabatic": sel[0]["adiabatic_boundary"], "max_rate": float(np.abs(x).max())}
    return out


def _periodic_tables(rows: list[dict]) -> list[str]:
    lines = []
    rt = [r for r in rows if r["measure"] == "round_trip"]
    if rt:
        keys = ["modal"] + _norms(rt)
        lines += ["### Round trips (out and back to the same span; m/s)", "",
                  ("Rate sign: the first leg (+ extension from 6.096 m, - retraction from 7.62 m). *Modal*: the "
                   "amplification of the flutter mode itself (left eigenvector at the start span); the norms: "
                   "their amplitude ratio from start to end (which also sees other modes excited on the way)."), "",
                  "| spring GJ | EA | rate (m/s) | first-order (adiabatic) | frozen-integrated | "
                  + " | ".join(_LABEL[k] for k in keys) + " |", "|" + "---|" * (5 + len(keys))]
        for case in _cases(rt):
            for rate, by in _by_rate(_sel(rows, case, "round_trip")).items():
                a = by["modal"]
                lines.append(f"| {100 * case[1]:g} % | {case[2]:.2f}c | {rate:+g} | {_f(a['adiabatic_boundary'])} | "
                             f"{_f(a['frozen_boundary'])} | " + " | ".join(_f(by[k]['td_boundary']) if k in by else "-"
                                                                          for k in keys) + " |")
        fit = round_trip_fit(rows)
        if fit:
            lines += ["", "Fit of the modal round-trip boundary `V(r) = V0 + b r + c r^2` over the rates above:", "",
                      "| spring GJ | EA | rates | V0 (m/s) | first-order value (m/s) | b (m/s per m/s) | "
                      "c (m/s per (m/s)^2) |", "|---|---|---|---|---|---|---|"]
            for case, d in fit.items():
                lines.append(f"| {100 * case[1]:g} % | {case[2]:.2f}c | {d['rates']} | {d['V0']:.3f} | "
                             f"{_f(d['adiabatic'], '.3f')} | {d['linear']:+.4f} | {d['curvature']:+.5f} |")
        lines.append("")
    fl = [r for r in rows if r["measure"] in ("floquet", "floquet_sine")]
    if fl:
        lines += ["### Periodic morphing: Floquet boundaries (spectral radius 1; m/s)", "",
                  ("Slow limit: the airspeed where the time average of the frozen real part over one period vanishes "
                   "(adiabatic averaging); fast limit: where the flutter root of the averaged system crosses the axis, "
                   "meaningful only when the period is short against the flutter period."), "",
                  "| spring GJ | EA | wave | span range (m) | peak rate (m/s) | period (s; flutter cycles) | Floquet | "
                  "slow limit | fast limit | status |", "|---|---|---|---|---|---|---|---|---|---|"]
        for r in sorted(fl, key=lambda x: (x["spring_gj"], x["outboard_ea"], x["measure"], -(x["amplitude"] or 1),
                                            x["rate"])):
            wave = "triangle" if r["measure"] == "floquet" else "sine"
            lines.append(f"| {100 * r['spring_gj']:g} % | {r['outboard_ea']:.2f}c | {wave} | "
                         f"{_f(r['start_span'], '.3f')}-{_f(r['end_span'], '.3f')} | {r['rate']:g} | "
                         f"{_f(r['duration'], '.3f')}; {_f(r['cycles'], '.1f')} | {_f(r['td_boundary'], '.3f')} | "
                         f"{_f(r['adiabatic_boundary'], '.3f')} | {_f(r['averaged_boundary'], '.3f')} | {r['status']} |")
        lines.append("")
    return lines


def summarize_time_domain(rows: list[dict[str, Any]], config: TimeDomainConfig | None = None) -> list[str]:
    """Markdown tables of the time-domain boundaries in every norm beside the frozen-time and adiabatic ones."""
    norms = _norms(rows)
    lines = [
        ("Time-domain boundaries: airspeeds where a measure of the flutter mode neither grows nor decays in a time "
         "simulation of the morphing wing (docs/model.md section 3), in each norm: the action E/omega, the energy "
         "E and the amplitudes of the tip twist, the tip plunge and the root bending moment. Beside them the "
         "frozen-time quantities defined the same way and the first-order adiabatic (WKB) prediction of each "
         "norm, computed from frozen eigenvectors alone (docs/time-varying.md section 3). The first-order rate "
         "effect of a one-way measure depends on the norm; round trips and Floquet multipliers do not."), ""]
    for s in sorted({r["span"] for r in rows}):
        sel = [r for r in rows if r["span"] == s]
        lines += [f"## Span {s:g} m", ""]
        if any(r["measure"] == "local" for r in sel):
            lines += _local_table(sel, norms)
            if config is not None:
                lines += [(f"Local windows: {config.cycles:g} cycles of the flutter mode, reported while the span changes "
                           f"by at most {100 * config.max_window_fraction:g} % over the window (faster rates: "
                           "`window_too_long`, adiabatic prediction only)."), ""]
        if any(r["measure"] == "maneuver" for r in sel):
            lines += _maneuver_table(sel, norms)
        lines += _periodic_tables(sel)
    lines += rate_effect_lines(rows)
    bad = [r for r in rows if r["status"] not in ("boundary", "window_too_long")]
    if bad:
        lines += ["Rows without a clean boundary: " + "; ".join(
            f"{r['measure']} {r['norm']} EA {r['outboard_ea']:.2f} GJ {r['spring_gj']:g} rate {r['rate']:+g}: "
            f"{r['status']} ({r['message']})" for r in bad[:40]) + (" ..." if len(bad) > 40 else ""), ""]
    return lines


def _slope(sel: list[dict], key: str) -> float | None:
    pts = [(r["rate"], r[key]) for r in sel if r.get(key) is not None]
    if len({p[0] for p in pts}) < 2:
        return None
    return float(np.polyfit([p[0] for p in pts], [p[1] for p in pts], 1)[0])


def rate_effect(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Direction of the rate effect per case, in every norm.

    ``local``: slopes dV/dr (m/s per m/s) of the simulated local boundaries over the simulated rates
    (key ``td``), of the adiabatic prediction over the same rates (``adiabatic``), of the frozen window
    and of p-k. ``maneuver``: extension-minus-retraction differences of the maneuver boundaries at each
    |rate| per norm (simulated) and frozen-integrated. ``round_trip``: the fit of :func:`round_trip_fit`.
    """
    out = []
    fits = round_trip_fit(rows)
    for case in _cases(rows):
        item: dict[str, Any] = {"span": case[0], "spring_gj": case[1], "outboard_ea": case[2], "local": {},
                                "maneuver": {}}
        loc = [r for r in _sel(rows, case, "local") if r["td_boundary"] is not None]
        for k in _norms(loc):
            sel = [r for r in loc if r["norm"] == k]
            item["local"][k] = {"td": _slope(sel, "td_boundary"), "adiabatic": _slope(sel, "adiabatic_boundary")}
        if loc:
            one = [r for r in loc if r["norm"] == loc[0]["norm"]]
            item["local_rates"] = (min(r["rate"] for r in one), max(r["rate"] for r in one))
            item["local_frozen"], item["local_pk"] = _slope(one, "frozen_boundary"), _slope(one, "pk_flutter_speed")
            item["local_cycles"] = one[0]["cycles"]
        man = _sel(rows, case, "maneuver")
        for v in sorted({abs(r["rate"]) for r in man}):
            a = {r["norm"]: r for r in man if r["rate"] == v}
            b = {r["norm"]: r for r in man if r["rate"] == -v}
            d = {k: a[k]["td_boundary"] - b[k]["td_boundary"] for k in a if k in b
                 and None not in (a[k]["td_boundary"], b[k]["td_boundary"])}
            fa, fb = next(iter(a.values()), {}), next(iter(b.values()), {})
            if fa.get("frozen_boundary") is not None and fb.get("frozen_boundary") is not None:
                d["frozen-integrated"] = fa["frozen_boundary"] - fb["frozen_boundary"]
            if d:
                item["maneuver"][v] = d
        if case in fits:
            item["round_trip"] = fits[case]
        out.append(item)
    return out


def rate_effect_lines(rows: list[dict[str, Any]]) -> list[str]:
    """Markdown: the direction of the rate effect, one column per norm."""
    eff = rate_effect(rows)
    norms = _norms(rows)
    lines = []
    if any(e["local"] for e in eff):
        lines += ["### Direction of the rate effect: local slopes dV/dr (m/s per m/s), simulated / adiabatic", "",
                  "| span | spring GJ | EA | rates (m/s) | p-k | frozen window | " + " | ".join(_LABEL[k] for k in norms)
                  + " |", "|" + "---|" * (6 + len(norms))]
        for e in eff:
            if not e["local"]:
                continue
            lr = e["local_rates"]
            cells = [f"{_f(e['local'][k]['td'], '+.3f')} / {_f(e['local'][k]['adiabatic'], '+.3f')}"
                     if k in e["local"] else "-" for k in norms]
            lines.append(f"| {e['span']:g} | {100 * e['spring_gj']:g} % | {e['outboard_ea']:.2f}c | {lr[0]:g}..{lr[1]:g}"
                         f" | {_f(e.get('local_pk'), '+.3f')} | {_f(e.get('local_frozen'), '+.3f')} | "
                         + " | ".join(cells) + " |")
        signs = {k: sum(1 for e in eff if k in e["local"] and (e["local"][k]["td"] or 0) > 0) for k in norms}
        n = sum(1 for e in eff if e["local"])
        lines += ["", ("+ means extension raises the boundary. Cases in which extension raises the local boundary: "
                       + ", ".join(f"{_LABEL[k]} {signs[k]} of {n}" for k in norms) + "; frozen p-k "
                       f"{sum(1 for e in eff if (e.get('local_pk') or 0) > 0)} of {n}."), ""]
    man = [e for e in eff if e["maneuver"]]
    if man:
        keys = norms + ["frozen-integrated"]
        lines += ["### Whole maneuvers: extension minus retraction boundary (m/s)", "",
                  "| span | spring GJ | EA | rate (m/s) | " + " | ".join(_LABEL.get(k, k) for k in keys) + " |",
                  "|" + "---|" * (4 + len(keys))]
        for e in man:
            for v, d in e["maneuver"].items():
                lines.append(f"| {e['span']:g} | {100 * e['spring_gj']:g} % | {e['outboard_ea']:.2f}c | {v:g} | "
                             + " | ".join(_f(d.get(k), "+.2f") for k in keys) + " |")
        lines.append("")
    return lines


def describe(result: "TimeDomainResult") -> str:
    """Deprecated name of :func:`statement`."""
    warn_deprecated("aerostate.studies.timedomain.describe()", "aerostate.studies.timedomain.statement()")
    return statement(result)


def statement(result: "TimeDomainResult") -> str:
    """One paragraph: what the study computed (cases, rates, windows, model) and how long it took."""
    c = result.config
    return (f"{len(result.rows)} rows: spans {list(c.spans)} m, outboard EA {list(c.outboard_ea)}, spring GJ "
            f"{list(c.spring_gj)}; norms {list(c.norms)}; local rates {list(c.local_rates)} m/s ({c.cycles:g}-cycle "
            f"windows, at most {100 * c.max_window_fraction:g} % of the span), maneuver rates {list(c.maneuver_rates)} "
            f"m/s, round trips {list(c.round_trip_rates)} m/s, triangle waves {list(c.floquet_rates)} m/s "
            f"(amplitudes {list(c.floquet_amplitudes)}), sine waves {list(c.floquet_sine_rates)} m/s; elements "
            f"{c.elements}, {c.modes} modes, aerodynamic terms {list(c.aero_terms) or 'default'}, Magnus steps "
            f"{c.step:g} s at 10 m/s (at most {c.max_step:g}) / {c.local_step:g} s. Computed {result.computed} cases, "
            f"reused {result.reused}, in {result.wall_time:.1f} s.")
