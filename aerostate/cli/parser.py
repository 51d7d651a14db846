"""The argument parser of ``aerostate``: one function per subcommand, every value typed and checked."""

from __future__ import annotations

import argparse
import sys
from typing import NoReturn

from ..checks import MAX_DENSITY
from ..envelope import DEFAULT_DECAY_FRACTION, DEFAULT_GAMMA_FACTOR, DEFAULT_GRID_BUDGET
from ..envelope.escape import DEFAULT_ESCAPE_AMPLIFICATION, DEFAULT_ESCAPE_MAX_RATE
from ..model import DEFAULT_MODES
from ..wing import PRESETS
from .commands import cmd_flutter, cmd_modes, cmd_rate_limits, cmd_report, cmd_simulate, cmd_statespace, cmd_study
from ..timedomain.adiabatic import NORMS
from ..timedomain.family import AERO_TERMS
from .options import (aero_choice, choices, count, mach, names, number, numbers, numbers_or_none, output_dir, output_file,
                      panels, rate_range, scheduler, span_pair, speed_list)

__all__ = ["Parser", "build_parser"]

#: Exit status of a bad command line or bad input (argparse's own convention).
EXIT_INPUT = 2
#: Figure formats matplotlib writes.
FIGURES = (".png", ".pdf", ".svg")


class Parser(argparse.ArgumentParser):
    """An ``ArgumentParser`` whose errors are one line (``aerostate CMD: error: ...``) and exit status 2."""

    def error(self, message: str) -> NoReturn:
        if message.startswith("argument ") and " is not allowed; " in message:
            message = message.split(": ", 1)[1]      # our converters already name the option
        self.exit(EXIT_INPUT, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``aerostate`` command."""
    from .. import __version__

    p = Parser(prog="aerostate", description="Aeroelastic analysis of (span-morphing) wings.")
    p.add_argument("--version", action="version", version=f"aerostate {__version__}")
    p.add_argument("-v", "--verbose", action="store_true", help="log progress (and solver details) to stderr")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND", parser_class=Parser)
    _add_flutter(sub)
    _add_modes(sub)
    _add_statespace(sub)
    _add_simulate(sub)
    _add_study(sub)
    _add_rate_limits(sub)
    _add_report(sub)
    return p


def _wing_args(sp: argparse.ArgumentParser) -> None:
    """The options every single-wing command takes (the ASAPP ones apply with ``--wing asapp``)."""
    sp.add_argument("--wing", required=True, help=f"preset ({', '.join(sorted(PRESETS))}) or PATH.toml")
    sp.add_argument("--elements", type=count("--elements"), help="element count of a one-section wing")
    sp.add_argument("--density", type=number("--density", low=0.0, low_open=True, high=MAX_DENSITY,
                                                      unit="kg/m^3"),
                    help="air density (kg/m^3), default the wing's")
    sp.add_argument("--span", type=number("--span", low=0.0, low_open=True, unit="m"),
                    help="ASAPP half span (m), default 6.111")
    sp.add_argument("--outboard-ea", type=number("--outboard-ea", low=0.0, high=1.0),
                    help="ASAPP outboard elastic axis (chord fraction), default 0.33")
    sp.add_argument("--spring-gj", type=number("--spring-gj", low=0.0, low_open=True),
                    help="ASAPP spring GJ as a fraction of Goland's, default 1.0")
    sp.add_argument("--inboard-elements", type=count("--inboard-elements"), help="ASAPP inboard elements, default 16")
    sp.add_argument("--outboard-elements", type=count("--outboard-elements"),
                    help="ASAPP outboard elements, default 6")
    _damping_arg(sp)


def _damping_arg(sp: argparse.ArgumentParser) -> None:
    """--structural-damping G (the V-g convention, docs/model.md section 3)."""
    sp.add_argument("--structural-damping", type=number("--structural-damping", low=0.0, high=1.0), metavar="G",
                    help="structural damping g = 2 zeta on every in-vacuo mode (V-g convention), in [0, 1]; "
                    "default the wing's (0 for the presets)")


def _family_args(sp: argparse.ArgumentParser) -> None:
    """The options of the commands that take the ASAPP family (``span -> Wing``)."""
    sp.add_argument("--wing", default="asapp", choices=("asapp",), help="asapp (the morphing family)")
    sp.add_argument("--outboard-ea", type=number("--outboard-ea", low=0.0, high=1.0),
                    help="ASAPP outboard elastic axis (chord fraction), default 0.33")
    sp.add_argument("--spring-gj", type=number("--spring-gj", low=0.0, low_open=True),
                    help="ASAPP spring GJ fraction, default 1")


def _aero_args(sp: argparse.ArgumentParser) -> None:
    """--aero, --panels, --mach (docs/dlm.md)."""
    sp.add_argument("--aero", type=aero_choice("--aero"), default="strip", metavar="{strip,dlm,FILE.npz}",
                    help="aerodynamics: Theodorsen strip theory, the doublet-lattice method, or a table of k and "
                    "Q[k, i, j] on the modes (.npz or .mat, computed elsewhere); default strip")
    sp.add_argument("--panels", type=panels("--panels"), metavar="NCxNS",
                    help="--aero dlm: chordwise x spanwise boxes of the half wing, default 12x36")
    sp.add_argument("--mach", type=mach("--mach"), help="--aero dlm: Mach number in [0, 1), default 0")


def _add_flutter(sub) -> None:
    """The ``flutter`` subcommand."""
    f = sub.add_parser("flutter", help="p-k flutter and divergence (frozen-time with --rate)")
    _wing_args(f)
    f.add_argument("--rate", type=number("--rate", unit="m/s"), default=0.0,
                   help="frozen-time morphing rate (m/s), + extension; default 0")
    f.add_argument("--method", choices=("pk", "ss"), default="pk",
                   help="pk: exact Theodorsen p-k; ss: eigenvalues of the state-space A over speed; default pk")
    f.add_argument("--rfa", choices=("roger", "minimum-state"),
                   help="aerodynamics of --method ss (refused with --method pk); default roger")
    f.add_argument("--lags", type=count("--lags", high=64), help="lag terms (roger, default 4) / aerodynamic "
                   "states (minimum-state, default 12) of --method ss")
    f.add_argument("--max-speed", type=number("--max-speed", low=0.0, low_open=True, unit="m/s"),
                   help="highest speed searched (m/s), default 340")
    f.add_argument("--modes", type=count("--modes"), default=DEFAULT_MODES,
                   help=f"modal basis size (default {DEFAULT_MODES})")
    f.add_argument("--json", action="store_true", help="print one JSON object")
    f.add_argument("--plot", type=output_file("--plot", FIGURES), metavar="FILE.png",
                   help="write V-g / V-f diagrams (.png, .pdf or .svg)")
    _aero_args(f)
    f.set_defaults(func=cmd_flutter)


def _add_modes(sub) -> None:
    """The ``modes`` subcommand."""
    m = sub.add_parser("modes", help="in-vacuo natural frequencies")
    _wing_args(m)
    m.add_argument("--count", type=count("--count"), default=10,
                   help="number of modes (default 10; at most the wing's degrees of freedom)")
    m.add_argument("--json", action="store_true", help='print {"frequencies": [...]} (rad/s)')
    m.set_defaults(func=cmd_modes)


def _add_statespace(sub) -> None:
    """The ``statespace`` subcommand."""
    ss = sub.add_parser("statespace", help="frozen-time LTI model A, B, C, D with signal names (.npz or .mat)")
    _wing_args(ss)
    ss.add_argument("--speed", type=number("--speed", low=0.0, low_open=True, unit="m/s"), required=True,
                    help="airspeed (m/s)")
    ss.add_argument("--rate", type=number("--rate", unit="m/s"), default=0.0,
                    help="frozen-time morphing rate (m/s); default 0")
    ss.add_argument("--modes", type=count("--modes"), default=DEFAULT_MODES,
                    help=f"modal basis size (default {DEFAULT_MODES})")
    ss.add_argument("--lags", type=count("--lags", high=64), help="lag terms (roger, default 4) or aerodynamic "
                    "states (minimum-state, default 12)")
    ss.add_argument("--rfa", choices=("roger", "minimum-state"), default="roger", help="default roger")
    ss.add_argument("--coordinates", choices=("modal", "energy"), default="modal",
                    help="modal: q, qdot and raw lag states; energy: the LPV model's well-scaled z with x = T z (the "
                    "file then also holds T); default modal")
    ss.add_argument("--out", type=output_file("--out", (".npz", ".mat")), required=True, help="FILE.npz or FILE.mat")
    _aero_args(ss)
    ss.add_argument("--focus", type=number("--focus", low=0.0, low_open=True),
                    help="--aero dlm or a table: reduced frequency (omega b / V) near which the fit is weighted, "
                    "e.g. the flutter point's; default uniform weights")
    _actuator_arg(ss)
    ss.add_argument("--sensors", type=names("--sensors"), metavar="NAMES",
                    help="outputs by name, comma separated (tip_twist, tip_plunge_acceleration, acceleration@3000mm, "
                    "actuator_torque, ...); default the wing's outputs")
    ss.set_defaults(func=cmd_statespace)


def _actuator_arg(sp: argparse.ArgumentParser) -> None:
    """--actuator-bandwidth RAD_PER_S (aerostate.lti.plant)."""
    sp.add_argument("--actuator-bandwidth", type=number("--actuator-bandwidth", low=0.0, low_open=True,
                                                          unit="rad/s"), metavar="RAD_PER_S",
                    help="first-order actuator lag on the torque (rad/s; 188.5 for 30 Hz); default an ideal actuator")


def _add_simulate(sub) -> None:
    """The ``simulate`` subcommand."""
    sm = sub.add_parser("simulate", help="time simulation of a span-morphing maneuver (CSV and plot)")
    _family_args(sm)
    _damping_arg(sm)
    _actuator_arg(sm)
    span = dict(low=0.0, low_open=True, unit="m")
    sm.add_argument("--speed", type=number("--speed", low=0.0, low_open=True, unit="m/s"), required=True,
                    help="airspeed (m/s)")
    sm.add_argument("--start", type=number("--start", **span), default=6.096, help="start span (m), default 6.096")
    sm.add_argument("--end", type=number("--end", **span), default=7.62, help="end span (m), default 7.62")
    sm.add_argument("--rate", type=number("--rate", low=0.0, low_open=True, unit="m/s"), default=10.0,
                    help="morphing rate magnitude (m/s), default 10")
    sm.add_argument("--smoothing", type=number("--smoothing", low=0.0, unit="s"), default=0.0,
                    help="smooth start/stop time (s), default 0")
    sm.add_argument("--t-end", type=number("--t-end", low=0.0, low_open=True, unit="s"),
                    help="end time (s), default the maneuver's duration")
    sm.add_argument("--step", type=number("--step", low=0.0, high=0.1, low_open=True, unit="s"), default=5e-4,
                    help="Magnus step (s), default 5e-4")
    sm.add_argument("--out", type=output_file("--out", (".csv",)), required=True, help="time histories, FILE.csv")
    sm.add_argument("--plot", type=output_file("--plot", FIGURES), help="figure of span, tip twist and action")
    _aero_args(sm)
    sm.set_defaults(func=cmd_simulate)


def _add_study(sub) -> None:
    """The ``study`` subcommand."""
    st = sub.add_parser("study", help="the paper's morphing-rate study (CSV, figures, summary)")
    st.add_argument("--out", type=output_dir("--out"), required=True, help="output folder (reruns resume)")
    st.add_argument("--spans", type=numbers("--spans", low=1.8288, low_open=True, unit="m"),
                    help="half spans (m), default '6.111 6.858 7.605'")
    st.add_argument("--rates", type=rate_range("--rates"),
                    help="LO:HI:N uniform rates (m/s); default 41 rates in [-10, 10], dense near 0")
    st.add_argument("--outboard-ea", type=numbers("--outboard-ea", low=0.0, high=1.0),
                    help="outboard elastic axes, default '0.13 0.18 0.23 0.28 0.33'")
    st.add_argument("--spring-gj", type=numbers("--spring-gj", low=0.0, low_open=True),
                    help="spring GJ fractions, default '0.01 0.1 1'")
    st.add_argument("--modes", type=count("--modes"), help=f"modal basis size (default {DEFAULT_MODES})")
    st.add_argument("--workers", type=count("--workers", high=256), default=2,
                    help="worker processes (default 2; 1: in this process)")
    st.add_argument("--scheduler", type=scheduler("--scheduler"), metavar="ADDRESS",
                    help="dask.distributed scheduler address [tcp://]HOST:PORT")
    st.add_argument("--quiet", action="store_true", help="no progress bar")
    _aero_args(st)
    st.add_argument("--time-domain", action="store_true",
                    help="also the time-domain boundaries (local windows and whole maneuvers, simulated) beside the "
                    "frozen-time curves: time_domain.csv, time_domain_span_*.png, time_domain.md; spans default "
                    "6.111, EA '0.13 0.33'; --spans/--outboard-ea/--spring-gj/--modes apply to both")
    st.add_argument("--maneuver-rates", type=numbers("--maneuver-rates", unit="m/s"),
                    help="rates of whole 6.096 <-> 7.62 m maneuvers (m/s, + extension), "
                    "default '-10 -5 -2 -1 1 2 5 10' (with --time-domain)")
    st.add_argument("--local-rates", type=numbers("--local-rates", unit="m/s"),
                    help="rates of the local windows (m/s), default '-1 -0.5 -0.2 -0.1 0 0.1 0.2 0.5 1' "
                    "(with --time-domain)")
    st.add_argument("--round-trip-rates", type=numbers_or_none("--round-trip-rates", unit="m/s"),
                    help="round trips 6.096 <-> 7.62 m (m/s, sign: first leg), default '-5 -2 -1 1 2 5'; 'none' for "
                    "none (with --time-domain)")
    st.add_argument("--floquet-rates", type=numbers_or_none("--floquet-rates", low=0.0, low_open=True, unit="m/s"),
                    help="peak rates of triangle waves over 6.096-7.62 m (Floquet, m/s), default '2 5' (and a sine "
                    "wave at 2); 'none' for none (with --time-domain)")
    st.add_argument("--norms", type=choices("--norms", NORMS),
                    help="growth measures, default 'action energy tip_twist tip_plunge root_bending_moment' "
                    "(with --time-domain)")
    st.add_argument("--cycles", type=number("--cycles", low=1.0),
                    help="local window length in flutter cycles, default 12 (with --time-domain)")
    st.add_argument("--aero-terms", type=choices("--aero-terms", AERO_TERMS),
                    help="optional aerodynamic terms: 'convected_lags', 'eulerian_apparent_mass' "
                    "(with --time-domain; off unless named)")
    st.set_defaults(func=cmd_study)


def _add_rate_limits(sub) -> None:
    """The ``rate-limits`` subcommand."""
    from ..envelope import TRUTHS

    rl = sub.add_parser("rate-limits", help="LMI-certified extension/retraction rate limits against airspeed, beside "
                        "the simulated and frozen-time limits")
    _family_args(rl)
    rl.add_argument("--speeds", type=speed_list("--speeds"),
                    help="airspeeds LO:HI:N or a list (m/s); default 13 airspeeds from 60 to 100 %% of the lowest "
                    "frozen p-k flutter speed over the span range")
    rl.add_argument("--spans", type=span_pair("--spans"), default=(6.096, 7.62),
                    help="span range LO:HI (m), default 6.096:7.62")
    rl.add_argument("--decay", type=number("--decay", low=0.0, unit="1/s"),
                    help="required decay rate alpha of |z| (1/s, absolute); default (relative) --decay-fraction times "
                    "the frozen wing's own decay rate")
    rl.add_argument("--decay-fraction", type=number("--decay-fraction", low=0.0, high=1.0),
                    help=f"see --decay (default {DEFAULT_DECAY_FRACTION:g}; refused with --decay)")
    rl.add_argument("--amplification", type=number("--amplification", low=1.0),
                    help="bound on the transient growth |z(t)|/|z(0)| (absolute; = sqrt(gamma)); default (relative) "
                    "sqrt(--gamma-factor) times the frozen wing's own bound")
    rl.add_argument("--gamma", type=number("--gamma", low=1.0),
                    help="the same bound as gamma = amplification^2 (I <= P <= gamma I)")
    rl.add_argument("--gamma-factor", type=number("--gamma-factor", low=1.0),
                    help=f"ratio of gamma to the frozen wing's bound when neither --amplification nor --gamma is "
                    f"given (default {DEFAULT_GAMMA_FACTOR:g}; refused with them)")
    rl.add_argument("--ramp-time", type=number("--ramp-time", low=0.0, low_open=True, unit="s"),
                    help="time in which a maneuver reaches its rate r (s): certificates cover |a| <= (pi/2) r / "
                    "ramp-time (the half-sine ramp)")
    rl.add_argument("--acceleration", type=number("--acceleration", low=0.0, unit="m/s^2"), default=0.0,
                    help="instead of --ramp-time, a fixed bound on the morphing acceleration (m/s^2); default 0 "
                    "(constant-rate segments only)")
    rl.add_argument("--tolerance", type=number("--tolerance", low=0.0, low_open=True, unit="m/s"), default=0.25,
                    help="rate tolerance of the searches (m/s), default 0.25")
    rl.add_argument("--search-limit", type=number("--search-limit", low=0.0, low_open=True, unit="m/s"),
                    help="largest rate searched (m/s), default 10; with --escape-from the escape's largest rate, "
                    f"default {DEFAULT_ESCAPE_MAX_RATE:g}")
    rl.add_argument("--truth", type=choices("--truth", TRUTHS), default=("transit",),
                    help="simulated limits beside the certificates: transit (one-way constant-rate transits, "
                    "default), floquet (triangle wave +-r), profiles (worst searched rate profiles; slow)")
    _aero_args(rl)
    rl.add_argument("--solver", choices=("structured", "clarabel"), default="structured",
                    help="SDP solver of the certificates (default structured; clarabel: the reference)")
    rl.add_argument("--modes", type=count("--modes"), help="LPV modal basis size (default 3)")
    rl.add_argument("--lags", type=count("--lags", high=16), help="Roger lags of the LPV model (default 2)")
    rl.add_argument("--points", type=count("--points", low=2), help="LPV grid spans (default 5)")
    rl.add_argument("--grid-budget", type=count("--grid-budget", low=2, what="spans of the Lyapunov matrix's grid"),
                    default=DEFAULT_GRID_BUDGET, help="most spans of the Lyapunov matrix's grid: each certified limit "
                    f"is refined there until it converges (default {DEFAULT_GRID_BUDGET})")
    rl.add_argument("--workers", type=count("--workers", high=256), default=2,
                    help="processes over airspeeds (default 2; 1: in this process)")
    rl.add_argument("--scheduler", type=scheduler("--scheduler"), metavar="ADDRESS",
                    help="dask.distributed scheduler address [tcp://]HOST:PORT (instead of --workers)")
    rl.add_argument("--out", type=output_dir("--out"),
                    help="folder caching every finished airspeed (reruns resume); default a temporary folder")
    rl.add_argument("--quiet", action="store_true", help="no progress bar")
    rl.add_argument("--no-pk", action="store_true", help="skip the frozen-time p-k limits")
    rl.add_argument("--no-model-check", action="store_true",
                    help="skip the model-quality guard (LPV frozen flutter against p-k at the grid spans, mid-interval "
                    "error): the limits are then the LPV model's only; by default a model that fails is refused "
                    "(exit 4)")
    rl.add_argument("--json", action="store_true", help="JSON list of records")
    rl.add_argument("--plot", type=output_file("--plot", FIGURES), help="figure of the morphing envelope")
    rl.add_argument("--escape-from", type=number("--escape-from", low=0.0, low_open=True, unit="m"), metavar="SPAN",
                    help="instead of the rate limits: the minimum retraction (or --escape-direction extension) rate "
                    "from SPAN (m) into the spans where "
                    "the frozen wing is stable, certified and simulated, at each of --speeds (aerostate.escape_rate; "
                    "uses --spans, --decay, --tolerance, --search-limit as the largest rate, --modes, --lags, --points, "
                    "--aero, --no-model-check; --workers, --grid-budget, --no-pk have no effect)")
    rl.add_argument("--escape-amplification", type=number("--escape-amplification", low=1.0, low_open=True),
                    default=DEFAULT_ESCAPE_AMPLIFICATION, metavar="B",
                    help="with --escape-from: bound on |z(t)|/|z(0)| until the stable spans are reached, default "
                    f"{DEFAULT_ESCAPE_AMPLIFICATION:g}")
    rl.add_argument("--escape-direction", choices=("retraction", "extension"), metavar="{retraction,extension}",
                    help="with --escape-from: the direction of the escape, default retraction (towards the short "
                    "end); extension goes towards the long end and exists only where the frozen wing is stable at "
                    "longer spans than SPAN (its flutter speed rises with span)")
    rl.set_defaults(func=cmd_rate_limits)


def _add_report(sub) -> None:
    """The ``report`` subcommand."""
    r = sub.add_parser("report", help="write the validation report (markdown + PNG)")
    r.add_argument("--out", type=output_dir("--out"), required=True, help="output folder (created if missing)")
    r.set_defaults(func=cmd_report)


def option_strings(parser: argparse.ArgumentParser) -> tuple[set[str], set[str]]:
    """``(all option strings, those that take a value)`` of the parser and its subcommands."""
    every, valued = set(), set()
    stack = [parser]
    while stack:
        p = stack.pop()
        for action in p._actions:
            every.update(action.option_strings)
            if action.option_strings and action.nargs is None and not isinstance(
                    action, (argparse._StoreTrueAction, argparse._StoreFalseAction, argparse._VersionAction,
                             argparse._HelpAction)):
                valued.update(action.option_strings)
            if isinstance(action, argparse._SubParsersAction):
                stack.extend(action.choices.values())
    return every, valued


def glue_values(argv: list[str], parser: argparse.ArgumentParser) -> list[str]:
    """Join an option and a value that starts with ``-`` (``--rates -10:10:41`` -> ``--rates=-10:10:41``).

    argparse would read such a value as an unknown option; here any value of an option that takes
    one is glued to it unless the value is itself an option of aerostate.
    """
    every, valued = option_strings(parser)
    out, i = [], 0
    while i < len(argv):
        a = argv[i]
        if a in valued and i + 1 < len(argv) and argv[i + 1].startswith("-") and argv[i + 1] not in every \
                and argv[i + 1] != "--":
            out.append(f"{a}={argv[i + 1]}")
            i += 2
            continue
        out.append(a)
        i += 1
    return out


if __name__ == "__main__":  # pragma: no cover
    sys.exit(build_parser().print_help())
