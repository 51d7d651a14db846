"""Parsing and checking of command-line values: wings, number lists, ranges, JSON output."""

from __future__ import annotations

import argparse
import math
from typing import Any

import numpy as np

from ..errors import InvalidParameterError
from ..wing import ASAPP_ELEMENTS, Wing, asapp, resolve_wing

__all__ = ["clean", "floats", "json_default", "rates", "span_pair", "speed_range", "wing_from_args"]


def asapp_given(args: argparse.Namespace) -> list[str]:
    return [f"--{k.replace('_', '-')}" for k in ("span", "outboard_ea", "spring_gj")
            if getattr(args, k, None) is not None]


def wing_from_args(args: argparse.Namespace) -> Wing:
    given = asapp_given(args)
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


def json_default(o: Any) -> Any:
    if hasattr(o, "tolist"):
        return o.tolist()
    if isinstance(o, complex):
        return [o.real, o.imag]
    raise TypeError(type(o).__name__)


def clean(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def floats(text: str, name: str) -> tuple[float, ...]:
    try:
        return tuple(float(x) for x in text.replace(",", " ").split())
    except ValueError:
        raise InvalidParameterError(name, text, "give numbers separated by spaces or commas") from None


def rates(text: str) -> tuple[float, ...]:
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


def speed_range(text: str) -> tuple[float, ...]:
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


def span_pair(text: str) -> tuple[float, float]:
    parts = text.split(":")
    try:
        lo, hi = float(parts[0]), float(parts[1])
        if len(parts) != 2 or not 0 < lo < hi:
            raise ValueError
    except (ValueError, IndexError):
        raise InvalidParameterError("--spans", text, "use LO:HI half spans (m) with 0 < LO < HI, "
                                    "e.g. 6.096:7.62") from None
    return lo, hi
