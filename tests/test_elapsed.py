"""``since_process_start``: a process's age against the wall time its parent measured."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

# The child works (no sleep: it must be seen running) until its own clock says 0.4 s.
CHILD = """
import time
begin = time.perf_counter()
from orthoglide_pin.elapsed import since_process_start
while time.perf_counter() - begin < 0.4:
    pass
print(since_process_start())
"""


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs Linux /proc")
def test_a_child_process_age_lies_between_its_own_clock_and_the_parents():
    begin = time.perf_counter()
    done = subprocess.run(
        [sys.executable, "-c", CHILD], capture_output=True, text=True, check=True, cwd=ROOT, env={**os.environ, "PYTHONPATH": str(ROOT)}
    )
    wall = time.perf_counter() - begin
    age = float(done.stdout)
    # At least the child's own 0.4 s; at most what the parent waited, plus one clock tick
    # (/proc counts the start in ticks of 10 ms).
    assert 0.4 <= age <= wall + 0.011, (age, wall)


def test_none_where_proc_is_missing(monkeypatch):
    from orthoglide_pin import elapsed

    def missing(self):
        raise FileNotFoundError(self)

    monkeypatch.setattr(Path, "read_text", missing)
    assert elapsed.since_process_start() is None
