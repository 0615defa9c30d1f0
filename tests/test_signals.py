"""SIGINT and SIGTERM during a run: no traceback, nothing partial, exit 130 / 143.

Each test starts the CLI as its own subprocess in ``tmp_path``, waits for an event the
command prints (a progress line), signals it, and looks only at that folder and process.
"""

from __future__ import annotations

import signal

import pytest

from .utils import owned, read_until, start_cli


@pytest.mark.parametrize("signum, code", [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_a_signal_during_report_leaves_nothing_and_no_traceback(tmp_path, signum, code):
    with owned(start_cli(tmp_path, "report", "--quick", "--out", "rep")) as proc:
        seen = read_until(proc.stderr, "[2/")  # the event: the run is under way, files being made
        assert "[2/" in seen, seen
        proc.send_signal(signum)
        proc.wait(timeout=120)
        err = seen + proc.stderr.read()  # not communicate(): it would skip what read() buffered
    assert proc.returncode == code, err
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err
    assert err.rstrip().splitlines()[-1].startswith("orthoglide: error: ")
    assert sorted(p.name for p in tmp_path.iterdir()) == []  # no report, no partial folder


def test_a_signal_during_report_keeps_the_previous_report(tmp_path):
    from orthoglide_pin.files import FOLDER_MARKER

    old = tmp_path / "rep"
    old.mkdir()
    (old / "report.md").write_text("previous")
    (old / FOLDER_MARKER).write_text('{"files": ["report.md"]}')
    with owned(start_cli(tmp_path, "report", "--quick", "--force", "--out", "rep")) as proc:
        assert "[2/" in read_until(proc.stderr, "[2/")
        proc.send_signal(signal.SIGTERM)
        proc.wait(timeout=120)
    assert proc.returncode == 143
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rep"]
    assert (old / "report.md").read_text() == "previous"
