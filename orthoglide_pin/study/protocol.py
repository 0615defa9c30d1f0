"""Measurement protocols: which dial-gauge readings to take, and their file.

A protocol is a list of :class:`ProtocolReading`: the observed leg, where the gauge stands
along it (a fraction of the leg's midline at Zero, from the carriage point B (0) to the
platform point C (1)), the direction it measures along, and the commanded TCP of the
posture. Every gauge is zeroed at the Zero posture: a reading is the gauge's value at the
posture minus its value at Zero. Readings that use the same gauge (leg, fraction,
direction) share that zero reading, which correlates them: the noise covariance is
``sigma^2 (I + S)`` with ``S_ab = 1`` when readings a and b share a gauge (eq. 14 is the
paper's case, two readings per gauge). :meth:`Protocol.design` turns a protocol into the
:class:`~orthoglide_pin.machine.gauges.ExperimentDesign` the rest of the package
evaluates (readings, exact Jacobians, noise covariance).

:func:`reference_protocol` is the paper's: twelve readings, gauges at the middle of the
legs, the Max/Min postures of each leg.

Protocol files are YAML, lengths in mm::

    units: mm
    constraints: {gauge_range_mm: 5, contact_margin_mm: 3, end_clearance_mm: 20}
    readings:
    - {name: xy+, leg: y, fraction: 0.5, direction: x, tcp_mm: [0.0, 60.0, 0.0]}
    - ...

``constraints`` (optional, defaults of :class:`~orthoglide_pin.study.feasibility.GaugeLimits`)
state the gauge the protocol is meant for; :func:`load_protocol` refuses a protocol with a
reading that breaks them on the nominal machine (see :mod:`~orthoglide_pin.study.feasibility`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
import yaml

from ..errors import OrthoglideError
from ..files import read_user_text, write_text_atomically
from ..machine.gauges import READINGS, ExperimentDesign, gauge_reading, reading_axes
from ..machine.geometry import Geometry
from .feasibility import GaugeLimits, check_protocol_feasible

AXES = "xyz"
_READING_KEYS = ("name", "leg", "fraction", "direction", "tcp_mm")


class ProtocolError(OrthoglideError, ValueError):
    """A protocol (or protocol file) is malformed or asks for an impossible reading."""


class ProtocolReading(NamedTuple):
    """One dial-gauge reading of a protocol.

    Attributes:
        name: A label, unique in the protocol (the readings file's row name).
        leg: World axis of the observed leg (0, 1, 2 for X, Y, Z).
        fraction: Gauge position along the leg's midline at Zero, in (0, 1): 0 at the
            carriage point B, 1 at the platform point C.
        direction: World axis the gauge measures along (not ``leg``).
        tcp: Commanded TCP of the posture (x, y, z) [m].
    """

    name: str
    leg: int
    fraction: float
    direction: int
    tcp: tuple[float, float, float]

    @property
    def gauge(self) -> tuple[int, float, int]:
        """The gauge this reading uses: (leg, fraction, direction); one zero reading each."""
        return (self.leg, self.fraction, self.direction)

    def describe(self) -> str:
        """One-line text naming the reading, e.g. ``reading 'r3' (leg x, fraction 0.3, ...)``."""
        x, y, z = (v * 1e3 for v in self.tcp)
        return (
            f"reading {self.name!r} (leg {AXES[self.leg]}, fraction {self.fraction:g}, direction {AXES[self.direction]}, "
            f"TCP ({x:.6g}, {y:.6g}, {z:.6g}) mm)"
        )

    def to_mm(self) -> dict[str, Any]:
        """The file/JSON form: ``{name, leg, fraction, direction, tcp_mm}``."""
        return {
            "name": self.name,
            "leg": AXES[self.leg],
            "fraction": float(self.fraction),
            "direction": AXES[self.direction],
            "tcp_mm": [round(v * 1e3, 9) for v in self.tcp],  # 1e-12 m: far below anything physical
        }


@dataclass(frozen=True)
class Protocol:
    """A measurement protocol: readings, each against its gauge's zero at Zero."""

    readings: tuple[ProtocolReading, ...]

    def __post_init__(self) -> None:
        check_readings(self.readings)

    def __len__(self) -> int:
        return len(self.readings)

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(r.name for r in self.readings)

    @cached_property
    def design(self) -> ExperimentDesign:
        """The readings as an experiment design (observation = raw reading minus its gauge's zero)."""
        return ExperimentDesign(tuple(gauge_reading(r.name, r.leg, r.direction, r.tcp, r.fraction) for r in self.readings))

    @property
    def gauges(self) -> tuple[tuple[int, float, int], ...]:
        """The distinct gauges (leg, fraction, direction), in order of first use."""
        return tuple(dict.fromkeys(r.gauge for r in self.readings))

    def noise_covariance(self, sigma: float = 1.0) -> np.ndarray:
        """``sigma^2 (I + S)``, ``S_ab = 1`` for readings sharing a gauge (units of sigma squared)."""
        return self.design.noise_covariance(sigma)

    def to_mm(self) -> list[dict[str, Any]]:
        return [r.to_mm() for r in self.readings]


def check_readings(readings: tuple[ProtocolReading, ...]) -> None:
    """Raise :class:`ProtocolError` for a malformed list of readings (names, axes, fractions, TCPs)."""
    if not readings:
        raise ProtocolError("a protocol needs at least one reading")
    names: set[str] = set()
    seen: set[tuple] = set()
    for r in readings:
        if not isinstance(r.name, str) or not r.name or "," in r.name or r.name != r.name.strip():
            raise ProtocolError(f"reading name {r.name!r} must be a non-empty text without commas or surrounding spaces")
        if r.name in names:
            raise ProtocolError(f"reading name {r.name!r} appears twice")
        names.add(r.name)
        if r.leg not in (0, 1, 2) or r.direction not in (0, 1, 2):
            raise ProtocolError(f"reading {r.name!r}: leg and direction must be x, y or z")
        if r.direction == r.leg:
            raise ProtocolError(
                f"reading {r.name!r}: the gauge measures across the leg, so its direction cannot be the leg's axis {AXES[r.leg]}"
            )
        if not (isinstance(r.fraction, float) and 0.0 < r.fraction < 1.0):
            raise ProtocolError(
                f"reading {r.name!r}: fraction {r.fraction!r} outside (0, 1) (0 at the carriage point B, 1 at the platform point C)"
            )
        if len(r.tcp) != 3 or not all(isinstance(v, float) and math.isfinite(v) for v in r.tcp):
            raise ProtocolError(f"reading {r.name!r}: tcp must be three finite numbers [m], got {r.tcp!r}")
        if all(v == 0.0 for v in r.tcp):
            raise ProtocolError(f"{r.describe()}: a reading at the Zero posture is zero by construction (the gauge is zeroed there)")
        key = (r.gauge, r.tcp)
        if key in seen:
            raise ProtocolError(f"{r.describe()}: the same gauge at the same posture appears twice")
        seen.add(key)


def reference_protocol(geometry: Geometry, fraction: float = 0.5) -> Protocol:
    """The paper's twelve readings (eq. 11 order): gauges at ``fraction`` of each leg, Max/Min postures."""
    out = []
    for name in READINGS:
        leg, direction = reading_axes(name)
        tcp = [0.0, 0.0, 0.0]
        tcp[leg] = geometry.rho_max if name.endswith("+") else geometry.rho_min
        out.append(ProtocolReading(name, leg, float(fraction), direction, (tcp[0], tcp[1], tcp[2])))
    return Protocol(tuple(out))


# ---- files (YAML, mm) --------------------------------------------------------


def protocol_to_dict(protocol: Protocol, limits: GaugeLimits | None = None) -> dict[str, Any]:
    """The file form of a protocol (mm), with the constraints it was made for."""
    limits = limits or GaugeLimits()
    return {"units": "mm", "constraints": limits.to_mm(), "readings": protocol.to_mm()}


def dump_protocol(protocol: Protocol, limits: GaugeLimits | None = None, comment: str | None = None) -> str:
    """YAML text of a protocol (mm); ``comment`` lines become ``#`` lines at the top."""
    head = "".join(f"# {line}\n" for line in (comment or "").splitlines())
    body = yaml.safe_dump(protocol_to_dict(protocol, limits), sort_keys=False, default_flow_style=None, width=200)
    return head + body


def write_protocol(
    path: str | Path, protocol: Protocol, limits: GaugeLimits | None = None, comment: str | None = None, force: bool = False
) -> Path:
    """Write a protocol file atomically; refuse to overwrite an existing file unless ``force``."""
    return write_text_atomically(path, dump_protocol(protocol, limits, comment), force=force)


def protocol_from_dict(data: Any, source: str = "protocol") -> tuple[Protocol, GaugeLimits]:
    """Parse the file form (mm): returns the protocol and the constraints it states.

    Raises:
        ProtocolError: unknown keys, an unknown leg or direction, a fraction outside (0, 1),
            a non-numeric TCP, duplicated names or readings.
    """
    if not isinstance(data, Mapping):
        raise ProtocolError(f"{source}: expected a mapping with 'readings' (and optionally 'units', 'constraints')")
    unknown = sorted(set(map(str, data)) - {"units", "constraints", "readings"})
    if unknown:
        raise ProtocolError(f"{source}: unknown key(s) {', '.join(unknown)}; known: units, constraints, readings")
    if data.get("units", "mm") != "mm":
        raise ProtocolError(f"{source}: units must be mm, got {data.get('units')!r}")
    limits = _limits_from_dict(data.get("constraints") or {}, source)
    rows = data.get("readings")
    if not isinstance(rows, list) or not rows:
        raise ProtocolError(f"{source}: 'readings' must be a non-empty list")
    readings = tuple(_reading_from_dict(row, k, source) for k, row in enumerate(rows, start=1))
    try:
        return Protocol(readings), limits
    except ProtocolError as exc:
        raise ProtocolError(f"{source}: {exc}") from None


def load_protocol(path: str | Path, geometry: Geometry) -> tuple[Protocol, GaugeLimits]:
    """Read a protocol file and check every reading on the nominal machine of ``geometry``.

    Raises:
        ProtocolError: unreadable or malformed file.
        InfeasibleReadingError: a reading that the stated gauge cannot take (named, with its
            displacement and the limit), or an unreachable posture.
    """
    path = Path(path)
    text = read_user_text(path, ProtocolError, "protocol file ")
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ProtocolError(f"{path}: not valid YAML ({' '.join(str(exc).split())})") from None
    protocol, limits = protocol_from_dict(data, str(path))
    check_protocol_feasible(geometry, protocol.readings, limits, source=str(path))
    return protocol, limits


def _limits_from_dict(data: Any, source: str) -> GaugeLimits:
    if not isinstance(data, Mapping):
        raise ProtocolError(f"{source}: 'constraints' must be a mapping")
    keys = {"gauge_range_mm": "gauge_range", "contact_margin_mm": "contact_margin", "end_clearance_mm": "end_clearance"}
    unknown = sorted(set(map(str, data)) - set(keys))
    if unknown:
        raise ProtocolError(f"{source}: unknown constraint(s) {', '.join(unknown)}; known: {', '.join(keys)}")
    values = {}
    for key, field in keys.items():
        if key in data:
            values[field] = _number(data[key], f"{source}: constraint {key}") * 1e-3
    try:
        return GaugeLimits(**values)
    except OrthoglideError as exc:
        raise ProtocolError(f"{source}: {exc}") from None


def _reading_from_dict(row: Any, index: int, source: str) -> ProtocolReading:
    where = f"{source}: reading {index}"
    if not isinstance(row, Mapping):
        raise ProtocolError(f"{where}: expected a mapping with keys {', '.join(_READING_KEYS)}")
    unknown = sorted(set(map(str, row)) - set(_READING_KEYS))
    missing = [k for k in _READING_KEYS[1:] if k not in row]
    if unknown or missing:
        raise ProtocolError(
            f"{where}: "
            + "; ".join(filter(None, [unknown and f"unknown key(s) {', '.join(unknown)}", missing and f"missing {', '.join(missing)}"]))
        )
    name = str(row.get("name", f"r{index}"))
    leg, direction = _axis(row["leg"], f"{where}: leg"), _axis(row["direction"], f"{where}: direction")
    fraction = _number(row["fraction"], f"{where}: fraction")
    tcp = row["tcp_mm"]
    if not isinstance(tcp, (list, tuple)) or len(tcp) != 3:
        raise ProtocolError(f"{where}: tcp_mm must be a list of three numbers [mm], got {tcp!r}")
    x, y, z = (_number(v, f"{where}: tcp_mm") * 1e-3 for v in tcp)
    return ProtocolReading(name, leg, fraction, direction, (x, y, z))


def _axis(value: Any, where: str) -> int:
    if not isinstance(value, str) or value.lower() not in ("x", "y", "z"):
        raise ProtocolError(f"{where} must be x, y or z, got {value!r}")
    return AXES.index(value.lower())


def _number(value: Any, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ProtocolError(f"{where} must be a finite number, got {value!r}")
    return float(value)
