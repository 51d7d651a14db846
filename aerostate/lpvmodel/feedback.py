"""Closed loops of an LPV model: state feedback ``u = -K(L) z`` and dynamic output feedback.

What enters: an open-loop :class:`~aerostate.lpvmodel.LPVModel` and a controller. What
leaves: the closed loop as an ``LPVModel`` whose source is the feedback (:class:`StateFeedback`,
:class:`DynamicFeedback`), so that its every derived quantity (the rate polynomial,
``A``, ``B``, ``C``, ``at``, the grids) is the closed loop's, evaluated *exactly* from the
open loop at any span (the block formula of :mod:`aerostate.lti.closed_loop`):
``A_cl(L, r, a) = A(L, r, a) - B_u(L) K(L)`` (the feedback does not depend on the rate, so
only ``A0`` changes and the rate polynomial stays exact). Certificates, rate limits and the
envelope take the closed loop unchanged.

Controllers
-----------
- state feedback ``K``: a constant array ``(m, N)`` or ``(m, f)`` (``f`` = free states: the
  gust-filter states are not fed back), gains on the grid spans ``(K, m, N|f)`` (linear
  between grid spans), or a callable ``span -> (m, N|f)``; ``u = -K(L) z`` in the LPV
  coordinates ``z``. The closed loop gains outputs ``u_<input>`` (the commands).
- dynamic output feedback: a ``control.StateSpace`` controller (or one per grid span, same
  state dimension, interpolated linearly) from the measured outputs ``measurements`` to the
  inputs, with negative feedback as ``control.feedback``: ``u = -y_c``. Its states join the
  free states (state order ``[z_free, controller, z_gust]``).

Examples
--------
>>> import aerostate, numpy as np
>>> from functools import partial
>>> m = aerostate.lpv(partial(aerostate.asapp, outboard_ea=0.33), 110.0, spans=(6.096, 6.858), modes=2, lags=1,
...                   points=3)
>>> K = np.zeros((1, m.free_states)); K[0, 2] = 50.0          # torque from the first modal velocity
>>> cl = m.with_feedback(K, input="torque")
>>> L = 6.5
>>> bool(np.allclose(cl.A(L, 3.0), m.A(L, 3.0) - m.B(L)[:, [1]] @ np.pad(K, ((0, 0), (0, m.size - m.free_states)))))
True
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from ..errors import InvalidParameterError
from ..interpolation import piecewise_linear
from ..lti.closed_loop import measurement_rows, output_feedback, state_feedback

__all__ = ["DynamicFeedback", "OpenLoop", "PiecewiseLinearGain", "StateFeedback", "input_columns", "merge_knots",
           "with_feedback"]


class OpenLoop(Protocol):
    """What a feedback needs of its open loop (an :class:`~aerostate.lpvmodel.LPVModel`)."""

    grid: NDArray[np.float64]
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    states: tuple[str, ...]
    free_states: int
    transform_matrix: NDArray[np.float64]
    D: NDArray[np.float64]

    @property
    def size(self) -> int: ...

    def rate_polynomial(self, span: float) -> NDArray[np.float64]: ...

    def B(self, span: float) -> NDArray[np.float64]: ...

    def C(self, span: float) -> NDArray[np.float64]: ...


def input_columns(model: OpenLoop, input: str | Sequence[str], where: str = "with_feedback") -> tuple[int, ...]:
    """The columns of the model inputs named by ``input`` (one name or several), validated."""
    names = (input,) if isinstance(input, str) else tuple(input)
    bad = [n for n in names if n not in model.inputs]
    if bad or not names:
        raise InvalidParameterError("input", input, f"choose from the model's inputs {list(model.inputs)}", where)
    return tuple(model.inputs.index(n) for n in names)


@dataclass(frozen=True, eq=False)
class PiecewiseLinearGain:
    """Gains ``K_k`` on the spans ``grid``, linear between them and held at the ends: a callable
    ``span -> K`` whose form a proof can use (knots and polynomial degree 1)."""

    grid: NDArray[np.float64]
    values: NDArray[np.float64]

    knots = property(lambda self: self.grid)
    degree = 1

    def __call__(self, span: float) -> NDArray[np.float64]:
        return piecewise_linear(self.grid, self.values, float(np.clip(span, self.grid[0], self.grid[-1])))


def merge_knots(*knots: NDArray | None) -> NDArray[np.float64]:
    """The sorted union of knot arrays (None skipped)."""
    arrays = [np.asarray(k, dtype=float) for k in knots if k is not None]
    return np.unique(np.concatenate(arrays)) if arrays else np.zeros(0)


@dataclass(frozen=True)
class StateFeedback:
    """``u = -K(L) z`` on the inputs ``columns`` of an open-loop model (see the module docstring).

    ``gain_knots`` and ``gain_degree`` describe the gain's span dependence (a polynomial of that
    degree between knots; None: unknown, e.g. a user's callable) for :meth:`polynomial`.
    """

    open_loop: OpenLoop = field(repr=False)
    columns: tuple[int, ...]
    gain: Callable[[float], NDArray[np.float64]] = field(repr=False)
    description: str = ""
    gain_knots: NDArray[np.float64] | None = field(default=None, repr=False)
    gain_degree: int | None = None

    def polynomial(self) -> tuple[NDArray[np.float64], int | None]:
        """``(knots, degree)``: between knots ``A_cl = A - B_u K`` is a polynomial in the span of at
        most this degree (None: unknown)."""
        knots, degree = self.open_loop.source.polynomial()
        if degree is None or self.gain_degree is None:
            return knots, None
        return merge_knots(knots, self.gain_knots), degree + self.gain_degree

    def K(self, span: float) -> NDArray[np.float64]:
        """The gain ``(m, N)`` at ``span`` in the LPV coordinates (zeros on the gust-filter states)."""
        return self.gain(span)

    def simulation_gain(self, span: float) -> NDArray[np.float64]:
        """The gain in the coordinates of :func:`aerostate.lti.system_matrices` on the model's basis,
        ``K T^-1`` (``x = T z``): what :func:`aerostate.simulate` takes as ``controller``."""
        return self.gain(span) @ np.linalg.inv(self.open_loop.transform_matrix)

    def rate_polynomial(self, span: float) -> NDArray[np.float64]:
        """The closed loop's ``(A0, A1, A2, Aa)``: only ``A0`` changes (the gain does not depend on the rate)."""
        c = self.open_loop.rate_polynomial(span).copy()
        c[0] = state_feedback(c[0], self.open_loop.B(span)[:, self.columns], self.gain(span))
        return c

    def B(self, span: float) -> NDArray[np.float64]:
        return self.open_loop.B(span)

    def C(self, span: float) -> NDArray[np.float64]:
        return np.vstack([self.open_loop.C(span), -self.gain(span)])


@dataclass(frozen=True)
class DynamicFeedback:
    """A dynamic controller ``xc' = Ac xc + Bc y``, ``u = -(Cc xc + Dc y)``, ``y`` the measured outputs."""

    open_loop: OpenLoop = field(repr=False)
    columns: tuple[int, ...]
    rows: tuple[int, ...]
    matrices: Callable[[float], tuple[NDArray, NDArray, NDArray, NDArray]] = field(repr=False)
    order: int
    description: str = ""
    controller_degree: int = 0

    def polynomial(self) -> tuple[NDArray[np.float64], int | None]:
        """``(knots, degree)`` of the closed loop's span dependence (``B_u D_c C_y``: twice the open
        loop's degree plus the controller's)."""
        knots, degree = self.open_loop.source.polynomial()
        if degree is None:
            return knots, None
        return merge_knots(knots, self.open_loop.grid), 2 * degree + self.controller_degree

    def permutation(self) -> NDArray[np.int64]:
        """Closed-loop state order ``[z_free, xc, z_gust]`` as indices into ``[z, xc]``."""
        N, f, nc = self.open_loop.size, self.open_loop.free_states, self.order
        return np.concatenate([np.arange(f), N + np.arange(nc), np.arange(f, N)])

    def rate_polynomial(self, span: float) -> NDArray[np.float64]:
        """The closed loop's ``(A0, A1, A2, Aa)`` in the state order ``[z_free, xc, z_gust]``."""
        ol = self.open_loop
        N, nc = ol.size, self.order
        c = ol.rate_polynomial(span)
        Ac, Bc, Cc, Dc = self.matrices(span)
        out = np.zeros((4, N + nc, N + nc))
        out[1:, :N, :N] = c[1:]
        out[0] = output_feedback(c[0], ol.B(span)[:, self.columns], ol.C(span)[list(self.rows)], Ac, Bc, Cc, Dc)
        p = self.permutation()
        return out[:, p][:, :, p]

    def B(self, span: float) -> NDArray[np.float64]:
        B = np.vstack([self.open_loop.B(span), np.zeros((self.order, len(self.open_loop.inputs)))])
        return B[self.permutation()]

    def C(self, span: float) -> NDArray[np.float64]:
        ol = self.open_loop
        _, _, Cc, Dc = self.matrices(span)
        Cy = ol.C(span)[list(self.rows)]
        C = np.hstack([ol.C(span), np.zeros((len(ol.outputs), self.order))])
        U = -np.hstack([Dc @ Cy, Cc])
        return np.vstack([C, U])[:, self.permutation()]


def _state_gain(model: OpenLoop, controller: Any, m: int) -> tuple[Callable[[float], NDArray], str, Any, Any]:
    """The gain as a function of span, padded to all N states (gust-filter columns zero when given for f),
    its description, and its knots and polynomial degree between them (None: unknown)."""
    N, f = model.size, model.free_states

    def pad(K: NDArray, where: str) -> NDArray:
        K = _real_array(K)
        if K.shape == (m, f):
            K = np.hstack([K, np.zeros((m, N - f))])
        if K.shape != (m, N) or not np.all(np.isfinite(K)):
            raise InvalidParameterError("controller", f"shape {K.shape}", f"a state-feedback gain must be finite with "
                                        f"shape ({m}, {f}) (free states) or ({m}, {N}) {where}", "with_feedback")
        return K

    if isinstance(controller, PiecewiseLinearGain):
        gains = np.stack([pad(k, "per grid span") for k in controller.values])
        fn = PiecewiseLinearGain(controller.grid, gains)
        return fn, f"gains on {controller.grid.size} spans, linear between them", fn.knots, 1
    if callable(controller):
        pad(controller(float(model.grid[0])), "at every span")
        return (lambda L: pad(controller(float(L)), "at every span")), "K(span) given as a function", None, None
    K = _real_array(controller)
    grid_of_rows = K.ndim == 2 and m == 1 and K.shape[0] == model.grid.size > 1     # (K spans, N) for one input
    if K.ndim == 3 or grid_of_rows:
        if grid_of_rows:
            K = K[:, None, :]
        if K.shape[0] != model.grid.size:
            raise InvalidParameterError("controller", f"shape {K.shape}", f"gains on the grid need one per grid span "
                                        f"({model.grid.size})", "with_feedback")
        fn = PiecewiseLinearGain(model.grid, np.stack([pad(k, "per grid span") for k in K]))
        return fn, f"gains on the {model.grid.size} grid spans, linear between them", fn.knots, 1
    Kc = pad(K, "")
    return (lambda L: Kc), "a constant gain", None, 0


def _dynamic(model: OpenLoop, controller: Any, m: int, p: int):
    import control

    ctrls = list(controller) if isinstance(controller, (list, tuple)) else [controller]
    if not all(isinstance(c, control.StateSpace) for c in ctrls):
        raise InvalidParameterError("controller", type(controller).__name__, "give a control.StateSpace (or one per "
                                    "grid span)", "with_feedback")
    if len(ctrls) not in (1, model.grid.size):
        raise InvalidParameterError("controller", f"{len(ctrls)} systems", f"give one controller or one per grid span "
                                    f"({model.grid.size})", "with_feedback")
    mats = []
    for c in ctrls:
        if c.isdtime(strict=True):
            raise InvalidParameterError("controller", "discrete time", "a continuous-time controller is needed",
                                        "with_feedback")
        if (c.ninputs, c.noutputs) != (p, m):
            raise InvalidParameterError("controller", f"{c.ninputs} inputs, {c.noutputs} outputs", f"it must take the "
                                        f"{p} measurements and drive the {m} inputs", "with_feedback")
        mats.append(tuple(np.asarray(x, dtype=float) for x in (c.A, c.B, c.C, c.D)))
    if len({mm[0].shape for mm in mats}) != 1:
        raise InvalidParameterError("controller", "state dimensions differ", "controllers per grid span must have "
                                    "the same state dimension (and coordinates)", "with_feedback")
    grid = model.grid
    if len(mats) == 1:
        return (lambda L: mats[0]), mats[0][0].shape[0], "one LTI controller", 0
    stacks = tuple(np.stack([mm[i] for mm in mats]) for i in range(4))

    def at(L: float):
        return tuple(piecewise_linear(grid, x, L) for x in stacks)

    return at, mats[0][0].shape[0], f"controllers on the {grid.size} grid spans, linear between them", 1


def _real_array(K: Any) -> NDArray[np.float64]:
    """A gain as a real 2-D (or 3-D) float array; a complex, ragged or non-numeric gain is an error."""
    try:
        arr = np.asarray(K)
        if arr.dtype == object or not (np.issubdtype(arr.dtype, np.number) or arr.dtype == bool):
            raise ValueError
    except (TypeError, ValueError) as exc:
        raise InvalidParameterError("controller", f"{type(K).__name__} {str(K)[:40]!r}", "a state-feedback gain is an "
                                    "array of real numbers (m, N), gains per grid span (K, m, N), a callable "
                                    "span -> K or a control.StateSpace", "with_feedback") from exc
    if np.iscomplexobj(arr):
        if np.any(arr.imag != 0):
            raise InvalidParameterError("controller", "a complex gain", "a feedback gain must be real (its imaginary "
                                        "part would be dropped)", "with_feedback")
        arr = arr.real
    return np.atleast_2d(arr.astype(float))


def with_feedback(model: Any, controller: Any, input: str | Sequence[str] = "torque",
                  measurements: Sequence[str] | None = None) -> Any:
    """The closed loop of ``model`` with a controller on ``input`` (see the module docstring).

    Parameters
    ----------
    model : LPVModel
        The open loop.
    controller : array, callable or control.StateSpace
        State feedback ``K`` (``u = -K z``) as a constant, gains on the grid spans or
        ``span -> K``; or a ``control.StateSpace`` controller (one, or one per grid span) with
        ``measurements`` as its inputs.
    input : str or tuple of str
        The model inputs the controller drives (default ``"torque"``).
    measurements : tuple of str, optional
        Outputs of ``model`` the dynamic controller reads (required for a ``StateSpace``).

    Returns
    -------
    LPVModel
        The closed loop; its ``source`` (also ``feedback``) holds the controller. Outputs gain
        ``u_<input>``.
    """
    if not all(hasattr(model, k) for k in ("rate_polynomial", "source", "free_states", "feedback")):
        raise InvalidParameterError("model", type(model).__name__, "pass an aerostate.LPVModel", "with_feedback")
    if model.feedback is not None:
        raise InvalidParameterError("model", "a closed loop", "close the loop on the open-loop model (combine the "
                                    "controllers into one)", "with_feedback")
    cols = input_columns(model, input)
    m = len(cols)
    u_names = tuple(f"u_{model.inputs[c]}" for c in cols)
    import control

    is_dynamic = isinstance(controller, control.StateSpace) or (
        isinstance(controller, (list, tuple)) and controller and isinstance(controller[0], control.StateSpace))
    if is_dynamic:
        rows = measurement_rows(model.outputs, measurements, "with_feedback")
        mats, nc, desc, degree = _dynamic(model, controller, m, len(rows))
        fb = DynamicFeedback(model, cols, rows, mats, nc, desc, degree)
        states = tuple(model.states[:model.free_states]) + tuple(f"xc{i + 1}" for i in range(nc)) + \
            tuple(model.states[model.free_states:])
        T = np.eye(model.size + nc)
        T[np.ix_(fb.permutation(), fb.permutation())] = np.block([[model.transform_matrix, np.zeros((model.size, nc))],
                                                      [np.zeros((nc, model.size)), np.eye(nc)]])
        free = model.free_states + nc
    else:
        if measurements:
            raise InvalidParameterError("measurements", measurements, "state feedback reads the whole state; "
                                        "measurements apply to a StateSpace controller", "with_feedback")
        gain, desc, knots, degree = _state_gain(model, controller, m)
        fb = StateFeedback(model, cols, gain, desc, knots, degree)
        states, T, free = model.states, model.transform_matrix, model.free_states
    D = np.vstack([model.D, np.zeros((m, model.D.shape[1]))])
    return replace(model, source=fb, D=D, states=states, outputs=tuple(model.outputs) + u_names,
                   transform_matrix=T, free_states=free)
