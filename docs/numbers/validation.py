"""Numbers of docs/validation.md (fixed-span wings: Goland, the Patil HALE wing).

References (exact solutions, the paper, Patil et al., closed forms) are not generated: they come
from ``aerostate.references`` and docs/model.md section 8; the relative errors against them are.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

import aerostate
from aerostate.model import build_model
from aerostate.references import GOLAND, PATIL_HALE

from . import number
from ._cache import pct

FE_COUNTS = (8, 16, 32, 64)
BASIS_SIZES = (4, 6, 8, 12)


@lru_cache(maxsize=None)
def goland_flutter(elements: int = 20, modes: int | None = 8):
    wing = aerostate.goland(elements=elements)
    return aerostate.flutter(wing) if modes == 8 else aerostate.flutter(build_model(wing, modes=modes))


@lru_cache(maxsize=None)
def goland_divergence(elements: int = 20) -> float:
    return aerostate.divergence(aerostate.goland(elements=elements)).divergence_speed


@lru_cache(maxsize=None)
def goland_modes() -> tuple[float, ...]:
    return tuple(float(w) for w in aerostate.modes(aerostate.goland(elements=20), count=4).frequencies)


@lru_cache(maxsize=None)
def hale_flutter():
    return aerostate.flutter(aerostate.patil_hale())


@lru_cache(maxsize=None)
def hale_modes():
    m = aerostate.modes(aerostate.patil_hale(), count=6)
    return m


def fe_order() -> float:
    v = [goland_flutter(n).flutter_speed for n in FE_COUNTS]
    d = np.abs(np.diff(v))
    return float(np.mean(np.log2(d[:-1] / d[1:])))


def richardson() -> float:
    v32, v64 = goland_flutter(32).flutter_speed, goland_flutter(64).flutter_speed
    return v64 - (v32 - v64) / 3.0


# --- Goland modes --------------------------------------------------------------------------------
for _i in range(4):
    number(f"val.goland_mode{_i + 1}", fmt="{:.3f}")(lambda i=_i: goland_modes()[i])
    number(f"val.goland_mode{_i + 1}_err", fmt="{:+.3f}", abs=5e-4)(
        lambda i=_i: pct(goland_modes()[i], GOLAND["modes"][i]))

# --- Goland flutter and divergence (20 elements, 8 modes) ---------------------------------------
number("val.goland_vf", fmt="{:.3f}")(lambda: goland_flutter().flutter_speed)
number("val.goland_wf", fmt="{:.3f}")(lambda: goland_flutter().flutter_frequency)
number("val.goland_vf_err_exact", fmt="{:+.3f}", abs=5e-4)(
    lambda: pct(goland_flutter().flutter_speed, GOLAND["flutter_speed"]))
number("val.goland_wf_err_exact", fmt="{:+.3f}", abs=5e-4)(
    lambda: pct(goland_flutter().flutter_frequency, GOLAND["flutter_frequency"]))
number("val.goland_vf_err_paper", fmt="{:+.3f}", abs=5e-4)(
    lambda: pct(goland_flutter().flutter_speed, GOLAND["paper_flutter_speed"]))
number("val.goland_wf_err_paper", fmt="{:+.3f}", abs=5e-4)(
    lambda: pct(goland_flutter().flutter_frequency, GOLAND["paper_flutter_frequency"]))
number("val.goland_vd", fmt="{:.3f}")(lambda: goland_divergence())
number("val.goland_vd_err", fmt="{:+.3f}", abs=5e-4)(lambda: pct(goland_divergence(), GOLAND["divergence_speed"]))

# --- FE convergence ------------------------------------------------------------------------------
for _n in FE_COUNTS:
    number(f"val.fe{_n}_vf", fmt="{:.3f}")(lambda n=_n: goland_flutter(n).flutter_speed)
    number(f"val.fe{_n}_diff", fmt="{:+.3f}", abs=5e-4)(
        lambda n=_n: pct(goland_flutter(n).flutter_speed, GOLAND["fe_convergence"][n]))
    number(f"val.fe{_n}_vd", fmt="{:.3f}")(lambda n=_n: goland_divergence(n))
number("val.fe_order", fmt="{:.2f}", abs=0.01)(fe_order)
number("val.fe_limit", fmt="{:.2f}")(richardson)
number("val.fe_limit_below_exact", fmt="{:.2f}", abs=0.005)(lambda: -pct(richardson(), GOLAND["flutter_speed"]))

# --- modal basis ---------------------------------------------------------------------------------
# the full-order p-k (60 DOF, 8 tracked modes) takes a few seconds: slow
for _m in BASIS_SIZES:
    number(f"val.basis{_m}_err", fmt="{:+.4f}", abs=5e-5, slow=True)(
        lambda m=_m: pct(goland_flutter(20, m).flutter_speed, goland_flutter(20, None).flutter_speed))
number("val.full_vf", fmt="{:.4f}", slow=True)(lambda: goland_flutter(20, None).flutter_speed)
number("val.full_wf", fmt="{:.4f}", slow=True)(lambda: goland_flutter(20, None).flutter_frequency)
number("val.full_dof", fmt="{:d}")(lambda: int(aerostate.structure.mesh(aerostate.goland()).n_dof))

# --- HALE ----------------------------------------------------------------------------------------
number("val.hale_b1", fmt="{:.4f}")(lambda: float(hale_modes().frequencies[0]))
number("val.hale_b1_err", fmt="{:+.3f}", abs=5e-4)(
    lambda: pct(float(hale_modes().frequencies[0]), PATIL_HALE["bending_1"]))


def _hale_torsion() -> float:
    m = hale_modes()
    return float(next(w for w, lab in zip(m.frequencies, m.labels) if "torsion" in lab))


def _hale_bending(k: int) -> float:
    m = hale_modes()
    return float([w for w, lab in zip(m.frequencies, m.labels) if "bending" in lab][k])


number("val.hale_t1", fmt="{:.3f}")(_hale_torsion)
number("val.hale_t1_err", fmt="{:+.3f}", abs=5e-4)(lambda: pct(_hale_torsion(), PATIL_HALE["torsion_1"]))
number("val.hale_b1_short", fmt="{:.2f}")(lambda: _hale_bending(0))
number("val.hale_b2", fmt="{:.2f}")(lambda: _hale_bending(1))
number("val.hale_b3", fmt="{:.2f}")(lambda: _hale_bending(2))
number("val.hale_t1_short", fmt="{:.2f}")(_hale_torsion)
number("val.hale_vf", fmt="{:.3f}")(lambda: hale_flutter().flutter_speed)
number("val.hale_wf", fmt="{:.3f}")(lambda: hale_flutter().flutter_frequency)
number("val.hale_vf_err", fmt="{:+.2f}", abs=5e-3)(lambda: pct(hale_flutter().flutter_speed, PATIL_HALE["flutter_speed"]))
number("val.hale_wf_err", fmt="{:+.2f}", abs=5e-3)(
    lambda: pct(hale_flutter().flutter_frequency, PATIL_HALE["flutter_frequency"]))


def _hale_vd() -> float:
    return aerostate.divergence(aerostate.patil_hale()).divergence_speed


number("val.hale_vd", fmt="{:.3f}")(_hale_vd)
number("val.hale_vd_short", fmt="{:.1f}")(_hale_vd)
number("val.hale_vd_err_closed", fmt="{:+.3f}", abs=5e-4)(
    lambda: pct(_hale_vd(), PATIL_HALE["closed_form_divergence_speed"]))
number("val.hale_vd_err_patil", fmt="{:+.2f}", abs=5e-3)(lambda: pct(_hale_vd(), PATIL_HALE["divergence_speed"]))


def _hale_overdamped() -> float:
    """First speed of the report's V-g run (steps <= 0.5 % of 340 m/s) at which the first bending pair is real."""
    from aerostate.stability.result import PKOptions

    r = aerostate.flutter(aerostate.patil_hale(), continue_past=0.3, options=PKOptions(max_step_fraction=0.005))
    return min(v for j, v, kind in r.root_transitions if j == 0 and kind == "complex->real")


number("val.hale_overdamped", fmt="{:.1f}", abs=0.05)(_hale_overdamped)
number("val.hale_lost_modes", fmt="{:d}")(lambda: len(hale_flutter().lost_modes))

# --- p-k cost counts (deterministic; timings are not generated) --------------------------------
number("val.pk_speed_steps", fmt="{:d}")(lambda: int(goland_flutter().stats["speed_steps"]))
number("val.pk_eig_calls", fmt="{:d}")(lambda: int(goland_flutter().stats["eig_calls"]))
