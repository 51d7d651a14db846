"""Whether a density leaves aerodynamic forces that double precision can resolve beside the structure's.

The aerodynamic damping of a mode is of the order of ``1/mu`` of its frequency, with the mass
ratio ``mu = m / (pi rho b^2)`` (mass per span over the mass of air in the circle of the chord).
When ``1/mu`` falls to the round-off of the eigenvalues (about 1e-13 of the frequencies for the
wings here), the sign of every modal damping is noise: at ``density = 1e-15`` Goland "fluttered"
at 10.4 m/s and at ``1e-30`` four modes were listed unstable from the first speed. Such a density
is physically allowed but numerically meaningless, so the flutter search refuses it and says why.
"""

from __future__ import annotations

import math

from ..errors import InvalidParameterError
from ..wing import Wing

__all__ = ["MAX_MASS_RATIO", "mass_ratio", "resolvable_density"]

#: Largest mass ratio searched for flutter: the aerodynamic damping is then 1e-9 of the frequencies,
#: four orders of magnitude above the eigenvalues' round-off (measured on Goland: at 1e-12 kg/m^3,
#: mu = 1.4e13, the damping was still -2.1e-13 1/s against a round-off of about 4e-14 1/s).
MAX_MASS_RATIO = 1.0e9


def mass_ratio(wing: Wing, density: float) -> float:
    """The smallest section mass ratio ``m / (pi rho b^2)`` of a wing at ``density`` (kg/m^3)."""
    return min(s.mass / (math.pi * density * (0.5 * s.chord) ** 2) for s in wing.sections)


def resolvable_density(wing: Wing, density: float, where: str = "flutter") -> float:
    """``density``, or :class:`~aerostate.errors.InvalidParameterError` when its mass ratio exceeds :data:`MAX_MASS_RATIO`."""
    mu = mass_ratio(wing, density)
    if mu > MAX_MASS_RATIO:
        floor = density * mu / MAX_MASS_RATIO
        raise InvalidParameterError("density", density, f"the wing's mass ratio m/(pi rho b^2) is then {mu:.3g}, "
                                    f"above {MAX_MASS_RATIO:.0e}: its aerodynamic damping is below the round-off of "
                                    f"the eigenvalues; give a density >= {floor:.3g} kg/m^3 for this wing", where)
    return density
