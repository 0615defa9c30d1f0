"""Two ``orthoglide report`` processes on the same ``--out``: one wins, nothing is lost.

Fault injection with processes this test owns: both are started in ``tmp_path``. The
race is made deterministic with events, not sleeps: the first run is stopped (SIGSTOP)
as soon as its first progress line shows that it has reserved the folder, the second run
is started and runs to its end, then the first is continued (SIGCONT) and finishes.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from pathlib import Path

from orthoglide_pin.files import FOLDER_MARKER

from .utils import owned, read_until, start_cli

ROOT = Path(__file__).resolve().parents[1]


def tree(folder: Path) -> list[str]:
    """Every path under ``folder``, relative, sorted."""
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*"))


def test_two_concurrent_reports_on_one_folder_one_wins_and_nothing_is_lost(tmp_path):
    with owned(start_cli(tmp_path, "report", "--quick", "--out", "rep")) as first:
        seen = read_until(first.stderr, "[1/")  # the event: the folder is reserved (new_folder)
        assert "[1/" in seen, seen + first.stderr.read()
        first.send_signal(signal.SIGSTOP)  # hold the winner inside its run (owned() kills it if the test fails)
        reserved = tmp_path / "rep"
        assert reserved.is_dir() and list(reserved.iterdir()) == []  # reserved, still empty
        before = tree(tmp_path)  # the reservation and the winner's private work folder

        second = subprocess.run(
            [sys.executable, "-m", "orthoglide_pin", "report", "--quick", "--out", "rep"],
            cwd=tmp_path,
            capture_output=True,
            text=True,
            timeout=120,
            env={**os.environ, "PYTHONPATH": str(ROOT)},
        )
        assert second.returncode == 1, second.stderr
        lines = second.stderr.strip().splitlines()
        assert len(lines) == 1, second.stderr  # one line: no progress, no traceback
        assert lines[0].startswith("orthoglide: error: ") and "rep" in lines[0], lines[0]
        assert second.stdout == ""
        # The loser touched neither the reservation nor anything else in the folder.
        assert tree(tmp_path) == before
        assert reserved.is_dir() and list(reserved.iterdir()) == []

        first.send_signal(signal.SIGCONT)
        first.wait(timeout=300)
        err = seen + first.stderr.read()
        out = first.stdout.read()
    assert first.returncode == 0, err
    assert "wrote rep/report.md" in out
    # The winner's folder is whole: every file its marker lists is there, and nothing else.
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rep"]
    listed = json.loads((reserved / FOLDER_MARKER).read_text(encoding="utf-8"))["files"]
    present = sorted(str(p.relative_to(reserved)) for p in reserved.rglob("*") if p.is_file() and p.name != FOLDER_MARKER)
    assert present == sorted(listed)
    assert {"report.md", "report.html", "report.json"} <= set(listed)
    assert json.loads((reserved / "report.json").read_text(encoding="utf-8"))["sections"]
