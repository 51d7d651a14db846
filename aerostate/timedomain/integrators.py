"""Integrators for the linear time-varying equations ``y' = A(t) y`` of a morphing wing.

What enters: a function ``A(t)`` (any of the time-domain systems: in vacuo, with
aerodynamics, the LPV model along a schedule) and an initial state or matrix. What leaves:
the solution on a fixed step (:func:`magnus4`), used by the maneuver simulations.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..errors import InvalidParameterError

__all__ = ["MAGNUS_COMMUTATOR_LIMIT", "MagnusSolution", "magnus4"]


@dataclass
class MagnusSolution:
    """Result of :func:`magnus4`, shaped like ``solve_ivp``'s (``t``, ``y``, ``nfev``, ``status``, ``message``)."""

    t: NDArray
    y: NDArray
    nfev: int
    status: int = 0
    message: str = "magnus4: reached the end of the interval"
    max_commutator: float = 0.0


#: Largest accepted norm of the commutator correction of one Magnus step (see :func:`magnus4`).
MAGNUS_COMMUTATOR_LIMIT = 0.05


def magnus4(system: Callable[[float], NDArray], y0: NDArray, T: float, step: float | None) -> MagnusSolution:
    """Fourth-order Magnus integrator (two Gauss points, one commutator) for ``y' = A(t) y``.

    Exact when ``A`` is constant, so a step far longer than the period of the stiff,
    unexcited high modes is fine *while A changes slowly*. The truncation error grows
    with the commutator term ``C = (sqrt(3)/12) h^2 [A2, A1]``. The largest relative size of
    its effect on the actual state, ``|C y| / |y|``, is returned; a run where it exceeded
    ``MAGNUS_COMMUTATOR_LIMIT`` reports status 1 (step too large for how fast the
    matrices change). This is a coarse guard against gross failure (measured: runs below
    the limit were within 0.3 % of DOP853, runs above it off by 3 % to 100 %), not an
    error estimate: confirm a result with a second step size.
    """
    from scipy.linalg import expm

    if step is None or not (step > 0):
        raise InvalidParameterError("step", step, "magnus4 needs a fixed step > 0 (s)", "simulate")
    nsteps = max(1, int(np.ceil(T / step)))
    h = T / nsteps
    c1, c2 = 0.5 - np.sqrt(3) / 6, 0.5 + np.sqrt(3) / 6
    ts = np.linspace(0.0, T, nsteps + 1)
    ys = np.empty((y0.size, nsteps + 1))
    ys[:, 0] = y0
    y = y0.copy()
    worst = 0.0
    for k in range(nsteps):
        t = ts[k]
        A1, A2 = system(t + c1 * h), system(t + c2 * h)
        comm = (np.sqrt(3) / 12) * h * h * (A2 @ A1 - A1 @ A2)
        worst = max(worst, float(np.linalg.norm(comm @ y) / max(np.linalg.norm(y), 1e-300)))
        y = expm(0.5 * h * (A1 + A2) + comm) @ y
        ys[:, k + 1] = y
    if worst > MAGNUS_COMMUTATOR_LIMIT:
        return MagnusSolution(ts, ys, 2 * nsteps, 1, f"magnus4: step {h:.3g} s too large for the rate of change "
                               f"of the matrices (commutator correction {worst:.3g} > {MAGNUS_COMMUTATOR_LIMIT}); "
                               "reduce the step", worst)
    return MagnusSolution(ts, ys, 2 * nsteps, max_commutator=worst)
