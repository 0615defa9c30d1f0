"""Target and command files of ``orthoglide compensate`` (CSV, mm).

Targets: a header line ``x_mm,y_mm,z_mm`` then one TCP target per line (paper
coordinates: origin at the actuator axes' intersection); lines starting with ``#`` are
comments. Commands (written): one line per target, the columns of :data:`COMMAND_COLUMNS`.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ..errors import OrthoglideError
from ..files import read_user_text, write_text_atomically
from .compensation import Compensation

TARGET_COLUMNS = ("x_mm", "y_mm", "z_mm")
COMMAND_COLUMNS = (
    *TARGET_COLUMNS,
    "rho_x_mm",
    "rho_y_mm",
    "rho_z_mm",
    "rho_nominal_x_mm",
    "rho_nominal_y_mm",
    "rho_nominal_z_mm",
    "tcp_error_mm",
    "nominal_tcp_error_mm",
)


class TargetFileError(OrthoglideError, ValueError):
    """A targets file is malformed."""


def parse_targets(text: str, source: str = "targets") -> np.ndarray:
    """Targets [m], shape (n, 3), from CSV text in mm."""
    lines = [line for line in text.splitlines() if line.strip() and not line.lstrip().startswith("#")]
    if not lines:
        raise TargetFileError(f"{source}: empty file")
    rows = list(csv.reader(io.StringIO("\n".join(lines))))
    header = tuple(cell.strip() for cell in rows[0])
    if header != TARGET_COLUMNS:
        raise TargetFileError(f"{source}: header must be 'x_mm,y_mm,z_mm' (TCP targets in mm), got {','.join(header)!r}")
    if len(rows) == 1:
        raise TargetFileError(f"{source}: no targets after the header")
    out = []
    for number, row in enumerate(rows[1:], start=1):
        if len(row) != 3:
            raise TargetFileError(f"{source}: target {number}: expected 3 values, got {len(row)}")
        try:
            values = [float(cell) for cell in row]
        except ValueError:
            raise TargetFileError(f"{source}: target {number}: {','.join(row)!r} is not three numbers") from None
        if not all(math.isfinite(v) for v in values):
            raise TargetFileError(f"{source}: target {number}: {','.join(row)!r} is not finite")
        out.append(values)
    return np.array(out) * 1e-3


def read_targets(path: str | Path) -> np.ndarray:
    """Targets [m] from a CSV file in mm."""
    path = Path(path)
    return parse_targets(read_user_text(path, TargetFileError), str(path))


def format_commands(results: Sequence[Compensation], comment: str | None = None) -> str:
    """CSV text (mm) of the commands, one line per target."""
    out = io.StringIO()
    for line in (comment or "").splitlines():
        out.write(f"# {line}\n")
    out.write(",".join(COMMAND_COLUMNS) + "\n")
    for r in results:
        values = [*r.target, *r.rho, *r.rho_nominal, r.tcp_error, r.nominal_tcp_error]
        out.write(",".join(repr(float(v) * 1e3) for v in values) + "\n")
    return out.getvalue()


def write_commands(path: str | Path, results: Sequence[Compensation], comment: str | None = None, force: bool = False) -> Path:
    """Write the commands CSV; an existing file only with ``force``."""
    return write_text_atomically(path, format_commands(results, comment), force=force)
