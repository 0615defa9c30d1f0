"""Wall time since this process started, imports included: what a user waits for a command.

The report prints it beside its own total, which starts only once the report's modules
are imported (about a second: matplotlib, scipy, meshcat).
"""

from __future__ import annotations

import os
import time
from pathlib import Path


def since_process_start() -> float | None:
    """Seconds [s] since this process started (Linux ``/proc``), or ``None`` where unknown."""
    try:
        # Field 22 of /proc/self/stat is the start time in clock ticks after boot. The
        # command name (field 2) may hold spaces: count from the last ')'.
        fields = Path("/proc/self/stat").read_text().rsplit(")", 1)[1].split()
        started = int(fields[19]) / os.sysconf("SC_CLK_TCK")
        return time.clock_gettime(time.CLOCK_BOOTTIME) - started
    except (OSError, ValueError, IndexError, AttributeError):
        return None
