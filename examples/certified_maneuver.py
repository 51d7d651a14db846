"""Certified extension limit at one airspeed, checked by flying the ramp it certifies (and one beyond it).

    python examples/certified_maneuver.py [--speed 100] [--ramp-time 0.1] [--quick]

1. Build the LPV model of the ASAPP wing (EA 0.33c, spring 100 %) at the airspeed.
2. Certify the largest extension rate over the span range for maneuvers that reach their
   rate in ``--ramp-time`` seconds: each certificate of a box up to ``r`` covers the peak
   acceleration ``(pi/2) r / ramp_time`` of the half-sine ramp (default specification: half
   the frozen wing's decay rate, twice its transient-growth bound; both relative to the
   frozen wing and printed as numbers).
3. Fly that ramp (``aerostate.schedule.ramp(..., smoothing=ramp_time)``, whose peak acceleration
   is exactly the one certified; checked) with the maneuver module (same basis and lags, its
   own spline matrices and integrator) at the certified rate and at twice it, from each basis
   mode's velocity. Report ``max_t |z(t)| exp(alpha t) / |z(0)|`` (the certificate says at most
   its amplification bound) and the measured decay rate of ``|z|`` over the maneuver.
"""

from __future__ import annotations

import argparse
import logging
import warnings
from functools import partial

import numpy as np

import aerostate
from aerostate.envelope import rate_limits
from aerostate.schedule import ramp
from aerostate.timedomain import aero_family, simulate


def measure(lpv_model, fam, sched, alpha: float) -> tuple[float, float]:
    """Worst ``max |z| exp(alpha t) / |z0|`` and the slowest fitted decay rate over the basis modes."""
    Ti = np.linalg.inv(lpv_model.transform(sched.bounds[0]))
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


def certified_ramp(speed: float, ramp_time: float, quick: bool = False):
    """``(model, rate limits, the certified ramp, its certificate)`` at ``speed`` (the test checks coverage)."""
    family = partial(aerostate.asapp, outboard_ea=0.33, spring_gj=1.0)
    spans = (6.096, 6.6) if quick else (6.096, 7.62)
    opts = {"modes": 2, "lags": 1, "points": 3} if quick else {}
    model = aerostate.lpv(family, speed, spans=spans, **opts)
    [lim] = rate_limits(model, [speed], spans=spans, ramp_time=ramp_time, search_limit=4.0 if quick else 10.0,
                        tolerance=0.5 if quick else 0.25, simulate=False,
                        check_model=not quick)    # the quick 2-mode model has no flutter: certify it alone
    if lim.extension_limit is None or lim.extension_limit <= 0:
        return model, lim, None, None
    if ramp_time > (spans[1] - spans[0]) / lim.extension_limit:  # the range is too short to reach the rate
        return model, lim, None, lim.certificates["extension"]
    sched = ramp(spans[0], spans[1], lim.extension_limit, smoothing=ramp_time)
    return model, lim, sched, lim.certificates["extension"]


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--speed", type=float, default=100.0)
    p.add_argument("--ramp-time", type=float, default=None, help="time to reach the rate (s), default 0.1 "
                   "(0.05 with --quick); the ramp must fit in the span range at the certified rate")
    p.add_argument("--quick", action="store_true", help="small model and span range (the test suite)")
    args = p.parse_args(argv)
    if args.ramp_time is None:
        args.ramp_time = 0.05 if args.quick else 0.1
    warnings.simplefilter("ignore")
    logging.basicConfig(level=logging.WARNING)
    model, lim, sched, cert = certified_ramp(args.speed, args.ramp_time, args.quick)
    print(f"V = {args.speed:g} m/s, {model.free_states} aeroelastic states: {lim.spec.statement()}")
    print("  " + lim.statement("extension"))
    print("  " + lim.statement("retraction"))
    print(f"  {lim.solves} solves, {lim.wall_time:.1f} s")
    if sched is None:
        print(f"  no ramp flown: the span range is too short to reach {lim.extension_limit} m/s in "
              f"{args.ramp_time:g} s")
        return 0
    a_ramp = sched.peak_acceleration
    covered = a_ramp <= cert.acceleration * (1 + 1e-12) and lim.extension_limit <= cert.rates[1]
    print(f"  the ramp flown: {sched.bounds[0]:g} -> {sched.bounds[1]:g} m at {lim.extension_limit:.3g} m/s, "
          f"peak |a| {a_ramp:.3g} m/s^2; certificate assumes |a| <= {cert.acceleration:.3g} m/s^2: "
          + ("covered" if covered else "NOT covered"))
    fam = aero_family(model.family, sched.bounds, basis=model.basis, points=9)
    print(f"  {'rate':>6} {'max |z| e^(at)/|z0|':>20} {'bound':>7} {'decay of |z| (1/s)':>19}")
    r = float(lim.extension_limit)
    for rate in (r, 2.0 * r):
        lo, hi = sched.bounds
        s = ramp(lo, hi, rate, smoothing=min(args.ramp_time, 0.5 * (hi - lo) / rate))
        ratio, slowest = measure(model, fam, s, lim.decay)
        tag = "certified" if rate == r else "2x the certified rate: not certified"
        print(f"  {rate:6.2f} {ratio:20.3f} {np.sqrt(cert.gamma_proven):7.3g} {slowest:19.3f}   {tag}")
    return 0 if covered else 1


if __name__ == "__main__":
    raise SystemExit(main())
