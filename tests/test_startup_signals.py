"""A signal while the program starts (before ``main()`` runs): one line, no traceback.

The test owns its child: a Python process that enters the real entry point
:func:`orthoglide_pin.entry.run` with an import hook holding the import of
``orthoglide_pin.cli`` (the start-up window) until the test has signalled it. The hook
prints a line first: that line is the event the test waits on, no sleeps. Also: a signal
that a library turns into its own exception (numpy, interrupted while loading its C
extensions, raises ImportError) still ends the run with exit 130 / 143 and one line.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from .utils import owned

ROOT = Path(__file__).resolve().parents[1]

CHILD = """
import sys

class HoldTheCliImport:
    held = False  # once: an import the signal broke off is tried again (the error message's json)

    def find_spec(self, name, path=None, target=None):
        if name == HELD and not self.held:
            self.held = True
            print("importing", name, flush=True)
            sys.stdin.readline()  # the window, held open until the signal comes
        return None

HELD = sys.argv[1]
sys.argv = ["orthoglide", *sys.argv[2:]]
import orthoglide_pin.entry
sys.meta_path.insert(0, HoldTheCliImport())
sys.exit(orthoglide_pin.entry.run())
"""


@pytest.mark.parametrize(
    "held, signum, code, args",
    [
        ("orthoglide_pin.cli", signal.SIGINT, 130, ["postures"]),
        ("orthoglide_pin.cli", signal.SIGTERM, 143, ["postures"]),
        ("orthoglide_pin.cli", signal.SIGINT, 130, ["postures", "--json"]),
        # json half imported (since json loads only to print, in the run): the JSON message still comes, in one line
        ("json.decoder", signal.SIGINT, 130, ["postures", "--json"]),
    ],
)
def test_a_signal_before_main_runs_ends_in_one_line(tmp_path, held, signum, code, args):
    child = subprocess.Popen(
        [sys.executable, "-c", CHILD, held, *args],
        cwd=tmp_path,
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
    )
    with owned(child) as proc:
        assert proc.stdout.readline() == f"importing {held}\n"  # the event: inside the window
        proc.send_signal(signum)
        out, err = proc.communicate(timeout=60)
    assert proc.returncode == code, err
    assert out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    name = signal.Signals(signum).name
    if "--json" in args:
        assert name in json.loads(lines[0])["error"]
    else:
        assert lines[0].startswith("orthoglide: error: ") and name in lines[0]
    assert list(tmp_path.iterdir()) == []


def test_the_program_runs_the_cli_through_the_entry_point(tmp_path):
    done = subprocess.run(
        [sys.executable, "-m", "orthoglide_pin", "--version"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=60,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
    )
    assert done.returncode == 0 and done.stdout.startswith("orthoglide "), done.stderr
    import tomllib

    scripts = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]["scripts"]
    assert scripts["orthoglide"] == "orthoglide_pin.entry:run"


CHILD_WRAPPING = """
import os, signal, sys
import orthoglide_pin.cli.postures as postures

def run(args):  # a library that turns the signal's exception into its own, as numpy's import does
    try:
        os.kill(os.getpid(), SIGNUM)
        signal.pause()  # returns once the handler has run (it raised)
    except BaseException as exc:
        raise ImportError("C extension failed to load") from None
    return 0

postures.run = run
from orthoglide_pin.cli import main
sys.exit(main(["postures"]))
"""


@pytest.mark.parametrize("signum, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_signal_a_library_turns_into_its_own_error_still_ends_the_run_quietly(tmp_path, signum, code):
    done = subprocess.run(
        [sys.executable, "-c", CHILD_WRAPPING.replace("SIGNUM", str(int(signum)))],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=60,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
    )
    assert done.returncode == code, done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in done.stderr, done.stderr
    assert lines[0].startswith("orthoglide: error: ") and signal.Signals(signum).name in lines[0]


def test_an_error_without_a_signal_is_not_reported_as_one(tmp_path):
    child = CHILD_WRAPPING.replace("os.kill(os.getpid(), SIGNUM)\n        signal.pause()", "raise RuntimeError")
    done = subprocess.run(
        [sys.executable, "-c", child], cwd=tmp_path, capture_output=True, text=True, timeout=60, env={**os.environ, "PYTHONPATH": str(ROOT)}
    )
    assert done.returncode == 1 and "ImportError: C extension failed to load" in done.stderr  # a bug stays visible
