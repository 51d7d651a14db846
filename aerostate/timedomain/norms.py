"""The growth of the flutter mode in five norms, measured in time simulations.

Norms (:data:`~aerostate.timedomain.adiabatic.NORMS`): the action ``E/omega``, the structural
energy ``E`` (material rates) and the amplitudes of the tip twist, the tip plunge and the
root bending moment. An amplitude is measured through ``N = y^2 + (ydot/omega)^2`` with the
exact ``ydot = c(L) qdot + r c'(L) q`` from the state and ``omega`` the tracked frozen
frequency: for ``y = a cos(phi)`` with slowly varying ``a`` and ``phi' = omega`` it is ``a^2``
up to a small oscillation at ``2 omega`` (of relative size ``|a'/a| / omega``), where ``y^2`` alone
has zeros. Every norm is thus a quadratic measure of the state, and its growth is fitted the
same way: the trend of ``ln N`` together with harmonics of its oscillation at twice the mode
frequency (:func:`~aerostate.timedomain.adiabatic.trend_slope`); the amplitude growth rate is half
the slope (checked against a damped and a chirped sinusoid with known growth, tests/test_norms.py).

What enters: an :class:`~aerostate.timedomain.family.AeroFamily`, an airspeed, a schedule and the
flutter mode's reference shape. What leaves: :class:`NormGrowth` (growth rates and amplifications
per norm, the frozen-time prediction along the same schedule, the modal amplitude ratio at the
start span for schedules that return to it) and the norm histories (:func:`norm_series`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..errors import InvalidParameterError
from ..schedule import Schedule
from ..stability.ss import match_roots
from ..threads import blas_threads
from ..wing import SEA_LEVEL_DENSITY
from .adiabatic import NORMS, check_norms, trend_slope
from .family import AeroFamily, SystemSplines
from .maneuver import Simulation, simulate

__all__ = ["NormGrowth", "frozen_mean_growth", "frozen_track", "norm_growth", "norm_series", "window_schedule"]

_MAC_LIMIT = 0.8


def norm_series(fam: AeroFamily, sim: Simulation, omega: NDArray, norms: tuple[str, ...] = NORMS) -> dict:
    """Each norm along a simulation (arrays over ``sim.t``); ``omega``: the tracked frozen frequency there."""
    n = fam.size
    out = {}
    q, qd = sim.states[:n], sim.states[n:2 * n]
    rows = fam.output_rows(sim.span)                 # (nt, outputs, n)
    rows_L = fam.output_rows(sim.span, 1)
    for key in check_norms(norms, "norm_series"):
        if key == "energy":
            out[key] = sim.energy
        elif key == "action":
            out[key] = sim.energy / omega
        else:
            i = fam.output_names.index(key)
            y = np.einsum("ti,it->t", rows[:, i], q)
            yd = np.einsum("ti,it->t", rows[:, i], qd) + sim.rate * np.einsum("ti,it->t", rows_L[:, i], q)
            out[key] = y * y + (yd / omega) ** 2
    return out


def frozen_track(poly: SystemSplines, spans: NDArray, rates: NDArray, accelerations: NDArray, reference: NDArray,
                 size: int) -> tuple[NDArray, NDArray, float]:
    """Frozen-time root followed by MAC from ``reference`` along instants ``(span, rate, acceleration)``.

    Eigenvalues of the simulation's own matrices (the family's splines). Returns the eigenvalues,
    the eigenvectors (columns) and the smallest MAC (first with the reference, then step to step).
    """
    As = poly.A_many(spans, rates, accelerations)
    lam_out = np.empty(len(spans), dtype=complex)
    vec_out = np.empty((As.shape[1], len(spans)), dtype=complex)
    ref = np.asarray(reference, dtype=complex)
    worst = 1.0
    for i, A in enumerate(As):
        lam, vec = np.linalg.eig(A)
        best, mac = match_roots(lam, vec, ref[:, None], size, oscillatory_only=True)
        j = int(best[0])
        lam_out[i], vec_out[:, i] = lam[j], vec[:, j]
        ref = vec[:size, j]
        worst = min(worst, float(mac[0]))
    return lam_out, vec_out, worst


@dataclass(frozen=True)
class NormGrowth:
    """Growth of the flutter mode along a schedule in several norms (one simulation).

    Attributes
    ----------
    status : str
        ``"ok"``, ``"solver_failed"`` or ``"tracking_failed"`` (with ``message``).
    growth_rate : dict
        Amplitude growth rate (1/s) per norm: half the fitted slope of ``ln N``.
    amplification : dict
        ``exp(growth_rate T)`` per norm.
    frozen_growth_rate : float
        Mean frozen-time real part of the tracked root along the schedule (1/s).
    frequency : float
        Mean frozen frequency of the tracked root (rad/s).
    endpoint_amplification : dict
        ``sqrt(N(x(T)) / N(x(0)))`` per norm: the amplitude ratio from the first to the last instant
        (for a schedule that returns to its start span the same measure at the same span; it
        includes the phase of the within-cycle oscillation and any other mode excited on the way).
    modal_amplification : float or None
        For a schedule that ends at its start span: ``|w^H x(T)| / |w^H x(0)|`` with ``w`` the left
        eigenvector of the tracked root at that span (rate 0): the amplification of the flutter
        mode itself, blind to the other modes and to any norm. None otherwise.
    min_mac : float
    rhs_calls : int
    """

    status: str
    message: str
    speed: float
    duration: float
    growth_rate: dict
    amplification: dict
    endpoint_amplification: dict
    frozen_growth_rate: float
    frequency: float
    modal_amplification: float | None
    min_mac: float
    rhs_calls: int


def _schedule_track(poly: SystemSplines, schedule: Schedule, tf: NDArray, reference: NDArray,
                    reference_span: float | None, n: int) -> tuple[NDArray, NDArray, float, NDArray]:
    """The frozen root along ``schedule`` at times ``tf`` (continued at rate 0 from ``reference_span`` to the start)."""
    pre, worst0 = reference, 1.0
    L0 = float(schedule.span(0.0))
    if reference_span is not None and abs(L0 - reference_span) > 1e-9:
        path = np.linspace(reference_span, L0, 11)
        _, v_path, worst0 = frozen_track(poly, path, np.zeros(11), np.zeros(11), reference, n)
        pre = v_path[:n, -1]
    lam, vec, worst = frozen_track(poly, schedule.span(tf), schedule.rate(tf), schedule.acceleration(tf), pre, n)
    return lam, vec, min(worst, worst0), pre


def frozen_mean_growth(fam: AeroFamily, speed: float, schedule: Schedule, reference: NDArray,
                       density: float = SEA_LEVEL_DENSITY, frozen_points: int = 41,
                       reference_span: float | None = None) -> tuple[float, float]:
    """``(mean frozen real part along the schedule (1/s), min MAC)`` of the tracked root, without simulation:
    the frozen-time prediction of :func:`norm_growth` (``exp(int sigma dt)`` = 1 where it vanishes)."""
    tf = np.linspace(0.0, schedule.duration, frozen_points)
    with blas_threads(1):
        lam, _, worst, _ = _schedule_track(fam.system(speed, density), schedule, tf, reference, reference_span,
                                           fam.size)
    return float(np.trapezoid(lam.real, tf) / schedule.duration), worst


def _modal_ratio(poly: SystemSplines, schedule: Schedule, y0: NDArray, yT: NDArray, reference: NDArray,
                 size: int) -> float | None:
    L0, LT = float(schedule.span(0.0)), float(schedule.span(schedule.duration))
    if abs(LT - L0) > 1e-9 * L0:
        return None
    lam, vec = np.linalg.eig(poly.A(L0))
    best, _ = match_roots(lam, vec, np.asarray(reference, dtype=complex)[:, None], size, oscillatory_only=True)
    w_h = np.linalg.inv(vec)[int(best[0])]
    return float(abs(w_h @ yT) / abs(w_h @ y0))


def norm_growth(fam: AeroFamily, speed: float, schedule: Schedule, reference: NDArray,
                norms: tuple[str, ...] = NORMS, density: float = SEA_LEVEL_DENSITY, step: float = 5e-4,
                frozen_points: int = 41, harmonics: int = 2, reference_span: float | None = None) -> NormGrowth:
    """Simulate ``schedule`` from the frozen flutter-mode shape at its start; growth in every norm.

    The initial state is the real part of the frozen eigenvector (lag states included) of the root
    MAC-closest to ``reference`` at the start; the same root is followed along the schedule
    (``frozen_points`` eigen-solutions of the simulation's matrices) for the frozen prediction and
    the frequency ``omega(t)`` of the action and of the amplitude measures. With ``reference_span``
    (the span of the reference shape) the root is first followed at rate 0 from that span to the
    schedule's start (11 steps), so a start far from it is reached by continuation.
    """
    if not (math.isfinite(speed) and speed > 0):
        raise InvalidParameterError("speed", speed, "it must be a finite airspeed > 0 (m/s)", "norm_growth")
    norms = check_norms(norms, "norm_growth")
    n = fam.size
    T = schedule.duration
    poly = fam.system(speed, density)
    tf = np.linspace(0.0, T, frozen_points)
    with blas_threads(1):
        lam, vec, worst, pre = _schedule_track(poly, schedule, tf, reference, reference_span, n)
    v0 = vec[:, 0]
    k0 = int(np.argmax(np.abs(v0[n:2 * n])))
    y0 = np.real(v0 / v0[n + k0]) * 1e-3
    sim = simulate(fam, speed, schedule, density=density, initial=y0, t_end=T, method="magnus4", step=step)
    nan = {k: float("nan") for k in norms}
    sig, om = lam.real, np.abs(lam.imag)
    frozen = float(np.trapezoid(sig, tf) / T)
    calls = int(sim.stats["rhs_calls"])
    base = dict(speed=float(speed), duration=T, frozen_growth_rate=frozen, frequency=float(np.mean(om)),
                min_mac=worst, rhs_calls=calls)
    if not sim.success:
        return NormGrowth("solver_failed", sim.message, growth_rate=nan, amplification=nan,
                          endpoint_amplification=nan, modal_amplification=None, **base)
    omega = np.interp(sim.t, tf, om)
    series = norm_series(fam, sim, omega, norms)
    if not all(np.all(s > 0) for s in series.values()):
        return NormGrowth("solver_failed", "a norm is not positive along the run", growth_rate=nan,
                          amplification=nan, endpoint_amplification=nan, modal_amplification=None, **base)
    rates = {k: 0.5 * trend_slope(sim.t, np.log(s), omega, harmonics) for k, s in series.items()}
    status, msg = ("ok", "") if worst > _MAC_LIMIT else ("tracking_failed", f"frozen-mode MAC fell to {worst:.2f}")
    modal = _modal_ratio(poly, schedule, sim.states[:, 0], sim.states[:, -1], pre, n)
    return NormGrowth(status, msg, growth_rate=rates, amplification={k: math.exp(g * T) for k, g in rates.items()},
                      endpoint_amplification={k: math.sqrt(s[-1] / s[0]) for k, s in series.items()},
                      modal_amplification=modal, **base)


def window_schedule(span: float, rate: float, window: float) -> Schedule:
    """A constant-rate window of ``window`` seconds centred on ``span`` (constant span at rate 0)."""
    from ..schedule import from_callable, ramp

    if rate == 0:
        return from_callable(lambda t: span, duration=window, bounds=(span, span))
    return ramp(span - 0.5 * rate * window, span + 0.5 * rate * window, abs(rate))
