"""Numbers of docs/statespace.md (rational approximation, realisation, fixed basis, flutter by eigenvalues)."""

from __future__ import annotations

from functools import lru_cache, partial

import numpy as np

import aerostate
from aerostate.aero.rfa import fit, fit_theodorsen
from aerostate.lti import modal_basis, model_on_basis
from aerostate.model import build_model

from . import number
from ._cache import disk_cached, pct

LAG_COUNTS = (1, 2, 3, 4, 6, 8)

# --- Theodorsen fit table ------------------------------------------------------------------------
for _n in LAG_COUNTS:
    number(f"ss.fit{_n}_err", fmt="{:.1e}", rel=0.02)(lambda n=_n: fit_theodorsen(n).max_error)
    if _n != 8:
        number(f"ss.fit{_n}_model_err", fmt="{:.1e}", rel=0.02)(lambda n=_n: fit_theodorsen(n, rule="model").max_error)
_ROOT_FMT = {1: ("{:.3f}",), 2: ("{:.3f}", "{:.3f}"), 3: ("{:.3f}", "{:.3f}", "{:.3f}"),
             4: ("{:.4f}", "{:.3f}", "{:.3f}", "{:.3f}")}
for _n, _fmts in _ROOT_FMT.items():
    for _j, _f in enumerate(_fmts):
        number(f"ss.fit{_n}_root{_j + 1}", fmt=_f, rel=1e-3)(lambda n=_n, j=_j: float(fit_theodorsen(n).lags[j]))
for _n in (6, 8):
    number(f"ss.fit{_n}_root_first", fmt="{:.4f}", rel=1e-3)(lambda n=_n: float(fit_theodorsen(n).lags[0]))
    number(f"ss.fit{_n}_root_last", fmt="{:.3f}", rel=1e-3)(lambda n=_n: float(fit_theodorsen(n).lags[-1]))


@lru_cache(maxsize=None)
def _asapp_fit():
    return fit(build_model(aerostate.asapp(6.858), modes=6), "roger", lags=4, rate_over_speed=0.1)


number("ss.gaf_overall", fmt="{:.1e}", rel=0.02)(lambda: _asapp_fit().error)
number("ss.gaf_worst", fmt="{:.1e}", rel=0.02)(lambda: float(_asapp_fit().entry_error.max()))


# --- minimum-state -------------------------------------------------------------------------------

@lru_cache(maxsize=None)
def _ms_goland_error() -> float:
    return fit(build_model(aerostate.goland()), "minimum-state").error


number("ss.ms_gaf_goland", fmt="{:.1f}", abs=0.05)(lambda: 100 * _ms_goland_error())


def _pk_and_ss(wing, rate=0.0, **kw):
    m0 = build_model(wing)
    j = aerostate.flutter(m0).flutter_mode
    m = m0.at_rate(rate) if rate else m0
    a = aerostate.flutter(m, flutter_mode=j)
    b = aerostate.flutter(m, method="ss", flutter_mode=j, **kw)
    return a, b


MS_CASES = (("goland", 0.0), ("asapp-6.111-0.13-0.01", 10.0), ("asapp-7.605-0.33-0.01", -10.0))


def _wing(name: str):
    if name == "goland":
        return aerostate.goland()
    if name == "hale":
        return aerostate.patil_hale()
    _, span, ea, gj = name.split("-")
    return aerostate.asapp(float(span), float(ea), float(gj))


def _ms() -> dict:
    out = {}
    for name, rate in MS_CASES:
        pk, ms = _pk_and_ss(_wing(name), rate, rfa="minimum-state")
        out[f"{name}/{rate}"] = pct(ms.flutter_speed, pk.flutter_speed)
    wing = aerostate.asapp(6.111, 0.13, 0.01)
    out["roger_lag_states"] = sum(s.startswith("lag") for s in aerostate.statespace(wing, 90.0).state_labels)
    out["ms_states"] = sum(s.startswith("aero") for s in
                           aerostate.statespace(wing, 90.0, rfa="minimum-state").state_labels)
    return out


@lru_cache(maxsize=1)
def minimum_state() -> dict:
    return disk_cached("minimum-state", _ms, __file__)


for _k, (_name, _rate) in enumerate(MS_CASES):
    number(f"ss.ms_flutter{_k}", fmt="{:.2f}", abs=5e-3, slow=True)(
        lambda name=_name, rate=_rate: abs(minimum_state()[f"{name}/{rate}"]))
number("ss.ms_states", fmt="{:d}", slow=True)(lambda: int(minimum_state()["ms_states"]))
number("ss.roger_lag_states", fmt="{:d}", slow=True)(lambda: int(minimum_state()["roger_lag_states"]))


# --- one basis for a family of spans (section 3) -------------------------------------------------

def _basis() -> dict:
    fam = partial(aerostate.asapp, outboard_ea=0.33, spring_gj=0.1)
    single = modal_basis(fam(6.858), 8)
    multi = modal_basis(fam(6.858), 8, family=fam, spans=(6.111, 6.858, 7.605))
    out = {}
    for span in (6.111, 6.858, 7.605):
        wing = fam(span)
        exact = aerostate.modes(wing, 4).frequencies
        out[f"{span}/own"] = aerostate.flutter(wing).flutter_speed
        for tag, basis in (("single", single), ("multi", multi)):
            m = model_on_basis(wing, basis)
            f = np.sqrt(np.sort(np.linalg.eigvals(np.linalg.solve(m.mass, m.stiffness)).real))[:4]
            out[f"{span}/{tag}/freq"] = float(np.abs(f / exact - 1).max())
            r = aerostate.flutter(m, method="ss")
            out[f"{span}/{tag}/vf"] = r.flutter_speed
    return out


@lru_cache(maxsize=1)
def basis_table() -> dict:
    return disk_cached("basis-table", _basis, __file__)


for _s in (6.111, 6.858, 7.605):
    _t = int(1000 * _s)
    # in percent where the one-span basis fails; at its own span the error is round-off: a bound
    number(f"ss.basis_{_t}_single_freq", fmt="{}", slow=True)(
        lambda s=_s: (f"{100 * basis_table()[f'{s}/single/freq']:.2g}" if basis_table()[f"{s}/single/freq"] > 1e-3
                      else "< 1e-7" if basis_table()[f"{s}/single/freq"] < 1e-7 else "round-off exceeded"))
    number(f"ss.basis_{_t}_single_vf", fmt="{:.2f}", slow=True)(lambda s=_s: basis_table()[f"{s}/single/vf"])
    number(f"ss.basis_{_t}_multi_freq", fmt="{:.1e}", rel=0.05, slow=True)(lambda s=_s: basis_table()[f"{s}/multi/freq"])
    number(f"ss.basis_{_t}_multi_vf", fmt="{:.3f}", slow=True)(lambda s=_s: basis_table()[f"{s}/multi/vf"])
    number(f"ss.basis_{_t}_own", fmt="{:.3f}", slow=True)(lambda s=_s: basis_table()[f"{s}/own"])


# --- flutter from the state-space eigenvalues (section 4) ----------------------------------------

SS_CASES = (("goland", 0.0), ("asapp-6.111-0.13-0.01", 0.0), ("asapp-6.111-0.13-0.01", 10.0),
            ("asapp-6.111-0.33-1.0", -10.0), ("asapp-6.858-0.23-0.1", 5.0), ("asapp-7.605-0.33-0.01", -10.0),
            ("hale", 0.0))


def _ss_table() -> dict:
    out = {}
    for name, rate in SS_CASES:
        wing = _wing(name)
        pk, ss = _pk_and_ss(wing, rate)
        row = {"pk": pk.flutter_speed, "ss": ss.flutter_speed, "dv": pct(ss.flutter_speed, pk.flutter_speed),
               "dw": pct(ss.flutter_frequency, pk.flutter_frequency)}
        for n in (1, 2, 6):
            row[f"lag{n}"] = pct(_pk_and_ss(wing, rate, lags=n)[1].flutter_speed, pk.flutter_speed)
        out[f"{name}/{rate}"] = row
    return out


@lru_cache(maxsize=1)
def ss_table() -> dict:
    return disk_cached("ss-table", _ss_table, __file__)


for _k, (_name, _rate) in enumerate(SS_CASES):
    _key = f"{_name}/{_rate}"
    number(f"ss.t{_k}_pk", fmt="{:.3f}", slow=True)(lambda key=_key: ss_table()[key]["pk"])
    number(f"ss.t{_k}_ss", fmt="{:.3f}", slow=True)(lambda key=_key: ss_table()[key]["ss"])
    for _f in ("dv", "dw", "lag1", "lag2", "lag6"):
        number(f"ss.t{_k}_{_f}", fmt="{:+.3f}", abs=5e-4, slow=True)(lambda key=_key, f=_f: ss_table()[key][f])
number("ss.t_worst_dv", fmt="{:.2f}", abs=5e-3, slow=True)(lambda: max(abs(r["dv"]) for r in ss_table().values()))
number("ss.t_worst_dw", fmt="{:.2f}", abs=5e-3, slow=True)(lambda: max(abs(r["dw"]) for r in ss_table().values()))


# --- the LQR example (section 6) -----------------------------------------------------------------

def _lqr() -> dict:
    import contextlib
    import importlib.util
    import io

    from ._cache import ROOT

    spec = importlib.util.spec_from_file_location("flutter_suppression_lqr", ROOT / "examples" /
                                                  "flutter_suppression_lqr.py")
    ex = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(ex)
    with contextlib.redirect_stdout(io.StringIO()):
        res = ex.main(quick=False)
    wing = aerostate.asapp(6.096, outboard_ea=0.33, spring_gj=1.0)
    basis = modal_basis(wing, 6)
    res["open_max_real"] = float(np.linalg.eigvals(aerostate.statespace(wing, 150.0, basis=basis).A).real.max())
    res["pk"] = aerostate.flutter(wing).flutter_speed
    for k in ("flutter_mode_open", "flutter_mode_closed"):      # complex: keep the parts (JSON cache)
        z = complex(res.pop(k))
        res[k + "_real"], res[k + "_imag"] = z.real, z.imag
    return res


@lru_cache(maxsize=1)
def lqr() -> dict:
    return disk_cached("lqr", _lqr, __file__)


number("ss.lqr_open", fmt="{:.1f}", slow=True)(lambda: lqr()["open"])
number("ss.lqr_pk", fmt="{:.1f}", slow=True)(lambda: lqr()["pk"])
number("ss.lqr_closed", fmt="{}", slow=True)(lambda: "stable" if lqr()["closed"] is None else f"{lqr()['closed']:.1f}")
number("ss.lqr_cl_real", fmt="{:+.2f}", slow=True)(lambda: lqr()["closed_max_real"])
number("ss.lqr_ol_real", fmt="{:+.2f}", slow=True)(lambda: lqr()["open_max_real"])
number("ss.lqr_cl_flutter", fmt="{:+.2f}", slow=True)(lambda: lqr()["flutter_mode_closed_real"])
number("ss.lqr_mac", fmt="{:.2f}", slow=True)(lambda: lqr()["flutter_mode_mac"])
number("ss.lqr_twist_cl", fmt="{:.1e}", rel=0.05, slow=True)(lambda: lqr()["twist_end_closed"])
number("ss.lqr_twist_ol", fmt="{:.0f}", rel=0.05, slow=True)(lambda: lqr()["twist_end_open"])
number("ss.lqr_torque", fmt="{:.1f}", rel=0.02, slow=True)(lambda: lqr()["peak_torque"] / 1e3)


def _monotone() -> str:
    ok = all(abs(r["lag1"]) > abs(r["lag2"]) > abs(r["dv"]) > abs(r["lag6"]) for r in ss_table().values())
    return "yes" if ok else "no"


number("ss.t_monotone", fmt="{}", slow=True)(_monotone)


# --- counts quoted beside the timings of section 7 (deterministic; the timings are not generated) --

@lru_cache(maxsize=1)
def _goland_ss():
    from aerostate.stability.ss import ss_flutter

    wing = aerostate.goland()
    return aerostate.statespace(wing, 120.0).nstates, ss_flutter(build_model(wing), wing.density).stats["eig_calls"]


number("ss.goland_states", fmt="{:d}")(lambda: int(_goland_ss()[0]))
number("ss.goland_ss_eig_calls", fmt="{:d}")(lambda: int(_goland_ss()[1]))
