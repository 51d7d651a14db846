"""Worst-case search over rate profiles inside a certified box (the truth beyond one transit).

What enters: an LPV model, a direction and a rate magnitude ``r`` (the box ``(0, r)`` or
``(-r, 0)``), the span range, the decay rate ``alpha`` and the acceleration bound of the
certificate. What leaves: the worst profile found (:class:`Profile`): its
``max_t |Phi(t, 0)| e^{alpha t}`` over all initial states, where it starts, where it stops and
for how long, and the simulated limit it gives (:func:`profile_limit`).

The profiles are bang-bang: the wing moves at the full rate ``r`` between stops on ``nodes``
equally spaced spans and dwells at rate 0 at each stop for a chosen time. With
``acceleration = 0`` the rate jumps between 0 and ``r`` (constant-rate segments: the system
the certificate proves, ``A(L, r, 0)``); with a bound ``a_max > 0`` each move accelerates at
``a_max`` to ``r``, cruises and decelerates at ``a_max`` into the next stop (the model includes
the ``a Aa`` term). A certificate of the box covers every such profile. The search is a
coordinate ascent over the start node, the stops and the dwells (candidate dwells
``dwells``), from the best few starts; its result is a lower bound of the true worst case,
so a simulated limit from it is an upper bound of the true limit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.linalg import expm

from ..checks import integer, real, reals
from ..specification import Spec, from_spec
from ..threads import blas_threads
from ..timedomain.integrators import transition_matrix
from .truth import Limit, check_spec, direction_sign, scan_limit, segment_system, span_range, truth_shortcuts

__all__ = ["DWELLS", "Profile", "profile_limit", "worst_profile"]

#: Candidate dwell times at a stop (s).
DWELLS = (0.0, 0.005, 0.01, 0.02, 0.04, 0.08)


@dataclass(frozen=True)
class Profile:
    """The worst rate profile found in a box (:func:`worst_profile`).

    Attributes
    ----------
    growth : float
        ``max_t |Phi(t, 0)| e^{alpha t}`` of the profile (sampled every ``sample`` seconds).
    time : float
        Where the maximum is (s).
    rate : float
        The rate magnitude of the box (m/s); ``direction`` +1 extension, -1 retraction.
    stops : tuple of (float, float)
        ``(span, dwell)`` of every stop, the start first (m, s).
    transit : float
        The same measure for the plain transit from the start node at the full rate (for
        comparison; the search starts there).
    evaluations : int
    what : str
    """

    growth: float
    time: float
    rate: float
    direction: int
    acceleration: float
    stops: tuple[tuple[float, float], ...]
    transit: float
    evaluations: int
    what: str


class _Search:
    """Sampled transition matrices of every move between nodes and of every dwell, and profile evaluation."""

    def __init__(self, model, direction: int, rate: float, spans, decay: float, acceleration: float,
                 nodes: int, sample: float, dwells) -> None:
        lo, hi = spans
        self.model, self.d, self.r, self.a = model, direction, rate, acceleration
        self.x = np.linspace(lo, hi, nodes + 1) if direction > 0 else np.linspace(hi, lo, nodes + 1)
        self.decay, self.sample, self.f = decay, sample, int(model.free_states)
        self.dwell_steps = sorted({int(round(t / sample)) for t in dwells})
        self._moves: dict[tuple[int, int], tuple[NDArray, NDArray]] = {}
        self._dwell: dict[int, NDArray] = {}
        self.evaluations = 0

    def _run(self, segments) -> tuple[NDArray, NDArray]:
        """Times and cumulative ``Phi`` (n, f, f) sampled along ``(L0, r0, a, T)`` segments."""
        times, mats, Phi, t = [], [], np.eye(self.f), 0.0
        for L0, r0, a, T in segments:
            system = segment_system(self.model, L0, r0, a)
            n = max(1, int(math.ceil(T / self.sample - 1e-9)))
            h = T / n
            for j in range(n):
                tr = transition_matrix(lambda s, j=j: system(j * h + s), h, min(h, 1e-3), norms=False)
                Phi = tr.matrix @ Phi
                t += h
                times.append(t)
                mats.append(Phi)
        return np.asarray(times), np.asarray(mats)

    def move(self, i: int, j: int) -> tuple[NDArray, NDArray]:
        """From a stop at node ``i`` to a stop at node ``j > i`` (at full rate from node ``i`` when ``a = 0``)."""
        key = (i, j)
        if key not in self._moves:
            if self.a == 0 and j > i + 1:
                t1, M1 = self.move(i, j - 1)
                t2, M2 = self.move(j - 1, j)
                self._moves[key] = (np.concatenate([t1, t1[-1] + t2]), np.concatenate([M1, M2 @ M1[-1]]))
            else:
                self._moves[key] = self._run(self._segments(i, j))
        return self._moves[key]

    def _segments(self, i: int, j: int):
        D, d, r, a = abs(self.x[j] - self.x[i]), self.d, self.r, self.a
        L0 = float(self.x[i])
        if a == 0:
            return [(L0, d * r, 0.0, D / r)]
        if D >= r * r / a:  # accelerate, cruise, decelerate
            t_a, cruise = r / a, (D - r * r / a) / r
            L1 = L0 + d * 0.5 * r * t_a
            L2 = L1 + d * r * cruise
            segs = [(L0, 0.0, d * a, t_a)] + ([(L1, d * r, 0.0, cruise)] if cruise > 0 else [])
            return segs + [(L2, d * r, -d * a, t_a)]
        v = math.sqrt(a * D)  # too short to reach the rate: a triangle
        return [(L0, 0.0, d * a, v / a), (L0 + d * 0.5 * D, d * v, -d * a, v / a)]

    def dwell(self, k: int) -> NDArray:
        """``expm(A(x_k, 0) n h)`` for ``n = 1 .. max dwell steps`` (n, f, f)."""
        if k not in self._dwell:
            A = np.asarray(self.model.A(float(self.x[k]), 0.0, 0.0), dtype=float)[:self.f, :self.f]
            E = expm(A * self.sample)
            out = np.empty((max(self.dwell_steps[-1], 1), self.f, self.f))
            P = np.eye(self.f)
            for n in range(out.shape[0]):
                P = E @ P
                out[n] = P
            self._dwell[k] = out
        return self._dwell[k]

    def evaluate(self, start: int, stops: dict[int, int]) -> tuple[float, float]:
        """``(max_t |Phi| e^{alpha t}, t)`` of the profile: dwell at each stop (``{node: steps}``), moves between."""
        self.evaluations += 1
        order = [start] + sorted(k for k in stops if k > start)
        Psi, t, best = np.eye(self.f), 0.0, (1.0, 0.0)
        for n, k in enumerate(order):
            steps = stops.get(k, 0)
            if steps:
                D = self.dwell(k)[:steps]
                best = self._peak(D @ Psi, t + self.sample * np.arange(1, steps + 1), best)
                Psi, t = D[-1] @ Psi, t + self.sample * steps
            if n + 1 < len(order):
                ts, M = self.move(k, order[n + 1])
                best = self._peak(M @ Psi, t + ts, best)
                Psi, t = M[-1] @ Psi, t + ts[-1]
        return best

    def _peak(self, stack: NDArray, times: NDArray, best: tuple[float, float]) -> tuple[float, float]:
        """The larger of ``best`` and ``max |Phi| e^{alpha t}`` over the stack. The Frobenius norm bounds the
        spectral one from above: the matrices are taken in decreasing order of that bound, a few at a time,
        and the search stops once the bound of the rest is below the best (the same maximum, fewer SVDs)."""
        e = np.exp(self.decay * times)
        upper = np.sqrt(np.einsum("kij,kij->k", stack, stack)) * e
        order = np.argsort(-upper)
        for i in range(0, order.size, 16):
            idx = order[i:i + 16]
            idx = idx[upper[idx] > best[0]]
            if idx.size == 0:
                break
            g = np.linalg.norm(stack[idx], 2, axis=(1, 2)) * e[idx]
            k = int(np.argmax(g))
            if g[k] > best[0]:
                best = (float(g[k]), float(times[idx[k]]))
        return best


def worst_profile(model, direction: str, rate: float, spans=None, decay: float = 0.0, acceleration: float = 0.0,
                  nodes: int = 8, dwells=DWELLS, starts: int = 3, sweeps: int = 3, sample: float = 5e-4) -> Profile:
    """The largest ``max_t |Phi(t, 0)| e^{alpha t}`` found over bang-bang profiles in the box (module docstring).

    Coordinate ascent: from each of the ``starts`` start nodes whose plain transit is worst
    (and from the far end, where only dwells remain), every node in turn takes the best of
    "pass through" and "stop with each dwell of ``dwells``" (the start node: each dwell), for
    at most ``sweeps`` sweeps or until a sweep gains less than 0.1 %.

    Examples
    --------
    >>> import aerostate
    >>> from functools import partial
    >>> m = aerostate.lpv(partial(aerostate.asapp, outboard_ea=0.33), 90.0, spans=(6.096, 6.858), modes=2, lags=1)
    >>> p = worst_profile(m, "extension", 5.0, decay=0.5, nodes=3, starts=1, sweeps=1)
    >>> p.growth >= p.transit
    True
    """
    where = "worst_profile"
    direction = direction_sign(direction, where)
    rate = real(rate, "rate", where, low=0.0, low_open=True, unit="m/s")
    acceleration = real(acceleration, "acceleration", where, low=0.0, unit="m/s^2")
    decay = check_spec(where, decay=decay)["decay"]
    nodes, starts, sweeps = (integer(v, k, where, low=1) for k, v in (("nodes", nodes), ("starts", starts),
                                                                       ("sweeps", sweeps)))
    sample = real(sample, "sample", where, low=0.0, low_open=True, high=0.01, unit="s")
    dwells = reals(dwells, "dwells", where, low=0.0, high=1.0, unit="s")
    S = _Search(model, direction, float(rate), span_range(model, spans), float(decay), float(acceleration), int(nodes),
                float(sample), dwells)
    N = int(nodes)
    with blas_threads(1):
        first = sorted(((S.evaluate(j, {N: 0}), j) for j in range(N)), key=lambda x: -x[0][0])
        # the best few starts, and a start at the far end (dwells only: the frozen wing there)
        found = [_ascend(S, j0, N, g0, sweeps) for g0, j0 in first[:starts]]
        found.append(_ascend(S, N, N, (1.0, 0.0), sweeps))
    (g, t), j0, stops = max(found, key=lambda x: x[0][0])
    x = S.x
    listed = tuple((float(x[k]), S.sample * n) for k, n in sorted(stops.items()) if k == j0 or n or acceleration)
    transit = first[[j for _, j in first].index(j0)][0][0] if j0 < N else 1.0
    what = (f"{'extension' if direction > 0 else 'retraction'} at {rate:.3g} m/s from {x[j0]:.4g} m, stops "
            + ", ".join(f"{L:.4g} m for {1e3 * d:.0f} ms" for L, d in listed))
    return Profile(g, t, float(rate), int(direction), float(acceleration), listed, transit, S.evaluations, what)


def _ascend(S: _Search, j0: int, N: int, g0, sweeps: int):
    """Coordinate ascent over the dwells (None: no stop) of the nodes ``j0 .. N``."""
    stops: dict[int, int] = {N: 0}
    best = g0
    options = [None] + S.dwell_steps
    for _ in range(sweeps):
        before = best[0]
        for k in range(j0, N + 1):
            for n in options:
                if n is None and k in (j0, N):
                    continue
                trial = dict(stops)
                if n is None:
                    trial.pop(k, None)
                else:
                    trial[k] = n
                if trial == stops:
                    continue
                g = S.evaluate(j0, trial)
                if g[0] > best[0]:
                    best, stops = g, trial
        if best[0] <= before * 1.001:
            break
    return best, j0, stops


def profile_limit(model, direction: str, spans=None, decay: float = 0.0, amplification: float = np.inf,
                  acceleration: float = 0.0, ramp_time: float | None = None, search_limit: float = 10.0,
                  tolerance: float = 0.25, scan: int = 4, *, spec: Spec | None = None, **search) -> Limit:
    """The smallest rate at which a searched profile (:func:`worst_profile`) breaks the specification.

    ``ramp_time`` (s) makes the acceleration bound grow with the rate, ``(pi / 2) r / ramp_time``
    (the half-sine ramp's peak), as the certificates of :func:`aerostate.rate_limits` assume;
    otherwise ``acceleration`` is fixed. The rates are visited by :func:`scan_limit`.
    """
    where = "profile_limit"
    direction = direction_sign(direction, where)
    spans, decay, amplification = truth_shortcuts(spec, where, spans, decay, amplification)
    if spec is not None:
        acceleration, ramp_time = from_spec(spec, where, acceleration=(acceleration, 0.0),
                                            ramp_time=(ramp_time, None)).values()
    s = check_spec(where, decay, amplification, search_limit, tolerance, scan)
    acceleration = real(acceleration, "acceleration", where, low=0.0, unit="m/s^2")
    if ramp_time is not None:
        ramp_time = real(ramp_time, "ramp_time", where, low=0.0, low_open=True, unit="s")

    def growth(r: float) -> float:
        a = acceleration if ramp_time is None else 0.5 * math.pi * r / ramp_time
        return worst_profile(model, "extension" if direction > 0 else "retraction", r, spans, s["decay"], a,
                             **search).growth

    return scan_limit(growth, s["amplification"], s["search_limit"], s["tolerance"], s["scan"])
