"""argparse value types shared by the subcommands and the scenarios' options.

Each type accepts only finite numbers in its documented range and otherwise raises
``argparse.ArgumentTypeError`` whose message names the option's meaning and the text given;
``nan``, ``inf`` and overflowing literals such as ``1e999`` are never accepted.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable

__all__ = ["finite_float", "nonnegative_float", "positive_float", "positive_float_up_to",
           "sampling_period", "seed"]


def _number(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    return value


def finite_float(text: str, what: str = "value") -> float:
    """A finite float (any sign); ``argparse.ArgumentTypeError`` for nan/inf/non-numbers.

    Examples
    --------
    >>> finite_float("-2.5")
    -2.5
    >>> finite_float("nan")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: value must be a finite number, got nan
    """
    value = _number(text)
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{what} must be a finite number, got {text}")
    return value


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
    value = _number(text)
    if not (math.isfinite(value) and 0 < value <= upper):
        bound = "a positive number" if upper == math.inf else f"in (0, {upper:g}]"
        raise argparse.ArgumentTypeError(f"{what} must be {bound}, got {text}")
    return value


def nonnegative_float(text: str, what: str = "value") -> float:
    """A finite float ``>= 0``; ``argparse.ArgumentTypeError`` otherwise.

    Examples
    --------
    >>> nonnegative_float("0")
    0.0
    >>> nonnegative_float("-1")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: value must be a finite number >= 0, got -1
    """
    value = _number(text)
    if not (math.isfinite(value) and value >= 0):
        raise argparse.ArgumentTypeError(f"{what} must be a finite number >= 0, got {text}")
    return value


def seed(text: str) -> int:
    """``--seed``: a non-negative integer (what :class:`numpy.random.SeedSequence` takes).

    Examples
    --------
    >>> seed("7")
    7
    >>> seed("-1")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: seed must be a non-negative integer, got '-1'
    """
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"seed must be a non-negative integer, got {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"seed must be a non-negative integer, got {text!r}")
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


def sampling_period(text: str) -> float:
    """``--dt``: a finite sampling period in ``(0, 1e3]`` seconds.

    Examples
    --------
    >>> sampling_period("0.05")
    0.05
    >>> sampling_period("0")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: sampling period dt (s) must be in (0, 1000], got 0
    """
    return positive_float(text, upper=1e3, what="sampling period dt (s)")
