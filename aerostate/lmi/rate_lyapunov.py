"""A Lyapunov function that depends on the morphing rate as well as the span: ``P(L, r)``.

What enters: an LPV model, a rate box ``[r_lo, r_hi]`` (``r_lo < r_hi``), an acceleration bound
``a_max > 0``, a decay rate and an amplification bound (or None: minimise it), a certificate grid of
spans. What leaves: a :class:`RateCertificate`, proven over the whole box like every certificate.

Formulation
-----------
With ``u = (r - r_lo) / (r_hi - r_lo)`` in ``[0, 1]`` the Lyapunov matrix is

    P(L, r) = (1 - u) P_lo(L) + u P_hi(L),

``P_lo`` and ``P_hi`` piecewise affine on the grid (the matrices at the slowest and the fastest rate
of the box). Along a maneuver ``L' = r``, ``r' = a``, so ``V = z' P(L, r) z`` has

    V' = z' (A' P + P A + r dP/dL + a dP/dr) z,      dP/dr = (P_hi - P_lo) / (r_hi - r_lo),

and ``A = A0 + r A1 + r^2 A2 + a Aa``. The term ``a dP/dr`` is what a rate-independent ``P(L)`` cannot
have: it lets ``P`` absorb the acceleration term ``a (Aa' P + P Aa)`` that ``P(L)`` must dominate
at ``a = +-a_max``. The price: the condition is now cubic in ``r`` (``r^2 A2`` times the ``u P_hi``
part), so the triangle of :func:`aerostate.lmi.rate_vertices` no longer contains the problem.

- The bounds ``I <= P <= gamma I`` hold everywhere iff they hold for ``P_lo`` and ``P_hi`` at the
  grid spans (``P`` is a convex combination of them).
- The condition is affine in ``a`` at fixed ``(L, r)``: checking ``a = +-a_max`` is exact.
- The SDP imposes it at the certificate's sample spans (:func:`aerostate.lmi.sample_points`)
  times ``rate_samples`` rates of the box times ``+-a_max``.
- **Proof.** On each polynomial piece of the model the LMI matrix is an exact bivariate matrix
  polynomial ``M(s, u)`` (degree of the model plus one in the span, 3 in ``u``). On cells
  ``[s_c +- ds] x [u_c +- du]`` its Taylor expansion about the centre is exact. Its affine part
  ``T_00 + x T_10 + y T_01`` has a convex ``lambda_max``, largest at a corner of the cell (four
  eigenvalue problems, exact); by Weyl's inequality the rest adds at most ``sum_{m+n>=2} |T_mn|_F
  ds^m du^n``. (With the first-order terms bounded by their norms instead, as
  :mod:`aerostate.lmi.proof` does in one variable, the bound did not close on 20 000 cells where a
  centre value was -0.09.) Cells that do not close are halved along the direction whose first-order
  term dominates, until every cell closes, a centre violates the LMI, or the cell budget is spent.
  Where it does not close the rate samples and the grid are refined and the SDP solved again.

What the certificate covers: every maneuver in the span range whose rate stays in the box and is
continuous with ``|r'| <= a_max`` (a rate jump is an impulse of acceleration; unlike a ``P(L)``
certificate of acceleration 0, this one does not cover rate jumps, since ``V`` would jump with
``P``). Hence ``acceleration > 0`` is required.

Solver: Clarabel through cvxpy. A block of this SDP couples four matrices (``P_lo`` and ``P_hi`` at
two grid spans), outside the two-matrix block structure of :mod:`aerostate.sdp`'s structured
solver; the problem is small (the measured solve times are in docs/lpv.md section 4).
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from ..checks import integer, real
from ..errors import InvalidParameterError
from ..specification import describe_maneuvers
from .box import initial_grid, validate_box
from .formulation import sample_points
from .proof import RELAX_FACTORS
from .quality import representative
from .rate_proof import RateProof, prove_rate_dependent

__all__ = ["LYAPUNOV_FORMS", "RateCertificate", "RateProof", "certify_rate_dependent", "prove_rate_dependent"]

log = logging.getLogger(__name__)

#: The Lyapunov functions a certificate can use: ``P(L)`` and ``P(L, r)``.
LYAPUNOV_FORMS = ("span", "span_rate")


@dataclass(frozen=True)
class RateCertificate:
    """Result of :func:`certify_rate_dependent` (``certify(..., lyapunov="span_rate")``).

    Attributes
    ----------
    status : str
        ``"feasible"`` (proven over the whole box), ``"infeasible"`` (the sampled SDP has no solution
        with the margin, or its solution is not proven after the refinements: ``message``),
        ``"solver_failed"`` or ``"model_not_representative"``.
    message : str
    rates, spans : (float, float)
    acceleration, decay, gamma : float
        The acceleration bound covered (m/s^2), the decay rate (1/s) and the amplification bound
        (``V``-ratio; amplitude ``sqrt(gamma)``) asked or minimised.
    grid : ndarray
        Spans of ``P_lo`` and ``P_hi`` (m).
    rate_samples : int
        Rates of the box at which the SDP imposed the LMI (the proof covers every rate).
    P_lo, P_hi : ndarray (g, f, f) or None
        Lyapunov matrices at the grid spans at ``r_lo`` and at ``r_hi``.
    gamma_proven : float
        ``max lambda_max(P) / min lambda_min(P)`` over the box (extremes at the grid spans and the
        box's ends: ``P`` is affine in ``r`` and piecewise affine in ``L``).
    worst_margin : float
        The proof's bound of the scaled LMI's ``lambda_max`` (negative: proven).
    decay_proven : float
        The decay rate proven: the one asked for when feasible; otherwise the smaller rate the bound
        still proves (``alpha - bound omega_ref / (2 min lambda_min P)``; negative: none).
    solver : dict
    """

    status: str
    message: str
    rates: tuple[float, float]
    spans: tuple[float, float]
    acceleration: float
    decay: float
    gamma: float
    grid: NDArray[np.float64]
    rate_samples: int
    worst_margin: float
    solver: dict
    P_lo: NDArray[np.float64] | None = field(default=None, repr=False)
    P_hi: NDArray[np.float64] | None = field(default=None, repr=False)
    gamma_proven: float = np.nan
    decay_proven: float = np.nan
    proof: str = "none"

    @property
    def feasible(self) -> bool:
        """``status == "feasible"``."""
        return self.status == "feasible"

    @property
    def success(self) -> bool:
        """The success flag every result has (here: :attr:`feasible`)."""
        return self.feasible

    @property
    def amplification(self) -> float:
        """The proven bound on ``|z(t)| / |z(0)|`` (``sqrt(gamma_proven)``; NaN when not feasible)."""
        return float(np.sqrt(self.gamma_proven)) if self.feasible else np.nan

    def statement(self) -> str:
        """What the certificate proves, in words (or why it proves nothing)."""
        if not self.feasible:
            return f"not certified ({self.status}): {self.message}"
        return (describe_maneuvers(self.spans, self.rates, self.decay, self.amplification, self.acceleration)
                + " (rate-dependent Lyapunov function P(L, r); the rate must be continuous)")

    def lyapunov(self, span: float, rate: float) -> tuple[NDArray, NDArray, NDArray]:
        """``(P, dP/dspan, dP/drate)`` at ``(span, rate)`` in the LPV model's coordinates.

        At a grid span the slope of the interval to its right is returned (the left one at the upper end).
        """
        where = "RateCertificate.lyapunov"
        if self.P_lo is None or self.P_hi is None:
            raise InvalidParameterError("certificate", self.status, "only a solved certificate has a Lyapunov "
                                        "matrix", where)
        g = self.grid
        L = real(span, "span", where, low=float(g[0]) - 1e-9, high=float(g[-1]) + 1e-9, unit="m")
        r_lo, r_hi = self.rates
        r = real(rate, "rate", where, low=r_lo, high=r_hi, unit="m/s")
        u = (r - r_lo) / (r_hi - r_lo)
        k = int(np.clip(np.searchsorted(g, L, side="right") - 1, 0, g.size - 2))
        t = (L - g[k]) / (g[k + 1] - g[k])
        lo = (1 - t) * self.P_lo[k] + t * self.P_lo[k + 1]
        hi = (1 - t) * self.P_hi[k] + t * self.P_hi[k + 1]
        dlo = (self.P_lo[k + 1] - self.P_lo[k]) / (g[k + 1] - g[k])
        dhi = (self.P_hi[k + 1] - self.P_hi[k]) / (g[k + 1] - g[k])
        return (1 - u) * lo + u * hi, (1 - u) * dlo + u * dhi, (hi - lo) / (r_hi - r_lo)


# ------------------------------------------------------------------------------------------------- the SDP


def _blocks(model, rates, g: NDArray, decay: float, accel: float, rate_samples: int, Sv: NDArray) -> list[NDArray]:
    """The linear maps ``G`` (row-major vec of the LMI matrix from the stacked svecs of ``P_lo``, ``P_hi``) of every
    sample span, rate sample and acceleration ``+-a_max``, in units of ``1 / omega_ref``."""
    f, w, n = int(model.free_states), float(model.omega_ref), g.size
    ms = Sv.shape[1]
    r_lo, r_hi = rates
    dr = r_hi - r_lo
    a_s = decay / w
    I = np.eye(f)
    us = np.linspace(0.0, 1.0, int(rate_samples))
    rows = []
    for L, k, t, sl in sample_points(g, 1):
        c = np.asarray(model.rate_polynomial(L), dtype=float)[:, :f, :f] / w
        wt = {k: 1.0} if t == 0 else {k: 1.0 - t, k + 1: t}
        for u in us:
            r = r_lo + u * dr
            for a in (-accel, accel):
                A = c[0] + r * c[1] + r * r * c[2] + a * c[3]
                for i, j in sl:
                    B: dict[int, NDArray] = {}

                    def add(q: int, mat_: NDArray, B=B) -> None:
                        B[q] = B.get(q, 0.0) + mat_

                    d = (r / w) / (g[j] - g[i])
                    e = a / (w * dr)
                    for kk, tw in wt.items():
                        add(kk, (1 - u) * tw * (A + a_s * I) - 0.5 * e * tw * I)
                        add(n + kk, u * tw * (A + a_s * I) + 0.5 * e * tw * I)
                    add(i, -0.5 * (1 - u) * d * I)
                    add(j, 0.5 * (1 - u) * d * I)
                    add(n + i, -0.5 * u * d * I)
                    add(n + j, 0.5 * u * d * I)
                    G = np.zeros((f * f, 2 * n * ms))
                    for q, Bq in B.items():
                        G[:, q * ms:(q + 1) * ms] = (np.kron(Bq.T, I) + np.kron(I, Bq.T)) @ Sv
                    rows.append(G)
    return rows


def _solve(model, rates, g: NDArray, decay: float, gamma: float | None, accel: float, rate_samples: int,
           margin: float, floor: float) -> dict:
    """One sampled SDP (Clarabel through cvxpy): ``{"status", "P_lo", "P_hi", "value", "time", "blocks"}``.

    The variables are the half-vectorised ``P_lo`` (rows ``0..g-1``) and ``P_hi`` (rows ``g..2g-1``); every
    block ``sum_q (B_q' X_q + X_q B_q)`` is one numpy linear map of them (as :mod:`aerostate.sdp.reference`).
    """
    import cvxpy as cp

    from ..sdp.problem import smat, svec_index, svec_map
    from ..sdp.reference import clarabel_solve

    t0 = time.perf_counter()
    f, n = int(model.free_states), g.size
    iu, ju, scale = svec_index(f)
    ms = iu.size
    Sv = svec_map(f)                                 # row-major vec of the symmetric matrix of an svec
    I = np.eye(f)
    p = cp.Variable((2 * n, ms))
    pv = cp.reshape(p, (2 * n * ms,), order="C")
    s = cp.Variable()
    minimise = gamma is None
    top = cp.Variable() if minimise else float(gamma)

    def mat(expr):
        M = cp.reshape(expr, (f, f), order="C")
        return 0.5 * (M + M.T)

    cons = []
    for q in range(2 * n):
        X = mat(Sv @ p[q])
        cons += [X >> I, top * I - X >> 0]
    rows = _blocks(model, rates, g, decay, accel, rate_samples, Sv)
    for G in rows:
        M = mat(G @ pv)
        cons.append((-margin * I if minimise else s * I) - M >> 0)
    blocks = len(rows)
    if minimise:
        prob = cp.Problem(cp.Minimize(top), cons)
    else:
        cons.append(s >= -floor)
        prob = cp.Problem(cp.Minimize(s), cons)
    try:
        clarabel_solve(prob)
    except cp.error.SolverError as exc:
        return {"status": "solver_failed", "message": f"Clarabel raised: {exc}", "time": time.perf_counter() - t0,
                "blocks": blocks}
    out = {"time": time.perf_counter() - t0, "blocks": blocks, "clarabel": prob.status}
    if prob.status in (cp.INFEASIBLE, cp.INFEASIBLE_INACCURATE):
        return {**out, "status": "infeasible", "message": "no rate-dependent P on this grid and these rate samples "
                "(Clarabel: infeasible)"}
    if prob.status not in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE) or p.value is None:
        return {**out, "status": "solver_failed", "message": f"Clarabel status {prob.status}"}
    P = smat(np.asarray(p.value), iu, ju, scale, f)
    value = float(top.value) if minimise else float(s.value)
    if not minimise and value >= -margin:
        return {**out, "status": "infeasible", "value": value, "message": f"the sampled SDP's best margin {value:.3g} "
                f"is not below -{margin:g}: no rate-dependent P on this grid proves the box"}
    return {**out, "status": "feasible", "P_lo": P[:n], "P_hi": P[n:], "value": value, "message": ""}


def certify_rate_dependent(model, rates: tuple[float, float], acceleration: float, decay: float = 0.0,
                           gamma: float | None = 1000.0, spans: tuple[float, float] | None = None,
                           grid: NDArray | None = None, rate_samples: int = 3, refinements: int = 3,
                           margin: float = 1e-6, floor: float = 1.0, check_model: bool = True) -> RateCertificate:
    """Certify a rate box with a rate-dependent Lyapunov function ``P(L, r)`` (module docstring).

    Parameters
    ----------
    model : LPVModel
    rates : (float, float)
        The box ``r_lo < r_hi`` (m/s, extension positive).
    acceleration : float
        Bound on ``|r'|`` (m/s^2, > 0): the certificate covers continuous rate profiles with it.
    decay : float
        Required decay rate (1/s).
    gamma : float or None
        Bound ``I <= P <= gamma I`` (amplitude ``sqrt(gamma)``), or None: minimise it.
    spans : (float, float), optional
        Span range (default the model's).
    grid : array, optional
        Spans of ``P_lo``, ``P_hi`` (default the model's grid inside ``spans``).
    rate_samples : int
        Rates (>= 2, ends included) at which the SDP imposes the LMI; doubled (less one) where the
        proof is limited by the rate.
    refinements : int
        How many times the rate samples or the failing grid intervals are refined and the SDP solved
        again when the proof does not close.
    margin, floor : float
        As :func:`aerostate.certify`.
    check_model : bool
        The model-quality guard first (:mod:`aerostate.lmi.quality`).

    Returns
    -------
    RateCertificate
    """
    where = "certify_rate_dependent"
    rates, spans = validate_box(model, rates, spans, decay, 1.0 if gamma is None else gamma, acceleration)
    if not rates[0] < rates[1]:
        raise InvalidParameterError("rates", rates, "a rate-dependent P needs a box r_lo < r_hi (a single rate has no "
                                    "rate to depend on: use certify)", where)
    acceleration = real(acceleration, "acceleration", where, low=0.0, low_open=True, unit="m/s^2",
                        allowed="it must be > 0 (m/s^2): a rate-dependent V jumps with a rate jump, so the certificate "
                        "covers bounded accelerations only; for acceleration 0 use certify")
    rate_samples = integer(rate_samples, "rate_samples", where, low=2)
    refinements = integer(refinements, "refinements", where, low=0)
    margin = real(margin, "margin", where, low=0.0, low_open=True)
    g = initial_grid(model, spans) if grid is None else np.asarray(grid, dtype=float)
    if g.ndim != 1 or g.size < 2 or np.any(np.diff(g) <= 0) or g[0] < spans[0] - 1e-9 or g[-1] > spans[1] + 1e-9:
        raise InvalidParameterError("grid", grid, "need >= 2 increasing spans covering the span range", where)
    nan = np.nan
    quality = representative(model, check_model, where)
    if quality is not None and not quality.ok:
        return RateCertificate("model_not_representative", quality.message, rates, spans, acceleration, decay,
                               nan if gamma is None else float(gamma), g, rate_samples, nan,
                               {"model_quality": quality.as_dict()})
    args = (model, rates, spans, float(acceleration), float(decay), rate_samples, refinements, float(margin),
            float(floor))
    if gamma is not None:
        return _refined(*args, g, float(gamma))
    # gamma=None: the bound minimised on the sampled SDP, then proven at a few slightly larger bounds
    # (the minimiser sits on the edge of the sampled conditions and is rarely proven between them)
    sol = _solve(model, rates, g, float(decay), None, float(acceleration), rate_samples, float(margin), float(floor))
    if sol["status"] != "feasible":
        return RateCertificate(sol["status"], sol["message"], rates, spans, acceleration, decay, nan, g, rate_samples,
                               nan, {"solver": "clarabel", "time": sol["time"], "total_time": sol["time"]})
    gmin = max(float(sol["value"]), 1.0)
    total, cert = sol["time"], None
    for factor in RELAX_FACTORS:
        cert = _refined(*args, g, gmin * factor)
        total += cert.solver.get("total_time", 0.0)
        cert.solver.update({"gamma_min": gmin, "factor": factor, "total_time": total})
        if cert.feasible:
            break
    return cert




def _refined(model, rates, spans, acceleration: float, decay: float, rate_samples: int, refinements: int,
             margin: float, floor: float, g: NDArray, gamma: float) -> RateCertificate:
    """The margin-form SDP at ``gamma``, proven, with the rate samples or the grid refined where the proof
    does not close (at most ``refinements`` times)."""
    nan = np.nan
    total, history = 0.0, []
    for it in range(refinements + 1):
        sol = _solve(model, rates, g, decay, gamma, acceleration, rate_samples, margin, floor)
        total += sol["time"]
        info = {"solver": "clarabel", "time": sol["time"], "total_time": total, "blocks": sol["blocks"],
                "refinements": it, "history": history, "grid_margin": sol.get("value", nan)}
        if sol["status"] != "feasible":
            return RateCertificate(sol["status"], sol["message"], rates, spans, acceleration, decay, gamma, g,
                                   rate_samples, nan, info)
        t0 = time.perf_counter()
        proof = prove_rate_dependent(model, g, sol["P_lo"], sol["P_hi"], rates, acceleration, decay)
        total += time.perf_counter() - t0
        info["total_time"] = total
        info["proof_cells"] = proof.cells
        history.append((g.size, rate_samples, proof.bound))
        ev = np.linalg.eigvalsh(np.concatenate([sol["P_lo"], sol["P_hi"]]))
        lam_min = float(ev[:, 0].min())
        gp = float(ev[:, -1].max() / lam_min) if lam_min > 0 else np.inf
        if proof.status == "unknown_form":
            return RateCertificate("infeasible", "the model's span dependence is not a known polynomial: a "
                                   "rate-dependent certificate cannot be proven", rates, spans, acceleration, decay,
                                   gamma, g, rate_samples, nan, info, sol["P_lo"], sol["P_hi"], gp)
        if proof.proven:
            return RateCertificate("feasible", "", rates, spans, acceleration, decay, gamma, g, rate_samples,
                                   proof.bound, info, sol["P_lo"], sol["P_hi"], gp, decay, "proven")
        decay_proven = decay - proof.bound * float(model.omega_ref) / (2 * lam_min) if lam_min > 0 else -np.inf
        if it == refinements:
            words = (f"it proves decay {decay_proven:.4g} 1/s only (asked {decay:g})" if decay_proven >= 0
                     else "it proves no decay")
            return RateCertificate("infeasible", f"the sampled SDP is feasible but its LMI is not proven between the "
                                   f"samples after {refinements} refinements (bound {proof.bound:.3g} > 0): not a "
                                   f"certificate; {words}", rates, spans, acceleration, decay, gamma, g, rate_samples,
                                   proof.bound, info, sol["P_lo"], sol["P_hi"], gp, decay_proven, "not_proven")
        if proof.rate_failing or not proof.failing:
            rate_samples = 2 * rate_samples - 1
        if proof.failing:
            mids = 0.5 * (g[1:] + g[:-1])
            g = np.sort(np.concatenate([g, mids[np.asarray(proof.failing, dtype=int)]]))
        log.info("rate-dependent certificate not proven (bound %.3g): %d spans, %d rate samples", proof.bound,
                 g.size, rate_samples)
    raise AssertionError("unreachable")
