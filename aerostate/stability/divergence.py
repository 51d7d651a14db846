"""Static divergence (docs/model.md section 5).

``K q = q_dyn A_0 q`` with ``A_0`` the quasi-steady (``k -> 0``) aerodynamic stiffness
per dynamic pressure; the divergence dynamic pressure is the smallest positive real
eigenvalue ``q_dyn`` and ``V_D = sqrt(2 q_dyn / rho)``. A wing may have none (e.g. a
section pitching about an axis ahead of its aerodynamic centre): that is a status,
not an error.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from ..checks import density as check_density
from ..model import AeroelasticModel

__all__ = ["DivergenceResult", "divergence_of_model"]


@dataclass(frozen=True)
class DivergenceResult:
    """Static divergence of a wing.

    Attributes
    ----------
    status : str
        ``"divergence"`` or ``"no_divergence"``.
    message : str
    dynamic_pressure : float or None
        Divergence dynamic pressure (Pa); independent of density.
    divergence_speed : float or None
        ``sqrt(2 q / rho)`` (m/s).
    density : float
    shape : ndarray or None
        Divergence mode on the FE DOF.
    """

    status: str
    message: str
    dynamic_pressure: float | None
    divergence_speed: float | None
    density: float
    shape: np.ndarray | None = None

    def to_dict(self) -> dict:
        return {"status": self.status, "message": self.message, "dynamic_pressure": self.dynamic_pressure,
                "divergence_speed": self.divergence_speed, "density": self.density}


def divergence_of_model(model: AeroelasticModel, density: float) -> DivergenceResult:
    """Divergence of an assembled model (full order recommended: it is cheap)."""
    density = check_density(density, "density", "divergence")
    # strip theory's quasi-steady stiffness, or the steady (VLM) limit of a tabulated Q(k) (docs/dlm.md)
    A0 = model.aero.quasi_steady_stiffness if model.gaf is None else model.gaf.steady
    # K q = q A0 q  <=>  A0 q = (1/q) K q ; K is positive definite
    mu, vec = scipy.linalg.eig(A0, model.stiffness)
    mu = np.asarray(mu)
    ok = np.isfinite(mu) & (np.abs(mu.imag) <= 1e-8 * np.abs(mu)) & (mu.real > 0)
    scale = np.max(np.abs(mu[np.isfinite(mu)]), initial=0.0)
    ok &= mu.real > 1e-12 * max(scale, 1e-300)
    if not ok.any():
        return DivergenceResult("no_divergence", "no positive real divergence dynamic pressure: the wing does "
                                "not diverge statically", None, None, density)
    j = np.argmax(np.where(ok, mu.real, -np.inf))
    q = 1.0 / mu[j].real
    V = float(np.sqrt(2 * q / density))
    return DivergenceResult("divergence", f"static divergence at {V:.5g} m/s (q = {q:.5g} Pa)", float(q), V,
                            density, model.to_dof(np.real(vec[:, j])))
