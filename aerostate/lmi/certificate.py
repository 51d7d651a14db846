"""LMI certificates of a morphing wing's LPV model: decay rate and amplification over a rate box.

Formulation (docs/model.md section 7, docs/lpv.md). With the LPV model
``z' = A(L, r, a) z``, ``A = A0 + r A1 + r^2 A2 + a Aa`` (:mod:`aerostate.lpvmodel`) and
``L' = r``, a span-dependent Lyapunov function ``V = z' P(L) z`` proves

    |z(t)| <= sqrt(gamma) exp(-alpha t) |z(0)|

for every maneuver that stays in the span range with ``r(t)`` in ``[r_lo, r_hi]`` and
``|a(t)| <= a_max`` if

    I <= P(L) <= gamma I,
    A(L, r, a)' P(L) + P(L) A(L, r, a) + r dP/dL + 2 alpha P(L) <= 0

for all such ``(L, r, a)``. The condition is affine in ``(v1, v2, a) = (r, r^2, a)``, so it
suffices at the vertices of a polytope containing ``{(r, r^2)}`` x ``[-a_max, a_max]``: the
triangle ``(r_lo, r_lo^2), (r_hi, r_hi^2), ((r_lo + r_hi)/2, r_lo r_hi)`` contains the arc
(it lies below the chord and above both tangents). ``P`` is piecewise affine on a
certificate grid of spans (hat functions: one matrix per grid span, ``dP/dL`` constant on
each interval); the condition is imposed at every grid span with each neighbouring slope.
Between grid spans it is *not* implied, so every feasible solution is re-checked by
eigenvalues on a dense set of spans and rates (:attr:`Certificate.worst_margin`); where
the check fails the grid is refined there and the problem solved again. A certificate is
``"feasible"`` only after it passed that check.

Numerics: the LPV states are energy coordinates and time is measured in units of
``1 / omega_ref`` inside the solver (without such scaling Clarabel failed outright, docs/model.md
section 7); ``P`` is invariant under the time scaling and ``alpha`` is converted back, so
:meth:`Certificate.lyapunov` is in the coordinates and seconds of
:meth:`aerostate.LPVModel.at`.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field, replace

import numpy as np
from numpy.typing import NDArray

from ..checks import choice, integer, real, reals
from ..compat import LegacyTuple, warn_deprecated
from ..errors import InvalidParameterError
from ..interpolation import piecewise_linear, piecewise_linear_slope
from ..lpvmodel import LPVModel
from ..specification import Spec, describe_maneuvers, from_spec
from .box import initial_grid, validate_box
from .formulation import rate_vertices
from .gain import GainCertificate, l2_gain
from .proof import proven_decay
from .quality import NOT_REPRESENTATIVE, representative
from .rate_lyapunov import LYAPUNOV_FORMS, RateCertificate, certify_rate_dependent
from .solver import SOLVERS, SDPSolution, solve_sdp
from .verify import Verifier

__all__ = ["DEFAULT_DECAY", "DEFAULT_GAMMA", "Certificate", "DecayRate", "certificate_of", "certify", "decay_rate", "initial_grid", "spec_shortcuts", "rate_vertices", "solve_grid",
           "validate_box"]

log = logging.getLogger(__name__)

#: Default amplification bound of :func:`certify` (|z| at most sqrt(1000) ~ 32 times its start).
DEFAULT_GAMMA = 1000.0
#: Default required decay rate (1/s).
DEFAULT_DECAY = 0.0


@dataclass(frozen=True)
class Certificate:
    """Result of :func:`certify`.

    Attributes
    ----------
    status : str
        ``"feasible"`` (a verified certificate), ``"infeasible"`` (no piecewise-affine ``P``
        on the grid proves it, or one that satisfied the grid conditions failed the dense
        re-check after the last refinement: see ``message``), ``"solver_failed"``, or
        ``"model_not_representative"`` (not solved: the LPV model fails the model-quality guard of
        :mod:`aerostate.lmi.quality`; ``message`` says where, ``solver["model_quality"]`` the numbers).
    message : str
    rates, spans : (float, float)
        The certified rate box (m/s) and span range (m).
    acceleration : float
        Bound on ``|Ldot_dot|`` (m/s^2) the certificate covers.
    decay, gamma : float
        The proven decay rate (1/s) and amplification bound (``V``-ratio; amplitude
        ``sqrt(gamma)``). (``alpha`` is the deprecated name of ``decay``.)
    grid : ndarray
        Spans of the piecewise-affine ``P`` (m).
    gamma_proven : float
        ``max lambda_max(P) / min lambda_min(P)`` over the span range (at most ``gamma``): the
        amplification bound the Lyapunov matrix actually proves, ``|z(t)|^2 <= gamma_proven
        exp(-2 alpha t) |z(0)|^2``.
    worst_margin : float
        An upper bound of the largest eigenvalue of ``(A'P + PA + r dP/dL + 2 alpha P) / omega_ref``
        over the whole box, spans between the samples included (:mod:`aerostate.lmi.proof`; negative:
        proven); the largest sampled value when the model's form does not allow a proof
        (``proof == "sampled_only"``); NaN when there was nothing to check.
    proof : str
        ``"proven"`` (the LMI holds at every span, rate and acceleration of the box),
        ``"sampled_only"`` (a feedback of unknown span dependence: checked at the dense samples
        only), ``"not_proven"`` or ``"none"`` (nothing to check).
    decay_proven : float
        The decay rate actually proven (1/s): the one asked for when feasible; when the proof did
        not close, the smaller rate the bound still proves (negative: none). NaN when unknown.
    solver : dict
        Solver name, status, solve time, problem size, refinements.
    """

    status: str
    message: str
    rates: tuple[float, float]
    spans: tuple[float, float]
    acceleration: float
    decay: float
    gamma: float
    grid: NDArray[np.float64]
    worst_margin: float
    solver: dict
    P: NDArray[np.float64] | None = field(default=None, repr=False)
    gamma_proven: float = np.nan
    proof: str = "none"
    decay_proven: float = np.nan

    @property
    def feasible(self) -> bool:
        """``status == "feasible"``."""
        return self.status == "feasible"

    @property
    def success(self) -> bool:
        """The success flag every result has (here: :attr:`feasible`)."""
        return self.feasible

    @property
    def alpha(self) -> float:
        """Deprecated name of :attr:`decay`."""
        warn_deprecated("Certificate.alpha", "Certificate.decay")
        return self.decay

    @property
    def amplification(self) -> float:
        """The proven bound on ``|z(t)| / |z(0)|`` (``sqrt(gamma_proven)``; NaN when not feasible)."""
        return float(np.sqrt(self.gamma_proven)) if self.feasible else np.nan

    def statement(self) -> str:
        """What the certificate proves, in words (or why it proves nothing)."""
        if not self.feasible:
            return f"not certified ({self.status}): {self.message}"
        return describe_maneuvers(self.spans, self.rates, self.decay, self.amplification, self.acceleration)

    def lyapunov(self, span: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``(P, dP/dspan)`` at ``span``, in the LPV model's coordinates (``dP`` per metre).

        At a grid span the slope of the interval to its right is returned (the left one at
        the upper end).
        """
        if self.P is None:
            raise InvalidParameterError("certificate", self.status, "only a feasible certificate has a "
                                        "Lyapunov matrix", "Certificate.lyapunov")
        return _interp_P(self.grid, self.P, float(span))


def _interp_P(grid: NDArray, P: NDArray, span: float) -> tuple[NDArray, NDArray]:
    if not grid[0] - 1e-9 <= span <= grid[-1] + 1e-9:
        raise InvalidParameterError("span", span, f"it must lie in the certified range [{grid[0]}, {grid[-1]}] m",
                                    "Certificate.lyapunov")
    return piecewise_linear(grid, P, span, side="right"), piecewise_linear_slope(grid, P, span, side="right")


def certify(model: LPVModel, rates: tuple[float, float] = (0.0, 0.0), spans: tuple[float, float] | None = None,
            decay: float = DEFAULT_DECAY, gamma: float | None = DEFAULT_GAMMA, acceleration: float = 0.0,
            grid: NDArray | None = None, refinements: int = 2, margin: float = 1e-6,
            dense_spans: int = 8, dense_rates: int = 11, solver: str = "structured",
            early: bool = True, performance: tuple | None = None, *,
            spec: Spec | None = None, check_model: bool = True,
            lyapunov: str = "span", state_decay: bool = True) -> Certificate | GainCertificate | RateCertificate:
    """Search a piecewise-affine Lyapunov matrix proving decay ``decay`` and bound ``gamma``.

    The specification is one :class:`~aerostate.Spec` with absolute numbers (``spec=``: its
    ``rates``, ``spans``, ``decay``, ``amplification`` and acceleration bound at the box's largest
    rate) or the keyword shortcuts ``rates``, ``spans``, ``decay``, ``gamma``, ``acceleration``,
    not both.

    With ``performance=(input, output)`` (e.g. ``("gust", "root_bending_moment")``) it proves a
    rate-bounded L2-gain bound instead: :func:`aerostate.lmi.l2_gain` on the same box, grid and
    refinements, returning a :class:`~aerostate.lmi.GainCertificate`.

    Parameters
    ----------
    model : LPVModel
        Open or closed loop (:meth:`LPVModel.with_feedback`).
    rates : (float, float)
        Morphing-rate box ``[r_lo, r_hi]`` (m/s, extension positive).
    spans : (float, float), optional
        Span range (default the model's).
    decay : float
        Required decay rate ``alpha`` (1/s) of ``|z|``.
    gamma : float or None
        Bound on ``P`` (``I <= P <= gamma I``): the amplitude grows at most ``sqrt(gamma)``.
        None: find the smallest bound for which a ``P`` exists on the grid (then reported
        in ``gamma``).
    acceleration : float
        Bound on the morphing acceleration (m/s^2); 0 covers constant-rate segments only (a
        jump of the rate is an impulse of acceleration that moves the state: see docs/lpv.md).
    grid : array, optional
        Spans of ``P`` (default the model's grid inside ``spans``).
    refinements : int
        How many times intervals that fail the dense re-check are halved and the problem
        solved again.
    margin : float
        Strictness of the grid conditions (``<= -margin I`` in the scaled problem).
    dense_spans, dense_rates : int
        Points per interval and rates of the dense re-check.
    solver : {"structured", "clarabel"}
        The structured interior-point method (default; docs/sdp-solver.md) or Clarabel through
        cvxpy (the reference). A failed structured solve is handed to Clarabel, and
        ``solver["fallback"]`` and ``message`` say so.
    performance : (str or tuple of str, str or tuple of str), optional
        Input(s) and output(s) of a rate-bounded L2-gain bound (bounded-real lemma with the
        span-dependent ``P``; docs/control.md). ``decay`` and ``gamma`` belong to the stability
        certificate and must keep their defaults; the bound is solved with Clarabel (``solver``
        must be ``"clarabel"`` or the default, which then means Clarabel).
    early : bool
        Structured solver, given ``gamma``: stop each solve as soon as its verdict is settled,
        i.e. an iterate's ``P`` passes the dense re-check with ``lambda_max / lambda_min <= gamma``
        (certified) or the proven lower bound on the margin exceeds ``-margin`` (not
        certified). The returned ``P`` is then that iterate, not the optimum.
    spec : Spec, optional
        The specification as one object (instead of the shortcuts).
    check_model : bool
        First check that the model represents the wing (:mod:`aerostate.lmi.quality`: frozen flutter
        against p-k at the grid spans, mid-interval error); a model that fails is not solved and the
        certificate has status ``"model_not_representative"``. False: certify the model alone.
    lyapunov : {"span", "span_rate"}
        ``"span"``: ``P(L)`` (this function's certificate). ``"span_rate"``: ``P(L, r)``, affine in the
        rate, for a box ``r_lo < r_hi`` with ``acceleration > 0``
        (:func:`aerostate.lmi.certify_rate_dependent`, a :class:`~aerostate.lmi.RateCertificate`; solved
        by Clarabel whatever ``solver`` says, and ``solver["solver"]`` says so; ``refinements`` and
        ``margin`` are passed on, the dense-check options do not apply).
    state_decay : bool
        When the grid conditions are feasible but the proof does not close, find the decay rate the
        Lyapunov matrix still proves (a tight proof and a bisection on it: ``decay_proven`` and the
        message). False: skip that (``decay_proven`` NaN), for a search that tries another bound next.

    Examples
    --------
    >>> import aerostate
    >>> from functools import partial
    >>> m = aerostate.lpv(partial(aerostate.asapp, outboard_ea=0.33), 90.0, spans=(6.096, 6.858),
    ...                   modes=2, lags=1)
    >>> certify(m, rates=(0.0, 2.0), gamma=1e3).status       # 2 modes never flutter: not the wing
    'model_not_representative'
    >>> c = certify(m, rates=(0.0, 2.0), gamma=1e3, check_model=False)      # a certificate of the model alone
    >>> c.status, c.worst_margin < 0, c.gamma_proven <= 1e3
    ('feasible', True, True)
    >>> P, dP_dspan = c.lyapunov(6.5)
    >>> s = aerostate.Spec(rates=(0.0, 2.0), decay=0.0, amplification=1e3 ** 0.5)
    >>> certify(m, spec=s, check_model=False).status
    'feasible'
    """
    rates, spans, decay, gamma, acceleration = spec_shortcuts(spec, "certify", rates, spans, decay, gamma,
                                                              acceleration)
    if choice(lyapunov, "lyapunov", LYAPUNOV_FORMS, "certify") == "span_rate" or performance is not None:
        return _other_form(model, rates, spans, decay, gamma, acceleration, grid, refinements, margin, solver,
                           performance, check_model, lyapunov)
    rates, spans = validate_box(model, rates, spans, decay, gamma, acceleration)
    refinements = integer(refinements, "refinements", "certify", low=0)
    margin = real(margin, "margin", "certify", low=0.0, low_open=True)
    dense_spans = integer(dense_spans, "dense_spans", "certify", low=2)
    dense_rates = integer(dense_rates, "dense_rates", "certify", low=2)
    choice(solver, "solver", SOLVERS, "certify")
    for flag, v in (("early", early), ("state_decay", state_decay)):
        if not isinstance(v, (bool, np.bool_)):
            raise InvalidParameterError(flag, v, "it must be True or False", "certify")
    g = initial_grid(model, spans) if grid is None else np.asarray(reals(grid, "grid", "certify", min_size=2,
                                                                         increasing=True, unit="m"))
    if g.ndim != 1 or g.size < 2 or np.any(np.diff(g) <= 0) or g[0] < spans[0] - 1e-9 or g[-1] > spans[1] + 1e-9:
        raise InvalidParameterError("grid", grid, "need >= 2 increasing spans covering the span range", "certify")
    quality = representative(model, check_model, "certify")            # the model-quality guard
    if quality is not None and not quality.ok:
        return Certificate("model_not_representative", quality.message, rates, spans, float(acceleration),
                           float(decay), np.nan if gamma is None else float(gamma), g, np.nan,
                           {"model_quality": quality.as_dict()})
    total = 0.0
    cert = None
    for it in range(int(refinements) + 1):
        t0 = time.perf_counter()
        check = Verifier(model, g, rates, acceleration, decay, dense_spans, dense_rates)
        accept = None
        if early and gamma is not None and solver == "structured":
            def accept(P: NDArray, check=check) -> bool:   # the dense sample only: the proof follows the solve
                ev = np.linalg.eigvalsh(P)
                return bool(ev[:, 0].min() > 0 and ev[:, -1].max() <= gamma * ev[:, 0].min()
                            and check.dense(P)[0] < 0)
        cert = solve_grid(model, rates, g, decay, gamma, acceleration, margin, solver=solver, accept=accept,
                          stop_above=-margin if accept is not None else None)
        if cert.status == "feasible":
            worst, bad = check(cert.P)
            if worst >= 0 and cert.solver.get("early") and cert.solver.get("status") == "stopped":
                # the early iterate passed the sample but not the proof: the optimum on this grid has
                # the largest margin, so solve it fully before refining the grid
                full = solve_grid(model, rates, g, decay, gamma, acceleration, margin, solver=solver)
                if full.status == "feasible":
                    cert = _with(full, solver={**full.solver, "early_not_proven": True})
                    worst, bad = check(cert.P)
            ev = np.linalg.eigvalsh(cert.P)  # lambda_max is convex, lambda_min concave: extremes at nodes
            cert = _with(cert, worst_margin=worst, gamma_proven=float(ev[:, -1].max() / ev[:, 0].min()),
                         proof=check.proof_status, decay_proven=decay if worst < 0 else np.nan)
        total += time.perf_counter() - t0
        cert.solver["refinements"] = it
        cert.solver["total_time"] = total
        if cert.status != "feasible" or cert.worst_margin < 0:
            return cert
        if it == int(refinements):
            break
        mids = 0.5 * (g[1:] + g[:-1])
        g = np.sort(np.concatenate([g, mids[np.asarray(bad, dtype=int)]]))
        log.info("certificate not proven between its samples (bound %.3g); refining to %d spans", worst, g.size)
    if not state_decay:
        return _with(cert, status="infeasible", decay_proven=np.nan,
                     message=f"the grid conditions were feasible but the LMI is not proven between the samples after "
                     f"{refinements} refinements (bound {cert.worst_margin:.3g} > 0): not a certificate of the "
                     "specification (the decay it proves was not sought)")
    tight = check.tight(cert.P)
    decay_proven = proven_decay(model, g, cert.P, rates, acceleration, decay, at=tight) \
        if check.proof_status != "sampled_only" else np.nan
    cert = _with(cert, decay_proven=decay_proven)
    words = (f"it proves decay {decay_proven:.4g} 1/s only (asked {decay:g})" if decay_proven >= 0 else
             "it proves no decay" if np.isfinite(decay_proven) or decay_proven < 0 else "")
    return _with(cert, status="infeasible",
                 message=f"the grid conditions were feasible but the LMI is not proven between the samples after "
                 f"{refinements} refinements (bound {tight.bound:.3g} > 0; largest sampled {tight.sampled:.3g}): "
                 f"not a certificate of the specification; {words}")


def spec_shortcuts(spec: Spec | None, where: str, rates, spans, decay, gamma, acceleration) -> tuple:
    """``(rates, spans, decay, gamma, acceleration)`` of a certificate from ``spec`` or the shortcuts
    (:func:`aerostate.specification.from_spec`; the defaults are :func:`certify`'s)."""
    if spec is not None:
        spec.require_absolute(where)
    kw = from_spec(spec, where, rates=(rates, (0.0, 0.0)), spans=(spans, None), decay=(decay, DEFAULT_DECAY),
                   gamma=(gamma, DEFAULT_GAMMA), acceleration=(acceleration, 0.0))
    if spec is not None:
        kw["acceleration"] = spec.acceleration_at(max(abs(float(x)) for x in kw["rates"]))
    return kw["rates"], kw["spans"], kw["decay"], kw["gamma"], kw["acceleration"]


def _other_form(model, rates, spans, decay, gamma, acceleration, grid, refinements, margin, solver, performance,
                check_model, lyapunov):
    """``certify`` with ``lyapunov="span_rate"`` (:func:`certify_rate_dependent`) or ``performance=`` (:func:`_gain`)."""
    if lyapunov == "span_rate":
        if performance is not None:
            raise InvalidParameterError("lyapunov", lyapunov, "an L2-gain bound uses P(L): leave lyapunov='span' "
                                        "with performance=", "certify")
        return certify_rate_dependent(model, rates, acceleration, decay, gamma, spans, grid,
                                      refinements=integer(refinements, "refinements", "certify", low=0),
                                      margin=margin, check_model=check_model)
    return _gain(model, rates, spans, decay, gamma, acceleration, grid, refinements, margin, solver, performance,
                 check_model)


def _gain(model, rates, spans, decay, gamma, acceleration, grid, refinements, margin, solver, performance,
          check_model=True):
    """``certify(..., performance=...)``: the L2-gain bound, refusing options that do not apply to it."""
    if decay != DEFAULT_DECAY or gamma != DEFAULT_GAMMA:
        raise InvalidParameterError("decay/gamma", (decay, gamma), "an L2-gain bound has no decay rate or amplitude "
                                    "bound: leave them at their defaults with performance=", "certify")
    choice(solver, "solver", SOLVERS, "certify")
    quality = representative(model, check_model, "certify")            # the model-quality guard
    if quality is not None and not quality.ok:
        raise InvalidParameterError("model", NOT_REPRESENTATIVE, "it does not represent the wing: " + quality.message,
                                    "certify")
    return l2_gain(model, rates, performance, spans=spans, acceleration=acceleration, grid=grid,
                   refinements=refinements, margin=margin)


def _with(cert: Certificate, **kw) -> Certificate:
    return replace(cert, **kw)


def solve_grid(model: LPVModel, rates, g: NDArray, decay: float, gamma: float | None, acceleration: float,
               margin: float, solver: str = "structured", accept=None, stop_above: float | None = None) -> Certificate:
    """One SDP solve on the grid ``g``, as a (not yet re-checked) :class:`Certificate`."""
    sol = solve_sdp(model, rates, g, decay, gamma, acceleration, margin, solver=solver, accept=accept,
                    stop_above=stop_above)
    return certificate_of(sol, rates, g, decay, acceleration)


def certificate_of(sol: SDPSolution, rates, g: NDArray, decay: float, acceleration: float) -> Certificate:
    """The :class:`Certificate` of an SDP solution (status and ``P`` as solved; not yet re-checked)."""
    span = (float(g[0]), float(g[-1]))
    gamma = np.nan if sol.gamma is None else sol.gamma
    return Certificate(sol.status, sol.message, rates, span, acceleration, decay, gamma, g, sol.grid_margin,
                       sol.info, sol.P)


@dataclass(frozen=True)
class DecayRate(LegacyTuple):
    """Result of :func:`decay_rate`.

    Attributes
    ----------
    status : str
        ``"certified"`` (``decay`` is proven) or ``"not_certified"`` (not even decay 0 is).
    decay : float or None
        The largest certified decay rate found (1/s), to the bisection's tolerance.
    certificate : Certificate
        The certificate of ``decay`` (or the failed one at decay 0).
    """

    status: str
    decay: float | None
    certificate: Certificate

    @property
    def success(self) -> bool:
        """``status == "certified"``."""
        return self.status == "certified"

    #: ``decay, certificate = decay_rate(...)`` still unpacks, with a DeprecationWarning, for one release.
    _legacy_fields = ("decay", "certificate")


def decay_rate(model: LPVModel, rates: tuple[float, float] = (0.0, 0.0), spans: tuple[float, float] | None = None,
               gamma: float = DEFAULT_GAMMA, acceleration: float = 0.0, tolerance: float = 0.02,
               upper: float | None = None, check_model: bool = True) -> DecayRate:
    """Largest certified decay rate ``alpha`` (1/s) for a rate box, by bisection.

    ``tolerance`` is relative to ``upper`` (default: the largest frozen ``-Re(lambda)`` bound,
    ``min over spans of -max Re`` of the frozen eigenvalues).
    """
    c0 = certify(model, rates, spans, 0.0, gamma, acceleration, check_model=check_model)
    if not c0.feasible:
        return DecayRate("not_certified", None, c0)
    if upper is None:
        lo_, hi_ = c0.spans
        upper = min(-float(np.max(model.frozen_eigenvalues(L, 0.0).real)) for L in np.linspace(lo_, hi_, 9))
        upper = max(upper, 1e-6) * 1.05
    lo, hi, best = 0.0, float(upper), c0
    while hi - lo > tolerance * upper:
        mid = 0.5 * (lo + hi)
        c = certify(model, rates, spans, mid, gamma, acceleration, check_model=check_model)
        if c.feasible:
            lo, best = mid, c
        else:
            hi = mid
    return DecayRate("certified", lo, best)
