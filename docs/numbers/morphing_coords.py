"""Numbers of docs/morphing.md section 6.1: the frozen-time ASAPP flutter speed in nodal and shape coordinates."""

from __future__ import annotations

from functools import lru_cache

import aerostate
from aerostate.model import build_model
from aerostate.stability.pk import pk_flutter

from . import number
from ._cache import pct

RHO = 1.225


@lru_cache(maxsize=None)
def _effect(slope_reference: float | None, rate: float) -> float:
    """Frozen-time change (%) of the flutter speed at ``rate``, ASAPP 6.111 m, EA 0.33c, spring 1 %."""
    wing = aerostate.asapp(6.111, 0.33, 0.01)
    model = build_model(wing, slope_reference=slope_reference)
    base = pk_flutter(model, RHO)
    return pct(pk_flutter(model.at_rate(rate), RHO, flutter_mode=base.flutter_mode).flutter_speed,
               base.flutter_speed)


def _difference() -> float:
    """Largest difference (percentage points) between nodal and shape coordinates at -10 and +10 m/s."""
    L_ref = aerostate.asapp(6.111).sections[0].length
    return max(abs(_effect(None, r) - _effect(L_ref, r)) for r in (-10.0, 10.0))


number("morph.coord_asapp_pp", fmt="{:.3f}", abs=5e-4)(_difference)
