"""Numbers of docs/morphing.md section 5, check 3: slow deployment and the adiabatic invariant (slow, cached)."""

from __future__ import annotations

from functools import lru_cache

import numpy as np

import aerostate
from aerostate.schedule import ramp
from aerostate.timedomain.invacuo import matrix_family, simulate_structure

from . import number
from ._cache import disk_cached
from .morphing import family_of, uniform


# --- slow: slow deployment, the adiabatic invariant (docs/morphing.md 5, check 3) ------------------

def _adiabatic(elements: int, start: float, end: float, step: float) -> dict:
    """Uniform cantilever, first bending mode, L 1.0 <-> 1.5 at 0.002 m/s, Magnus 4 (as tests/test_morphing.py)."""
    import scipy.linalg

    sec = uniform(elements)
    fam = matrix_family(family_of(sec), (1.0, 1.5), points=41)
    q0 = 0.01 * aerostate.modes(family_of(sec)(start), count=1).shapes[:, 0]
    res = simulate_structure(fam, ramp(start, end, 0.002), q0, method="magnus4", step=step)
    h = res.tip_plunge
    raw = [i for i in range(1, h.size - 1) if h[i] > h[i - 1] and h[i] >= h[i + 1]]
    pk = np.array([i for i in raw if h[i] > 0.5 * np.abs(h).max()])
    raw_exp = float(np.polyfit(np.log(res.span[pk]), np.log(h[pk]), 1)[0])  # sampled peaks, not refined
    y0, y1, y2 = h[pk - 1], h[pk], h[pk + 1]
    shift = 0.5 * (y0 - y2) / (y0 - 2 * y1 + y2)
    amplitude = y1 - 0.25 * (y0 - y2) * shift
    span = np.interp(res.t[pk] + shift * (res.t[1] - res.t[0]), res.t, res.span)
    exponent = float(np.polyfit(np.log(span), np.log(amplitude), 1)[0])

    def omega_mode(L):
        m = fam(L)
        w2, phi = scipy.linalg.eigh(m.stiffness, m.mass, subset_by_index=[0, 0])
        return float(np.sqrt(w2[0])), phi[:, 0], m.mass

    def mean_action(window):
        J = np.empty(window.size)
        for k, i in enumerate(window):
            w, phi, M = omega_mode(res.span[i])
            a, adot = phi @ M @ res.q[:, i], phi @ M @ res.qdot[:, i]
            J[k] = 0.5 * (adot**2 + w**2 * a**2) / w
        t = res.t[window]
        return float(np.trapezoid(J, t) / (t[-1] - t[0]))

    w_start, w_end = omega_mode(start)[0], omega_mode(end)[0]
    first = np.flatnonzero(res.t <= 4 * 2 * np.pi / w_start)
    last = np.flatnonzero(res.t >= res.t[-1] - 4 * 2 * np.pi / w_end)
    w0, w1 = (float(aerostate.modes(family_of(sec)(L), count=1).frequencies[0]) for L in (start, end))
    return {"status": str(res.status), "exponent": exponent, "raw_exponent": raw_exp, "peaks": int(len(raw)),
            "action": mean_action(last) / mean_action(first) - 1,
            "energy_action": float((res.energy[-1] / w1) / (res.energy[0] / w0) - 1),
            "energy_L2": float((res.energy[-1] * end**2) / (res.energy[0] * start**2) - 1)}


def _adiabatic_all() -> dict:
    out = {}
    for n, h in ((4, 0.02), (4, 0.01), (8, 0.01)):
        for start, end in ((1.0, 1.5), (1.5, 1.0)):
            out[f"{n}/{h}/{start}"] = _adiabatic(n, start, end, h)
    sec = uniform(4)
    fam = matrix_family(family_of(sec), (1.0, 1.5), points=41)
    q0 = 0.01 * aerostate.modes(family_of(sec)(1.0), count=1).shapes[:, 0]
    out["guard_0.04"] = str(simulate_structure(fam, ramp(1.0, 1.5, 0.002), q0, method="magnus4", step=0.04).status)
    return out


@lru_cache(maxsize=1)
def adiabatic() -> dict:
    return disk_cached("adiabatic", _adiabatic_all, __file__)


_ad = lambda key, field: (lambda: adiabatic()[key][field])  # noqa: E731
number("morph.ad_exponent", fmt="{:.4f}", slow=True)(_ad("4/0.02/1.0", "exponent"))
number("morph.ad_raw_exponent", fmt="{:.4f}", slow=True)(_ad("4/0.02/1.0", "raw_exponent"))
number("morph.ad_peaks", fmt="{:d}", slow=True)(_ad("4/0.02/1.0", "peaks"))
number("morph.ad_energy_action", fmt="{:.3f}", abs=5e-4, slow=True)(
    lambda: 100 * adiabatic()["4/0.02/1.0"]["energy_action"])
number("morph.ad_energy_action_back", fmt="{:.4f}", abs=5e-5, slow=True)(
    lambda: 100 * adiabatic()["4/0.02/1.5"]["energy_action"])
number("morph.ad_energy_L2", fmt="{:.3f}", abs=5e-4, slow=True)(lambda: 100 * adiabatic()["4/0.02/1.0"]["energy_L2"])
number("morph.ad_guard", fmt="{}", slow=True)(lambda: adiabatic()["guard_0.04"])
for _k, (_n, _h) in enumerate(((4, 0.02), (4, 0.01), (8, 0.01))):
    number(f"morph.ad_conv_ext{_k}", fmt="{:.5f}", slow=True)(_ad(f"{_n}/{_h}/1.0", "exponent"))
    number(f"morph.ad_conv_ret{_k}", fmt="{:.5f}", slow=True)(_ad(f"{_n}/{_h}/1.5", "exponent"))
number("morph.ad_action_max", fmt="{:.0e}", slow=True)(
    lambda: max(abs(r["action"]) for k, r in adiabatic().items() if isinstance(r, dict)))
