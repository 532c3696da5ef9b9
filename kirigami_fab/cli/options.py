"""argparse value types with bounds: every numeric option states its valid range when refused."""
from __future__ import annotations

import argparse
import math
import re

_DECIMAL = re.compile(r"[+-]?([0-9]+\.?[0-9]*|\.[0-9]+)([eE][+-]?[0-9]+)?")
_WHOLE = re.compile(r"[+-]?[0-9]{1,18}")


def finite_number(text: str) -> float:
    """A finite decimal number (no nan, inf, underscores, hex), else ArgumentTypeError (argparse names the option)."""
    cleaned = text.strip()
    if not _DECIMAL.fullmatch(cleaned) or not math.isfinite(float(cleaned)):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {text[:40]!r}")
    return float(cleaned)


def bounded_float(option: str, low: float, high: float, *, zero: bool = False):
    """Type for ``option``: a number in [low, high] (or exactly 0 when ``zero``)."""
    def parse(text: str) -> float:
        value = finite_number(text)
        if not (low <= value <= high or (zero and value == 0)):
            allowed = f"from {low:g} to {high:g}" + (" (or 0)" if zero else "")
            raise argparse.ArgumentTypeError(f"must be {allowed}, got {text[:40]}")
        return value
    parse.__name__ = option
    return parse


def bounded_int(option: str, low: int, high: int):
    """Type for ``option``: a whole number in [low, high]."""
    def parse(text: str) -> int:
        cleaned = text.strip()
        if not _WHOLE.fullmatch(cleaned):
            raise argparse.ArgumentTypeError(f"expected a whole number, got {text[:40]!r}")
        value = int(cleaned)
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(f"must be from {low} to {high}, got {text[:40]}")
        return value
    parse.__name__ = option
    return parse


#: --units: millimetres per unit of the input file's coordinates
UNITS = {"mm": 1.0, "cm": 10.0, "m": 1000.0, "in": 25.4}


def add_units_argument(parser) -> None:
    parser.add_argument("--units", choices=tuple(UNITS), default="mm",
                        help="unit of the input file's coordinates (default mm); the design is scaled to mm")
