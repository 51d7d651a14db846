"""The cost of a morphing rate as a curve: certified and simulated amplification against the rate.

What enters: an LPV model, increasing rate magnitudes, a direction, a decay rate, an acceleration
bound and the grid of the Lyapunov matrix. What leaves: an :class:`AmplificationCurve`: at each
rate ``r`` the smallest amplification ``sqrt(gamma)`` the LMI proves for the box ``(0, r)`` or
``(-r, 0)`` (one gamma-minimising SDP, then proven by :func:`aerostate.certify` at 1.02 times that
bound, or the next of a few larger ones when that is not proven between the samples), and the worst
growth the simulated truth finds in the same box
(the constant-rate transit, the searched bang-bang profiles of :mod:`aerostate.lpvmodel.profiles` and,
for ``acceleration = 0``, the direct optimisation of piecewise-constant profiles with free switching
times, chattering included, of :mod:`aerostate.lpvmodel.switching`: the class the certificate covers;
at rate 0 the frozen wing's own transient), with their ratio.

A rate limit for any amplification bound ``B`` reads off the certified curve: the largest rate
whose certified amplification is at most ``B``. The certified value is a proven upper bound of the
true worst growth, the simulated one a lower bound; their ratio is the conservatism of the proof.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from ..checks import choice, integer, real, reals
from ..errors import InvalidParameterError
from ..lmi.certificate import Certificate, certify, solve_grid
from ..lmi.proof import RELAX_FACTORS
from ..lmi.quality import representative

__all__ = ["AmplificationCurve", "amplification_curve", "proven_amplification"]

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class AmplificationCurve:
    """Result of :func:`amplification_curve`.

    Attributes
    ----------
    status : str
        ``"certified"`` (every rate has a proven amplification) or ``"partly_certified"`` (NaN
        where no bound was proven: see ``message``).
    direction : str
    rates : ndarray
        Rate magnitudes (m/s).
    certified : ndarray
        The smallest proven bound on ``|z(t)| e^{decay t} / |z(0)|`` for the box up to each rate
        (``sqrt(gamma_proven)``; NaN when not proven).
    simulated : ndarray
        The worst growth the truth found in the same box (a lower bound of the true one).
    decay, acceleration : float
    grid : ndarray
        Spans of the Lyapunov matrices (m).
    certificates : tuple of Certificate
    truth : tuple
        Per rate, the :class:`~aerostate.lpvmodel.switching.SwitchingProfile` of the direct search
        (None where it did not run: rate 0, ``switching=False`` or an acceleration bound).
    searches : str
        The truth's searches in words.
    message : str
    wall_time, simulation_time : float
    """

    status: str
    direction: str
    rates: NDArray[np.float64]
    certified: NDArray[np.float64]
    simulated: NDArray[np.float64]
    decay: float
    acceleration: float
    grid: NDArray[np.float64]
    certificates: tuple = field(default=(), repr=False)
    truth: tuple = field(default=(), repr=False)
    searches: str = ""
    message: str = ""
    wall_time: float = 0.0
    simulation_time: float = 0.0

    @property
    def success(self) -> bool:
        """``status == "certified"``."""
        return self.status == "certified"

    @property
    def ratio(self) -> NDArray[np.float64]:
        """``certified / simulated`` at each rate (>= 1 when sound)."""
        return self.certified / self.simulated

    def limit(self, amplification: float) -> float:
        """The largest listed rate whose certified amplification is at most ``amplification`` (0 if none)."""
        ok = np.flatnonzero(~(self.certified > amplification) & np.isfinite(self.certified))
        if ok.size == 0 or ok[0] != 0:
            return 0.0
        run = ok[: int(np.argmax(np.diff(np.append(ok, -1)) != 1)) + 1]
        return float(self.rates[run[-1]])


def proven_amplification(model, box, spans, decay: float, acceleration: float, grid) -> tuple[float, Certificate | None]:
    """The smallest proven amplification of one box: the bound minimised on the grid (gamma form, one
    SDP), then proven by :func:`aerostate.certify` at that bound times ``RELAX_FACTORS`` of
    :mod:`aerostate.lmi.proof` (the minimiser itself
    sits on the edge of the conditions and is rarely proven between the samples)."""
    sol = solve_grid(model, box, np.asarray(grid, dtype=float), decay, None, acceleration, 1e-6)
    gmin = sol.solver.get("gamma_min")
    if sol.status != "feasible" or gmin is None or not np.isfinite(gmin):
        return np.nan, None
    c = None
    for factor in RELAX_FACTORS:
        c = certify(model, box, spans, decay, float(max(gmin, 1.0) * factor), acceleration, grid=grid,
                    check_model=False, state_decay=factor == RELAX_FACTORS[-1])   # the decay proven: only of the last
        if c.feasible:
            return float(np.sqrt(c.gamma_proven)), c
    return np.nan, c


def _simulated(model, direction: str, rate: float, spans, decay: float, acceleration: float, search: dict,
               frozen: float, switching: dict | None) -> tuple[float, object]:
    """The worst growth the truth finds in the box up to ``rate`` (transit, searched profiles, the direct
    search of piecewise-constant profiles when ``switching`` is a dict of its options, the frozen wing)."""
    from ..lpvmodel import transit_growth, worst_profile
    from ..lpvmodel.switching import worst_switching

    if rate == 0:
        return frozen, None
    sign = 1.0 if direction == "extension" else -1.0
    best = transit_growth(model, sign * rate, spans, decay).value
    p = worst_profile(model, direction, rate, spans, decay, acceleration, **search)
    sw = None
    if switching is not None:
        sw = worst_switching(model, direction, rate, spans, decay, profile=p, **switching)
    best = max(best, p.growth, sw.growth if sw is not None else 0.0)
    return max(best, frozen), sw


def amplification_curve(model, rates, direction: str = "extension", decay: float = 0.0, acceleration: float = 0.0,
                        spans: tuple[float, float] | None = None, grid=17, simulate: bool = True,
                        check_model: bool = True, switching: bool = True, switching_options: dict | None = None,
                        **search) -> AmplificationCurve:
    """Certified and simulated amplification against the morphing rate (module docstring).

    Parameters
    ----------
    model : LPVModel
    rates : sequence of float
        Rate magnitudes (m/s), increasing, >= 0.
    direction : {"extension", "retraction"}
    decay : float
        Decay rate (1/s) the amplification is weighted with (``|z(t)| e^{decay t}``).
    acceleration : float
        Bound on the morphing acceleration (m/s^2) of the certificates; the searched profiles
        respect it (0: piecewise-constant rates).
    spans : (float, float), optional
        Span range (default the model's).
    grid : int or array
        Spans of the Lyapunov matrix: a count of equally spaced spans (default 17) or the spans.
    simulate : bool
        Also the simulated truth (``simulated`` NaN otherwise).
    switching : bool
        With ``acceleration = 0``, the truth also searches piecewise-constant profiles with free switching
        times, chattering included (:func:`aerostate.lpvmodel.switching.worst_switching`): the class the
        certificate covers. It costs tens of seconds per rate on the 12-state model (about 0.1 s per
        gradient of 300-step profiles); False leaves the transit and the bang-bang search alone, which
        under-report at high rates (docs/lpv.md section 5). With an acceleration bound it does not run:
        the bang-bang search's ramped moves respect the bound.
    switching_options : dict, optional
        Options of :func:`~aerostate.lpvmodel.switching.worst_switching` (``iterations``).
    check_model : bool
        The model-quality guard (:mod:`aerostate.lmi.quality`) first; False: the model alone.
    **search
        Options of :func:`aerostate.lpvmodel.worst_profile` (``nodes``, ``starts``, ...).

    Examples
    --------
    >>> import aerostate
    >>> from functools import partial
    >>> m = aerostate.lpv(partial(aerostate.asapp, outboard_ea=0.33), 90.0, spans=(6.096, 6.5), modes=2, lags=1,
    ...                   points=3)
    >>> c = amplification_curve(m, [0.0, 1.0], decay=0.5, grid=3, check_model=False, switching=False,
    ...                         nodes=2, starts=1, sweeps=1)
    >>> bool(np.all(c.certified >= c.simulated))
    True
    """
    where = "amplification_curve"
    t0 = time.perf_counter()
    choice(direction, "direction", ("extension", "retraction"), where)
    r = np.asarray(reals(rates, "rates", where, low=0.0, unit="m/s", increasing=True), dtype=float)
    decay = real(decay, "decay", where, low=0.0, unit="1/s")
    acceleration = real(acceleration, "acceleration", where, low=0.0, unit="m/s^2")
    lo, hi = (float(model.grid[0]), float(model.grid[-1])) if spans is None else (float(spans[0]), float(spans[1]))
    if isinstance(grid, (int, np.integer)) and not isinstance(grid, bool):
        g = np.linspace(lo, hi, integer(grid, "grid", where, low=2))
    else:
        g = np.asarray(reals(grid, "grid", where, min_size=2, increasing=True, unit="m"), dtype=float)
    quality = representative(model, check_model, where)
    if quality is not None and not quality.ok:
        raise InvalidParameterError("model", "not representative", "it does not represent the wing: "
                                    + quality.message, where)
    for flag, v in (("simulate", simulate), ("switching", switching)):
        if not isinstance(v, (bool, np.bool_)):
            raise InvalidParameterError(flag, v, "it must be True or False", where)
    if switching_options is not None and not isinstance(switching_options, dict):
        raise InvalidParameterError("switching_options", switching_options, "a dict of worst_switching's options",
                                    where)
    direct = dict(switching_options or {}) if switching and acceleration == 0 else None
    certs, cert_values = [], []
    for x in r:
        box = (0.0, float(x)) if direction == "extension" else (-float(x), 0.0)
        value, c = proven_amplification(model, box, (lo, hi), decay, acceleration, g)
        cert_values.append(value)
        certs.append(c)
    t1 = time.perf_counter()
    if simulate:
        from ..lpvmodel import frozen_transient

        frozen = frozen_transient(model, (lo, hi), decay).value     # a box up to any rate contains rate 0
        found = [_simulated(model, direction, float(x), (lo, hi), decay, acceleration, search, frozen, direct)
                 for x in r]
        sim, truth = np.array([g for g, _ in found]), tuple(sw for _, sw in found)
    else:
        sim, truth = np.full(r.size, np.nan), (None,) * r.size
    searches = ("none" if not simulate else "transit, bang-bang profiles" + (
        ", piecewise-constant profiles with free switching times (direct)" if direct is not None else
        " (ramped at the acceleration bound)" if acceleration > 0 else "") + ", frozen transient")
    cert_values = np.asarray(cert_values)
    missing = [f"{x:g}" for x, v in zip(r, cert_values) if not np.isfinite(v)]
    msg = f"no amplification proven at {', '.join(missing)} m/s on {g.size} spans" if missing else ""
    log.info("amplification curve (%s): certified %s, simulated %s", direction, np.round(cert_values, 3),
             np.round(sim, 3))
    return AmplificationCurve("partly_certified" if missing else "certified", direction, r, cert_values, sim,
                              float(decay), float(acceleration), g, tuple(certs), truth, searches, msg,
                              time.perf_counter() - t0, time.perf_counter() - t1)
