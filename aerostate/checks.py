"""One validation layer for every entry point: numbers, integers, choices, sequences, memory.

Each check returns the clean value or raises :class:`~aerostate.errors.InvalidParameterError`
naming the field, the value received and what is allowed. The rules are the same for the
Python API, the TOML wing files and the command line:

- a boolean is not a number (``True`` is not 1.0), a string is not a number (``"1.225"``),
  an array is not a scalar, and NaN or infinity are refused wherever a finite value is meant;
- an integer field takes integers only (``4``, not ``4.0``);
- a count above what exists is an error, never silently clipped;
- a size whose dense matrices would not fit in memory is refused before anything is allocated.

Examples
--------
>>> real(1.225, "density", "flutter", low=0.0, low_open=True, unit="kg/m^3")
1.225
>>> real(True, "density", "flutter")
Traceback (most recent call last):
...
aerostate.errors.InvalidParameterError: flutter: density = True is not allowed; it must be a finite number
"""

from __future__ import annotations

import math
import numbers
import os
from collections.abc import Sequence

import numpy as np

from .errors import InvalidParameterError

__all__ = ["MAX_DENSITY", "choice", "dense_memory", "density", "history_memory", "integer", "interval", "is_number", "physical_memory",
           "real", "reals"]


def is_number(value: object) -> bool:
    """A real scalar that is not a boolean (Python or numpy), nor a string, nor an array of size != 1 dims."""
    if isinstance(value, (bool, np.bool_)) or isinstance(value, (str, bytes)):
        return False
    if isinstance(value, np.ndarray):
        return value.ndim == 0 and value.dtype.kind in "iuf"
    return isinstance(value, numbers.Real)


def _range_text(low, high, low_open, high_open, unit) -> str:
    parts = []
    if low is not None:
        parts.append(f"{'>' if low_open else '>='} {low:g}")
    if high is not None:
        parts.append(f"{'<' if high_open else '<='} {high:g}")
    text = (" " + " and ".join(parts)) if parts else ""
    return text + (f" ({unit})" if unit else "")


def real(value: object, field: str, where: str = "", *, low: float | None = None, high: float | None = None,
         low_open: bool = False, high_open: bool = False, finite: bool = True, unit: str = "",
         allowed: str | None = None) -> float:
    """A real scalar in ``[low, high]`` (open ends with ``low_open`` / ``high_open``), finite unless ``finite=False``.

    ``allowed`` replaces the generated description of what is allowed.
    """
    desc = allowed or ("it must be a finite number" if finite else "it must be a number") + \
        _range_text(low, high, low_open, high_open, unit)
    if not is_number(value):
        raise InvalidParameterError(field, value, desc, where)
    x = float(value)
    if math.isnan(x) or (finite and not math.isfinite(x)):
        raise InvalidParameterError(field, value, desc, where)
    if low is not None and (x < low or (low_open and x == low)):
        raise InvalidParameterError(field, value, desc, where)
    if high is not None and (x > high or (high_open and x == high)):
        raise InvalidParameterError(field, value, desc, where)
    return x


#: Densest fluid a density may be (kg/m^3): above mercury's 13 534; beyond it the products of density and
#: speed squared overflow before any physics (``--density 1e308`` used to end in a LinAlgError).
MAX_DENSITY = 2.0e4


def density(value: object, field: str = "density", where: str = "") -> float:
    """A fluid density in ``(0, MAX_DENSITY]`` (kg/m^3).

    >>> density(1.225)
    1.225
    >>> density(1e308, where="flutter")
    Traceback (most recent call last):
    ...
    aerostate.errors.InvalidParameterError: flutter: density = 1e+308 is not allowed; it must be a finite number > 0 and <= 20000 (kg/m^3)
    """
    return real(value, field, where, low=0.0, low_open=True, high=MAX_DENSITY, unit="kg/m^3")


def integer(value: object, field: str, where: str = "", *, low: int | None = None, high: int | None = None,
            allowed: str | None = None) -> int:
    """An integer (not a float, not a boolean) in ``[low, high]``."""
    desc = allowed or "it must be an integer" + _range_text(low, high, False, False, "")
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (numbers.Integral, np.integer)):
        raise InvalidParameterError(field, value, desc, where)
    n = int(value)
    if (low is not None and n < low) or (high is not None and n > high):
        raise InvalidParameterError(field, value, desc, where)
    return n


def choice(value: object, field: str, options: Sequence[str], where: str = "") -> str:
    """One of ``options`` (strings)."""
    if not isinstance(value, str) or value not in options:
        raise InvalidParameterError(field, value, f"choose one of {', '.join(repr(o) for o in options)}", where)
    return value


def reals(values: object, field: str, where: str = "", *, size: int | None = None, min_size: int = 1,
          increasing: bool = False, **kwargs) -> tuple[float, ...]:
    """A sequence (list, tuple, 1-D array) of reals, each checked by :func:`real` with ``kwargs``."""
    what = f"{size} numbers" if size is not None else f"a sequence of at least {min_size} number(s)"
    if isinstance(values, (str, bytes)) or is_number(values) or not hasattr(values, "__len__"):
        raise InvalidParameterError(field, values, f"give {what}", where)
    arr = list(values.ravel()) if isinstance(values, np.ndarray) and values.ndim == 1 else list(values)
    if isinstance(values, np.ndarray) and values.ndim != 1:
        raise InvalidParameterError(field, values, f"give {what} (a 1-D sequence)", where)
    if (size is not None and len(arr) != size) or len(arr) < min_size:
        raise InvalidParameterError(field, values, f"give {what}", where)
    out = []
    for v in arr:
        try:
            out.append(real(v, field, where, **kwargs))
        except InvalidParameterError as exc:
            raise InvalidParameterError(field, values, f"every value: {exc.allowed}", where) from None
    if increasing and any(b <= a for a, b in zip(out, out[1:])):
        raise InvalidParameterError(field, values, "the values must increase", where)
    return tuple(out)


def interval(pair: object, field: str, where: str = "", *, strict: bool = True, grid_hint: str = "",
             **kwargs) -> tuple[float, float]:
    """A pair ``(low, high)`` of reals with ``low < high`` (``low <= high`` unless ``strict``).

    ``grid_hint`` is added to the message when a longer sequence was given (e.g. "for a grid of
    spans use grid=").
    """
    allowed = kwargs.pop("allowed", None) or f"give (low, high) with low {'<' if strict else '<='} high"
    n = len(pair) if hasattr(pair, "__len__") and not isinstance(pair, (str, bytes)) else None
    if n is not None and n > 2:
        raise InvalidParameterError(field, pair, "give two numbers (low, high)" + (f"; {grid_hint}" if grid_hint
                                                                                  else ""), where)
    lo, hi = reals(pair, field, where, size=2, allowed=allowed, **kwargs)
    if (strict and not lo < hi) or hi < lo:
        raise InvalidParameterError(field, pair, allowed, where)
    return lo, hi


def physical_memory() -> int | None:
    """Bytes of physical memory of this machine (None when unknown)."""
    try:
        return int(os.sysconf("SC_PAGE_SIZE")) * int(os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):  # pragma: no cover - non-POSIX
        return None


#: Dense ``n x n`` double matrices an assembly and eigen-solution of ``n`` DOF holds at once (measured
#: order of magnitude: the structural rate polynomial, the aerodynamic groups and LAPACK workspace).
DENSE_MATRICES = 40


def history_memory(samples: float, values: int, field: str, value: object, where: str = "", copies: int = 4,
                   fraction: float = 0.5) -> None:
    """Refuse a time history of ``samples`` x ``values`` doubles (held ``copies`` times: states, outputs, the
    observed quantities and the CSV rows) needing more than ``fraction`` of the memory, before it is allocated.

    >>> history_memory(1e3, 30, "t_end", 0.5, "simulate")
    >>> history_memory(2e12, 30, "t_end", 1e9, "simulate")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    aerostate.errors.InvalidParameterError: simulate: t_end = 1000000000.0 is not allowed; its 2e+12 time samples of 30 values need about ... TiB, more than 50 % of this machine's ... GiB; shorten the run or lengthen the step
    """
    need = float(copies) * float(samples) * float(values) * 8.0
    have = physical_memory()
    if have is not None and need > fraction * have:
        raise InvalidParameterError(field, value, f"its {samples:.3g} time samples of {values} values need about "
                                    f"{need / 2**40:.3g} TiB, more than {100 * fraction:g} % of this machine's "
                                    f"{have / 2**30:.3g} GiB; shorten the run or lengthen the step", where)


def dense_memory(n: int, field: str, value: object, where: str = "", matrices: int = DENSE_MATRICES,
                 fraction: float = 0.5) -> None:
    """Refuse a problem whose ``matrices`` dense ``n x n`` arrays need more than ``fraction`` of the memory."""
    need = float(matrices) * float(n) ** 2 * 8.0
    have = physical_memory()
    if have is not None and need > fraction * have:
        raise InvalidParameterError(field, value, f"its {n} degrees of freedom need about {need / 2**30:.3g} GiB of "
                                    f"dense matrices, more than {100 * fraction:g} % of this machine's "
                                    f"{have / 2**30:.3g} GiB; use fewer elements", where)
