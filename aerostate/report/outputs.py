"""Figures and markdown of a study's results, written beside its CSV.

What enters: the result of a study (:mod:`aerostate.studies`). What leaves: one figure
per span laid out like the reference paper's (frozen-time study), the time-domain figures
beside the frozen-time curves, and the markdown summaries, all in the study's folder.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ..studies.frozen import StudyResult, summarize
from ..studies.runner import atomic_write
from ..studies.timedomain import TimeDomainResult, statement, summarize_time_domain
from .plots import plot_study, plot_time_domain, plot_time_domain_maneuvers

__all__ = ["remove_stale", "write_study_outputs", "write_time_domain_outputs"]


def remove_stale(out: Path, pattern: str, keep: list[Path]) -> list[Path]:
    """Delete files of ``pattern`` in ``out`` that this run did not write (figures of an earlier configuration)."""
    keep_set = {p.resolve() for p in keep}
    gone = [p for p in out.glob(pattern) if p.resolve() not in keep_set]
    for p in gone:
        p.unlink()
    return gone


def write_study_outputs(result: StudyResult, out: str | Path) -> list[Path]:
    """Figures (one per span, laid out like the paper's Figures 8-10) and ``summary.md``."""
    out = Path(out)
    paths = []
    for s in result.config.spans:
        p = out / f"study_span_{s:g}.png"
        plot_study(result.rows, s, p)
        paths.append(p)
    md = ["# Morphing-rate study (frozen-time flutter)", "",
          f"{len(result.rows)} flutter points: spans {list(result.config.spans)} m, "
          f"{len(result.config.rates)} rates from {min(result.config.rates):g} to {max(result.config.rates):g} m/s, "
          f"outboard EA {list(result.config.outboard_ea)}, spring GJ {list(result.config.spring_gj)} of Goland's; "
          f"elements {result.config.elements}, {result.config.modes} modes, density {result.config.density} kg/m^3. "
          f"Computed {result.computed} groups, reused {result.reused}, in {result.wall_time:.1f} s.", ""]
    md += summarize(result.rows)
    md += [f"![span {s:g}](study_span_{s:g}.png)" for s in result.config.spans]
    atomic_write(out / "summary.md", "\n".join(md) + "\n")
    remove_stale(out, "study_span_*.png", paths)
    paths.append(out / "summary.md")
    return paths


def write_time_domain_outputs(result: TimeDomainResult, out: str | Path,
                              frozen_rows: list[dict[str, Any]] | None = None) -> list[Path]:
    """Figures ``time_domain_span_<span>.png`` (local boundaries per norm beside the frozen-time p-k curves, and
    the norm-independent measures), ``time_domain_maneuvers_span_<span>.png`` (whole maneuvers per norm) and
    ``time_domain.md``."""
    out = Path(out)
    paths = []
    c = result.config
    figs = []
    for s in c.spans:
        p = out / f"time_domain_span_{s:g}.png"
        plot_time_domain(result.rows, frozen_rows, span=s, path=p)
        figs.append(p)
        if c.maneuver_rates:
            p = out / f"time_domain_maneuvers_span_{s:g}.png"
            plot_time_domain_maneuvers(result.rows, span=s, path=p)
            figs.append(p)
    paths += figs
    md = ["# Morphing-rate study: time-domain boundaries in five norms", "", statement(result), ""]
    md += summarize_time_domain(result.rows, c)
    md += [f"![{p.stem}]({p.name})" for p in figs]
    atomic_write(out / "time_domain.md", "\n".join(md) + "\n")
    remove_stale(out, "time_domain_span_*.png", paths)
    paths.append(out / "time_domain.md")
    return paths
