"""Numbers of docs/morphing.md section 5.3: aerostate's FE model against the independent Rayleigh-Ritz
discretisation of ``tests/rayleigh_ritz.py`` (the measurement helpers of ``tests/test_rayleigh_ritz.py``
are reused, so the docs and the tests measure the same thing). All slow: cached under the temp dir."""

from __future__ import annotations

import importlib.util
import sys
from functools import lru_cache

import numpy as np

from . import number
from ._cache import ROOT, disk_cached


def _helpers():
    name = "aerostate_docs_test_rayleigh_ritz"
    if name not in sys.modules:
        spec = importlib.util.spec_from_file_location(name, ROOT / "tests" / "test_rayleigh_ritz.py")
        mod = importlib.util.module_from_spec(spec)
        sys.modules[name] = mod
        spec.loader.exec_module(mod)
    return sys.modules[name]


def _measure() -> dict:
    t = _helpers()
    out = {}
    # rate 0: Ritz against closed forms (uncoupled), FE against Ritz (coupled)
    worst = 0.0
    for L in (1.0, 1.3):
        s = t.section(1, L, t.UNCOUPLED)
        beta = t.cantilever_betas(2)
        exact = np.sort(np.concatenate([beta**2 * np.sqrt(s.EI / (s.mass * L**4)),
                                        np.array([1, 3]) * np.pi / 2 * np.sqrt(s.GJ / (s.pitch_inertia * L**2))]))
        worst = max(worst, float(np.abs(t.ritz(t.UNCOUPLED, 8).eigenvalues(L, 0.0, 4).imag / exact - 1).max()))
    out["rr_closed"] = worst
    ref = t.ritz(t.COUPLED, 8).eigenvalues(1.0, 0.0, 4).imag
    f = {n: t.fe_eigs(n, 1.0, 0.0, t.COUPLED).imag for n in (8, 16, 32, 64)}
    for n in f:
        out[f"fe_static_{n}"] = float(np.abs(f[n] / ref - 1).max())
    out["fe_static_rich"] = float(np.abs((4 * f[64] - f[32]) / 3 / ref - 1).max())
    # frozen time with rate, both cases, L = 1 and 1.3, v = +-0.1
    rr_re, xi_re, im64 = 0.0, 0.0, 0.0
    raw = {8: 0.0, 16: 0.0, 32: 0.0}
    for cg in (t.COUPLED, t.UNCOUPLED):
        for L, v in t.RATE_CASES:
            r = t.ritz(cg, 8).eigenvalues(L, v, 4)
            rr_re = max(rr_re, float(np.abs(r.real / (-v / (2 * L)) - 1).max()))
            for n in raw:
                raw[n] = max(raw[n], float(np.abs(t.fe_eigs(n, L, v, cg).real / r.real - 1).max()))
                xi_re = max(xi_re, float(np.abs(t.fe_eigs(n, L, v, cg, fixed_xi=True).real / r.real - 1).max()))
            im64 = max(im64, float(np.abs(t.fe_eigs(64, L, v, cg).imag / r.imag - 1).max()))
    out.update(rr_re=rr_re, xi_re=xi_re, im64=im64, **{f"fe_re_{n}": raw[n] for n in raw})
    cg = t.COUPLED
    shift_rr = t.ritz(cg, 8).eigenvalues(1.0, 0.1, 4).imag - t.ritz(cg, 8).eigenvalues(1.0, 0.0, 4).imag
    shift_fe = t.fe_eigs(64, 1.0, 0.1, cg, fixed_xi=True).imag - t.fe_eigs(64, 1.0, 0.0, cg).imag
    out["shift"] = float(np.abs(shift_fe / shift_rr - 1).max())
    # time histories (coupled, 1.0 <-> 1.3 m at 0.1 m/s)
    for tag, (L0, L1, v) in (("ext", (1.0, 1.3, 0.1)), ("ret", (1.3, 1.0, -0.1))):
        sol = t.run_ritz(L0, L1, v)
        fe = {n: t.run_fe(n, L0, L1, v) for n in (4, 8)}
        for n in (4, 8):
            out[f"{tag}_plunge_{n}"] = t._rel_max(fe[n][1], sol.tip_plunge)
            out[f"{tag}_twist_{n}"] = t._rel_max(fe[n][2], sol.tip_twist)
        out[f"{tag}_rich"] = t._rel_max((4 * fe[8][2] - fe[4][2]) / 3, sol.tip_twist)
        out[f"{tag}_energy_8"] = float(np.abs(fe[8][3] / fe[8][3][0] - sol.energy / sol.energy[0]).max())
        out[f"{tag}_energy_ratio"] = float(sol.energy[-1] / sol.energy[0])
        fine = t.run_ritz(L0, L1, v, K=8)
        out[f"{tag}_rr_flux"] = float(np.abs((fine.energy - fine.energy[0]) - fine.flux_integral()).max()
                                      / fine.energy[0])
    sol = t.run_ritz(1.0, 1.3, 0.1, K=8)
    _, hp, tw, _ = t.run_fe(16, 1.0, 1.3, 0.1, method="DOP853")
    out["ext_plunge_16"], out["ext_twist_16"] = t._rel_max(hp, sol.tip_plunge), t._rel_max(tw, sol.tip_twist)
    # exact identity on the cubic subspace: largest relative residual of the six identities
    out["identity"] = _identity(t)
    return out


def _identity(t) -> float:
    import aerostate
    from aerostate.model import rate_matrices

    worst = 0.0
    for cg in (t.COUPLED, t.UNCOUPLED):
        for elements, length in ((1, 1.0), (3, 1.3), (5, 0.7)):
            rm = rate_matrices(aerostate.Wing(sections=(t.section(elements, length, cg),)))
            beam = t.ritz(cg, 2)
            keep = np.ix_([0, 1, 2], [0, 1, 2])
            mats = {k: beam.matrices(length, 1.0)[k] for k in ("M", "H", "R", "K")}
            M0 = mats["M"][keep] / length
            H0, R0L, Krr = mats["H"][keep], mats["R"][keep], mats["K"][keep]
            xi = np.arange(1, elements + 1) / elements
            T0, T1 = np.zeros((3 * elements, 3)), np.zeros((3 * elements, 3))
            T0[0::3, 0], T1[1::3, 0] = xi**2 / 2, xi
            T0[0::3, 1], T1[1::3, 1] = xi**3 / 3 - xi**2 / 2, xi**2 - xi
            T0[2::3, 2] = xi
            T, TL, TLL = T0 + T1 / length, -T1 / length**2, 2 * T1 / length**3
            M, H1, R2, Ks, dM = rm.mass, rm.coupling, rm.coupling_quadratic, rm.stiffness, rm.mass_rate
            dH1 = rm.stiffness_rate2 + rm.coupling_quadratic
            pairs = [(T.T @ M @ T, length * M0), (T.T @ Ks @ T, Krr), (T.T @ M @ TL + T.T @ H1 @ T, H0),
                     (TL.T @ M @ TL + TL.T @ H1 @ T + T.T @ H1.T @ TL + T.T @ R2 @ T, R0L),
                     (TL.T @ M @ T + T.T @ M @ TL + T.T @ dM @ T, M0),
                     (T.T @ dH1 @ T, -(TL.T @ M @ TL + T.T @ dM @ TL + T.T @ M @ TLL + TL.T @ H1 @ T
                                        + T.T @ H1 @ TL))]
            for a, b in pairs:
                worst = max(worst, float(np.abs(a - b).max() / np.abs(b).max()))
    return worst


@lru_cache(maxsize=1)
def ritz_numbers() -> dict:
    return disk_cached("rayleigh-ritz", _measure, __file__)


def _n(key, fmt, scale=1.0, rel=0.05):
    number(f"morph.{key}" if key.startswith("rr_") else f"morph.rr_{key}", fmt=fmt, rel=rel, slow=True)(lambda: scale * ritz_numbers()[key])


_n("rr_closed", "{:.0e}", rel=0.5)
for _k in (8, 16, 32, 64):
    _n(f"fe_static_{_k}", "{:.2e}", rel=0.02)
_n("fe_static_rich", "{:.1e}", rel=0.1)
_n("rr_re", "{:.2e}", rel=0.05)
for _k in (8, 16, 32):
    _n(f"fe_re_{_k}", "{:.2f}", scale=100.0, rel=0.02)
_n("xi_re", "{:.1e}", rel=0.05)
_n("im64", "{:.1e}", rel=0.05)
_n("shift", "{:.2f}", scale=100.0, rel=0.05)
for _k in (4, 8):
    _n(f"ext_twist_{_k}", "{:.3g}", scale=100.0, rel=0.02)
    _n(f"ext_plunge_{_k}", "{:.1e}", rel=0.05)
_n("ext_twist_16", "{:.2f}", scale=100.0, rel=0.02)
_n("ext_plunge_16", "{:.1e}", rel=0.05)
_n("ext_rich", "{:.1e}", rel=0.05)
_n("ext_energy_8", "{:.1e}", rel=0.05)
_n("ret_energy_8", "{:.1e}", rel=0.05)
_n("ext_energy_ratio", "{:.3f}", rel=1e-3)
_n("ret_energy_ratio", "{:.3f}", rel=1e-3)
# round-off level: stated as a bound
number("morph.rr_identity", fmt="{}", slow=True)(
    lambda: "1e-13" if ritz_numbers()["identity"] < 1e-13 else f"{ritz_numbers()['identity']:.0e} (above round-off)")
number("morph.rr_flux", fmt="{:.0e}", rel=0.5, slow=True)(
    lambda: max(ritz_numbers()["ext_rr_flux"], ritz_numbers()["ret_rr_flux"]))
