"""Markdown summaries of the time-domain study: boundary tables and the direction of the rate effect."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from .config import TimeDomainConfig

if TYPE_CHECKING:  # pragma: no cover
    from . import TimeDomainResult

__all__ = ["describe", "rate_effect", "rate_effect_lines", "summarize_time_domain"]


def _f(v: float | None, spec: str = ".2f") -> str:
    return "-" if v is None else format(v, spec)


def summarize_time_domain(rows: list[dict[str, Any]], config: TimeDomainConfig | None = None) -> list[str]:
    """Markdown tables of the time-domain boundaries beside the frozen-time ones."""
    lines = [
        ("Time-domain boundaries: airspeeds where the flutter mode's action neither grows nor decays in a time "
         "simulation of the morphing wing (docs/model.md section 3), beside frozen-time quantities defined the same way. "
         "*Local*: over a window of a few cycles at constant rate centred on the span (time domain: the growth rate "
         "of the action, i.e. of the amplitude relative to its adiabatic envelope, crosses 0; frozen: the mean "
         "frozen-time real part over the same window crosses 0). *Maneuver*: the whole 6.096 <-> 7.62 m maneuver "
         "(+ extension, - retraction; time domain: amplification 1; frozen-integrated: exp(int sigma_frozen dt) = "
         "1). Local changes are relative to the rate-0 local boundary of the same kind; maneuver changes to the "
         "rate-0 p-k flutter speed at the span. *Window bias*: the frozen window boundary's rate effect minus "
         "p-k's, the error of averaging over the window's spans."),
        ""]
    spans = sorted({r["span"] for r in rows})
    for s in spans:
        sel = [r for r in rows if r["span"] == s]
        loc = [r for r in sel if r["measure"] == "local"]
        man = [r for r in sel if r["measure"] == "maneuver"]
        if loc:
            lines += [f"### Local boundaries at span {s:g} m", "",
                      ("| spring GJ | EA | rate (m/s) | frozen p-k (m/s) | local frozen (m/s) | change | "
                       "local time domain (m/s) | change | window (s; % of span) | window bias (m/s) | status |"),
                      "|---|---|---|---|---|---|---|---|---|---|---|"]
            for r in loc:
                fc = r["frozen_change"] if r["frozen_change"] is None else 100 * r["frozen_change"]
                tc = r["td_change"] if r["td_change"] is None else 100 * r["td_change"]
                wf = r["window_span_fraction"] if r["window_span_fraction"] is None else 100 * r["window_span_fraction"]
                lines.append(
                    f"| {100 * r['spring_gj']:g} % | {r['outboard_ea']:.2f}c | {r['rate']:+g} | "
                    f"{_f(r['pk_flutter_speed'])} | {_f(r['frozen_boundary'])} | {_f(fc, '+.3f')} % | "
                    f"{_f(r['td_boundary'])} | {_f(tc, '+.3f')} % | {_f(r['window'], '.3f')}; {_f(wf, '.2f')} % | "
                    f"{_f(r['window_bias'], '+.3f')} | {r['status']} |")
            lines.append("")
            limits = [config.max_window_fraction * s / r["window"] for r in loc
                      if config is not None and r["window"]]
            if limits:
                lines += [(f"Windows of {config.cycles:g} cycles of the flutter mode last "
                           f"{min(r['window'] for r in loc if r['window']):.3f} to "
                           f"{max(r['window'] for r in loc if r['window']):.3f} s here, so the local measure is "
                           f"reported for |rate| up to {min(limits):.2f} to {max(limits):.2f} m/s (window at most "
                           f"{100 * config.max_window_fraction:g} % of the span); faster rates: `window_too_long`, "
                           "see the whole-maneuver measure."), ""]
        if man:
            lines += [f"### Whole-maneuver boundaries (6.096 <-> 7.62 m; p-k at span {s:g} m for reference)", "",
                      ("| spring GJ | EA | rate (m/s) | duration (s) | frozen p-k at the span, this rate (m/s) | "
                       "p-k at rate 0, start / end span (m/s) | maneuver time domain (m/s) | frozen-integrated "
                       "(m/s) | tip twist / root moment growth at the TD boundary | status |"),
                      "|---|---|---|---|---|---|---|---|---|---|"]
            for r in man:
                lines.append(
                    f"| {100 * r['spring_gj']:g} % | {r['outboard_ea']:.2f}c | {r['rate']:+g} | "
                    f"{_f(r['duration'], '.3f')} | {_f(r['pk_flutter_speed'])} | {_f(r['pk_start_span_speed'])} / "
                    f"{_f(r['pk_end_span_speed'])} | {_f(r['td_boundary'])} | {_f(r['frozen_boundary'])} | "
                    f"{_f(r['tip_twist_ratio'], '.3f')} / {_f(r['root_moment_ratio'], '.3f')} | {r['status']} |")
            lines += ["", ("The tip-twist and root-moment columns are the peak over the last cycle over the peak "
                           "over the first, at the speed where the action neither grows nor decays: the change of "
                           "the raw amplitudes that the adiabatic envelope alone implies. Maneuvers of under two "
                           "cycles of the flutter mode (0.15 s at 10 m/s) cannot show sustained growth: the "
                           "boundary there is the speed of no net growth over that maneuver, not a flutter speed."),
                      ""]
    lines += rate_effect_lines(rows)
    bad = [r for r in rows if r["status"] not in ("boundary", "window_too_long")]
    if bad:
        lines += ["Rows without a clean boundary: " + "; ".join(
            f"{r['measure']} EA {r['outboard_ea']:.2f} GJ {r['spring_gj']:g} rate {r['rate']:+g}: {r['status']} "
            f"({r['message']})" for r in bad), ""]
    return lines


def rate_effect(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Direction of the rate effect per case: slopes of the local boundaries against rate (m/s per m/s),
    and extension-minus-retraction differences of the maneuver boundaries at each |rate|."""
    out = []
    for case in sorted({(r["span"], r["outboard_ea"], r["spring_gj"]) for r in rows}):
        sel = [r for r in rows if (r["span"], r["outboard_ea"], r["spring_gj"]) == case]
        loc = [r for r in sel if r["measure"] == "local" and r["td_boundary"] is not None
               and r["frozen_boundary"] is not None]
        item: dict[str, Any] = {"span": case[0], "outboard_ea": case[1], "spring_gj": case[2]}
        if len({r["rate"] for r in loc}) >= 2:
            x = np.array([r["rate"] for r in loc])
            item["local_rates"] = (float(x.min()), float(x.max()))
            item["local_td_slope"] = float(np.polyfit(x, [r["td_boundary"] for r in loc], 1)[0])
            item["local_frozen_slope"] = float(np.polyfit(x, [r["frozen_boundary"] for r in loc], 1)[0])
            pk = [r for r in loc if r["pk_flutter_speed"] is not None]
            if len(pk) >= 2:
                item["local_pk_slope"] = float(np.polyfit([r["rate"] for r in pk],
                                                          [r["pk_flutter_speed"] for r in pk], 1)[0])
        man = {r["rate"]: r for r in sel if r["measure"] == "maneuver"}
        diffs = {}
        for v in sorted({abs(k) for k in man}):
            a, b = man.get(v), man.get(-v)
            if a and b and None not in (a["td_boundary"], b["td_boundary"], a["frozen_boundary"],
                                        b["frozen_boundary"]):
                diffs[v] = (a["td_boundary"] - b["td_boundary"], a["frozen_boundary"] - b["frozen_boundary"])
        if diffs:
            item["maneuver_ext_minus_ret"] = diffs
        out.append(item)
    return out


def rate_effect_lines(rows: list[dict[str, Any]]) -> list[str]:
    """Markdown: does the time-domain boundary move with rate like the frozen-time one?"""
    eff = rate_effect(rows)
    lines = []
    loc = [e for e in eff if "local_td_slope" in e]
    if loc:
        lines += ["### Direction of the rate effect", "",
                  ("| span | spring GJ | EA | local rates (m/s) | dV/d(rate), p-k | frozen window | time domain | "
                   "maneuver: V(+r) - V(-r), time domain / frozen-integrated (m/s) |"), "|---|---|---|---|---|---|---|---|"]
        for e in eff:
            md = "; ".join(f"{v:g}: {d[0]:+.2f} / {d[1]:+.2f}" for v, d in e.get("maneuver_ext_minus_ret", {}).items())
            lr = e.get("local_rates")
            lines.append(f"| {e['span']:g} | {100 * e['spring_gj']:g} % | {e['outboard_ea']:.2f}c | "
                         f"{'-' if lr is None else f'{lr[0]:g}..{lr[1]:g}'} | {_f(e.get('local_pk_slope'), '+.3f')} | "
                         f"{_f(e.get('local_frozen_slope'), '+.3f')} | {_f(e.get('local_td_slope'), '+.3f')} | "
                         f"{md or '-'} |")
        opposite = sum(1 for e in loc if e["local_td_slope"] * e["local_frozen_slope"] < 0)
        lines += ["", (f"Local measure: the time-domain boundary moves with rate opposite to the frozen-time one in "
                       f"{opposite} of {len(loc)} cases (slopes in m/s per m/s of rate; + means extension raises "
                       "the boundary)."), ""]
    elif any("maneuver_ext_minus_ret" in e for e in eff):
        lines += ["### Direction of the rate effect (whole maneuvers)", ""]
        for e in eff:
            md = "; ".join(f"|rate| {v:g}: {d[0]:+.2f} / {d[1]:+.2f}" for v, d in
                           e.get("maneuver_ext_minus_ret", {}).items())
            if md:
                lines.append(f"- span {e['span']:g}, GJ {100 * e['spring_gj']:g} %, EA {e['outboard_ea']:.2f}c: "
                             f"extension minus retraction boundary, time domain / frozen-integrated (m/s): {md}")
        lines.append("")
    return lines


def describe(result: "TimeDomainResult") -> str:
    """One paragraph: what the study computed (cases, rates, windows, model) and how long it took."""
    c = result.config
    return (f"{len(result.rows)} rows: spans {list(c.spans)} m, outboard EA {list(c.outboard_ea)}, spring GJ "
            f"{list(c.spring_gj)}; maneuver rates {list(c.maneuver_rates)} m/s, local rates {list(c.local_rates)} m/s "
            f"({c.cycles:g}-cycle windows, at most {100 * c.max_window_fraction:g} % of the span); elements "
            f"{c.elements}, {c.modes} modes, Magnus steps {c.step:g} / {c.local_step:g} s. Computed "
            f"{result.computed} cases, reused {result.reused}, in {result.wall_time:.1f} s.")
