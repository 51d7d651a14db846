"""Entry point of the ``aerostate`` console script.

It lives outside the package so that a Ctrl-C while the package and numpy/scipy load (the first
second or so) ends in one line and exit status 130, like a Ctrl-C anywhere else, instead of a
KeyboardInterrupt traceback from the import machinery.
"""

import sys


def run() -> int:
    """Load the command-line interface and run it; Ctrl-C at any point is exit status 130."""
    try:
        from aerostate.cli import main

        return main()
    except KeyboardInterrupt:
        if sys.stderr is not None:
            try:
                print("aerostate: interrupted", file=sys.stderr, flush=True)
            except (OSError, ValueError):
                pass
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(run())
