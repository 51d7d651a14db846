"""The certificate SDP of one rate box, stated as structured blocks (:class:`aerostate.sdp.SDPProblem`).

What enters: an LPV model (anything with ``rate_polynomial(L)``, ``free_states`` and
``omega_ref``), a rate box, a certificate grid, a decay rate and an amplification bound (or
None: minimise it). What leaves: the SDP (:func:`build_problem`), with the rate triangle
(:func:`rate_vertices`) and the sample points (:func:`sample_points`) it is imposed at. The
generic SDP layer (:mod:`aerostate.sdp`) solves it; this module is the one statement of it.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ..errors import InvalidParameterError
from ..sdp import SDPProblem

__all__ = ["bound_blocks", "build_problem", "condition_blocks", "rate_vertices", "sample_points"]


def rate_vertices(r_lo: float, r_hi: float) -> NDArray[np.float64]:
    """Vertices ``(v1, v2)`` of a triangle containing ``{(r, r^2) : r in [r_lo, r_hi]}``.

    The chord and the two tangents at the ends bound the arc; the tangents meet at
    ``((r_lo + r_hi) / 2, r_lo r_hi)``. Coinciding vertices (a point box) appear once.

    >>> rate_vertices(0.0, 2.0).tolist()
    [[0.0, 0.0], [2.0, 4.0], [1.0, 0.0]]
    """
    r_lo, r_hi = float(r_lo), float(r_hi)
    v = [(r_lo, r_lo**2), (r_hi, r_hi**2), (0.5 * (r_lo + r_hi), r_lo * r_hi)]
    out: list[tuple[float, float]] = []
    for p in v:
        if not any(abs(p[0] - q[0]) < 1e-15 and abs(p[1] - q[1]) < 1e-15 for q in out):
            out.append(p)
    return np.asarray(out, dtype=float)


def sample_points(g: NDArray, interior: int = 1) -> list[tuple[float, int, float, list[tuple[int, int]]]]:
    """Where the LMIs of a piecewise-affine Lyapunov matrix on the grid ``g`` are imposed.

    Every grid span with each neighbouring slope, and ``interior`` points inside each interval
    (the matrix there is the affine combination of its two ends). Returns
    ``(span, k, t, slopes)``: the matrix is ``(1 - t) X_k + t X_{k+1}`` and ``slopes`` lists the
    ``(i, j)`` pairs whose ``(X_j - X_i) / (g_j - g_i)`` is ``dX/dL`` there.

    >>> [(L, k, t, sl) for L, k, t, sl in sample_points(np.array([0.0, 1.0]))]
    [(0.0, 0, 0.0, [(0, 1)]), (1.0, 1, 0.0, [(0, 1)]), (0.5, 0, 0.5, [(0, 1)])]
    """
    g = np.asarray(g, dtype=float)
    n_g = g.size
    samples = []
    for k in range(n_g):
        sl = ([(k - 1, k)] if k > 0 else []) + ([(k, k + 1)] if k < n_g - 1 else [])
        samples.append((float(g[k]), k, 0.0, sl))
    for k in range(n_g - 1):
        for t in np.arange(1, interior + 1) / (interior + 1):
            samples.append((float(g[k] + t * (g[k + 1] - g[k])), k, float(t), [(k, k + 1)]))
    return samples


def build_problem(model, rates: tuple[float, float], grid: NDArray, decay: float, gamma: float | None,
                  acceleration: float, margin: float = 1e-6, interior: int = 1, floor: float = 1.0) -> SDPProblem:
    """The certificate SDP of one rate box as structured blocks: the one statement of it.

    Both solvers (:func:`aerostate.sdp.solve_structured`, :func:`aerostate.sdp.solve_clarabel`)
    consume what it returns: the condition blocks (:func:`condition_blocks`) and the bounds
    ``I <= P_k <= gamma I`` (:func:`bound_blocks`).

    Parameters
    ----------
    model : LPVModel
        Needs ``rate_polynomial(L)`` (stacked ``A0, A1, A2, Aa``), ``free_states`` and ``omega_ref``.
    rates : (float, float)
        Rate box ``[r_lo, r_hi]`` (m/s).
    grid : array
        Certificate grid spans (m), increasing, inside the model's range.
    decay : float
        Required decay rate ``alpha`` (1/s, >= 0).
    gamma : float or None
        Bound ``I <= P <= gamma I`` (margin form), or None: minimise it (gamma form).
    acceleration : float
        Bound on ``|a|`` (m/s^2, >= 0); 0 gives constant-rate samples only.
    margin : float
        Strictness (scaled units): certified iff ``s < -margin`` (margin form); conditions
        ``<= -margin I`` (gamma form).
    interior : int
        Sample points inside each grid interval.
    floor : float
        Margin form: ``s >= -floor``.

    Returns
    -------
    SDPProblem

    Notes
    -----
    Time is measured in units of ``1 / omega_ref`` (``w``): each sample's matrices are
    ``c = model.rate_polynomial(L)[:, :f, :f] / w`` and the decay ``a_s = decay / w``. At each sample
    (every grid span with each neighbouring slope, ``interior`` points per interval with
    ``P = (1 - t) P_k + t P_{k+1}``), each rate vertex ``(v1, v2)`` and each acceleration the
    block is ``A' P_s + P_s A + 2 a_s P_s + (v1 / w) slope`` with ``A = c0 + v1 c1 + v2 c2 + a c3``
    (only the first slope when ``v1 == 0``). A term with weight ``c`` on ``P_q`` and slope
    coefficient ``d`` becomes ``B = c (A + a_s I) + (d / 2) I``.
    """
    r_lo, r_hi = _check_inputs(model, rates, grid, decay, gamma, acceleration, margin, interior, floor)
    g = np.asarray(grid, dtype=float)
    f = int(model.free_states)
    minimise = gamma is not None
    index, Bs, samples = condition_blocks(model, (r_lo, r_hi), g, decay, acceleration, int(interior))
    nl = len(index)
    I = np.eye(f)
    zeros = np.zeros((nl, f, f))
    if minimise:
        C, E = zeros, np.broadcast_to(I, (nl, f, f))
    else:
        C, E = np.broadcast_to(-float(margin) * I, (nl, f, f)), zeros
    bi, bs, bC, bE = bound_blocks(g.size, f, gamma)
    info = {"rates": (r_lo, r_hi), "decay": float(decay), "acceleration": float(acceleration),
            "omega_ref": float(model.omega_ref), "interior": int(interior), "samples": samples, "lmis": nl}
    return SDPProblem("margin" if minimise else "gamma", f, g.size, np.asarray(index, dtype=np.intp), np.asarray(Bs),
                      C, E, bi, bs, bC, bE, float(gamma) if minimise else None, float(floor) if minimise else None,
                      float(margin), g, info)


def _check_inputs(model, rates, grid, decay, gamma, acceleration, margin, interior, floor) -> tuple[float, float]:
    """Validate the arguments of :func:`build_problem`; returns the rate box."""
    where = "build_problem"
    if not all(hasattr(model, k) for k in ("rate_polynomial", "free_states", "omega_ref")):
        raise InvalidParameterError("model", type(model).__name__, "pass an aerostate LPVModel", where)
    try:
        r_lo, r_hi = (float(x) for x in rates)
    except (TypeError, ValueError) as exc:
        raise InvalidParameterError("rates", rates, "need (r_lo, r_hi)", where) from exc
    if not (np.isfinite(r_lo) and np.isfinite(r_hi) and r_lo <= r_hi):
        raise InvalidParameterError("rates", rates, "need finite r_lo <= r_hi (m/s)", where)
    g = np.asarray(grid, dtype=float)
    if g.ndim != 1 or g.size < 2 or not np.all(np.isfinite(g)) or np.any(np.diff(g) <= 0):
        raise InvalidParameterError("grid", grid, "need >= 2 increasing finite spans", where)
    if not (np.isfinite(decay) and decay >= 0):
        raise InvalidParameterError("decay", decay, "it must be finite and >= 0 (1/s)", where)
    if gamma is not None and not (np.isfinite(gamma) and gamma >= 1):
        raise InvalidParameterError("gamma", gamma, "it must be a finite bound >= 1, or None", where)
    if not (np.isfinite(acceleration) and acceleration >= 0):
        raise InvalidParameterError("acceleration", acceleration, "it must be finite and >= 0 (m/s^2)", where)
    if not (np.isfinite(margin) and margin >= 0):
        raise InvalidParameterError("margin", margin, "it must be finite and >= 0", where)
    if isinstance(interior, bool) or not isinstance(interior, (int, np.integer)) or interior < 0:
        raise InvalidParameterError("interior", interior, "it must be an integer >= 0", where)
    if not (np.isfinite(floor) and floor > 0):
        raise InvalidParameterError("floor", floor, "it must be finite and > 0", where)
    return r_lo, r_hi


def condition_blocks(model, rates: tuple[float, float], g: NDArray, decay: float, acceleration: float,
                     interior: int) -> tuple[list, list, int]:
    """The condition blocks ``A' P_s + P_s A + 2 a_s P_s + (v1 / w) slope`` of every sample, rate
    vertex and acceleration (see :func:`build_problem`): ``(index pairs, B pairs, sample count)``."""
    f = int(model.free_states)
    w = float(model.omega_ref)
    verts = rate_vertices(*rates)
    accs = (0.0,) if acceleration == 0 else (-float(acceleration), float(acceleration))
    a_s = float(decay) / w
    I = np.eye(f)
    samples = sample_points(g, interior)
    index, Bs = [], []
    for L, k, t, sl in samples:
        c = np.asarray(model.rate_polynomial(L), dtype=float)[:, :f, :f] / w
        weights = {k: 1.0} if t == 0 else {k: 1.0 - t, k + 1: t}
        for v1, v2 in verts:
            for a in accs:
                A = c[0] + v1 * c[1] + v2 * c[2] + a * c[3]
                for i, j in (sl if v1 != 0 else sl[:1]):
                    d = (v1 / w) / (g[j] - g[i])
                    coef_d = {i: -d, j: d}
                    qs = sorted(set(weights) | set(coef_d))
                    if len(qs) > 2:  # cannot happen for these samples
                        raise AssertionError("a block with more than two grid spans")
                    terms = [(q, weights.get(q, 0.0) * (A + a_s * I) + 0.5 * coef_d.get(q, 0.0) * I) for q in qs]
                    if len(terms) == 1:
                        terms.append((-1, np.zeros((f, f))))
                    index.append([terms[0][0], terms[1][0]])
                    Bs.append([terms[0][1], terms[1][1]])
    return index, Bs, len(samples)


def bound_blocks(n_g: int, f: int, gamma: float | None) -> tuple[NDArray, NDArray, NDArray, NDArray]:
    """The bounds ``P_k >= I`` and ``P_k <= gamma I`` (margin form) or ``<= t I`` (gamma form) as
    ``(grid index, sign, C, E)`` per block."""
    I = np.eye(f)
    bi = np.repeat(np.arange(n_g), 2)
    bs = np.tile([1, -1], n_g)
    bC = np.empty((2 * n_g, f, f))
    bE = np.zeros((2 * n_g, f, f))
    bC[0::2] = -I
    if gamma is not None:
        bC[1::2] = float(gamma) * I
    else:
        bC[1::2] = 0.0
        bE[1::2] = I
    return bi, bs, bC, bE
