"""argparse value types shared by the subcommands and the scenarios' options."""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable


def positive_float(text: str, upper: float = math.inf, what: str = "value") -> float:
    """A finite float in ``(0, upper]``; ``argparse.ArgumentTypeError`` otherwise.

    Examples
    --------
    >>> positive_float("2.5")
    2.5
    >>> positive_float("-1")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: value must be a positive number, got -1
    """
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not (math.isfinite(value) and 0 < value <= upper):
        bound = "a positive number" if upper == math.inf else f"in (0, {upper:g}]"
        raise argparse.ArgumentTypeError(f"{what} must be {bound}, got {text}")
    return value


def positive_float_up_to(upper: float, what: str) -> Callable[[str], float]:
    """argparse type accepting finite floats in ``(0, upper]``, naming ``what`` in errors.

    Examples
    --------
    >>> width = positive_float_up_to(0.3, "dead-zone width (rad)")
    >>> width("0.1")
    0.1
    >>> width("0.5")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: dead-zone width (rad) must be in (0, 0.3], got 0.5
    """

    def parse(text: str) -> float:
        return positive_float(text, upper=upper, what=what)

    return parse
