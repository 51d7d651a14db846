"""Numbers of docs/lpv.md (keys ``lpv.*``).

The expensive ones (certificates, rate-limit searches, simulated truth) are ``slow=True`` and
computed once per group, cached as JSON under the system temporary directory
(``aerostate-docs-numbers/``, keyed by the group's settings and the aerostate version), so
``python -m docs.numbers --write`` and ``--check`` share them. Timings are never generated:
docs/lpv.md states them as measured, noisy figures or as ratios from the benchmarks.
"""

from __future__ import annotations

import hashlib
import json
import math
import tempfile
from functools import lru_cache, partial
from pathlib import Path

import numpy as np

import aerostate

from . import number

FAM = partial(aerostate.asapp, outboard_ea=0.33, spring_gj=1.0)
SPANS = (6.096, 7.62)
#: The report's absolute specification (aerostate/report/sections.py REPORT_LPV).
ABS = {"decay": 0.5, "amplification": 20.0, "ramp_time": 0.2}
#: Airspeeds of the relative-spec table (the old section 4 table) and of the truth table.
REL_SPEEDS = (100.0, 108.0, 113.0, 116.0, 118.0)
TRUTH_SPEEDS = (71.83, 113.72, 116.12, 117.32)
#: The truth is searched further than the certificates (10 m/s) so that it has numbers to compare with.
TRUTH_LIMIT = 30.0


def _cache(name: str, settings: dict, compute):
    """``compute()`` cached as JSON under the temp dir, keyed by ``name``, ``settings`` and the version."""
    key = hashlib.sha256(json.dumps({"v": aerostate.__version__, "n": name, **settings}, sort_keys=True,
                                    default=str).encode()).hexdigest()[:12]
    path = Path(tempfile.gettempdir()) / "aerostate-docs-numbers" / f"lpv-{name}-{key}.json"
    if path.exists():
        return json.loads(path.read_text())
    value = compute()
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp")
    tmp.write_text(json.dumps(value))
    tmp.replace(path)
    return value


# ---------------------------------------------------------------------------------------------
# interpolation error of the LPV model (fast enough without a cache: three model builds)
# ---------------------------------------------------------------------------------------------

@lru_cache(maxsize=None)
def _interp(points: int, interpolation: str) -> dict:
    return aerostate.lpv(FAM, 115.0, points=points, interpolation=interpolation).interpolation_error


for _n in (3, 5, 9):
    for _kind in ("cubic", "linear"):
        number(f"lpv.interp.{_n}.{_kind}.A", fmt="{:.2g}", rel=0.05)(
            lambda n=_n, k=_kind: _interp(n, k)["A"])
        number(f"lpv.interp.{_n}.{_kind}.eig", fmt="{:.3g}", rel=0.05)(
            lambda n=_n, k=_kind: 100 * _interp(n, k)["eig"])


# ---------------------------------------------------------------------------------------------
# the relative specification: frozen bounds, solves, the rate-limit table
# ---------------------------------------------------------------------------------------------

def _relative_row(V: float) -> dict:
    from aerostate.envelope import frozen_limits

    m = aerostate.lpv(FAM, V)
    [r] = aerostate.rate_limits(m, [V], spans=SPANS)
    fz = frozen_limits(m, SPANS, r.decay, r.search_limit)
    c = r.certificates.get("extension") or r.certificates.get("frozen")
    return {**r.as_dict(), "frozen_ss": fz, "refinements": None if c is None else c.solver.get("refinements")}


@lru_cache(maxsize=None)
def relative() -> dict:
    return _cache("relative", {"speeds": REL_SPEEDS, "limits": "converged"}, lambda: {str(V): _relative_row(V) for V in REL_SPEEDS})


@lru_cache(maxsize=None)
def gamma_frozen_scan() -> dict:
    """Smallest amplification bound of the frozen wing (rate 0, relative decay) on a 2 m/s airspeed grid."""
    from aerostate.lmi.certificate import initial_grid, solve_grid

    def compute():
        out = {}
        for V in np.arange(100.0, 118.1, 2.0):
            m = aerostate.lpv(FAM, float(V))
            worst = max(float(np.max(m.frozen_eigenvalues(L).real)) for L in np.linspace(*SPANS, 33))
            c = solve_grid(m, (0.0, 0.0), initial_grid(m, SPANS), -0.5 * worst, None, 0.0, 1e-6)
            out[f"{V:g}"] = c.solver.get("gamma_min")
        return out
    return _cache("gamma-frozen", {"grid": "100:118:2"}, compute)


GRID_BOXES = ((0.0, 0.0), (0.0, 5.0), (0.0, 10.0))


@lru_cache(maxsize=None)
def grid_118() -> dict:
    """Certificates at 118 m/s (relative spec) on initial P grids of 2, 3 and 5 spans: status, refinements, spans."""
    from aerostate.lmi import certify

    def compute():
        [r] = aerostate.rate_limits(FAM, [118.0], spans=SPANS, simulate=False, search_limit=1.0, tolerance=0.5)
        m = aerostate.lpv(FAM, 118.0)
        out = {}
        for n in (2, 3, 5):
            for box in GRID_BOXES:
                c = certify(m, box, SPANS, r.decay, r.gamma, grid=np.linspace(*SPANS, n))
                out[f"{n}.{box[1]:g}"] = {"status": c.status, "refinements": c.solver.get("refinements"),
                                          "grid": int(c.grid.size), "worst": c.worst_margin}
        return out
    return _cache("grid-118", {"boxes": GRID_BOXES}, compute)


def _grid118_text(n: int, top: float) -> str:
    c = grid_118()[f"{n}.{top:g}"]
    if c["status"] != "feasible":
        return f"{c['status']} ({c['grid']} spans after {c['refinements']} refinement(s))"
    return f"verified on {c['grid']} spans" + (f" ({c['refinements']} refinement(s))" if c["refinements"] else "")


def _rel(V: float, key: str):
    return relative()[str(V)][key]


for _V in REL_SPEEDS:
    _t = f"{_V:g}"
    number(f"lpv.rel.{_t}.maxre", fmt="{:.2f}", rel=0.01, slow=True)(lambda V=_V: _rel(V, "frozen_growth"))
    number(f"lpv.rel.{_t}.alpha", fmt="{:.2f}", rel=0.01, slow=True)(lambda V=_V: _rel(V, "decay"))
    number(f"lpv.rel.{_t}.amp", fmt="{:.1f}", rel=0.02, slow=True)(lambda V=_V: math.sqrt(_rel(V, "gamma")))
    number(f"lpv.rel.{_t}.ext", fmt="{}", slow=True)(lambda V=_V: _limit_text(relative()[str(V)], "extension"))
    number(f"lpv.rel.{_t}.ret", fmt="{}", slow=True)(lambda V=_V: _limit_text(relative()[str(V)], "retraction"))
    number(f"lpv.rel.{_t}.ss", fmt="{}", slow=True)(lambda V=_V: _frozen_text(relative()[str(V)]["frozen_ss"]))
    number(f"lpv.rel.{_t}.solves", fmt="{:d}", slow=True)(lambda V=_V: int(_rel(V, "solves")))


def _limit_text(rec: dict, d: str) -> str:
    x, st = rec[f"{d}_limit"], rec[f"{d}_status"]
    if x is None:
        return "none"
    return (">=" if st != "limited" else "") + f"{x:.2f}"


def _frozen_text(fz: dict) -> str:
    return " / ".join("none" if fz[d] is None else (">=" if fz[f"{d}_status"] != "limited" else "") + f"{fz[d]:.2f}"
                      for d in ("extension", "retraction"))


number("lpv.gamma_frozen.100", fmt="{:.0f}", rel=0.01, slow=True)(lambda: gamma_frozen_scan()["100"])
number("lpv.gamma_frozen.118", fmt="{:.0f}", rel=0.01, slow=True)(lambda: gamma_frozen_scan()["118"])
number("lpv.gamma_frozen.fails_300", fmt="{:g}", slow=True)(
    lambda: min(float(V) for V, g in gamma_frozen_scan().items() if g is None or g > 300.0))
for _n in (2, 3, 5):
    for _b in GRID_BOXES:
        number(f"lpv.grid118.{_n}.{_b[1]:g}", fmt="{}", slow=True)(lambda n=_n, t=_b[1]: _grid118_text(n, t))


# ---------------------------------------------------------------------------------------------
# the truth table: the report's absolute specification, EA 0.33c / GJ 100 %
# ---------------------------------------------------------------------------------------------

def _truth_row(V: float) -> dict:
    """Certified limits (one-sided and symmetric), transit, worst searched profile and Floquet limits at ``V``."""
    from aerostate.lmi import certify
    from aerostate.lpvmodel import floquet_limit, profile_limit, transit_growth, transit_limit, worst_profile
    from aerostate.specification import ramp_acceleration
    from aerostate.lpvmodel import frozen_transient as frozen_growth

    m = aerostate.lpv(FAM, V)
    [r] = aerostate.rate_limits(m, [V], spans=SPANS, simulate=False, **ABS)
    out = {"ext": r.extension_limit, "ret": r.retraction_limit, "ext_status": r.extension_status,
           "ret_status": r.retraction_status, "status": r.status}
    if r.extension_limit is None:
        return out
    amp, dec, t = r.spec.amplification, r.decay, ABS["ramp_time"]
    for d, sign, name in (("ext", 1, "extension"), ("ret", -1, "retraction")):
        tl = transit_limit(m, name, SPANS, dec, amp, TRUTH_LIMIT, 0.25, scan=10, low=0.25)
        pl = profile_limit(m, name, SPANS, dec, amp, ramp_time=t, search_limit=TRUTH_LIMIT, tolerance=0.25)
        out.update({f"transit_{d}": tl.value, f"transit_{d}_status": tl.status,
                    f"profile_{d}": pl.value, f"profile_{d}_status": pl.status,
                    f"transit10_{d}": transit_growth(m, sign * 10.0, SPANS, dec).value / amp,
                    f"profile10_{d}": worst_profile(m, name, 10.0, SPANS, dec, ramp_acceleration(10.0, t)).growth / amp})
    out["frozen"] = frozen_growth(m, SPANS, dec).value / amp
    fl = floquet_limit(m, SPANS, dec, TRUTH_LIMIT, 0.25, scan=10, low=0.25)
    lo, hi = 0.0, 10.0  # the certified symmetric box (-r, r), by bisection to 0.25 m/s
    if certify(m, (-hi, hi), SPANS, dec, amp ** 2, ramp_acceleration(hi, t)).feasible:
        lo = hi
    while hi - lo > 0.25:
        mid = 0.5 * (lo + hi)
        if certify(m, (-mid, mid), SPANS, dec, amp ** 2, ramp_acceleration(mid, t)).feasible:
            lo = mid
        else:
            hi = mid
    out.update(floquet=fl.value, floquet_status=fl.status, symmetric=lo, symmetric_status="limited" if lo < 10 else
               "certified_to_search_limit")
    return out


@lru_cache(maxsize=None)
def truth() -> dict:
    return _cache("truth", {"speeds": TRUTH_SPEEDS, "abs": ABS, "limit": TRUTH_LIMIT, "rev": 3},
                  lambda: {f"{V:g}": _truth_row(V) for V in TRUTH_SPEEDS})


def _truth_text(V: float, key: str) -> str:
    row = truth()[f"{V:g}"]
    x, st = row.get(key), row.get(f"{key}_status", "limited")
    if x is None:
        return "none"
    return (">=" if st != "limited" else "") + f"{x:.2f}"


for _V in TRUTH_SPEEDS:
    for _k in ("ext", "ret", "transit_ext", "transit_ret", "profile_ext", "profile_ret", "floquet", "symmetric"):
        number(f"lpv.truth.{_V:g}.{_k}", fmt="{}", slow=True)(lambda V=_V, k=_k: _truth_text(V, k))
    for _k in ("transit10_ext", "transit10_ret", "profile10_ext", "profile10_ret", "frozen"):
        number(f"lpv.truth.{_V:g}.{_k}", fmt="{:.2f}", rel=0.01, slow=True)(lambda V=_V, k=_k: truth()[f"{V:g}"][k])


# ---------------------------------------------------------------------------------------------
# the certificate grid: finer P grids against the default 5 spans
# ---------------------------------------------------------------------------------------------

GRID_CASES = ((116.12, "abs"), (117.32, "abs"), (100.0, "rel"))


@lru_cache(maxsize=None)
def grids() -> dict:
    def compute():
        out = {}
        for V, kind in GRID_CASES:
            for points in (5, 9):
                spec = ABS if kind == "abs" else {}
                [r] = aerostate.rate_limits(FAM, [V], spans=SPANS, simulate=False, points=points, **spec)
                out[f"{V:g}.{points}"] = {"ext": _limit_text(r.as_dict(), "extension"),
                                          "ret": _limit_text(r.as_dict(), "retraction"), "solves": r.solves}
        return out
    return _cache("grids", {"cases": GRID_CASES, "abs": ABS, "limits": "converged"}, compute)


for _V, _kind in GRID_CASES:
    for _p in (5, 9):
        for _d in ("ext", "ret"):
            number(f"lpv.grid.{_V:g}.{_p}.{_d}", fmt="{}", slow=True)(lambda V=_V, p=_p, d=_d: grids()[f"{V:g}.{p}"][d])


# ---------------------------------------------------------------------------------------------
# the model's frozen flutter against p-k, and the quadratic bound against the frozen transient
# ---------------------------------------------------------------------------------------------

def _lpv_flutter(family, L: float, modes: int) -> float:
    """Rate-0 flutter speed of the LPV model (its own basis over the range) at span ``L``, by root finding."""
    from scipy.optimize import brentq

    def growth(V: float) -> float:
        m = aerostate.lpv(family, V, spans=SPANS, modes=modes, points=3)
        return float(np.max(m.frozen_eigenvalues(L).real))

    return brentq(growth, 70.0, 140.0, xtol=0.01)


@lru_cache(maxsize=None)
def model_flutter() -> dict:
    def compute():
        out = {}
        for ea, gj in ((0.33, 1.0), (0.13, 0.01)):
            fam = partial(aerostate.asapp, outboard_ea=ea, spring_gj=gj)
            for L in (6.096, 6.858, 7.62):
                out[f"{ea:g}.{L:g}.pk"] = aerostate.flutter(fam(L)).flutter_speed
                for modes in ((3, 4) if ea == 0.13 else (3,)):
                    out[f"{ea:g}.{L:g}.{modes}"] = _lpv_flutter(fam, L, modes)
        return out
    return _cache("model-flutter", {}, compute)


for _L in (6.096, 6.858, 7.62):
    number(f"lpv.flutter.0.33.{_L:g}", fmt="{:+.2f}", abs=0.02, slow=True)(
        lambda L=_L: 100 * (model_flutter()[f"0.33.{L:g}.3"] / model_flutter()[f"0.33.{L:g}.pk"] - 1))
number("lpv.flutter.0.13.7.62.3", fmt="{:.1f}", abs=0.1, slow=True)(lambda: model_flutter()["0.13.7.62.3"])
number("lpv.flutter.0.13.7.62.4", fmt="{:.1f}", abs=0.1, slow=True)(lambda: model_flutter()["0.13.7.62.4"])
number("lpv.flutter.0.13.7.62.pk", fmt="{:.1f}", abs=0.1, slow=True)(lambda: model_flutter()["0.13.7.62.pk"])


@lru_cache(maxsize=None)
def quadratic_bound() -> dict:
    """``sqrt(gamma_min)`` of the frozen wing against its worst transient (decay 0.5 1/s), 60-95 % of flutter."""
    from aerostate.lmi.certificate import initial_grid, solve_grid
    from aerostate.lpvmodel import frozen_transient as frozen_growth

    def compute():
        out = {}
        for ea, gj, vf in ((0.33, 1.0, 119.71), (0.13, 0.01, 89.82)):
            fam = partial(aerostate.asapp, outboard_ea=ea, spring_gj=gj)
            ratios, growths = [], []
            for frac in (0.6, 0.7, 0.8, 0.9, 0.95):
                m = aerostate.lpv(fam, frac * vf)
                c = solve_grid(m, (0.0, 0.0), initial_grid(m, SPANS), 0.5, None, 0.0, 1e-6)
                g = frozen_growth(m, SPANS, 0.5).value
                ratios.append(math.sqrt(c.solver["gamma_min"]) / g - 1)
                growths.append(g)
            out[f"{ea:g}"] = {"lo": 100 * min(ratios), "hi": 100 * max(ratios), "g_lo": min(growths),
                              "g_hi": max(growths)}
        return out
    return _cache("quadratic-bound", {}, compute)


for _ea in ("0.33", "0.13"):
    for _k in ("lo", "hi"):
        number(f"lpv.quad.{_ea}.{_k}", fmt="{:.0f}", abs=1.0, slow=True)(lambda e=_ea, k=_k: quadratic_bound()[e][k])
number("lpv.quad.g_lo", fmt="{:.0f}", abs=1.0, slow=True)(lambda: min(v["g_lo"] for v in quadratic_bound().values()))
number("lpv.quad.g_hi", fmt="{:.0f}", abs=1.0, slow=True)(lambda: max(v["g_hi"] for v in quadratic_bound().values()))


def _symmetric_ratio() -> list[float]:
    out = []
    for V in TRUTH_SPEEDS:
        row = truth()[f"{V:g}"]
        if row.get("symmetric"):
            out.append(min(row["ext"], row["ret"]) / row["symmetric"])
    return out


number("lpv.symmetric.ratio_lo", fmt="{:.1f}", abs=0.05, slow=True)(lambda: min(_symmetric_ratio()))
number("lpv.symmetric.ratio_hi", fmt="{:.1f}", abs=0.05, slow=True)(lambda: max(_symmetric_ratio()))
number("lpv.amplitude_rate.lo", fmt="{:.2f}", abs=0.005)(lambda: 10.0 / (2 * SPANS[1]))
number("lpv.amplitude_rate.hi", fmt="{:.2f}", abs=0.005)(lambda: 10.0 / (2 * SPANS[0]))


number("lpv.solves.116.12", fmt="{:d}", slow=True)(lambda: int(grids()["116.12.5"]["solves"]))


@number("lpv.example.statement", fmt="{}", slow=True)
def _example_statement():
    from aerostate.specification import describe_maneuvers
    from aerostate.specification import ramp_acceleration

    ext = truth()["116.12"]["ext"]
    return describe_maneuvers(SPANS, (0.0, ext), ABS["decay"], ABS["amplification"],
                              ramp_acceleration(ext, ABS["ramp_time"]), ABS["ramp_time"])


@lru_cache(maxsize=None)
def _frozen_ss_abs(V: float) -> dict:
    from aerostate.envelope import frozen_limits

    return frozen_limits(aerostate.lpv(FAM, V), SPANS, ABS["decay"], 10.0)


for _V in (116.12, 117.32):
    number(f"lpv.frozenss.{_V:g}.ret", fmt="{:.2f}", rel=0.01)(lambda V=_V: _frozen_ss_abs(V)["retraction"])


@number("lpv.abs.boundary", fmt="{:.1f}", abs=0.1, slow=True)
def _abs_boundary():
    """Airspeed at which a frozen eigenvalue of the LPV model reaches Re = -0.5 1/s somewhere in the span range."""
    from scipy.optimize import brentq

    def worst(V: float) -> float:
        m = aerostate.lpv(FAM, V)
        return max(float(np.max(m.frozen_eigenvalues(L).real)) for L in np.linspace(*SPANS, 33)) + ABS["decay"]

    return _cache("abs-boundary", {"decay": ABS["decay"]}, lambda: brentq(worst, 114.0, 120.0, xtol=0.01))


# ---------------------------------------------------------------------------------------------
# converged limits (section 4): the issue-23 case, refined where the LMI binds and on uniform grids
# ---------------------------------------------------------------------------------------------

@lru_cache(maxsize=None)
def converged_100() -> dict:
    """100 m/s, decay 2.0, gamma 1055, points=5, search limit 60: the default (converged) search and
    the limits on uniform grids of P (9, 17, 33 spans, the model's interpolation unchanged)."""
    from aerostate.lmi import certify

    def uniform(m, n: int) -> float:          # bisection to 0.25 m/s on a uniform grid of n spans
        def ok(x: float) -> bool:
            return certify(m, (-x, 0.0), SPANS, 2.0, 1055.0, grid=np.linspace(*SPANS, n), check_model=False).feasible
        lo, hi = 0.0, 60.0
        if ok(hi):
            return hi
        while hi - lo > 0.25:
            lo, hi = ((lo + hi) / 2, hi) if ok((lo + hi) / 2) else (lo, (lo + hi) / 2)
        return lo

    def compute():
        m = aerostate.lpv(FAM, 100.0, points=5)
        [r] = aerostate.rate_limits(m, [100.0], spans=SPANS, decay=2.0, gamma=1055.0, search_limit=60.0,
                                    simulate=False, check_model=False)
        out = {"history": [list(h) for h in r.grid_history["retraction"]], "ret": r.retraction_limit,
               "ext": r.extension_limit, "spans": int(r.grid["retraction"].size),
               "converged": r.retraction_converged, "solves": r.solves}
        out.update({f"uniform.{n}": uniform(m, n) for n in (9, 17, 33)})
        return out
    return _cache("converged-100", {"rev": 1}, compute)


def _history_text() -> str:
    return " -> ".join(f"{lim:.1f} ({n})" for n, lim in converged_100()["history"])


number("lpv.conv.100.history", fmt="{}", slow=True)(_history_text)
number("lpv.conv.100.ret", fmt="{:.1f}", rel=0.02, slow=True)(lambda: converged_100()["ret"])
number("lpv.conv.100.spans", fmt="{:d}", slow=True)(lambda: converged_100()["spans"])
for _n in (9, 17, 33):
    number(f"lpv.conv.100.uniform.{_n}", fmt="{:.1f}", rel=0.02, slow=True)(
        lambda n=_n: converged_100()[f"uniform.{n}"])


# ---------------------------------------------------------------------------------------------
# the cost of a rate (section 4): amplification curves at 100 m/s, decay 2.0, 17 spans of P
# ---------------------------------------------------------------------------------------------

CURVE_RATES = {"extension": (0.0, 5.0, 10.0, 20.0, 60.0), "retraction": (10.0, 40.0, 60.0)}


@lru_cache(maxsize=None)
def curve_100() -> dict:
    """100 m/s, decay 2.0, 17 spans of P: certified and simulated (the larger of the transit and the bang-bang
    search; the direct search of chattering profiles is off here, as in the report: about 4 min per rate)."""
    def compute():
        m = aerostate.lpv(FAM, 100.0, points=5)
        out = {}
        for d, rates in CURVE_RATES.items():
            c = aerostate.amplification_curve(m, list(rates), d, decay=2.0, check_model=False, switching=False)
            out[d] = {"certified": c.certified.tolist(), "simulated": c.simulated.tolist()}
        return out
    return _cache("curve-100", {"rates": CURVE_RATES, "rev": 4}, compute)


def _curve_text(d: str, i: int) -> str:
    c = curve_100()[d]
    cert, sim = c["certified"][i], c["simulated"][i]
    return f"{cert:.1f} / {sim:.1f} ({cert / sim:.2f}x)"


for _d, _rates in CURVE_RATES.items():
    for _i, _r in enumerate(_rates):
        number(f"lpv.curve.100.{_d}.{_r:g}", fmt="{}", slow=True)(lambda d=_d, i=_i: _curve_text(d, i))


# ---------------------------------------------------------------------------------------------
# P(L, r) against P(L) (section 4): 100 m/s, decay 0.1, a 3-mode 1-lag model on 5 spans, P on 9 spans
# ---------------------------------------------------------------------------------------------

#: (ramp time s, box) of the comparison: the acceleration bound is (pi/2) r / ramp time.
RATE_DEP_CASES = ((0.2, (0.0, 10.0)), (0.2, (-10.0, 0.0)), (0.02, (0.0, 10.0)), (0.02, (-10.0, 0.0)))
RATE_DEP_PROVEN = (0.2, (0.0, 5.0))


@lru_cache(maxsize=None)
def rate_dependent() -> dict:
    """The smallest amplification of each box on the sampled SDP (the same grid and span samples: P(L) by the
    structured solver, P(L, r) by Clarabel with 3 rate samples), and one box proven by both."""
    def compute():
        from aerostate.envelope.curve import proven_amplification
        from aerostate.lmi.certificate import solve_grid
        from aerostate.lmi.rate_lyapunov import _solve
        from aerostate.specification import ramp_acceleration

        m = aerostate.lpv(FAM, 100.0, spans=SPANS, modes=3, lags=1, points=5)
        g = np.linspace(*SPANS, 9)
        out = {}
        for ramp, box in RATE_DEP_CASES:
            acc = ramp_acceleration(max(abs(x) for x in box), ramp)
            span_only = solve_grid(m, box, g, 0.1, None, acc, 1e-6).solver["gamma_min"]
            both = _solve(m, box, g, 0.1, None, acc, 3, 1e-6, 1.0)["value"]
            out[f"{ramp:g}.{box[0]:g}.{box[1]:g}"] = [math.sqrt(span_only), math.sqrt(both)]
        ramp, box = RATE_DEP_PROVEN
        acc = ramp_acceleration(max(abs(x) for x in box), ramp)
        c = aerostate.certify(m, rates=box, decay=0.1, gamma=None, acceleration=acc, grid=g, lyapunov="span_rate",
                              check_model=False)
        out["proven"] = [proven_amplification(m, box, SPANS, 0.1, acc, g)[0], c.amplification, int(c.grid.size),
                         int(c.rate_samples)]
        return out
    return _cache("rate-dependent", {"cases": RATE_DEP_CASES, "proven": RATE_DEP_PROVEN, "rev": 1}, compute)


def _rate_dep_text(key: str) -> str:
    span_only, both = rate_dependent()[key]
    return f"{span_only:.3f} / {both:.3f} ({100 * (1 - both / span_only):.1f} % less)"


for _ramp, _box in RATE_DEP_CASES:
    _k = f"{_ramp:g}.{_box[0]:g}.{_box[1]:g}"
    number(f"lpv.ratedep.{_k}", fmt="{}", slow=True)(lambda k=_k: _rate_dep_text(k))
number("lpv.ratedep.proven.span", fmt="{:.3f}", rel=0.01, slow=True)(lambda: rate_dependent()["proven"][0])
number("lpv.ratedep.proven.rate", fmt="{:.3f}", rel=0.01, slow=True)(lambda: rate_dependent()["proven"][1])
number("lpv.ratedep.proven.spans", fmt="{}", slow=True)(lambda: rate_dependent()["proven"][2])
number("lpv.ratedep.proven.samples", fmt="{}", slow=True)(lambda: rate_dependent()["proven"][3])


# ---------------------------------------------------------------------------------------------
# the report's rates section (section 4): amplification curves at 0.85 / 0.95 / 0.98 V_f and the
# escape rates of both report wings, computed as the report computes them (aerostate.studies.rates)
# ---------------------------------------------------------------------------------------------

RATES_FRACTIONS = (0.85, 0.95, 0.98)
RATES_RATES = (0.0, 2.5, 5.0, 10.0, 20.0, 30.0)
RATES_WINGS = ((0.33, 1.0), (0.13, 0.01))
RATES_ESCAPES = 4


@lru_cache(maxsize=None)
def rates_report() -> dict:
    """The report's rates run (its default configuration with the report's wings): records as JSON."""
    def compute():
        from aerostate.studies.rates import RatesConfig, run_rates

        cfg = RatesConfig(fractions=RATES_FRACTIONS, rates=RATES_RATES, escape_wings=RATES_WINGS,
                          escape_points=RATES_ESCAPES, spans=SPANS)
        # every curve and escape is a case of the study's own cache (aerostate.studies.runner): an
        # interrupted computation resumes there
        run = run_rates(Path(tempfile.gettempdir()) / "aerostate-docs-numbers" / "lpv-rates-cases", cfg, workers=2)
        return {"curves": list(run.curves), "escapes": list(run.escapes),
                "flutter": {f"{ea:g},{gj:g}": v for (ea, gj), v in run.flutter.items()}}
    from aerostate.studies.rates import RATES_VERSION

    return _cache("rates-report", {"f": RATES_FRACTIONS, "r": RATES_RATES, "w": RATES_WINGS, "n": RATES_ESCAPES,
                                   "rv": RATES_VERSION}, compute)


def _rates_run():
    from aerostate.studies.rates import RatesConfig, RatesRun

    r = rates_report()
    cfg = RatesConfig(fractions=RATES_FRACTIONS, rates=RATES_RATES, escape_wings=RATES_WINGS,
                      escape_points=RATES_ESCAPES, spans=SPANS)
    flutter = {tuple(float(x) for x in k.split(",")): v for k, v in r["flutter"].items()}
    return RatesRun(cfg, tuple(r["curves"]), tuple(r["escapes"]), flutter, 0, 0, 0.0)


def _rates_curve_text(f: float, d: str, rate: float) -> str:
    from aerostate.report.rate_plots import curve_pairs

    r, ce, si = curve_pairs(list(_rates_run().curves))[(f, d)]
    k = int(np.flatnonzero(r == rate)[0])
    return "nothing proven" if not np.isfinite(ce[k]) else f"{ce[k]:.1f} / {si[k]:.1f} ({ce[k] / si[k]:.2f}x)"


def _rates_goal_text(f: float) -> str:
    from aerostate.report.rates_section import goal_lines

    line = next(x for x in goal_lines(_rates_run()) if x.startswith(f"- Goal at {f:g} V_f"))
    return line.split(": ", 1)[1].replace("**", "").rstrip(".")


def _rates_escape_text(w: int, i: int, what: str) -> str:
    from aerostate.report.rates_section import escape_cells

    ea, gj = RATES_WINGS[w]
    e = [x for x in _rates_run().escapes if (x["ea"], x["gj"]) == (ea, gj)
         and x.get("direction", "retraction") == "retraction"][i]
    if what == "speed":
        return f"{e['speed']:.2f}"
    stable, cert, _, sim, _ = escape_cells(e)
    return f"{cert} / {sim}" if e["status"] == "certified" else cert


number("lpv.rates.vf", fmt="{:.2f}", rel=1e-3, slow=True)(lambda: _rates_run().flutter[(0.33, 1.0)]["lowest"])
for _f in (0.85, 0.98):                                    # the goals (rates_section.GOALS)
    number(f"lpv.rates.goal.{_f:g}", fmt="{}", slow=True)(lambda f=_f: _rates_goal_text(f))
for _f in RATES_FRACTIONS:
    for _d in ("extension", "retraction"):
        for _r in RATES_RATES:
            if _d == "retraction" and _r == 0.0:
                continue
            number(f"lpv.rates.curve.{_f:g}.{_d}.{_r:g}", fmt="{}", slow=True)(
                lambda f=_f, d=_d, r=_r: _rates_curve_text(f, d, r))
for _w in range(len(RATES_WINGS)):
    for _i in range(RATES_ESCAPES):
        for _what in ("speed", "rates"):
            number(f"lpv.rates.escape.{_w}.{_i}.{_what}", fmt="{}", slow=True)(
                lambda w=_w, i=_i, what=_what: _rates_escape_text(w, i, what))



# ---------------------------------------------------------------------------------------------
# the escape by extension: whether the report's wings have one (the section's sentence, from the same
# p-k scan as the report: fast), and the extension escape on a wing whose flutter speed rises with span
# ---------------------------------------------------------------------------------------------

@lru_cache(maxsize=None)
def _extension_text(w: int) -> str:
    from aerostate.report.rates_section import extension_lines
    from aerostate.studies.rates import RatesConfig, RatesRun, _pk_task

    cfg = RatesConfig(escape_wings=RATES_WINGS, spans=SPANS)
    wing = tuple(RATES_WINGS[w])
    run = RatesRun(cfg, (), (), {wing: _pk_task(*wing, cfg.spans, cfg.pk_spans)}, 0, 0, 0.0)
    [line] = extension_lines(run, {wing: "x"})
    return line.removeprefix("- x: ")


for _w in range(len(RATES_WINGS)):
    number(f"lpv.rates.extension.{_w}", fmt="{}")(lambda w=_w: _extension_text(w))


@number("lpv.escape.extension.statement", fmt="{}", slow=True)
def _():
    """``aerostate rate-limits --outboard-ea 0.45 --spans 3.2:3.6 --speeds 130 --escape-from 3.2
    --escape-direction extension --modes 3 --lags 1 --points 3 --tolerance 2 --escape-amplification 5
    --no-model-check`` (a few seconds)."""
    from aerostate.envelope.escape import escape_rate

    fam = partial(aerostate.asapp, outboard_ea=0.45, spring_gj=1.0)
    return escape_rate(fam, 130.0, start=3.2, direction="extension", amplification=5.0, tolerance=2.0,
                       spans=(3.2, 3.6), modes=3, lags=1, points=3, check_model=False).statement()
