"""Command-line interface: ``orthoglide <command> ...``.

Every number printed names its unit; ``--json`` prints exactly one JSON object with
lengths in mm. Errors from the package become one line on stderr (JSON with ``--json``)
and exit code 1; usage errors exit with 2 (:data:`EPILOG`).

Each subcommand is a module of this package with ``add_parser(subparsers)`` (which sets
``handler``) and ``run(args)``; :data:`COMMANDS` lists them in ``--help`` order. A new
command is a new module plus one entry there. Building the parser imports every
subcommand module: at its top a module imports only what ``add_parser`` needs, and the rest
(json included) inside ``run``, so that ``--help`` and each command start fast
(``tests/test_fast_start.py`` lists what a command may import).
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import os
import signal
import sys
from collections.abc import Sequence

from .. import __version__
from ..errors import ActuatorRangeError, ClosureError, OrthoglideError, UnreachableError

#: The subcommand modules of this package, in ``--help`` order.
COMMANDS = (
    "postures",
    "urdf",
    "export",
    "compare",
    "simulate",
    "sensitivity",
    "calibrate",
    "compensate",
    "accuracy",
    "design",
    "report",
    "view",
    "stiffness",
)


#: Exit status of a failure of the input or of the computation (one line on stderr).
EXIT_FAILURE = 1
#: Exit status of a usage error (argparse's).
EXIT_USAGE = 2
#: Exit status after SIGINT (Ctrl-C) and SIGTERM: 128 + the signal number.
EXIT_SIGINT, EXIT_SIGTERM = 128 + signal.SIGINT, 128 + signal.SIGTERM

EPILOG = (
    "exit status: 0 success; 1 the input or the computation failed (one line on stderr, "
    'JSON {"error": ...} with --json); 2 usage error; 130 / 143 interrupted by SIGINT / SIGTERM '
    "(nothing partial is left)."
)


class Terminated(BaseException):
    """SIGTERM, raised where the main thread is (like KeyboardInterrupt for SIGINT)."""


class _Parser(argparse.ArgumentParser):
    """argparse with usage errors as JSON on stderr when ``--json`` is on the command line."""

    json_errors = False  # set by main() for the run

    def error(self, message: str):
        if _Parser.json_errors:
            import json

            self.exit(EXIT_USAGE, json.dumps({"error": f"{self.prog}: {message}", "usage": self.format_usage().strip()}) + "\n")
        super().error(message)


def get_argument_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``orthoglide`` command."""
    parser = _Parser(
        prog="orthoglide",
        description="Full multibody model and calibration study of the Orthoglide (Pinocchio).",
        epilog=EPILOG,
    )
    parser.add_argument("--version", action="version", version=f"orthoglide {__version__}")
    subparsers = parser.add_subparsers(dest="command", required=True)
    for name in COMMANDS:
        importlib.import_module(f"{__name__}.{name}").add_parser(subparsers)
    return parser


#: The signal that stopped the current run, if any (some libraries turn the exception a
#: signal raises into their own: numpy's C extensions, interrupted while loading, raise
#: ImportError).
_received: list[int] = []


def _stop(signum: int, frame) -> None:
    # The first signal stops the run; later ones are ignored so that its clean-up finishes.
    for s in (signal.SIGINT, signal.SIGTERM):
        signal.signal(s, signal.SIG_IGN)
    _received.append(signum)
    raise KeyboardInterrupt if signum == signal.SIGINT else Terminated


@contextlib.contextmanager
def _signals_stop_the_run():
    """SIGINT and SIGTERM raise in the main thread (also where SIGINT was inherited as ignored)."""
    try:
        previous = {s: signal.signal(s, _stop) for s in (signal.SIGINT, signal.SIGTERM)}
    except ValueError:  # not the main thread (signal.signal works only there): the caller's handlers stay
        yield
        return
    _received.clear()
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)


def _one_line(exc: OrthoglideError, args: argparse.Namespace) -> str:
    """The message on one line; a failure the geometry caused names the geometry file."""
    message = " ".join(str(exc).split())
    source = getattr(args, "geometry", None)
    if source and isinstance(exc, (ActuatorRangeError, UnreachableError, ClosureError)) and str(source) not in message:
        message = f"geometry {source}: {message}"
    return message


def _error(message: str, as_json: bool) -> None:
    if as_json:
        import json

        print(json.dumps({"error": message}), file=sys.stderr)
    else:
        print(f"orthoglide: error: {message}", file=sys.stderr)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; returns the exit code (see :data:`EPILOG`)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    as_json = "--json" in argv
    parser = get_argument_parser()
    _Parser.json_errors = as_json
    try:
        args = parser.parse_args(argv)
    finally:
        _Parser.json_errors = False
    try:
        with _signals_stop_the_run():
            return args.handler(args)
    except OrthoglideError as exc:
        _error(_one_line(exc, args), as_json)
        return EXIT_FAILURE
    except BrokenPipeError:  # output piped into `head` and the like: not an error
        sys.stdout = open(os.devnull, "w")  # noqa: SIM115 - keep Python's exit flush quiet
        return 0
    except KeyboardInterrupt:
        return _interrupted(signal.SIGINT, as_json)
    except Terminated:
        return _interrupted(signal.SIGTERM, as_json)
    except Exception:
        if not _received:
            raise
        return _interrupted(_received[0], as_json)  # the signal, turned into a library's error


def _interrupted(signum: int, as_json: bool) -> int:
    if signum == signal.SIGINT:
        _error("interrupted (SIGINT); nothing partial was left", as_json)
        return EXIT_SIGINT
    _error("terminated (SIGTERM); nothing partial was left", as_json)
    return EXIT_SIGTERM


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
