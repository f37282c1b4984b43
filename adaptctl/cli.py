"""The ``adaptctl`` command line.

Every module in :mod:`adaptctl.commands` that defines ``register(subparsers)`` contributes one
subcommand, so adding a command never touches this file.  Errors a user can fix (a bad plant
file, a negative horizon) raise :class:`CLIError` and exit with status 2 and a one-line message.
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys
from collections.abc import Sequence

import adaptctl.commands


class CLIError(Exception):
    """A user error: printed as one line, exit status 2."""


def build_parser() -> argparse.ArgumentParser:
    """Parser with one subcommand per module of :mod:`adaptctl.commands`."""
    parser = argparse.ArgumentParser(
        prog="adaptctl",
        description="Multivariable adaptive control: interactor matrices, MIMO MRAC with "
        "adaptive actuator-nonlinearity compensation, adaptive disturbance decoupling.",
        epilog="example: adaptctl interactor aircraft --json",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for info in sorted(pkgutil.iter_modules(adaptctl.commands.__path__), key=lambda m: m.name):
        module = importlib.import_module(f"adaptctl.commands.{info.name}")
        register = getattr(module, "register", None)
        if register is not None:
            register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``adaptctl``; return the process exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if getattr(args, "func", None) is None:
        parser.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except (CLIError, ValueError, OSError) as exc:
        print(f"adaptctl {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
