"""The closed-loop matrix of a plant and a controller: the one statement of it.

What enters: the plant's ``A``, the columns ``B_u`` of its controlled inputs and, for a dynamic
controller, the measured rows ``C_y`` and the controller's ``(A_c, B_c, C_c, D_c)``. What leaves:
the closed-loop matrix with the plant's states first and the controller's after them, for
negative feedback as ``control.feedback``: ``u = -K x`` (state feedback) or
``x_c' = A_c x_c + B_c y``, ``u = -(C_c x_c + D_c y)`` with ``y = C_y x`` (no feedthrough from
``u`` to ``y``). Callers that need another state order permute the result
(:mod:`aerostate.lpvmodel.feedback` puts the gust-filter states last).

Examples
--------
>>> import numpy as np, control
>>> A, Bu, Cy = np.array([[0.0, 1.0], [-4.0, -0.1]]), np.array([[0.0], [1.0]]), np.array([[1.0, 0.0]])
>>> c = control.ss([[-10.0]], [[10.0]], [[2.0]], [[0.5]])
>>> M = output_feedback(A, Bu, Cy, c.A, c.B, c.C, c.D)
>>> ref = control.feedback(control.ss(A, Bu, Cy, 0), c)
>>> bool(np.allclose(np.sort_complex(np.linalg.eigvals(M)), np.sort_complex(np.linalg.eigvals(ref.A))))
True
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ..errors import InvalidParameterError

__all__ = ["measurement_rows", "output_feedback", "state_feedback"]


def state_feedback(A: NDArray, Bu: NDArray, K: NDArray) -> NDArray[np.float64]:
    """``A - B_u K``: the closed loop of ``u = -K x``."""
    return A - Bu @ K


def output_feedback(A: NDArray, Bu: NDArray, Cy: NDArray, Ac: NDArray, Bc: NDArray, Cc: NDArray,
                    Dc: NDArray) -> NDArray[np.float64]:
    """``[[A - B_u D_c C_y, -B_u C_c], [B_c C_y, A_c]]``: plant states first, then the controller's."""
    N, nc = A.shape[0], Ac.shape[0]
    out = np.empty((N + nc, N + nc))
    out[:N, :N] = A - Bu @ Dc @ Cy
    out[:N, N:] = -Bu @ Cc
    out[N:, :N] = Bc @ Cy
    out[N:, N:] = Ac
    return out


def measurement_rows(outputs, measurements, where: str) -> tuple[int, ...]:
    """The rows of ``outputs`` a dynamic controller reads (``measurements``, named and present), validated."""
    if not measurements:
        raise InvalidParameterError("measurements", measurements, f"name the outputs the controller reads, from "
                                    f"{list(outputs)}", where)
    bad = [y for y in measurements if y not in outputs]
    if bad:
        raise InvalidParameterError("measurements", bad, f"choose from {list(outputs)}", where)
    return tuple(list(outputs).index(y) for y in measurements)
