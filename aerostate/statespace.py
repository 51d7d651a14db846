"""Frozen-time LTI state-space models with named signals (MODEL.md section 6).

``statespace(wing, speed, ...)`` returns a plain ``control.StateSpace``:

- **states** ``q1..qn`` (modal coordinates of a fixed Ritz basis), ``qdot1..qdotn``, then
  the aerodynamic states (Roger: ``lag{j}_q{i}``, one vector of ``n`` per lag root and chord
  group; minimum-state: ``aero{j}``), then the gust states ``gust_lag{j}``;
- **inputs** ``gust`` (vertical gust velocity, m/s, positive up, uniform over span and
  chord) and ``torque`` (N m: a torque actuator across the spring joint between the
  first and second section, +torque on the outboard side; for a one-section wing applied
  at the first node outboard of the clamped root, reacted by the clamp);
- **outputs** ``tip_plunge`` (m, down), ``tip_twist`` (rad, nose up), ``joint_twist`` (rad,
  outboard minus inboard across the joint; jointed wings only), ``root_bending_moment``
  (``EI h_XX(0)``, N m), ``root_shear`` (``-EI h_XXX(0)``, N), ``root_torque``
  (``GJ alpha_X(0)``, N m): loads by the mode-displacement method from the root element.

Aerodynamics: exact non-circulatory terms; the circulatory forces through a rational
approximation of Theodorsen's function (Roger) or Karpel's minimum-state fit, driven by
the full downwash, its ``qdot`` part and the moving-mesh ``E q`` part, so the morphing
rate enters ``A`` linearly through ``E`` and through the structural ``C`` and ``K``
(quadratically there). Gust: the gust velocity acts as a chordwise-uniform upwash
(equivalent to a plunge velocity) through the same fitted ``C(k)``, with its own lag
states; gust penetration (Kussner/Sears) and the gust's non-circulatory force are not
modelled, which is exact for gust wavelengths long against the chord.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg
from numpy.typing import NDArray

from .aero.rfa import (DEFAULT_K_MAX, DEFAULT_LAGS, DEFAULT_MS_STATES, TheodorsenFit, fit_minimum_state_gaf,
                       fit_theodorsen)
from .errors import InvalidParameterError
from .model import DEFAULT_MODES, AeroelasticModel, _check_rate
from .modes import Modes, modal_analysis
from .morphing import rate_matrices, root_strain_rows, to_nodal
from .structure import DOF_PER_NODE, GAUSS_W, GAUSS_XI, StructuralMatrices, assemble_vector, shape_functions
from .wing import Wing

__all__ = ["ModalBasis", "modal_basis", "model_on_basis", "statespace", "system_matrices", "SystemMatrices",
           "rate_polynomial"]


@dataclass(frozen=True)
class ModalBasis:
    """A fixed Ritz basis: in-vacuo modes of a reference wing, in shape coordinates.

    Reuse it for every span and rate of a family so a state keeps one meaning
    (``vectors`` act on the coordinates of ``rate_matrices(wing, slope_reference)``).
    """

    vectors: NDArray[np.float64]
    slope_reference: float | None
    frequencies: NDArray[np.float64]
    labels: tuple[str, ...]
    reference_span: float

    @property
    def size(self) -> int:
        return int(self.vectors.shape[1])


def modal_basis(wing: Wing, modes: int = DEFAULT_MODES, family=None, spans=None,
                per_span: int | None = None, matrices=None) -> ModalBasis:
    """A fixed Ritz basis of in-vacuo modes, in shape coordinates if the wing morphs.

    Parameters
    ----------
    wing : Wing
        The reference wing (its telescoping length sets the slope reference).
    modes : int
        Number of basis vectors.
    family : callable, optional
        ``span -> Wing``; with ``spans``, the basis is built from the lowest ``per_span``
        modes at each of those spans, mass-orthonormalised at the reference wing and
        truncated by SVD to ``modes`` vectors, then re-diagonalised on the reference wing.
        One such basis serves the whole span range: the modes of a single span do not
        (the stretched inboard section and the fixed outboard one cannot both keep their
        shape, and the short spring element turns any slope mismatch into a stiff kink:
        measured on ASAPP, modes of 6.858 m used at 6.111 m put the first frequency at
        73 rad/s instead of 48). Default ``per_span = ceil(modes / 2)``.

    Examples
    --------
    >>> import aerostate
    >>> from functools import partial
    >>> fam = partial(aerostate.asapp, outboard_ea=0.33, spring_gj=0.1)
    >>> b = modal_basis(fam(6.858), modes=8, family=fam, spans=(6.111, 6.858, 7.605))
    >>> b.size, round(b.slope_reference, 3)
    (8, 5.029)
    """
    ref = wing.sections[0].length if wing.morphing else None
    rm = matrices if matrices is not None else rate_matrices(wing, slope_reference=ref)
    n_dof = rm.mass.shape[0]
    modes = int(modes)
    if not 1 <= modes <= n_dof:
        raise InvalidParameterError("modes", modes, f"it must lie in [1, {n_dof}]", "modal_basis")
    if family is None or spans is None:
        st = StructuralMatrices(rm.mesh, rm.mass, rm.stiffness, rm.bending_stiffness, rm.torsion_stiffness)
        m = modal_analysis(st, modes)
        return ModalBasis(m.shapes, ref, m.frequencies, m.labels, wing.span)
    per = int(per_span or -(-modes // 2))
    vecs = []
    for L in spans:
        other = rate_matrices(family(float(L)), slope_reference=ref)
        if other.mass.shape[0] != n_dof:
            raise InvalidParameterError("family", L, "every span must have the same element counts", "modal_basis")
        _, phi = scipy.linalg.eigh(other.stiffness, other.mass, subset_by_index=[0, per - 1])
        vecs.append(phi)
    V = np.hstack(vecs)
    chol = np.linalg.cholesky(rm.mass)
    U, S, _ = np.linalg.svd(chol.T @ V, full_matrices=False)
    keep = min(modes, U.shape[1])
    B = np.linalg.solve(chol.T, U[:, :keep])
    w2, Z = scipy.linalg.eigh(B.T @ rm.stiffness @ B, B.T @ rm.mass @ B)
    B = B @ Z
    labels = tuple(f"basis {i + 1}" for i in range(keep))
    return ModalBasis(B, ref, np.sqrt(np.maximum(w2, 0.0)), labels, wing.span)


def model_on_basis(wing: Wing, basis: ModalBasis, rate: float = 0.0, acceleration: float = 0.0,
                   matrices=None) -> AeroelasticModel:
    """The frozen-time model of ``wing`` projected on a fixed basis (possibly from another span).

    ``matrices`` may pass the wing's ``rate_matrices`` (in the basis' coordinates) if already assembled.
    """
    _check_rate(wing, rate, acceleration)
    rm = matrices if matrices is not None else rate_matrices(
        wing, slope_reference=basis.slope_reference if wing.morphing else None)
    if rm.mass.shape[0] != basis.vectors.shape[0]:
        raise InvalidParameterError("basis", basis.vectors.shape, f"the basis must act on {rm.mass.shape[0]} DOF "
                                    "(same element counts as the wing)", "model_on_basis")
    red = rm.project(basis.vectors)
    vac = Modes(frequencies=basis.frequencies, shapes=basis.vectors, labels=basis.labels,
                bending_fraction=np.full(basis.size, np.nan), mesh=rm.mesh)
    return AeroelasticModel(wing=wing, mass=red.mass, damping=red.damping(rate),
                            stiffness=red.stiffness_at(rate, acceleration), aero=red.aero, basis=basis.vectors,
                            vacuum=vac, rate_matrices=red, rate=float(rate), acceleration=float(acceleration))


@dataclass(frozen=True)
class SystemMatrices:
    """First-order matrices and signal names of a frozen-time aeroelastic system."""

    A: NDArray[np.float64]
    B: NDArray[np.float64]
    C: NDArray[np.float64]
    D: NDArray[np.float64]
    states: tuple[str, ...]
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    n_modes: int
    aero_states: int


def _load_vectors(model: AeroelasticModel) -> dict[str, NDArray]:
    """Gust force shape (per unit upwash, per chord group), torque input and output rows, model coords."""
    m = model.rate_matrices.mesh
    d = to_nodal(m, model.rate_matrices.slope_reference)
    phi = np.diag(d) if model.basis is None else d[:, None] * model.basis  # nodal DOF = phi @ q
    N = shape_functions(GAUSS_XI, m.length)
    b, a = m.semichord, m.theodorsen_a
    c_h, c_a = -2 * np.pi * b, 2 * np.pi * b**2 * (a + 0.5)
    # gust: a chordwise-uniform upwash w_g enters the downwash like hdot, so its force per unit
    # upwash is int N_w' c dX (c the circulatory lift/moment distribution), per chord group
    wq = np.asarray(m.length)[:, None] * GAUSS_W[None, :]
    gvec = np.einsum("eqi,eq->ei", N["h"], wq * c_h[:, None]) + np.einsum("eqi,eq->ei", N["a"], wq * c_a[:, None])
    gvec = np.einsum("eki,ek->ei", m.link, gvec)  # rigid link to the reference axis: T' f
    gust = [phi.T @ assemble_vector(m, np.where((b == bg)[:, None], gvec, 0.0)) for bg in model.aero.semichords]
    n_dof = m.n_dof
    tor = np.zeros(n_dof)
    sec_counts = [s.elements for s in model.wing.sections]
    joint = len(sec_counts) > 1
    if joint:
        j = sec_counts[0]  # junction node (end of the first section)
        tor[DOF_PER_NODE * (j + 1) - 1] += 1.0      # node j+1 (outboard side of the joint element)
        tor[DOF_PER_NODE * j - 1] -= 1.0            # node j
    else:
        tor[DOF_PER_NODE - 1] = 1.0                 # node 1
    rows = {"tip_plunge": np.eye(n_dof)[n_dof - DOF_PER_NODE], "tip_twist": np.eye(n_dof)[n_dof - 1]}
    if joint:
        jrow = np.zeros(n_dof)
        jrow[DOF_PER_NODE * (sec_counts[0] + 1) - 1] = 1.0
        jrow[DOF_PER_NODE * sec_counts[0] - 1] = -1.0
        rows["joint_twist"] = jrow
    ch, ca = root_strain_rows(m)
    l, dd = m.length[0], m.offset[0]
    c3 = np.zeros(n_dof)
    c3[0], c3[1], c3[2] = -12 / l**3, 6 / l**2, -12 / l**3 * dd
    root = model.wing.sections[0]
    rows["root_bending_moment"] = root.EI * ch
    rows["root_shear"] = -root.EI * c3
    rows["root_torque"] = root.GJ * ca
    return {"gust": gust, "torque": phi.T @ tor, "rows": {k: v @ phi for k, v in rows.items()}}


def system_matrices(model: AeroelasticModel, speed: float, density: float, rfa: str = "roger",
                    lags: int | None = None, k_max: float = DEFAULT_K_MAX,
                    theodorsen_fit: TheodorsenFit | None = None, minimum_state=None,
                    loads: dict | None = None) -> SystemMatrices:
    """First-order matrices of the frozen-time model at one airspeed (see module docstring).

    ``model`` needs ``mass, damping, stiffness, aero, rate, size`` (an AeroelasticModel or
    any object with those, e.g. spline-interpolated matrices); ``loads`` (gust and torque
    vectors, output rows) are computed from the model's mesh unless given.
    """
    if not (np.isfinite(speed) and speed > 0):
        raise InvalidParameterError("speed", speed, "it must be a finite airspeed > 0 (m/s)", "statespace")
    if not (np.isfinite(density) and density > 0):
        raise InvalidParameterError("density", density, "it must be a finite density > 0 (kg/m^3)", "statespace")
    if rfa not in ("roger", "minimum-state"):
        raise InvalidParameterError("rfa", rfa, "choose 'roger' or 'minimum-state'", "statespace")
    V, rho, r = float(speed), float(density), model.rate
    if lags is None:
        lags = DEFAULT_LAGS if rfa == "roger" else DEFAULT_MS_STATES
    n = model.size
    ae = model.aero
    bs = ae.semichords
    G = bs.size
    tf = theodorsen_fit or fit_theodorsen(lags if rfa == "roger" else DEFAULT_LAGS, k_max)
    a, beta = tf.coefficients, tf.lags
    nl = beta.size
    loads = loads if loads is not None else _load_vectors(model)
    Ma = model.mass + rho * ae.noncirc_mass
    Ceff = model.damping + rho * V * ae.noncirc_damping
    Keff = model.stiffness + rho * V * r * ae.rate_noncirc
    if rfa == "roger":
        for g in range(G):
            Dg, Kg, DEg = ae.circ_damping[g], ae.circ_stiffness[g], ae.rate_circ[g]
            Ceff = Ceff - rho * V * (1.0 + a.sum()) * Dg
            Keff = Keff - rho * V * (V * Kg + r * DEg)
        n_aero = n * nl * G
        F_lag = np.zeros((n, n_aero))
        X_self = np.zeros((n_aero, n_aero))
        X_qdot = np.zeros((n_aero, n))
        names_aero = []
        for g in range(G):
            Dg, Kg, DEg = ae.circ_damping[g], ae.circ_stiffness[g], ae.rate_circ[g]
            for j in range(nl):
                sl = slice((g * nl + j) * n, (g * nl + j + 1) * n)
                F_lag[:, sl] = rho * V * a[j] * ((V * Kg + r * DEg) - beta[j] * V / bs[g] * Dg)
                X_self[sl, sl] = -beta[j] * V / bs[g] * np.eye(n)
                X_qdot[sl, :] = np.eye(n)
                names_aero += [f"lag{j + 1}{'' if G == 1 else f'_g{g + 1}'}_q{i + 1}" for i in range(n)]
    else:
        if G != 1:
            raise InvalidParameterError("rfa", rfa, "minimum-state is implemented for wings of one chord; "
                                        "use 'roger' for several chords", "statespace")
        ms = minimum_state or fit_minimum_state_gaf(ae, lags, k_max, float(bs[0]))
        b = float(bs[0])
        Ceff = Ceff - rho * V * b * (ms.A1[0] + (r / V) * ms.A1[1])
        Keff = Keff - rho * V**2 * (ms.A0[0] + (r / V) * ms.A0[1])
        Ma = Ma - rho * b**2 * (ms.A2[0] + (r / V) * ms.A2[1])
        n_aero = ms.n_states
        F_lag = rho * V**2 * ms.D
        X_self = (V / b) * ms.R
        X_qdot = ms.E[0] + (r / V) * ms.E[1]
        names_aero = [f"aero{j + 1}" for j in range(n_aero)]
    # gust states: eta_gj' = beta_j V/b_g (w_g - eta_gj); force rho V g_g [(1 + sum a) w - sum a_j eta_gj]
    n_gust = nl * G
    Fg_w = np.zeros(n)
    Fg_eta = np.zeros((n, n_gust))
    E_self = np.zeros((n_gust, n_gust))
    E_in = np.zeros(n_gust)
    for g in range(G):
        gv = loads["gust"][g]
        Fg_w += rho * V * (1.0 + a.sum()) * gv
        for j in range(nl):
            k = g * nl + j
            Fg_eta[:, k] = -rho * V * a[j] * gv
            E_self[k, k] = -beta[j] * V / bs[g]
            E_in[k] = beta[j] * V / bs[g]
    Mi = np.linalg.inv(Ma)
    N = 2 * n + n_aero + n_gust
    A = np.zeros((N, N))
    A[:n, n:2 * n] = np.eye(n)
    A[n:2 * n, :n] = -Mi @ Keff
    A[n:2 * n, n:2 * n] = -Mi @ Ceff
    A[n:2 * n, 2 * n:2 * n + n_aero] = Mi @ F_lag
    A[n:2 * n, 2 * n + n_aero:] = Mi @ Fg_eta
    A[2 * n:2 * n + n_aero, n:2 * n] = X_qdot
    A[2 * n:2 * n + n_aero, 2 * n:2 * n + n_aero] = X_self
    A[2 * n + n_aero:, 2 * n + n_aero:] = E_self
    B = np.zeros((N, 2))
    B[n:2 * n, 0] = Mi @ Fg_w
    B[2 * n + n_aero:, 0] = E_in
    B[n:2 * n, 1] = Mi @ loads["torque"]
    out_names = tuple(loads["rows"])
    C = np.zeros((len(out_names), N))
    for i, key in enumerate(out_names):
        C[i, :n] = loads["rows"][key]
    D = np.zeros((len(out_names), 2))
    states = tuple([f"q{i + 1}" for i in range(n)] + [f"qdot{i + 1}" for i in range(n)] + names_aero
                   + [f"gust_lag{j + 1}{'' if G == 1 else f'_g{g + 1}'}" for g in range(G) for j in range(nl)])
    return SystemMatrices(A, B, C, D, states, ("gust", "torque"), out_names, n, n_aero)


def rate_polynomial(system_at) -> tuple[NDArray[np.float64], SystemMatrices]:
    """Coefficients ``(A0, A1, A2, Aa)`` of ``A(r, a) = A0 + r A1 + r^2 A2 + a Aa``, and the rate-0 system.

    ``system_at(rate, acceleration) -> SystemMatrices``. The first-order matrix is exactly
    quadratic in the rate and linear in the acceleration (docs/statespace.md section 2), so
    the assemblies at ``r = 0, +-1`` and ``a = 1`` determine it without truncation.
    """
    s0, sp, sm, sa = system_at(0.0, 0.0), system_at(1.0, 0.0), system_at(-1.0, 0.0), system_at(0.0, 1.0)
    return np.stack([s0.A, 0.5 * (sp.A - sm.A), 0.5 * (sp.A + sm.A) - s0.A, sa.A - s0.A]), s0


def statespace(wing: Wing, speed: float, density: float | None = None, rate: float = 0.0, modes: int = DEFAULT_MODES,
               lags: int | None = None, rfa: str = "roger", basis: ModalBasis | None = None,
               acceleration: float = 0.0, k_max: float = DEFAULT_K_MAX):
    """Frozen-time LTI model of a wing at one airspeed as a ``control.StateSpace``.

    Parameters
    ----------
    wing : Wing
    speed : float
        Airspeed (m/s).
    density : float, optional
        Air density (kg/m^3); default the wing's.
    rate, acceleration : float
        Frozen morphing rate (m/s) and acceleration (m/s^2).
    modes : int
        Size of the modal basis (ignored when ``basis`` is given).
    lags : int, optional
        Roger: lag terms of the Theodorsen fit (default 4, ``4 n`` lag states per chord);
        minimum-state: aerodynamic states (default 12). The gust always uses the 4-lag
        Theodorsen fit.
    rfa : {"roger", "minimum-state"}
    basis : ModalBasis, optional
        Fixed basis (e.g. ``modal_basis(reference_wing)``) shared by a family of spans.
    k_max : float
        Upper end of the fitted reduced-frequency range.

    Examples
    --------
    >>> import aerostate
    >>> sys = aerostate.statespace(aerostate.goland(), 120.0, modes=6)
    >>> sys.ninputs, sys.noutputs, sys.nstates
    (2, 5, 40)
    >>> sys.input_labels
    ['gust', 'torque']
    """
    import control

    rho = wing.density if density is None else float(density)
    if basis is None:  # the wing's own modes: assemble once for basis and model
        rm = rate_matrices(wing, slope_reference=wing.sections[0].length if wing.morphing else None)
        basis = modal_basis(wing, modes, matrices=rm)
        model = model_on_basis(wing, basis, rate, acceleration, matrices=rm)
    else:
        model = model_on_basis(wing, basis, rate, acceleration)
    sm = system_matrices(model, speed, rho, rfa=rfa, lags=lags, k_max=k_max)
    return control.StateSpace(sm.A, sm.B, sm.C, sm.D, inputs=list(sm.inputs), outputs=list(sm.outputs),
                              states=list(sm.states), name=_system_name(wing, speed, rate))


def _system_name(wing: Wing, speed: float, rate: float) -> str:
    """python-control forbids '.' in system names."""
    text = f"{wing.name} V={speed:g} rate={rate:g}"
    return "".join("_" if ch in ".()=, " else ch for ch in text).strip("_")
