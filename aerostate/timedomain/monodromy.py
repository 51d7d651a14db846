"""Periodic morphing: Floquet multipliers of the monodromy matrix, and the averaged system.

For a span schedule of period ``T`` (a triangle wave: :func:`aerostate.schedule.round_trip`
repeated; a sine: :func:`aerostate.schedule.sine`) the time-varying system ``x' = A(t) x`` has
the monodromy matrix ``Phi(T, 0)``; its eigenvalues, the Floquet multipliers ``mu``, say whether
*every* solution grows or decays over whole periods, independently of any norm (a change of
norm changes ``Phi`` by a similarity only at the same phase of the period). The Floquet
boundary is the airspeed of spectral radius 1.

Two limits check it (docs/time-varying.md section 5):

- **slow morphing** (adiabatic averaging): the flutter mode's multiplier is
  ``exp(int_0^T lambda0(L(t)) dt)`` to first order in the rate (the first-order rate terms and
  the eigenvector's span derivative integrate to zero over a closed cycle in span), so the
  boundary tends to the airspeed where the time average of the frozen real part vanishes
  (for a triangle wave the plain span average);
- **fast morphing** (period short against the system's time scales): ``Phi ~ exp(T A_bar)``
  with ``A_bar = (1/T) int_0^T A(t) dt`` the averaged system (the first Magnus term), so the
  Floquet exponents ``ln(mu)/T`` tend to the eigenvalues of ``A_bar``.

What enters: a wing family (or its :class:`~aerostate.timedomain.family.AeroFamily`), an
airspeed and a periodic schedule (one period). What leaves: :class:`FloquetResult`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from ..compat import renamed_parameter
from ..errors import InvalidParameterError
from ..aero.rfa import DEFAULT_LAGS
from ..model import DEFAULT_MODES
from ..schedule import Schedule
from ..threads import blas_threads
from ..wing import SEA_LEVEL_DENSITY, Wing
from .family import AeroFamily, SystemSplines, aero_family
from .integrators import transition_matrix

__all__ = ["FloquetResult", "averaged_system", "averaged_systems", "floquet", "floquet_step"]


@dataclass(frozen=True)
class FloquetResult:
    """Floquet multipliers of one period of a periodic span schedule at one airspeed.

    Attributes
    ----------
    status : str
        ``"ok"``; ``"step_too_large"`` when the Magnus step guard was exceeded (``message``).
    multipliers : ndarray (N,) complex
        Eigenvalues of the monodromy matrix, largest modulus first.
    exponents : ndarray (N,) complex
        ``ln(multipliers) / period`` (1/s; the imaginary parts are defined modulo ``2 pi / period``).
    spectral_radius : float
        ``max |mu|``: above 1 some solution grows from period to period.
    flutter_multiplier : complex or None
        The multiplier whose eigenvector matches ``reference`` best (MAC on ``q`` times the share of
        ``[q, qdot]``, among multipliers above 1e-6 of the spectral radius), when given; for fast
        morphing the monodromy eigenvectors mix the frozen modes and this match is loose.
    period : float
        Period (s).
    monodromy : ndarray (N, N)
        ``Phi(period, 0)`` on the states without the gust lags (which decouple in a free response:
        their multipliers are ``exp(-beta_j V T / b)``, far inside the unit circle).
    steps : int
    """

    status: str
    message: str
    speed: float
    period: float
    multipliers: NDArray
    exponents: NDArray
    spectral_radius: float
    flutter_multiplier: complex | None
    monodromy: NDArray = field(repr=False)
    steps: int = 0

    @property
    def success(self) -> bool:
        return self.status == "ok"


def floquet_step(schedule: Schedule, step: float = 5e-4, max_step: float = 2e-3) -> float:
    """Magnus step (s) for a periodic schedule: ``step`` at a peak rate of 10 m/s, scaled by ``10 / peak rate``."""
    peak = schedule.peaks()[0]
    return float(min(max_step, step * 10.0 / max(peak, 1e-9)))


def _family(fam, schedule: Schedule, modes: int, points: int) -> AeroFamily:
    if isinstance(fam, AeroFamily):
        return fam
    if not callable(fam):
        raise InvalidParameterError("fam", type(fam).__name__, "give an AeroFamily or a callable span -> Wing",
                                    "floquet")
    lo, hi = schedule.bounds
    if hi - lo < 1e-6:
        lo, hi = lo - 0.05, hi + 0.05
    return aero_family(fam, (lo, hi), modes=modes, points=points)


@renamed_parameter("family", "fam", name="aerostate.floquet")
def floquet(fam: AeroFamily | Callable[[float], Wing], speed: float, schedule: Schedule,
            density: float = SEA_LEVEL_DENSITY, step: float | None = None, reference: NDArray | None = None,
            modes: int = DEFAULT_MODES, points: int = 13, lags: int = DEFAULT_LAGS) -> FloquetResult:
    """Floquet multipliers of ``schedule`` (one period) at ``speed``: eigenvalues of the monodromy matrix.

    Parameters
    ----------
    fam : AeroFamily or callable
        The :class:`AeroFamily` (used as given), or a wing family ``span -> Wing`` (e.g.
        ``functools.partial(aerostate.asapp, outboard_ea=0.33)``; its AeroFamily over the schedule's
        span range is built with ``modes`` and ``points``). The old keyword ``family=`` works for
        one release, with a DeprecationWarning.
    speed : float
        Airspeed (m/s).
    schedule : Schedule
        One period: it must end at the span and rate it starts with (``round_trip``, ``sine``).
    density : float
    step : float, optional
        Magnus step (s); default :func:`floquet_step`.
    reference : ndarray, optional
        Structural shape ``q`` of the flutter mode: ``flutter_multiplier`` is the multiplier of the
        monodromy eigenvector that matches it (MAC).
    lags : int
        Roger lag terms of the aerodynamics (default 4).

    Examples
    --------
    At constant span the multipliers are ``exp(lambda T)`` of the frozen eigenvalues:

    >>> import aerostate, functools
    >>> from aerostate.schedule import from_callable
    >>> fam = aerostate.timedomain.aero_family(functools.partial(aerostate.asapp, elements=(6, 2)), (6.3, 6.5),
    ...                                        modes=4, points=5)
    >>> res = floquet(fam, 130.0, from_callable(lambda t: 6.4, duration=0.1, bounds=(6.4, 6.4)))
    >>> lam = np.linalg.eigvals(fam.system(130.0, 1.225).A(6.4))
    >>> bool(np.isclose(res.spectral_radius, np.exp(0.1 * lam.real.max()), rtol=1e-8))
    True
    """
    if not (math.isfinite(speed) and speed > 0):
        raise InvalidParameterError("speed", speed, "it must be a finite airspeed > 0 (m/s)", "floquet")
    T = schedule.duration
    L0, LT = float(schedule.span(0.0)), float(schedule.span(T))
    if abs(LT - L0) > 1e-9 * max(1.0, L0) or abs(float(schedule.rate(T)) - float(schedule.rate(0.0))) > 1e-9:
        raise InvalidParameterError("schedule", (L0, LT), "one period must end at the span and rate it starts "
                                    "with (round_trip, sine)", "floquet")
    fam = _family(fam, schedule, modes, points)
    poly, _ = fam.system(speed, density, lags=lags).free()   # the gust lags decouple (multipliers exp(-beta V T/b))
    h = floquet_step(schedule) if step is None else float(step)

    def many(ts: NDArray) -> NDArray:
        return poly.A_many(schedule.span(ts), schedule.rate(ts), schedule.acceleration(ts))

    with blas_threads(1):
        tr = transition_matrix(lambda t: many(np.array([t]))[0], T, h, many=many, norms=False)
        mu, vec = np.linalg.eig(tr.matrix)
    order = np.argsort(-np.abs(mu))
    mu, vec = mu[order], vec[:, order]
    flutter = None
    if reference is not None:   # MAC of the q part times the share of [q, qdot] (as aerostate.stability.ss)
        n, ref = fam.size, np.asarray(reference, dtype=complex)
        q = vec[:n]
        mac = np.abs(ref.conj() @ q) ** 2 / (np.vdot(ref, ref).real * np.einsum("ik,ik->k", q.conj(), q).real)
        share = np.linalg.norm(vec[:2 * n], axis=0) / np.linalg.norm(vec, axis=0)
        # multipliers far inside the spectral radius have eigenvectors swamped by rounding: not candidates
        score = np.where(np.abs(mu) > 1e-6 * np.abs(mu).max(), mac * share, -1.0)
        flutter = complex(mu[int(np.argmax(score))])
    status = "ok" if tr.success else "step_too_large"
    return FloquetResult(status, "" if tr.success else tr.message, float(speed), T, mu, np.log(mu.astype(complex)) / T,
                         float(np.abs(mu).max()), flutter, tr.matrix, tr.steps)


def averaged_system(poly: SystemSplines, schedule: Schedule, points: int = 400) -> NDArray[np.float64]:
    """``A_bar = (1/T) int_0^T A(L(t), r(t), a(t)) dt`` over one period (composite 2-point Gauss on ``points``
    intervals): the fast-morphing limit of the monodromy, ``Phi ~ exp(T A_bar)``."""
    T = schedule.duration
    edges = np.linspace(0.0, T, points + 1)
    h = T / points
    c = np.array([0.5 - np.sqrt(3) / 6, 0.5 + np.sqrt(3) / 6])
    ts = (edges[:-1, None] + c[None, :] * h).ravel()
    return poly.A_many(schedule.span(ts), schedule.rate(ts), schedule.acceleration(ts)).mean(axis=0)


def averaged_systems(fam: AeroFamily, schedule: Schedule, density: float = SEA_LEVEL_DENSITY,
                     points: int = 400) -> Callable[[float], NDArray[np.float64]]:
    """``speed -> A_bar(speed)`` (states without the gust lags) for one schedule: the averaged system at three
    airspeeds, combined exactly (``A`` is quadratic in the airspeed, as in :meth:`AeroFamily.system`)."""
    nodes = (60.0, 120.0, 180.0)
    mats = [averaged_system(fam.system(V, density).free()[0], schedule, points) for V in nodes]

    def at(speed: float) -> NDArray[np.float64]:
        w = [np.prod([(speed - b) / (a - b) for b in nodes if b != a]) for a in nodes]
        return sum(wi * m for wi, m in zip(w, mats))

    return at
