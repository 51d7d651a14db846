"""The subcommands of ``aerostate``: each takes the parsed arguments and returns the exit status."""

from __future__ import annotations

import argparse
import json
import math
from typing import Any

import numpy as np

from ..errors import InvalidParameterError
from ..model import build_model
from ..wing import asapp
from .options import clean, floats, json_default, rates, span_pair, speed_range, wing_from_args

__all__ = ["cmd_flutter", "cmd_modes", "cmd_rate_limits", "cmd_report", "cmd_simulate", "cmd_statespace",
           "cmd_study"]


def cmd_flutter(args: argparse.Namespace) -> int:
    from ..stability import PKOptions, divergence, flutter

    wing = wing_from_args(args)
    model = build_model(wing, modes=args.modes)
    flutter_mode = None
    if args.rate:
        # follow the mode that flutters at rate 0 (docs/model.md section 5)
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
        from ..report.plots import plot_vg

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
        print(json.dumps({k: clean(v) for k, v in out.items()}, default=json_default))
    else:
        print(f"wing {wing.name}: span {wing.span:g} m, {wing.total_elements} elements, density {wing.density:g} kg/m^3"
              + (f", frozen-time morphing rate {args.rate:g} m/s" if args.rate else ""))
        print(f"flutter:    {result.message}")
        print(f"divergence: {div.message}")
        for j, a, b in result.unstable_ranges:
            print(f"  mode {j} ({result.mode_labels[j]}) unstable from {a:.4g} to {b:.4g} m/s")
    return 0 if result.converged else 3


def cmd_modes(args: argparse.Namespace) -> int:
    from ..structure.modes import modes

    wing = wing_from_args(args)
    m = modes(wing, count=args.count)
    if args.json:
        print(json.dumps({"frequencies": m.frequencies.tolist(), "labels": list(m.labels),
                          "frequencies_hz": m.frequencies_hz.tolist()}))
    else:
        for j, (w, lab) in enumerate(zip(m.frequencies, m.labels)):
            print(f"{j + 1:3d}  {w:12.4f} rad/s  {w / (2 * math.pi):10.4f} Hz  {lab}")
    return 0


def cmd_study(args: argparse.Namespace) -> int:
    from ..report.outputs import write_study_outputs
    from ..studies.frozen import StudyConfig, run_study

    kwargs: dict[str, Any] = {}
    if args.spans:
        kwargs["spans"] = floats(args.spans, "--spans")
    if args.rates:
        kwargs["rates"] = rates(args.rates)
    if args.outboard_ea:
        kwargs["outboard_ea"] = floats(args.outboard_ea, "--outboard-ea")
    if args.spring_gj:
        kwargs["spring_gj"] = floats(args.spring_gj, "--spring-gj")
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
        from ..studies.timedomain import TimeDomainConfig

        td_kwargs = {k: kwargs[k] for k in ("spans", "outboard_ea", "spring_gj", "modes") if k in kwargs}
        if args.maneuver_rates:
            td_kwargs["maneuver_rates"] = floats(args.maneuver_rates, "--maneuver-rates")
        if args.local_rates:
            td_kwargs["local_rates"] = floats(args.local_rates, "--local-rates")
        td_kwargs.update(_time_domain_options(args))
        td_cfg = TimeDomainConfig(**td_kwargs)          # validated before anything runs
    elif any(getattr(args, k, None) is not None and getattr(args, k) != "" for k in _TD_ONLY):
        k = next(k for k in _TD_ONLY if getattr(args, k, None) not in (None, ""))
        raise InvalidParameterError("--" + k.replace("_", "-"), getattr(args, k), "it applies with --time-domain only")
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
    paths = write_study_outputs(result, args.out)
    print(f"study: {len(result.rows)} flutter points ({result.computed} groups computed, {result.reused} reused) "
          f"in {result.wall_time:.1f} s -> {result.csv_path}, " + ", ".join(p.name for p in paths))
    if td is not None:
        from ..report.outputs import write_time_domain_outputs

        td_paths = write_time_domain_outputs(td, args.out, frozen_rows=result.rows)
        print(f"time domain: {len(td.rows)} rows ({td.computed} cases computed, {td.reused} reused) in "
              f"{td.wall_time:.1f} s -> {td.csv_path}, " + ", ".join(p.name for p in td_paths))
    return 0


_TD_ONLY = ("maneuver_rates", "local_rates", "round_trip_rates", "floquet_rates", "norms", "cycles", "aero_terms")


def _time_domain_options(args: argparse.Namespace) -> dict:
    """The time-domain study's own options (rates of round trips and Floquet waves, norms, window, terms)."""
    out: dict = {}
    for key, name in (("round_trip_rates", "--round-trip-rates"), ("floquet_rates", "--floquet-rates")):
        text = getattr(args, key, None)
        if text is not None:
            out[key] = () if text.strip().lower() == "none" else floats(text, name)
            if key == "floquet_rates" and text.strip().lower() == "none":
                out["floquet_sine_rates"] = ()
    for key in ("norms", "aero_terms"):
        text = getattr(args, key, None)
        if text is not None:
            out[key] = tuple(text.replace(",", " ").split())
    if getattr(args, "cycles", None) is not None:
        out["cycles"] = args.cycles
    return out


def cmd_statespace(args: argparse.Namespace) -> int:
    from ..lti.system import statespace

    wing = wing_from_args(args)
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

    from ..schedule import ramp
    from ..timedomain.maneuver import simulate_family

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


def cmd_rate_limits(args: argparse.Namespace) -> int:
    from functools import partial

    from ..lmi.envelope import morphing_envelope

    if args.wing != "asapp":
        raise InvalidParameterError("--wing", args.wing, "rate limits need a morphing wing family: use --wing asapp")
    ea = 0.33 if args.outboard_ea is None else args.outboard_ea
    gj = 1.0 if args.spring_gj is None else args.spring_gj
    fam = partial(asapp, outboard_ea=ea, spring_gj=gj)
    speeds = speed_range(args.speeds)
    spans = span_pair(args.spans)
    opts = {k: getattr(args, k) for k in ("modes", "lags", "points") if getattr(args, k) is not None}
    executor = None
    if args.workers > 1 and len(speeds) > 1:
        from ..lmi.envelope import sdp_pool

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
        from ..report.plots import plot_envelope

        plot_envelope(env, args.plot)
    if args.json:
        print(json.dumps([{k: clean(v) for k, v in r.items()} for r in records], indent=2, default=json_default))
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
    from ..report import write_report

    path = write_report(args.out)
    print(f"report written to {path}")
    return 0
