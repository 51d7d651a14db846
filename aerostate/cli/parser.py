"""The argument parser of ``aerostate``: one function per subcommand."""

from __future__ import annotations

import argparse

from ..lmi.limits import DEFAULT_GAMMA_FACTOR as DEFAULT_GAMMA_FACTOR_CLI
from ..model import DEFAULT_MODES
from ..wing import PRESETS
from .commands import cmd_flutter, cmd_modes, cmd_rate_limits, cmd_report, cmd_simulate, cmd_statespace, cmd_study

__all__ = ["build_parser"]


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``aerostate`` command."""
    p = argparse.ArgumentParser(prog="aerostate", description="Aeroelastic analysis of (span-morphing) wings.")
    p.add_argument("-v", "--verbose", action="store_true", help="log progress to stderr")
    sub = p.add_subparsers(dest="command", required=True)
    _add_flutter(sub)
    _add_modes(sub)
    _add_statespace(sub)
    _add_simulate(sub)
    _add_study(sub)
    _add_rate_limits(sub)
    _add_report(sub)
    return p


def _wing_args(sp: argparse.ArgumentParser) -> None:
    """The options every single-wing command takes."""
    sp.add_argument("--wing", required=True, help=f"preset ({', '.join(sorted(PRESETS))}) or PATH.toml")
    sp.add_argument("--elements", type=int, help="element count of a one-section wing")
    sp.add_argument("--density", type=float, help="air density (kg/m^3), default the wing's")


def _add_flutter(sub) -> None:
    """The ``flutter`` subcommand."""
    f = sub.add_parser("flutter", help="p-k flutter and divergence (frozen-time with --rate)")
    _wing_args(f)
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


def _add_modes(sub) -> None:
    """The ``modes`` subcommand."""
    m = sub.add_parser("modes", help="in-vacuo natural frequencies")
    _wing_args(m)
    m.add_argument("--count", type=int, default=10, help="number of modes (default 10)")
    m.add_argument("--json", action="store_true", help='print {"frequencies": [...]} (rad/s)')
    m.set_defaults(func=cmd_modes)


def _add_statespace(sub) -> None:
    """The ``statespace`` subcommand."""
    ss = sub.add_parser("statespace", help="frozen-time LTI model A, B, C, D with signal names (.npz or .mat)")
    _wing_args(ss)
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


def _add_simulate(sub) -> None:
    """The ``simulate`` subcommand."""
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


def _add_study(sub) -> None:
    """The ``study`` subcommand."""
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
    st.add_argument("--local-rates", help="rates of the local windows (m/s), default '-1 -0.5 -0.2 -0.1 0 0.1 0.2 0.5 1' "
                    "(with --time-domain)")
    st.add_argument("--round-trip-rates", help="round trips 6.096 <-> 7.62 m (m/s, sign: first leg), default "
                    "'-5 -2 -1 1 2 5'; 'none' for none (with --time-domain)")
    st.add_argument("--floquet-rates", help="peak rates of triangle waves over 6.096-7.62 m (Floquet, m/s), default "
                    "'2 5' (and a sine wave at 2); 'none' for none (with --time-domain)")
    st.add_argument("--norms", help="growth measures, default 'action energy tip_twist tip_plunge root_bending_moment' "
                    "(with --time-domain)")
    st.add_argument("--cycles", type=float, help="local window length in flutter cycles, default 12 (with --time-domain)")
    st.add_argument("--aero-terms", help="optional aerodynamic terms: 'convected_lags', 'eulerian_apparent_mass' "
                    "(with --time-domain; default none)")
    st.set_defaults(func=cmd_study)


def _add_rate_limits(sub) -> None:
    """The ``rate-limits`` subcommand."""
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


def _add_report(sub) -> None:
    """The ``report`` subcommand."""
    r = sub.add_parser("report", help="write the validation report (markdown + PNG)")
    r.add_argument("--out", required=True, help="output folder")
    r.set_defaults(func=cmd_report)
