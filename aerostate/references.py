"""Published and closed-form reference values used by the validation report.

Every number here comes from outside this code (docs/model.md section 8 and the papers
cited); the report prints them beside what aerostate computes.
"""

from __future__ import annotations

import math

__all__ = ["GOLAND", "PATIL_HALE", "strip_divergence_speed"]


def strip_divergence_speed(GJ: float, span: float, chord: float, elastic_axis: float, density: float) -> float:
    """Closed-form strip-theory divergence speed of a uniform cantilever (m/s).

    ``q_D = (pi/2)^2 GJ / (L^2 c d 2 pi)`` with ``d = x_ea - c/4`` (docs/model.md section 8).
    """
    d = (elastic_axis - 0.25) * chord
    q = (math.pi / 2) ** 2 * GJ / (span**2 * chord * d * 2 * math.pi)
    return math.sqrt(2 * q / density)


GOLAND = {
    "modes": (48.15, 95.70, 243.7, 347.6),  # rad/s, exact transfer-matrix solution
    "flutter_speed": 136.98,  # m/s, exact continuous solution with Theodorsen
    "flutter_frequency": 70.03,  # rad/s
    "paper_flutter_speed": 137.4,  # reference paper Table 2
    "paper_flutter_frequency": 69.36,
    "fe_convergence": {8: 137.31, 16: 137.07, 32: 137.00, 64: 136.99},  # public FE study, m/s
    "divergence_speed": strip_divergence_speed(9.87e5, 6.096, 1.8288, 0.33, 1.225),  # 252.3 m/s
}

PATIL_HALE = {
    # Patil, Hodges & Cesnik, J. Aircraft 38(1) 2001, linear results (Peters finite-state inflow)
    "flutter_speed": 32.21,
    "flutter_frequency": 22.61,
    "divergence_speed": 37.29,
    "closed_form_divergence_speed": strip_divergence_speed(1.0e4, 16.0, 1.0, 0.5, 0.0889),
    # uncoupled closed forms (EA = CG): bending 1.8751^2 sqrt(EI/(m L^4)), torsion (pi/2) sqrt(GJ/(I L^2))
    "bending_1": 1.8751**2 * math.sqrt(2.0e4 / (0.75 * 16.0**4)),
    "torsion_1": math.pi / 2 * math.sqrt(1.0e4 / (0.1 * 16.0**2)),
}
