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
    aerostate report --out report
"""

from __future__ import annotations

import logging
import sys
from typing import Sequence

from ..errors import AerostateError
from .parser import build_parser

__all__ = ["main", "build_parser"]

log = logging.getLogger("aerostate")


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
