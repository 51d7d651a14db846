"""A structured interior-point solver for the rate-limit certificate SDPs, and its Clarabel reference.

The certificates of :mod:`aerostate.lmi` solve one semidefinite program per rate box
(docs/lpv.md section 2). With one symmetric ``f x f`` matrix ``P_k`` per certificate grid
span and one scalar ``s``, every constraint block is

    F_b(x) = C_b - sum_q (B_bq' P_q + P_q B_bq) + s E_b   >= 0,

with at most two ``P_q`` per block. :func:`build_problem` states exactly the SDP that
``aerostate.lmi._solve`` builds as such blocks (:class:`SDPProblem`); :func:`solve_clarabel`
states it in cvxpy and solves it with Clarabel (the reference); :func:`solve_structured`
solves it with a primal-dual interior-point method on the homogeneous self-dual
embedding (Nesterov-Todd scaling per block, Mehrotra predictor-corrector) whose Newton
systems are reduced to the Schur complement ``M`` on the unknowns ``(svec P_k, s)``. ``M``
is formed from Kronecker-structured products of ``f x f`` matrices (numpy stacks, one
matrix product per pair of grid spans), is block tridiagonal in the grid spans with one
dense border row for ``s``, and is factorised by a block Cholesky.
docs/sdp-solver.md describes the method, the measurements behind the design and its limits.

Both solvers return an :class:`SDPResult`. Nothing here falls back from one solver to the
other: a caller that wants a fallback looks at ``status`` and says so.
"""

from __future__ import annotations

import logging
import math
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from scipy.linalg.lapack import dpotrf as _potrf
from scipy.linalg.lapack import dtrtrs as _trtrs

from aerostate.errors import InvalidParameterError
from aerostate.threads import blas_threads

__all__ = [
    "FORMS",
    "STATUSES",
    "SDPProblem",
    "SDPResult",
    "build_problem",
    "solve_clarabel",
    "solve_structured",
]

log = logging.getLogger(__name__)

#: ``"margin"``: minimise ``s`` with every condition ``<= s I``, ``I <= P_k <= gamma I`` and
#: ``s >= -floor``; ``"gamma"``: minimise ``t`` with ``I <= P_k <= t I`` and every condition
#: ``<= -margin I``.
FORMS = ("margin", "gamma")
#: Statuses of :class:`SDPResult`.
STATUSES = ("optimal", "infeasible", "failed", "stopped")

_SQRT2 = math.sqrt(2.0)
#: Iterations without a better usable iterate after which the best one is returned.
_STALL = 6
#: A step shorter than this, once a usable iterate exists, ends the solve with that iterate.
_TINY_STEP = 1e-2
#: Relative diagonal shifts of M tried in turn when its Cholesky fails; the refinement steps
#: correct the solutions against the unshifted system.
_SHIFTS = (0.0, 1e-12, 1e-10, 1e-8)


# --------------------------------------------------------------------------------------
# Problem data
# --------------------------------------------------------------------------------------

def _frozen(a: NDArray) -> NDArray:
    a = np.array(a, copy=True)
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class SDPProblem:
    """The certificate SDP as structured blocks (built by :func:`build_problem`).

    The unknowns are ``g`` symmetric ``f x f`` matrices ``P_0 .. P_{g-1}`` and one scalar
    (``s`` in the margin form, ``t`` in the gamma form); the objective is to minimise the
    scalar.

    Attributes
    ----------
    form : {"margin", "gamma"}
        See :data:`FORMS`.
    f, g : int
        Order of the matrices and number of them (certificate grid spans).
    index : ndarray of int, (nl, 2)
        The variables ``q`` of the two terms of each condition block (``-1``: no term).
    B : ndarray, (nl, 2, f, f)
        ``B_bq`` of the terms: block ``b`` is
        ``C[b] - sum_j (B[b, j]' P[index[b, j]] + P[index[b, j]] B[b, j]) + scalar * E[b] >= 0``.
    C, E : ndarray, (nl, f, f)
        Constant and scalar coefficient of each condition block (symmetric).
    bound_index, bound_sign : ndarray of int, (nd,)
        Bound blocks ``bound_sign * P[bound_index] + bound_C + scalar * bound_E >= 0``
        (``+1``: a lower bound ``P >= -bound_C``; ``-1``: an upper bound). Every ``P_k``
        needs at least one of each (the solvers rely on a bounded ``P``).
    bound_C, bound_E : ndarray, (nd, f, f)
    gamma : float or None
        The bound ``gamma`` of the margin form (None in the gamma form).
    floor : float or None
        Margin form: the constraint ``s >= -floor``; None in the gamma form.
    margin : float
        Strictness: the margin form certifies iff ``s < -margin``; the gamma form imposes
        ``<= -margin I`` (already in ``C``).
    grid : ndarray (g,), optional
        Grid spans (m) of the ``P_k`` (metadata).
    info : dict
        Metadata: rates, decay, acceleration, omega_ref, sample and block counts.
    """

    form: str
    f: int
    g: int
    index: NDArray[np.intp]
    B: NDArray[np.float64]
    C: NDArray[np.float64]
    E: NDArray[np.float64]
    bound_index: NDArray[np.intp]
    bound_sign: NDArray[np.intp]
    bound_C: NDArray[np.float64]
    bound_E: NDArray[np.float64]
    gamma: float | None
    floor: float | None
    margin: float
    grid: NDArray[np.float64] | None = None
    info: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        where = "SDPProblem"

        def bad(name: str, value, allowed: str):
            raise InvalidParameterError(name, value, allowed, where)

        if self.form not in FORMS:
            bad("form", self.form, f"choose one of {FORMS}")
        for name in ("f", "g"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
                bad(name, v, "it must be an integer >= 1")
            object.__setattr__(self, name, int(v))
        f, g = self.f, self.g
        try:
            index = np.asarray(self.index)
            B = np.asarray(self.B, dtype=float)
            C = np.asarray(self.C, dtype=float)
            E = np.asarray(self.E, dtype=float)
            bi = np.asarray(self.bound_index)
            bs = np.asarray(self.bound_sign)
            bC = np.asarray(self.bound_C, dtype=float)
            bE = np.asarray(self.bound_E, dtype=float)
        except (TypeError, ValueError) as exc:
            raise InvalidParameterError("problem data", "arrays", f"numeric arrays needed ({exc})", where) from exc
        nl = index.shape[0] if index.ndim == 2 else -1
        if index.ndim != 2 or index.shape[1] != 2 or not np.issubdtype(index.dtype, np.integer):
            bad("index", index.shape, "need an integer array of shape (blocks, 2)")
        if nl < 1:
            bad("index", index.shape, "need at least one condition block")
        if B.shape != (nl, 2, f, f):
            bad("B", B.shape, f"need shape {(nl, 2, f, f)}")
        for name, a in (("C", C), ("E", E)):
            if a.shape != (nl, f, f):
                bad(name, a.shape, f"need shape {(nl, f, f)}")
        if np.any(index < -1) or np.any(index >= g):
            bad("index", index.min() if np.any(index < -1) else index.max(), f"variables are -1 (none) or 0..{g - 1}")
        nd = bi.shape[0] if bi.ndim == 1 else -1
        if bi.ndim != 1 or not np.issubdtype(bi.dtype, np.integer) or (bi.size and (bi.min() < 0 or bi.max() >= g)):
            bad("bound_index", bi, f"need a 1-d integer array of variables 0..{g - 1}")
        if bs.shape != (nd,) or not np.all(np.isin(bs, (-1, 1))):
            bad("bound_sign", bs, "need one +1 (lower) or -1 (upper) per bound block")
        for name, a in (("bound_C", bC), ("bound_E", bE)):
            if a.shape != (nd, f, f):
                bad(name, a.shape, f"need shape {(nd, f, f)}")
        for name, a in (("B", B), ("C", C), ("E", E), ("bound_C", bC), ("bound_E", bE)):
            if not np.all(np.isfinite(a)):
                bad(name, "non-finite entries", "all entries must be finite")
        for name, a in (("C", C), ("E", E), ("bound_C", bC), ("bound_E", bE)):
            if a.size and np.max(np.abs(a - np.swapaxes(a, -1, -2))) > 1e-12 * max(1.0, np.max(np.abs(a))):
                bad(name, "non-symmetric blocks", "constant and scalar coefficients must be symmetric")
        for k in range(g):
            if not (np.any((bi == k) & (bs > 0)) and np.any((bi == k) & (bs < 0))):
                bad("bound_index", f"P_{k}", "every P_k needs a lower and an upper bound block")
        if not (np.isfinite(self.margin) and self.margin >= 0):
            bad("margin", self.margin, "it must be finite and >= 0")
        if self.form == "margin":
            if self.floor is None or not (np.isfinite(self.floor) and self.floor > 0):
                bad("floor", self.floor, "the margin form needs a finite floor > 0")
            if self.gamma is None or not (np.isfinite(self.gamma) and self.gamma >= 1):
                bad("gamma", self.gamma, "the margin form needs a finite gamma >= 1")
        else:
            if self.floor is not None:
                bad("floor", self.floor, "the gamma form has no floor (pass None)")
            if self.gamma is not None:
                bad("gamma", self.gamma, "the gamma form minimises gamma (pass None)")
            if not np.any(bE != 0):
                bad("bound_E", "all zero", "the gamma form bounds P by the scalar t (some bound_E != 0)")
        grid = None if self.grid is None else np.asarray(self.grid, dtype=float)
        if grid is not None and (grid.shape != (g,) or np.any(np.diff(grid) <= 0)):
            bad("grid", grid, f"need {g} increasing spans")
        for name, a in (("index", index.astype(np.intp)), ("B", B), ("C", C), ("E", E),
                        ("bound_index", bi.astype(np.intp)), ("bound_sign", bs.astype(np.intp)),
                        ("bound_C", bC), ("bound_E", bE)):
            object.__setattr__(self, name, _frozen(a))
        if grid is not None:
            object.__setattr__(self, "grid", _frozen(grid))
        object.__setattr__(self, "margin", float(self.margin))
        object.__setattr__(self, "info", dict(self.info))

    @property
    def blocks(self) -> int:
        """Number of condition blocks (LMIs) ``nl``."""
        return int(self.index.shape[0])

    @property
    def variables(self) -> int:
        """Number of scalar unknowns, ``g f (f + 1) / 2 + 1``."""
        return self.g * self.f * (self.f + 1) // 2 + 1

    def congruence(self, D: NDArray) -> SDPProblem:
        """The same SDP in the variables ``Q_k = D^-1 P_k D^-1`` (``D`` diagonal, > 0).

        Every block is multiplied by ``D^-1`` on both sides (an equivalent LMI), so the optimal
        scalar is unchanged and ``P_k = D Q_k D``. A deliberately ill-scaled version of a
        problem, for testing.
        """
        d = np.asarray(D, dtype=float)
        if d.shape != (self.f,) or not np.all(np.isfinite(d)) or np.any(d <= 0):
            raise InvalidParameterError("D", D, f"need {self.f} finite positive diagonal entries",
                                        "SDPProblem.congruence")
        di = 1.0 / d
        cong = di[:, None] * di[None, :]
        # D^-1 (B' D Q D + D Q D B) D^-1 = Bt' Q + Q Bt with Bt = D B D^-1
        Bt = d[:, None] * self.B * di[None, :]
        from dataclasses import replace

        return replace(self, B=Bt, C=self.C * cong, E=self.E * cong, bound_C=self.bound_C * cong,
                       bound_E=self.bound_E * cong, info={**self.info, "congruence": d.tolist()})


def _rate_vertices(r_lo: float, r_hi: float) -> NDArray[np.float64]:
    """Vertices ``(v1, v2)`` of the triangle containing ``{(r, r^2)}`` (as :func:`aerostate.lmi.rate_vertices`)."""
    v = [(r_lo, r_lo**2), (r_hi, r_hi**2), (0.5 * (r_lo + r_hi), r_lo * r_hi)]
    out: list[tuple[float, float]] = []
    for p in v:
        if not any(abs(p[0] - q[0]) < 1e-15 and abs(p[1] - q[1]) < 1e-15 for q in out):
            out.append(p)
    return np.asarray(out, dtype=float)


def build_problem(model, rates: tuple[float, float], grid: NDArray, decay: float, gamma: float | None,
                  acceleration: float, margin: float = 1e-6, interior: int = 1, floor: float = 1.0) -> SDPProblem:
    """The SDP of ``aerostate.lmi._solve`` for one rate box, as structured blocks.

    Parameters
    ----------
    model : LPVModel
        Needs ``_coeffs(L)`` (stacked ``A0, A1, A2, Aa``), ``free_states`` and ``omega_ref``.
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
    ``c = model._coeffs(L)[:, :f, :f] / w`` and the decay ``a_s = decay / w``. At each sample
    (every grid span with each neighbouring slope, ``interior`` points per interval with
    ``P = (1 - t) P_k + t P_{k+1}``), each rate vertex ``(v1, v2)`` and each acceleration the
    block is ``A' P_s + P_s A + 2 a_s P_s + (v1 / w) slope`` with ``A = c0 + v1 c1 + v2 c2 + a c3``
    (only the first slope when ``v1 == 0``). A term with weight ``c`` on ``P_q`` and slope
    coefficient ``d`` becomes ``B = c (A + a_s I) + (d / 2) I``.
    """
    where = "build_problem"
    if not all(hasattr(model, k) for k in ("_coeffs", "free_states", "omega_ref")):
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
    f = int(model.free_states)
    w = float(model.omega_ref)
    n_g = g.size
    minimise = gamma is not None
    verts = _rate_vertices(r_lo, r_hi)
    accs = (0.0,) if acceleration == 0 else (-float(acceleration), float(acceleration))
    a_s = float(decay) / w
    I = np.eye(f)
    samples = []  # (span, k_left, weight of P_{k+1}, slopes as (k_lo, k_hi) pairs), as _solve
    for k in range(n_g):
        sl = ([(k - 1, k)] if k > 0 else []) + ([(k, k + 1)] if k < n_g - 1 else [])
        samples.append((g[k], k, 0.0, sl))
    for k in range(n_g - 1):
        for t in np.arange(1, interior + 1) / (interior + 1):
            samples.append((g[k] + t * (g[k + 1] - g[k]), k, float(t), [(k, k + 1)]))
    index, Bs = [], []
    for L, k, t, sl in samples:
        c = np.asarray(model._coeffs(L), dtype=float)[:, :f, :f] / w
        weights = {k: 1.0} if t == 0 else {k: 1.0 - t, k + 1: t}
        for v1, v2 in verts:
            for a in accs:
                A = c[0] + v1 * c[1] + v2 * c[2] + a * c[3]
                for i, j in (sl if v1 != 0 else sl[:1]):
                    d = (v1 / w) / (g[j] - g[i])
                    coef = dict(weights)
                    coef_d = {i: -d, j: d}
                    qs = sorted(set(coef) | set(coef_d))
                    if len(qs) > 2:  # cannot happen for these samples
                        raise AssertionError("a block with more than two grid spans")
                    terms = [(q, coef.get(q, 0.0) * (A + a_s * I) + 0.5 * coef_d.get(q, 0.0) * I) for q in qs]
                    if len(terms) == 1:
                        terms.append((-1, np.zeros((f, f))))
                    index.append([terms[0][0], terms[1][0]])
                    Bs.append([terms[0][1], terms[1][1]])
    nl = len(index)
    zeros = np.zeros((nl, f, f))
    if minimise:
        C, E = zeros, np.broadcast_to(I, (nl, f, f))
    else:
        C, E = np.broadcast_to(-float(margin) * I, (nl, f, f)), zeros
    bi = np.repeat(np.arange(n_g), 2)
    bs = np.tile([1, -1], n_g)
    bC = np.empty((2 * n_g, f, f))
    bE = np.zeros((2 * n_g, f, f))
    bC[0::2] = -I
    if minimise:
        bC[1::2] = float(gamma) * I
    else:
        bC[1::2] = 0.0
        bE[1::2] = I
    info = {"rates": (r_lo, r_hi), "decay": float(decay), "acceleration": float(acceleration),
            "omega_ref": w, "interior": int(interior), "samples": len(samples), "lmis": nl}
    return SDPProblem("margin" if minimise else "gamma", f, n_g, np.asarray(index, dtype=np.intp), np.asarray(Bs),
                      C, E, bi, bs, bC, bE, float(gamma) if minimise else None, float(floor) if minimise else None,
                      float(margin), g, info)


# --------------------------------------------------------------------------------------
# Result
# --------------------------------------------------------------------------------------

@dataclass(frozen=True, eq=False)
class SDPResult:
    """Outcome of :func:`solve_structured` or :func:`solve_clarabel`.

    Attributes
    ----------
    status : str
        ``"optimal"`` (solved to tolerance), ``"infeasible"`` (gamma form: no ``P`` satisfies
        the conditions), ``"failed"`` (no reliable answer: see ``message``) or ``"stopped"``
        (an early termination settled the verdict).
    verdict : str or None
        ``"certified"`` / ``"not certified"``: margin form, optimal ``s < -margin`` or an
        early stop (``accept`` passed, resp. the dual bound exceeded ``stop_above``); gamma
        form, optimal (``value`` is the smallest bound) resp. infeasible or stopped above
        ``stop_above``. None when failed.
    value : float
        Objective at the returned point (``s`` or ``t``); NaN if none.
    P : ndarray (g, f, f) or None
        The Lyapunov matrices of the returned point.
    dual_bound : float
        A lower bound on the optimal objective from a dual point made exactly feasible
        (its residual moved into the bound blocks' multipliers); ``-inf`` if none.
    iterations : int
    wall_time : float
        Seconds, including setup (for Clarabel: the cvxpy compilation).
    message : str
    solver : str
        ``"structured"`` or ``"clarabel"``.
    primal_residual : float
        At the returned point: the largest violation ``max(0, -lambda_min(F_b))`` of a block
        relative to ``1 + |C_b|_2`` (the same measure for both solvers; NaN without a point).
    gap : float
        Duality gap (structured: ``<S, Z>`` of the returned iterate; Clarabel: value minus
        ``dual_bound``); NaN if unknown.
    """

    status: str
    verdict: str | None
    value: float
    P: NDArray[np.float64] | None
    dual_bound: float
    iterations: int
    wall_time: float
    message: str = ""
    solver: str = ""
    primal_residual: float = np.nan
    gap: float = np.nan

    def __post_init__(self) -> None:
        if self.status not in STATUSES:
            raise InvalidParameterError("status", self.status, f"one of {STATUSES}", "SDPResult")


# --------------------------------------------------------------------------------------
# Shared helpers
# --------------------------------------------------------------------------------------

def _svec_index(f: int) -> tuple[NDArray, NDArray, NDArray]:
    iu, ju = np.triu_indices(f)
    scale = np.where(iu == ju, 1.0, _SQRT2)
    return iu, ju, scale


def _all_blocks(problem: SDPProblem) -> tuple[NDArray, NDArray, NDArray, NDArray, int]:
    """Uniform ``(index, B, C, E)`` of every block: conditions, bounds, and the floor ``(s + floor) I >= 0``."""
    f = problem.f
    I = np.eye(f)
    nd = problem.bound_index.size
    idx = [problem.index, np.stack([problem.bound_index, np.full(nd, -1)], axis=1)]
    Bb = np.zeros((nd, 2, f, f))
    Bb[:, 0] = -0.5 * problem.bound_sign[:, None, None] * I
    B = [problem.B, Bb]
    C = [problem.C, problem.bound_C]
    E = [problem.E, problem.bound_E]
    if problem.form == "margin":
        idx.append(np.array([[-1, -1]]))
        B.append(np.zeros((1, 2, f, f)))
        C.append(problem.floor * I[None])
        E.append(I[None])
    idx = np.concatenate(idx).astype(np.intp)
    B = np.concatenate(B)
    # two terms on the same variable become one
    same = (idx[:, 0] == idx[:, 1]) & (idx[:, 0] >= 0)
    if np.any(same):
        B = B.copy()
        B[same, 0] += B[same, 1]
        B[same, 1] = 0.0
        idx = idx.copy()
        idx[same, 1] = -1
    # an empty first slot with a used second slot: swap
    swap = (idx[:, 0] < 0) & (idx[:, 1] >= 0)
    if np.any(swap):
        idx[swap] = idx[swap][:, ::-1]
        B[swap] = B[swap][:, ::-1]
    return idx, B, np.concatenate(C), np.concatenate(E), problem.blocks


def _dual_bound(problem: SDPProblem, idx: NDArray, C: NDArray, E: NDArray, Z: NDArray, GtZ_P: NDArray,
                n_cond: int) -> float:
    """A lower bound on the optimum from a PSD dual point ``Z`` (any positive scaling).

    ``GtZ_P`` (g, f, f) is the residual of dual feasibility in the ``P`` components
    (the ``P`` part of ``G' Z``, ``sum`` over terms of ``B Z_b + Z_b B'``, which must vanish). Its
    positive part is added to a lower bound block's multiplier of the same ``P_k`` and its
    negative part to an upper bound block's (they enter the adjoint with sign ``+1`` and
    ``-1``), which makes the ``P`` components exactly feasible; then ``Z`` is normalised so
    that the scalar's component equals the objective's (1) and the dual objective
    ``-sum <C_b, Z_b>`` is a valid lower bound (weak duality).
    """
    if not np.all(np.isfinite(Z)) or not np.all(np.isfinite(GtZ_P)):
        return -np.inf
    Z = Z.copy()
    w, U = np.linalg.eigh(0.5 * (GtZ_P + np.swapaxes(GtZ_P, 1, 2)))
    pos = np.einsum("kij,kj,klj->kil", U, np.maximum(w, 0.0), U)
    neg = np.einsum("kij,kj,klj->kil", U, np.maximum(-w, 0.0), U)
    bi, bs = problem.bound_index, problem.bound_sign
    for k in range(problem.g):
        lo = n_cond + int(np.flatnonzero((bi == k) & (bs > 0))[0])
        hi = n_cond + int(np.flatnonzero((bi == k) & (bs < 0))[0])
        # in G'Z a lower bound block enters P_k as -Z_lo, an upper one as +Z_hi: adding R+ to Z_lo and
        # R- to Z_hi (R = R+ - R-, both PSD) removes the residual R and keeps Z PSD
        Z[lo] += pos[k]
        Z[hi] += neg[k]
    sigma = float(np.einsum("bij,bij->", E, Z))
    if not sigma > 0:
        return -np.inf
    return -float(np.einsum("bij,bij->", C, Z)) / sigma


# --------------------------------------------------------------------------------------
# Clarabel reference
# --------------------------------------------------------------------------------------

def solve_clarabel(problem: SDPProblem, **settings) -> SDPResult:
    """Solve the SDP with cvxpy and Clarabel (the reference path).

    The blocks are stated as numpy linear maps of the vectorised ``P_k`` (one affine cvxpy
    expression per block, as ``aerostate.lmi._solve`` does).

    Parameters
    ----------
    problem : SDPProblem
    **settings
        Passed to Clarabel through ``cvxpy.Problem.solve``.

    Returns
    -------
    SDPResult
        ``"optimal"`` (Clarabel's optimal or reduced-accuracy optimal status, noted in
        ``message``), ``"infeasible"`` or ``"failed"`` (``SolverError`` or any other status).
        ``dual_bound`` comes from Clarabel's multipliers made exactly feasible.
    """
    import cvxpy as cp

    if not isinstance(problem, SDPProblem):
        raise InvalidParameterError("problem", type(problem).__name__, "pass an SDPProblem", "solve_clarabel")
    t0 = time.perf_counter()
    f, g = problem.f, problem.g
    iu, ju, scale = _svec_index(f)
    m = iu.size
    # vec (row-major) of the symmetric matrix with svec p: S p
    S = np.zeros((f * f, m))
    S[iu * f + ju, np.arange(m)] = 1.0 / scale
    S[ju * f + iu, np.arange(m)] = 1.0 / scale
    p = cp.Variable((g, m))
    s = cp.Variable()
    idx, B, C, E, n_cond = _all_blocks(problem)
    I = np.eye(f)

    def mat(expr):
        M = cp.reshape(expr, (f, f), order="C")
        return 0.5 * (M + M.T)

    cons = []
    for b in range(idx.shape[0]):
        expr = C[b].ravel() + (s * E[b].ravel() if np.any(E[b]) else 0)
        for j in range(2):
            q = idx[b, j]
            if q < 0:
                continue
            # row-major vec(B'P + PB) = (kron(B', I) + kron(I, B')) vec(P)
            K = (np.kron(B[b, j].T, I) + np.kron(I, B[b, j].T)) @ S
            expr = expr - K @ p[q]
        if problem.form == "margin" and b == idx.shape[0] - 1:
            cons.append(s >= -problem.floor)  # the floor block, stated as a scalar inequality
        else:
            cons.append(mat(expr) >> 0)
    prob = cp.Problem(cp.Minimize(s), cons)
    try:
        with warnings.catch_warnings(record=True) as caught:  # cvxpy's "may be inaccurate": in the status
            warnings.simplefilter("always")
            prob.solve(solver=cp.CLARABEL, **settings)
        for w in caught:
            if not (issubclass(w.category, UserWarning) and "inaccurate" in str(w.message)):
                warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    except cp.error.SolverError as exc:
        return SDPResult("failed", None, np.nan, None, -np.inf, 0, time.perf_counter() - t0,
                         f"Clarabel raised: {exc}", "clarabel")
    st = prob.status
    iters = int(getattr(prob.solver_stats, "num_iters", 0) or 0)
    wall = time.perf_counter() - t0
    if st in (cp.INFEASIBLE, cp.INFEASIBLE_INACCURATE):
        return SDPResult("infeasible", "not certified", np.nan, None, np.inf, iters, wall,
                         f"Clarabel status {st}", "clarabel")
    if st not in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE) or p.value is None or s.value is None:
        return SDPResult("failed", None, np.nan, None, -np.inf, iters, wall, f"Clarabel status {st}", "clarabel")
    P = _smat(np.asarray(p.value), iu, ju, scale, f)
    val = float(s.value)
    # dual bound from Clarabel's multipliers (floor: a scalar multiplier times I/f on the f x f floor block)
    try:
        Z = np.empty_like(C)
        for b, con in enumerate(cons):
            dv = con.dual_value
            if problem.form == "margin" and b == idx.shape[0] - 1:
                Z[b] = float(dv) * I / f
            else:
                Z[b] = np.asarray(dv, dtype=float).reshape(f, f)
        GtZ = _adjoint_P(idx, B, Z, g, f)
        bound = _dual_bound(problem, idx, C, E, Z, GtZ, n_cond)
    except (TypeError, ValueError):
        bound = -np.inf
    res = _primal_residual(idx, B, C, E, P, val, f)
    verdict = _verdict(problem, val)
    msg = "" if st == cp.OPTIMAL else f"Clarabel status {st} (reduced accuracy)"
    return SDPResult("optimal", verdict, val, P, bound, iters, wall, msg, "clarabel", res, val - bound)


def _verdict(problem: SDPProblem, value: float) -> str:
    if problem.form == "margin":
        return "certified" if value < -problem.margin else "not certified"
    return "certified"


def _smat(v: NDArray, iu, ju, scale, f: int) -> NDArray:
    out = np.zeros(v.shape[:-1] + (f, f))
    x = v / scale
    out[..., iu, ju] = x
    out[..., ju, iu] = x
    return out


def _adjoint_P(idx, B, Z, g: int, f: int) -> NDArray:
    """``sum over terms on P_q`` of ``B Z_b + Z_b B'`` (the ``P`` part of ``G' Z``), shape (g, f, f)."""
    out = np.zeros((g + 1, f, f))
    for j in range(2):
        T = B[:, j] @ Z
        np.add.at(out, np.where(idx[:, j] >= 0, idx[:, j], g), T + np.swapaxes(T, 1, 2))
    return out[:g]


def _primal_residual(idx, B, C, E, P, s, f) -> float:
    """Largest violation ``max(0, -lambda_min(F_b))`` relative to ``1 + |C_b|`` at ``(P, s)``."""
    F = _blocks_at(idx, B, C, E, P, s)
    lam = np.linalg.eigvalsh(F)[:, 0]
    return float(np.max(np.maximum(-lam, 0.0) / (1.0 + np.linalg.norm(C, axis=(1, 2), ord=2))))


def _blocks_at(idx, B, C, E, P, s) -> NDArray:
    f = P.shape[-1]
    Pe = np.concatenate([P, np.zeros((1, f, f))])
    F = C + s * E
    for j in range(2):
        T = np.swapaxes(B[:, j], 1, 2) @ Pe[idx[:, j]]
        F = F - (T + np.swapaxes(T, 1, 2))
    return F


# --------------------------------------------------------------------------------------
# Structured interior-point method
# --------------------------------------------------------------------------------------

class _Kernel:
    """The linear maps of one problem: ``G x``, ``G' Z`` and the Schur complement ``G' (V (x) V) G``.

    Conic form (as CVXOPT's ``conelp``): minimise ``c' x`` subject to ``G x + S = h``,
    ``S >= 0`` blockwise, with ``x = (svec P_0, ..., svec P_{g-1}, s)``, ``h_b = C_b`` and
    ``G_b x = sum_q (B_bq' P_q + P_q B_bq) - s E_b``.
    """

    def __init__(self, problem: SDPProblem) -> None:
        idx, B, C, E, n_cond = _all_blocks(problem)
        f, g = problem.f, problem.g
        self.f, self.g = f, g
        self.iu, self.ju, self.scale = _svec_index(f)
        self.m = m = self.iu.size
        self.n = g * m + 1
        self.idx, self.B, self.C, self.E, self.n_cond = idx, B, C, E, n_cond
        self.Bt = np.swapaxes(B, 2, 3).copy()
        self.nb = nb = idx.shape[0]
        self.withE = np.flatnonzero(np.any(E != 0, axis=(1, 2)))
        self.degree = nb * f
        # scatter of the 2 nb terms onto the variables (row g collects the empty terms)
        flat = np.where(idx >= 0, idx, g).ravel()
        self.onehot = np.zeros((g + 1, 2 * nb))
        self.onehot[flat, np.arange(2 * nb)] = 1.0
        self.onehot = self.onehot[:g]
        self.term_q = idx
        # pairs of terms within a block, oriented so that the row variable <= the column variable
        pairs = []
        for b in range(nb):
            terms = [j for j in (0, 1) if idx[b, j] >= 0]
            for ia, a in enumerate(terms):
                for c in terms[ia:]:
                    qa, qc = int(idx[b, a]), int(idx[b, c])
                    pairs.append((qa, qc, b, a, c) if qa <= qc else (qc, qa, b, c, a))
        pairs.sort()
        pr = np.array(pairs, dtype=np.intp).reshape(-1, 5)
        self.pair_block = pr[:, 2]
        self.B1 = B[pr[:, 2], pr[:, 3]]
        self.B2T = self.Bt[pr[:, 2], pr[:, 4]]
        keys = pr[:, :2]
        self.targets = []  # (row q, col q, slice of pairs)
        start = 0
        for i in range(1, len(pairs) + 1):
            if i == len(pairs) or tuple(keys[i]) != tuple(keys[start]):
                self.targets.append((int(keys[start, 0]), int(keys[start, 1]), slice(start, i)))
                start = i
        self.tridiagonal = all(c - r <= 1 for r, c, _ in self.targets)
        # flat indices (i, j) and (j, i) of the svec entries, and the svec weights (see schur)
        i, j = self.iu, self.ju
        self.ij, self.ji = i * f + j, j * f + i
        cvec = np.where(i == j, 0.5, 1.0 / _SQRT2)
        self.cc2 = 2.0 * cvec[:, None] * cvec[None, :]
        self.c = np.zeros(self.n)
        self.c[-1] = 1.0
        self.hnorm = np.linalg.norm(C, axis=(1, 2))

    # -- vectors ------------------------------------------------------------------
    def smat(self, v: NDArray) -> NDArray:
        return _smat(v, self.iu, self.ju, self.scale, self.f)

    def svec(self, X: NDArray) -> NDArray:
        return X[..., self.iu, self.ju] * self.scale

    def G(self, x: NDArray) -> NDArray:
        """``G x`` as a stack (nb, f, f)."""
        f, g = self.f, self.g
        Pe = np.concatenate([self.smat(x[:-1].reshape(g, self.m)), np.zeros((1, f, f))])
        out = -x[-1] * self.E
        for j in range(2):
            T = self.Bt[:, j] @ Pe[np.where(self.idx[:, j] >= 0, self.idx[:, j], g)]
            out = out + T + np.swapaxes(T, 1, 2)
        return out

    def Gt_P(self, Z: NDArray) -> NDArray:
        """The ``P`` part of ``G' Z`` as matrices (g, f, f)."""
        f = self.f
        T = self.B @ Z[:, None]  # (nb, 2, f, f): B_bj Z_b
        T = T + np.swapaxes(T, 2, 3)
        return (self.onehot @ T.reshape(2 * self.nb, f * f)).reshape(self.g, f, f)

    def Gt(self, Z: NDArray) -> tuple[NDArray, NDArray]:
        """``G' Z`` as a vector, and its ``P`` part as matrices."""
        GP = self.Gt_P(Z)
        return np.concatenate([self.svec(GP).ravel(), [-np.einsum("bij,bij->", self.E, Z)]]), GP

    # -- Schur complement ---------------------------------------------------------
    def schur(self, V: NDArray) -> NDArray:
        """``M = G' (V (x) V) G``: ``sum_b <G_b e_i, V_b (G_b e_j) V_b>``.

        For terms ``B1`` (row variable) and ``B2`` (column variable) of one block, the map
        ``P -> B1 Y + Y B1'`` with ``Y = V (B2' P + P B2) V`` is, on column-major ``vec``,
        ``V (x) U + U (x) V + Q2' (x) Q1 + Q1 (x) Q2'`` with ``Q1 = B1 V``, ``Q2' = V B2'``,
        ``U = B1 V B2'``; on the symmetric subspace ``S' (X (x) Y) S = S' (Y (x) X) S``, so
        the (q, q') block of ``M`` is ``2 S' (sum V (x) U + Q1 (x) Q2') S``, entry
        ``((i,j), (k,l))`` of ``S' (X (x) Y) S`` being
        ``c_ij c_kl (Y_ik X_jl + Y_il X_jk + Y_jk X_il + Y_jl X_ik)``. The sums over all pairs
        of a (q, q') target are one matrix product ``T = sum_t vec(Y_t) vec(X_t)'``
        ((f^2 x pairs) by (pairs x f^2), entries ``T[(i,k), (j,l)]``); one transposed copy
        puts it in the order ``[(i,j), (k,l)]``, and the four terms are two column and two
        row selections.
        """
        f, m = self.f, self.m
        Vp = V[self.pair_block]
        Q1 = self.B1 @ Vp
        Q2t = Vp @ self.B2T
        U = Q1 @ self.B2T
        ff = f * f
        Vr, Ur, Q1r, Q2r = (a.reshape(-1, ff) for a in (Vp, U, Q1, Q2t))
        ij, ji = self.ij, self.ji
        M = np.zeros((self.n, self.n))
        for r, c, sl in self.targets:
            T = Ur[sl].T @ Vr[sl] + Q2r[sl].T @ Q1r[sl]
            W1 = T.reshape(f, f, f, f).transpose(0, 2, 1, 3).reshape(ff, ff)
            C1 = np.take(W1, ij, axis=1) + np.take(W1, ji, axis=1)
            blk = self.cc2 * (np.take(C1, ij, axis=0) + np.take(C1, ji, axis=0))
            M[r * m:(r + 1) * m, c * m:(c + 1) * m] += blk
            if r != c:
                M[c * m:(c + 1) * m, r * m:(r + 1) * m] += blk.T
        # the border (scalar s): G_b e_s = -E_b
        we = self.withE
        if we.size:
            Y = V[we] @ self.E[we] @ V[we]
            Yfull = np.zeros_like(V)
            Yfull[we] = Y
            col = -self.svec(self.Gt_P(Yfull)).ravel()
            M[:-1, -1] = col
            M[-1, :-1] = col
            M[-1, -1] = np.einsum("bij,bij->", self.E[we], Y)
        return M


class _Factor:
    """Cholesky factor of ``M``: block tridiagonal in the grid spans with a dense border row (s).

    ``M = [[A, b], [b', d]]`` with ``A`` block tridiagonal (g blocks of m x m): ``A = L L'`` by
    the block recursion ``L_kk L_kk' = A_kk - L_k,k-1 L_k,k-1'``, ``L_k,k-1 = A_k,k-1 L_k-1,k-1^-T``,
    then ``l = L^-1 b``, ``delta = d - l' l``. Raises ``numpy.linalg.LinAlgError`` when ``M`` is
    not numerically positive definite. A problem with other coupling uses a dense Cholesky.
    LAPACK is called directly (``potrf``, ``trtrs``): the checks of the scipy wrappers cost
    more than the small triangular solves themselves.
    """

    def __init__(self, M: NDArray, g: int, m: int, tridiagonal: bool) -> None:
        self.g, self.m, self.tri = g, m, tridiagonal
        self.n = M.shape[0]
        if not tridiagonal:
            L, info = _potrf(M, lower=1, clean=1, overwrite_a=0)
            if info != 0:
                raise np.linalg.LinAlgError(f"dense Cholesky: leading minor {info} not positive")
            self.L = L
            return
        Ld, Lo = [], []
        for k in range(g):
            sk = slice(k * m, (k + 1) * m)
            Akk = M[sk, sk].copy()
            if k:
                # L_k,k-1 = A_k,k-1 L_k-1^-T, i.e. L_k-1 L_k,k-1' = A_k,k-1'
                X, info = _trtrs(Ld[-1], np.asfortranarray(M[sk, (k - 1) * m:k * m].T), lower=1)
                Lk = X.T
                Lo.append(Lk)
                Akk -= Lk @ Lk.T
            L, info = _potrf(Akk, lower=1, clean=1, overwrite_a=1)
            if info != 0:
                raise np.linalg.LinAlgError(f"block {k}: leading minor {info} not positive")
            Ld.append(L)
        self.Ld, self.Lo = Ld, Lo
        self.l = self._fwd(M[:-1, -1].copy())
        delta = M[-1, -1] - self.l @ self.l
        if not (delta > 1e-14 * max(1.0, abs(M[-1, -1]))):
            raise np.linalg.LinAlgError("border pivot not positive")
        self.sd = math.sqrt(delta)

    def _fwd(self, y: NDArray) -> NDArray:
        m = self.m
        for k in range(self.g):
            sk = slice(k * m, (k + 1) * m)
            if k:
                y[sk] -= self.Lo[k - 1] @ y[(k - 1) * m:k * m]
            y[sk] = _trtrs(self.Ld[k], y[sk], lower=1)[0]
        return y

    def _bwd(self, y: NDArray) -> NDArray:
        m = self.m
        for k in range(self.g - 1, -1, -1):
            sk = slice(k * m, (k + 1) * m)
            if k < self.g - 1:
                y[sk] -= self.Lo[k].T @ y[(k + 1) * m:(k + 2) * m]
            y[sk] = _trtrs(self.Ld[k], y[sk], lower=1, trans=1)[0]
        return y

    def solve(self, rhs: NDArray) -> NDArray:
        if not self.tri:
            y = _trtrs(self.L, rhs, lower=1)[0]
            return _trtrs(self.L, y, lower=1, trans=1)[0]
        y = self._fwd(rhs[:-1].copy())
        ys = (rhs[-1] - self.l @ y) / self.sd
        xs = ys / self.sd
        x = self._bwd(y - self.l * xs)
        return np.concatenate([x, [xs]])


def _sym(X: NDArray) -> NDArray:
    return 0.5 * (X + np.swapaxes(X, -1, -2))


def _scaling(s: NDArray, z: NDArray) -> tuple[NDArray, NDArray, NDArray]:
    """NT scaling ``R`` (``R' z R = R^-1 s R^-T = diag(lam)``), its inverse, and ``lam`` (nb, f)."""
    Ls = np.linalg.cholesky(s)
    Lz = np.linalg.cholesky(z)
    _, lam, Vt = np.linalg.svd(np.swapaxes(Lz, 1, 2) @ Ls)
    V = np.swapaxes(Vt, 1, 2)
    R = (Ls @ V) / np.sqrt(lam)[:, None, :]
    Rinv = np.sqrt(lam)[:, :, None] * (Vt @ np.linalg.inv(Ls))
    return R, Rinv, lam


def _max_step(lam: NDArray, X: NDArray) -> float:
    """Largest ``a`` with ``diag(lam) + a X >= 0`` for every block (inf if unbounded)."""
    d = 1.0 / np.sqrt(lam)
    ev = np.linalg.eigvalsh(d[:, :, None] * X * d[:, None, :])[:, 0]
    lo = float(ev.min())
    return np.inf if lo >= 0 else -1.0 / lo


def solve_structured(problem: SDPProblem, *, max_iterations: int = 100, feastol: float = 1e-7,
                     abstol: float = 1e-7, reltol: float = 1e-6,
                     accept: Callable[[NDArray], bool] | None = None, stop_above: float | None = None,
                     accept_residual: float = 1e-3, refine: int = 2) -> SDPResult:
    """Solve the SDP with the structured primal-dual interior-point method.

    Homogeneous self-dual embedding of ``min c'x, G x + S = h, S >= 0`` (the formulation of
    CVXOPT's ``conelp``), Nesterov-Todd scaling per block, Mehrotra predictor-corrector;
    each Newton system reduces to the Schur complement ``M = G' (V (x) V) G`` on the unknowns
    ``(svec P_k, s)``, formed from Kronecker products of ``f x f`` matrices and factorised by a
    block Cholesky (docs/sdp-solver.md). Runs with one BLAS thread.

    Parameters
    ----------
    problem : SDPProblem
    max_iterations : int
    feastol, abstol, reltol : float
        Optimal when the primal residual and the dual residual are below ``feastol`` and the
        gap ``<S, Z>`` is below ``abstol`` or ``reltol`` times ``max(1, |objective|)``. The primal
        residual is the largest block residual ``|G x + S - h|_F`` relative to ``1 + |C_b|_F``
        (margin form: absolute in the conditions, the units of the margin) or, in the gamma
        form, to ``1 + |C_b|_F + |G_b x|_F`` (the form is homogeneous in ``P`` and its objective
        a relative quantity; the conditions there carry terms of order ``t |B|``). Infeasible
        (gamma form) when a dual ray certifies it to ``feastol``.
    accept : callable, optional
        Margin form only: ``accept(P) -> bool`` is called with the current primal iterate's
        ``P`` stack (g, f, f) whenever its objective is below ``-margin`` and its primal
        residual below ``accept_residual``; True stops with verdict ``"certified"`` (the caller's
        own check, e.g. the dense eigenvalue re-check, is what proves it).
    stop_above : float, optional
        Stop with verdict ``"not certified"`` as soon as the proven dual lower bound on the
        objective exceeds this (e.g. ``-margin``).
    accept_residual : float
        See ``accept``.
    refine : int
        Iterative-refinement steps per Newton solve.

    Returns
    -------
    SDPResult
        ``"optimal"``, ``"infeasible"``, ``"stopped"`` or ``"failed"`` (the ``message`` says why:
        iteration limit, a Cholesky failure away from the optimum, numerical breakdown). Near
        the (degenerate) optimum the solve keeps the best *usable* iterate, primal residual
        below 1e-6 and relative gap (to ``max(1, |objective|)``) below 1e-5, and returns it as
        ``"optimal"``, saying so in ``message``, when the Cholesky of ``M`` fails, when the
        primal residual grows 100-fold over it, when a step is shorter than 0.01, or after six
        iterations without a better one.
        Without a usable iterate a failed Cholesky is retried with small diagonal shifts of
        ``M`` before the solve is reported failed.

    Examples
    --------
    >>> import aerostate
    >>> from functools import partial
    >>> m = aerostate.lpv(partial(aerostate.asapp, outboard_ea=0.33), 150.0, modes=2, lags=1, points=3)
    >>> p = build_problem(m, (0.0, 5.0), m.spans, decay=0.0, gamma=1000.0, acceleration=0.0)
    >>> p.f, p.g, p.blocks, p.variables
    (6, 3, 17, 64)
    >>> r = solve_structured(p)
    >>> r.status, r.verdict, r.P.shape, bool(r.dual_bound <= r.value < -p.margin)
    ('optimal', 'certified', (3, 6, 6), True)
    """
    where = "solve_structured"
    if not isinstance(problem, SDPProblem):
        raise InvalidParameterError("problem", type(problem).__name__, "pass an SDPProblem", where)
    if accept is not None and (problem.form != "margin" or not callable(accept)):
        raise InvalidParameterError("accept", accept, "a callable P -> bool, for the margin form only", where)
    if stop_above is not None and not np.isfinite(stop_above):
        raise InvalidParameterError("stop_above", stop_above, "a finite threshold or None", where)
    if isinstance(max_iterations, bool) or not isinstance(max_iterations, (int, np.integer)) or max_iterations < 1:
        raise InvalidParameterError("max_iterations", max_iterations, "an integer >= 1", where)
    for name, v in (("feastol", feastol), ("abstol", abstol), ("reltol", reltol), ("accept_residual", accept_residual)):
        if not (np.isfinite(v) and v > 0):
            raise InvalidParameterError(name, v, "it must be finite and > 0", where)
    t0 = time.perf_counter()
    d = _equilibration(problem)
    scaled = problem if d is None else problem.congruence(d)
    acc = accept
    if d is not None and accept is not None:
        def acc(Q: NDArray) -> bool:
            return bool(accept(d[:, None] * Q * d[None, :]))
    with blas_threads(1):
        res = _ipm(scaled, int(max_iterations), float(feastol), float(abstol), float(reltol), acc, stop_above,
                   float(accept_residual), int(refine), t0)
    from dataclasses import replace

    if d is not None and res.P is not None:
        res = replace(res, P=d[:, None] * res.P * d[None, :],
                      message=res.message + f"; equilibrated (state scales {d.min():.1e} .. {d.max():.1e})")
    if res.P is not None and np.isfinite(res.value):
        idx, B, C, E, _ = _all_blocks(problem)
        res = replace(res, primal_residual=_primal_residual(idx, B, C, E, res.P, res.value, problem.f))
    else:
        res = replace(res, primal_residual=np.nan)
    return res


def _equilibration(problem: SDPProblem) -> NDArray | None:
    """Diagonal state scaling ``d`` that gives the lower bound blocks a unit diagonal, or None.

    The interior-point method is not invariant under a congruence ``P -> D P D`` of the
    data (its starting point and the identity it shifts by are not), and measured with
    state scales from 1e-4 to 1e4 it failed without this; solving in ``Q = D^-1 P D^-1`` with
    ``D = diag(-bound_C)^(1/2)`` (geometric mean over the lower bound blocks) undoes such a
    scaling. None when the lower bounds are already unit (the certificate SDPs: ``P >= I``)
    or have no positive diagonal.
    """
    lo = problem.bound_sign > 0
    diag = -np.diagonal(problem.bound_C[lo], axis1=1, axis2=2)
    if not np.all(diag > 0):
        return None
    d = np.sqrt(np.exp(np.mean(np.log(diag), axis=0)))
    if np.max(np.abs(np.log(d))) < 1e-12:
        return None
    return d


def _ipm(problem: SDPProblem, max_it: int, feastol: float, abstol: float, reltol: float, accept, stop_above,
         accept_residual: float, refine: int, t0: float) -> SDPResult:
    K = _Kernel(problem)
    f, g, m, nb = K.f, K.g, K.m, K.nb
    h, c = K.C, K.c
    I = np.eye(f)
    eye = np.broadcast_to(I, (nb, f, f))
    best_bound = -np.inf
    state = {"it": 0, "shifted": 0}

    def result(status, verdict, value, P, message, pres=np.nan, gap=np.nan) -> SDPResult:
        if state["shifted"]:
            message += f"; {state['shifted']} factorisation(s) of M needed a diagonal shift"
        return SDPResult(status, verdict, float(value), P, float(best_bound), state["it"], time.perf_counter() - t0,
                         message, "structured", float(pres), float(gap))

    # ---- starting point (CVXOPT conelp): least-squares primal and least-norm dual with W = I, shifted
    try:
        F0 = _Factor(K.schur(eye), g, m, K.tridiagonal)
    except np.linalg.LinAlgError as exc:
        return result("failed", None, np.nan, None, f"G'G is singular ({exc}): a P_k without bound blocks?")
    x = F0.solve(K.Gt(h)[0])
    s = h - K.G(x)
    z = K.G(F0.solve(-c))
    for X in (s, z):
        a = -float(np.linalg.eigvalsh(X)[:, 0].min())
        if a >= 0:
            X += (1.0 + a) * I
    tau, kappa = 1.0, 1.0
    R, Rinv, lam = _scaling(_sym(s), _sym(z))
    N = K.degree
    relative_residual = problem.form == "gamma"
    best = None  # (iteration, objective, primal residual, gap, relative gap, x / tau) of the best usable iterate
    for it in range(max_it + 1):
        state["it"] = it
        s = R @ (lam[:, :, None] * np.swapaxes(R, 1, 2))
        z = np.swapaxes(Rinv, 1, 2) @ (lam[:, :, None] * Rinv)
        Gx = K.G(x)
        Gtz, GtzP = K.Gt(z)
        rx = Gtz + c * tau
        rz = s + Gx - h * tau
        cx, hz = float(c @ x), float(np.einsum("bij,bij->", h, z))
        rt = kappa + cx + hz
        gap = float(np.sum(lam * lam))
        mu = (gap + tau * kappa) / (N + 1)
        pcost, dcost = cx / tau, -hz / tau
        scale = tau * (1.0 + K.hnorm)
        if relative_residual:  # gamma form: relative to the size of the block's terms (see docstring)
            scale = scale + np.linalg.norm(Gx, axis=(1, 2))
        pres = float(np.max(np.linalg.norm(rz, axis=(1, 2)) / scale))
        dres = float(np.linalg.norm(rx)) / tau
        gap_abs = gap / tau**2
        relgap = gap_abs / max(1.0, min(abs(pcost), abs(dcost)))
        bound = _dual_bound(problem, K.idx, h, K.E, z, GtzP, K.n_cond)
        best_bound = max(best_bound, bound)
        log.debug("it %2d pcost %.9g dcost %.9g bound %.9g gap %.2e pres %.2e dres %.2e tau %.2e kappa %.2e",
                  it, pcost, dcost, bound, gap_abs, pres, dres, tau, kappa)
        if pres <= feastol and dres <= feastol and (gap_abs <= abstol or relgap <= reltol):
            return result("optimal", _verdict(problem, pcost), pcost, K.smat(x[:-1].reshape(g, m) / tau),
                          f"converged in {it} iterations", pres, gap_abs)
        usable = pres < 1e-6 and relgap < 1e-5
        if usable and (best is None or pres + gap_abs < best[2] + best[3]):
            best = (it, pcost, pres, gap_abs, relgap, x / tau)
        if best is not None and it - best[0] >= _STALL:
            return result("optimal", _verdict(problem, best[1]), best[1],
                          K.smat(best[5][:-1].reshape(g, m)),
                          f"no progress in {_STALL} iterations after iteration {best[0]} (primal residual "
                          f"{best[2]:.1e}, relative gap {best[4]:.1e}); returned it", best[2], best[3])
        if best is not None and it > best[0] and pres > 100 * max(best[2], 1e-12):
            # the residuals grew again: the Newton directions lost accuracy near a degenerate optimum
            return result("optimal", _verdict(problem, best[1]), best[1],
                          K.smat(best[5][:-1].reshape(g, m)),
                          f"stopped at iteration {it}: the primal residual grew to {pres:.1e}; returned iteration "
                          f"{best[0]} (primal residual {best[2]:.1e}, relative gap {best[4]:.1e})", best[2], best[3])
        if stop_above is not None and best_bound > stop_above:
            return result("stopped", "not certified", np.nan, None,
                          f"dual bound {best_bound:.6g} > {stop_above:.6g} after {it} iterations", pres, gap_abs)
        if accept is not None and pcost < -problem.margin and pres <= accept_residual:
            P_now = K.smat(x[:-1].reshape(g, m) / tau)
            if accept(P_now.copy()):
                return result("stopped", "certified", pcost, P_now,
                              f"accepted by the caller's check after {it} iterations", pres, gap_abs)
        if hz < 0:
            pinf = float(np.linalg.norm(Gtz)) / (-hz)
            if pinf <= feastol and problem.form == "margin":
                return result("failed", None, np.nan, None,
                              f"a dual ray (residual {pinf:.2e}, iteration {it}) in the margin form, which is "
                              f"always feasible: numerical breakdown or malformed data", pres, gap_abs)
            if pinf <= feastol:
                return result("infeasible", "not certified", np.nan, None,
                              f"primal infeasible: a dual ray with residual {pinf:.2e} (iteration {it})",
                              pres, gap_abs)
        if cx < 0:
            dinf = float(np.max(np.linalg.norm(Gx + s, axis=(1, 2)) / (1 + K.hnorm))) / (-cx)
            if dinf <= feastol:
                return result("failed", None, np.nan, None,
                              f"the problem looks unbounded (primal ray residual {dinf:.2e}): malformed bounds?",
                              pres, gap_abs)
        if it == max_it:
            break
        # ---- factor the Schur complement
        V = np.swapaxes(Rinv, 1, 2) @ Rinv
        M = K.schur(V)
        F, err = None, None
        # with a usable iterate in hand a failed Cholesky ends the solve (below); without one,
        # shifted factorisations let the iteration go on towards one
        for shift in (_SHIFTS if best is None else _SHIFTS[:1]):
            try:
                F = _Factor(M if shift == 0 else M + np.diag(shift * np.diag(M)), g, m, K.tridiagonal)
            except np.linalg.LinAlgError as exc:
                err = exc
                continue
            if shift:
                state["shifted"] += 1
                log.debug("   Cholesky of M needed a relative diagonal shift %.0e", shift)
            break
        if F is None:
            exc = err
            if best is not None:
                return result("optimal", _verdict(problem, best[1]), best[1], K.smat(best[5][:-1].reshape(g, m)),
                              f"Cholesky of M failed near the optimum (iteration {it}); accepted iteration "
                              f"{best[0]} (primal residual {best[2]:.1e}, relative gap {best[4]:.1e})",
                              best[2], best[3])
            return result("failed", None, np.nan, None,
                          f"Cholesky of M failed at iteration {it} ({exc}); primal residual {pres:.1e}, "
                          f"relative gap {relgap:.1e}", pres, gap_abs)

        RinvT = np.swapaxes(Rinv, 1, 2)

        def Winv(v: NDArray) -> NDArray:  # W^-1 v = R^-T v R^-1
            return RinvT @ v @ Rinv

        def WinvT(u: NDArray) -> NDArray:  # W^-T u = R^-1 u R^-T
            return Rinv @ u @ RinvT

        def kkt(bx: NDArray, bzt: NDArray) -> tuple[NDArray, NDArray]:
            """``[0 G'; G -W'W] [ux; uz] = [bx; bz]`` in scaled form: given ``W^-T bz``, return ``ux, W uz``.

            ``M ux = bx + G' W^-1 (W^-T bz)``, ``W uz = W^-T (G ux) - W^-T bz``; each solve is refined
            ``refine`` times on the scaled system ``[0 G' W^-1; W^-T G -I]`` (working in the scaled
            quantities avoids multiplying by the ill-conditioned ``R`` and ``R^-1`` in turn).
            """
            ux = F.solve(bx + K.Gt(Winv(bzt))[0])
            uzt = WinvT(K.G(ux)) - bzt  # the second block row holds by construction
            for _ in range(refine):  # correct the residual of the first, bx - G' W^-1 (W uz)
                vx = F.solve(bx - K.Gt(Winv(uzt))[0])
                ux = ux + vx
                uzt = uzt + WinvT(K.G(vx))
            return ux, uzt

        x1, z1t = kkt(-c, WinvT(h))
        z1t = _sym(z1t)
        denom = -(float(np.sum(z1t * z1t)) + kappa / tau)
        rzt = WinvT(rz)
        lam_m = lam[:, :, None] + lam[:, None, :]
        lamsq = np.zeros((nb, f, f))
        lamsq[:, np.arange(f), np.arange(f)] = lam * lam
        ds_a = dz_a = None
        dtau_a = dkappa_a = 0.0
        sigma = 0.0
        step = 0.0
        for phase in (0, 1):
            if phase == 0:
                ds = -lamsq
                dk = -tau * kappa
                eta = 1.0
            else:
                corr = ds_a @ dz_a
                ds = -lamsq + sigma * mu * eye - 0.5 * (corr + np.swapaxes(corr, 1, 2))
                dk = -tau * kappa + sigma * mu - dtau_a * dkappa_a
                eta = 1.0 - sigma
            lds = 2.0 * ds / lam_m  # lam \ ds (lam diagonal)
            ux, uzt = kkt(-eta * rx, -eta * rzt - lds)
            # h' uz = <W^-T h, W uz>
            dtau = (-eta * rt - dk / tau - float(c @ ux) - float(np.sum(WinvT(h) * uzt))) / denom
            dx = ux + dtau * x1
            dzt = _sym(uzt + dtau * z1t)
            dkappa = (dk - kappa * dtau) / tau
            dst = _sym(lds) - dzt
            amax = min(_max_step(lam, dst), _max_step(lam, dzt))
            if dtau < 0:
                amax = min(amax, -tau / dtau)
            if dkappa < 0:
                amax = min(amax, -kappa / dkappa)
            if phase == 0:
                step_a = min(1.0, amax)
                sigma = (1.0 - step_a) ** 3
                ds_a, dz_a, dtau_a, dkappa_a = dst, dzt, dtau, dkappa
            else:
                step = min(1.0, 0.99 * amax)
        if best is not None and step < _TINY_STEP:
            return result("optimal", _verdict(problem, best[1]), best[1], K.smat(best[5][:-1].reshape(g, m)),
                          f"step {step:.1e} at iteration {it}: stalled near the optimum; returned iteration "
                          f"{best[0]} (primal residual {best[2]:.1e}, relative gap {best[4]:.1e})", best[2], best[3])
        if not np.isfinite(step) or step <= 0:
            return result("failed", None, np.nan, None, f"no step possible at iteration {it}", pres, gap_abs)
        if log.isEnabledFor(logging.DEBUG):
            e_p = dst + WinvT(K.G(dx) - h * dtau + eta * rz)
            e_d = K.Gt(Winv(dzt))[0] + c * dtau + eta * rx
            log.debug("   step %.3g (affine %.3g, sigma %.2e) scaled newton residuals primal %.2e dual %.2e", step,
                      step_a, sigma, float(np.max(np.linalg.norm(e_p, axis=(1, 2)))), float(np.linalg.norm(e_d)))
        x = x + step * dx
        tau += step * dtau
        kappa += step * dkappa
        lamd = np.zeros((nb, f, f))
        lamd[:, np.arange(f), np.arange(f)] = lam
        try:
            L1 = np.linalg.cholesky(_sym(lamd + step * dst))
            L2 = np.linalg.cholesky(_sym(lamd + step * dzt))
        except np.linalg.LinAlgError:
            return result("failed", None, np.nan, None, f"scaling update lost definiteness at iteration {it}",
                          pres, gap_abs)
        _, lam_new, Vt = np.linalg.svd(np.swapaxes(L2, 1, 2) @ L1)
        R = R @ (L1 @ np.swapaxes(Vt, 1, 2)) / np.sqrt(lam_new)[:, None, :]
        Rinv = np.sqrt(lam_new)[:, :, None] * (Vt @ np.linalg.inv(L1)) @ Rinv
        lam = lam_new
    return result("failed", None, np.nan, None, f"no convergence in {max_it} iterations "
                  f"(primal residual {pres:.1e}, gap {gap_abs:.1e})", pres, gap_abs)
