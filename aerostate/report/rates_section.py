"""The report's rates section: the cost of a rate as a curve and the escape past flutter (issue 23, sections 2-3).

The numbers come from :mod:`aerostate.studies.rates` (cached per case in ``out/rates/cases``), the
figures from :mod:`.rate_plots`; this module writes the tables and the words, every number from the
records. A record without a number (no span stable, nothing certified, the model refused) is said in
words in its cell, never as a number. Whether an extension escape exists is said per wing from its
cached p-k scan (:func:`extension_lines`).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..studies.rates import RatesConfig, RatesRun, extension_band, run_rates
from . import rate_plots

__all__ = ["GOALS", "curve_table", "escape_cells", "escape_table", "extension_lines", "goal_lines", "rates_section",
           "soundness_lines"]

#: The issue's goals: at this fraction of the flutter speed, certified / simulated <= bound at every rate up to 10 m/s.
GOALS = ((0.85, 1.5, 10.0), (0.98, 2.0, 10.0))


def _cell(ce, si) -> str:
    if ce is None or not np.isfinite(ce):
        return f"nothing proven / {si:.3g}"
    return f"{ce:.3g} / {si:.3g} ({ce / si:.2f}x)"


def curve_table(run: RatesRun) -> list[str]:
    """Certified / simulated (ratio) per airspeed and rate, both directions."""
    pairs = rate_plots.curve_pairs(list(run.curves))
    vf = run.flutter[tuple(run.config.curve_wing)]["lowest"]
    lines = ["| V (m/s) | V / V_f | decay (1/s) | rate (m/s) | extension: certified / simulated (ratio) "
             "| retraction: certified / simulated (ratio) |", "|---|---|---|---|---|---|"]
    for f in run.config.fractions:
        recs = {c["direction"]: c for c in run.curves if c["fraction"] == f}
        rec = recs.get("extension") or recs.get("retraction")
        if rec is None:
            continue
        if rec.get("certified") is None:
            lines.append(f"| {rec['speed']:.2f} | {rec['speed'] / vf:.2f} | {rec['decay']:.3g} | all | "
                         f"refused: {rec['status']} | refused: {rec['status']} |")
            continue
        for i, x in enumerate(run.config.rates):
            cells = []
            for d in ("extension", "retraction"):
                r, ce, si = pairs.get((f, d), (np.array([]), np.array([]), np.array([])))
                k = np.flatnonzero(r == x)
                cells.append("-" if k.size == 0 else _cell(ce[k[0]], si[k[0]]))
            lines.append(f"| {rec['speed']:.2f} | {rec['speed'] / vf:.2f} | {rec['decay']:.3g} | {x:g} | "
                         + " | ".join(cells) + " |")
    return lines


def goal_lines(run: RatesRun) -> list[str]:
    """The issue's goals checked in words: met / not met, with the numbers."""
    pairs = rate_plots.curve_pairs(list(run.curves))
    out = []
    for f, bound, up_to in GOALS:
        have = [(d, pairs[(f, d)]) for d in ("extension", "retraction") if (f, d) in pairs]
        if not have:
            out.append(f"- Goal at {f:g} V_f (certified / simulated <= {bound:g} up to {up_to:g} m/s): not "
                       "computed (no curve at this airspeed in this run).")
            continue
        worst, missing = (0.0, None, None), []
        for d, (r, ce, si) in have:
            for x, c, s in zip(r, ce, si):
                if x > up_to:
                    continue
                if not np.isfinite(c):
                    missing.append(f"{x:g} m/s {d}")
                elif c / s > worst[0]:
                    worst = (c / s, x, d)
        met = not missing and worst[0] <= bound
        text = (f"- Goal at {f:g} V_f, certified / simulated <= {bound:g} at every rate up to {up_to:g} m/s: "
                f"**{'met' if met else 'not met'}**")
        if worst[1] is not None:
            text += f"; largest ratio {worst[0]:.2f} at {worst[1]:g} m/s in {worst[2]}"
        if missing:
            text += f"; nothing proven at {', '.join(missing)}"
        out.append(text + ".")
    return out


def escape_cells(e: dict) -> tuple[str, str, str, str, str]:
    """(stable from, certified, proven amplification, simulated, transit growth at the certified rate)."""
    st = e["status"]
    if st == "no_stable_span":
        return ("no span stable", "none: the frozen wing is unstable on the whole way", "-", "-", "-")
    if st == "model_not_representative":
        return ("-", "refused: the LPV model does not represent the wing", "-", "-", "-")
    stable = f"{e['stable_span']:.4g}"
    if st == "start_stable":
        return (stable, "none needed: the start is stable", "-", "none needed", "-")
    sim = "none up to the largest rate" if e.get("simulated") is None else f"{e['simulated']:.3g}"
    if st != "certified":
        return (stable, "nothing certified up to the largest rate", "-", sim, "-")
    return (stable, f"{e['certified']:.3g}", f"{e['certified_amplification']:.3g}", sim, f"{e['simulated_growth']:.3g}")


def escape_table(run: RatesRun, labels: dict) -> list[str]:
    """Per wing, direction and airspeed the certified and simulated minimum escape rate."""
    lines = ["| wing | V (m/s) | stable from (m) | certified minimum rate (m/s) | proven amplification "
             "| simulated minimum rate (m/s) | transit growth at the certified rate | status | direction, start (m) |",
             "|---|---|---|---|---|---|---|---|---|"]
    for e in run.escapes:
        cells = escape_cells(e)
        where = f"{e.get('direction', 'retraction')}, {e.get('start', run.config.escape_start):.4g}"
        lines.append(f"| {labels[(e['ea'], e['gj'])]} | {e['speed']:.2f} | " + " | ".join(cells)
                     + f" | {e['status']} | {where} |")
    return lines


def extension_lines(run: RatesRun, labels: dict) -> list[str]:
    """Per wing, whether an extension escape exists: from its p-k scan (:func:`aerostate.studies.rates.extension_band`)."""
    out = []
    for w, lab in labels.items():
        band = extension_band(run.flutter[w])
        rows = [r for r in run.flutter[w]["rows"] if r["flutter_speed"] is not None]
        missing = (f" (no flutter found below the search limit at {', '.join(f'{x:g}' for x in band['no_flutter'])} "
                   "m: left out)") if band["no_flutter"] else ""
        if len(rows) < 2:
            out.append(f"- {lab}: fewer than two scanned spans with a flutter speed{missing}: not decided.")
            continue
        a, b = rows[0], rows[-1]
        if band["start"] is None:
            out.append(f"- {lab}: the frozen p-k flutter speed falls with span at every one of the {len(rows)} spans "
                       f"checked ({a['flutter_speed']:.1f} m/s at {a['span']:g} m to {b['flutter_speed']:.1f} m/s at "
                       f"{b['span']:g} m){missing}, so no extension from an unstable span reaches a stable one; the "
                       "escape past flutter is a retraction.")
            continue
        n = sum(e.get("direction") == "extension" and (e["ea"], e["gj"]) == w for e in run.escapes)
        bands = ", ".join(f"{x[0]:g}-{x[1]:g} m ({x[2]:.1f} to {x[3]:.1f} m/s)" for x in band["rising"])
        out.append(f"- {lab}: of the {len(rows)} spans checked{missing}, the frozen p-k flutter speed rises with span "
                   f"on {bands}, so an extension escape exists: from {band['start']:g} m "
                   f"({band['start_speed']:.1f} m/s) towards {band['top']:g} m ({band['top_speed']:.1f} m/s) at "
                   f"airspeeds between these; {n} extension escapes in the table.")
    return out


def soundness_lines(run: RatesRun) -> list[str]:
    """Certified >= simulated in every row of both tables, counted."""
    pairs = rate_plots.curve_pairs(list(run.curves))
    rows = [(c, s) for _, ce, si in pairs.values() for c, s in zip(ce, si) if np.isfinite(c)]
    bad = sum(c < s for c, s in rows)
    esc = [e for e in run.escapes if e.get("certified") is not None and e.get("simulated") is not None]
    bad_e = sum(e["certified"] < e["simulated"] for e in esc)
    return [f"Soundness (checked on these records): certified >= simulated amplification in "
            f"{len(rows) - bad} of {len(rows)} proven rows; certified >= simulated minimum escape rate in "
            f"{len(esc) - bad_e} of {len(esc)} escapes with both." + (" **A violation is a bug.**" if bad or bad_e
                                                                       else "")]


def rates_section(out: Path, config: RatesConfig | None = None, workers: int = 2) -> list[str]:
    """The amplification curves and the escape rates (cases cached in ``out/rates/cases``)."""
    cfg = config or RatesConfig()
    d = Path(out) / "rates"
    d.mkdir(parents=True, exist_ok=True)
    run = run_rates(d, cfg, workers=workers, progress=False)
    labels = {tuple(w): f"EA {w[0]:g}c, spring {100 * w[1]:g}% GJ" for w in cfg.escape_wings}
    ea, gj = cfg.curve_wing
    vf = run.flutter[(ea, gj)]["lowest"]
    searches = next((c["searches"] for c in run.curves if c.get("searches")), "none")
    rate_plots.plot_amplification_curves(list(run.curves), d / "amplification.png",
                                         f"ASAPP EA {ea:g}c, spring {100 * gj:g}% GJ; decay {cfg.decay_fraction:g} x "
                                         f"the frozen wing's own; P on {cfg.grid} spans")
    rate_plots.plot_escape_rates([e for e in run.escapes if e.get("direction", "retraction") == "retraction"],
                                 labels, d / "escape.png",
                                 f"escape from {cfg.escape_start:g} m within {cfg.escape_amplification:g}x growth")
    lines = ["## The cost of a rate and the escape past flutter", "",
             (f"{len(run.curves)} curves and {len(run.escapes)} escapes in {run.wall_time:.1f} s ({run.computed} cases "
              f"computed, {run.reused} reused from `rates/cases`). LPV models of {cfg.modes} modes x (2 + {cfg.lags} "
              f"lags) on {cfg.points} grid spans over {cfg.spans[0]:g}-{cfg.spans[1]:g} m; docs/lpv.md section 4."), "",
             f"### Amplification against rate (ASAPP EA {ea:g}c, spring {100 * gj:g}% GJ, V_f = {vf:.2f} m/s)", "",
             (f"At each rate r: the smallest amplification of `|z(t)| e^(decay t) / |z(0)|` the LMI proves for the box "
              f"up to r (`aerostate.amplification_curve`, one gamma-minimising SDP on {cfg.grid} spans of P, then "
              f"proven), and the worst growth the simulated truth finds in the same box ({searches}). Decay "
              f"{cfg.decay_fraction:g} x the frozen wing's own decay rate at each airspeed (the relative "
              "specification's, as `rate_limits` uses by default); constant-rate segments (acceleration 0). "
              "Rate 0 is one box for both directions. The simulated value is a lower bound of the true worst "
              "growth, so a ratio is an upper bound of the proof's conservatism: a goal met is met; a goal not met "
              "may be the truth's search as well as the proof" + ("" if cfg.switching else
                                                                     " (the direct search of chattering profiles, "
                                                                     "`aerostate.lpvmodel.switching.worst_switching`, "
                                                                     "is off here: minutes per rate on this model; at "
                                                                     "high rates it finds more, e.g. 18.25 against "
                                                                     "15.58 at 100 m/s in extension at 60 m/s)") + "."), ""]
    lines += curve_table(run) + [""] + goal_lines(run) + ["", (
        "Each certified value is the bound proven for its own box (the minimised bound times the first of 1.02, "
        "1.05, 1.15, 1.4, 2 that is proven between the samples), so a curve need not rise monotonically; a bound "
        "proven for a larger box also holds for every box inside it."), "",
        "![amplification curves](rates/amplification.png)", ""]
    lines += [f"### Escape past flutter: the minimum retraction rate from {cfg.escape_start:g} m", "",
              (f"Between the start span's and the other end's frozen p-k flutter speeds ({cfg.escape_points} airspeeds "
               "strictly between), the certified minimum retraction rate from the start into the spans where the "
               "frozen LPV model is stable (`aerostate.escape_rate`: every maneuver at a rate between it and "
               f"{cfg.escape_max_rate:g} m/s grows by at most {cfg.escape_amplification:g}x until it gets there, "
               "constant-rate segments) and the simulated minimum (one-way constant-rate transits, worst initial "
               f"state), bracketed to {cfg.escape_tolerance:g} m/s. 'stable from': where the frozen LPV model "
               "becomes stable; the LPV model's flutter speeds differ from p-k by up to a few percent (docs/lpv.md "
               "section 1), so an airspeed just above a p-k flutter speed may be stable or unstable in the model.")]
    for w, lab in labels.items():
        rows = run.flutter[w]["rows"]
        lines += ["", f"- {lab}: frozen p-k flutter speed " + ", ".join(
            f"{r['flutter_speed']:.2f} m/s at {r['span']:g} m" if r["flutter_speed"] is not None else
            f"none at {r['span']:g} m" for r in (rows[0], rows[-1]))]
    lines += ["", (f"Extension: an escape by extension from an unstable span reaches a stable one only where the "
                   f"frozen flutter speed rises with span. From each wing's p-k scan ({cfg.pk_spans} spans, the same "
                   "records as above):"), ""] + extension_lines(run, labels)
    lines += [""] + escape_table(run, labels) + [""]
    lines += [f"- {labels[(e['ea'], e['gj'])]} at {e['speed']:.2f} m/s: the model-quality guard refused the LPV model: "
              + e.get("message", "").removeprefix("it does not represent the wing: ")
              for e in run.escapes if e["status"] == "model_not_representative"]
    lines += ["", "![escape rates](rates/escape.png)", ""]
    lines += soundness_lines(run) + [""]
    return lines
