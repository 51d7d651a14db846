"""Command-line interface: ``aerostate flutter | modes | report``.

Examples
--------
::

    aerostate flutter --wing goland --json
    aerostate flutter --wing my_wing.toml --density 0.9 --max-speed 250 --plot vg.png
    aerostate modes --wing goland --count 6 --json
    aerostate flutter --wing asapp --span 6.111 --outboard-ea 0.13 --spring-gj 0.01 --rate 10 --json
    aerostate study --out study --workers 2
    aerostate study --out study --time-domain --workers 2
    aerostate rate-limits --wing asapp --outboard-ea 0.13 --speeds 100:120:5 --json --plot envelope.png
    aerostate report --out report
"""

from __future__ import annotations

import argparse
import json
import logging
import math
import sys

import numpy as np
from typing import Any, Sequence

from .errors import AerostateError, InvalidParameterError
from .lmi import DEFAULT_GAMMA_FACTOR as DEFAULT_GAMMA_FACTOR_CLI
from .model import DEFAULT_MODES, build_model
from .wing import ASAPP_ELEMENTS, PRESETS, Wing, asapp, resolve_wing

__all__ = ["main", "build_parser"]

log = logging.getLogger("aerostate")


def _asapp_given(args: argparse.Namespace) -> list[str]:
    return [f"--{k.replace('_', '-')}" for k in ("span", "outboard_ea", "spring_gj")
            if getattr(args, k, None) is not None]


def _wing_from_args(args: argparse.Namespace) -> Wing:
    given = _asapp_given(args)
    if args.wing == "asapp":
        kwargs = {"span": 6.111 if args.span is None else args.span}
        if args.outboard_ea is not None:
            kwargs["outboard_ea"] = args.outboard_ea
        if args.spring_gj is not None:
            kwargs["spring_gj"] = args.spring_gj
        if getattr(args, "elements", None) is not None:
            raise InvalidParameterError("--elements", args.elements, "the ASAPP wing has several sections; "
                                        "use --inboard-elements / --outboard-elements")
        if args.inboard_elements is not None or args.outboard_elements is not None:
            n_in = args.inboard_elements or ASAPP_ELEMENTS[0]
            n_out = args.outboard_elements or ASAPP_ELEMENTS[1]
            kwargs["elements"] = (n_in, n_out)
        wing = asapp(**kwargs)
    else:
        if given:
            raise InvalidParameterError(given[0], getattr(args, given[0][2:].replace("-", "_")),
                                        "--span, --outboard-ea and --spring-gj apply to --wing asapp only")
        wing = resolve_wing(args.wing)
    if getattr(args, "elements", None) is not None:
        wing = wing.with_elements(args.elements)
    if getattr(args, "density", None) is not None:
        wing = wing.with_density(args.density)
    return wing


def _json_default(o: Any) -> Any:
    if hasattr(o, "tolist"):
        return o.tolist()
    if isinstance(o, complex):
        return [o.real, o.imag]
    raise TypeError(type(o).__name__)


def _clean(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def cmd_flutter(args: argparse.Namespace) -> int:
    from .stability import PKOptions, divergence, flutter

    wing = _wing_from_args(args)
    model = build_model(wing, modes=args.modes)
    flutter_mode = None
    if args.rate:
        # follow the mode that flutters at rate 0 (MODEL.md section 5)
        flutter_mode = flutter(model, wing.density, max_speed=args.max_speed).flutter_mode
        model = model.at_rate(args.rate)
    plot_opts = {"continue_past": 0.3, "options": PKOptions(max_step_fraction=0.01)} if args.plot else {}
    if args.method == "ss":
        plot_opts.update(rfa=args.rfa, lags=args.lags)
    result = flutter(model, wing.density, max_speed=args.max_speed, flutter_mode=flutter_mode, method=args.method,
                     **plot_opts)
    full = build_model(wing, modes=None) if args.modes is not None else model
    div = divergence(full, wing.density)
    if args.plot:
        from .plots import plot_vg

        plot_vg(result, args.plot, title=f"{wing.name}: p-k V-g / V-f")
    if args.json:
        out = result.to_dict()
        out.update({
            "wing": wing.name, "span": wing.span, "elements": wing.total_elements, "modes": args.modes,
            "rate": args.rate, "frozen_time": True,
            "divergence_speed": div.divergence_speed, "divergence_status": div.status,
            "divergence_note": "static divergence of the frozen span (rate independent: computed at rate 0)",
        })
        if args.wing == "asapp":
            out.update({"outboard_ea": wing.sections[-1].elastic_axis,
                        "spring_gj": wing.sections[1].GJ / wing.sections[0].GJ,
                        "elements_inboard": wing.sections[0].elements,
                        "elements_outboard": wing.sections[-1].elements})
        print(json.dumps({k: _clean(v) for k, v in out.items()}, default=_json_default))
    else:
        print(f"wing {wing.name}: span {wing.span:g} m, {wing.total_elements} elements, density {wing.density:g} kg/m^3"
              + (f", frozen-time morphing rate {args.rate:g} m/s" if args.rate else ""))
        print(f"flutter:    {result.message}")
        print(f"divergence: {div.message}")
        for j, a, b in result.unstable_ranges:
            print(f"  mode {j} ({result.mode_labels[j]}) unstable from {a:.4g} to {b:.4g} m/s")
    return 0 if result.converged else 3


def cmd_modes(args: argparse.Namespace) -> int:
    from .modes import modes

    wing = _wing_from_args(args)
    m = modes(wing, count=args.count)
    if args.json:
        print(json.dumps({"frequencies": m.frequencies.tolist(), "labels": list(m.labels),
                          "frequencies_hz": m.frequencies_hz.tolist()}))
    else:
        for j, (w, lab) in enumerate(zip(m.frequencies, m.labels)):
            print(f"{j + 1:3d}  {w:12.4f} rad/s  {w / (2 * math.pi):10.4f} Hz  {lab}")
    return 0


def _floats(text: str, name: str) -> tuple[float, ...]:
    try:
        return tuple(float(x) for x in text.replace(",", " ").split())
    except ValueError:
        raise InvalidParameterError(name, text, "give numbers separated by spaces or commas") from None


def _rates(text: str) -> tuple[float, ...]:
    parts = text.split(":")
    if len(parts) != 3:
        raise InvalidParameterError("--rates", text, "use LO:HI:N, e.g. -10:10:41")
    try:
        lo, hi, n = float(parts[0]), float(parts[1]), int(parts[2])
    except ValueError:
        raise InvalidParameterError("--rates", text, "use LO:HI:N with numbers, N an integer") from None
    if n < 2 or hi <= lo:
        raise InvalidParameterError("--rates", text, "need HI > LO and N >= 2")
    return tuple(float(x) for x in np.linspace(lo, hi, n))


def cmd_study(args: argparse.Namespace) -> int:
    from .study import StudyConfig, run_study, write_outputs

    kwargs: dict[str, Any] = {}
    if args.spans:
        kwargs["spans"] = _floats(args.spans, "--spans")
    if args.rates:
        kwargs["rates"] = _rates(args.rates)
    if args.outboard_ea:
        kwargs["outboard_ea"] = _floats(args.outboard_ea, "--outboard-ea")
    if args.spring_gj:
        kwargs["spring_gj"] = _floats(args.spring_gj, "--spring-gj")
    if args.modes is not None:
        kwargs["modes"] = args.modes
    cfg = StudyConfig(**kwargs)
    executor = None
    client = None
    if args.scheduler:
        try:
            from distributed import Client
        except ImportError:
            raise InvalidParameterError("--scheduler", args.scheduler, "needs dask.distributed: "
                                        "pip install 'aerostate[distributed]'") from None
        client = Client(args.scheduler)
        executor = client.get_executor()
    td_cfg = None
    if args.time_domain:
        from .timestudy import TimeDomainConfig

        td_kwargs = {k: kwargs[k] for k in ("spans", "outboard_ea", "spring_gj", "modes") if k in kwargs}
        if args.maneuver_rates:
            td_kwargs["maneuver_rates"] = _floats(args.maneuver_rates, "--maneuver-rates")
        if args.local_rates:
            td_kwargs["local_rates"] = _floats(args.local_rates, "--local-rates")
        td_cfg = TimeDomainConfig(**td_kwargs)          # validated before anything runs
    elif args.maneuver_rates or args.local_rates:
        raise InvalidParameterError("--maneuver-rates" if args.maneuver_rates else "--local-rates",
                                    args.maneuver_rates or args.local_rates, "they apply with --time-domain only")
    td = None
    try:
        result = run_study(args.out, cfg, executor=executor, workers=args.workers,
                           progress=False if args.quiet else None)
        if td_cfg is not None:
            from .timestudy import run_time_domain

            td = run_time_domain(args.out, td_cfg, executor=executor, workers=args.workers,
                                 progress=False if args.quiet else None)
    finally:
        if client is not None:
            client.close()
    paths = write_outputs(result, args.out)
    print(f"study: {len(result.rows)} flutter points ({result.computed} groups computed, {result.reused} reused) "
          f"in {result.wall_time:.1f} s -> {result.csv_path}, " + ", ".join(p.name for p in paths))
    if td is not None:
        from .timestudy import write_time_domain_outputs

        td_paths = write_time_domain_outputs(td, args.out, frozen_rows=result.rows)
        print(f"time domain: {len(td.rows)} rows ({td.computed} cases computed, {td.reused} reused) in "
              f"{td.wall_time:.1f} s -> {td.csv_path}, " + ", ".join(p.name for p in td_paths))
    return 0


def cmd_statespace(args: argparse.Namespace) -> int:
    from .statespace import statespace

    wing = _wing_from_args(args)
    sys_ = statespace(wing, args.speed, density=wing.density, rate=args.rate, modes=args.modes, lags=args.lags,
                      rfa=args.rfa)
    data = {"A": sys_.A, "B": sys_.B, "C": sys_.C, "D": sys_.D,
            "states": np.array(sys_.state_labels), "inputs": np.array(sys_.input_labels),
            "outputs": np.array(sys_.output_labels), "speed": args.speed, "density": wing.density,
            "rate": args.rate}
    out = str(args.out)
    if out.endswith(".npz"):
        np.savez(out, **data)
    elif out.endswith(".mat"):
        import scipy.io

        scipy.io.savemat(out, data)
    else:
        raise InvalidParameterError("--out", out, "the file name must end in .npz or .mat")
    print(f"state-space model ({sys_.nstates} states, inputs {sys_.input_labels}, outputs {sys_.output_labels}) "
          f"written to {out}")
    return 0


def cmd_simulate(args: argparse.Namespace) -> int:
    import csv
    from functools import partial

    from .maneuver import simulate_family
    from .schedule import ramp

    if args.wing != "asapp":
        raise InvalidParameterError("--wing", args.wing, "simulate needs a morphing wing family: use --wing asapp")
    fam = partial(asapp, outboard_ea=0.33 if args.outboard_ea is None else args.outboard_ea,
                  spring_gj=1.0 if args.spring_gj is None else args.spring_gj)
    sched = ramp(args.start, args.end, args.rate, smoothing=args.smoothing)
    res = simulate_family(fam, args.speed, sched, method="magnus4", step=args.step,
                          t_end=args.t_end if args.t_end else None)
    cols = ["t", "span", "rate", *res.outputs, "energy", "action"]
    with open(args.out, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(cols)
        for i in range(res.t.size):
            w.writerow([res.t[i], res.span[i], res.rate[i], *(res.outputs[k][i] for k in res.outputs),
                        res.energy[i], res.action[i]])
    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, axes = plt.subplots(3, 1, figsize=(7, 7), sharex=True)
        axes[0].plot(res.t, res.span)
        axes[0].set_ylabel("span (m)")
        axes[1].plot(res.t, res.outputs["tip_twist"])
        axes[1].set_ylabel("tip twist (rad)")
        axes[2].semilogy(res.t, res.action)
        axes[2].set_ylabel("action E/omega")
        axes[2].set_xlabel("time (s)")
        fig.tight_layout()
        fig.savefig(args.plot, dpi=110)
    print(f"simulate: status {res.status} ({res.message}); {res.t.size} samples -> {args.out}")
    return 0 if res.success else 3


def _speed_range(text: str) -> tuple[float, ...]:
    parts = text.split(":")
    try:
        if len(parts) == 3:
            lo, hi, n = float(parts[0]), float(parts[1]), int(parts[2])
            if n < 1 or hi < lo or lo <= 0:
                raise ValueError
            return tuple(float(x) for x in np.linspace(lo, hi, n))
        speeds = tuple(float(x) for x in text.replace(",", " ").split())
        if not speeds or not all(math.isfinite(v) and v > 0 for v in speeds):
            raise ValueError
        return speeds
    except ValueError:
        raise InvalidParameterError("--speeds", text, "use LO:HI:N (0 < LO <= HI, N >= 1) or a list of "
                                    "airspeeds, e.g. 100:120:5") from None


def _span_pair(text: str) -> tuple[float, float]:
    parts = text.split(":")
    try:
        lo, hi = float(parts[0]), float(parts[1])
        if len(parts) != 2 or not 0 < lo < hi:
            raise ValueError
    except (ValueError, IndexError):
        raise InvalidParameterError("--spans", text, "use LO:HI half spans (m) with 0 < LO < HI, "
                                    "e.g. 6.096:7.62") from None
    return lo, hi


def cmd_rate_limits(args: argparse.Namespace) -> int:
    from functools import partial

    from .envelope import morphing_envelope

    if args.wing != "asapp":
        raise InvalidParameterError("--wing", args.wing, "rate limits need a morphing wing family: use --wing asapp")
    ea = 0.33 if args.outboard_ea is None else args.outboard_ea
    gj = 1.0 if args.spring_gj is None else args.spring_gj
    fam = partial(asapp, outboard_ea=ea, spring_gj=gj)
    speeds = _speed_range(args.speeds)
    spans = _span_pair(args.spans)
    opts = {k: getattr(args, k) for k in ("modes", "lags", "points") if getattr(args, k) is not None}
    executor = None
    if args.workers > 1 and len(speeds) > 1:
        from .envelope import sdp_pool

        executor = sdp_pool(args.workers)
    try:
        env = morphing_envelope(fam, speeds, spans=spans, decay=args.decay, decay_fraction=args.decay_fraction,
                                gamma=args.gamma,
                                gamma_factor=args.gamma_factor, acceleration=args.acceleration, tolerance=args.tolerance,
                                search_limit=args.search_limit, pk=not args.no_pk, executor=executor,
                                label=f"ASAPP EA {ea:g}c, spring {100 * gj:g}% GJ", **opts)
    finally:
        if executor is not None:
            executor.shutdown()
    records = env.records()
    if args.plot:
        from .plots import plot_envelope

        plot_envelope(env, args.plot)
    if args.json:
        print(json.dumps([{k: _clean(v) for k, v in r.items()} for r in records], indent=2, default=_json_default))
    else:
        gam = f"{args.gamma:g}" if args.gamma else f"{args.gamma_factor:g} x frozen"
        dec = f"{args.decay:g} 1/s" if args.decay is not None else f"{args.decay_fraction:g} x frozen"
        print(f"rate limits, ASAPP EA {ea:g}c spring {100 * gj:g}% GJ, spans {spans[0]:g}-{spans[1]:g} m, "
              f"decay {dec}, gamma {gam} (retraction as a positive rate)")
        print(f"{'speed':>8} {'extension':>10} {'retraction':>11} {'frozen ss ext/ret':>19} {'frozen pk ext/ret':>19}"
              "  status")

        def fmt(x: float | None) -> str:  # ">=": nothing found up to the search limit (a lower bound)
            return "-" if x is None else (">=" if x >= args.search_limit else "") + f"{x:.2f}"

        for r in records:
            print(f"{r['speed']:8.2f} {fmt(r['extension_limit']):>10} {fmt(r['retraction_limit']):>11} "
                  f"{fmt(r['frozen_ss_extension']) + '/' + fmt(r['frozen_ss_retraction']):>19} "
                  f"{fmt(r['frozen_pk_extension']) + '/' + fmt(r['frozen_pk_retraction']):>19}  {r['status']}")
    return 3 if any(r["status"] == "solver_failed" for r in records) else 0


def cmd_report(args: argparse.Namespace) -> int:
    from .report import write_report

    path = write_report(args.out)
    print(f"report written to {path}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``aerostate`` command."""
    p = argparse.ArgumentParser(prog="aerostate", description="Aeroelastic analysis of (span-morphing) wings.")
    p.add_argument("-v", "--verbose", action="store_true", help="log progress to stderr")
    sub = p.add_subparsers(dest="command", required=True)

    def wing_args(sp: argparse.ArgumentParser) -> None:
        sp.add_argument("--wing", required=True, help=f"preset ({', '.join(sorted(PRESETS))}) or PATH.toml")
        sp.add_argument("--elements", type=int, help="element count of a one-section wing")
        sp.add_argument("--density", type=float, help="air density (kg/m^3), default the wing's")

    f = sub.add_parser("flutter", help="p-k flutter and divergence (frozen-time with --rate)")
    wing_args(f)
    f.add_argument("--span", type=float, help="ASAPP half span (m), default 6.111")
    f.add_argument("--outboard-ea", type=float, help="ASAPP outboard elastic axis (chord fraction), default 0.33")
    f.add_argument("--spring-gj", type=float, help="ASAPP spring GJ as a fraction of Goland's, default 1.0")
    f.add_argument("--inboard-elements", type=int, help="ASAPP inboard elements")
    f.add_argument("--outboard-elements", type=int, help="ASAPP outboard elements")
    f.add_argument("--rate", type=float, default=0.0, help="frozen-time morphing rate (m/s), + extension")
    f.add_argument("--method", choices=("pk", "ss"), default="pk",
                   help="pk: exact Theodorsen p-k; ss: eigenvalues of the state-space A over speed")
    f.add_argument("--rfa", choices=("roger", "minimum-state"), default="roger", help="aerodynamics of --method ss")
    f.add_argument("--lags", type=int, help="lag terms (roger, default 4) / aerodynamic states (minimum-state, "
                   "default 12) of --method ss")
    f.add_argument("--max-speed", type=float, help="highest speed searched (m/s), default 340")
    f.add_argument("--modes", type=int, default=DEFAULT_MODES, help=f"modal basis size (default {DEFAULT_MODES})")
    f.add_argument("--json", action="store_true", help="print one JSON object")
    f.add_argument("--plot", metavar="FILE.png", help="write V-g / V-f diagrams")
    f.set_defaults(func=cmd_flutter)

    m = sub.add_parser("modes", help="in-vacuo natural frequencies")
    wing_args(m)
    m.add_argument("--count", type=int, default=10, help="number of modes (default 10)")
    m.add_argument("--json", action="store_true", help='print {"frequencies": [...]} (rad/s)')
    m.set_defaults(func=cmd_modes)

    ss = sub.add_parser("statespace", help="frozen-time LTI model A, B, C, D with signal names (.npz or .mat)")
    wing_args(ss)
    for flag, kw in (("--span", dict(type=float, help="ASAPP half span (m)")),
                     ("--outboard-ea", dict(type=float, help="ASAPP outboard elastic axis")),
                     ("--spring-gj", dict(type=float, help="ASAPP spring GJ fraction")),
                     ("--inboard-elements", dict(type=int, help="ASAPP inboard elements")),
                     ("--outboard-elements", dict(type=int, help="ASAPP outboard elements"))):
        ss.add_argument(flag, **kw)
    ss.add_argument("--speed", type=float, required=True, help="airspeed (m/s)")
    ss.add_argument("--rate", type=float, default=0.0, help="frozen-time morphing rate (m/s)")
    ss.add_argument("--modes", type=int, default=DEFAULT_MODES, help="modal basis size")
    ss.add_argument("--lags", type=int, help="lag terms (roger, default 4) or aerodynamic states (minimum-state, "
                    "default 12)")
    ss.add_argument("--rfa", choices=("roger", "minimum-state"), default="roger")
    ss.add_argument("--out", required=True, help="FILE.npz or FILE.mat")
    ss.set_defaults(func=cmd_statespace)

    sm = sub.add_parser("simulate", help="time simulation of a span-morphing maneuver (CSV and plot)")
    sm.add_argument("--wing", default="asapp", help="asapp (the morphing family)")
    sm.add_argument("--outboard-ea", type=float, help="ASAPP outboard elastic axis, default 0.33")
    sm.add_argument("--spring-gj", type=float, help="ASAPP spring GJ fraction, default 1")
    sm.add_argument("--speed", type=float, required=True, help="airspeed (m/s)")
    sm.add_argument("--start", type=float, default=6.096, help="start span (m)")
    sm.add_argument("--end", type=float, default=7.62, help="end span (m)")
    sm.add_argument("--rate", type=float, default=10.0, help="morphing rate magnitude (m/s)")
    sm.add_argument("--smoothing", type=float, default=0.0, help="smooth start/stop time (s)")
    sm.add_argument("--t-end", type=float, help="end time (s), default the maneuver's duration")
    sm.add_argument("--step", type=float, default=5e-4, help="Magnus step (s)")
    sm.add_argument("--out", required=True, help="time histories, CSV")
    sm.add_argument("--plot", help="PNG of span, tip twist and action")
    sm.set_defaults(func=cmd_simulate)

    st = sub.add_parser("study", help="the paper's morphing-rate study (CSV, figures, summary)")
    st.add_argument("--out", required=True, help="output folder (reruns resume)")
    st.add_argument("--spans", help="half spans (m), default '6.111 6.858 7.605'")
    st.add_argument("--rates", help="LO:HI:N uniform rates (m/s); default 41 rates in [-10, 10], dense near 0")
    st.add_argument("--outboard-ea", help="outboard elastic axes, default '0.13 0.18 0.23 0.28 0.33'")
    st.add_argument("--spring-gj", help="spring GJ fractions, default '0.01 0.1 1'")
    st.add_argument("--modes", type=int, help=f"modal basis size (default {DEFAULT_MODES})")
    st.add_argument("--workers", type=int, default=2, help="worker processes (default 2; 1: serial)")
    st.add_argument("--scheduler", metavar="ADDRESS", help="dask.distributed scheduler address")
    st.add_argument("--quiet", action="store_true", help="no progress bar")
    st.add_argument("--time-domain", action="store_true",
                    help="also the time-domain boundaries (local windows and whole maneuvers, simulated) beside the "
                    "frozen-time curves: time_domain.csv, time_domain_span_*.png, time_domain.md; spans default "
                    "6.111, EA '0.13 0.33'; --spans/--outboard-ea/--spring-gj/--modes apply to both")
    st.add_argument("--maneuver-rates", help="rates of whole 6.096 <-> 7.62 m maneuvers (m/s, + extension), "
                    "default '-10 -5 -2 -1 1 2 5 10' (with --time-domain)")
    st.add_argument("--local-rates", help="rates of the local windows (m/s), default '-1 -0.5 -0.25 0 0.25 0.5 1' "
                    "(with --time-domain)")
    st.set_defaults(func=cmd_study)

    rl = sub.add_parser("rate-limits", help="LMI-certified extension/retraction rate limits against airspeed")
    rl.add_argument("--wing", default="asapp", help="asapp (the morphing family)")
    rl.add_argument("--outboard-ea", type=float, help="ASAPP outboard elastic axis, default 0.33")
    rl.add_argument("--spring-gj", type=float, help="ASAPP spring GJ fraction, default 1")
    rl.add_argument("--speeds", required=True, help="airspeeds LO:HI:N or a list (m/s)")
    rl.add_argument("--spans", default="6.096:7.62", help="span range LO:HI (m), default 6.096:7.62")
    rl.add_argument("--decay", type=float, help="required decay rate alpha (1/s); default --decay-fraction times "
                    "the frozen wing's own decay rate")
    rl.add_argument("--decay-fraction", type=float, default=0.5, help="see --decay (default 0.5)")
    rl.add_argument("--gamma", type=float, help="amplification bound on P (|x| grows at most sqrt(gamma)); "
                    "default --gamma-factor times the frozen wing's own bound")
    rl.add_argument("--gamma-factor", type=float, default=DEFAULT_GAMMA_FACTOR_CLI,
                    help=f"ratio of gamma to the frozen wing's bound when --gamma is not given "
                    f"(default {DEFAULT_GAMMA_FACTOR_CLI:g})")
    rl.add_argument("--acceleration", type=float, default=0.0, help="bound on the morphing acceleration (m/s^2)")
    rl.add_argument("--tolerance", type=float, default=0.25, help="rate tolerance of the search (m/s)")
    rl.add_argument("--search-limit", type=float, default=10.0, help="largest rate searched (m/s), default 10")
    rl.add_argument("--modes", type=int, help="LPV modal basis size (default 3)")
    rl.add_argument("--lags", type=int, help="Roger lags of the LPV model (default 2)")
    rl.add_argument("--points", type=int, help="LPV grid spans (default 5)")
    rl.add_argument("--workers", type=int, default=2, help="processes over airspeeds (default 2)")
    rl.add_argument("--no-pk", action="store_true", help="skip the frozen-time p-k limits")
    rl.add_argument("--json", action="store_true", help="JSON list of records")
    rl.add_argument("--plot", help="PNG of the morphing envelope")
    rl.set_defaults(func=cmd_rate_limits)

    r = sub.add_parser("report", help="write the validation report (markdown + PNG)")
    r.add_argument("--out", required=True, help="output folder")
    r.set_defaults(func=cmd_report)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``aerostate`` console script; returns the exit status.

    Exit status 0 on success, 2 on bad input (message on stderr), 3 when a flutter
    search ended without a definite answer (tracking failed).
    """
    argv = list(sys.argv[1:] if argv is None else argv)
    # "--rates -10:10:41" would read as an option: glue a negative range to its flag
    for i in range(len(argv) - 1):
        if argv[i] in ("--rates", "--rate", "--speeds", "--maneuver-rates", "--local-rates") and argv[i + 1].startswith("-") and argv[i + 1][1:2].isdigit():
            argv[i:i + 2] = [f"{argv[i]}={argv[i + 1]}", ""]
    args = build_parser().parse_args([a for a in argv if a != ""])
    logging.basicConfig(level=logging.INFO if args.verbose else logging.WARNING,
                        format="%(levelname)s %(name)s: %(message)s")
    try:
        return args.func(args)
    except AerostateError as exc:
        print(f"aerostate: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
