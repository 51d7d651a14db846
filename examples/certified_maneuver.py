"""Certified extension limit at one airspeed, checked by simulating maneuvers at and beyond it.

    python examples/certified_maneuver.py [--speed 100] [--quick]

1. Build the LPV model of the ASAPP wing (EA 0.33c, spring 100 %) at the airspeed.
2. Certify the largest extension rate over 6.096-7.62 m (default decay and gamma:
   half the frozen wing's decay rate, 4x its amplification bound).
3. Re-certify that rate with the acceleration bound of a smooth ramp, then simulate the
   ramp with the maneuver module (same basis and lags, its own spline matrices and
   integrator) at the certified rate and at twice it, from each basis mode's velocity.
   Report ``max_t |z(t)| exp(alpha t) / |z(0)|`` (the certificate says <= sqrt(gamma))
   and the measured decay rate of ``|z|`` over the maneuver.
"""

from __future__ import annotations

import argparse
import logging
import warnings
from functools import partial

import numpy as np

import aerostate
from aerostate.lmi import certify, rate_limits
from aerostate.timedomain import aero_family, simulate
from aerostate.schedule import ramp


def measure(lpv_model, fam, rate: float, spans, alpha: float, smoothing: float) -> tuple[float, float]:
    """Worst ``max |z| exp(alpha t) / |z0|`` and the slowest fitted decay rate over the basis modes."""
    sched = ramp(spans[0], spans[1], rate, smoothing=smoothing)
    Ti = np.linalg.inv(lpv_model.transform(spans[0]))
    f, n = lpv_model.free_states, lpv_model.basis.size
    worst_ratio, slowest = 0.0, np.inf
    for k in range(n):
        y0 = np.zeros(lpv_model.size)
        y0[n + k] = 1e-3
        sim = simulate(fam, lpv_model.speed, sched, lags=lpv_model.lags, initial=y0, rtol=1e-8, atol=1e-14)
        z = np.linalg.norm((Ti @ sim.states)[:f], axis=0)
        worst_ratio = max(worst_ratio, float(np.max(z * np.exp(alpha * sim.t)) / z[0]))
        slowest = min(slowest, float(-np.polyfit(sim.t, np.log(z), 1)[0]))
    return worst_ratio, slowest


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--speed", type=float, default=100.0)
    p.add_argument("--quick", action="store_true", help="small model and span range (the test suite)")
    args = p.parse_args(argv)
    warnings.simplefilter("ignore")  # cvxpy's "solution may be inaccurate" is re-checked by eigenvalues
    logging.basicConfig(level=logging.WARNING)
    family = partial(aerostate.asapp, outboard_ea=0.33, spring_gj=1.0)
    spans = (6.096, 6.6) if args.quick else (6.096, 7.62)
    opts = {"modes": 2, "lags": 1, "points": 3} if args.quick else {}
    model = aerostate.lpv(family, args.speed, spans=spans, **opts)
    [lim] = rate_limits(model, [args.speed], spans=spans, search_limit=4.0 if args.quick else 10.0,
                        tolerance=0.5 if args.quick else 0.25)
    print(f"V = {args.speed:g} m/s, {model.free_states} aeroelastic states, spans {spans[0]}-{spans[1]} m: "
          f"alpha {lim.decay:.3f} 1/s, gamma {lim.gamma:.4g} (frozen needs {lim.gamma_frozen:.4g})")
    print(f"  certified extension {lim.extension_limit} m/s ({lim.extension_status}), "
          f"retraction {lim.retraction_limit} m/s ({lim.retraction_status}); {lim.solves} solves, "
          f"{lim.wall_time:.1f} s")
    if lim.extension_limit is None or lim.extension_limit <= 0:
        return 0
    r = float(lim.extension_limit)
    smoothing = 0.25 * (spans[1] - spans[0]) / r
    sched = ramp(spans[0], spans[1], r, smoothing=smoothing)
    a_max = float(np.max(np.abs(sched.acceleration(np.linspace(0.0, sched.duration, 4001)))))
    c = certify(model, (0.0, r), spans, lim.decay, lim.gamma, acceleration=a_max)
    print(f"  with the ramp's acceleration (|a| <= {a_max:.3g} m/s^2): {c.status}, "
          f"gamma proven {c.gamma_proven:.4g}, sqrt = {np.sqrt(c.gamma_proven):.3g}")
    fam = aero_family(family, spans, basis=model.basis, points=9)
    print(f"  {'rate':>6} {'max |z| e^(at)/|z0|':>20} {'decay of |z| (1/s)':>19}")
    for rate in (r, 2.0 * r):
        ratio, slowest = measure(model, fam, rate, spans, lim.decay, 0.25 * (spans[1] - spans[0]) / rate)
        tag = "certified" if rate == r else "2x certified"
        print(f"  {rate:6.2f} {ratio:20.3f} {slowest:19.3f}   {tag}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
