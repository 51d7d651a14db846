"""Time simulation of morphing maneuvers with unsteady aerodynamics (the time-varying truth).

The frozen-time matrices of a wing family are computed on a span grid, projected on
one fixed modal basis built from several spans (shape coordinates: docs/morphing.md
6.1, docs/statespace.md 3), and interpolated by cubic splines in the span, so the
right-hand side does no assembly. At every instant the first-order system is that of
:func:`aerostate.lti.system_matrices` with the instantaneous span, rate and
acceleration: ``M(L) qdd + (r C1) qd + (K_s + r^2 K2 + a Ka) q = Q_aero``, the Roger lag
states ``x_j' = qdot - beta_j (V/b) x_j`` driven by the same fixed-basis coordinates (so a
lag state keeps its meaning while the span changes: it is a filtered history of the
generalised velocities of fixed shapes), and the gust lag states.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Callable

import numpy as np
from numpy.typing import NDArray
from scipy.integrate import solve_ivp

from ..aero.rfa import DEFAULT_K_MAX, DEFAULT_LAGS, fit_theodorsen
from ..checks import choice, history_memory, integer, real, density as check_density
from ..errors import InvalidParameterError
from ..model import DEFAULT_MODES
from ..schedule import Schedule
from ..threads import blas_threads
from ..wing import Wing
from .family import AeroFamily, aero_family
from .feedback import closed_loop
from .integrators import NONFINITE_STATUS, magnus4

__all__ = ["METHODS", "Simulation", "simulate", "simulate_family"]

#: Integrators of :func:`simulate`: ``solve_ivp`` methods and the fixed-step Magnus method.
METHODS = ("magnus4", "DOP853", "RK45", "RK23", "Radau", "BDF", "LSODA")


@dataclass(frozen=True)
class Simulation:
    """A simulated maneuver.

    Attributes
    ----------
    status : int
        ``solve_ivp`` status (0: reached the end; 1: the Magnus step was too large; 2: the state overflowed
        and the run stopped before the first non-finite state; -1: ``solve_ivp`` failed). A run whose state
        grew past :data:`DIVERGENCE_GROWTH` times its initial norm says so in ``message`` and
        ``stats["diverged_at"]``.
    message : str
    t : ndarray (nt,)
    states : ndarray (N, nt)
        ``[q, qdot, lag states, gust states]``.
    state_names : tuple of str
    outputs : dict of ndarray
        Named outputs (tip plunge and twist, joint twist, root loads).
    span, rate, acceleration : ndarray (nt,)
    energy : ndarray (nt,)
        Structural energy ``E = T + U`` with material rates (in the basis).
    action : ndarray (nt,)
        ``E / omega_1(L)`` with ``omega_1`` the tracked mode's in-vacuo frequency on the basis.
    stats : dict
    """

    status: int
    message: str
    t: NDArray
    states: NDArray
    state_names: tuple[str, ...]
    outputs: dict
    span: NDArray
    rate: NDArray
    acceleration: NDArray
    energy: NDArray
    action: NDArray
    stats: dict

    @property
    def success(self) -> bool:
        return self.status == 0


def simulate(fam: AeroFamily, speed: float, schedule: Schedule, density: float = 1.225,
             initial: NDArray | None = None, t_end: float | None = None,
             gust: Callable[[float], float] | None = None, torque: Callable[[float], float] | None = None,
             tracked_mode: int = 1, lags: int = DEFAULT_LAGS, k_max: float = DEFAULT_K_MAX,
             rtol: float = 1e-8, atol: float = 1e-12, method: str = "DOP853", max_step: float = np.inf,
             t_eval: NDArray | None = None, step: float | None = None, controller=None,
             controlled_input: str = "torque", measurements: tuple[str, ...] | None = None) -> Simulation:
    """Simulate the time-varying aeroelastic equations along a span schedule.

    Parameters
    ----------
    fam : AeroFamily
    speed : float
        Airspeed (m/s).
    schedule : Schedule
        Span history (:func:`aerostate.schedule.ramp`, or any ``from_callable``).
    density : float
    initial : ndarray, optional
        Initial state (default: velocity 1e-3 of basis vector ``tracked_mode``, 0-based: the
        default 1 is the second vector).
    gust, torque : callable, optional
        Inputs as functions of time (m/s, N m).
    tracked_mode : int
        Basis vector (0-based) whose in-vacuo frequency scales the action.
    method : str
        ``solve_ivp`` method, or ``"magnus4"`` (fixed ``step``; exact for frozen matrices,
        so not limited by stiff basis vectors; free responses, closed loops included).
    controller : array, callable or control.StateSpace, optional
        A controller in the loop (:mod:`aerostate.timedomain.feedback`): state feedback
        ``u = -K(L) x`` in the simulation's coordinates, or a dynamic controller from
        ``measurements`` (negative feedback). Its command is the output ``u_<input>``; its
        states follow the wing's in ``states``.
    controlled_input : str
        The input the controller drives (default ``"torque"``).
    measurements : tuple of str, optional
        Outputs a ``StateSpace`` controller reads.
    """
    speed, density, t_end, step, rtol, atol, lags, tracked_mode = _checked(
        fam, speed, schedule, density, t_end, method, step, rtol, atol, lags, tracked_mode, gust, torque)
    tf = fit_theodorsen(lags, k_max)
    T = schedule.duration if t_end is None else float(t_end)
    n = fam.size
    poly = fam.system(speed, density, theodorsen_fit=tf)
    N = poly.size
    loop = None if controller is None else closed_loop(fam, controller, N, controlled_input, measurements)
    Nt = N + (loop.order if loop is not None else 0)
    _check_history(fam, method, T, step, t_end, Nt)
    y0 = np.zeros(Nt)
    if initial is None:
        y0[n + tracked_mode] = 1e-3
    else:
        y0 = np.asarray(initial, dtype=float)
        if y0.shape == (N,) and Nt > N:
            y0 = np.concatenate([y0, np.zeros(Nt - N)])        # the controller starts at rest
        if y0.shape != (Nt,):
            raise InvalidParameterError("initial", y0.shape, f"the initial state must have shape ({N},)", "simulate")
    calls = [0]

    def system(t: float) -> tuple[NDArray, NDArray]:
        L, v, a = schedule(t)
        A, B = poly.A(L, v, a), poly.B(L)
        return (A, B) if loop is None else (loop.A(A, B, L), loop.B(B))

    # free response with zero gust states: integrate without them (they stay zero; docs/time-varying.md 2)
    free, keep = poly.free()
    reduce = (loop is None and method == "magnus4" and gust is None and torque is None
              and not np.any(np.delete(y0, keep)))

    def many(ts: NDArray) -> NDArray:
        calls[0] += ts.size
        spans = schedule.span(ts)
        As = (free if reduce else poly).A_many(spans, schedule.rate(ts), schedule.acceleration(ts))
        if loop is None:
            return As
        return np.stack([loop.A(A, poly.B(L), L) for A, L in zip(As, spans)])   # the controller in the loop

    def rhs(t: float, y: NDArray) -> NDArray:
        calls[0] += 1
        A, B = system(t)
        out = A @ y
        if gust is not None or torque is not None:
            out = out + B @ np.array([gust(t) if gust else 0.0, torque(t) if torque else 0.0])
        return out

    with blas_threads(1):  # small matrices: threaded BLAS only adds overhead (aerostate.threads)
        sol = _integrate(system, many, rhs, calls, y0[keep] if reduce else y0, T, method, step, rtol, atol,
                         max_step, t_eval, gust, torque)
    _stop_at_nonfinite(sol)
    if reduce:
        full = np.zeros((N, sol.t.size))
        full[keep] = sol.y
        sol.y = full
    t = sol.t
    span = np.asarray(schedule.span(t), dtype=float)
    rate = np.asarray(schedule.rate(t), dtype=float)
    acc = np.asarray(schedule.acceleration(t), dtype=float)
    outs, energy, action = _observe(fam, sol.y, span, rate, min(tracked_mode, n - 1))
    t, span, rate, acc, energy, action, outs = _cut_nonfinite(sol, t, span, rate, acc, energy, action, outs)
    states = poly.states
    if loop is not None:
        u = np.array([loop.command(sol.y[:, i], span[i]) for i in range(t.size)]).T
        outs.update({f"u_{name}": u[k] for k, name in enumerate(loop.names)})
        states = states + tuple(f"xc{i + 1}" for i in range(loop.order))
    stats = {"nfev": int(sol.nfev), "rhs_calls": calls[0], "method": method, "rtol": rtol, "atol": atol,
             "states": N, "step": step, "max_commutator": getattr(sol, "max_commutator", None),
             "speed": float(speed), "density": float(density), "lags": int(lags), "k_max": float(k_max),
             "inputs": tuple(k for k, f in (("gust", gust), ("torque", torque)) if f is not None)}
    stats["controller"] = None if loop is None else {"input": loop.names, "states": loop.order}
    message, stats["diverged_at"] = _divergence_note(str(sol.message), t, sol.y)
    return Simulation(int(sol.status), message, t, sol.y, states, outs, span, rate, acc, energy, action, stats)


#: A run whose state norm grows past this factor of its initial norm is reported as diverged (in its message
#: and ``stats["diverged_at"]``); a state that overflows stops the run (status 2, ``NONFINITE_STATUS``).
DIVERGENCE_GROWTH = 1.0e6


def _stop_at_nonfinite(sol) -> None:
    """Cut a ``solve_ivp`` (or Magnus) solution before its first non-finite state and give it status 2."""
    bad = ~np.all(np.isfinite(sol.y), axis=0)
    if not bad.any():
        return
    k = int(np.argmax(bad))
    t_bad = float(sol.t[k])
    sol.t, sol.y = sol.t[:k], sol.y[:, :k]
    if sol.status != NONFINITE_STATUS:
        sol.status = NONFINITE_STATUS
        sol.message = f"the state overflowed (non-finite) at t = {t_bad:.6g} s; the run stopped before it"


def _cut_nonfinite(sol, t, span, rate, acc, energy, action, outs):
    """Cut the run before its first sample with a non-finite state, output or energy (status 2).

    The energy is quadratic in the state, so it overflows first (``|x| > 1e154``).
    """
    bad = ~(np.all(np.isfinite(sol.y), axis=0) & np.isfinite(energy) & np.isfinite(action)
            & np.all([np.isfinite(v) for v in outs.values()], axis=0))
    if not bad.any():
        return t, span, rate, acc, energy, action, outs
    k = int(np.argmax(bad))
    sol.status, sol.message = NONFINITE_STATUS, (f"the state overflowed (non-finite state, outputs or energy) at "
                                                 f"t = {t[k]:.6g} s; the run stopped before it")
    sol.y = sol.y[:, :k]
    return t[:k], span[:k], rate[:k], acc[:k], energy[:k], action[:k], {key: v[:k] for key, v in outs.items()}


def _divergence_note(message: str, t: NDArray, y: NDArray) -> tuple[str, float | None]:
    """The message, with where the state norm first exceeded :data:`DIVERGENCE_GROWTH` times its initial norm."""
    if t.size == 0:
        return message, None
    norms = np.linalg.norm(y, axis=0)
    grown = norms > DIVERGENCE_GROWTH * max(float(norms[0]), 1e-300)
    if not grown.any():
        return message, None
    at = float(t[int(np.argmax(grown))])
    return (f"{message}; diverged: the state norm grew past {DIVERGENCE_GROWTH:.0e} times its initial value at "
            f"t = {at:.4g} s"), at


def _checked(fam, speed, schedule, density, t_end, method, step, rtol, atol, lags, tracked_mode, gust, torque):
    """The inputs of :func:`simulate`, checked (one message naming the field)."""
    speed = real(speed, "speed", "simulate", low=0.0, low_open=True, unit="m/s")
    density = check_density(density, "density", "simulate")
    if not isinstance(schedule, Schedule):
        raise InvalidParameterError("schedule", schedule, "pass an aerostate.schedule.Schedule (e.g. ramp(...))",
                                    "simulate")
    if t_end is not None:
        t_end = real(t_end, "t_end", "simulate", low=0.0, low_open=True, unit="s")
    choice(method, "method", METHODS, "simulate")
    if method == "magnus4":
        step = real(step, "step", "simulate", low=0.0, low_open=True, unit="s",
                    allowed="magnus4 needs a fixed step > 0 (s)")
    elif step is not None:
        raise InvalidParameterError("step", step, f"a fixed step applies to method='magnus4' only; {method} "
                                    "chooses its own steps (use rtol, atol, max_step)", "simulate")
    rtol = real(rtol, "rtol", "simulate", low=0.0, high=1.0, low_open=True, high_open=True)
    atol = real(atol, "atol", "simulate", low=0.0, low_open=True)
    lags = integer(lags, "lags", "simulate", low=1, high=64)
    tracked_mode = integer(tracked_mode, "tracked_mode", "simulate", low=0, high=fam.size - 1)
    for name, f in (("gust", gust), ("torque", torque)):
        if f is not None and not callable(f):
            raise InvalidParameterError(name, f, "give a function of time t (s) -> value", "simulate")
    lo, hi = schedule.bounds
    if lo < fam.spans[0] - 1e-9 or hi > fam.spans[-1] + 1e-9:
        raise InvalidParameterError("schedule", schedule.bounds, f"the spans must lie in the family's range "
                                    f"[{fam.spans[0]}, {fam.spans[-1]}] m", "simulate")
    return speed, density, t_end, step, rtol, atol, lags, tracked_mode


def _check_history(fam: AeroFamily, method: str, T: float, step: float | None, t_end: float | None, Nt: int) -> None:
    """A Magnus history is held in memory: refuse one that cannot fit, before allocating it."""
    if method == "magnus4":
        history_memory(np.ceil(T / step) + 1, Nt + len(fam.output_names) + 8, "t_end" if t_end is not None else "step",
                       T if t_end is not None else step, "simulate")


def _observe(fam: AeroFamily, y: NDArray, span: NDArray, rate: NDArray, j: int) -> tuple[dict, NDArray, NDArray]:
    """Named outputs, structural energy (material rates) and action ``E / omega_j(L)`` along a solution.

    An overflow gives non-finite values without warnings: :func:`_cut_nonfinite` finds and cuts it.
    """
    with np.errstate(over="ignore", invalid="ignore"):
        return _observed(fam, y, span, rate, j)


def _observed(fam: AeroFamily, y: NDArray, span: NDArray, rate: NDArray, j: int) -> tuple[dict, NDArray, NDArray]:
    n = fam.size
    st = fam.structure_stack(span)               # (nt, 7, n, n), one spline evaluation
    M, Ks, H1, R2 = st[:, 0], st[:, 2], st[:, 5], st[:, 6]
    rows = fam.output_rows(span)           # (nt, n_outputs, n)
    q, qd = y[:n].T, y[n:2 * n].T
    outs = {k: np.einsum("ti,ti->t", rows[:, i], q) for i, k in enumerate(fam.output_names)}
    quad = lambda a, X, b: np.einsum("ti,tij,tj->t", a, X, b)  # noqa: E731
    energy = 0.5 * quad(qd, M, qd) + rate * quad(qd, H1, q) + 0.5 * rate**2 * quad(q, R2, q) + 0.5 * quad(q, Ks, q)
    # in-vacuo frequency of basis vector j: generalised symmetric eigenproblem via Cholesky, batched
    C = np.linalg.cholesky(M)
    Ci = np.linalg.inv(C)
    w2 = np.linalg.eigvalsh(Ci @ Ks @ np.swapaxes(Ci, 1, 2))[:, j]
    action = energy / np.sqrt(np.maximum(w2, 1e-300))
    return outs, energy, action


def _integrate(system, many, rhs, calls, y0, T, method, step, rtol, atol, max_step, t_eval, gust, torque):
    """Run the Magnus integrator or ``solve_ivp`` on the assembled right-hand side."""
    if method == "magnus4":
        if gust is not None or torque is not None:
            raise InvalidParameterError("method", method, "magnus4 integrates free responses; use DOP853 with "
                                        "gust or torque inputs", "simulate")
        def A_only(t: float) -> NDArray:
            calls[0] += 1
            return system(t)[0]

        sol = magnus4(A_only, y0, T, step, many=many)
    else:
        extra = {"jac": lambda t, y: system(t)[0]} if method in ("Radau", "BDF", "LSODA") else {}
        sol = solve_ivp(rhs, (0.0, T), y0, method=method, rtol=rtol, atol=atol, max_step=max_step, t_eval=t_eval,
                        **extra)
    return sol


_FAMILY_CACHE: dict = {}


def simulate_family(family: Callable[[float], Wing] | AeroFamily, speed: float, schedule: Schedule,
                    modes: int = DEFAULT_MODES, points: int = 13, outputs: tuple[str, ...] | None = None,
                    **kwargs) -> Simulation:
    """Simulate a maneuver of a wing family (exported as ``aerostate.simulate``).

    Parameters
    ----------
    family : callable or AeroFamily
        ``span -> Wing`` (e.g. ``functools.partial(aerostate.asapp, outboard_ea=0.13)``);
        its :class:`AeroFamily` over the schedule's span range is built and cached. An
        :class:`AeroFamily` is used as given.
    speed : float
        Airspeed (m/s).
    schedule : Schedule
        Span history, e.g. ``aerostate.schedule.ramp(6.096, 7.62, 10.0, smoothing=0.02)``.
    modes, points : int
        Basis size and number of grid spans of the family (when built here).
    outputs : tuple of str, optional
        Keep only these named outputs (default all: tip_plunge, tip_twist, joint_twist,
        root_bending_moment, root_shear, root_torque); an unknown name is an error.
    **kwargs
        Passed to :func:`simulate` (``initial``, ``t_end``, ``gust``, ``torque``, ``method``,
        ``step``, ``rtol``, ...).

    Examples
    --------
    >>> import aerostate
    >>> from functools import partial
    >>> from aerostate.schedule import ramp
    >>> fam = partial(aerostate.asapp, outboard_ea=0.33, spring_gj=1.0)
    >>> res = simulate_family(fam, 120.0, ramp(6.096, 7.62, 10.0), method="magnus4", step=5e-4)
    >>> res.success
    True
    """
    if isinstance(family, AeroFamily):
        fam = family
    else:
        lo, hi = schedule.bounds
        if hi - lo < 1e-6:
            lo, hi = lo - 0.05, hi + 0.05
        key = (id(family), round(lo, 9), round(hi, 9), modes, points)
        fam = _FAMILY_CACHE.get(key)
        if fam is None:
            fam = aero_family(family, (lo, hi), modes=modes, points=points)
            if len(_FAMILY_CACHE) > 16:
                _FAMILY_CACHE.clear()
            _FAMILY_CACHE[key] = fam
    if outputs is not None:
        known = tuple(fam.output_names)
        if kwargs.get("controller") is not None:
            ci = kwargs.get("controlled_input", "torque")
            known += tuple(f"u_{c}" for c in ((ci,) if isinstance(ci, str) else ci))
        unknown = [k for k in outputs if k not in known]
        if unknown:
            raise InvalidParameterError("outputs", unknown, f"known outputs are {', '.join(known)}", "simulate")
    res = simulate(fam, speed, schedule, **kwargs)
    if outputs is not None:
        res = replace(res, outputs={k: res.outputs[k] for k in outputs})
    return res
