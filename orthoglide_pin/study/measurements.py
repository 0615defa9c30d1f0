"""Reading files: the twelve gauge readings as CSV.

Format (UTF-8, comma-separated), one header line then one row per reading, in any
order, every one of the twelve names exactly once::

    reading,value_mm
    xy+,-0.19
    yx+,0.08
    ...

Values are in mm. Lines starting with ``#`` are comments. The file is only read.

Comment lines of the form ``# key: value`` before the ``reading,value_mm`` line are the
file's *measurement header* (how the readings were measured: gauge model, bar radius,
gauge position, postures, noise), read by :func:`read_readings_file` into a
:class:`~orthoglide_pin.study.measurement_model.MeasurementModel`; the keys are
documented in ``docs/readings-files.md``.
"""

from __future__ import annotations

import csv
import io
from pathlib import Path
from typing import NamedTuple

import numpy as np

from ..errors import OrthoglideError
from ..files import read_user_text, write_text_atomically
from ..machine.gauges import READINGS
from ..numbers import parse_decimal
from .measurement_model import MeasurementModel, parse_header

HEADER = ("reading", "value_mm")


class MeasurementError(OrthoglideError, ValueError):
    """A readings file is malformed (names, header, values)."""


def parse_readings(text: str, source: str = "readings", names: tuple[str, ...] = READINGS) -> np.ndarray:
    """Readings [m] in ``names`` order (default: the twelve of the paper) from CSV text (mm)."""
    lines = [line for line in text.splitlines() if line.strip() and not line.lstrip().startswith("#")]
    if not lines:
        raise MeasurementError(f"{source}: empty file")
    try:
        rows = list(csv.reader(io.StringIO("\n".join(lines))))
    except csv.Error as exc:  # a NUL byte, ...
        raise MeasurementError(f"{source}: not a CSV text file ({exc})") from None
    header = tuple(cell.strip() for cell in rows[0])
    if header != HEADER:
        raise MeasurementError(f"{source}: header must be 'reading,value_mm' (values in mm), got {','.join(header)!r}")
    values: dict[str, float] = {}
    for number, row in enumerate(rows[1:], start=2):
        if len(row) != 2:
            raise MeasurementError(f"{source}: data line {number}: expected 2 fields, got {len(row)}")
        name, text_value = row[0].strip(), row[1].strip()
        if name not in names:
            raise MeasurementError(f"{source}: unknown reading {name!r}; known: {_listing(names)}")
        if name in values:
            raise MeasurementError(f"{source}: reading {name!r} appears twice")
        try:
            values[name] = parse_decimal(text_value)
        except ValueError as exc:
            raise MeasurementError(f"{source}: data line {number}: reading {name!r}: {exc} (value in mm)") from None
    missing = [n for n in names if n not in values]
    if missing:
        raise MeasurementError(f"{source}: missing reading(s) {_listing(missing)}")
    return np.array([values[n] for n in names]) * 1e-3


def _listing(names) -> str:
    names = list(names)
    return " ".join(names) if len(names) <= 24 else " ".join(names[:24]) + f" ... ({len(names)} in all)"


def read_readings(path: str | Path) -> np.ndarray:
    """Twelve readings [m] from a CSV file (mm)."""
    path = Path(path)
    return parse_readings(read_user_text(path, MeasurementError), str(path))


class ReadingsFile(NamedTuple):
    """A readings file: the values and how they were measured.

    Attributes:
        readings: The twelve readings [m] in READINGS order.
        measurement: The measurement model of the header, or None (no header).
        header: The header's ``key: value`` entries as written (file units).
    """

    readings: np.ndarray
    measurement: MeasurementModel | None
    header: dict[str, str]


def header_lines(text: str) -> list[str]:
    """The comment lines before the first data line (where the header lives)."""
    out = []
    for line in text.splitlines():
        stripped = line.strip()
        if stripped and not stripped.startswith("#"):
            break
        if stripped:
            out.append(stripped)
    return out


def parse_readings_file(text: str, source: str = "readings") -> ReadingsFile:
    """Readings and measurement header from CSV text (see the module docstring)."""
    measurement, header = parse_header(header_lines(text), source)
    names = measurement.protocol.names if measurement is not None and measurement.protocol is not None else READINGS
    return ReadingsFile(parse_readings(text, source, names), measurement, header)


def read_readings_file(path: str | Path) -> ReadingsFile:
    """Readings [m] and the measurement header of a CSV file."""
    path = Path(path)
    return parse_readings_file(read_user_text(path, MeasurementError), str(path))


def format_readings(
    readings_m: np.ndarray, comment: str | None = None, header: dict[str, str] | None = None, names: tuple[str, ...] = READINGS
) -> str:
    """CSV text of readings given in metres (written in mm), named ``names`` (default: the paper's twelve).

    ``header`` entries are written first as ``# key: value`` lines, then ``comment``.
    """
    out = io.StringIO()
    for key, value in (header or {}).items():
        out.write(f"# {key}: {value}\n")
    if comment:
        for line in comment.splitlines():
            out.write(f"# {line}\n")
    out.write(",".join(HEADER) + "\n")
    if len(names) != len(readings_m):
        raise MeasurementError(f"{len(readings_m)} readings for {len(names)} names")
    for name, value in zip(names, np.asarray(readings_m)):
        out.write(f"{name},{float(value) * 1e3!r}\n")  # every digit: a round trip loses nothing
    return out.getvalue()


def write_readings(
    path: str | Path,
    readings_m: np.ndarray,
    comment: str | None = None,
    force: bool = False,
    header: dict[str, str] | None = None,
    names: tuple[str, ...] = READINGS,
) -> None:
    """Write a readings CSV (with an optional measurement header); refuse to overwrite an
    existing file unless ``force``."""
    try:
        write_text_atomically(path, format_readings(readings_m, comment, header, names), force=force)
    except OrthoglideError as exc:
        raise MeasurementError(str(exc)) from None
