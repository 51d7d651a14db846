"""``aerostate rate-limits --escape-from SPAN``: the minimum escape rate past flutter (docs/lpv.md section 4).

What enters: the parsed arguments of ``rate-limits`` and the wing family. What leaves: one
:class:`~aerostate.envelope.EscapeRate` per airspeed of ``--speeds`` (:func:`escape_results`) and
their JSON records (:func:`escape_record`); the command prints them. The rate-limit search's
options that mean something else here are refused (one line naming the option), and what
:func:`aerostate.escape_rate` refuses (a start outside the span range, an airspeed where no span
is stable) is said with the option of the command line. ``--escape-direction`` (default
retraction) is passed on; an extension where no span beyond the start is stable names it.
"""

from __future__ import annotations

import argparse
from dataclasses import fields

from ..envelope.escape import DEFAULT_ESCAPE_MAX_RATE, EscapeRate, escape_rate
from ..errors import InvalidParameterError

__all__ = ["ESCAPE_REFUSED", "escape_record", "escape_results"]

#: Options of the rate-limit search that do not apply to an escape, with what to use instead.
ESCAPE_REFUSED = {
    "amplification": "the escape's bound is --escape-amplification", "gamma": "the escape's bound is "
    "--escape-amplification", "decay_fraction": "an escape asks an absolute --decay (default 0)",
    "gamma_factor": "the escape's bound is --escape-amplification", "ramp_time": "an escape certifies "
    "constant-rate segments (acceleration 0)", "plot": "an escape prints its statement (no figure)",
    "out": "an escape caches nothing", "scheduler": "the escapes run in this process",
}


def _refuse(args: argparse.Namespace) -> None:
    """One line naming the first option given that the escape does not use."""
    for key, why in ESCAPE_REFUSED.items():
        if getattr(args, key, None) is not None:
            raise InvalidParameterError("--" + key.replace("_", "-"), getattr(args, key),
                                        f"it applies to the rate limits, not to --escape-from ({why})")
    if args.acceleration:
        raise InvalidParameterError("--acceleration", args.acceleration, "it applies to the rate limits, not to "
                                    "--escape-from (an escape certifies constant-rate segments, acceleration 0)")
    if tuple(args.truth) != ("transit",):
        raise InvalidParameterError("--truth", " ".join(args.truth), "it applies to the rate limits, not to "
                                    "--escape-from (the escape's truth is the one-way transit)")
    if args.solver != "structured":
        raise InvalidParameterError("--solver", args.solver, "an escape is certified by the structured solver")
    if not args.speeds:
        raise InvalidParameterError("--speeds", args.speeds, "give the airspeeds (m/s) of the escape, e.g. "
                                    "--speeds 125 (between the long and the short span's flutter speeds)")


def escape_results(args: argparse.Namespace, family, aero: object = "strip") -> list[EscapeRate]:
    """:func:`aerostate.escape_rate` from ``--escape-from`` at every airspeed of ``--speeds``."""
    _refuse(args)
    lo, hi = args.spans
    start = float(args.escape_from)
    if not lo <= start <= hi:
        raise InvalidParameterError("--escape-from", start, f"it must be a span inside --spans [{lo:g}, {hi:g}] m")
    max_rate = DEFAULT_ESCAPE_MAX_RATE if args.search_limit is None else float(args.search_limit)
    if not args.tolerance < max_rate:
        raise InvalidParameterError("--tolerance", args.tolerance, f"it must be below the escape's largest rate "
                                    f"(--search-limit, {max_rate:g} m/s)")
    lpv = {k: getattr(args, k) for k in ("modes", "lags", "points") if getattr(args, k) is not None}
    if aero != "strip":
        lpv["aero"] = aero
    direction = args.escape_direction or "retraction"
    out = []
    for V in args.speeds:
        try:
            out.append(escape_rate(family, float(V), start=start, amplification=args.escape_amplification,
                                   direction=direction, max_rate=max_rate, tolerance=args.tolerance,
                                   decay=0.0 if args.decay is None else args.decay, spans=(lo, hi),
                                   check_model=not args.no_model_check, **lpv))
        except InvalidParameterError as exc:
            if exc.field == "speed" and direction == "extension":   # no stable band at longer spans
                raise InvalidParameterError("--speeds", float(V), f"with --escape-direction extension no span between "
                                            f"--escape-from {start:g} m and the long end {hi:g} m is stable at this "
                                            "airspeed (the frozen wing is unstable on the whole way): an extension "
                                            "reaches a stable band only where the frozen flutter speed rises with "
                                            "span; a retraction is --escape-direction retraction") from None
            if exc.field == "speed":          # no span is stable there: say it with the option and the airspeed
                raise InvalidParameterError("--speeds", float(V), exc.allowed) from None
            if exc.field == "start":
                raise InvalidParameterError("--escape-from", start, exc.allowed) from None
            if exc.field == "model":          # the model-quality guard: the command says so, exit 4
                raise InvalidParameterError("model", f"at {float(V):g} m/s", exc.allowed, "escape") from None
            raise
    return out


def escape_record(e: EscapeRate) -> dict:
    """The fields of an escape as a JSON-ready dict (the certificate left out), with its statement."""
    rec = {f.name: getattr(e, f.name) for f in fields(e) if f.name not in ("certificate", "evaluations")}
    rec["evaluations"] = [{"kind": k, "rate": r, "amplification": a} for k, r, a in e.evaluations]
    rec["statement"] = e.statement()
    return rec
