"""Certified extension and retraction rate limits at each airspeed.

What enters: an LPV model (or a wing family, or a callable ``speed -> LPVModel`` such as a
closed loop designed per airspeed) and the specification: decay rate, amplification bound
and the accelerations a maneuver may use (:mod:`aerostate.specification`), absolute or relative to
the frozen wing. What leaves: :class:`RateLimits` per airspeed, each limit a proven lower
bound of the true one, with its status (``"limited"``, ``"certified_to_search_limit"``,
``"no_stable_rate"``, ``"frozen_not_certified"``, ``"solver_failed"``), the statement of what
was proven in words, the certificates at the limits and, beside them, the simulated one-way
transit limits of the same model (:mod:`aerostate.lpvmodel.truth`).
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..checks import choice, integer, interval, is_number, real, reals
from ..errors import InvalidParameterError
from ..lmi.certificate import Certificate, certify, decay_rate, initial_grid, solve_grid, validate_box
from ..lmi.quality import NOT_REPRESENTATIVE, representative
from ..lmi.rate_lyapunov import RateCertificate
from ..lmi.solver import SOLVERS
from ..specification import DEFAULT_DECAY_FRACTION, DEFAULT_GAMMA_FACTOR, Spec, search_shortcuts
from .search import DEFAULT_GRID_BUDGET, DirectionLimit, converged_limit, lyapunov_setting

__all__ = ["DEFAULT_DECAY_FRACTION", "DEFAULT_GAMMA_FACTOR", "SEARCHES", "RateLimits", "rate_limits"]

log = logging.getLogger(__name__)

#: Largest amplification bound tried when classifying a frozen wing that no P certifies.
_GAMMA_CAP = 1e6
#: How the limit is bracketed: bisection on the verdicts, or the Illinois variant of regula falsi
#: on the SDP margin (needs the optimal margins: ``early=False``).
SEARCHES = ("bisection", "illinois")


@dataclass(frozen=True)
class RateLimits:
    """Certified extension and retraction rate limits at one airspeed.

    Attributes
    ----------
    speed : float
    extension_limit, retraction_limit : float or None
        Largest certified rate (m/s; retraction as a positive number). With status
        ``"certified_to_search_limit"`` it is the search limit (a lower bound of the true
        limit); None when nothing is certified (``"no_stable_rate"``, ``"frozen not
        certified"``: the frozen wing itself does not meet the specification; plotted at 0).
    extension_status, retraction_status : str
        ``"limited"`` (bracketed to ``tolerance``), ``"certified_to_search_limit"``,
        ``"no_stable_rate"``, ``"frozen_not_certified"`` or ``"solver_failed"``.
    status : str
        ``"no_stable_rate"`` when a frozen eigenvalue (rate 0, dense spans) has
        ``Re >= -decay`` somewhere in the span range; ``"frozen_not_certified"`` when it does not
        but no Lyapunov matrix within ``gamma`` proves the frozen wing;
        ``"certified_to_search_limit"`` when both directions are; ``"limited"`` when at least one limit was found;
        ``"solver_failed"`` when the frozen-wing solve failed. A failed solve during the search
        counts as not certified (the limit stays a proven lower bound): ``solver_failures``
        counts them and ``message`` lists them.
    decay, gamma : float
        The specification used (1/s; ``I <= P <= gamma I``: amplification ``sqrt(gamma)``).
    acceleration : float
        Fixed acceleration bound (m/s^2) when ``ramp_time`` is None (0: constant-rate segments).
    ramp_time : float or None
        Time in which a maneuver reaches its rate: the bound at rate ``r`` is ``(pi/2) r / ramp_time``.
    spec : Spec
        The resolved specification (its kind, what a relative part is relative to, the words).
    gamma_frozen : float or None
        Smallest amplification bound certifying the frozen wing (relative spec).
    frozen_growth : float
        Largest frozen real part over the span range at rate 0 (1/s).
    simulated_extension_limit, simulated_retraction_limit : float or None
        The simulated one-way limits: the smallest constant rate whose transit through the
        span range breaks the specification (``max_t |Phi(t, 0)| e^{decay t} > sqrt(gamma)``,
        :func:`aerostate.lpvmodel.transit_limit`); the search limit with status
        ``"meets_spec_to_search_limit"``; None when not computed.
    simulated_extension_status, simulated_retraction_status : str
    model_quality : ModelQuality or None
        The model-quality guard's verdict (:mod:`aerostate.lmi.quality`); None when not checked.
    grid : dict
        ``"extension"``/``"retraction"`` -> the spans (m) of the Lyapunov matrix of the certificate at
        the reported limit (refined where the LMI binds, :mod:`aerostate.envelope.search`).
    extension_converged, retraction_converged : bool
        Refining that grid once more moved the limit by less than the grid tolerance (or the limit is
        the search limit); False when the grid budget ran out first: the limit is then the value so
        far, a proven lower bound, and :meth:`statement` says "not converged at N spans".
    grid_history : dict
        Per direction, ``(grid spans, limit)`` after each search of the refinement.
    certificates : dict
        ``"extension"``/``"retraction"`` -> the certificate at the reported limit.
    solves : int
    wall_time, simulation_time : float
        Seconds for the certificates and for the simulated limits.
    """

    speed: float
    extension_limit: float | None
    retraction_limit: float | None
    extension_status: str
    retraction_status: str
    status: str
    decay: float
    gamma: float | None
    acceleration: float
    tolerance: float
    search_limit: float
    spans: tuple[float, float]
    certified_decay: float | None = None
    decay_box: tuple[float, float] | None = None
    gamma_frozen: float | None = None
    frozen_growth: float = np.nan
    message: str = ""
    solver_failures: int = 0
    certificates: dict = field(default_factory=dict, repr=False)
    solves: int = 0
    wall_time: float = 0.0
    ramp_time: float | None = None
    spec: Spec | None = field(default=None, repr=False)
    simulated_extension_limit: float | None = None
    simulated_retraction_limit: float | None = None
    simulated_extension_status: str = "not_computed"
    simulated_retraction_status: str = "not_computed"
    simulation_time: float = 0.0
    model_quality: Any = field(default=None, repr=False)
    grid: dict = field(default_factory=dict, repr=False)
    extension_converged: bool = False
    retraction_converged: bool = False
    grid_history: dict = field(default_factory=dict, repr=False)

    @property
    def converged(self) -> bool:
        """Both directions' limits converged in the grid of ``P`` (False when either was not searched)."""
        return bool(self.extension_converged and self.retraction_converged)

    @property
    def amplification(self) -> float | None:
        """The specification's bound on ``|z(t)| / |z(0)|`` (``sqrt(gamma)``)."""
        return None if self.gamma is None else float(np.sqrt(self.gamma))

    def limit(self, direction: str) -> tuple[float | None, str]:
        """``(limit, status)`` of ``"extension"`` or ``"retraction"``."""
        choice(direction, "direction", ("extension", "retraction"), "RateLimits.limit")
        return getattr(self, f"{direction}_limit"), getattr(self, f"{direction}_status")

    def statement(self, direction: str) -> str:
        """What is certified in ``direction``, in words (with the specification's numbers)."""
        lim, st = self.limit(direction)
        if lim is None or self.spec is None:
            return f"{direction}: nothing certified ({st}). {self.message}".strip()
        box = (0.0, lim) if direction == "extension" else (-lim, 0.0)
        text = f"{direction} {'certified to the search limit (a lower bound)' if st != 'limited' else 'certified'}: "
        spans = np.size(self.grid.get(direction, ()))
        if not getattr(self, f"{direction}_converged"):
            text = (f"{direction} not converged at {spans} spans ({lim:.3g} m/s so far, a proven lower bound; "
                    "raise grid_budget): ")
        how = (" (proven with a rate-dependent Lyapunov function P(L, r); the rate must be continuous)"
               if isinstance(self.certificates.get(direction), RateCertificate) else "")
        return text + self.spec.statement(box) + how

    def as_dict(self) -> dict:
        """The JSON record of ``aerostate rate-limits``."""
        out = {"speed": self.speed, "extension_limit": self.extension_limit,
               "retraction_limit": self.retraction_limit, "status": self.status,
               "extension_status": self.extension_status, "retraction_status": self.retraction_status,
               "decay": self.decay, "gamma": self.gamma, "amplification": self.amplification,
               "acceleration": self.acceleration, "ramp_time": self.ramp_time,
               "spec": None if self.spec is None else self.spec.kind,
               "spec_words": None if self.spec is None else self.spec.statement(),
               "extension_statement": self.statement("extension"),
               "retraction_statement": self.statement("retraction"),
               "tolerance": self.tolerance, "search_limit": self.search_limit, "spans": list(self.spans),
               "certified_decay": self.certified_decay, "gamma_frozen": self.gamma_frozen,
               "frozen_growth": self.frozen_growth, "message": self.message, "solves": self.solves,
               "solver_failures": self.solver_failures, "wall_time": self.wall_time,
               "simulated_extension_limit": self.simulated_extension_limit,
               "simulated_retraction_limit": self.simulated_retraction_limit,
               "simulated_extension_status": self.simulated_extension_status,
               "simulated_retraction_status": self.simulated_retraction_status,
               "simulation_time": self.simulation_time, "converged": self.converged,
               "extension_converged": self.extension_converged, "retraction_converged": self.retraction_converged,
               "extension_grid_spans": int(np.size(self.grid.get("extension", ()))),
               "retraction_grid_spans": int(np.size(self.grid.get("retraction", ())))}
        out.update(self.model_quality.as_dict() if self.model_quality else {"model_status": "not_checked"})
        return out


def rate_limits(model_or_family=None, speeds=None, spans: tuple[float, float] = (6.096, 7.62),
                decay: float | None = None, decay_fraction: float = DEFAULT_DECAY_FRACTION,
                gamma: float | None = None, gamma_factor: float = DEFAULT_GAMMA_FACTOR, acceleration: float = 0.0,
                tolerance: float = 0.25, search_limit: float = 10.0, decay_box: tuple[float, float] | None = None,
                executor=None, *, amplification: float | None = None, ramp_time: float | None = None,
                models=None, solver: str = "structured", early: bool = True, search: str = "bisection",
                simulate: bool = True, spec: Spec | None = None, check_model: bool = True,
                grid_budget: int | None = DEFAULT_GRID_BUDGET, grid_tolerance: float | None = None,
                lyapunov: str = "span", **lpv_options) -> list[RateLimits]:
    """Certified extension and retraction rate limits at each airspeed.

    The specification is one :class:`~aerostate.Spec` (``spec=``) or its keyword shortcuts
    (``spans``, ``decay``, ``decay_fraction``, ``amplification`` or ``gamma``, ``gamma_factor``,
    ``acceleration``, ``ramp_time``), not both; a spec's ``rates`` are not used (the rate is
    what is searched).

    Parameters
    ----------
    model_or_family : LPVModel or callable, optional
        An LPV model (then ``speeds`` must be its airspeed) or a wing family
        ``span -> Wing`` (an LPV model is built per airspeed with ``lpv_options``).
    speeds : float or sequence of float
        Airspeeds (m/s).
    spans : (float, float)
        Span range of the maneuvers (m).
    decay : float, optional
        Required decay rate of ``|z|`` (1/s, absolute). Default (relative): ``decay_fraction``
        times the frozen wing's own decay rate over the span range (``-max Re lambda`` at rate
        0): the maneuver may use up the rest of the frozen margin.
    decay_fraction : float
        See ``decay``.
    amplification : float, optional
        Bound on the transient growth ``|z(t)| / |z(0)|`` (absolute; ``gamma = amplification^2``).
    gamma : float, optional
        The same as a bound on ``P`` (``I <= P <= gamma I``). Default (relative, when neither is
        given): ``gamma_factor`` times the smallest bound that certifies the frozen wing
        (rate 0) over the span range, ``gamma_frozen``: the maneuver may cost at most
        ``sqrt(gamma_factor)`` in amplitude over what the frozen wing itself needs.
    gamma_factor : float
        See ``gamma``.
    acceleration : float
        Fixed bound on the morphing acceleration (m/s^2); 0 (default) certifies constant-rate
        segments only.
    ramp_time : float, optional
        Instead of ``acceleration``: maneuvers reach their rate ``r`` in this time (s), so the
        certificate of a box up to ``r`` covers ``|a| <= (pi/2) r / ramp_time`` (the peak of the
        half-sine ramp of :func:`aerostate.schedule.ramp` with ``smoothing=ramp_time``).
    tolerance : float
        Width (m/s) to which each limit is bracketed.
    search_limit : float
        Largest rate searched (m/s).
    decay_box : (float, float), optional
        Also certify the largest decay rate for this rate box.
    executor : concurrent.futures.Executor, optional
        Runs the extension and the retraction search of each airspeed concurrently (e.g.
        :func:`aerostate.workers.sdp_pool`; a *forked* pool created after this process
        solved an SDP can hang); default both in this process.
    models : callable, optional
        ``speed -> LPVModel`` (e.g. a closed loop with a controller designed per airspeed),
        instead of ``model_or_family``.
    solver : {"structured", "clarabel"}
        SDP solver of the certificates (:func:`aerostate.certify`).
    early : bool
        Stop each solve once its verdict is settled (structured solver; :func:`aerostate.certify`).
    search : {"bisection", "illinois"}
        How each limit is bracketed (``"illinois"`` needs ``early=False``).
    simulate : bool
        Also the simulated one-way transit limits (``simulated_extension_limit``, ...).
    spec : Spec, optional
        The specification as one object (instead of the shortcuts).
    check_model : bool
        Refuse a model that does not represent the wing (:mod:`aerostate.lmi.quality`); False: the model alone.
    grid_budget : int or None
        Most spans of the Lyapunov matrix's grid: each limit is searched on the model's grid, then that
        grid is refined where the LMI binds and the limit searched again until it moves by less than
        ``grid_tolerance`` (``converged``; :mod:`aerostate.envelope.search`). None: the model's grid
        only (never converged unless the search limit is certified).
    grid_tolerance : float, optional
        Change of a limit (m/s) below which a refinement counts as converged; default
        ``max(tolerance, 5 % of the limit)``.
    lyapunov : {"span", "span_rate"}
        ``"span_rate"``: each limit is then searched further up with ``P(L, r)`` on the final grid
        (:func:`aerostate.lmi.certify_rate_dependent`; a :class:`~aerostate.lmi.RateCertificate` at the limit,
        said in the statement). Needs ``acceleration > 0`` or ``ramp_time``; 20-180 s per certificate.

    Examples
    --------
    >>> import aerostate
    >>> from functools import partial
    >>> fam = partial(aerostate.asapp, outboard_ea=0.33)
    >>> [r] = rate_limits(fam, [90.0], spans=(6.096, 6.6), gamma=1e3, search_limit=2.0, tolerance=0.5,
    ...                   modes=2, lags=1, points=3, simulate=False, check_model=False)   # 2 modes: the model alone
    >>> r.status
    'certified_to_search_limit'
    """
    from ..lpvmodel import lpv  # the family path builds one model per airspeed

    where = "rate_limits"
    spans, decay, decay_fraction, gamma, amplification, gamma_factor, acceleration, ramp_time = search_shortcuts(
        spec, where, spans, decay, decay_fraction, gamma, amplification, gamma_factor, acceleration, ramp_time)
    if speeds is None:
        raise InvalidParameterError("speeds", speeds, "give one or more airspeeds (m/s)", where)
    speeds = np.asarray([real(speeds, "speeds", where, low=0.0, low_open=True, unit="m/s")] if is_number(speeds)
                        else reals(speeds, "speeds", where, low=0.0, low_open=True, unit="m/s"))
    spans = interval(spans, "spans", where, low=0.0, low_open=True, unit="m",
                     grid_hint="for an LPV grid pass points= or grid= (lpv options)")
    settings = _settings(decay, decay_fraction, gamma, gamma_factor, amplification, acceleration, ramp_time,
                         tolerance, search_limit, solver, early, search, simulate)
    settings["check_model"] = check_model
    settings.update(_grid_settings(grid_budget, grid_tolerance, settings["tolerance"]))
    settings.update(lyapunov_setting(lyapunov, settings, where))
    if (models is None) == (model_or_family is None):
        raise InvalidParameterError("models", models, "give either an LPV model / wing family or models= "
                                    "(a callable speed -> LPVModel)", where)
    if models is not None and not callable(models):
        raise InvalidParameterError("models", models, "a callable speed -> LPVModel", where)
    out = []
    for V in speeds:
        if models is not None:
            model = models(float(V))
            _check_model(model, V, "models")
        elif hasattr(model_or_family, "source") and hasattr(model_or_family, "rate_polynomial"):
            model = model_or_family
            _check_model(model, V, "speeds")
        elif callable(model_or_family):
            model = lpv(model_or_family, float(V), spans=spans, **lpv_options)
        else:
            raise InvalidParameterError("model_or_family", type(model_or_family).__name__,
                                        "pass an LPVModel or a wing family span -> Wing", where)
        out.append(limits_at(model, float(V), spans, settings, decay_box, executor))
    return out


def _check_model(model, V: float, field_name: str) -> None:
    if not (hasattr(model, "source") and hasattr(model, "rate_polynomial")):
        raise InvalidParameterError(field_name, type(model).__name__, "models(speed) must return an LPVModel",
                                    "rate_limits")
    if abs(model.speed - V) > 1e-9 * V:
        raise InvalidParameterError("speeds", float(V), f"an LPV model is built at one airspeed ({model.speed} m/s); "
                                    "pass the wing family (or models=) for several", "rate_limits")


def _grid_settings(grid_budget, grid_tolerance, tolerance: float) -> dict:
    """The validated grid budget and tolerance of the converged search."""
    where = "rate_limits"
    if grid_budget is not None:
        grid_budget = integer(grid_budget, "grid_budget", where, low=2, allowed="it must be a number of spans >= 2 "
                              "(the most spans of the Lyapunov matrix's grid), or None for the model's grid only")
    if grid_tolerance is not None:
        grid_tolerance = real(grid_tolerance, "grid_tolerance", where, low=tolerance, unit="m/s",
                              allowed=f"it must be a change of the limit >= tolerance = {tolerance:g} (m/s)")
    return {"grid_budget": grid_budget, "grid_tolerance": grid_tolerance}


def _settings(decay, decay_fraction, gamma, gamma_factor, amplification, acceleration, ramp_time, tolerance,
              search_limit, solver, early, search, simulate) -> dict:
    """The validated search settings of :func:`rate_limits` (every argument checked; one line per problem)."""
    where = "rate_limits"
    tolerance = real(tolerance, "tolerance", where, low=0.0, low_open=True, unit="m/s")
    out = {"tolerance": tolerance,
           "search_limit": real(search_limit, "search_limit", where, low=tolerance, low_open=True, unit="m/s",
                                allowed=f"it must be a rate > tolerance = {tolerance:g} (m/s)"),
           "decay": None if decay is None else real(decay, "decay", where, low=0.0, unit="1/s"),
           "decay_fraction": real(decay_fraction, "decay_fraction", where, low=0.0, high=1.0),
           "gamma_factor": real(gamma_factor, "gamma_factor", where, low=1.0),
           "acceleration": real(acceleration, "acceleration", where, low=0.0, unit="m/s^2"),
           "ramp_time": None if ramp_time is None else real(ramp_time, "ramp_time", where, low=0.0, low_open=True,
                                                             unit="s"),
           "solver": choice(solver, "solver", SOLVERS, where), "search": choice(search, "search", SEARCHES, where)}
    if gamma is not None and amplification is not None:
        raise InvalidParameterError("amplification", amplification, "give amplification or gamma, not both "
                                    "(gamma = amplification^2)", where)
    out["gamma"] = None if gamma is None else real(gamma, "gamma", where, low=1.0)
    if amplification is not None:
        out["gamma"] = real(amplification, "amplification", where, low=1.0,
                            allowed="it must be a finite bound >= 1 on |z(t)|/|z(0)|") ** 2
    if out["ramp_time"] is not None and out["acceleration"] != 0:
        raise InvalidParameterError("ramp_time", ramp_time, "give ramp_time or a fixed acceleration, not both", where)
    for name, v in (("early", early), ("simulate", simulate)):
        if not isinstance(v, (bool, np.bool_)):
            raise InvalidParameterError(name, v, "it must be True or False", where)
    if search == "illinois" and early:
        raise InvalidParameterError("search", search, "the Illinois search needs the optimal margins: early=False",
                                    where)
    return {**out, "early": bool(early), "simulate": bool(simulate)}


def _search_direction(sign: int, model, spec: Spec, tolerance, search_limit, frozen, options) -> DirectionLimit:
    """One direction's search, converged in the grid of ``P`` (module level, so that a process pool can run it)."""
    return converged_limit(model, sign, spec, tolerance, search_limit, frozen, options, options.get("grid_budget"),
                           options.get("grid_tolerance"))


def _frozen_spec(model, spans, s: dict, counter) -> tuple[Spec | None, float, float | None, Certificate | None, str]:
    """Resolve the specification at this airspeed and classify the frozen wing.

    Returns ``(spec, max Re, gamma_frozen, frozen certificate, status)``: status "" when the
    frozen wing meets the specification (its certificate at rate 0 is returned), else the
    reason (``spec`` may then be None when it could not be resolved).
    """
    lo_, hi_ = spans
    worst_re = max(float(np.max(model.frozen_eigenvalues(L).real)) for L in np.linspace(lo_, hi_, 33))
    relative_decay = s["decay"] is None
    decay = max(0.0, -s["decay_fraction"] * worst_re) if relative_decay else s["decay"]
    own = (f"the frozen wing's {-worst_re:.3g} 1/s" if worst_re < 0 else
           f"the frozen wing's, which grows at {worst_re:.3g} 1/s")
    notes = [f"decay {s['decay_fraction']:g} x {own}"] if relative_decay else []

    def spec(gamma: float) -> Spec:
        amp = float(np.sqrt(gamma)) if np.isfinite(gamma) else None
        return Spec(spans=spans, decay=decay, amplification=amp, max_acceleration=s["acceleration"],
                    ramp_time=s["ramp_time"], decay_fraction=s["decay_fraction"], gamma_factor=s["gamma_factor"],
                    note="; ".join(notes))

    if worst_re >= -decay and not (relative_decay and worst_re < 0):
        return spec(s["gamma"] or np.nan), worst_re, None, None, "no_stable_rate"
    g0 = None
    if s["gamma"] is None:
        # the smallest bound on the grid (one SDP); the certificate at gamma_factor times it is then
        # solved and re-checked densely like any other
        counter[0] += 1
        c0 = solve_grid(model, (0.0, 0.0), initial_grid(model, spans), decay, None, s["acceleration"], 1e-6,
                        solver=s["solver"])
        g0 = c0.solver.get("gamma_min")
        if c0.status == "solver_failed" or g0 is None:
            counter[0] += 1  # classify with the (always feasible) margin form at a generous bound
            big = certify(model, (0.0, 0.0), spans, decay, _GAMMA_CAP, s["acceleration"], solver=s["solver"],
                          check_model=s["check_model"])
            if not big.feasible:
                st = "solver_failed" if big.status == "solver_failed" else "frozen_not_certified"
                return spec(np.nan), worst_re, None, big, st
            g0 = big.gamma_proven
        gamma = s["gamma_factor"] * max(g0, 1.0)
        notes.append(f"growth bound {np.sqrt(s['gamma_factor']):.3g} x the frozen wing's {np.sqrt(max(g0, 1.0)):.3g}x")
    else:
        gamma = s["gamma"]
    counter[0] += 1
    frozen = certify(model, (0.0, 0.0), spans, decay, gamma, s["acceleration"], solver=s["solver"], early=s["early"],
                     check_model=s["check_model"])
    if not frozen.feasible:
        return spec(gamma), worst_re, g0, frozen, "solver_failed" if frozen.status == "solver_failed" else \
            "frozen_not_certified"
    return spec(gamma), worst_re, g0, frozen, ""


def limits_at(model, V: float, spans, s: dict, decay_box=None, executor=None) -> RateLimits:
    """:func:`rate_limits` at one airspeed for one LPV model and validated settings (:func:`_settings`)."""
    t0 = time.perf_counter()
    counter = [0]
    spans = validate_box(model, (0.0, 0.0), spans, 0.0 if s["decay"] is None else s["decay"], 1.0,
                         s["acceleration"])[1]
    quality = representative(model, s.setdefault("check_model", True), "rate_limits")      # model-quality guard
    if quality is not None and not quality.ok:
        return RateLimits(float(V), None, None, *(NOT_REPRESENTATIVE,) * 3, np.nan, s["gamma"], s["acceleration"],
                          s["tolerance"], s["search_limit"], spans, message=quality.message, model_quality=quality)
    spec, worst_re, g0, frozen, why = _frozen_spec(model, spans, s, counter)
    common = {"decay": spec.decay, "acceleration": s["acceleration"], "ramp_time": s["ramp_time"],
              "tolerance": s["tolerance"], "search_limit": s["search_limit"], "spans": spans,
              "frozen_growth": worst_re, "spec": spec, "gamma_frozen": g0, "model_quality": quality}
    gamma = None if not np.isfinite(spec.gamma) else spec.gamma
    if why:
        msg = (f"a frozen eigenvalue reaches Re = {worst_re:.4g} 1/s >= -{spec.decay:.3g} somewhere in "
               f"[{spans[0]:g}, {spans[1]:g}] m" if why == "no_stable_rate" else
               f"the frozen wing is stable (max Re {worst_re:.4g} 1/s) but no P with I <= P <= "
               f"{spec.gamma:g} I proves it on this grid (raise the amplification bound). "
               + (frozen.message if frozen is not None else ""))
        return RateLimits(float(V), None, None, why, why, why, gamma=gamma, message=msg,
                          certificates={"frozen": frozen} if frozen is not None else {}, solves=counter[0],
                          wall_time=time.perf_counter() - t0, **common)
    args = (model, spec, s["tolerance"], s["search_limit"], frozen, s)
    if executor is not None:  # the two directions are independent searches
        futs = [executor.submit(_search_direction, sign, *args) for sign in (+1, -1)]
        e, r = (fu.result() for fu in futs)
    else:
        e, r = (_search_direction(sign, *args) for sign in (+1, -1))
    (ext, ext_st, ext_c), (ret, ret_st, ret_c) = ((d.value, d.status, d.certificate) for d in (e, r))
    counter[0] += e.solves + r.solves
    failures = e.failures + r.failures
    status = "certified_to_search_limit" if {ext_st, ret_st} == {"certified_to_search_limit"} else "limited"
    cd = None
    if decay_box is not None:
        cd = decay_rate(model, decay_box, spans, spec.gamma, spec.acceleration_at(max(map(abs, decay_box))),
                        check_model=s["check_model"]).decay
    log.info("V = %.2f m/s: extension %s (%s), retraction %s (%s), %d solves", V, ext, ext_st, ret, ret_st,
             counter[0])
    msg = f"{len(failures)} solve(s) failed, counted as not certified: " + "; ".join(failures) if failures else ""
    wall = time.perf_counter() - t0
    sim = _simulated(model, spec, s) if s["simulate"] else {}
    return RateLimits(float(V), ext, ret, ext_st, ret_st, status, gamma=spec.gamma, certified_decay=cd,
                      decay_box=decay_box, message=msg, solver_failures=len(failures),
                      certificates={"extension": ext_c or frozen, "retraction": ret_c or frozen},
                      solves=counter[0], wall_time=wall, grid={"extension": e.certificate.grid,
                                                               "retraction": r.certificate.grid},
                      extension_converged=e.converged, retraction_converged=r.converged,
                      grid_history={"extension": e.history, "retraction": r.history}, **common, **sim)


def _simulated(model, spec: Spec, s: dict) -> dict:
    """The simulated one-way transit limits of the specification (:func:`aerostate.lpvmodel.transit_limit`)."""
    from ..lpvmodel import transit_limit

    t0 = time.perf_counter()
    out = {}
    for name, sign in (("extension", 1), ("retraction", -1)):
        lim = transit_limit(model, "extension" if sign > 0 else "retraction", spec.spans, spec.decay, spec.amplification, s["search_limit"], s["tolerance"])
        out[f"simulated_{name}_limit"] = lim.value
        out[f"simulated_{name}_status"] = lim.status
    out["simulation_time"] = time.perf_counter() - t0
    return out
