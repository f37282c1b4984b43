"""Subcommands of ``adaptctl``: each module defines ``register(subparsers)``."""
