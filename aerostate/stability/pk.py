"""p-k flutter solver with mode tracking (docs/model.md section 5).

Rodden-Hassig split: at airspeed ``V`` and the current angular frequency ``omega`` of a
tracked mode, the circulatory aerodynamic force ``rho V sum_g C(k_g) (p D_g + V K_g)``
is evaluated for harmonic motion, ``Q_h = rho V sum_g C(k_g) (i omega D_g + V K_g)``;
its real part acts as stiffness and its imaginary part divided by ``omega`` as
damping. The apparent-mass and apparent-damping (non-circulatory) terms are
polynomial in ``p`` and are kept exactly. The quadratic eigenproblem

    [(M + rho M_nc) p^2 + (C + rho V B_nc - Im(Q_h)/omega) p + (K - Re(Q_h))] q = 0

is solved as a first-order eigenproblem and ``omega <- Im(p)`` is iterated per mode
until it converges (secant steps, batched over modes, Rayleigh-quotient refinement of the
previous eigenpair). Modes are tracked from low speed upward by
:func:`aerostate.stability.tracking.track_flutter`.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..aero.theodorsen import theodorsen
from ..checks import density as check_density
from ..model import AeroelasticModel
from .result import DEFAULT_MAX_SPEED, FlutterResult, PKOptions
from .tracking import modal_assurance, track_flutter

__all__ = ["DEFAULT_MAX_SPEED", "FlutterResult", "PKOptions", "modal_assurance", "pk_flutter"]


class _PK:
    """Pre-multiplied matrices of one model at one density, and the per-speed solve."""

    def __init__(self, model: AeroelasticModel, density: float, options: PKOptions) -> None:
        self.opt = options
        self.rho = density
        self.n = n = model.size
        aero = model.aero
        Meff = model.mass + density * aero.noncirc_mass
        Mi = np.linalg.inv(Meff)
        self.MiK = Mi @ model.stiffness
        self.MiC = Mi @ model.damping
        self.MiB = Mi @ aero.noncirc_damping
        self.MiD = np.einsum("ij,gjk->gik", Mi, aero.circ_damping)
        self.MiKg = np.einsum("ij,gjk->gik", Mi, aero.circ_stiffness)
        # Eulerian morphing-rate terms of the downwash (zero at rate 0)
        self.rate = float(model.rate)
        self.MiDE = self.rate * np.einsum("ij,gjk->gik", Mi, aero.rate_circ)
        self.MiBE = self.rate * (Mi @ aero.rate_noncirc)
        self.semichords = aero.semichords
        self.bmax = float(np.max(aero.semichords))
        self.eye = np.eye(n)
        self.eig_calls = 0
        self.iterations = 0

    def omega_floor(self, V: float) -> float:
        return self.opt.min_reduced_frequency * V / self.bmax

    def state_matrices(self, V: float, omega: NDArray) -> NDArray:
        """First-order system matrices (m, 2n, 2n) at speed V for the frequencies omega (m,)."""
        n, rho = self.n, self.rho
        C = theodorsen(omega[:, None] * self.semichords[None, :] / V)  # (m, G)
        Dc = np.einsum("mg,gij->mij", C, self.MiD)
        Kc = np.einsum("mg,gij->mij", C, self.MiKg)
        if self.rate:
            Kc = Kc + np.einsum("mg,gij->mij", C, self.MiDE) / V
        w = omega[:, None, None]
        stiff = self.MiK - rho * V * (V * Kc.real - w * Dc.imag)
        if self.rate:
            stiff = stiff + rho * V * self.MiBE
        damp = self.MiC + rho * V * self.MiB - rho * V * (Dc.real + (V / w) * Kc.imag)
        A = np.zeros((omega.size, 2 * n, 2 * n))
        A[:, :n, n:] = self.eye
        A[:, n:, :n] = -stiff
        A[:, n:, n:] = -damp
        return A

    def solve(self, V: float, omega: NDArray, ref: NDArray,
              tol: float | None = None) -> tuple[NDArray, NDArray, NDArray, NDArray]:
        """Converge the frequency of each mode at speed V.

        Parameters
        ----------
        omega : (m,) starting frequencies; ref : (n, m) reference eigenvectors.

        Returns
        -------
        p (m,), vectors (n, m), mac (m,), converged (m,)
        """
        m = omega.size
        floor = self.omega_floor(V)
        w = np.maximum(np.asarray(omega, dtype=float), floor)
        p = np.full(m, np.nan + 0j)
        vec = np.zeros((self.n, m), dtype=complex)
        mac = np.zeros(m)
        conv = np.zeros(m, dtype=bool)
        active = np.arange(m)
        w_prev = np.full(m, np.nan)
        f_prev = np.full(m, np.nan)
        tol = self.opt.tolerance if tol is None else tol
        X = np.zeros((2 * self.n, m), dtype=complex)  # full state eigenvectors
        for it in range(self.opt.max_iterations):
            if active.size == 0:
                break
            A = self.state_matrices(V, w[active])
            self.iterations += active.size
            rows = np.arange(active.size)
            pa = np.empty(active.size, dtype=complex)
            xa = np.empty((2 * self.n, active.size), dtype=complex)
            need = np.ones(active.size, dtype=bool)
            if it > 0:  # Rayleigh-quotient iteration from the previous eigenpair (the matrix moved little)
                pr, xr, good = _rqi(A, p[active], X[:, active])
                pa[good], xa[:, good] = pr[good], xr[:, good]
                need = ~good
            if need.any():  # full eigen-decomposition and MAC selection
                sel = rows[need]
                lam, vv = np.linalg.eig(A[sel])
                self.eig_calls += 1
                q = vv[:, : self.n, :]
                r = ref[:, active[sel]]
                num = np.abs(np.einsum("ia,aik->ak", r.conj(), q)) ** 2
                den = (np.einsum("ia,ia->a", r.conj(), r).real[:, None]
                       * np.einsum("aik,aik->ak", q.conj(), q).real)
                score = num / den
                score[lam.imag < -1e-9 * np.abs(lam)] = -1.0  # upper half-plane roots only
                best = np.argmax(score, axis=1)
                k = np.arange(sel.size)
                pa[sel] = lam[k, best]
                xa[:, sel] = vv[k, :, best].T
            qa = xa[: self.n]
            r = ref[:, active]
            score_a = (np.abs(np.einsum("ia,ia->a", r.conj(), qa)) ** 2
                       / (np.einsum("ia,ia->a", r.conj(), r).real * np.einsum("ia,ia->a", qa.conj(), qa).real))
            X[:, active] = xa
            g = np.maximum(np.abs(pa.imag), floor)  # fixed-point map omega -> Im p(omega)
            done = np.abs(g - w[active]) <= tol * g
            p[active] = pa
            vec[:, active] = qa
            mac[active] = score_a
            # secant step on f(omega) = Im p(omega) - omega (plain fixed point on the first pass)
            f = g - w[active]
            w_next = g.copy()
            have = np.isfinite(f_prev[active])
            denom = f - f_prev[active]
            use = have & (np.abs(denom) > 1e-14 * g) & ~done
            sec = w[active] - f * (w[active] - w_prev[active]) / np.where(use, denom, 1.0)
            use &= (sec > 0) & (np.abs(sec - g) <= 0.5 * g)
            w_next[use] = sec[use]
            w_prev[active], f_prev[active] = w[active], f
            w[active] = np.maximum(w_next, floor)
            conv[active[done]] = True
            active = active[~done]
        return p, vec, mac, conv


class _TabulatedPK(_PK):
    """p-k on tabulated ``Q(k)`` (doublet lattice or imported, docs/dlm.md section 5).

    ``[M p^2 + (C - q_dyn Im Q(k) / omega) p + (K - q_dyn Re Q(k))] q = 0``, ``q_dyn = rho V^2/2``,
    ``k = omega b_ref / V``: the table holds all of the aerodynamics (apparent mass included).
    At a non-zero morphing rate strip theory's Eulerian rate terms are added as a stated
    correction (docs/dlm.md section 7).
    """

    def __init__(self, model: AeroelasticModel, density: float, options: PKOptions) -> None:
        super().__init__(model, density, options)
        gaf = model.gaf
        Mi = np.linalg.inv(model.mass)
        self.Mi = Mi
        self.MiK = Mi @ model.stiffness
        self.MiC = Mi @ model.damping
        self.gaf = gaf
        self.bmax = float(gaf.reference_semichord)
        aero = model.aero
        self.MiDE = self.rate * np.einsum("ij,gjk->gik", Mi, aero.rate_circ)
        self.MiBE = self.rate * (Mi @ aero.rate_noncirc)

    def state_matrices(self, V: float, omega: NDArray) -> NDArray:
        n, rho = self.n, self.rho
        qd = 0.5 * rho * V * V
        MiQ = self.Mi @ self.gaf.at(omega * self.bmax / V)          # (m, n, n)
        w = omega[:, None, None]
        stiff = self.MiK - qd * MiQ.real
        damp = self.MiC - qd * MiQ.imag / w
        if self.rate:   # strip theory's moving-mesh downwash, a correction (docs/dlm.md section 7)
            C = theodorsen(omega[:, None] * self.semichords[None, :] / V)
            KE = np.einsum("mg,gij->mij", C, self.MiDE)
            stiff = stiff - rho * V * KE.real + rho * V * self.MiBE
            damp = damp - rho * V * KE.imag / w
        A = np.zeros((omega.size, 2 * n, 2 * n))
        A[:, :n, n:] = self.eye
        A[:, n:, :n] = -stiff
        A[:, n:, n:] = -damp
        return A


def _rqi(A: NDArray, shift: NDArray, x: NDArray, steps: int = 2) -> tuple[NDArray, NDArray, NDArray]:
    """Batched Rayleigh-quotient iteration: refine eigenpairs of A (a, N, N) near (shift, x).

    Returns eigenvalues, unit eigenvectors (N, a) and a mask of pairs whose residual
    ``|A x - p x|`` fell below 1e-10 of ``|A|`` (the others need a full eigen-solve).
    """
    N = A.shape[1]
    eye = np.eye(N)
    lam = shift.copy()
    v = (x / np.linalg.norm(x, axis=0)).T[..., None]  # (a, N, 1)
    try:
        for _ in range(steps):
            y = np.linalg.solve(A - lam[:, None, None] * eye, v)
            v = y / np.linalg.norm(y, axis=1, keepdims=True)
            Av = A @ v
            lam = np.einsum("ai,ai->a", v[..., 0].conj(), Av[..., 0])
    except np.linalg.LinAlgError:
        return shift, x, np.zeros(shift.size, dtype=bool)
    res = np.linalg.norm(Av[..., 0] - lam[:, None] * v[..., 0], axis=1)
    scale = np.linalg.norm(A, axis=(1, 2))
    good = np.isfinite(res) & (res <= 1e-10 * scale) & (lam.imag >= -1e-9 * np.abs(lam))
    return lam, v[..., 0].T, good


def pk_flutter(model: AeroelasticModel, density: float, max_speed: float | None = None,
               tracked_modes: int | None = None, options: PKOptions | None = None,
               continue_past: float = 0.0, start_speed: float | None = None,
               flutter_mode: int | None = None, solver: Any = None, method: str = "pk") -> FlutterResult:
    """p-k flutter search from low speed upward (see module docstring).

    Parameters
    ----------
    model : AeroelasticModel
    density : float
        Air density (kg/m^3).
    max_speed : float, optional
        Highest speed searched (m/s); default 340 m/s (beyond it incompressible strip
        theory does not apply).
    tracked_modes : int, optional
        Number of lowest modes tracked (default: all modes of a reduced model, 8 of a
        full-order one).
    options : PKOptions, optional
    continue_past : float
        After the flutter point, keep tracking up to ``(1 + continue_past)`` times the
        flutter speed (for V-g plots).
    start_speed : float, optional
        First speed; default ``min(omega_1 b / 5, 0.05 max_speed)`` (reduced frequency 5 on the lowest mode).
    flutter_mode : int, optional
        Only a damping crossing of this mode (index of the in-vacuo mode it starts from)
        counts as flutter; other modes' instabilities are still listed in
        ``unstable_ranges``. Used by morphing-rate sweeps to follow the mode that
        flutters at rate 0 (docs/model.md section 5): under retraction the frozen-time
        model has low-speed instabilities that are not the flutter point.
    solver : object, optional
        Root solver used by the tracker (default the p-k frequency iteration); the
        state-space method passes one that takes eigenvalues of the frozen-time ``A``.
    method : str
        Label stored in the result.
    """
    opt = options or PKOptions()
    density = check_density(density, "density", "flutter")
    if solver is None:
        solver = _PK(model, density, opt) if model.gaf is None else _TabulatedPK(model, density, opt)
    return track_flutter(model, density, solver, max_speed=max_speed, tracked_modes=tracked_modes, options=opt,
                         continue_past=continue_past, start_speed=start_speed, flutter_mode=flutter_mode,
                         method=method)
