"""The adiabatic (first-order WKB) growth of the flutter mode in every norm, from frozen eigenvectors only.

For ``x' = A(L, r) x`` with ``A = A0(L) + r A1(L) + O(r^2)`` and ``L' = r``, the flutter mode's
right and left eigenvectors ``v, w`` of ``A0`` (``w^H v = 1``) carry the solution
``x ~ c v + c.c.`` with ``c' = (lambda0 + r w^H A1 v - r w^H dv/dL) c``. A quadratic measure
``N(x) = x' Q(L) x`` then grows, over a cycle, at the amplitude rate

    sigma_N = Re lambda0 + r g_N,
    g_N = Re(w^H A1 v) - Re(w^H dv/dL) + 1/2 d/dL ln N(v) + 1/2 d/dL m(rho)       (*)

``m(rho) = ln((1 + sqrt(1 - rho^2))/2)`` is the cycle mean of ``ln(1 + rho cos)``, the
oscillation of ``N`` at twice the mode frequency (``rho = |v'Qv| / v^H Q v``); the estimator
of :mod:`.norms` fits the trend of ``ln N`` with its harmonics, so it sees this term too
(it is small near the boundary, where ``rho`` is). ``g_N`` does not depend on how ``v`` is
normalised: ``v -> alpha(L) v`` changes ``-Re(w^H dv/dL)`` by ``-d ln|alpha|/dL`` and
``1/2 d ln N(v)/dL`` by ``+d ln|alpha|/dL`` (docs/time-varying.md section 3; tested with a
second normalisation and finite differences). Here ``dv/dL`` is taken with the
parallel-transport normalisation ``w^H dv/dL = 0``,
``dv/dL = sum_{k != j} (w_k^H A0' v_j) / (lambda_j - lambda_k) v_k``, from one eigen-
decomposition and the span derivative ``A0'`` of the family's splines.

Two measures differ by ``1/2 d/dL ln(N1/N2)``: a reversible redistribution between measures.
Since ``r dt = dL``, every first-order term integrates to ``int g_N dL``: over a closed cycle
in span it cancels, and the norm terms cancel between two visits of the same span in any case.

What enters: an :class:`~aerostate.timedomain.family.AeroFamily`, a reference shape of the
flutter mode, airspeeds and spans. What leaves: :class:`AdiabaticProfile` (``sigma0`` and
``g_N`` on a grid of spans and airspeeds, interpolated) with the boundaries it predicts for
local windows, whole maneuvers, round trips and periodic morphing, without simulation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
from numpy.typing import NDArray
from scipy.interpolate import CubicSpline
from scipy.optimize import brentq

from ..compat import renamed_parameter
from ..errors import InvalidParameterError
from ..schedule import Schedule
from ..stability.ss import match_roots
from ..wing import SEA_LEVEL_DENSITY, Wing
from .family import AeroFamily, SystemSplines

__all__ = ["NORMS", "AdiabaticPoint", "AdiabaticProfile", "AdiabaticSlopes", "adiabatic_point", "adiabatic_profile",
           "adiabatic_slopes", "check_norms", "norm_matrices", "trend_slope"]

#: The measures of the flutter mode's growth (docs/time-varying.md section 3): the action ``E/omega``, the
#: structural energy ``E`` and the amplitudes of three outputs, each as ``y^2 + (ydot/omega)^2``.
NORMS = ("action", "energy", "tip_twist", "tip_plunge", "root_bending_moment")


def check_norms(norms, where: str = "norms") -> tuple[str, ...]:
    """Validate a selection of :data:`NORMS` (order kept, duplicates dropped)."""
    out = tuple(dict.fromkeys(str(x) for x in norms))
    bad = [x for x in out if x not in NORMS]
    if bad or not out:
        raise InvalidParameterError("norms", list(norms), f"choose one or more of {', '.join(NORMS)}", where)
    return out


def trend_slope(t: NDArray, log_measure: NDArray, omega: NDArray, harmonics: int) -> float:
    """Slope ``s`` of ``log N ~ c + s t + sum_h (a_h cos 2h phi + b_h sin 2h phi)``, ``phi = int omega dt``.

    Any quadratic measure of an oscillating mode oscillates at twice its frequency; fitting that
    oscillation with the trend removes the bias of a straight line over short runs
    (:func:`aerostate.timedomain.action_slope` is this estimator for the action). The amplitude
    growth rate is ``s / 2``.
    """
    phi = np.concatenate([[0.0], np.cumsum(0.5 * (omega[1:] + omega[:-1]) * np.diff(t))])
    cols = [np.ones_like(t), t - t[0]]
    for h in range(1, harmonics + 1):
        cols += [np.cos(2 * h * phi), np.sin(2 * h * phi)]
    coef = np.linalg.lstsq(np.stack(cols, axis=1), log_measure, rcond=None)[0]
    return float(coef[1])


def norm_matrices(fam: AeroFamily, span: float, size: int, omega: float, omega_span: float,
                  norms: tuple[str, ...]) -> dict[str, tuple[NDArray, NDArray]]:
    """``(Q, dQ/dL)`` of each norm on the state ``[q, qdot, lags]`` (size ``size``) at ``span``, rate 0.

    ``energy``: ``E = 1/2 (qdot' M qdot + q' K_s q)``; ``action``: ``E / omega``; an output ``y = c(L) q``:
    ``y^2 + (ydot/omega)^2`` with ``ydot = c qdot`` (the ``r c' q`` part of ``ydot`` changes ``N`` by
    ``O(r)``, hence its growth by ``O(r^2)``). ``omega(L)`` is the tracked frozen frequency.
    """
    n = fam.size
    out: dict[str, tuple[NDArray, NDArray]] = {}
    s0, s1 = fam.structure(span), fam.structure(span, 1)
    QE, QE_L = np.zeros((size, size)), np.zeros((size, size))
    QE[:n, :n], QE[n:2 * n, n:2 * n] = 0.5 * s0.stiffness, 0.5 * s0.mass
    QE_L[:n, :n], QE_L[n:2 * n, n:2 * n] = 0.5 * s1.stiffness, 0.5 * s1.mass
    rows, rows_L = fam.output_rows(span), fam.output_rows(span, 1)
    for key in norms:
        if key == "energy":
            out[key] = (QE, QE_L)
        elif key == "action":
            out[key] = (QE / omega, QE_L / omega - QE * omega_span / omega**2)
        else:
            i = fam.output_names.index(key)
            c, c_L = rows[i], rows_L[i]
            cc, cc_L = np.outer(c, c), np.outer(c_L, c) + np.outer(c, c_L)
            Q, Q_L = np.zeros((size, size)), np.zeros((size, size))
            Q[:n, :n], Q[n:2 * n, n:2 * n] = cc, cc / omega**2
            Q_L[:n, :n] = cc_L
            Q_L[n:2 * n, n:2 * n] = cc_L / omega**2 - 2 * cc * omega_span / omega**3
            out[key] = (Q, Q_L)
    return out


@dataclass(frozen=True)
class AdiabaticPoint:
    """The first-order growth terms of the tracked mode at one span and airspeed (formula (*) above).

    Attributes
    ----------
    eigenvalue : complex
        ``lambda0`` of ``A0`` (rate 0).
    sigma : float
        ``Re lambda0`` (1/s).
    omega, omega_span : float
        ``Im lambda0`` (rad/s) and its span derivative (rad/s per m).
    rate_term : float
        ``Re(w^H A1 v)`` (1/m): the frozen-time first-order rate effect.
    norm_terms : dict
        ``1/2 d/dL ln N(v)`` (1/m) per norm (parallel-transport ``v``).
    fluctuation_terms : dict
        ``1/2 d/dL m(rho)`` (1/m) per norm, the cycle mean of the measure's oscillation.
    growth : dict
        ``g_N`` = ``rate_term + norm_terms + fluctuation_terms`` (1/m): ``sigma_N = sigma + r g_N``.
    mac : float
        MAC of the tracked mode with the reference.
    vector : ndarray
        ``v`` (right eigenvector, parallel-transport normalisation at this span; ``w^H v = 1``).
    """

    span: float
    speed: float
    eigenvalue: complex
    sigma: float
    omega: float
    omega_span: float
    rate_term: float
    norm_terms: dict
    fluctuation_terms: dict
    growth: dict
    mac: float
    vector: NDArray = field(repr=False)


def _fluctuation(v: NDArray, v_L: NDArray, Q: NDArray, Q_L: NDArray, N: float, N_L: float) -> float:
    """``d/dL m(rho)`` with ``rho = |v'Qv| / v^H Q v`` and ``m = ln((1 + sqrt(1 - rho^2))/2)``."""
    z = v @ Q @ v
    z_L = v @ Q_L @ v + 2 * v @ Q @ v_L
    az = abs(z)
    rho = az / N
    if rho < 1e-14 or rho >= 1.0:
        return 0.0
    rho_L = (z.conjugate() * z_L).real / az / N - rho * N_L / N
    s = math.sqrt(1.0 - rho * rho)
    return float(-rho / (s * (1.0 + s)) * rho_L)


def adiabatic_point(fam: AeroFamily, poly: SystemSplines, span: float, reference: NDArray,
                    norms: tuple[str, ...] = NORMS) -> AdiabaticPoint:
    """Formula (*) at one span for the mode MAC-closest to ``reference`` (structural part ``q``).

    ``poly`` is ``fam.system(speed, density)``; the eigenvectors and the span derivative of ``A0``
    come from its splines, so this is the same model the simulations integrate.
    """
    c = poly.rate_polynomial(span)
    A0, A1 = c[0], c[1]
    A0_L = poly.span_derivative(span)[0]
    lam, V = np.linalg.eig(A0)
    best, mac = match_roots(lam, V, np.asarray(reference, dtype=complex)[:, None], fam.size, oscillatory_only=True)
    j = int(best[0])
    Vi = np.linalg.inv(V)
    v, w_h = V[:, j], Vi[j]
    lj = lam[j]
    b = Vi @ (A0_L @ v)
    den = lj - lam
    den[j] = 1.0
    coef = b / den
    coef[j] = 0.0
    v_L = V @ coef                                   # parallel transport: w^H v_L = 0
    omega, omega_L = float(lj.imag), float((w_h @ A0_L @ v).imag)
    rate = float((w_h @ A1 @ v).real)
    nt, ft, g = {}, {}, {}
    for key, (Q, Q_L) in norm_matrices(fam, span, A0.shape[0], omega, omega_L, norms).items():
        N = float((v.conj() @ Q @ v).real)
        N_L = float((v.conj() @ Q_L @ v).real + 2 * (v.conj() @ Q @ v_L).real)
        nt[key] = 0.5 * N_L / N
        ft[key] = 0.5 * _fluctuation(v, v_L, Q, Q_L, N, N_L)
        g[key] = rate + nt[key] + ft[key]
    return AdiabaticPoint(float(span), poly.speed, complex(lj), float(lj.real), omega, omega_L, rate, nt, ft, g,
                          float(mac[0]), v)


@dataclass(frozen=True)
class AdiabaticProfile:
    """``sigma0(V, L)``, ``omega(V, L)`` and ``g_N(V, L)`` on grids of airspeeds and spans, splined in both.

    Built by :func:`adiabatic_profile`. Every prediction below is first order in the rate:
    ``sigma_N(V, L, r) = sigma0(V, L) + r g_N(V, L)``.

    Attributes
    ----------
    speeds, spans : ndarray
        The grids (m/s, m).
    sigma, omega, rate_term : ndarray (nV, nL)
    growth : dict of ndarray (nV, nL)
        ``g_N`` per norm (1/m).
    min_mac : float
        Smallest MAC of the tracked mode (continuation in span from the reference) over the grid.
    """

    speeds: NDArray
    spans: NDArray
    sigma: NDArray
    omega: NDArray
    rate_term: NDArray
    growth: dict
    norms: tuple[str, ...]
    min_mac: float
    status: str
    message: str
    _splines: dict = field(default_factory=dict, repr=False, compare=False)

    def _interp(self, table: NDArray, speed: float, span) -> NDArray:
        """Cubic spline in speed (built once per table), then in span (built once per table and speed)."""
        key = id(table)
        if key not in self._splines:
            self._splines[key] = (CubicSpline(self.speeds, table, axis=0), {})
        by_speed, cols = self._splines[key]
        col = cols.get(speed)
        if col is None:
            if len(cols) > 256:
                cols.clear()
            col = cols[speed] = CubicSpline(self.spans, by_speed(speed))
        return col(np.asarray(span, dtype=float))

    def _check(self, speed: float) -> None:
        if not self.speeds[0] - 1e-9 <= speed <= self.speeds[-1] + 1e-9:
            raise InvalidParameterError("speed", speed, f"the profile covers [{self.speeds[0]:.2f}, "
                                        f"{self.speeds[-1]:.2f}] m/s", "AdiabaticProfile")

    def sigma_at(self, speed: float, span) -> NDArray:
        """``sigma0`` (1/s) at ``speed`` and span(s)."""
        self._check(speed)
        return self._interp(self.sigma, speed, span)

    def omega_at(self, speed: float, span) -> NDArray:
        self._check(speed)
        return self._interp(self.omega, speed, span)

    def growth_at(self, speed: float, span, rate, norm: str) -> NDArray:
        """``sigma_N = sigma0 + r g_N`` (1/s) at ``speed``, span(s) and rate(s); ``norm="modal"``: the
        norm-free part ``sigma0 + r Re(w^H A1 v)`` (the growth of ``|c|``, parallel transport)."""
        self._check(speed)
        g = self.rate_term if norm == "modal" else self.growth[norm]
        return self._interp(self.sigma, speed, span) + np.asarray(rate) * self._interp(g, speed, span)

    def local_boundary(self, span: float, rate: float, norm: str, window: float = 0.0) -> float | None:
        """Airspeed of zero ``sigma_N`` at ``span`` and ``rate``, averaged over a constant-rate window of
        ``window`` seconds centred on the span (3-point Gauss in span); None outside the speed grid."""
        x, wts = np.polynomial.legendre.leggauss(3)
        spans = span + 0.5 * rate * window * x if window else np.array([span])
        wts = 0.5 * wts if window else np.array([1.0])

        def f(V: float) -> float:
            return float(wts @ self.growth_at(V, spans, rate, norm))

        return _root(f, self.speeds)

    def schedule_growth(self, speed: float, schedule: Schedule, norm: str, harmonics: int = 2,
                        samples: int = 400) -> float:
        """Predicted amplitude growth rate (1/s) of ``norm`` over a schedule, through the same estimator as
        the simulations (:func:`trend_slope` of the predicted ``ln N(t) = 2 int sigma_N dt``)."""
        T = schedule.duration
        t = np.linspace(0.0, T, samples)
        L, r = schedule.span(t), schedule.rate(t)
        s = self.growth_at(speed, L, r, norm)
        logN = 2 * np.concatenate([[0.0], np.cumsum(0.5 * (s[1:] + s[:-1]) * np.diff(t))])
        return 0.5 * trend_slope(t, logN, self.omega_at(speed, L), harmonics)

    def schedule_log_amplification(self, speed: float, schedule: Schedule, norm: str = "modal",
                                   samples: int = 400) -> float:
        """``int_0^T sigma_N dt`` along the schedule (the log of the amplification from start to end)."""
        t = np.linspace(0.0, schedule.duration, samples)
        return float(np.trapezoid(self.growth_at(speed, schedule.span(t), schedule.rate(t), norm), t))

    def schedule_boundary(self, schedule: Schedule, norm: str, endpoint: bool = False,
                          harmonics: int = 2) -> float | None:
        """Airspeed of no net growth of ``norm`` over the schedule: the fitted trend (as the simulations), or
        with ``endpoint`` the log amplification from start to end; None outside the speed grid."""
        if endpoint:
            return _root(lambda V: self.schedule_log_amplification(V, schedule, norm), self.speeds)
        return _root(lambda V: self.schedule_growth(V, schedule, norm, harmonics), self.speeds)

    def average_boundary(self, lo: float, hi: float, weight=None) -> float | None:
        """Airspeed where the span average of ``sigma0`` over ``[lo, hi]`` vanishes (``weight(L)``: density in span,
        e.g. the time spent at each span by a sine wave); the slow limit of round trips and periodic morphing."""
        x, wts = np.polynomial.legendre.leggauss(24)
        L = 0.5 * (lo + hi) + 0.5 * (hi - lo) * x
        wl = wts * (1.0 if weight is None else weight(L))
        return _root(lambda V: float(wl @ self.sigma_at(V, L)), self.speeds)


def _root(f, speeds: NDArray) -> float | None:
    """First zero crossing from below of ``f`` on the speed grid, or None when there is none.

    ``f`` is linear in the profile's tables, which are cubic splines in the speed through the grid
    values, so ``f`` is itself the cubic spline through its values at the grid speeds: its roots are
    found on that spline, exactly, without evaluating ``f`` anywhere else.
    """
    vals = np.array([f(V) for V in speeds])
    spline = CubicSpline(speeds, vals)
    idx = np.nonzero((vals[:-1] <= 0) & (vals[1:] > 0))[0]
    if idx.size == 0:
        return None
    i = int(idx[0])
    roots = [x for x in spline.roots(extrapolate=False) if speeds[i] - 1e-9 <= x <= speeds[i + 1] + 1e-9]
    return float(roots[0]) if roots else float(brentq(spline, speeds[i], speeds[i + 1], xtol=1e-9))


def adiabatic_profile(fam: AeroFamily, reference: NDArray, speeds, spans=None, norms: tuple[str, ...] = NORMS,
                      density: float = SEA_LEVEL_DENSITY, anchor: float | None = None,
                      reference_speed: float | None = None) -> AdiabaticProfile:
    """Tabulate :func:`adiabatic_point` on ``speeds`` x ``spans`` (default the family's range, 33 spans).

    The mode is tracked by MAC continuation: from ``reference`` at the span ``anchor`` (default the grid
    span closest to the middle) and the speed ``reference_speed`` (default the middle of the grid) outward
    in speed at that span, then outward in span at each speed.
    """
    norms = check_norms(norms, "adiabatic_profile")
    speeds = np.sort(np.asarray(speeds, dtype=float))
    spans = np.linspace(fam.spans[0], fam.spans[-1], 33) if spans is None else np.asarray(spans, dtype=float)
    if speeds.size < 4 or spans.size < 4:
        raise InvalidParameterError("speeds", speeds.size, "a profile needs at least 4 speeds and 4 spans",
                                    "adiabatic_profile")
    i0 = int(np.argmin(np.abs(spans - (0.5 * (spans[0] + spans[-1]) if anchor is None else anchor))))
    a0 = int(np.argmin(np.abs(speeds - (np.median(speeds) if reference_speed is None else reference_speed))))
    shape = (speeds.size, spans.size)
    sig, om, rt = np.empty(shape), np.empty(shape), np.empty(shape)
    gr = {k: np.empty(shape) for k in norms}
    worst = 1.0
    n = fam.size
    polys = {a: fam.system(V, density) for a, V in enumerate(speeds)}
    anchors: dict[int, NDArray] = {}
    for order in (range(a0, speeds.size), range(a0, -1, -1)):     # the anchor span, outward in speed
        ref = np.asarray(reference, dtype=complex)
        for a in order:
            p = adiabatic_point(fam, polys[a], float(spans[i0]), ref, norms)
            anchors[a], ref = p.vector[:n], p.vector[:n]
            worst = min(worst, p.mac)
    for a in range(speeds.size):
        for order in (range(i0, spans.size), range(i0, -1, -1)):
            ref = anchors[a]
            for b in order:
                p = adiabatic_point(fam, polys[a], float(spans[b]), ref, norms)
                sig[a, b], om[a, b], rt[a, b] = p.sigma, p.omega, p.rate_term
                for k in norms:
                    gr[k][a, b] = p.growth[k]
                worst = min(worst, p.mac)
                ref = p.vector[:n]
    status, msg = ("ok", "") if worst > 0.8 else ("tracking_failed", f"MAC fell to {worst:.2f}")
    return AdiabaticProfile(speeds, spans, sig, om, rt, gr, norms, worst, status, msg)


@dataclass(frozen=True)
class AdiabaticSlopes:
    """First-order rate effect on the local zero-growth airspeed at one span, per norm (:func:`adiabatic_slopes`).

    Attributes
    ----------
    status : str
        ``"ok"``, ``"no_boundary"`` (the frozen real part does not cross zero in the speeds searched) or
        ``"tracking_failed"``.
    speed : float or None
        Rate-0 boundary: the airspeed where ``Re lambda0`` of the tracked mode vanishes (m/s).
    frequency : float or None
        Its frequency (rad/s).
    slopes : dict
        ``dV/dr = -g_N / (d sigma0/dV)`` per norm (m/s per m/s): + means extension raises the boundary.
    frozen_slope : float or None
        The same with the frozen-time first-order term alone, ``-Re(w^H A1 v) / (d sigma0/dV)``.
    growth : dict
        ``g_N`` (1/m) per norm at the boundary.
    sigma_speed : float or None
        ``d sigma0 / dV`` at the boundary (1/s per m/s).
    """

    status: str
    message: str
    span: float
    speed: float | None
    frequency: float | None
    slopes: dict
    frozen_slope: float | None
    growth: dict
    sigma_speed: float | None


@renamed_parameter("family", "fam", name="aerostate.adiabatic_slopes")
def adiabatic_slopes(fam: AeroFamily | Callable[[float], Wing], span: float, reference: NDArray | None = None, around: float | None = None,
                     norms: tuple[str, ...] = NORMS, density: float = SEA_LEVEL_DENSITY, modes: int | None = None,
                     points: int = 9) -> AdiabaticSlopes:
    """The first-order (adiabatic) slope of the local boundary against the morphing rate, in every norm, at ``span``.

    No simulation: one frozen eigen-decomposition per airspeed tried and the span derivative of the
    family's splines (formula (*) of this module). ``fam`` is an :class:`AeroFamily`, or a wing family
    ``span -> Wing`` (its AeroFamily is built over ``span`` +- 3 % on ``points`` grid spans; the old
    keyword ``family=`` works for one release, with a DeprecationWarning). The flutter mode is found as
    the least-damped oscillatory structural root at ``around`` (default: the rate-0 p-k flutter speed at
    ``span``), unless ``reference`` (its structural shape ``q``) is given.

    Examples
    --------
    >>> import aerostate, functools
    >>> s = adiabatic_slopes(functools.partial(aerostate.asapp, outboard_ea=0.33, spring_gj=1.0, elements=(8, 3)),
    ...                      6.111, modes=6, points=5)
    >>> s.status, s.slopes["tip_twist"] > 0 > s.slopes["tip_plunge"]
    ('ok', True)
    """
    from ..model import DEFAULT_MODES, build_model
    from ..stability.pk import pk_flutter
    from .family import aero_family
    from .measures import least_damped_mode

    norms = check_norms(norms, "adiabatic_slopes")
    modes = DEFAULT_MODES if modes is None else int(modes)
    if not isinstance(fam, AeroFamily):
        fam = aero_family(fam, (0.97 * span, 1.03 * span), modes=modes, points=points)
    if around is None:
        around = pk_flutter(build_model(fam.family(span), modes=modes), density).flutter_speed
        if around is None:
            return AdiabaticSlopes("no_boundary", "no rate-0 p-k flutter point", float(span), None, None, {}, None,
                                   {}, None)
    if reference is None:
        reference = least_damped_mode(fam, 1.01 * around, span, 0.0, density)[1][:fam.size]

    def sig(V: float) -> float:
        return adiabatic_point(fam, fam.system(V, density), span, reference, norms).sigma

    lo, hi = 0.97 * around, 1.03 * around
    if not sig(lo) < 0 < sig(hi):
        return AdiabaticSlopes("no_boundary", f"Re lambda0 does not change sign in [{lo:.2f}, {hi:.2f}] m/s",
                               float(span), None, None, {}, None, {}, None)
    V = float(brentq(sig, lo, hi, xtol=1e-6))
    dV = 1e-3 * V
    ds = (sig(V + dV) - sig(V - dV)) / (2 * dV)
    p = adiabatic_point(fam, fam.system(V, density), span, reference, norms)
    status, msg = ("ok", "") if p.mac > 0.8 else ("tracking_failed", f"MAC {p.mac:.2f} with the reference")
    return AdiabaticSlopes(status, msg, float(span), V, p.omega, {k: -g / ds for k, g in p.growth.items()},
                           -p.rate_term / ds, dict(p.growth), float(ds))
