"""Prototype flutter suppression: LQR on the spring-joint torque of the Goland-sized ASAPP wing.

The ASAPP wing at 6.096 m span with the outboard axis at 0.33c and a full-stiffness
spring is the Goland wing (open-loop flutter at 137 m/s) with a torque actuator across
its spring joint. An LQR state feedback is designed on the frozen-time state-space
model at 150 m/s (above the open-loop flutter speed) and the same gain is applied at
every speed (the state keeps its meaning: same modal basis, same lag structure).
Verified by the closed-loop eigenvalues over speed and by a time simulation at 150 m/s.

Run:  python examples/flutter_suppression_lqr.py [--quick] [--plot FILE.png]
"""

from __future__ import annotations

import argparse

import control
import numpy as np

import aerostate
from aerostate.lti import modal_basis
from aerostate.stability.ss import match_roots


def max_real(A: np.ndarray) -> float:
    return float(np.linalg.eigvals(A).real.max())


def flutter_root(A: np.ndarray, reference: np.ndarray, n: int) -> tuple[complex, float]:
    """The root of ``A`` whose structural eigenvector matches ``reference`` (MAC), and the MAC.

    "Largest real part" is not the flutter mode once a controller has damped it: in the closed
    loop the least-damped root is a Roger lag root, not the torsion mode.
    """
    lam, vec = np.linalg.eig(A)
    best, mac = match_roots(lam, vec, reference[:, None], n, oscillatory_only=True)
    return complex(lam[best[0]]), float(mac[0])


def crossing(speeds, growth) -> float | None:
    """First speed where the largest real part crosses zero (linear interpolation)."""
    for v0, v1, g0, g1 in zip(speeds[:-1], speeds[1:], growth[:-1], growth[1:]):
        if g0 < 0 <= g1:
            return float(v0 + (v1 - v0) * (-g0) / (g1 - g0))
    return None


def main(quick: bool = False, plot: str | None = None) -> dict:
    wing = aerostate.asapp(6.096, outboard_ea=0.33, spring_gj=1.0)
    basis = modal_basis(wing, 6)
    design_speed = 150.0
    sys = aerostate.statespace(wing, design_speed, basis=basis)
    u = sys.input_labels.index("torque")
    y_twist = sys.output_labels.index("tip_twist")
    n = basis.size
    # weights: structural energy-like on q, qdot; tip twist; the torque (N m)
    Q = np.zeros((sys.nstates, sys.nstates))
    Q[:n, :n] = np.diag(basis.frequencies**2)
    Q[n:2 * n, n:2 * n] = np.eye(n)
    Q += 1e6 * sys.C[[y_twist]].T @ sys.C[[y_twist]]
    Q = 0.5 * (Q + Q.T)
    R = np.array([[1e-8]])
    K, _, _ = control.lqr(sys.A, sys.B[:, [u]], Q, R)
    speeds = np.linspace(100.0, 190.0, 10 if quick else 46)
    open_g, closed_g = [], []
    for V in speeds:
        s = aerostate.statespace(wing, float(V), basis=basis)
        open_g.append(max_real(s.A))
        closed_g.append(max_real(s.A - s.B[:, [u]] @ K))
    v_open, v_closed = crossing(speeds, open_g), crossing(speeds, closed_g)
    # the flutter mode at the design speed: the open loop's unstable root, followed into the closed loop by MAC
    lam_o, vec_o = np.linalg.eig(sys.A)
    j = int(np.argmax(np.where(lam_o.imag > 0, lam_o.real, -np.inf)))
    ref = vec_o[:n, j]
    lam_c, mac_c = flutter_root(sys.A - sys.B[:, [u]] @ K, ref, n)
    lam_all = np.linalg.eigvals(sys.A - sys.B[:, [u]] @ K)
    least = lam_all[np.argmax(lam_all.real)]
    # time simulation at the design speed from a small twist disturbance
    cl = control.ss(sys.A - sys.B[:, [u]] @ K, sys.B, sys.C, sys.D)
    t = np.linspace(0.0, 1.0 if quick else 3.0, 1500)
    x0 = np.zeros(sys.nstates)
    x0[1] = 1e-3                      # second basis mode (first torsion)
    ol = control.initial_response(sys, T=t, X0=x0)
    clr = control.initial_response(cl, T=t, X0=x0)
    tw_ol, tw_cl = ol.outputs[y_twist], clr.outputs[y_twist]
    torque = -(K @ clr.states)[0]
    print(f"open loop : flutter at {v_open:.1f} m/s" if v_open else "open loop: no flutter in range")
    print(f"closed loop (LQR at {design_speed:g} m/s): " +
          (f"flutter at {v_closed:.1f} m/s" if v_closed else f"stable up to {speeds[-1]:g} m/s"))
    print(f"at {design_speed:g} m/s: flutter mode open loop {lam_o[j].real:+.3f} 1/s at {lam_o[j].imag:.1f} rad/s, "
          f"closed loop {lam_c.real:+.3f} 1/s at {abs(lam_c.imag):.1f} rad/s (identified by MAC {mac_c:.3f}); "
          f"least-damped closed-loop root {least.real:+.3f} 1/s at {abs(least.imag):.2f} rad/s (an aerodynamic lag "
          f"root); tip twist |peak| in the last 20 %: open {np.abs(tw_ol[-300:]).max():.2e}, "
          f"closed {np.abs(tw_cl[-300:]).max():.2e} rad; peak joint torque {np.abs(torque).max():.3g} N m "
          f"for a 1e-3 initial modal displacement")
    if plot:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, (a1, a2) = plt.subplots(2, 1, figsize=(7, 6))
        a1.plot(speeds, open_g, label="open loop")
        a1.plot(speeds, closed_g, label=f"LQR (designed at {design_speed:g} m/s)")
        a1.axhline(0, color="k", lw=0.7)
        a1.set_xlabel("airspeed (m/s)")
        a1.set_ylabel("max Re(eig A) (1/s)")
        a1.legend()
        a2.plot(t, tw_ol, label="open loop")
        a2.plot(t, tw_cl, label="closed loop")
        a2.set_xlabel("time (s)")
        a2.set_ylabel("tip twist (rad)")
        a2.set_ylim(-5e-3, 5e-3)
        a2.legend()
        fig.tight_layout()
        fig.savefig(plot, dpi=110)
        print(f"plot written to {plot}")
    return {"open": v_open, "closed": v_closed, "closed_max_real": max_real(cl.A),
            "flutter_mode_open": complex(lam_o[j]), "flutter_mode_closed": lam_c, "flutter_mode_mac": mac_c,
            "twist_end_open": float(np.abs(tw_ol[-300:]).max()), "twist_end_closed": float(np.abs(tw_cl[-300:]).max()),
            "peak_torque": float(np.abs(torque).max())}


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--plot", help="write the figure to this PNG file")
    a = ap.parse_args()
    main(a.quick, a.plot)
