"""Integrators for the linear time-varying equations ``y' = A(t) y`` of a morphing wing.

What enters: a function ``A(t)`` (any of the time-domain systems: in vacuo, with
aerodynamics, the LPV model along a schedule) and an initial state or matrix. What leaves:
the solution on a fixed step (:func:`magnus4`), used by the maneuver simulations, and the
state-transition matrix ``Phi(T, 0)`` with the history of its norm (:func:`transition_matrix`),
used for worst-case amplification over all initial states and for Floquet multipliers of
periodic morphing (the monodromy matrix is ``Phi`` over one period).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..compat import Status
from ..errors import InvalidParameterError

__all__ = ["INTEGRATION_STATUSES", "MAGNUS_COMMUTATOR_LIMIT", "MagnusSolution", "Transition", "integration_status",
           "magnus4", "transition_matrix"]

#: The status words of a time integration, with the integer code of ``solve_ivp`` (and of the
#: Magnus guard) each replaced: ``"ok"`` reached the end; ``"step_too_large"`` the Magnus
#: commutator guard tripped (reduce the step); ``"solver_failed"`` ``solve_ivp`` gave up (a step
#: failed); ``"terminated"`` a termination event stopped it.
INTEGRATION_STATUSES = {"ok": 0, "step_too_large": 1, "solver_failed": -1, "terminated": 1, "overflow": 2}


def integration_status(sol: object) -> Status:
    """The status word of an integrator's solution (``solve_ivp``'s integer code, or a Magnus status)."""
    status = getattr(sol, "status")
    if isinstance(status, Status):
        return status
    word = {0: "ok", -1: "solver_failed", 1: "terminated"}[int(status)]
    return Status(word, INTEGRATION_STATUSES[word])


@dataclass
class MagnusSolution:
    """Result of :func:`magnus4`, shaped like ``solve_ivp``'s (``t``, ``y``, ``nfev``, ``status``, ``message``).

    ``status`` is ``"ok"`` or ``"step_too_large"`` (:data:`INTEGRATION_STATUSES`).
    """

    t: NDArray
    y: NDArray
    nfev: int
    status: Status = Status("ok", 0)
    message: str = "magnus4: reached the end of the interval"
    max_commutator: float = 0.0

    @property
    def success(self) -> bool:
        return self.status == "ok"


#: Largest accepted norm of the commutator correction of one Magnus step (see :func:`magnus4`).
MAGNUS_COMMUTATOR_LIMIT = 0.05


def _gauss_matrices(system, many, ts: NDArray, h: float, chunk: int):
    """Yield ``(k, A(t_k + c1 h), A(t_k + c2 h))`` for every step, evaluating ``many`` on chunks of steps."""
    c1, c2 = 0.5 - np.sqrt(3) / 6, 0.5 + np.sqrt(3) / 6
    nsteps = ts.size - 1
    for k0 in range(0, nsteps, chunk):
        k1 = min(nsteps, k0 + chunk)
        if many is None:
            for k in range(k0, k1):
                yield k, system(ts[k] + c1 * h), system(ts[k] + c2 * h)
            continue
        t = ts[k0:k1]
        As = many(np.concatenate([t + c1 * h, t + c2 * h]))
        m = k1 - k0
        for i in range(m):
            yield k0 + i, As[i], As[m + i]


def magnus4(system: Callable[[float], NDArray], y0: NDArray, T: float, step: float | None,
            many: Callable[[NDArray], NDArray] | None = None) -> MagnusSolution:
    """Fourth-order Magnus integrator (two Gauss points, one commutator) for ``y' = A(t) y``.

    Exact when ``A`` is constant, so a step far longer than the period of the stiff,
    unexcited high modes is fine *while A changes slowly*. The truncation error grows
    with the commutator term ``C = (sqrt(3)/12) h^2 [A2, A1]``. The largest relative size of
    its effect on the actual state, ``|C y| / |y|``, is returned; a run where it exceeded
    ``MAGNUS_COMMUTATOR_LIMIT`` reports status ``"step_too_large"`` (step too large for how fast the
    matrices change). This is a coarse guard against gross failure (measured: runs below
    the limit were within 0.3 % of DOP853, runs above it off by 3 % to 100 %), not an
    error estimate: confirm a result with a second step size.

    ``many``, optional: ``times (k,) -> A (k, N, N)``, the same matrices evaluated for many
    times at once (vectorised spline evaluation; ``system`` is then not called).
    """
    from scipy.linalg import expm

    if step is None or not (step > 0):
        raise InvalidParameterError("step", step, "magnus4 needs a fixed step > 0 (s)", "simulate")
    nsteps = max(1, int(np.ceil(T / step)))
    h = T / nsteps
    ts = np.linspace(0.0, T, nsteps + 1)
    ys = np.empty((y0.size, nsteps + 1))
    ys[:, 0] = y0
    y = y0.copy()
    worst = 0.0
    s3 = np.sqrt(3) / 12 * h * h
    for k, A1, A2 in _gauss_matrices(system, many, ts, h, 128):
        comm = s3 * (A2 @ A1 - A1 @ A2)
        with np.errstate(over="ignore", invalid="ignore"):    # a growing state is cut when it overflows
            worst = max(worst, float(np.linalg.norm(comm @ y) / max(np.linalg.norm(y), 1e-300)))
        y = expm(0.5 * h * (A1 + A2) + comm) @ y
        if not np.all(np.isfinite(y)):          # overflow: stop here ("overflow"), never write inf/nan on
            return MagnusSolution(ts[:k + 1], ys[:, :k + 1], 2 * (k + 1), Status("overflow", 2),
                                  f"magnus4: the state overflowed (non-finite) after t = {ts[k]:.6g} s; the run "
                                  "stopped there", worst)
        ys[:, k + 1] = y
    if worst > MAGNUS_COMMUTATOR_LIMIT:
        return MagnusSolution(ts, ys, 2 * nsteps, Status("step_too_large", 1),
                              f"magnus4: step {h:.3g} s too large for the rate of change "
                              f"of the matrices (commutator correction {worst:.3g} > {MAGNUS_COMMUTATOR_LIMIT}); "
                              "reduce the step", worst)
    return MagnusSolution(ts, ys, 2 * nsteps, max_commutator=worst)


@dataclass(frozen=True)
class Transition:
    """The state-transition matrix of ``y' = A(t) y`` over ``[0, T]`` (:func:`transition_matrix`).

    Attributes
    ----------
    status : str
        ``"ok"``; ``"step_too_large"`` when the Magnus commutator guard was exceeded (reduce the step).
    message : str
    matrix : ndarray (N, N)
        ``Phi(T, 0)``: ``y(T) = Phi y(0)`` for every initial state.
    t : ndarray (nsteps + 1,)
        Step times (s).
    norms : ndarray (nsteps + 1,)
        Spectral norm ``|Phi(t, 0)|_2`` at each step time, or ``|W Phi(t, 0) W^-1|_2`` when a
        weight ``W`` was given: the worst amplification over all initial states up to ``t``.
    steps : int
    max_commutator : float
    """

    status: Status
    message: str
    matrix: NDArray[np.float64]
    t: NDArray[np.float64]
    norms: NDArray[np.float64]
    steps: int
    max_commutator: float

    @property
    def success(self) -> bool:
        return self.status == "ok"

    def worst_growth(self, decay: float = 0.0) -> tuple[float, float]:
        """``(max_t |Phi(t)| e^{decay t}, t at the max)``: the smallest ``sqrt(gamma)`` that a bound
        ``|y(t)| <= sqrt(gamma) e^{-decay t} |y(0)|`` over this interval can have (at the steps)."""
        g = self.norms * np.exp(decay * self.t)
        k = int(np.nanargmax(g))
        return float(g[k]), float(self.t[k])


def transition_matrix(system: Callable[[float], NDArray], T: float, step: float,
                      weight: NDArray | None = None, many: Callable[[NDArray], NDArray] | None = None,
                      norms: bool = True) -> Transition:
    """``Phi(T, 0)`` of ``y' = A(t) y`` by fourth-order Magnus steps, with ``|Phi(t, 0)|`` at every step.

    Parameters
    ----------
    system : callable
        ``t -> A(t)`` (N, N).
    T : float
        End time (s), > 0.
    step : float
        Magnus step (s); the same guard as :func:`magnus4` applies (on the columns of ``Phi``).
    weight : ndarray (N, N), optional
        Norms are measured in the coordinates ``W y`` (``|W Phi W^-1|_2``), e.g. energy coordinates.
    many : callable, optional
        ``times (k,) -> A (k, N, N)`` (vectorised ``system``), as in :func:`magnus4`.
    norms : bool
        Record ``|Phi(t, 0)|`` at every step (one SVD per step); ``False``: NaN except at the ends
        (a monodromy matrix needs only ``Phi(T, 0)``), and the step guard measures the commutator
        correction in the Frobenius norm instead of the spectral one (no SVD per step).

    Examples
    --------
    A constant matrix gives ``expm(A T)``:

    >>> from scipy.linalg import expm
    >>> A = np.array([[0.0, 1.0], [-4.0, -0.1]])
    >>> tr = transition_matrix(lambda t: A, 2.0, 0.01)
    >>> bool(np.allclose(tr.matrix, expm(2.0 * A), atol=1e-12)), tr.success
    (True, True)
    """
    from scipy.linalg import expm

    if not (np.isfinite(T) and T > 0):
        raise InvalidParameterError("T", T, "it must be a finite duration > 0 (s)", "transition_matrix")
    if step is None or not (np.isfinite(step) and step > 0):
        raise InvalidParameterError("step", step, "it must be a fixed step > 0 (s)", "transition_matrix")
    nsteps = max(1, int(np.ceil(T / step)))
    h = T / nsteps
    ts = np.linspace(0.0, T, nsteps + 1)
    A0 = np.asarray(system(0.0), dtype=float) if many is None else many(np.zeros(1))[0]
    N = A0.shape[0]
    Phi = np.eye(N)
    W = None if weight is None else np.asarray(weight, dtype=float)
    Wi = None if W is None else np.linalg.inv(W)
    hist = np.full(nsteps + 1, np.nan)
    hist[0] = 1.0
    s3 = np.sqrt(3) / 12 * h * h
    # the matrices whose norms are wanted are kept and their norms taken per chunk of steps, in one batched
    # call (the same values as one call per step; the per-call overhead was most of a transit's time)
    o = 2 if norms else "fro"   # spectral norms; Frobenius (no SVD) when the history is not wanted
    chunk = max(1, min(nsteps, 256))
    before = np.empty((chunk, N, N))          # Phi at the start of each step of the chunk
    corrected = np.empty((chunk, N, N))       # the commutator correction applied to it
    worst, first, n = 0.0, 0, 0

    def flush(after_last: NDArray) -> float:
        ratio = (np.linalg.norm(corrected[:n], o, axis=(1, 2))
                 / np.maximum(np.linalg.norm(before[:n], o, axis=(1, 2)), 1e-300))
        if norms:
            after = np.concatenate([before[1:n], after_last[None]])
            hist[first + 1:first + n + 1] = np.linalg.norm(after if W is None else W @ after @ Wi, 2, axis=(1, 2))
        return float(ratio.max())

    for _, A1, A2 in _gauss_matrices(system, many, ts, h, 128):
        comm = s3 * (A2 @ A1 - A1 @ A2)
        before[n] = Phi
        corrected[n] = comm @ Phi
        n += 1
        Phi = expm(0.5 * h * (A1 + A2) + comm) @ Phi
        if n == chunk:
            worst = max(worst, flush(Phi))
            first, n = first + chunk, 0
    if n:
        worst = max(worst, flush(Phi))
    if not norms:
        hist[-1] = np.linalg.norm(Phi if W is None else W @ Phi @ Wi, 2)
    if worst > MAGNUS_COMMUTATOR_LIMIT:
        return Transition(Status("step_too_large", 1),
                          f"transition_matrix: step {h:.3g} s too large for the rate of change of the "
                          f"matrices (commutator correction {worst:.3g} > {MAGNUS_COMMUTATOR_LIMIT}); reduce the step",
                          Phi, ts, hist, nsteps, worst)
    return Transition(Status("ok", 0), "transition_matrix: reached the end of the interval", Phi, ts, hist, nsteps,
                      worst)
