"""The H-infinity norm of a stable LTI system ``(A, B, C, D)`` (Hamiltonian bisection).

What enters: state-space matrices. What leaves: the peak gain over frequency (``inf`` when
``A`` is not stable).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["hinf_norm"]


def hinf_norm(A: NDArray, B: NDArray, C: NDArray, D: NDArray | None = None, rtol: float = 1e-6) -> float:
    """H-infinity norm of a stable ``(A, B, C, D)``: bisection on the Hamiltonian's imaginary eigenvalues.

    ``inf`` when ``A`` has an eigenvalue with ``Re >= 0``. (Boyd, Balakrishnan & Kabamba 1989: ``g``
    exceeds the norm iff the Hamiltonian of ``g`` has no eigenvalue on the imaginary axis.)

    Examples
    --------
    >>> round(hinf_norm(np.array([[-1.0]]), np.array([[1.0]]), np.array([[2.0]])), 4)   # 2/(s+1): peak 2 at 0
    2.0
    """
    A, B, C = (np.atleast_2d(np.asarray(x, dtype=float)) for x in (A, B, C))
    D = np.zeros((C.shape[0], B.shape[1])) if D is None else np.atleast_2d(np.asarray(D, dtype=float))
    if np.max(np.linalg.eigvals(A).real) >= 0:
        return float("inf")
    # a lower bound from a frequency sweep, an upper bound by doubling
    poles = np.linalg.eigvals(A)
    ws = np.unique(np.concatenate([[0.0], np.abs(poles.imag), np.geomspace(1e-3, 10 * np.abs(poles).max(), 200)]))
    n = A.shape[0]

    def sigma(wf: float) -> float:
        return float(np.linalg.svd(C @ np.linalg.solve(1j * wf * np.eye(n) - A, B) + D, compute_uv=False)[0])

    lo = max(sigma(wf) for wf in ws)
    dmax = np.linalg.svd(D, compute_uv=False)[0] if D.size else 0.0
    lo = max(lo, dmax)

    def crosses(g: float) -> bool:
        R = g * g * np.eye(D.shape[1]) - D.T @ D
        Ri = np.linalg.inv(R)
        H = np.block([[A + B @ Ri @ D.T @ C, B @ Ri @ B.T],
                      [-C.T @ (np.eye(C.shape[0]) + D @ Ri @ D.T) @ C, -(A + B @ Ri @ D.T @ C).T]])
        ev = np.linalg.eigvals(H)
        return bool(np.any(np.abs(ev.real) <= 1e-8 * max(1.0, np.abs(ev).max())))

    hi = 2.0 * lo if lo > 0 else 1.0
    while crosses(hi):
        hi *= 2.0
    lo = max(lo, dmax * (1 + 1e-12))
    while hi - lo > rtol * hi:
        mid = 0.5 * (lo + hi)
        if crosses(mid):
            lo = mid
        else:
            hi = mid
    return float(hi)
