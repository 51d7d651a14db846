"""Numbers of README.md."""

import aerostate

from . import number


@number("readme.goland_divergence_speed", fmt="{:.2f}", rel=1e-5)
def _goland_divergence():
    return aerostate.divergence(aerostate.goland()).divergence_speed
