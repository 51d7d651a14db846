"""Input validation of the minimum-state fit (:func:`aerostate.aero.minimum_state.fit_minimum_state`).

Each check returns the validated array or raises :class:`~aerostate.errors.InvalidParameterError`
naming the argument, the value and what is allowed. An internal module: its names are public
so that :mod:`aerostate.aero.minimum_state` can import them, not part of the package's API.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InvalidParameterError

__all__ = ["WHERE", "check_A0", "check_data", "check_flags", "check_k", "check_lags", "check_weights"]

#: The function every message of this module names.
WHERE = "fit_minimum_state"



def check_lags(lags: ArrayLike) -> NDArray[np.float64]:
    try:
        beta = np.asarray(lags, dtype=float)
    except (TypeError, ValueError):
        raise InvalidParameterError("lags", lags, "a 1-D array of real lag roots > 0", WHERE) from None
    if beta.ndim != 1 or beta.size == 0:
        raise InvalidParameterError("lags", lags, "a non-empty 1-D array of lag roots", WHERE)
    if not np.all(np.isfinite(beta)) or np.any(beta <= 0):
        raise InvalidParameterError("lags", lags, "finite lag roots beta_j > 0 (R = -diag(beta) "
                                    "must be stable)", WHERE)
    return beta


def check_k(k: ArrayLike) -> NDArray[np.float64]:
    try:
        kk = np.asarray(k, dtype=float)
    except (TypeError, ValueError):
        raise InvalidParameterError("k", k, "a 1-D array of reduced frequencies >= 0", WHERE) from None
    if kk.ndim != 1 or kk.size == 0:
        raise InvalidParameterError("k", k, "a non-empty 1-D array of reduced frequencies", WHERE)
    if not np.all(np.isfinite(kk)) or np.any(kk < 0) or not np.any(kk > 0):
        raise InvalidParameterError("k", k, "finite reduced frequencies k >= 0, at least one > 0",
                                    WHERE)
    return kk


def check_data(data: Sequence[ArrayLike], K: int) -> list[NDArray[np.complex128]]:
    if isinstance(data, np.ndarray) and data.ndim == 3:
        data = [data]                       # one data set given bare
    try:
        sets = [np.asarray(F, dtype=complex) for F in data]
    except (TypeError, ValueError):
        raise InvalidParameterError("data", type(data).__name__,
                                    "a sequence of complex arrays of shape (K, n, m)", WHERE) from None
    if not sets:
        raise InvalidParameterError("data", data, "at least one data set of shape (K, n, m)", WHERE)
    n = None
    for s, F in enumerate(sets):
        if F.ndim != 3 or F.shape[0] != K or min(F.shape) == 0:
            raise InvalidParameterError(f"data[{s}].shape", F.shape,
                                        f"(K, n, m) with K = len(k) = {K} and n, m >= 1", WHERE)
        if n is None:
            n = F.shape[1]
        elif F.shape[1] != n:
            raise InvalidParameterError(f"data[{s}].shape", F.shape,
                                        f"n = {n} rows, as data[0] (D is shared)", WHERE)
        if not np.all(np.isfinite(F)):
            raise InvalidParameterError(f"data[{s}]", "non-finite values", "finite values", WHERE)
    return sets


def check_A0(A0, sets: list[NDArray]) -> list[NDArray[np.float64] | None]:
    S = len(sets)
    if A0 is None:
        return [None] * S
    if isinstance(A0, np.ndarray) and A0.ndim == 2:
        A0 = [A0]                           # one matrix given bare
    try:
        entries = list(A0)
    except TypeError:
        raise InvalidParameterError("A0", A0, f"None or a sequence of {S} matrices (or None)",
                                    WHERE) from None
    if len(entries) != S:
        raise InvalidParameterError("len(A0)", len(entries), f"one entry per data set ({S})", WHERE)
    out: list[NDArray[np.float64] | None] = []
    for s, (a, F) in enumerate(zip(entries, sets)):
        if a is None:
            out.append(None)
            continue
        try:
            a = np.asarray(a)
            a = np.asarray(a, dtype=complex if np.iscomplexobj(a) else float)
        except (TypeError, ValueError):
            raise InvalidParameterError(f"A0[{s}]", a, "a real matrix", WHERE) from None
        if a.shape != F.shape[1:]:
            raise InvalidParameterError(f"A0[{s}].shape", a.shape, f"{F.shape[1:]} as data[{s}]", WHERE)
        if np.iscomplexobj(a):
            if np.any(a.imag != 0):
                raise InvalidParameterError(f"A0[{s}]", "complex entries",
                                            "a real matrix (the realisation is real)", WHERE)
            a = a.real
        if not np.all(np.isfinite(a)):
            raise InvalidParameterError(f"A0[{s}]", "non-finite values", "finite values", WHERE)
        out.append(np.array(a, dtype=float))
    return out


def check_flags(flag, name: str, S: int) -> list[bool]:
    if isinstance(flag, (bool, np.bool_)):
        return [bool(flag)] * S
    try:
        flags = list(flag)
    except TypeError:
        raise InvalidParameterError(name, flag, f"a bool or a sequence of {S} bools", WHERE) from None
    if len(flags) != S or not all(isinstance(f, (bool, np.bool_)) for f in flags):
        raise InvalidParameterError(name, flag, f"a bool or a sequence of {S} bools", WHERE)
    return [bool(f) for f in flags]


def check_weights(weights, S: int, K: int) -> NDArray[np.float64]:
    if weights is None:
        return np.ones((S, K))
    try:
        w = np.asarray(weights, dtype=float)
    except (TypeError, ValueError):
        raise InvalidParameterError("weights", weights, f"an array of shape ({K},) or ({S}, {K})",
                                    WHERE) from None
    if w.shape not in ((K,), (S, K)):
        raise InvalidParameterError("weights.shape", w.shape, f"({K},) or ({S}, {K})", WHERE)
    if not np.all(np.isfinite(w)) or np.any(w < 0):
        raise InvalidParameterError("weights", weights, "finite weights >= 0", WHERE)
    w = np.broadcast_to(w, (S, K)).copy()
    for s in range(S):
        if not np.any(w[s] > 0):
            raise InvalidParameterError(f"weights[{s}]", w[s], "at least one weight > 0", WHERE)
    return w
