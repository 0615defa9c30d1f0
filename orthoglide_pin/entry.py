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

import os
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
    # The package's matrices are small (at most a few hundred rows): BLAS threads only add
    # overhead, and on a loaded machine they fight over the cores (a 150 x 150 inverse took
    # 41 ms with two threads, 1.7 ms with one). Set before numpy loads; the user's value wins.
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    from .cli import main  # main() installs its own handlers, and restores these after

    return main()
