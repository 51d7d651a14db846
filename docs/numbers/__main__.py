"""``python -m docs.numbers --check | --write [--fast]``: see the package docstring."""

import argparse
import sys

from . import check, write

p = argparse.ArgumentParser(prog="python -m docs.numbers")
p.add_argument("--write", action="store_true", help="rewrite the marked numbers with the computed values")
p.add_argument("--check", action="store_true", help="compare (default)")
p.add_argument("--fast", action="store_true", help="skip the generators marked slow")
a = p.parse_args()
if a.write:
    print("wrote", len(write(fast=a.fast)), "numbers")
problems = check(fast=a.fast)
for line in problems:
    print(line)
sys.exit(1 if problems else 0)
