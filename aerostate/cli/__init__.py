"""Command-line interface: ``aerostate flutter | modes | statespace | simulate | study | rate-limits | report``.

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
    aerostate rate-limits --outboard-ea 0.33 --decay 0.5 --amplification 20 --ramp-time 0.2 --out envelope
    aerostate report --out report

Exit statuses (each has one meaning; README "Exit statuses" lists the same, checked by a test):

====  ===================================================================================
0     success: a definite answer (flutter found, or none up to the search limit; a study,
      a simulation, rate limits computed)
1     internal error: a bug in aerostate (one line; ``-v`` shows the traceback)
2     bad input: a command-line value, a wing file or a parameter is not allowed (one line
      naming it, the value and what is allowed), or a file cannot be read or written
3     no definite answer: p-k tracking lost a mode before any flutter point, or an SDP
      solver failed (what was found is printed)
4     accuracy guard: a result was refused because a numerical guard tripped (e.g. the
      Magnus step is too large for how fast the matrices change, a simulated state
      overflowed, or the LPV model does not represent the wing); rerun with other settings
130   interrupted (Ctrl-C); finished work is kept and a rerun resumes
141   output pipe closed: the reader went away (e.g. ``| head``); nothing more is printed
====  ===================================================================================
"""

from __future__ import annotations

import argparse
import logging
import os
import sys
import traceback
from typing import Sequence

from ..errors import AerostateError, Interrupted, InvalidParameterError
from .commands import EXIT_ACCURACY, EXIT_NO_ANSWER, EXIT_OK
from .parser import EXIT_INPUT, build_parser, glue_values

__all__ = ["EXIT_ACCURACY", "EXIT_INPUT", "EXIT_INTERNAL", "EXIT_INTERRUPTED", "EXIT_NO_ANSWER", "EXIT_OK",
           "EXIT_PIPE", "EXIT_STATUSES", "build_parser", "main"]

log = logging.getLogger("aerostate")

#: A bug in aerostate.
EXIT_INTERNAL = 1
#: Interrupted by Ctrl-C (128 + SIGINT).
EXIT_INTERRUPTED = 130
#: The output pipe was closed (128 + SIGPIPE).
EXIT_PIPE = 141
#: Every exit status and its one meaning.
EXIT_STATUSES = {EXIT_OK: "success", EXIT_INTERNAL: "internal error", EXIT_INPUT: "bad input",
                 EXIT_NO_ANSWER: "no definite answer", EXIT_ACCURACY: "accuracy guard",
                 EXIT_INTERRUPTED: "interrupted", EXIT_PIPE: "output pipe closed"}


def _quiet_solvers(verbose: bool) -> None:
    """Solver chatter (cvxpy's "Solution may be inaccurate", p-k "lost track" lines) stays in the logs.

    Results carry their own status and message; the terminal shows warnings of aerostate's own
    that ask the user to act (e.g. a discarded cache file) and, with ``-v``, everything.
    """
    import warnings

    logging.basicConfig(level=logging.DEBUG if verbose else logging.WARNING,
                        format="%(levelname)s %(name)s: %(message)s")
    for noisy in ("aerostate.stability", "cvxpy", "distributed", "matplotlib"):
        logging.getLogger(noisy).setLevel(logging.DEBUG if verbose else logging.ERROR)
    if not verbose:
        # numpy/scipy overflow and invalid-value warnings are not messages to the user: results say what
        # happened (status, message), and a bad input ends in one line
        warnings.filterwarnings("ignore", category=RuntimeWarning)
        warnings.filterwarnings("ignore", module="cvxpy")
        warnings.filterwarnings("ignore", message="Solution may be inaccurate")


def _as_option(exc: AerostateError, parser, command: str, wing_file: str | None = None) -> str:
    """The message of an error, naming the command-line option when the field is one (``count`` -> ``--count``).

    An error inside a wing file keeps the file, the section and the key (``w.toml: section 1: elements = 0``):
    it is not the option of the same name.
    """
    field = getattr(exc, "field", None)
    if not isinstance(exc, InvalidParameterError) or not isinstance(field, str):
        return str(exc)
    if wing_file and exc.where and exc.where.split(":")[0] == os.path.basename(wing_file):
        return str(exc)
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction)).choices[command]
    flag = "--" + field.replace("_", "-")
    if field.startswith("--") or flag not in {o for a in sub._actions for o in a.option_strings}:
        return str(exc)
    return str(InvalidParameterError(flag, exc.value, exc.allowed))


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``aerostate`` console script; returns the exit status (see the module docstring)."""
    parser = build_parser()
    argv = glue_values(list(sys.argv[1:] if argv is None else argv), parser)
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:                     # --help, --version (0) and one-line argument errors (2)
        return int(exc.code or 0)
    _quiet_solvers(args.verbose)
    stream = sys.stdout
    if stream is not None:
        sys.stdout = _GuardedStdout(stream)
    try:
        return _run(args, parser)
    finally:
        sys.stdout = stream


def _run(args: argparse.Namespace, parser) -> int:
    """The command, with every failure as one line and its exit status (see the module docstring)."""
    wing_file = getattr(args, "wing", None)
    try:
        status = args.func(args)
        sys.stdout.flush()                        # a full or failing stdout is reported here, not at exit
        return status
    except AerostateError as exc:
        _say(f"aerostate {args.command}: error: {_as_option(exc, parser, args.command, wing_file)}")
        return EXIT_INPUT
    except (Interrupted, KeyboardInterrupt) as exc:
        msg = str(exc) if isinstance(exc, Interrupted) else "interrupted"
        _say(f"aerostate {args.command}: {msg}")
        return EXIT_INTERRUPTED
    except BrokenPipeError:
        return _closed_pipe()
    except OSError as exc:                        # an output that cannot be written, a file that cannot be read
        if isinstance(exc, _StdoutError):
            _devnull_stdout()
            _say(f"aerostate {args.command}: error: cannot write to standard output: {exc.strerror or exc}")
            return EXIT_INPUT
        name = str(getattr(exc, "filename", None) or "")
        where = f" {(name if len(name) <= 120 else name[:100] + ' ... ' + name[-12:])!r}" if name else ""
        _say(f"aerostate {args.command}: error: cannot use{where}: {exc.strerror or exc}")
        return EXIT_INPUT
    except Exception as exc:  # noqa: BLE001 - a bug: one line, the traceback with -v
        if args.verbose and sys.stderr is not None:
            traceback.print_exc()
        _say(f"aerostate {args.command}: internal error: {type(exc).__name__}: {exc} (this is a bug in aerostate; "
             "rerun with -v for the traceback and report it)")
        return EXIT_INTERNAL


def _say(text: str) -> None:
    """One line on stderr; nothing when stderr is closed (``2>&-``: ``print(file=None)`` would write to stdout)."""
    if sys.stderr is None:
        return
    try:
        print(text, file=sys.stderr, flush=True)
    except (OSError, ValueError):
        pass


class _StdoutError(OSError):
    """Writing standard output failed (``> /dev/full``): said as such, not as a file that cannot be used."""


class _GuardedStdout:
    """``sys.stdout`` during a command: a failed write or flush is a :class:`_StdoutError` (a closed pipe stays
    ``BrokenPipeError``, exit 141); everything else is the stream's own."""

    def __init__(self, stream) -> None:
        self._stream = stream

    def write(self, text: str) -> int:
        try:
            return self._stream.write(text)
        except BrokenPipeError:
            raise
        except OSError as exc:
            raise _StdoutError(exc.errno, exc.strerror) from None

    def flush(self) -> None:
        try:
            self._stream.flush()
        except BrokenPipeError:
            raise
        except OSError as exc:
            raise _StdoutError(exc.errno, exc.strerror) from None

    def __getattr__(self, name: str):
        return getattr(self._stream, name)


def _devnull_stdout() -> None:
    """Point stdout at /dev/null so that the flush at exit is silent."""
    try:
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):  # pragma: no cover
        pass


def _closed_pipe() -> int:
    """The reader went away (``| head``): stop quietly; stdout goes to /dev/null so the exit flush is silent."""
    try:
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
    except OSError:  # pragma: no cover
        pass
    return EXIT_PIPE


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
