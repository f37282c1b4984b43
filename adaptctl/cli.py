"""The ``adaptctl`` command line.

Every module in :mod:`adaptctl.commands` that defines ``register(subparsers)`` contributes one
subcommand, so adding a command never touches this file.

Exit status: 0 on success; 2 with one line on stderr for bad input (any
:class:`adaptctl.analysis.errors.AdaptctlError` or other :class:`ValueError`, :class:`CLIError`, an
unreadable file); 1 with one line for a computation that fails on good input (a diverged
simulation, :class:`adaptctl.analysis.errors.SimulationDivergedError`, or any other error); 130 on
Ctrl-C. ``--debug`` shows the traceback instead.
"""

from __future__ import annotations

import argparse
import importlib
import os
import pkgutil
import sys
from collections.abc import Sequence

import adaptctl.commands
from adaptctl.analysis.errors import AdaptctlError


class CLIError(AdaptctlError):
    """A command-line usage error: printed as one line, exit status 2."""


class _Parser(argparse.ArgumentParser):
    """``ArgumentParser`` whose usage errors are one line on stderr (exit status 2), like the
    commands' own errors; ``--help`` still shows the usage."""

    def error(self, message: str) -> None:
        self.exit(2, f"{self.prog}: error: {' '.join(message.split())} (see {self.prog} "
                     "--help)\n")


def build_parser() -> argparse.ArgumentParser:
    """Parser with one subcommand per module of :mod:`adaptctl.commands`."""
    parser = _Parser(
        prog="adaptctl",
        description="Multivariable adaptive control: interactor matrices, MIMO MRAC with "
        "adaptive actuator-nonlinearity compensation, adaptive disturbance decoupling.",
        epilog="example: adaptctl interactor aircraft --json",
    )
    parser.add_argument("--debug", action="store_true",
                        help="show the full traceback of an error")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for info in sorted(pkgutil.iter_modules(adaptctl.commands.__path__), key=lambda m: m.name):
        module = importlib.import_module(f"adaptctl.commands.{info.name}")
        register = getattr(module, "register", None)
        if register is not None:
            register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``adaptctl``; return the process exit status.

    Ctrl-C at any moment (also while the commands are imported or the arguments parsed)
    prints one line and returns 130; ``--debug`` shows the traceback instead.
    """
    try:
        return _main(argv)
    except KeyboardInterrupt:
        if "--debug" in (sys.argv[1:] if argv is None else list(argv)):
            raise
        print("adaptctl: interrupted", file=sys.stderr)
        return 130


def console_main() -> int:
    """The ``adaptctl`` command: :func:`main` with the simulation engine defaulting to ``auto``.

    A command-line process simulates on ``$ADAPTCTL_ENGINE`` if set, else ``"auto"`` (the numba
    engine where every block has a kernel and the run repays the compilation,
    :func:`adaptctl.analysis.compile_system`); the library's own default, for :func:`main` called
    from Python, stays ``"compiled"``.
    """
    os.environ.setdefault("ADAPTCTL_ENGINE", "auto")
    return main()


def _main(argv: Sequence[str] | None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if getattr(args, "func", None) is None:
        parser.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except KeyboardInterrupt:
        if args.debug:
            raise
        print(f"adaptctl {args.command}: interrupted", file=sys.stderr)
        return 130
    except (ValueError, OSError) as exc:          # bad input, AdaptctlError included
        if args.debug:
            raise
        print(f"adaptctl {args.command}: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except Exception as exc:                      # a computation that failed on good input
        if args.debug:
            raise
        print(f"adaptctl {args.command}: failed: {type(exc).__name__}: {_one_line(exc)}",
              file=sys.stderr)
        return 1


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split()) or type(exc).__name__


if __name__ == "__main__":  # pragma: no cover
    sys.exit(console_main())
