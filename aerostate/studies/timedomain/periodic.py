"""Norm-independent measures of the time-domain study: round trips and periodic morphing (Floquet).

- **round_trip**: out and back between the ``maneuver_spans`` at ``|rate|`` (positive rate:
  extension first, from the short span; negative: retraction first, from the long span), with
  the maneuvers' smoothed starts, turn and stop. Norm ``"modal"``: the amplification of the
  flutter mode itself from start to the same span, ``|w^H x(T)| / |w^H x(0)|`` (``w`` its left
  eigenvector there); the five norms: the amplitude ratio ``sqrt(N(x(T)) / N(x(0)))`` of each,
  which also sees the other modes excited on the way. The first-order rate terms of every norm
  integrate to zero over the loop, so the boundary is flat in the rate to first order; the
  adiabatic column is its first-order value, the airspeed where the time average of the frozen
  real part over the loop vanishes.
- **floquet** (triangle waves of ``floquet_amplitudes`` of the span range, centred on its middle)
  and **floquet_sine** (sine waves over the whole range): the airspeed where the spectral
  radius of the monodromy matrix over one period is 1 (norm ``"spectral_radius"``), beside the
  slow-rate limit (adiabatic column: the time average of the frozen real part) and the
  fast-rate limit (``averaged_boundary``: the flutter root of the averaged system ``A_bar`` of
  :func:`aerostate.timedomain.monodromy.averaged_system` is on the imaginary axis; meaningful only
  when the period is short against the flutter period: column ``cycles``, the period in flutter
  cycles).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ...schedule import round_trip, sine
from ...stability.ss import match_roots
from ...timedomain.boundary import maneuver_step, norm_boundaries
from ...timedomain.monodromy import averaged_systems, floquet
from ...timedomain.norms import norm_growth
from .common import frozen_boundary

__all__ = ["FAST_CYCLES", "floquet_rows", "predicted_rows", "round_trip_rows", "round_trip_schedule", "triangle_schedule"]

#: Periods (in cycles of the flutter mode) up to which the averaged system's boundary is reported.
FAST_CYCLES = 1.0


def round_trip_schedule(rate: float, spans: tuple[float, float], smoothing_fraction: float):
    """Out and back at ``|rate|``: from ``spans[0]`` (rate > 0, extension first) or ``spans[1]`` (rate < 0)."""
    a, b = (spans[0], spans[1]) if rate > 0 else (spans[1], spans[0])
    return round_trip(a, b, abs(rate), smoothing=smoothing_fraction * abs(b - a) / abs(rate))


def triangle_schedule(rate: float, spans: tuple[float, float], amplitude: float, smoothing_fraction: float):
    """One period of a triangle wave at peak rate ``rate`` over ``amplitude`` of ``spans`` (centred), from its low end."""
    mid, half = 0.5 * (spans[0] + spans[1]), 0.5 * amplitude * (spans[1] - spans[0])
    return round_trip(mid - half, mid + half, rate, smoothing=smoothing_fraction * 2 * half / rate)


def round_trip_rows(ctx: dict) -> list[dict[str, Any]]:
    """Round-trip boundaries, one row per rate and norm (``"modal"`` and the study's norms)."""
    cfg, fam, ref, pk, prof = ctx["cfg"], ctx["fam"], ctx["ref"], ctx["pk"], ctx["profile"]
    v0 = pk[0.0]["flutter_speed"]
    keys = ("modal", *cfg.norms)
    rows = []
    for r in cfg.round_trip_rates:
        sched = round_trip_schedule(r, cfg.maneuver_spans, cfg.smoothing_fraction)
        pred = prof.schedule_boundary(sched, "modal", endpoint=True)
        step = maneuver_step(r, cfg.step, cfg.max_step)

        def values(g) -> dict:
            out = {k: float(np.log(v)) for k, v in g.endpoint_amplification.items()}
            out["modal"] = float(np.log(g.modal_amplification)) if g.modal_amplification else float("nan")
            return out

        nb = norm_boundaries(lambda V: norm_growth(fam, V, sched, ref, cfg.norms, cfg.density, step,
                                                   cfg.frozen_points, cfg.harmonics, ctx["span"]),
                             values, {"modal": pred}, v0, xtol=max(cfg.xtol, 0.005), max_evaluations=12,
                             secondary=cfg.norms)
        fz = frozen_boundary(fam, sched, ref, v0, cfg, ctx["span"], cfg.frozen_points)
        row = dict(ctx["base"], measure="round_trip", rate=r, pk_rate0_flutter_speed=v0,
                   start_span=float(sched.span(0.0)), end_span=float(sched.span(sched.duration)),
                   duration=sched.duration)
        for x in _rows(row, nb, keys, fz, pred):
            x["td_change"] = None if x["td_boundary"] is None else x["td_boundary"] / v0 - 1.0
            rows.append(x)
    return rows


def _rows(row: dict, nb, keys, frozen, pred) -> list[dict]:
    """One row per key; status and MAC from the evaluation nearest to the key's boundary."""
    out = []
    for k in keys:
        msgs = [m for m in (nb.message,) if m]
        status, V = nb.statuses.get(k, "failed"), nb.speeds.get(k)
        near = nb.at[min(nb.at, key=lambda x: abs(x - V))] if V is not None else None
        if status == "boundary" and getattr(near, "status", "ok") not in ("ok", "step_too_large"):
            status = near.status
            msgs.append(near.message)
        if status == "outside_evaluations":
            msgs.append("this norm's end-to-end boundary lies outside the airspeeds the flutter mode's (modal) "
                        "boundary needed; it is not searched for (at fast rates the norms also see the other "
                        "modes excited on the way)")
        out.append(dict(row, norm=k, td_boundary=V, boundary_error=nb.errors.get(k),
                        frozen_boundary=frozen.speeds.get("frozen") if frozen else None, adiabatic_boundary=pred,
                        evaluations=nb.evaluations, status=status, message="; ".join(msgs),
                        min_mac=getattr(near, "min_mac", None)))
    return out


def _averaged_boundary(fam, sched, ref, around: float, density: float) -> float | None:
    """Airspeed where the flutter root of the averaged system ``A_bar`` of one period (MAC with ``ref``) crosses 0."""
    abar = averaged_systems(fam, sched, density)

    def val(V: float) -> dict:
        lam, vec = np.linalg.eig(abar(V))
        best, _ = match_roots(lam, vec, np.asarray(ref, dtype=complex)[:, None], fam.size, oscillatory_only=True)
        return {"abar": float(lam[int(best[0])].real)}

    nb = norm_boundaries(lambda V: val(V), lambda d: d, {"abar": around}, around, xtol=0.002, spread=0.02)
    return nb.speeds.get("abar")


def floquet_rows(ctx: dict) -> list[dict[str, Any]]:
    """Floquet boundaries of triangle waves (each amplitude and rate) and sine waves, one row each."""
    cfg, fam, ref, pk, prof = ctx["cfg"], ctx["fam"], ctx["ref"], ctx["pk"], ctx["profile"]
    v0 = pk[0.0]["flutter_speed"]
    ms = cfg.maneuver_spans
    waves = [("floquet", r, a, triangle_schedule(r, ms, a, cfg.smoothing_fraction))
             for a in cfg.floquet_amplitudes for r in cfg.floquet_rates]
    amp = 0.5 * (ms[1] - ms[0])
    waves += [("floquet_sine", r, 1.0, sine(ms[0], ms[1], 2 * np.pi * amp / r, phase=-0.5 * np.pi))
              for r in cfg.floquet_sine_rates]
    rows = []
    for measure, r, a, sched in waves:
        pred = prof.schedule_boundary(sched, "modal", endpoint=True)
        step = maneuver_step(r, cfg.step, cfg.max_step)
        for _ in range(3):   # the monodromy's step guard sees every initial state: halve the step if it trips
            nb = norm_boundaries(lambda V: floquet(fam, V, sched, density=cfg.density, step=step),
                                 lambda f: {"spectral_radius": float(np.log(f.spectral_radius))},
                                 {"spectral_radius": pred}, v0, xtol=max(cfg.xtol, 0.005), max_evaluations=12)
            bad = [f for f in nb.at.values() if not f.success]
            if not bad:
                break
            step *= 0.5
        cycles = sched.duration * pk[0.0]["flutter_frequency"] / (2 * np.pi)
        row = dict(ctx["base"], measure=measure, rate=r, amplitude=a, pk_rate0_flutter_speed=v0,
                   start_span=float(sched.span(0.0)), end_span=float(sched.span(0.5 * sched.duration)),
                   duration=sched.duration, cycles=cycles,
                   averaged_boundary=_averaged_boundary(fam, sched, ref, pred or v0, cfg.density)
                   if cycles <= FAST_CYCLES else None)
        for x in _rows(row, nb, ("spectral_radius",), None, pred):
            if bad and x["status"] == "boundary":
                x.update(status="step_too_large", message=bad[0].message)
            x["td_change"] = None if x["td_boundary"] is None else x["td_boundary"] / v0 - 1.0
            rows.append(x)
    return rows


def predicted_rows(ctx: dict) -> list[dict[str, Any]]:
    """The adiabatic prediction alone for every measure of the study (no simulation; ``status`` "predicted")."""
    cfg, prof, pk, span = ctx["cfg"], ctx["profile"], ctx["pk"], ctx["span"]
    v0 = pk[0.0]["flutter_speed"]
    base = dict(ctx["base"], pk_rate0_flutter_speed=v0, status="predicted", message="adiabatic prediction only")
    rows = [dict(base, measure="local", rate=r, norm=k, adiabatic_boundary=prof.local_boundary(span, r, k))
            for r in cfg.local_rates for k in cfg.norms]
    from ...schedule import maneuver_schedule

    for r in cfg.maneuver_rates:
        sched = maneuver_schedule(r, cfg.maneuver_spans, cfg.smoothing_fraction)
        rows += [dict(base, measure="maneuver", rate=r, norm=k, duration=sched.duration,
                      adiabatic_boundary=prof.schedule_boundary(sched, k, harmonics=cfg.harmonics)) for k in cfg.norms]
    for r in cfg.round_trip_rates:
        sched = round_trip_schedule(r, cfg.maneuver_spans, cfg.smoothing_fraction)
        rows.append(dict(base, measure="round_trip", rate=r, norm="modal", duration=sched.duration,
                         adiabatic_boundary=prof.schedule_boundary(sched, "modal", endpoint=True)))
    ms = cfg.maneuver_spans
    waves = [("floquet", r, a, triangle_schedule(r, ms, a, cfg.smoothing_fraction))
             for a in cfg.floquet_amplitudes for r in cfg.floquet_rates]
    waves += [("floquet_sine", r, 1.0, sine(ms[0], ms[1], np.pi * (ms[1] - ms[0]) / r, phase=-0.5 * np.pi))
              for r in cfg.floquet_sine_rates]
    rows += [dict(base, measure=m, rate=r, amplitude=a, norm="spectral_radius", duration=s.duration,
                  adiabatic_boundary=prof.schedule_boundary(s, "modal", endpoint=True)) for m, r, a, s in waves]
    return rows
