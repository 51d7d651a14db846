"""Piecewise-linear interpolation on a grid: the one copy every grid-valued quantity uses.

What enters: an increasing grid, values at its points (any trailing shape) and a point. What
leaves: the interval and weight (:func:`interval_weight`), the interpolated value
(:func:`piecewise_linear`) and its slope on that interval (:func:`piecewise_linear_slope`).
Points outside the grid use the end interval (linear extrapolation); callers check ranges.

Examples
--------
>>> import numpy as np
>>> g = np.array([0.0, 1.0, 3.0])
>>> float(piecewise_linear(g, np.array([0.0, 2.0, 6.0]), 2.0))
4.0
>>> float(piecewise_linear_slope(g, np.array([0.0, 2.0, 6.0]), 2.0))
2.0
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["interval_weight", "piecewise_linear", "piecewise_linear_slope"]


def interval_weight(grid: NDArray, x: float, side: str = "left") -> tuple[int, float]:
    """``(k, w)`` with ``x = (1 - w) grid[k] + w grid[k + 1]``, ``k`` clipped to the end intervals.

    ``side="right"`` puts a grid point in the interval it starts (``"left"``: the one it ends).
    """
    grid = np.asarray(grid, dtype=float)
    k = int(np.clip(np.searchsorted(grid, x, side=side) - 1, 0, grid.size - 2))
    return k, float((x - grid[k]) / (grid[k + 1] - grid[k]))


def piecewise_linear(grid: NDArray, values: NDArray, x: float, side: str = "left"):
    """The piecewise-linear interpolant of ``values`` (first axis along ``grid``) at ``x``."""
    k, w = interval_weight(grid, x, side)
    return (1 - w) * values[k] + w * values[k + 1]


def piecewise_linear_slope(grid: NDArray, values: NDArray, x: float, side: str = "left"):
    """The slope ``d values / d grid`` of the interpolant on the interval holding ``x``."""
    k, _ = interval_weight(grid, x, side)
    return (values[k + 1] - values[k]) / (grid[k + 1] - grid[k])
