"""Entry point of the ``slamlens`` command.

Each subcommand lives in its own module of this package and exposes ``register(subparsers)``, which adds
its parser and sets ``func`` (called with the parsed arguments, returning an exit code).
"""

import argparse
import importlib
import sys

from slamlens import __version__

# Subcommand modules, in the order ``slamlens --help`` lists them.
COMMAND_MODULES = ["demo", "run", "presets", "info", "simulate", "frontend", "evaluate", "export", "report", "view",
                   "reproduce"]


def build_parser():
    parser = argparse.ArgumentParser(
        prog="slamlens",
        description="Visual-inertial back ends as presets of one Gauss-Newton + marginalization engine.",
    )
    parser.add_argument("--version", action="version", version=f"slamlens {__version__}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMAND_MODULES:
        importlib.import_module(f"slamlens.cli.{name}").register(subparsers)
    return parser


def main(argv=None):
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except (ValueError, OSError, RuntimeError) as exc:
        # Bad input and estimator failures arrive here with a message naming the file/frame and the problem.
        print(f"slamlens {args.command}: error: {exc}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
