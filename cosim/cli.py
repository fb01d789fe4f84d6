"""The ``softsole`` command line: one entry point, one subcommand per job.

Each package registers its own subcommands through a ``register(subparsers)``
function; heavy imports happen inside the command handlers so that
``softsole --help`` stays fast.
"""
from __future__ import annotations

import argparse
import importlib
import sys

# (module, register function). Each module adds its subparsers and sets
# ``func`` (a callable taking the parsed args, returning an exit status).
REGISTRARS = [
    "walking_control.robot_cli",
    "walking_control.cli",
    "cosim.walk_cli",
    "cosim.sole_compare",
    "cosim.campaign.cli",
    "sole_fem.cli",
    "sole_fem.compare_cli",
]


class CliError(Exception):
    """A user error: printed as one line, exit status 2."""


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="softsole",
        description="Soft-soled humanoid walking: FEM sole stiffness, the Pajon et al. "
        "(Humanoids 2017) stabilizer, and an Exudyn co-simulation of an HRP-4-class robot.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in REGISTRARS:
        importlib.import_module(name).register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 0
    try:
        return int(args.func(args) or 0)
    except (CliError, ValueError) as exc:
        print(f"softsole {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
