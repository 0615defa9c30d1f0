"""The ``orthoglide`` program: signals are quiet from its first line, then the CLI runs.

:func:`orthoglide_pin.cli.main` turns SIGINT and SIGTERM into a one-line error once it
runs, but importing the CLI and building its parser comes first (a few tenths of a
second on a busy machine). :func:`run` installs a handler for that window before it
imports anything else of the package: a signal there ends the program with one line on
stderr and exit status 130 / 143, never a traceback. Nothing has been written yet.

Not covered: the interpreter's own start-up (``site`` and ``.pth`` files) before this
module runs; a SIGINT there still ends in Python's ``KeyboardInterrupt`` traceback.
"""

from __future__ import annotations

import signal
import sys

_MESSAGES = {
    signal.SIGINT: "interrupted (SIGINT) while starting; nothing was written",
    signal.SIGTERM: "terminated (SIGTERM) while starting; nothing was written",
}


def _stop_while_starting(signum: int, frame) -> None:
    for s in _MESSAGES:
        signal.signal(s, signal.SIG_IGN)  # a second signal must not interrupt this message
    message = _MESSAGES[signal.Signals(signum)]
    if "--json" in sys.argv[1:]:
        # By hand, not json.dumps: the signal may come while json itself is half imported.
        print(f'{{"error": "{message}"}}', file=sys.stderr, flush=True)
    else:
        print(f"orthoglide: error: {message}", file=sys.stderr, flush=True)
    raise SystemExit(128 + signum)


def run() -> int:
    """Entry point of the ``orthoglide`` command; returns its exit status."""
    for s in _MESSAGES:
        signal.signal(s, _stop_while_starting)
    from .cli import main  # main() installs its own handlers, and restores these after

    return main()
