"""The subcommands of ``aerostate``: each takes the parsed arguments and returns the exit status.

Every command checks its inputs before it computes, writes or prints its results before it
draws figures (a figure that fails must not lose minutes of results), and returns one of the
exit statuses of :mod:`aerostate.cli` (:data:`EXIT_OK`, :data:`EXIT_NO_ANSWER`,
:data:`EXIT_ACCURACY`); bad input raises :class:`~aerostate.errors.AerostateError` (status 2).
"""

from __future__ import annotations

import argparse
import json
import logging
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import Interrupted, InvalidParameterError
from ..envelope import DEFAULT_DECAY_FRACTION, DEFAULT_GAMMA_FACTOR
from ..model import build_model
from ..wing import asapp
from .options import aero_from_args, clean, family_aero_from_args, json_default, wing_from_args

__all__ = ["EXIT_ACCURACY", "EXIT_NO_ANSWER", "EXIT_OK", "cmd_flutter", "cmd_modes", "cmd_rate_limits", "cmd_report",
           "cmd_simulate", "cmd_statespace", "cmd_study"]

log = logging.getLogger(__name__)

#: A definite answer was computed (flutter found or none up to the search limit, a study finished, ...).
EXIT_OK = 0
#: The analysis ended without a definite answer: p-k tracking lost a mode before any flutter point,
#: or an SDP solver failed (the results printed say where).
EXIT_NO_ANSWER = 3
#: A numerical accuracy guard stopped a result (e.g. the Magnus step is too large for how fast the
#: matrices change): change the numerical settings and rerun.
EXIT_ACCURACY = 4


def _family(args: argparse.Namespace):
    from functools import partial

    ea = 0.33 if args.outboard_ea is None else args.outboard_ea
    gj = 1.0 if args.spring_gj is None else args.spring_gj
    g = {} if getattr(args, "structural_damping", None) is None else {"structural_damping": args.structural_damping}
    asapp(6.111, ea, gj, **g)                  # checks the family's parameters before anything runs
    return partial(asapp, outboard_ea=ea, spring_gj=gj, **g), ea, gj


def _family_span(fam, flag: str, span: float, shown: Any = None) -> None:
    """Build the family's wing at ``span`` so that a span it cannot have is an error naming the option."""
    try:
        fam(span)
    except InvalidParameterError as exc:
        raise InvalidParameterError(flag, span if shown is None else shown,
                                    f"the span {span:g} m is not one the ASAPP wing can have: {exc.allowed}") from None


def cmd_flutter(args: argparse.Namespace) -> int:
    from ..stability import PKOptions, divergence, flutter

    wing = wing_from_args(args)
    aero = aero_from_args(args)
    model = build_model(wing, modes=args.modes, aero=aero)
    flutter_mode = None
    if args.rate:
        # follow the mode that flutters at rate 0 (docs/model.md section 5)
        flutter_mode = flutter(model, wing.density, max_speed=args.max_speed).flutter_mode
        model = model.at_rate(args.rate)
    plot_opts = {"continue_past": 0.3, "options": PKOptions(max_step_fraction=0.01)} if args.plot else {}
    if args.method == "ss":
        plot_opts.update(rfa=args.rfa or "roger", lags=args.lags)
    elif args.lags is not None:
        raise InvalidParameterError("--lags", args.lags, "it applies to --method ss only")
    elif args.rfa is not None:
        raise InvalidParameterError("--rfa", args.rfa, "it applies to --method ss only (p-k uses exact Theodorsen "
                                    "aerodynamics)")
    result = flutter(model, wing.density, max_speed=args.max_speed, flutter_mode=flutter_mode, method=args.method,
                     **plot_opts)
    full = build_model(wing, modes=None, aero=aero) if args.modes is not None else model
    div = divergence(full, wing.density)
    if args.json:
        out = result.to_dict()
        out.update({
            "wing": wing.name, "span": wing.span, "elements": wing.total_elements, "modes": args.modes,
            "rate": args.rate, "frozen_time": True, "aero": model.aero_model,
            "divergence_speed": div.divergence_speed, "divergence_status": div.status,
            "divergence_note": "static divergence of the frozen span (rate independent: computed at rate 0)",
        })
        if args.wing == "asapp":
            out.update({"outboard_ea": wing.sections[-1].elastic_axis,
                        "spring_gj": wing.sections[1].GJ / wing.sections[0].GJ,
                        "elements_inboard": wing.sections[0].elements,
                        "elements_outboard": wing.sections[-1].elements})
        print(json.dumps({k: clean(v) for k, v in out.items()}, default=json_default))
    else:
        print(f"wing {wing.name}: span {wing.span:g} m, {wing.total_elements} elements, density {wing.density:g} kg/m^3"
              + (f", structural damping g = {wing.structural_damping:g}" if wing.structural_damping else "")
              + (f", frozen-time morphing rate {args.rate:g} m/s" if args.rate else "")
              + ("" if aero == "strip" else f", aerodynamics {model.aero_model}"))
        print(f"flutter:    {result.message}")
        print(f"divergence: {div.message}")
        for rng in result.unstable_ranges:
            print("  " + rng.statement(result.mode_labels[rng.mode]))
    sys.stdout.flush()
    if args.plot:
        from ..report.plots import plot_vg

        plot_vg(result, args.plot, title=f"{wing.name}: p-k V-g / V-f")
    return EXIT_OK if result.converged else EXIT_NO_ANSWER


def cmd_modes(args: argparse.Namespace) -> int:
    from ..structure.modes import modes

    wing = wing_from_args(args)
    m = modes(wing, count=args.count)
    if args.json:
        print(json.dumps({"frequencies": m.frequencies.tolist(), "labels": list(m.labels),
                          "frequencies_hz": m.frequencies_hz.tolist(), "structural_damping": m.structural_damping,
                          "damping_ratios": m.damping_ratios.tolist()}))
    else:
        if m.structural_damping:
            print(f"structural damping g = {m.structural_damping:g}: damping ratio zeta = g/2 = "
                  f"{0.5 * m.structural_damping:g} on every mode")
        for j, (w, lab) in enumerate(zip(m.frequencies, m.labels)):
            print(f"{j + 1:3d}  {w:12.4f} rad/s  {w / (2 * math.pi):10.4f} Hz  {lab}")
    return EXIT_OK


def _client(address: str, timeout: float = 10.0):
    """A dask.distributed client of ``address``, or one line saying why not (within ``timeout`` seconds)."""
    try:
        from distributed import Client
    except ImportError:
        raise InvalidParameterError("--scheduler", address, "needs dask.distributed: "
                                    "pip install 'aerostate[distributed]'") from None
    try:
        return Client(address, timeout=f"{timeout:g}s")
    except (OSError, TimeoutError) as exc:
        raise InvalidParameterError("--scheduler", address, f"no dask scheduler answered there within {timeout:g} s "
                                    f"({type(exc).__name__}); start one (dask scheduler) or check the address") from None


def cmd_study(args: argparse.Namespace) -> int:
    from ..report.outputs import write_study_outputs
    from ..studies.frozen import StudyConfig, run_study

    kwargs: dict[str, Any] = {k: getattr(args, k) for k in ("spans", "rates", "outboard_ea", "spring_gj", "modes")
                              if getattr(args, k) is not None}
    aero = family_aero_from_args(args, "a study needs")
    if aero != "strip":
        kwargs.update(aero="dlm", panels=aero.panels, mach=aero.mach)
    cfg = StudyConfig(**kwargs)                                # validated before anything runs
    say = _Say()               # a closed stdout (| true) must not stop the figures and summaries being written
    if args.rates is not None and 0.0 not in args.rates:
        say("study: rate 0 added to --rates (the frozen reference from which each flutter mode is followed)")
    td_cfg = None
    if args.time_domain:
        from ..studies.timedomain import TimeDomainConfig

        td_kwargs = {k: kwargs[k] for k in ("spans", "outboard_ea", "spring_gj", "modes", "aero", "panels", "mach")
                     if k in kwargs}
        if args.maneuver_rates is not None:
            td_kwargs["maneuver_rates"] = args.maneuver_rates
        if args.local_rates is not None:
            td_kwargs["local_rates"] = args.local_rates
        td_kwargs.update(_time_domain_options(args))
        td_cfg = TimeDomainConfig(**td_kwargs)                 # validated before anything runs
    elif any(getattr(args, k, None) is not None for k in _TD_ONLY):
        k = next(k for k in _TD_ONLY if getattr(args, k, None) is not None)
        raise InvalidParameterError("--" + k.replace("_", "-"), getattr(args, k), "it applies with --time-domain only")
    args.out.mkdir(parents=True, exist_ok=True)
    client = _client(args.scheduler) if args.scheduler else None
    executor = client.get_executor() if client is not None else None
    td = None
    try:
        result = run_study(args.out, cfg, executor=executor, workers=args.workers,
                           progress=False if args.quiet else None)
        if td_cfg is not None:
            from ..studies.timedomain import run_time_domain

            td = run_time_domain(args.out, td_cfg, executor=executor, workers=args.workers,
                                 progress=False if args.quiet else None)
    finally:
        if client is not None:
            client.close()
    say(f"study: {len(result.rows)} flutter points ({result.computed} groups computed, {result.reused} reused) "
        f"in {result.wall_time:.1f} s -> {result.csv_path}")
    if td is not None:
        say(f"time domain: {len(td.rows)} rows ({td.computed} cases computed, {td.reused} reused) in "
            f"{td.wall_time:.1f} s -> {td.csv_path}")
    paths = write_study_outputs(result, args.out)
    if td is not None:
        from ..report.outputs import write_time_domain_outputs

        paths += write_time_domain_outputs(td, args.out, frozen_rows=result.rows)
    say("figures and summaries: " + ", ".join(p.name for p in paths))
    if say.broken:
        raise BrokenPipeError          # exit 141, after every file is written
    return EXIT_OK


class _Say:
    """``print`` that remembers a closed pipe instead of raising, so that the files are still written."""

    def __init__(self) -> None:
        self.broken = False

    def __call__(self, text: str) -> None:
        if self.broken:
            return
        try:
            print(text, flush=True)
        except BrokenPipeError:
            self.broken = True


_TD_ONLY = ("maneuver_rates", "local_rates", "round_trip_rates", "floquet_rates", "norms", "cycles", "aero_terms")


def _time_domain_options(args: argparse.Namespace) -> dict:
    """The time-domain study's own options (rates of round trips and Floquet waves, norms, window, terms)."""
    out: dict = {}
    for key in ("round_trip_rates", "floquet_rates", "norms", "aero_terms", "cycles"):
        value = getattr(args, key, None)
        if value is not None:
            out[key] = value
    if out.get("floquet_rates") == ():           # 'none': no periodic morphing at all
        out["floquet_sine_rates"] = ()
    return out


def cmd_statespace(args: argparse.Namespace) -> int:
    from ..lti.system import statespace

    wing = wing_from_args(args)
    aero = aero_from_args(args)
    sys_ = statespace(wing, args.speed, density=wing.density, rate=args.rate, modes=args.modes, lags=args.lags,
                      rfa=args.rfa, coordinates=args.coordinates, aero=aero, focus=args.focus,
                      actuator_bandwidth=args.actuator_bandwidth, sensors=args.sensors)
    data = {"A": sys_.A, "B": sys_.B, "C": sys_.C, "D": sys_.D,
            "states": np.array(sys_.state_labels), "inputs": np.array(sys_.input_labels),
            "outputs": np.array(sys_.output_labels), "speed": args.speed, "density": wing.density,
            "rate": args.rate, "coordinates": args.coordinates, "aero": sys_.aerostate.aero,
            "structural_damping": wing.structural_damping}
    if args.actuator_bandwidth is not None:
        data["actuator_bandwidth"] = args.actuator_bandwidth
    if sys_.aerostate.fit_error is not None:
        data.update(fit_error=sys_.aerostate.fit_error, aero_states=sys_.aerostate.aero_states)
    if sys_.aerostate.T is not None:
        data["T"] = sys_.aerostate.T          # x = T z: the modal state from the file's state
    out = Path(args.out)
    with open(out, "wb") as fh:                  # a file object: numpy and scipy add no second extension (UP.NPZ)
        if out.suffix.lower() == ".npz":
            np.savez(fh, **data)
        else:
            import scipy.io

            scipy.io.savemat(fh, data)
    print(f"state-space model ({sys_.nstates} states in {args.coordinates} coordinates, inputs {sys_.input_labels}, "
          f"outputs {sys_.output_labels}) written to {out}")
    if sys_.aerostate.fit_error is not None:
        info = sys_.aerostate
        print(f"aerodynamics {info.aero}: matrix {args.rfa} fit, {info.aero_states} aerodynamic states, fit error "
              f"{100 * info.fit_error:.2g} % (gust {100 * info.gust_fit_error:.2g} %)")
    return EXIT_OK


def cmd_simulate(args: argparse.Namespace) -> int:
    import csv

    from ..schedule import ramp
    from ..timedomain.maneuver import simulate_family

    fam, _, _ = _family(args)
    if args.start == args.end:
        raise InvalidParameterError("--end", args.end, f"it must differ from --start ({args.start:g} m): a maneuver "
                                    "changes the span")
    for flag, span in (("--start", args.start), ("--end", args.end)):
        _family_span(fam, flag, span)
    sched = ramp(args.start, args.end, args.rate, smoothing=args.smoothing)
    aero = family_aero_from_args(args, "a maneuver needs")
    res = simulate_family(fam, args.speed, sched, method="magnus4", step=args.step, t_end=args.t_end, aero=aero,
                          actuator_bandwidth=args.actuator_bandwidth)
    cols = ["t", "span", "rate", *res.outputs, "energy", "action"]
    with open(args.out, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(cols)
        for i in range(res.t.size):
            w.writerow([res.t[i], res.span[i], res.rate[i], *(res.outputs[k][i] for k in res.outputs),
                        res.energy[i], res.action[i]])
    print(f"simulate: status {res.status} ({res.message}); {res.t.size} samples -> {args.out}", flush=True)
    if args.plot:
        from ..report.plots import plot_simulation

        plot_simulation(res, args.plot)
    if res.success:
        return EXIT_OK
    return EXIT_ACCURACY if res.status in ("step_too_large", "overflow") else EXIT_NO_ANSWER


def cmd_rate_limits(args: argparse.Namespace) -> int:
    import shutil
    import tempfile

    from ..lmi.quality import NOT_REPRESENTATIVE
    from ..studies.envelope import EnvelopeConfig, run_envelopes

    fam, ea, gj = _family(args)
    for span in args.spans:
        _family_span(fam, "--spans", span, ":".join(f"{x:g}" for x in args.spans))
    if args.escape_from is not None:
        return _rate_escape(args, fam)
    if args.escape_direction is not None:
        raise InvalidParameterError("--escape-direction", args.escape_direction, "it applies to an escape: give "
                                    "--escape-from SPAN with it")
    args.search_limit = 10.0 if args.search_limit is None else args.search_limit
    if not args.tolerance < args.search_limit:
        raise InvalidParameterError("--tolerance", args.tolerance, f"it must be below --search-limit "
                                    f"({args.search_limit:g} m/s)")
    if args.gamma is not None and args.amplification is not None:
        raise InvalidParameterError("--gamma", args.gamma, "give --amplification or --gamma, not both "
                                    "(gamma = amplification^2)")
    if args.decay is not None and args.decay_fraction is not None:
        raise InvalidParameterError("--decay-fraction", args.decay_fraction, "give --decay (absolute) or "
                                    "--decay-fraction (relative), not both")
    if args.gamma_factor is not None and (args.amplification is not None or args.gamma is not None):
        raise InvalidParameterError("--gamma-factor", args.gamma_factor, "give --amplification / --gamma (absolute) "
                                    "or --gamma-factor (relative), not both")
    if args.ramp_time is not None and args.acceleration:
        raise InvalidParameterError("--ramp-time", args.ramp_time, "give --ramp-time or --acceleration, not both")
    amp = args.amplification if args.gamma is None else math.sqrt(args.gamma)
    opts = {k: getattr(args, k) for k in ("modes", "lags", "points") if getattr(args, k) is not None}
    aero = family_aero_from_args(args, "an LPV model needs")
    if aero != "strip":
        opts.update(aero="dlm", panels=aero.panels, mach=aero.mach)
    cfg = EnvelopeConfig(wings=((ea, gj),), speeds=args.speeds, spans=args.spans, decay=args.decay,
                         amplification=amp, decay_fraction=_or(args.decay_fraction, DEFAULT_DECAY_FRACTION),
                         gamma_factor=_or(args.gamma_factor, DEFAULT_GAMMA_FACTOR),
                         acceleration=args.acceleration, ramp_time=args.ramp_time, search_limit=args.search_limit,
                         tolerance=args.tolerance, truth=args.truth, pk=not args.no_pk,
                         solver=args.solver, check_model=not args.no_model_check, grid_budget=args.grid_budget,
                         **opts)  # validated before it runs
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
    client = _client(args.scheduler) if args.scheduler else None
    # without --out the finished airspeeds go to a temporary folder, removed after a complete run and kept
    # (and named) after Ctrl-C, so that "saved; rerun to resume" is true
    folder, keep = args.out or Path(tempfile.mkdtemp(prefix="aerostate-rate-limits-")), False
    try:
        run = run_envelopes(folder, cfg, executor=client.get_executor() if client else None,
                            workers=args.workers, progress=False if args.quiet else None)
    except Interrupted as exc:
        if args.out is None and exc.saved:
            keep = True
            raise Interrupted(exc.saved, exc.total, exc.what, str(folder)) from None
        raise
    finally:
        if client is not None:
            client.close()
        if args.out is None and not keep:
            shutil.rmtree(folder, ignore_errors=True)
    [env] = run.envelopes
    records = env.records()
    if args.json:
        print(json.dumps([{k: clean(v) for k, v in r.items()} for r in records], indent=2, default=json_default))
    else:
        _print_limits(records, env, run)
    sys.stdout.flush()
    if args.plot:
        from ..report.plots import plot_envelope

        plot_envelope(env, args.plot)
    if any(r["status"] == NOT_REPRESENTATIVE for r in records):
        return EXIT_ACCURACY                   # the model-quality guard refused the LPV model (aerostate.lmi.quality)
    return EXIT_NO_ANSWER if any(r["status"] == "solver_failed" for r in records) else EXIT_OK


def _rate_escape(args: argparse.Namespace, fam) -> int:
    """``rate-limits --escape-from SPAN``: the escape's statement per airspeed (with ``--json`` its fields)."""
    from .escape import escape_record, escape_results

    try:
        results = escape_results(args, fam, family_aero_from_args(args, "an LPV model needs"))
    except InvalidParameterError as exc:
        if exc.field != "model":
            raise
        print(f"escape {exc.value}: the LPV model is refused ({exc.allowed})")
        return EXIT_ACCURACY                   # the model-quality guard refused the LPV model
    if args.json:
        print(json.dumps([{k: clean(v) for k, v in escape_record(e).items()} for e in results], indent=2,
                         default=json_default))
    else:
        for e in results:
            print(e.statement())
    return EXIT_OK


def _or(value, default):
    return default if value is None else value


def _print_limits(records: list[dict], env, run) -> None:
    """The envelope as a table: every lower bound marked ">=", the specification in words above it, and the
    model-quality guard of every airspeed below it."""
    from ..lmi.quality import NOT_REPRESENTATIVE

    print(f"rate limits, {env.label}: {env.spec_words} (retraction as a positive rate; '>=': a lower bound, nothing "
          f"limits up to the search limit {env.search_limit:g} m/s)")
    print(f"{len(records)} airspeeds in {run.wall_time:.1f} s ({run.computed} computed, {run.reused} reused)")
    extra = [k for k in ("floquet", "profile") if any(r.get(f"{k}_status") or r.get(f"{k}_extension_status")
                                                     for r in records)]
    head = f"{'speed':>8} {'certified ext/ret':>18} {'transit ext/ret':>16}"
    head += "".join(f" {'floquet +-r':>12}" if k == "floquet" else f" {'profiles ext/ret':>17}" for k in extra)
    print(head + f" {'frozen ss ext/ret':>18} {'frozen pk ext/ret':>18}  status")

    def fmt(x, status: str | None) -> str:
        if x is None:
            return {"no_stable_rate": "none", "frozen_not_certified": "none",
                    NOT_REPRESENTATIVE: "refused"}.get(status, "-")
        return (">=" if status not in ("limited", None) else "") + f"{x:.2f}"

    def pair(r: dict, key: str) -> str:
        parts = [fmt(r.get(key.format(d)), r.get(key.format(d).replace("_limit", "_status") if key.endswith("_limit")
                                               else key.format(d) + "_status")) for d in ("extension", "retraction")]
        return "/".join(parts)

    for r in records:
        line = f"{r['speed']:8.2f} {pair(r, '{}_limit'):>18} {pair(r, 'simulated_{}_limit'):>16}"
        for k in extra:
            line += (f" {fmt(r.get('floquet_limit'), r.get('floquet_status')):>12}" if k == "floquet" else
                     f" {pair(r, 'profile_{}_limit'):>17}")
        print(line + f" {pair(r, 'frozen_ss_{}'):>18} {pair(r, 'frozen_pk_{}'):>18}  {r['status']}")
    for r in records:                           # limits whose grid budget ran out: the value so far
        for d in ("extension", "retraction"):
            if r.get(f"{d}_limit") is not None and r.get(f"{d}_converged") is False:
                print(f"at {r['speed']:.2f} m/s the {d} limit is not converged at {r.get(f'{d}_grid_spans')} spans "
                      f"({r[f'{d}_limit']:.2f} m/s so far, a proven lower bound; raise --grid-budget)")
    for r in records:                           # the model-quality guard of every airspeed (aerostate.lmi.quality)
        print(f"model at {r['speed']:.2f} m/s: {r.get('model_check', 'not checked')}"
              + (f"; {r['model_message']}" if r.get("model_status") == NOT_REPRESENTATIVE else ""))


def cmd_report(args: argparse.Namespace) -> int:
    from ..report import write_report

    def progress(i: int, n: int, name: str) -> None:
        if sys.stderr.isatty():
            print(f"report: section {i} of {n}: {name} ...", file=sys.stderr, flush=True)

    path = write_report(args.out, progress=progress)
    print(f"report written to {path}")
    return EXIT_OK
