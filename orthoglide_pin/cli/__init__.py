"""Command-line interface: ``orthoglide <command> ...``.

Every number printed names its unit; ``--json`` prints exactly one JSON object with
lengths in mm. Errors from the package become one line on stderr and exit code 2.

Each subcommand is a module of this package with ``add_parser(subparsers)`` (which sets
``handler``) and ``run(args)``; :data:`COMMANDS` lists them in ``--help`` order. A new
command is a new module plus one entry there.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
from collections.abc import Sequence

from ..errors import OrthoglideError

#: The subcommand modules of this package, in ``--help`` order.
COMMANDS = (
    "postures",
    "urdf",
    "compare",
    "simulate",
    "sensitivity",
    "calibrate",
    "report",
    "view",
)


def get_argument_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``orthoglide`` command."""
    parser = argparse.ArgumentParser(
        prog="orthoglide",
        description="Full multibody model and calibration study of the Orthoglide (Pinocchio).",
    )
    subparsers = parser.add_subparsers(dest="command", required=True)
    for name in COMMANDS:
        importlib.import_module(f"{__name__}.{name}").add_parser(subparsers)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; returns the exit code."""
    parser = get_argument_parser()
    args = parser.parse_args(argv)
    try:
        return args.handler(args)
    except OrthoglideError as exc:
        print(f"orthoglide: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # output piped into `head` and the like: not an error
        sys.stdout = open(os.devnull, "w")  # noqa: SIM115 - keep Python's exit flush quiet
        return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
