"""Entry point of the ``slamlens`` command.

Each subcommand lives in its own module of this package and exposes ``register(subparsers)``, which adds
its parser and sets ``func`` (called with the parsed arguments, returning an exit code).
"""

import argparse
import importlib
import signal
import sys

from slamlens import __version__

# Subcommand modules, in the order ``slamlens --help`` lists them.
COMMAND_MODULES = ["demo", "run", "presets", "info", "simulate", "frontend", "evaluate", "export", "report", "view",
                   "reproduce", "compare"]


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


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised where the program is, so a run stops the way Ctrl-C stops it (its folder marked
    interrupted, temporary files removed)."""


# Shell convention: a program ended by signal N exits with 128 + N.
EXIT_INTERRUPTED, EXIT_TERMINATED = 128 + signal.SIGINT, 128 + signal.SIGTERM


def _raise_terminated(signum, frame):
    raise Terminated("terminated (SIGTERM)")


def main(argv=None):
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    previous_handler = signal.signal(signal.SIGTERM, _raise_terminated)
    try:
        return int(args.func(args) or 0)
    except KeyboardInterrupt as exc:
        reason = str(exc) or "interrupted (Ctrl-C)"
        print(f"slamlens {args.command}: {reason}; stopped", file=sys.stderr)
        return EXIT_TERMINATED if isinstance(exc, Terminated) else EXIT_INTERRUPTED
    except (ValueError, OSError, RuntimeError) as exc:
        # Bad input and estimator failures arrive here with a message naming the file/frame and the problem.
        print(f"slamlens {args.command}: error: {exc}", file=sys.stderr)
        return 1
    finally:
        signal.signal(signal.SIGTERM, previous_handler)


if __name__ == "__main__":
    sys.exit(main())
