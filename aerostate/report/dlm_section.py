"""The report's doublet-lattice section: Goland convergence, HALE, ASAPP against span (docs/dlm.md section 6)."""

from __future__ import annotations

from pathlib import Path

from ..aero.dlm import DEFAULT_PANELS
from ..studies.dlm_validation import ASAPP_SPANS, REPORT_MESHES, extrapolated, run_dlm_validation
from . import plots

__all__ = ["dlm_section"]

#: The issue's independent measurement (own beam, 4 modes, PanelAero, Mach 0, rho 1.225): docs/dlm.md section 6.
GOLAND_DLM_REFERENCE = {"12x24": 155.8, "20x40": 156.7, "16x48 clustered": 157.3, "extrapolated": 158.0,
                        "extrapolated_frequency": 69.3}


def _v(x: float | None) -> str:
    return "none" if x is None else f"{x:.2f}"


def dlm_section(out: Path) -> list[str]:
    """Doublet-lattice aerodynamics against strip theory (cases cached in ``out/dlm/cases``)."""
    rows = run_dlm_validation(out / "dlm")
    strip = rows["goland_strip"][0]
    v_inf, w_inf, order = extrapolated(rows)
    lines = ["## Three-dimensional aerodynamics: the doublet-lattice method (docs/dlm.md)", "",
             f"PanelAero's AICs, explicit full-span mirror, Mach 0, rho 1.225 kg/m^3, 8 modes. Default mesh "
             f"{DEFAULT_PANELS[0]}x{DEFAULT_PANELS[1]} (chordwise x spanwise boxes of the half wing, strips "
             f"clustered to the tip). Cases: {rows['_meta']['computed']} computed, {rows['_meta']['reused']} "
             "reused from `dlm/cases`.", "",
             "| Goland | flutter speed (m/s) | frequency (rad/s) | reference (m/s) |", "|---|---|---|---|",
             f"| strip theory | {_v(strip['flutter_speed'])} | {_v(strip['flutter_frequency'])} | 136.95 "
             "(issue 21's independent strip model) |"]
    for p in REPORT_MESHES:
        r = rows[f"goland {p[0]}x{p[1]}"][0]
        lines.append(f"| DLM {p[0]}x{p[1]} | {_v(r['flutter_speed'])} | {_v(r['flutter_frequency'])} | |")
    ref = GOLAND_DLM_REFERENCE
    lines += [f"| DLM extrapolated (order {order:.2f} in the box size) | {v_inf:.1f} | {w_inf:.1f} | "
              f"{ref['extrapolated']} at {ref['extrapolated_frequency']} rad/s (independent DLM: 12x24 "
              f"{ref['12x24']}, 20x40 {ref['20x40']}, 16x48 clustered {ref['16x48 clustered']}) |",
              f"| divergence, strip / steady VLM | {_v(strip['divergence'])} / {_v(strip['dlm_divergence'])} | | |",
              ""]
    hale = {r["aero"]: r for r in rows["hale"]}
    lines += ["| HALE wing (Patil et al.) | flutter speed (m/s) | frequency (rad/s) |", "|---|---|---|"]
    lines += [f"| {a} | {_v(hale[a]['flutter_speed'])} | {_v(hale[a]['flutter_frequency'])} |" for a in ("strip", "dlm")]
    asapp = [r for s in ASAPP_SPANS for r in rows[f"asapp {s:g}"]]
    lines += ["", "ASAPP, outboard EA 0.33 c, spring GJ 100 %, frozen-time flutter speed (m/s); the DLM's rate "
              "terms are strip theory's Eulerian terms, a stated correction (docs/dlm.md section 7):", "",
              "| span (m) | strip -10 / 0 / +10 m/s | DLM -10 / 0 / +10 m/s | DLM / strip at rate 0 |",
              "|---|---|---|---|"]
    for s in ASAPP_SPANS:
        by = {(r["aero"], r["rate"]): r["flutter_speed"] for r in asapp if r["span"] == s}
        ratio = by[("dlm", 0.0)] / by[("strip", 0.0)] if by[("dlm", 0.0)] and by[("strip", 0.0)] else None
        lines.append(f"| {s:g} | {' / '.join(_v(by[('strip', r)]) for r in (-10.0, 0.0, 10.0))} | "
                     f"{' / '.join(_v(by[('dlm', r)]) for r in (-10.0, 0.0, 10.0))} | "
                     f"{'n/a' if ratio is None else f'{ratio:.3f}'} |")
    plots.plot_aero_models(asapp, out / "dlm_asapp.png")
    lines += ["", "![ASAPP strip vs DLM](dlm_asapp.png)", ""]
    return lines
