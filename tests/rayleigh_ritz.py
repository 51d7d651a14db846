"""Independent Rayleigh-Ritz model of a uniform cantilever extruded from a rigid sleeve.

This module is a *second discretisation* of the variable-domain Lagrangian of
docs/model.md section 3, written from the physics only. It imports nothing from
``aerostate`` (only numpy/scipy), so that ``test_rayleigh_ritz.py`` can compare the
library's finite-element model against an independent method.

Physics
-------
A uniform beam (bending ``h(X, t)`` positive down, torsion ``alpha(X, t)`` about the
elastic axis) is clamped in a rigid sleeve at ``X = 0`` and extruded at constant
speed ``v``: every material particle moves spanwise at ``v`` (``v > 0`` extension), and
the free length is ``L(t) = L0 + v t``. Section data per unit span: ``m``, ``S = m e``,
``I_a`` (about the elastic axis), ``EI``, ``GJ``. With the material (Lagrangian) rates
``u = h_t + v h_X`` and ``w = alpha_t + v alpha_X``

    T = int_0^L (1/2 m u^2 + S u w + 1/2 I_a w^2) dX,
    U = int_0^L (1/2 EI h_XX^2 + 1/2 GJ alpha_X^2) dX.

(At constant rate no material accelerates spanwise, so there is no axial force.)

Assumed modes in the moving coordinate ``xi = X / L(t)`` in [0, 1]
-------------------------------------------------------------------
    h = sum_k phi_k(xi) a_k(t),   alpha = sum_k psi_k(xi) b_k(t),   c = [a; b].

Basis (well conditioned, clamped conditions built in): with ``P*_n(xi) = P_n(2 xi - 1)``
the shifted Legendre polynomials,

    phi_k'' = P*_{k-1},  phi_k(0) = phi_k'(0) = 0      (degree k + 1),
    psi_k'  = P*_{k-1},  psi_k(0) = 0                   (degree k),

so that ``int phi_i'' phi_j'' = int psi_i' psi_j' = delta_ij / (2 i - 1)``: the stiffness
matrices are diagonal. (' is d/dxi.)

Kinematics. At fixed X, ``d xi/dt = -X Ldot / L^2 = -xi v / L``, so

    h_t|_X = phi a_dot - (xi v / L) phi' a,      h_X = phi' a / L,
    u = h_t + v h_X = phi a_dot + (v / L)(1 - xi) phi' a,

and likewise ``w = psi b_dot + (v / L)(1 - xi) psi' b``. In row-vector form
``u = N_h c_dot + (v/L) G_h c``, ``w = N_a c_dot + (v/L) G_a c`` with
``N_h = [phi, 0]``, ``N_a = [0, psi]``, ``G_h = (1 - xi)[phi', 0]``, ``G_a = (1 - xi)[0, psi']``.

Energies. Write ``<F, G> = int_0^1 (m F_h' G_h + S (F_h' G_a + F_a' G_h) + I_a F_a' G_a) dxi``
(``dX = L dxi``). Then ``T = 1/2 c_dot' M c_dot + c_dot' H c + 1/2 c' R c`` with

    M = L <N, N> = L M0,
    H = L (v/L) <N, G> = v H0            (independent of L),
    R = L (v/L)^2 <G, G> = (v^2 / L) R0,

and ``U = 1/2 c' K c`` with ``K = Kb0 / L^3 + Kt0 / L``,
``Kb0 = EI int phi'' phi''`` (block a-a), ``Kt0 = GJ int psi' psi'`` (block b-b).

Lagrange's equations. ``d/dt (dT/dc_dot) - dT/dc + dU/dc = 0`` with
``dT/dc_dot = M c_dot + H c`` and ``dT/dc = H' c_dot + R c`` give

    M c_ddot + (Mdot + H - H') c_dot + (K + Hdot - R) c = 0.

At constant rate ``Mdot = v M0``, ``Hdot = 0`` (``H = v H0`` with constant ``v``), so

    L M0 c_ddot + v (M0 + H0 - H0') c_dot + (Kb0 / L^3 + Kt0 / L - (v^2 / L) R0) c = 0.

The damping ``v M0 = (v/L) M`` is exactly proportional to the mass, so to first order in
``v`` every frozen-time eigenvalue has real part ``-v / (2 L)`` (``H0 - H0'`` is skew:
gyroscopic, no first-order real part).

Energy balance (docs/model.md section 3, check 2) of the continuous problem:
``dE/dt = -1/2 v [EI h_XX(0)^2 + (GJ - I_a v^2) alpha_X(0)^2]``, with
``h_XX(0) = phi''(0) a / L^2`` and ``alpha_X(0) = psi'(0) b / L`` here.

All integrals use Gauss-Legendre quadrature on [0, 1] with enough points to be exact
for the polynomial degrees that occur (at most ``2 K + 3``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.polynomial import Legendre
from scipy.integrate import solve_ivp

__all__ = ["RitzBeam", "RitzSolution"]


def _gauss01(n: int) -> tuple[np.ndarray, np.ndarray]:
    x, w = np.polynomial.legendre.leggauss(n)
    return 0.5 * (x + 1.0), 0.5 * w


@dataclass(frozen=True)
class RitzSolution:
    """Time history of the Rayleigh-Ritz model.

    Attributes
    ----------
    t : (nt,) times (s); span : (nt,) ``L(t)``;
    c, c_dot : (2K, nt) generalised coordinates and their (fixed-xi) rates;
    tip_plunge, tip_twist : (nt,) ``h(L, t)``, ``alpha(L, t)``;
    energy : (nt,) ``T + U``; flux : (nt,) sleeve energy flux (W), continuous formula
    evaluated with the Ritz field; success : bool.
    """

    t: np.ndarray
    span: np.ndarray
    c: np.ndarray
    c_dot: np.ndarray
    tip_plunge: np.ndarray
    tip_twist: np.ndarray
    energy: np.ndarray
    flux: np.ndarray
    success: bool
    nfev: int

    def flux_integral(self) -> np.ndarray:
        """Cumulative trapezoidal integral of the flux."""
        dt = np.diff(self.t)
        return np.concatenate([[0.0], np.cumsum(0.5 * dt * (self.flux[1:] + self.flux[:-1]))])


@dataclass
class RitzBeam:
    """Uniform extruded cantilever, ``K`` bending and ``K`` torsion assumed modes in ``xi = X/L``.

    Parameters
    ----------
    m, S, I_a, EI, GJ : float
        Mass per span, static moment ``m e`` (CG aft of EA positive), pitch inertia about
        the elastic axis, bending and torsion rigidities.
    K : int
        Number of bending and of torsion functions (``2 K`` coordinates).
    quad : int or None
        Gauss points on [0, 1] (default ``K + 6``: exact for the degrees that occur).
    """

    m: float
    S: float
    I_a: float
    EI: float
    GJ: float
    K: int = 8
    quad: int | None = None
    _data: dict = field(init=False, repr=False)

    def __post_init__(self) -> None:
        K = int(self.K)
        if K < 1:
            raise ValueError("K must be >= 1")
        if self.I_a <= self.S**2 / self.m:
            raise ValueError("I_a must exceed S^2/m (positive definite section mass)")
        nq = self.quad or (K + 6)
        xi, wq = _gauss01(nq)
        # basis polynomials on the domain [0, 1]
        P = [Legendre.basis(k, domain=[0.0, 1.0]) for k in range(K)]
        phi = [p.integ(2, lbnd=0.0) for p in P]
        psi = [p.integ(1, lbnd=0.0) for p in P]
        ev = lambda polys, x: np.array([p(x) for p in polys])  # noqa: E731  (K, npts)
        dv = lambda polys, x, d: np.array([p.deriv(d)(x) for p in polys])  # noqa: E731
        F, F1, F2 = ev(phi, xi), dv(phi, xi, 1), dv(phi, xi, 2)
        Y, Y1 = ev(psi, xi), dv(psi, xi, 1)
        z = np.zeros_like(F)
        one_m = (1.0 - xi)[None, :]
        # rows over the 2K coordinates at the quadrature points: (2K, nq)
        Nh, Na = np.vstack([F, z]), np.vstack([z, Y])
        Gh, Ga = np.vstack([one_m * F1, z]), np.vstack([z, one_m * Y1])

        def form(A_h, A_a, B_h, B_a):
            W = wq[None, :]
            return ((self.m * A_h * W) @ B_h.T + (self.S * A_h * W) @ B_a.T + (self.S * A_a * W) @ B_h.T
                    + (self.I_a * A_a * W) @ B_a.T)

        M0 = form(Nh, Na, Nh, Na)
        H0 = form(Nh, Na, Gh, Ga)
        R0 = form(Gh, Ga, Gh, Ga)
        n = 2 * K
        Kb0 = np.zeros((n, n))
        Kt0 = np.zeros((n, n))
        Kb0[:K, :K] = self.EI * (F2 * wq) @ F2.T
        Kt0[K:, K:] = self.GJ * (Y1 * wq) @ Y1.T
        self._data = dict(
            M0=0.5 * (M0 + M0.T), H0=H0, R0=0.5 * (R0 + R0.T), Kb0=Kb0, Kt0=Kt0,
            M0inv=np.linalg.inv(0.5 * (M0 + M0.T)),
            tip_h=np.concatenate([[p(1.0) for p in phi], np.zeros(K)]),
            tip_a=np.concatenate([np.zeros(K), [p(1.0) for p in psi]]),
            root_hxx=np.concatenate([[p.deriv(2)(0.0) for p in phi], np.zeros(K)]),  # times 1/L^2
            root_ax=np.concatenate([np.zeros(K), [p.deriv(1)(0.0) for p in psi]]),   # times 1/L
            phi=phi, psi=psi,
        )

    # ------------------------------------------------------------------ matrices
    @property
    def size(self) -> int:
        return 2 * int(self.K)

    def matrices(self, L: float, v: float) -> dict[str, np.ndarray]:
        """Frozen-time ``M``, ``C = Mdot + H - H'``, ``K_eff = K + Hdot - R`` (constant rate) and
        the kinetic-energy matrices ``H``, ``R`` and the elastic ``K`` at span ``L``, rate ``v``."""
        d = self._data
        M = L * d["M0"]
        H = v * d["H0"]
        R = (v * v / L) * d["R0"]
        Kel = d["Kb0"] / L**3 + d["Kt0"] / L
        C = v * d["M0"] + H - H.T
        return {"M": M, "C": C, "K_eff": Kel - R, "H": H, "R": R, "K": Kel}

    def system(self, L: float, v: float) -> np.ndarray:
        """Frozen-time first-order matrix ``A`` of ``d/dt [c; c_dot] = A [c; c_dot]``."""
        d = self._data
        n = self.size
        Minv = d["M0inv"] / L
        C = v * (d["M0"] + d["H0"] - d["H0"].T)
        Keff = d["Kb0"] / L**3 + d["Kt0"] / L - (v * v / L) * d["R0"]
        A = np.zeros((2 * n, 2 * n))
        A[:n, n:] = np.eye(n)
        A[n:, :n] = -Minv @ Keff
        A[n:, n:] = -Minv @ C
        return A

    def eigenvalues(self, L: float, v: float, count: int | None = None) -> np.ndarray:
        """Frozen-time eigenvalues with positive imaginary part, sorted by frequency."""
        lam = np.linalg.eigvals(self.system(L, v))
        lam = lam[lam.imag > 0]
        lam = lam[np.argsort(lam.imag)]
        return lam if count is None else lam[:count]

    # ------------------------------------------------------------------ fields
    def project(self, h0, alpha0) -> np.ndarray:
        """Coordinates ``c`` of the fields ``h0(xi)``, ``alpha0(xi)`` (L2 projection, exact in the span)."""
        K = int(self.K)
        xi, wq = _gauss01(int(self.K) + 12)
        F = np.array([p(xi) for p in self._data["phi"]])
        Y = np.array([p(xi) for p in self._data["psi"]])
        a = np.linalg.solve((F * wq) @ F.T, (F * wq) @ np.asarray(h0(xi), dtype=float))
        b = np.linalg.solve((Y * wq) @ Y.T, (Y * wq) @ np.asarray(alpha0(xi), dtype=float))
        out = np.concatenate([a, b])
        assert out.size == 2 * K
        return out

    def fields(self, c: np.ndarray, xi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``h(xi)``, ``alpha(xi)`` for coordinates ``c`` (``c`` may be (2K,) or (2K, nt))."""
        K = int(self.K)
        xi = np.asarray(xi, dtype=float)
        F = np.array([p(xi) for p in self._data["phi"]])
        Y = np.array([p(xi) for p in self._data["psi"]])
        return F.T @ c[:K], Y.T @ c[K:]

    def tip(self, c: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Tip plunge ``sum phi_k(1) a_k`` and tip twist ``sum psi_k(1) b_k``."""
        return self._data["tip_h"] @ c, self._data["tip_a"] @ c

    def energy(self, c: np.ndarray, c_dot: np.ndarray, L, v: float) -> np.ndarray:
        """``E = T + U`` (material rates), ``c``, ``c_dot`` (2K,) or (2K, nt), ``L`` scalar or (nt,)."""
        d = self._data
        L = np.asarray(L, dtype=float)
        q = lambda x, A, y: np.einsum("i...,ij,j...->...", x, A, y)  # noqa: E731
        T = 0.5 * L * q(c_dot, d["M0"], c_dot) + v * q(c_dot, d["H0"], c) + 0.5 * (v * v / L) * q(c, d["R0"], c)
        U = 0.5 * (q(c, d["Kb0"], c) / L**3 + q(c, d["Kt0"], c) / L)
        return T + U

    def sleeve_flux(self, c: np.ndarray, L, v: float) -> np.ndarray:
        """``-1/2 v [EI h_XX(0)^2 + (GJ - I_a v^2) alpha_X(0)^2]`` for the Ritz field (W)."""
        d = self._data
        L = np.asarray(L, dtype=float)
        hxx = d["root_hxx"] @ c / L**2
        ax = d["root_ax"] @ c / L
        return -0.5 * v * (self.EI * hxx**2 + (self.GJ - self.I_a * v * v) * ax**2)

    # ------------------------------------------------------------------ time integration
    def simulate(self, L0: float, v: float, duration: float, c0: np.ndarray, c_dot0: np.ndarray | None = None,
                 t_eval: np.ndarray | None = None, rtol: float = 1e-10, atol: float = 1e-13) -> RitzSolution:
        """Integrate the constant-rate ramp ``L(t) = L0 + v t`` for ``0 <= t <= duration`` (DOP853)."""
        d = self._data
        n = self.size
        M0inv, Kb0, Kt0, R0 = d["M0inv"], d["Kb0"], d["Kt0"], d["R0"]
        Cv = v * (d["M0"] + d["H0"] - d["H0"].T)
        # pre-multiplied by M0^-1: c_ddot = -(1/L) M0^-1 [C c_dot + K_eff(L) c]
        Ab, At, Ar, Ac = M0inv @ Kb0, M0inv @ Kt0, M0inv @ R0, M0inv @ Cv
        if L0 + v * duration <= 0:
            raise ValueError("the span must stay positive")

        def rhs(t, y):
            L = L0 + v * t
            c, cd = y[:n], y[n:]
            acc = -(Ab @ c / L**3 + At @ c / L - (v * v / L) * (Ar @ c) + Ac @ cd) / L
            return np.concatenate([cd, acc])

        c0 = np.asarray(c0, dtype=float)
        cd0 = np.zeros(n) if c_dot0 is None else np.asarray(c_dot0, dtype=float)
        sol = solve_ivp(rhs, (0.0, duration), np.concatenate([c0, cd0]), method="DOP853", rtol=rtol, atol=atol,
                        t_eval=t_eval)
        c, cd = sol.y[:n], sol.y[n:]
        span = L0 + v * sol.t
        tip_h, tip_a = self.tip(c)
        return RitzSolution(t=sol.t, span=span, c=c, c_dot=cd, tip_plunge=tip_h, tip_twist=tip_a,
                            energy=self.energy(c, cd, span, v), flux=self.sleeve_flux(c, span, v),
                            success=bool(sol.success), nfev=int(sol.nfev))
