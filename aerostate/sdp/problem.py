"""A semidefinite program of symmetric block variables as structured data, and one result type.

The unknowns are ``g`` symmetric ``f x f`` matrices ``P_0 .. P_{g-1}`` and one scalar ``s``;
every constraint block is

    F_b(x) = C_b - sum_q (B_bq' P_q + P_q B_bq) + s E_b   >= 0,

with at most two ``P_q`` per block (:class:`SDPProblem`). Nothing here knows of wings: the
certificates of :mod:`aerostate.lmi` state their SDPs in this form
(:func:`aerostate.lmi.formulation.build_problem`). :func:`aerostate.sdp.solve_clarabel` states it
in cvxpy and solves it with Clarabel (the reference); :func:`aerostate.sdp.solve_structured` solves
it with the structured interior-point method (docs/sdp-solver.md). Both return an
:class:`SDPResult`. Nothing here falls back from one solver to the other: a caller that wants a
fallback looks at ``status`` and says so. The block helpers (:func:`all_blocks`,
:func:`rigorous_dual_bound`, ...) are shared by the two solvers.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from ..errors import InvalidParameterError

__all__ = ["FORMS", "SHIFTS", "SQRT2", "STALL", "STATUSES", "TINY_STEP", "SDPProblem", "SDPResult", "adjoint_P",
           "all_blocks", "blocks_at", "primal_residual", "rigorous_dual_bound", "smat", "svec_index", "svec_map",
           "verdict_of"]

log = logging.getLogger(__name__)

#: ``"margin"``: minimise ``s`` with every condition ``<= s I``, ``I <= P_k <= gamma I`` and
#: ``s >= -floor``; ``"gamma"``: minimise ``t`` with ``I <= P_k <= t I`` and every condition
#: ``<= -margin I``.
FORMS = ("margin", "gamma")
#: Statuses of :class:`SDPResult`.
STATUSES = ("optimal", "infeasible", "failed", "stopped")

SQRT2 = math.sqrt(2.0)
#: Iterations without a better usable iterate after which the best one is returned.
STALL = 6
#: A step shorter than this, once a usable iterate exists, ends the solve with that iterate.
TINY_STEP = 1e-2
#: Relative diagonal shifts of M tried in turn when its Cholesky fails; the refinement steps
#: correct the solutions against the unshifted system.
SHIFTS = (0.0, 1e-12, 1e-10, 1e-8)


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
        ``"certified"`` / ``"not_certified"``: margin form, optimal ``s < -margin`` or an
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


def svec_index(f: int) -> tuple[NDArray, NDArray, NDArray]:
    iu, ju = np.triu_indices(f)
    scale = np.where(iu == ju, 1.0, SQRT2)
    return iu, ju, scale


def svec_map(f: int) -> NDArray:
    """``S`` (f*f, f(f+1)/2): the row-major vec of the symmetric matrix whose svec is ``p`` is ``S p``."""
    iu, ju, scale = svec_index(f)
    S = np.zeros((f * f, iu.size))
    S[iu * f + ju, np.arange(iu.size)] = 1.0 / scale
    S[ju * f + iu, np.arange(iu.size)] = 1.0 / scale
    return S


def all_blocks(problem: SDPProblem) -> tuple[NDArray, NDArray, NDArray, NDArray, int]:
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


def rigorous_dual_bound(problem: SDPProblem, idx: NDArray, C: NDArray, E: NDArray, Z: NDArray, GtZ_P: NDArray,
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


def verdict_of(problem: SDPProblem, value: float) -> str:
    if problem.form == "margin":
        return "certified" if value < -problem.margin else "not_certified"
    return "certified"


def smat(v: NDArray, iu, ju, scale, f: int) -> NDArray:
    out = np.zeros(v.shape[:-1] + (f, f))
    x = v / scale
    out[..., iu, ju] = x
    out[..., ju, iu] = x
    return out


def adjoint_P(idx, B, Z, g: int, f: int) -> NDArray:
    """``sum over terms on P_q`` of ``B Z_b + Z_b B'`` (the ``P`` part of ``G' Z``), shape (g, f, f)."""
    out = np.zeros((g + 1, f, f))
    for j in range(2):
        T = B[:, j] @ Z
        np.add.at(out, np.where(idx[:, j] >= 0, idx[:, j], g), T + np.swapaxes(T, 1, 2))
    return out[:g]


def primal_residual(idx, B, C, E, P, s, f) -> float:
    """Largest violation ``max(0, -lambda_min(F_b))`` relative to ``1 + |C_b|`` at ``(P, s)``."""
    F = blocks_at(idx, B, C, E, P, s)
    lam = np.linalg.eigvalsh(F)[:, 0]
    return float(np.max(np.maximum(-lam, 0.0) / (1.0 + np.linalg.norm(C, axis=(1, 2), ord=2))))


def blocks_at(idx, B, C, E, P, s) -> NDArray:
    f = P.shape[-1]
    Pe = np.concatenate([P, np.zeros((1, f, f))])
    F = C + s * E
    for j in range(2):
        T = np.swapaxes(B[:, j], 1, 2) @ Pe[idx[:, j]]
        F = F - (T + np.swapaxes(T, 1, 2))
    return F
