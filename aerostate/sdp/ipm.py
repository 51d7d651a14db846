"""A structured interior-point solver for the rate-limit certificate SDPs (:mod:`aerostate.lmi.formulation`).

:func:`solve_structured` solves an :class:`~aerostate.sdp.SDPProblem` with a primal-dual
interior-point method on the homogeneous self-dual embedding (Nesterov-Todd scaling per
block, Mehrotra predictor-corrector) whose Newton systems are reduced to the Schur complement
``M`` on the unknowns ``(svec P_k, s)``. ``M`` is formed from Kronecker-structured products of
``f x f`` matrices (numpy stacks, one matrix product per pair of grid spans), is block
tridiagonal in the grid spans with one dense border row for ``s``, and is factorised by a
block Cholesky. docs/sdp-solver.md describes the method, the measurements behind the design
and its limits. It returns an :class:`~aerostate.sdp.SDPResult` and never falls back to
another solver: a caller that wants a fallback looks at ``status`` and says so.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..errors import InvalidParameterError
from ..threads import blas_threads
from .kernel import Factor, Kernel, max_step, scaling, sym
from .problem import (
    SHIFTS,
    STALL,
    TINY_STEP,
    SDPProblem,
    SDPResult,
    all_blocks,
    primal_residual,
    rigorous_dual_bound,
    verdict_of,
)

__all__ = ["solve_structured"]

log = logging.getLogger(__name__)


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
        Stop with verdict ``"not_certified"`` as soon as the proven dual lower bound on the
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
    >>> from aerostate.lmi.formulation import build_problem
    >>> p = build_problem(m, (0.0, 5.0), m.grid, decay=0.0, gamma=1000.0, acceleration=0.0)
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
        idx, B, C, E, _ = all_blocks(problem)
        res = replace(res, primal_residual=primal_residual(idx, B, C, E, res.P, res.value, problem.f))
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


@dataclass
class _Point:
    """The iterate of the homogeneous embedding: ``x``, ``tau``, ``kappa`` and the Nesterov-Todd
    scaling ``R`` (with ``R^-1``) and scaled point ``lam`` of every block."""

    x: NDArray
    tau: float
    kappa: float
    R: NDArray
    Rinv: NDArray
    lam: NDArray


class _Run:
    """The bookkeeping of one solve: iteration count, shifted factorisations, the best rigorous
    dual bound and the best *usable* iterate (primal residual < 1e-6, relative gap < 1e-5) as
    ``(iteration, objective, primal residual, gap, relative gap, x / tau)``."""

    def __init__(self, problem: SDPProblem, K: Kernel, t0: float) -> None:
        self.problem, self.K, self.t0 = problem, K, t0
        self.it, self.shifted, self.best_bound, self.best = 0, 0, -np.inf, None

    def result(self, status, verdict, value, P, message, pres=np.nan, gap=np.nan) -> SDPResult:
        if self.shifted:
            message += f"; {self.shifted} factorisation(s) of M needed a diagonal shift"
        return SDPResult(status, verdict, float(value), P, float(self.best_bound), self.it,
                         time.perf_counter() - self.t0, message, "structured", float(pres), float(gap))

    def P_of(self, x: NDArray) -> NDArray:
        return self.K.smat(x[:-1].reshape(self.K.g, self.K.m))

    def best_result(self, why: str) -> SDPResult:
        """The best usable iterate as the optimum, ``why`` saying why the solve ended there."""
        it, value, pres, gap, relgap, x = self.best
        return self.result("optimal", verdict_of(self.problem, value), value, self.P_of(x),
                           f"{why}; returned iteration {it} (primal residual {pres:.1e}, relative gap {relgap:.1e})",
                           pres, gap)


def _ipm(problem: SDPProblem, max_it: int, feastol: float, abstol: float, reltol: float, accept, stop_above,
         accept_residual: float, refine: int, t0: float) -> SDPResult:
    """The interior-point iterations of :func:`solve_structured`: measure, stop, factor, step."""
    K = Kernel(problem)
    run = _Run(problem, K, t0)
    pt = _start(K, run)
    if isinstance(pt, SDPResult):
        return pt
    r = {}
    for it in range(max_it + 1):
        run.it = it
        r = _residuals(problem, K, pt)
        run.best_bound = max(run.best_bound, r["bound"])
        done = _stop(problem, run, pt, r, feastol, abstol, reltol, accept, stop_above, accept_residual)
        if done is not None:
            return done
        if it == max_it:
            break
        F = _factor(K, run, pt, r)
        if isinstance(F, SDPResult):
            return F
        d = _direction(K, F, pt, r, refine)
        if run.best is not None and d["step"] < TINY_STEP:
            return run.best_result(f"step {d['step']:.1e} at iteration {it}: stalled near the optimum")
        if not np.isfinite(d["step"]) or d["step"] <= 0:
            return run.result("failed", None, np.nan, None, f"no step possible at iteration {it}", r["pres"],
                              r["gap_abs"])
        pt = _update(pt, d)
        if pt is None:
            return run.result("failed", None, np.nan, None, f"scaling update lost definiteness at iteration {it}",
                              r["pres"], r["gap_abs"])
    return run.result("failed", None, np.nan, None, f"no convergence in {max_it} iterations "
                      f"(primal residual {r['pres']:.1e}, gap {r['gap_abs']:.1e})", r["pres"], r["gap_abs"])


def _start(K: Kernel, run: _Run) -> _Point | SDPResult:
    """Starting point (CVXOPT conelp): least-squares primal and least-norm dual with ``W = I``, shifted."""
    f, nb = K.f, K.nb
    I = np.eye(f)
    try:
        F0 = Factor(K.schur(np.broadcast_to(I, (nb, f, f))), K.g, K.m, K.tridiagonal)
    except np.linalg.LinAlgError as exc:
        return run.result("failed", None, np.nan, None, f"G'G is singular ({exc}): a P_k without bound blocks?")
    x = F0.solve(K.Gt(K.C)[0])
    s = K.C - K.G(x)
    z = K.G(F0.solve(-K.c))
    for X in (s, z):
        a = -float(np.linalg.eigvalsh(X)[:, 0].min())
        if a >= 0:
            X += (1.0 + a) * I
    R, Rinv, lam = scaling(sym(s), sym(z))
    return _Point(x, 1.0, 1.0, R, Rinv, lam)


def _residuals(problem: SDPProblem, K: Kernel, pt: _Point) -> dict:
    """Residuals, costs, gap and the rigorous dual bound at the iterate."""
    h, c, x, tau, kappa, R, Rinv, lam = K.C, K.c, pt.x, pt.tau, pt.kappa, pt.R, pt.Rinv, pt.lam
    s = R @ (lam[:, :, None] * np.swapaxes(R, 1, 2))
    z = np.swapaxes(Rinv, 1, 2) @ (lam[:, :, None] * Rinv)
    Gx = K.G(x)
    Gtz, GtzP = K.Gt(z)
    cx, hz = float(c @ x), float(np.einsum("bij,bij->", h, z))
    gap = float(np.sum(lam * lam))
    pcost, dcost = cx / tau, -hz / tau
    scale = tau * (1.0 + K.hnorm)
    if problem.form == "gamma":  # relative to the size of the block's terms (solve_structured's docstring)
        scale = scale + np.linalg.norm(Gx, axis=(1, 2))
    rz = s + Gx - h * tau
    rx = Gtz + c * tau
    gap_abs = gap / tau**2
    r = {"s": s, "Gx": Gx, "Gtz": Gtz, "rx": rx, "rz": rz, "rt": kappa + cx + hz, "cx": cx, "hz": hz,
         "mu": (gap + tau * kappa) / (K.degree + 1), "pcost": pcost, "dcost": dcost,
         "pres": float(np.max(np.linalg.norm(rz, axis=(1, 2)) / scale)), "dres": float(np.linalg.norm(rx)) / tau,
         "gap_abs": gap_abs, "relgap": gap_abs / max(1.0, min(abs(pcost), abs(dcost))),
         "bound": rigorous_dual_bound(problem, K.idx, h, K.E, z, GtzP, K.n_cond)}
    log.debug("pcost %.9g dcost %.9g bound %.9g gap %.2e pres %.2e dres %.2e tau %.2e kappa %.2e", pcost, dcost,
              r["bound"], gap_abs, r["pres"], r["dres"], tau, kappa)
    return r


def _stop(problem: SDPProblem, run: _Run, pt: _Point, r: dict, feastol: float, abstol: float, reltol: float,
          accept, stop_above, accept_residual: float) -> SDPResult | None:
    """The stopping tests of one iteration (convergence, the best usable iterate, early stops, rays)."""
    it, pres, gap_abs, relgap, pcost = run.it, r["pres"], r["gap_abs"], r["relgap"], r["pcost"]
    if pres <= feastol and r["dres"] <= feastol and (gap_abs <= abstol or relgap <= reltol):
        return run.result("optimal", verdict_of(problem, pcost), pcost, run.P_of(pt.x / pt.tau),
                          f"converged in {it} iterations", pres, gap_abs)
    best = run.best
    if pres < 1e-6 and relgap < 1e-5 and (best is None or pres + gap_abs < best[2] + best[3]):
        run.best = best = (it, pcost, pres, gap_abs, relgap, pt.x / pt.tau)
    if best is not None and it - best[0] >= STALL:
        return run.best_result(f"no progress in {STALL} iterations after iteration {best[0]}")
    if best is not None and it > best[0] and pres > 100 * max(best[2], 1e-12):
        # the residuals grew again: the Newton directions lost accuracy near a degenerate optimum
        return run.best_result(f"stopped at iteration {it}: the primal residual grew to {pres:.1e}")
    if stop_above is not None and run.best_bound > stop_above:
        return run.result("stopped", "not_certified", np.nan, None,
                          f"dual bound {run.best_bound:.6g} > {stop_above:.6g} after {it} iterations", pres, gap_abs)
    if accept is not None and pcost < -problem.margin and pres <= accept_residual:
        P_now = run.P_of(pt.x / pt.tau)
        if accept(P_now.copy()):
            return run.result("stopped", "certified", pcost, P_now,
                              f"accepted by the caller's check after {it} iterations", pres, gap_abs)
    return _rays(problem, run, r, feastol)


def _rays(problem: SDPProblem, run: _Run, r: dict, feastol: float) -> SDPResult | None:
    """Certificates of infeasibility (a dual ray) or unboundedness (a primal ray), if any."""
    it, pres, gap_abs = run.it, r["pres"], r["gap_abs"]
    if r["hz"] < 0:
        pinf = float(np.linalg.norm(r["Gtz"])) / (-r["hz"])
        if pinf <= feastol and problem.form == "margin":
            return run.result("failed", None, np.nan, None,
                              f"a dual ray (residual {pinf:.2e}, iteration {it}) in the margin form, which is "
                              f"always feasible: numerical breakdown or malformed data", pres, gap_abs)
        if pinf <= feastol:
            return run.result("infeasible", "not_certified", np.nan, None,
                              f"primal infeasible: a dual ray with residual {pinf:.2e} (iteration {it})", pres, gap_abs)
    if r["cx"] < 0:
        dinf = float(np.max(np.linalg.norm(r["Gx"] + r["s"], axis=(1, 2)) / (1 + run.K.hnorm))) / (-r["cx"])
        if dinf <= feastol:
            return run.result("failed", None, np.nan, None,
                              f"the problem looks unbounded (primal ray residual {dinf:.2e}): malformed bounds?",
                              pres, gap_abs)
    return None


def _factor(K: Kernel, run: _Run, pt: _Point, r: dict) -> Factor | SDPResult:
    """The Cholesky of the Schur complement ``M``; with no usable iterate yet, small diagonal shifts
    are tried in turn (with one in hand a failed Cholesky ends the solve with it)."""
    M = K.schur(np.swapaxes(pt.Rinv, 1, 2) @ pt.Rinv)
    err = None
    for shift in (SHIFTS if run.best is None else SHIFTS[:1]):
        try:
            F = Factor(M if shift == 0 else M + np.diag(shift * np.diag(M)), K.g, K.m, K.tridiagonal)
        except np.linalg.LinAlgError as exc:
            err = exc
            continue
        if shift:
            run.shifted += 1
            log.debug("   Cholesky of M needed a relative diagonal shift %.0e", shift)
        return F
    if run.best is not None:
        return run.best_result(f"Cholesky of M failed near the optimum (iteration {run.it})")
    return run.result("failed", None, np.nan, None, f"Cholesky of M failed at iteration {run.it} ({err}); primal "
                      f"residual {r['pres']:.1e}, relative gap {r['relgap']:.1e}", r["pres"], r["gap_abs"])


def _direction(K: Kernel, F: Factor, pt: _Point, r: dict, refine: int) -> dict:
    """The Mehrotra predictor-corrector direction and step of the homogeneous embedding."""
    h, c, tau, kappa, lam, Rinv = K.C, K.c, pt.tau, pt.kappa, pt.lam, pt.Rinv
    f, nb = K.f, K.nb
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
    z1t = sym(z1t)
    denom = -(float(np.sum(z1t * z1t)) + kappa / tau)
    rzt = WinvT(r["rz"])
    lam_m = lam[:, :, None] + lam[:, None, :]
    lamsq = np.zeros((nb, f, f))
    lamsq[:, np.arange(f), np.arange(f)] = lam * lam
    eye = np.broadcast_to(np.eye(f), (nb, f, f))
    aff = None
    sigma = 0.0
    for phase in (0, 1):
        if phase == 0:
            ds, dk, eta = -lamsq, -tau * kappa, 1.0
        else:
            corr = aff["dst"] @ aff["dzt"]
            ds = -lamsq + sigma * r["mu"] * eye - 0.5 * (corr + np.swapaxes(corr, 1, 2))
            dk = -tau * kappa + sigma * r["mu"] - aff["dtau"] * aff["dkappa"]
            eta = 1.0 - sigma
        lds = 2.0 * ds / lam_m  # lam \ ds (lam diagonal)
        ux, uzt = kkt(-eta * r["rx"], -eta * rzt - lds)
        # h' uz = <W^-T h, W uz>
        dtau = (-eta * r["rt"] - dk / tau - float(c @ ux) - float(np.sum(WinvT(h) * uzt))) / denom
        d = {"dx": ux + dtau * x1, "dzt": sym(uzt + dtau * z1t), "dtau": dtau, "dkappa": (dk - kappa * dtau) / tau}
        d["dst"] = sym(lds) - d["dzt"]
        amax = min(max_step(lam, d["dst"]), max_step(lam, d["dzt"]))
        if dtau < 0:
            amax = min(amax, -tau / dtau)
        if d["dkappa"] < 0:
            amax = min(amax, -kappa / d["dkappa"])
        if phase == 0:
            sigma = (1.0 - min(1.0, amax)) ** 3
            aff = d
        else:
            d["step"] = min(1.0, 0.99 * amax)
    if log.isEnabledFor(logging.DEBUG):
        e_p = d["dst"] + WinvT(K.G(d["dx"]) - h * d["dtau"] + eta * r["rz"])
        e_d = K.Gt(Winv(d["dzt"]))[0] + c * d["dtau"] + eta * r["rx"]
        log.debug("   step %.3g (sigma %.2e) scaled newton residuals primal %.2e dual %.2e", d["step"], sigma,
                  float(np.max(np.linalg.norm(e_p, axis=(1, 2)))), float(np.linalg.norm(e_d)))
    return d


def _update(pt: _Point, d: dict) -> _Point | None:
    """The step along ``d`` and the new Nesterov-Todd scaling (None if it lost definiteness)."""
    step, lam = d["step"], pt.lam
    nb, f = lam.shape
    lamd = np.zeros((nb, f, f))
    lamd[:, np.arange(f), np.arange(f)] = lam
    try:
        L1 = np.linalg.cholesky(sym(lamd + step * d["dst"]))
        L2 = np.linalg.cholesky(sym(lamd + step * d["dzt"]))
    except np.linalg.LinAlgError:
        return None
    _, lam_new, Vt = np.linalg.svd(np.swapaxes(L2, 1, 2) @ L1)
    R = pt.R @ (L1 @ np.swapaxes(Vt, 1, 2)) / np.sqrt(lam_new)[:, None, :]
    Rinv = np.sqrt(lam_new)[:, :, None] * (Vt @ np.linalg.inv(L1)) @ pt.Rinv
    return _Point(pt.x + step * d["dx"], pt.tau + step * d["dtau"], pt.kappa + step * d["dkappa"], R, Rinv, lam_new)
