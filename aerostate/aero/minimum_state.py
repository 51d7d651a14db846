"""Minimum-state rational function approximation (Karpel's method), docs/model.md section 6.

Several complex matrix functions ``F_s(ik)`` (``s = 1..S`` "data sets", each of
shape ``(n, m_s)``) sampled at reduced frequencies ``k`` are fitted, in the
non-dimensional Laplace variable ``p = s b / V`` (``p = i k`` on the data), by::

    F_s(p) ~ A0_s + A1_s p + A2_s p^2 + D (p I - R)^-1 E_s p,   R = -diag(beta)

The lag roots ``beta_j > 0`` are fixed and shared; ``D`` (n x N) is shared by all
data sets, ``E_s`` (N x m_s), ``A1_s``, ``A2_s`` and (unless pinned) ``A0_s`` are
per data set. All unknowns are real, so the fit is a real state-space realisation:
with ``u_s`` the input of data set ``s`` (e.g. the modal coordinates ``q``) the lag
states obey::

    x_dot = (V / b) R x + sum_s E_s u_s_dot,     lag output = D x

and the total output is ``sum_s [A0_s u_s + A1_s (b/V) u_s_dot + A2_s (b/V)^2
u_s_ddot] + D x`` (one state vector ``x`` of size ``N`` for all data sets).

Algorithm (Karpel 1982, alternating least squares):

* Normalisation: the residual of data set ``s`` at ``k_l`` is multiplied by
  ``sqrt(w_sl) / ||F_s||_w`` with ``||F_s||_w^2 = sum_l w_sl ||F_s(ik_l)||_F^2`` (``w``
  the optional per-``k`` weights, default 1). The objective
  ``J = sum_s sum_l w_sl ||F_fit - F_s||_F^2 / ||F_s||_w^2`` is therefore the sum of
  squared relative errors of the data sets: each data set counts by its relative
  error whatever its magnitude. With unit weights ``J = sum_s errors_s^2``.
* Start: a Roger fit with the distinct lags (``A_js`` per lag, per data set) of the
  normalised data; the ``r`` columns of ``D`` that share a lag value are the ``r``
  leading left singular vectors of ``[A_j1, ..., A_jS]`` (the best rank-``r``
  approximation of the Roger lag coefficients). Columns that this leaves undefined
  (zero singular values, ``r > n``) and columns that become zero during the
  iteration are filled with unit vectors drawn from ``numpy.random.default_rng(seed)``.
* (a) ``D`` fixed: linear least squares for ``E_s`` and the free ``A0_s, A1_s, A2_s``;
  (b) ``E_s`` fixed: linear least squares for ``D`` and the free polynomial terms.
  Real and imaginary parts of the residual are stacked, so all unknowns are real.
  The polynomial terms are eliminated exactly by projecting on the orthogonal
  complement of their (at most 3-dimensional) column space, and the ``2K`` frequency
  rows are compressed exactly to ``min(2K, N)`` by a QR factorisation of the projected
  lag columns, so each step is one small dense least-squares solve. Each step
  minimises ``J`` exactly over its unknowns, so ``J`` never increases.
* One iteration ("sweep") is (b) followed by (a). Plain alternation has a slow tail,
  so each sweep also tries the extrapolated ``D + (1 + it^(1/3)) (D_b - D)`` (``D_b``
  the result of (b), ``it`` the sweep number, as in line-search accelerated ALS for
  tensor decompositions) followed by (a), and keeps it only if it gives a lower ``J``.
  The iteration stops when the relative change of ``sqrt(J)`` over a sweep is below
  ``tol`` (or ``sqrt(J)`` is at round-off level).

The gauge freedom ``D -> D T, E_s -> T^-1 E_s`` (``T`` diagonal, commuting with ``R``)
is fixed by giving every column of ``D`` unit Euclidean norm.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike, NDArray

from ..errors import InvalidParameterError
from .minimum_state_input import (WHERE, check_A0, check_data, check_flags, check_k, check_lags,
                                  check_weights)

__all__ = ["MinimumStateFit", "fit_minimum_state", "default_lags"]

log = logging.getLogger(__name__)

#: sqrt(J) below this is round-off: the iteration stops as converged.
_ROUNDOFF = 100 * np.finfo(float).eps


def default_lags(n_states: int, k_max: float) -> NDArray[np.float64]:
    """Lag roots ``beta_j = 1.7 k_max (j / (N + 1))^2``, ``j = 1..N`` (docs/model.md section 6).

    Parameters
    ----------
    n_states : int
        Number ``N`` of lag roots (aerodynamic states), >= 1.
    k_max : float
        Largest reduced frequency of the fit (> 0).

    Returns
    -------
    ndarray, shape (N,)
        Positive lag roots, ascending, the largest ``1.7 k_max (N / (N + 1))^2``.

    Examples
    --------
    >>> np.round(default_lags(3, 2.0), 4).tolist()
    [0.2125, 0.85, 1.9125]
    """
    if isinstance(n_states, (bool, np.bool_)) or not isinstance(n_states, (int, np.integer)) \
            or n_states < 1:
        raise InvalidParameterError("n_states", n_states, "an integer >= 1", "default_lags")
    if not np.isscalar(k_max) or not np.isfinite(k_max) or not k_max > 0:
        raise InvalidParameterError("k_max", k_max, "a finite reduced frequency > 0", "default_lags")
    j = np.arange(1, int(n_states) + 1, dtype=float)
    return 1.7 * float(k_max) * (j / (int(n_states) + 1)) ** 2


def _readonly(a: NDArray) -> NDArray:
    a = np.array(a, dtype=float, copy=True)
    a.setflags(write=False)
    return a


@dataclass(frozen=True)
class MinimumStateFit:
    """Result of :func:`fit_minimum_state`.

    ``F_s(p) ~ A0[s] + A1[s] p + A2[s] p^2 + D (p I - R)^-1 E[s] p`` with
    ``p = s b / V`` (non-dimensional). All arrays are real and read-only.

    Attributes
    ----------
    lags : ndarray (N,)
        Lag roots ``beta_j > 0``.
    D : ndarray (n, N)
        Shared lag-state output matrix (unit-norm columns).
    R : ndarray (N, N)
        ``-diag(lags)``: the (non-dimensional) lag-state matrix, stable.
    E : tuple of ndarray (N, m_s)
        Lag-state input matrix of each data set.
    A0, A1, A2 : tuple of ndarray (n, m_s)
        Polynomial terms of each data set (zeros where fixed to zero; ``A0`` equal to
        the given matrix where pinned).
    errors : tuple of float
        Per data set, relative RMS error over the grid (unweighted),
        ``||F_fit - F||_F / ||F||_F`` with the Frobenius norm over all ``k`` and entries.
    max_errors : tuple of float
        Per data set, ``max_k ||F_fit(ik) - F(ik)||_F / max_k ||F(ik)||_F``.
    iterations : int
        Completed alternating sweeps ((b) then (a)).
    converged : bool
        Whether the stopping test was met within ``max_iter`` sweeps.
    status : str
        ``"converged"`` or ``"max_iterations"``.
    """

    lags: NDArray[np.float64]
    D: NDArray[np.float64]
    R: NDArray[np.float64]
    E: tuple[NDArray[np.float64], ...]
    A0: tuple[NDArray[np.float64], ...]
    A1: tuple[NDArray[np.float64], ...]
    A2: tuple[NDArray[np.float64], ...]
    errors: tuple[float, ...]
    max_errors: tuple[float, ...]
    iterations: int
    converged: bool
    status: str

    @property
    def n_states(self) -> int:
        """Number ``N`` of aerodynamic (lag) states, shared by all data sets."""
        return int(self.lags.size)

    def evaluate(self, p: complex | ArrayLike, dataset: int = 0) -> NDArray[np.complex128]:
        """The fitted function ``F_fit(p)`` of one data set.

        Parameters
        ----------
        p : complex or array_like
            Non-dimensional Laplace variable(s) (``p = i k`` on the imaginary axis).
        dataset : int
            Index of the data set (0-based).

        Returns
        -------
        ndarray, complex
            Shape ``(n, m)`` for a scalar ``p``, ``p.shape + (n, m)`` otherwise.

        Examples
        --------
        >>> fit = MinimumStateFit(
        ...     lags=np.array([1.0]), D=np.ones((1, 1)), R=-np.ones((1, 1)),
        ...     E=(np.ones((1, 1)),), A0=(np.zeros((1, 1)),), A1=(np.zeros((1, 1)),),
        ...     A2=(np.zeros((1, 1)),), errors=(0.0,), max_errors=(0.0,), iterations=0,
        ...     converged=True, status="converged")
        >>> complex(fit.evaluate(1j)[0, 0])  # p / (p + 1) at p = i
        (0.5+0.5j)
        """
        if isinstance(dataset, (bool, np.bool_)) or not isinstance(dataset, (int, np.integer)) \
                or not 0 <= dataset < len(self.E):
            raise InvalidParameterError("dataset", dataset,
                                        f"an integer index in [0, {len(self.E) - 1}]",
                                        "MinimumStateFit.evaluate")
        p = np.asarray(p, dtype=complex)
        lag = p[..., None] / (p[..., None] + self.lags)            # (..., N)
        out = np.einsum("...j,ij,jc->...ic", lag, self.D, self.E[dataset])
        pp = p[..., None, None]
        return out + self.A0[dataset] + pp * self.A1[dataset] + pp**2 * self.A2[dataset]


# --------------------------------------------------------------------------------------
# Least-squares machinery
# --------------------------------------------------------------------------------------

def _ri(z: NDArray) -> NDArray[np.float64]:
    """Stack real over imaginary part along axis 0: (K, ...) complex -> (2K, ...) real."""
    return np.concatenate([z.real, z.imag], axis=0)


def _project(Q: NDArray, X: NDArray) -> NDArray:
    """``(I - Q Q') X`` along axis 0 (``Q`` orthonormal columns, possibly none)."""
    if Q.shape[1] == 0:
        return X
    return X - np.tensordot(Q, np.tensordot(Q, X, axes=(0, 0)), axes=(1, 0))


@dataclass(frozen=True)
class _DataSet:
    """One normalised data set, reduced for the alternating steps.

    ``Y = _ri(w (F - A0_pinned))`` is the normalised target and ``Phi = _ri(w g)`` the
    lag columns ``g_j = p / (p + beta_j)``; the lag term of the fit is
    ``Phi[k, j] D[i, j] E[j, c]`` summed over ``j``. With ``P`` the projector that removes
    the free polynomial columns and ``P Phi = Q Rphi`` (thin QR), the objective of this
    data set is ``J0 + ||Z - Rphi (x) D E||^2`` with ``Z = Q' P Y`` and ``J0 = ||P Y - Q Z||^2``
    (the part of the data no lag combination reaches): every alternating step works on
    ``Rphi`` and ``Z`` (``min(2K, N)`` rows instead of ``2K``), exactly.
    """

    Y: NDArray[np.float64]          # (2K, n, m) normalised target
    Phi: NDArray[np.float64]        # (2K, N) normalised lag columns, real over imaginary
    w: NDArray[np.float64]          # (K,) residual multiplier sqrt(weight) / ||F||_w
    Qpoly: NDArray[np.float64]      # (2K, r) orthonormal basis of the free polynomial columns
    V_pinv: NDArray[np.float64]     # (nA, 2K) pseudo-inverse of the polynomial columns
    terms: tuple[int, ...]          # polynomial powers that are free (subset of 0, 1, 2)
    Rphi: NDArray[np.float64]       # (min(2K, N), N)
    Z: NDArray[np.float64]          # (min(2K, N), n, m)
    J0: float

    def polynomial(self, D: NDArray, E: NDArray) -> NDArray:
        """Optimal polynomial coefficients (nA, n, m) for given D, E."""
        resid = self.Y - np.tensordot(self.Phi[:, None, :] * D[None, :, :], E, axes=(2, 0))
        return np.tensordot(self.V_pinv, resid, axes=(1, 0))


def _prepare(p: NDArray, g: NDArray, F: NDArray, A0: NDArray | None, fix1: bool, fix2: bool,
             weight: NDArray, s: int) -> _DataSet:
    norm2 = float(np.sum(weight * np.sum(np.abs(F) ** 2, axis=(1, 2))))
    if norm2 == 0.0:
        log.warning("data set %d is zero at every weighted k: fitted unnormalised", s)
        norm2 = 1.0
    w = np.sqrt(weight / norm2)
    target = F if A0 is None else F - A0
    terms = tuple(t for t, free in ((0, A0 is None), (1, not fix1), (2, not fix2)) if free)
    V = _ri(w[:, None] * np.stack([p**t for t in terms], axis=1)) if terms else np.zeros((2 * p.size, 0))
    U, sv, Vt = np.linalg.svd(V, full_matrices=False)
    r = int(np.sum(sv > sv[0] * 1e-12)) if sv.size else 0
    if r < len(terms):
        log.warning("data set %d: polynomial terms %s are not all identifiable on this k grid",
                    s, terms)
    V_pinv = (Vt[:r].T / sv[:r]) @ U[:, :r].T
    Y = _ri(w[:, None, None] * target)
    Phi = _ri(w[:, None] * g)
    Q, Rphi = np.linalg.qr(_project(U[:, :r], Phi))
    PY = _project(U[:, :r], Y)
    Z = np.tensordot(Q, PY, axes=(0, 0))
    J0 = float(np.sum((PY - np.tensordot(Q, Z, axes=(1, 0))) ** 2))
    return _DataSet(Y, Phi, w, U[:, :r], V_pinv, terms, Rphi, Z, J0)


def _lstsq(A: NDArray, B: NDArray) -> tuple[NDArray, bool]:
    """Column-scaled minimum-norm least squares; returns (X, full_rank)."""
    scale = np.linalg.norm(A, axis=0)
    scale[scale == 0] = 1.0
    X, _, rank, _ = scipy.linalg.lstsq(A / scale, B)
    return X / scale[:, None], rank == A.shape[1]


def _step_E(D: NDArray, sets: list[_DataSet]) -> tuple[list[NDArray], float, bool]:
    """(a): D fixed -> optimal E_s (polynomial terms eliminated); total objective J."""
    E, J, full = [], 0.0, True
    N = D.shape[1]
    for ds in sets:
        G = ds.Rphi[:, None, :] * D[None, :, :]                           # (r, n, N)
        Es, ok = _lstsq(G.reshape(-1, N), ds.Z.reshape(-1, ds.Z.shape[2]))
        full &= ok
        J += ds.J0 + float(np.sum((ds.Z - np.tensordot(G, Es, axes=(2, 0))) ** 2))
        E.append(Es)
    return E, J, full


def _step_D(E: list[NDArray], sets: list[_DataSet]) -> tuple[NDArray, bool]:
    """(b): E_s fixed -> optimal D (polynomial terms eliminated)."""
    N = E[0].shape[0]
    rows = [(ds.Rphi[:, None, :] * Es.T[None, :, :]).reshape(-1, N) for ds, Es in zip(sets, E)]
    rhs = [ds.Z.transpose(0, 2, 1).reshape(-1, ds.Z.shape[1]) for ds in sets]
    Dt, full = _lstsq(np.vstack(rows), np.vstack(rhs))
    return Dt.T, full


def _normalise_columns(D: NDArray, rng: np.random.Generator) -> NDArray:
    """Unit-norm columns of D; (numerically) zero columns become random unit vectors."""
    norms = np.linalg.norm(D, axis=0)
    tiny = norms <= 1e-14 * max(float(norms.max()), 1e-300)
    D = D.copy()
    if np.any(tiny):
        log.debug("re-seeding %d vanished column(s) of D", int(tiny.sum()))
        fill = rng.standard_normal((D.shape[0], int(tiny.sum())))
        D[:, tiny] = fill / np.linalg.norm(fill, axis=0)
    D[:, ~tiny] /= norms[~tiny]
    return D


def _initial_D(beta: NDArray, p: NDArray, sets: list[_DataSet], n: int,
               rng: np.random.Generator) -> NDArray:
    """Roger fit with the distinct lags, then per lag the leading left singular vectors."""
    unique, inverse = np.unique(beta, return_inverse=True)
    L = p[:, None] / (p[:, None] + unique)                                # (K, Nu)
    coeffs = []
    for ds in sets:
        Lp = _project(ds.Qpoly, _ri(ds.w[:, None] * L))                   # (2K, Nu)
        Yp = _project(ds.Qpoly, ds.Y)
        X, _ = _lstsq(Lp, Yp.reshape(Yp.shape[0], -1))
        coeffs.append(X.reshape(unique.size, n, -1))                      # (Nu, n, m)
    D = np.zeros((n, beta.size))
    for u in range(unique.size):
        cols = np.flatnonzero(inverse == u)
        M = np.hstack([c[u] for c in coeffs])
        U, sv, _ = np.linalg.svd(M, full_matrices=False)
        r = int(np.sum(sv > 1e-12 * max(float(sv[0]), 1e-300))) if sv.size else 0
        take = min(r, cols.size)
        D[:, cols[:take]] = U[:, :take]
    return _normalise_columns(D, rng)


# --------------------------------------------------------------------------------------
# Public entry point
# --------------------------------------------------------------------------------------

def _alternate(D: NDArray, sets: list, rng: np.random.Generator, max_iter: int, tol: float):
    """Karpel's alternating least squares from ``D``: ``(D, E, J, full_rank, converged, sweeps)``."""
    E, J, full = _step_E(D, sets)
    log.debug("minimum-state start: sqrt(J) = %.3e", np.sqrt(J))
    converged = bool(np.sqrt(J) <= _ROUNDOFF)
    it = 0
    while not converged and it < max_iter:
        it += 1
        D_b, ok_b = _step_D(E, sets)
        D_b = _normalise_columns(D_b, rng)
        E_b, J_b, ok_a = _step_E(D_b, sets)
        # extrapolation along the sweep direction, kept only if it lowers J further
        D_x = _normalise_columns(D + (1 + it ** (1 / 3)) * (D_b - D), rng)
        E_x, J_x, ok_x = _step_E(D_x, sets)
        if J_x < J_b:
            D_b, E_b, J_b, ok_a = D_x, E_x, J_x, ok_x
        if J_b > J * (1 + 1e-12) + _ROUNDOFF**2:      # only round-off can do this: stop
            log.debug("sweep %d did not decrease J (%.3e > %.3e)", it, J_b, J)
            converged = True
            break
        change = abs(np.sqrt(J) - np.sqrt(J_b)) / max(np.sqrt(J), 1e-300)
        D, E, J, full = D_b, E_b, J_b, ok_a and ok_b
        log.debug("sweep %d: sqrt(J) = %.6e, relative change %.2e", it, np.sqrt(J), change)
        converged = bool(change < tol or np.sqrt(J) <= _ROUNDOFF)
    return D, E, J, full, converged, it


def _fitted(D: NDArray, E: list, sets: list, F_sets: list, A0_pin: list, p: NDArray, g: NDArray, n: int):
    """Polynomial matrices per data set and the fit errors (overall and largest per-frequency)."""
    P = [ds.polynomial(D, Es) for ds, Es in zip(sets, E)]
    A0_out, A1_out, A2_out, errors, max_errors = [], [], [], [], []
    for s, (F, ds) in enumerate(zip(F_sets, sets)):
        m = F.shape[2]
        poly = {t: P[s][i] for i, t in enumerate(ds.terms)}
        A0_s = A0_pin[s] if A0_pin[s] is not None else poly[0]
        A0_out.append(_readonly(A0_s))
        A1_out.append(_readonly(poly.get(1, np.zeros((n, m)))))
        A2_out.append(_readonly(poly.get(2, np.zeros((n, m)))))
        fitted = (np.einsum("kj,ij,jc->kic", g, D, E[s]) + A0_out[s]
                  + p[:, None, None] * A1_out[s] + p[:, None, None] ** 2 * A2_out[s])
        res = np.linalg.norm(fitted - F, axis=(1, 2))
        ref = np.linalg.norm(F, axis=(1, 2))
        tot_ref, tot_res = float(np.sqrt(np.sum(ref**2))), float(np.sqrt(np.sum(res**2)))
        errors.append(tot_res / tot_ref if tot_ref > 0 else (0.0 if tot_res == 0 else np.inf))
        max_errors.append(float(res.max() / ref.max()) if ref.max() > 0
                          else (0.0 if res.max() == 0 else np.inf))
    return A0_out, A1_out, A2_out, errors, max_errors


def fit_minimum_state(k: ArrayLike, data: Sequence[ArrayLike], lags: ArrayLike,
                      A0: Sequence[ArrayLike | None] | None = None,
                      fix_A1_zero: bool | Sequence[bool] = False,
                      fix_A2_zero: bool | Sequence[bool] = False,
                      weights: ArrayLike | None = None, max_iter: int = 200, tol: float = 1e-10,
                      seed: int | None = 0) -> MinimumStateFit:
    """Minimum-state rational function approximation of tabulated matrix functions.

    Fits ``F_s(p) ~ A0_s + A1_s p + A2_s p^2 + D (p I - R)^-1 E_s p`` with ``p = i k``,
    ``R = -diag(lags)`` fixed and ``D`` shared by all data sets, by Karpel's
    alternating least squares (see the module docstring for the normalisation, the
    start and the stopping test).

    Parameters
    ----------
    k : array_like, shape (K,)
        Reduced frequencies ``omega b / V`` (>= 0; ``k = 0`` may be included; at least
        one must be > 0).
    data : sequence of array_like, each shape (K, n, m_s)
        Complex samples ``F_s(i k_l)``. All data sets share ``n`` (the rows, as ``D`` is
        shared); ``m_s`` may differ. A single 3-D array is taken as one data set.
    lags : array_like, shape (N,)
        Lag roots ``beta_j > 0`` (e.g. :func:`default_lags`); ``N`` is the number of
        aerodynamic states. Repeated values are allowed.
    A0 : sequence of (array_like (n, m_s) or None), optional
        Per data set, the real matrix ``A0_s`` is pinned to (typically the exact
        ``F_s(0)``), or None to fit it. None (default) fits every ``A0_s``.
    fix_A1_zero, fix_A2_zero : bool or sequence of bool
        Force ``A1_s = 0`` / ``A2_s = 0`` (for all data sets, or per data set).
    weights : array_like, shape (K,) or (S, K), optional
        Non-negative multipliers of the squared residual at each ``k`` (per data set
        for shape (S, K)); applied on top of the per-data-set normalisation. Default 1.
    max_iter : int
        Maximum number of alternating sweeps (>= 0; 0 returns the start: Roger-based
        ``D`` with the optimal ``E_s`` and polynomial terms).
    tol : float
        Stop when the relative change of ``sqrt(J)`` over a sweep is below ``tol`` (> 0).
    seed : int or None
        Seed of the generator that fills degenerate columns of ``D``.

    Returns
    -------
    MinimumStateFit
        The real matrices, per-data-set errors and the convergence status (not reaching
        ``tol`` within ``max_iter`` is reported, not raised).

    Raises
    ------
    InvalidParameterError
        Non-positive or non-finite lags, negative ``k``, empty or mis-shaped data,
        ``A0`` of the wrong shape or complex, bad weights or iteration settings.

    Notes
    -----
    Time domain (``p = s b / V``, ``b`` the reference semichord, ``V`` the airspeed):
    the lag states ``x`` (one vector of ``N`` for all data sets) obey
    ``x_dot = (V / b) R x + sum_s E_s u_s_dot`` and ``F_s u_s`` becomes
    ``A0_s u_s + (b / V) A1_s u_s_dot + (b / V)^2 A2_s u_s_ddot + D x`` (the ``D x`` term
    once for the sum over data sets). The fit error is reported, not bounded: check
    ``errors`` / ``max_errors`` and ``status`` before using the model.

    Examples
    --------
    Data from a one-state realisation are recovered to round-off:

    >>> k = np.linspace(0.0, 1.0, 11)
    >>> p = 1j * k[:, None, None]
    >>> F = 2.0 + 0.5 * p + (p / (p + 0.3)) * np.array([[1.0, -2.0]])
    >>> fit = fit_minimum_state(k, [F], lags=[0.3], fix_A2_zero=True)
    >>> fit.status, fit.n_states, fit.errors[0] < 1e-10
    ('converged', 1, True)
    >>> np.round(fit.A0[0], 6).tolist()
    [[2.0, 2.0]]
    """
    kk = check_k(k)
    beta = check_lags(lags)
    F_sets = check_data(data, kk.size)
    S = len(F_sets)
    A0_pin = check_A0(A0, F_sets)
    fix1 = check_flags(fix_A1_zero, "fix_A1_zero", S)
    fix2 = check_flags(fix_A2_zero, "fix_A2_zero", S)
    W = check_weights(weights, S, kk.size)
    if isinstance(max_iter, (bool, np.bool_)) or not isinstance(max_iter, (int, np.integer)) \
            or max_iter < 0:
        raise InvalidParameterError("max_iter", max_iter, "an integer >= 0", WHERE)
    if not np.isscalar(tol) or not np.isfinite(tol) or not tol > 0:
        raise InvalidParameterError("tol", tol, "a finite tolerance > 0", WHERE)

    n = F_sets[0].shape[1]
    p = 1j * kk
    g = p[:, None] / (p[:, None] + beta)                                  # (K, N) lag functions
    sets = [_prepare(p, g, F, a, f1, f2, W[s], s)
            for s, (F, a, f1, f2) in enumerate(zip(F_sets, A0_pin, fix1, fix2))]
    rng = np.random.default_rng(seed)

    D, E, J, full, converged, it = _alternate(_initial_D(beta, p, sets, n, rng), sets, rng, max_iter, tol)
    if not full:
        log.info("minimum-state fit: rank-deficient least squares (more unknowns than the "
                    "data determine); the minimum-norm solution is used")
    A0_out, A1_out, A2_out, errors, max_errors = _fitted(D, E, sets, F_sets, A0_pin, p, g, n)
    status = "converged" if converged else "max_iterations"
    log.info("minimum-state fit: N = %d states, %d data set(s), %d sweeps, %s, errors %s",
             beta.size, S, it, status, ", ".join(f"{e:.2e}" for e in errors))
    return MinimumStateFit(
        lags=_readonly(beta), D=_readonly(D), R=_readonly(-np.diag(beta)),
        E=tuple(_readonly(e) for e in E), A0=tuple(A0_out), A1=tuple(A1_out), A2=tuple(A2_out),
        errors=tuple(float(e) for e in errors), max_errors=tuple(float(e) for e in max_errors),
        iterations=it, converged=converged, status=status)
