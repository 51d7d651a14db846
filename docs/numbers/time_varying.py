"""Numbers of docs/time-varying.md.

Fast generators: the first-order adiabatic slopes of the reference case (one family, no simulation).
Slow ones run simulations or read the default time-domain study, which they run themselves (two
workers, cached and resumable) into a folder under the system temp dir.
"""

from __future__ import annotations

import functools
import json
import tempfile
from functools import partial
from pathlib import Path

import numpy as np

import aerostate

from . import number

TMP = Path(tempfile.gettempdir()) / "aerostate-docs-time-varying"
NORMS = ("action", "energy", "tip_twist", "tip_plunge", "root_bending_moment")
#: (tag, outboard EA, spring GJ) of the six default cases
CASES = (("gj1_ea13", 0.13, 0.01), ("gj1_ea33", 0.33, 0.01), ("gj10_ea13", 0.13, 0.1), ("gj10_ea33", 0.33, 0.1),
         ("gj100_ea13", 0.13, 1.0), ("gj100_ea33", 0.33, 1.0))
SPAN = 6.111


# ----------------------------------------------------------------------------------------------
# shared computations (cached for the process)
# ----------------------------------------------------------------------------------------------

@functools.lru_cache(maxsize=None)
def _family(ea: float, gj: float, terms: tuple[str, ...] = ()):
    """The study's family of a case (its span range, 16 grid spans, 8 vectors), p-k and reference shape."""
    from aerostate.studies.timedomain import TimeDomainConfig
    from aerostate.timedomain import aero_family, flutter_reference

    cfg = TimeDomainConfig()
    fam_f = partial(aerostate.asapp, outboard_ea=ea, spring_gj=gj)
    fam = aero_family(fam_f, cfg.family_range(SPAN), modes=cfg.modes, points=cfg.points)
    pk = aerostate.flutter(fam_f(SPAN))
    ref = flutter_reference(fam, SPAN, 1.01 * pk.flutter_speed)
    return fam.with_aero_terms(*terms) if terms else fam, pk, ref


@functools.lru_cache(maxsize=None)
def _slopes(ea: float = 0.33, gj: float = 1.0, terms: tuple[str, ...] = ()):
    fam, pk, ref = _family(ea, gj)
    fam = fam.with_aero_terms(*terms) if terms else fam
    return aerostate.adiabatic_slopes(fam, SPAN, reference=ref, around=pk.flutter_speed)


@functools.lru_cache(maxsize=None)
def _study() -> list[dict]:
    from aerostate.studies.timedomain import TimeDomainConfig, run_time_domain

    return run_time_domain(TMP / "study", TimeDomainConfig(), workers=2, progress=False).rows


def _rows(measure: str, ea: float, gj: float, **match) -> list[dict]:
    return [r for r in _study() if r["measure"] == measure and r["outboard_ea"] == ea and r["spring_gj"] == gj
            and all(r.get(k) == v for k, v in match.items())]


def _one(measure: str, ea: float, gj: float, key: str, **match):
    [row] = _rows(measure, ea, gj, **match)
    return row[key]


@functools.lru_cache(maxsize=None)
def _effect() -> dict:
    from aerostate.studies.timedomain import rate_effect

    return {(e["outboard_ea"], e["spring_gj"]): e for e in rate_effect(_study())}


@functools.lru_cache(maxsize=None)
def _round_trip_fit() -> dict:
    from aerostate.studies.timedomain import round_trip_fit

    return round_trip_fit(_study())


@functools.lru_cache(maxsize=None)
def _six_cycle() -> dict:
    """Local boundaries of the reference case in the issue's protocol: 6-cycle windows at -0.5 / 0 / +0.5 m/s."""
    from aerostate.threads import blas_threads
    from aerostate.timedomain import norm_boundaries, norm_growth, window_schedule

    fam, pk, ref = _family(0.33, 1.0)
    T = 6 * 2 * np.pi / pk.flutter_frequency
    out = {}
    with blas_threads(1):
        for r in (-0.5, 0.0, 0.5):
            sched = window_schedule(SPAN, r, T)
            nb = norm_boundaries(lambda V: norm_growth(fam, V, sched, ref, step=2e-3, frozen_points=21),
                                 lambda g: g.growth_rate, dict.fromkeys(NORMS, pk.flutter_speed), pk.flutter_speed)
            out[r] = nb.speeds
    return out


@functools.lru_cache(maxsize=None)
def _window_effect() -> dict:
    """The adiabatic action slope of the reference case averaged over 6- and 12-cycle windows at +-0.2 and +-0.5."""
    from aerostate.timedomain import adiabatic_profile

    fam, pk, ref = _family(0.33, 1.0)
    v0 = pk.flutter_speed
    prof = adiabatic_profile(fam, ref, np.linspace(0.97, 1.03, 9) * v0, anchor=SPAN, reference_speed=1.01 * v0)
    out = {}
    for cycles in (6, 12):
        T = cycles * 2 * np.pi / pk.flutter_frequency
        for r in (0.2, 0.5):
            out[(cycles, r)] = (prof.local_boundary(SPAN, r, "action", T) - prof.local_boundary(SPAN, -r, "action", T)) / (2 * r)
    return out


@functools.lru_cache(maxsize=None)
def _sweep() -> list[dict]:
    """Floquet boundaries of the reference case: triangle waves of three span excursions at four peak rates."""
    path = TMP / "floquet_sweep.json"
    if path.exists():
        return json.loads(path.read_text())
    from aerostate.studies.timedomain import TimeDomainConfig
    from aerostate.studies.timedomain.cases import _family_and_profile
    from aerostate.studies.timedomain.periodic import floquet_rows

    cfg = TimeDomainConfig(floquet_rates=(1.0, 2.0, 5.0, 10.0), floquet_amplitudes=(1.0, 0.25, 0.05),
                           floquet_sine_rates=())
    fam, pk, _ = _family(0.33, 1.0)
    fam_f = partial(aerostate.asapp, outboard_ea=0.33, spring_gj=1.0, elements=cfg.elements)
    fam, ref, prof = _family_and_profile(fam_f, SPAN, pk.flutter_speed, cfg)
    ctx = {"cfg": cfg, "fam": fam, "ref": ref, "profile": prof, "span": SPAN, "base": {},
           "pk": {0.0: {"flutter_speed": pk.flutter_speed, "flutter_frequency": pk.flutter_frequency}}}
    rows = floquet_rows(ctx)
    TMP.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(rows))
    return rows


def _wave(rate: float, amplitude: float, key: str):
    [row] = [r for r in _sweep() if r["rate"] == rate and r["amplitude"] == amplitude]
    return row[key]


@functools.lru_cache(maxsize=None)
def _energy(terms: tuple[str, ...]) -> tuple[float, float]:
    """Relative residual of the energy balance with the terms, and with the default force formula on the same run."""
    from aerostate.schedule import ramp
    from aerostate.timedomain import aero_family, energy_balance, simulate

    fam = aero_family(partial(aerostate.asapp, outboard_ea=0.33, spring_gj=1.0), (6.096, 7.62), points=49)
    f = fam.with_aero_terms(*terms)
    sched = ramp(6.5, 6.8, 10.0, smoothing=0.01)
    y0 = np.zeros(2 * f.size + 4 * f.size + 4)
    y0[f.size + 1] = 1e-3
    sim = simulate(f, 120.0, sched, rtol=1e-10, atol=1e-14, t_eval=np.linspace(0.0, sched.duration, 2001), initial=y0)
    return energy_balance(f, sim, 120.0).relative_residual, energy_balance(fam, sim, 120.0).relative_residual


@functools.lru_cache(maxsize=None)
def _counts() -> dict:
    """Right-hand-side evaluations and steps of the 2 s maneuver (6.096 -> 7.62 m at 10 m/s, held), DOP853 and Magnus."""
    from aerostate.schedule import ramp
    from aerostate.threads import blas_threads
    from aerostate.timedomain import aero_family, simulate

    fam = aero_family(partial(aerostate.asapp, outboard_ea=0.33, spring_gj=1.0), (6.096, 7.62))
    sched = ramp(6.096, 7.62, 10.0)
    with blas_threads(1):
        dop = simulate(fam, 120.0, sched, t_end=2.0)
        mag = simulate(fam, 120.0, sched, t_end=2.0, method="magnus4", step=5e-4)
    return {"dop_rhs": dop.stats["rhs_calls"], "dop_steps": dop.t.size - 1, "mag_rhs": mag.stats["rhs_calls"],
            "mag_steps": mag.t.size - 1}


# ----------------------------------------------------------------------------------------------
# fast: the first-order (adiabatic) slopes of the reference case, no simulation
# ----------------------------------------------------------------------------------------------

for _k in NORMS:
    number(f"tv.wkb.{_k}", fmt="{:+.3f}", abs=2e-3)(lambda k=_k: _slopes().slopes[k])
number("tv.wkb.frozen", fmt="{:+.3f}", abs=2e-3)(lambda: _slopes().frozen_slope)
number("tv.wkb.speed", fmt="{:.2f}", abs=0.01)(lambda: _slopes().speed)
number("tv.pk.speed", fmt="{:.2f}", abs=0.01)(lambda: _family(0.33, 1.0)[1].flutter_speed)

# ----------------------------------------------------------------------------------------------
# slow: simulations and the study
# ----------------------------------------------------------------------------------------------

for _k in NORMS:
    number(f"tv.six.{_k}.minus", fmt="{:.2f}", abs=0.01, slow=True)(lambda k=_k: _six_cycle()[-0.5][k])
    number(f"tv.six.{_k}.plus", fmt="{:.2f}", abs=0.01, slow=True)(lambda k=_k: _six_cycle()[0.5][k])
    number(f"tv.six.{_k}.slope", fmt="{:+.3f}", abs=3e-3, slow=True)(
        lambda k=_k: _six_cycle()[0.5][k] - _six_cycle()[-0.5][k])
number("tv.six.zero", fmt="{:.2f}", abs=0.01, slow=True)(lambda: _six_cycle()[0.0]["action"])
for (_c, _r) in ((6, 0.2), (6, 0.5), (12, 0.2), (12, 0.5)):
    number(f"tv.window.{_c}.{_r:g}", fmt="{:+.3f}", abs=2e-3, slow=True)(lambda c=_c, r=_r: _window_effect()[(c, r)])

for _tag, _ea, _gj in CASES:
    for _k in NORMS:
        number(f"tv.local.{_tag}.{_k}.td", fmt="{:+.3f}", abs=3e-3, slow=True)(
            lambda ea=_ea, gj=_gj, k=_k: _effect()[(ea, gj)]["local"][k]["td"])
        number(f"tv.local.{_tag}.{_k}.wkb", fmt="{:+.3f}", abs=3e-3, slow=True)(
            lambda ea=_ea, gj=_gj, k=_k: _effect()[(ea, gj)]["local"][k]["adiabatic"])
    number(f"tv.local.{_tag}.pk", fmt="{:+.3f}", abs=3e-3, slow=True)(
        lambda ea=_ea, gj=_gj: _effect()[(ea, gj)]["local_pk"])
    number(f"tv.local.{_tag}.v0", fmt="{:.2f}", abs=0.01, slow=True)(
        lambda ea=_ea, gj=_gj: _one("local", ea, gj, "td_boundary", rate=0.0, norm="action"))
    number(f"tv.local.{_tag}.pk0", fmt="{:.2f}", abs=0.01, slow=True)(
        lambda ea=_ea, gj=_gj: _one("local", ea, gj, "pk_flutter_speed", rate=0.0, norm="action"))
    for _name, _key in (("V0", "V0"), ("b", "linear"), ("c", "curvature"), ("first", "adiabatic")):
        number(f"tv.rt.{_tag}.{_name}", fmt="{:.3f}" if _name in ("V0", "first") else "{:+.4f}",
               abs=2e-3 if _name in ("V0", "first") else 2e-4, slow=True)(
            lambda ea=_ea, gj=_gj, key=_key: _round_trip_fit()[(SPAN, gj, ea)][key])
    for _m, _r, _name in (("floquet", 2.0, "tri2"), ("floquet", 5.0, "tri5"), ("floquet_sine", 2.0, "sine2")):
        number(f"tv.fl.{_tag}.{_name}", fmt="{:.2f}", abs=0.01, slow=True)(
            lambda m=_m, r=_r, ea=_ea, gj=_gj: _one(m, ea, gj, "td_boundary", rate=r))
        number(f"tv.fl.{_tag}.{_name}.slow", fmt="{:.2f}", abs=0.01, slow=True)(
            lambda m=_m, r=_r, ea=_ea, gj=_gj: _one(m, ea, gj, "adiabatic_boundary", rate=r))

for _tag, _ea, _gj in (CASES[0], CASES[5]):
    for _k in NORMS:
        for _r in (1.0, -1.0, 10.0, -10.0):
            if (_tag, _k, _r) == ("gj1_ea13", "root_bending_moment", -10.0):
                continue
            number(f"tv.man.{_tag}.{_k}.{'p' if _r > 0 else 'm'}{abs(_r):g}", fmt="{:.2f}", abs=0.02, slow=True)(
                lambda ea=_ea, gj=_gj, k=_k, r=_r: _one("maneuver", ea, gj, "td_boundary", rate=r, norm=k))
    for _r in (1.0, -1.0, 10.0, -10.0):
        number(f"tv.man.{_tag}.frozen.{'p' if _r > 0 else 'm'}{abs(_r):g}", fmt="{:.2f}", abs=0.02, slow=True)(
            lambda ea=_ea, gj=_gj, r=_r: _one("maneuver", ea, gj, "frozen_boundary", rate=r, norm="action"))
    number(f"tv.man.{_tag}.pk_short", fmt="{:.2f}", abs=0.01, slow=True)(
        lambda ea=_ea, gj=_gj: _one("maneuver", ea, gj, "pk_start_span_speed", rate=1.0, norm="action"))
    number(f"tv.man.{_tag}.pk_long", fmt="{:.2f}", abs=0.01, slow=True)(
        lambda ea=_ea, gj=_gj: _one("maneuver", ea, gj, "pk_end_span_speed", rate=1.0, norm="action"))

number("tv.man.gj1_ea13.root_bending_moment.m10.status", fmt="{}", slow=True)(
    lambda: _one("maneuver", 0.13, 0.01, "status", rate=-10.0, norm="root_bending_moment"))
number("tv.man.inside", fmt="{:d}", slow=True)(lambda: sum(
    1 for r in _study() if r["measure"] == "maneuver" and r["td_boundary"] is not None
    and min(r["pk_start_span_speed"], r["pk_end_span_speed"]) <= r["td_boundary"]
    <= max(r["pk_start_span_speed"], r["pk_end_span_speed"])))
number("tv.man.count", fmt="{:d}", slow=True)(lambda: sum(
    1 for r in _study() if r["measure"] == "maneuver" and r["td_boundary"] is not None))

for _a in (1.0, 0.25, 0.05):
    for _r in (1.0, 2.0, 5.0, 10.0):
        _t = f"{_a:g}.{_r:g}"
        number(f"tv.sweep.{_t}", fmt="{:.2f}", abs=0.01, slow=True)(lambda r=_r, a=_a: _wave(r, a, "td_boundary"))
        number(f"tv.sweep.{_t}.slow", fmt="{:.2f}", abs=0.01, slow=True)(
            lambda r=_r, a=_a: _wave(r, a, "adiabatic_boundary"))
        number(f"tv.sweep.{_t}.cycles", fmt="{:.2f}", abs=0.01, slow=True)(lambda r=_r, a=_a: _wave(r, a, "cycles"))
for _a, _r in ((0.05, 2.0), (0.05, 5.0), (0.05, 10.0), (0.25, 10.0)):
    number(f"tv.sweep.{_a:g}.{_r:g}.fast", fmt="{:.2f}", abs=0.01, slow=True)(
        lambda r=_r, a=_a: _wave(r, a, "averaged_boundary"))

for _tag, _ea, _gj in (("gj100_ea33", 0.33, 1.0), ("gj1_ea33", 0.33, 0.01), ("gj1_ea13", 0.13, 0.01),
                       ("gj100_ea13", 0.13, 1.0)):
    number(f"tv.terms.{_tag}.conv", fmt="{:+.3f}", abs=1e-3, slow=True)(
        lambda ea=_ea, gj=_gj: _slopes(ea, gj, ("convected_lags",)).frozen_slope - _slopes(ea, gj).frozen_slope)
    number(f"tv.terms.{_tag}.eam", fmt="{:+.3f}", abs=1e-3, slow=True)(
        lambda ea=_ea, gj=_gj: _slopes(ea, gj, ("eulerian_apparent_mass",)).slopes["action"]
        - _slopes(ea, gj).slopes["action"])
    number(f"tv.terms.{_tag}.both", fmt="{:+.3f}", abs=1e-3, slow=True)(
        lambda ea=_ea, gj=_gj: _slopes(ea, gj, ("convected_lags", "eulerian_apparent_mass")).slopes["action"]
        - _slopes(ea, gj).slopes["action"])
for _name, _terms in (("conv", ("convected_lags",)), ("eam", ("eulerian_apparent_mass",)),
                      ("both", ("convected_lags", "eulerian_apparent_mass"))):
    number(f"tv.energy.{_name}", fmt="{:.1e}", rel=1.0, slow=True)(lambda t=_terms: _energy(t)[0])
    number(f"tv.energy.{_name}.default", fmt="{:.1e}", rel=0.5, slow=True)(lambda t=_terms: _energy(t)[1])

number("tv.count.dop_rhs", fmt="{:,d}", rel=0.01, slow=True)(lambda: _counts()["dop_rhs"])
number("tv.count.dop_steps", fmt="{:,d}", rel=0.01, slow=True)(lambda: _counts()["dop_steps"])
number("tv.count.mag_rhs", fmt="{:,d}", slow=True)(lambda: _counts()["mag_rhs"])
number("tv.count.mag_steps", fmt="{:,d}", slow=True)(lambda: _counts()["mag_steps"])


@functools.lru_cache(maxsize=None)
def _grid(points: int) -> float:
    """Adiabatic action slope of the reference case on a family of ``points`` grid spans."""
    from aerostate.timedomain import aero_family, flutter_reference

    fam_f = partial(aerostate.asapp, outboard_ea=0.33, spring_gj=1.0)
    fam = aero_family(fam_f, (5.80545, 7.62), points=points)
    pk = _family(0.33, 1.0)[1]
    ref = flutter_reference(fam, SPAN, 1.01 * pk.flutter_speed)
    return aerostate.adiabatic_slopes(fam, SPAN, reference=ref, around=pk.flutter_speed).slopes["action"]


@functools.lru_cache(maxsize=None)
def _fluctuation() -> float:
    """The cycle-mean (m(rho)) part of the energy slope of the reference case (m/s per m/s)."""
    from aerostate.timedomain import adiabatic_point

    s = _slopes()
    fam, _, ref = _family(0.33, 1.0)
    p = adiabatic_point(fam, fam.system(s.speed, 1.225), SPAN, ref)
    return -p.fluctuation_terms["energy"] / s.sigma_speed


@functools.lru_cache(maxsize=None)
def _conv_modes(modes: int) -> float:
    """Change of the frozen slope by the convected lags, GJ 1 %, EA 0.33c, on a basis of ``modes`` vectors."""
    from aerostate.timedomain import aero_family, flutter_reference

    fam_f = partial(aerostate.asapp, outboard_ea=0.33, spring_gj=0.01)
    fam = aero_family(fam_f, (5.80545, 7.62), modes=modes, points=16)
    pk = _family(0.33, 0.01)[1]
    ref = flutter_reference(fam, SPAN, 1.01 * pk.flutter_speed)
    a = aerostate.adiabatic_slopes(fam, SPAN, reference=ref, around=pk.flutter_speed)
    b = aerostate.adiabatic_slopes(fam.with_aero_terms("convected_lags"), SPAN, reference=ref, around=pk.flutter_speed)
    return b.frozen_slope - a.frozen_slope


number("tv.stiff", fmt="{:.1f}", abs=0.05)(lambda: _family(0.33, 1.0)[0].basis.frequencies[-1] / 1e3)
number("tv.wkb.fluct", fmt="{:+.3f}", abs=1e-3)(_fluctuation)
for _p in (13, 16, 49):
    number(f"tv.grid.{_p}", fmt="{:+.4f}", abs=2e-4, slow=True)(lambda p=_p: _grid(p))
for _m in (8, 12, 16):
    number(f"tv.terms.modes.{_m}", fmt="{:+.3f}", abs=1e-3, slow=True)(lambda m=_m: _conv_modes(m))
number("tv.window.gj1_ea33.omega", fmt="{:.0f}", abs=0.5, slow=True)(
    lambda: _one("local", 0.33, 0.01, "frequency", rate=0.0, norm="action"))
number("tv.window.gj1_ea33.frac", fmt="{:.2f}", abs=0.005, slow=True)(
    lambda: 100 * 0.25 * _one("local", 0.33, 0.01, "window", rate=0.0, norm="action") / SPAN)
