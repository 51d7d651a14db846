"""Validation cases of the doublet-lattice aerodynamics (docs/dlm.md section 6), cached like the other studies.

Goland flutter on three meshes refined together (chordwise and spanwise by the same factor)
with the extrapolated value, the HALE wing, and ASAPP frozen-time flutter at the paper's
three spans with both aerodynamic models (rates 0 and +-10 m/s). Each case is one cached
task (:func:`aerostate.studies.runner.run_cached`), so a rerun of the report costs nothing.
"""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

from scipy.optimize import brentq

from ..aero.dlm import DEFAULT_PANELS, DLM
from ..model import build_model
from ..stability import divergence, flutter
from ..wing import asapp, goland, patil_hale
from .runner import Task, identity_key, run_cached

__all__ = ["ASAPP_RATES", "ASAPP_SPANS", "GOLAND_MESHES", "REPORT_MESHES", "extrapolate", "extrapolated",
           "run_dlm_validation"]

#: Meshes of the convergence study in docs/dlm.md (chordwise x spanwise boxes of the half wing).
GOLAND_MESHES = ((8, 24), (12, 36), (16, 48))
#: Meshes of the report (cheaper: a cold report computes them in about a minute).
REPORT_MESHES = ((6, 18), (9, 27), (12, 36))
#: The paper's three spans (m) and the frozen-time rates (m/s) of the comparison.
ASAPP_SPANS = (6.111, 6.858, 7.605)
ASAPP_RATES = (-10.0, 0.0, 10.0)
VERSION = 1


def extrapolate(h: Sequence[float], values: Sequence[Sequence[float]]) -> tuple[float, float, float]:
    """Richardson extrapolation ``V = V_inf + C h^p`` through three meshes (``p`` from the first column).

    Returns ``(V_inf, W_inf, p)`` for values ``[(V, W), ...]`` on mesh sizes ``h`` (decreasing); the
    order found on ``V`` is used for ``W`` too.

    Examples
    --------
    >>> v, w, p = extrapolate([1.0, 0.5, 0.25], [(5.0, 3.0), (3.5, 2.5), (2.75, 2.25)])   # V = 2 + 3 h
    >>> round(v, 6), round(w, 6), round(p, 6)
    (2.0, 2.0, 1.0)
    """
    h1, h2, h3 = (float(x) for x in h)
    (v1, w1), (v2, w2), (v3, w3) = ((float(a), float(b)) for a, b in values)
    ratio = (v1 - v2) / (v2 - v3)

    def f(p: float) -> float:
        return (h1**p - h2**p) / (h2**p - h3**p) - ratio

    p = brentq(f, 0.2, 6.0)
    d = h2**p - h3**p
    return v3 - (v2 - v3) / d * h3**p, w3 - (w2 - w3) / d * h3**p, float(p)


def _case(kind: str, args: tuple) -> dict:
    """One cached validation case (module level: process pools pickle it)."""
    if kind == "goland":
        r = flutter(goland(), aero=DLM(panels=tuple(args)))
        rows = [{"panels": list(args), "flutter_speed": r.flutter_speed, "flutter_frequency": r.flutter_frequency}]
    elif kind == "goland_strip":
        r, d = flutter(goland()), divergence(goland())
        rd = divergence(goland(), aero="dlm")
        rows = [{"flutter_speed": r.flutter_speed, "flutter_frequency": r.flutter_frequency,
                 "divergence": d.divergence_speed, "dlm_divergence": rd.divergence_speed}]
    elif kind == "hale":
        rows = []
        for aero in ("strip", "dlm"):
            r = flutter(patil_hale(), aero=aero)
            rows.append({"aero": aero, "flutter_speed": r.flutter_speed, "flutter_frequency": r.flutter_frequency})
    else:   # asapp span, both models, frozen-time rates
        span, = args
        rows = []
        for aero in ("strip", "dlm"):
            m = build_model(asapp(span, 0.33, 1.0), aero=aero)
            base = flutter(m)
            for rate in ASAPP_RATES:
                r = base if rate == 0 else flutter(m.at_rate(rate), flutter_mode=base.flutter_mode)
                rows.append({"span": span, "aero": aero, "rate": rate, "flutter_speed": r.flutter_speed,
                             "flutter_frequency": r.flutter_frequency})
    return {"rows": rows}


def run_dlm_validation(out: str | Path, meshes: Sequence[tuple[int, int]] = REPORT_MESHES,
                       workers: int | None = 2) -> dict:
    """Run (or reuse) the validation cases into ``out/cases``; returns their rows by case name."""
    cases = [("goland_strip", ())] + [("goland", tuple(p)) for p in meshes] + [("hale", ())] + \
        [("asapp", (s,)) for s in ASAPP_SPANS]
    tasks = []
    for kind, args in cases:
        identity = {"v": VERSION, "kind": kind, "args": list(args), "default_panels": list(DEFAULT_PANELS)}
        tasks.append(Task(identity_key(identity), (kind, args), identity))
    done, computed, reused = run_cached(tasks, _case, Path(out) / "cases", None, workers, False, "dlm validation",
                                        "cases")
    rows = {f"{kind}{'' if not args else ' ' + 'x'.join(f'{a:g}' for a in args)}": done[t.key]["rows"]
            for (kind, args), t in zip(cases, tasks)}
    rows["_meta"] = {"computed": computed, "reused": reused}
    return rows


def extrapolated(rows: dict, meshes: Sequence[tuple[int, int]] = REPORT_MESHES) -> tuple[float, float, float]:
    """The extrapolated Goland flutter point of :func:`run_dlm_validation`'s meshes."""
    vals = [(rows[f"goland {p[0]}x{p[1]}"][0]["flutter_speed"], rows[f"goland {p[0]}x{p[1]}"][0]["flutter_frequency"])
            for p in meshes]
    return extrapolate([1.0 / p[0] for p in meshes], vals)

