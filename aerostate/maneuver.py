"""Time simulation of morphing maneuvers with unsteady aerodynamics (the time-varying truth).

The frozen-time matrices of a wing family are computed on a span grid, projected on
one fixed modal basis built from several spans (shape coordinates: docs/morphing.md
6.1, docs/statespace.md 3), and interpolated by cubic splines in the span, so the
right-hand side does no assembly. At every instant the first-order system is that of
:func:`aerostate.statespace.system_matrices` with the instantaneous span, rate and
acceleration: ``M(L) qdd + (r C1) qd + (K_s + r^2 K2 + a Ka) q = Q_aero``, the Roger lag
states ``x_j' = qdot - beta_j (V/b) x_j`` driven by the same fixed-basis coordinates (so a
lag state keeps its meaning while the span changes: it is a filtered history of the
generalised velocities of fixed shapes), and the gust lag states.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from types import SimpleNamespace
from typing import Callable

import numpy as np
import scipy.linalg
from numpy.typing import NDArray
from scipy.integrate import solve_ivp
from scipy.interpolate import CubicSpline

from .aero.rfa import DEFAULT_K_MAX, DEFAULT_LAGS, fit_theodorsen
from .aero.theodorsen import AeroMatrices
from .errors import InvalidParameterError
from .model import DEFAULT_MODES
from .schedule import Schedule
from .statespace import ModalBasis, _load_vectors, modal_basis, model_on_basis, rate_polynomial, system_matrices
from .threads import blas_threads
from .wing import Wing

__all__ = ["AeroFamily", "aero_family", "Simulation", "simulate", "simulate_family"]

_STRUCT = ("mass", "damping_rate", "stiffness", "stiffness_rate2", "stiffness_accel", "coupling", "coupling_quadratic")
_AERO = ("noncirc_mass", "noncirc_damping", "circ_damping", "circ_stiffness", "rate_noncirc", "rate_circ")


@dataclass(frozen=True)
class AeroFamily:
    """Spline-interpolated reduced matrices of a wing family on a fixed basis.

    Call ``fam.at(span)`` for the interpolated matrices (a namespace usable by
    :func:`aerostate.statespace.system_matrices`) and ``fam.loads(span)``.
    """

    spans: NDArray[np.float64]
    family: Callable[[float], Wing]
    basis: ModalBasis
    semichords: NDArray[np.float64]
    output_names: tuple[str, ...]
    _struct: CubicSpline = field(repr=False)
    _aero: tuple = field(repr=False)
    _loads: tuple = field(repr=False)

    @property
    def size(self) -> int:
        return self.basis.size

    def _check(self, span: float) -> None:
        lo, hi = self.spans[0], self.spans[-1]
        if not lo - 1e-9 * hi <= span <= hi * (1 + 1e-9):
            raise InvalidParameterError("span", span, f"it must lie in the precomputed range [{lo}, {hi}] m",
                                        "AeroFamily")

    def structure(self, span: float) -> dict[str, NDArray]:
        """Interpolated structural matrices only (keys: mass, damping_rate, stiffness, ...)."""
        self._check(span)
        return dict(zip(_STRUCT, self._struct(span)))

    def at(self, span: float, rate: float = 0.0, acceleration: float = 0.0) -> SimpleNamespace:
        s = self.structure(span)
        a = {k: sp(span) for k, sp in zip(_AERO, self._aero)}
        aero = AeroMatrices(a["noncirc_mass"], a["noncirc_damping"], self.semichords, a["circ_damping"],
                            a["circ_stiffness"], a["rate_noncirc"], a["rate_circ"])
        return SimpleNamespace(mass=s["mass"], damping=rate * s["damping_rate"],
                               stiffness=s["stiffness"] + rate**2 * s["stiffness_rate2"]
                               + acceleration * s["stiffness_accel"], aero=aero, rate=rate, size=self.size)

    def loads(self, span: float) -> dict:
        gust, torque, rows = (sp(span) for sp in self._loads)
        return {"gust": list(gust), "torque": torque, "rows": dict(zip(self.output_names, rows))}


def aero_family(family: Callable[[float], Wing], spans: tuple[float, float], modes: int = DEFAULT_MODES,
                points: int = 13, reference: float | None = None, basis: ModalBasis | None = None) -> AeroFamily:
    """Precompute a family on ``points`` spans in ``[spans]`` on one fixed basis.

    The default basis is :func:`aerostate.statespace.modal_basis` built from the lowest
    modes at the two ends and the middle of the range, reference wing at ``reference``
    (default the middle).
    """
    lo, hi = float(min(spans)), float(max(spans))
    if not 0 < lo < hi:
        raise InvalidParameterError("spans", spans, "need 0 < lower < upper span (m)", "aero_family")
    ref = 0.5 * (lo + hi) if reference is None else float(reference)
    if basis is None:
        basis = modal_basis(family(ref), modes, family=family, spans=(lo, ref, hi))
    grid = np.linspace(lo, hi, points)
    st, ae, gu, to, ro = [], [], [], [], []
    names = None
    for L in grid:
        m = model_on_basis(family(float(L)), basis)
        rm = m.rate_matrices
        st.append(np.stack([getattr(rm, k) for k in _STRUCT]))
        ae.append([getattr(m.aero, k) for k in _AERO])
        ld = _load_vectors(m)
        names = tuple(ld["rows"])
        gu.append(np.asarray(ld["gust"]))
        to.append(ld["torque"])
        ro.append(np.stack([ld["rows"][k] for k in names]))
    aero_splines = tuple(CubicSpline(grid, np.asarray([a[i] for a in ae]), axis=0) for i in range(len(_AERO)))
    load_splines = tuple(CubicSpline(grid, np.asarray(x), axis=0) for x in (gu, to, ro))
    sc = model_on_basis(family(lo), basis).aero.semichords
    return AeroFamily(grid, family, basis, sc, names, CubicSpline(grid, np.asarray(st), axis=0), aero_splines,
                      load_splines)


@dataclass(frozen=True)
class Simulation:
    """A simulated maneuver.

    Attributes
    ----------
    status : int
        ``solve_ivp`` status (0: reached the end).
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
             t_eval: NDArray | None = None, step: float | None = None) -> Simulation:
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
        so not limited by stiff basis vectors; free responses only).
    """
    if not (np.isfinite(speed) and speed > 0):
        raise InvalidParameterError("speed", speed, "it must be a finite airspeed > 0 (m/s)", "simulate")
    lo, hi = schedule.bounds
    if lo < fam.spans[0] - 1e-9 or hi > fam.spans[-1] + 1e-9:
        raise InvalidParameterError("schedule", schedule.bounds, f"the spans must lie in the family's range "
                                    f"[{fam.spans[0]}, {fam.spans[-1]}] m", "simulate")
    tf = fit_theodorsen(lags, k_max)
    T = schedule.duration if t_end is None else float(t_end)
    n = fam.size
    poly = _rate_polynomial_splines(fam, speed, density, tf)
    N = poly["N"]
    y0 = np.zeros(N)
    if initial is None:
        y0[n + tracked_mode] = 1e-3
    else:
        y0 = np.asarray(initial, dtype=float)
        if y0.shape != (N,):
            raise InvalidParameterError("initial", y0.shape, f"the initial state must have shape ({N},)", "simulate")
    calls = [0]

    def system(t: float) -> tuple[NDArray, NDArray]:
        L, v, a = schedule(t)
        A0, A1, A2, Aa = poly["A"](L)
        return A0 + v * A1 + v * v * A2 + a * Aa, poly["B"](L)

    def rhs(t: float, y: NDArray) -> NDArray:
        calls[0] += 1
        A, B = system(t)
        out = A @ y
        if gust is not None or torque is not None:
            out = out + B @ np.array([gust(t) if gust else 0.0, torque(t) if torque else 0.0])
        return out

    with blas_threads(1):  # small matrices: threaded BLAS only adds overhead (aerostate.threads)
        sol = _integrate(system, rhs, calls, y0, T, method, step, rtol, atol, max_step, t_eval, gust, torque)
    sm0_states = poly["states"]
    t = sol.t
    span = np.asarray(schedule.span(t), dtype=float)
    rate = np.asarray(schedule.rate(t), dtype=float)
    acc = np.asarray(schedule.acceleration(t), dtype=float)
    outs = {k: np.empty(t.size) for k in fam.output_names}
    energy = np.empty(t.size)
    action = np.empty(t.size)
    j = min(tracked_mode, n - 1)
    for i in range(t.size):
        m = fam.structure(span[i])
        ld = fam.loads(span[i])
        q, qd = sol.y[:n, i], sol.y[n:2 * n, i]
        for k in fam.output_names:
            outs[k][i] = ld["rows"][k] @ q
        energy[i] = (0.5 * qd @ m["mass"] @ qd + rate[i] * qd @ m["coupling"] @ q
                     + 0.5 * rate[i] ** 2 * q @ m["coupling_quadratic"] @ q + 0.5 * q @ m["stiffness"] @ q)
        w2 = scipy.linalg.eigh(m["stiffness"], m["mass"], eigvals_only=True, subset_by_index=[j, j])[0]
        action[i] = energy[i] / np.sqrt(max(w2, 1e-300))
    stats = {"nfev": int(sol.nfev), "rhs_calls": calls[0], "method": method, "rtol": rtol, "atol": atol,
             "states": N, "step": step, "max_commutator": getattr(sol, "max_commutator", None),
             "speed": float(speed), "density": float(density), "lags": int(lags), "k_max": float(k_max),
             "inputs": tuple(k for k, f in (("gust", gust), ("torque", torque)) if f is not None)}
    return Simulation(int(sol.status), str(sol.message), t, sol.y, sm0_states, outs, span, rate, acc, energy,
                      action, stats)


def _integrate(system, rhs, calls, y0, T, method, step, rtol, atol, max_step, t_eval, gust, torque):
    """Run the Magnus integrator or ``solve_ivp`` on the assembled right-hand side."""
    if method == "magnus4":
        if gust is not None or torque is not None:
            raise InvalidParameterError("method", method, "magnus4 integrates free responses; use DOP853 with "
                                        "gust or torque inputs", "simulate")
        from .invacuo import _magnus4

        def A_only(t: float) -> NDArray:
            calls[0] += 1
            return system(t)[0]

        sol = _magnus4(A_only, y0, T, step, None)
    else:
        extra = {"jac": lambda t, y: system(t)[0]} if method in ("Radau", "BDF", "LSODA") else {}
        sol = solve_ivp(rhs, (0.0, T), y0, method=method, rtol=rtol, atol=atol, max_step=max_step, t_eval=t_eval,
                        **extra)
    return sol


def _rate_polynomial_splines(fam: AeroFamily, speed: float, density: float, tf) -> dict:
    """Splines over span of ``A0, A1, A2, Aa`` with ``A(L, r, a) = A0 + r A1 + r^2 A2 + a Aa`` (exact in r, a)."""
    As, Bs = [], []
    states = None
    for L in fam.spans:
        co, s0 = rate_polynomial(lambda r, a, L=L: system_matrices(fam.at(L, r, a), speed, density,
                                                                  theodorsen_fit=tf, loads=fam.loads(L)))
        states = s0.states
        As.append(co)
        Bs.append(s0.B)
    return {"A": CubicSpline(fam.spans, np.asarray(As), axis=0), "B": CubicSpline(fam.spans, np.asarray(Bs), axis=0),
            "N": As[0].shape[1], "states": states}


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
        unknown = [k for k in outputs if k not in fam.output_names]
        if unknown:
            raise InvalidParameterError("outputs", unknown, f"known outputs are {', '.join(fam.output_names)}",
                                        "simulate")
    res = simulate(fam, speed, schedule, **kwargs)
    if outputs is not None:
        res = replace(res, outputs={k: res.outputs[k] for k in outputs})
    return res
