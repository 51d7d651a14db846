"""Numbers of README.md (its validation table repeats values of docs/validation.md, docs/morphing.md and
docs/statespace.md; the generators here reuse theirs)."""

import aerostate

from . import morphing, morphing_adiabatic, number, statespace, validation
from ._cache import pct


@number("readme.goland_divergence_speed", fmt="{:.2f}", rel=1e-5)
def _goland_divergence():
    return aerostate.divergence(aerostate.goland()).divergence_speed


for _i, _f in enumerate(("{:.3f}", "{:.3f}", "{:.2f}", "{:.2f}")):
    number(f"readme.goland_mode{_i + 1}", fmt=_f)(lambda i=_i: validation.goland_modes()[i])
number("readme.goland_vf", fmt="{:.3f}")(lambda: validation.goland_flutter().flutter_speed)
number("readme.goland_wf", fmt="{:.3f}")(lambda: validation.goland_flutter().flutter_frequency)
for _n in validation.FE_COUNTS:
    number(f"readme.fe{_n}", fmt="{:.3f}")(lambda n=_n: validation.goland_flutter(n).flutter_speed)
number("readme.fe_order", fmt="{:.2f}", abs=0.01)(validation.fe_order)
number("readme.basis8_err", fmt="{:+.4f}", abs=5e-5, slow=True)(
    lambda: pct(validation.goland_flutter(20, 8).flutter_speed, validation.goland_flutter(20, None).flutter_speed))
number("readme.hale_vf", fmt="{:.2f}")(lambda: validation.hale_flutter().flutter_speed)
number("readme.hale_wf", fmt="{:.2f}")(lambda: validation.hale_flutter().flutter_frequency)
number("readme.hale_vd", fmt="{:.2f}")(validation._hale_vd)
for _gj, _ea in ((0.01, 0.33), (0.01, 0.13), (1.0, 0.33), (1.0, 0.13)):
    number(f"readme.asapp_gj{int(100 * _gj)}_ea{int(100 * _ea)}", fmt="{:.2f}")(
        lambda gj=_gj, ea=_ea: morphing.asapp_flutter(6.111, ea, gj).flutter_speed)
number("readme.energy4", fmt="{:.3f}", abs=5e-4)(lambda: 100 * morphing.energy_run(4, 1.0, 1.2, 0.2, 0)[1])
number("readme.energy8", fmt="{:.3f}", abs=5e-4, slow=True)(lambda: 100 * morphing.energy_run(8, 1.0, 1.2, 0.2, 0)[1])
number("readme.ad_exponent", fmt="{:.4f}", slow=True)(lambda: morphing_adiabatic.adiabatic()["4/0.02/1.0"]["exponent"])


def _ad_spread() -> float:
    """Largest deviation of the amplitude exponent from 1/2 over the six converged runs."""
    return max(abs(r["exponent"] - 0.5) for r in morphing_adiabatic.adiabatic().values() if isinstance(r, dict))


number("readme.ad_spread", fmt="{:.0e}", rel=0.25, slow=True)(_ad_spread)
number("readme.ad_energy_action", fmt="{:.3f}", abs=5e-4, slow=True)(
    lambda: 100 * morphing_adiabatic.adiabatic()["4/0.02/1.0"]["energy_action"])
number("readme.ad_action", fmt="{:.0e}", slow=True)(
    lambda: max(abs(r["action"]) for r in morphing_adiabatic.adiabatic().values() if isinstance(r, dict)))
number("readme.ss_dv", fmt="{:.2f}", abs=5e-3, slow=True)(
    lambda: max(abs(r["dv"]) for r in statespace.ss_table().values()))
number("readme.ss_dw", fmt="{:.2f}", abs=5e-3, slow=True)(
    lambda: max(abs(r["dw"]) for r in statespace.ss_table().values()))
