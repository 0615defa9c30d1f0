"""How a set of gauge readings was measured, from the readings file to the fit.

A readings file records its measurement in a header (see ``docs/readings-files.md``,
the one place where the header is documented): ``# key: value`` comment lines before
the ``reading,value_mm`` line. :class:`MeasurementModel` is that record in SI, and it
is also what predicts the readings of a geometry, so that ``simulate`` and
``calibrate`` use one model of the gauges from end to end:

* ``gauge_model: midline``: the gauge reads where the leg's midline (halfway between
  the parallelogram's bars) crosses its plane (the paper's idealisation), standing at
  ``gauge_fraction`` of the leg (0 at the carriage, 1 at the platform);
* ``gauge_model: bar_surface``: the gauge's point tip touches bar 1, a cylinder of
  ``bar_radius_mm``, at the bar's middle (``gauge_fraction`` 0.5 only).

``stroke_max_mm`` / ``stroke_min_mm`` are the Max and Min postures' TCP strokes the
readings were taken at (the geometry's actuator limits in the paper's experiment);
``sigma_mm`` is the std of the noise of one raw gauge reading when it is known (a
simulation records it). ``protocol`` holds a general measurement protocol (see
:mod:`~orthoglide_pin.study.protocol` and ``orthoglide design``) as one line of JSON, the
list of readings ``[{name, leg, fraction, direction, tcp_mm}, ...]``: the file's rows are
then that protocol's readings (midline gauges; each reading carries its own gauge position
and posture, so ``gauge_fraction`` and the strokes do not apply). Keys are registered in :data:`HEADER_KEYS`; a file with an
unknown key is refused rather than half understood. To add a key, add an entry there
(and a row to the documentation).
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import OrthoglideError
from ..machine.gauges import ExperimentDesign, bar_surface_readings, full_model_readings, observations_jacobian_from_midlines, paper_design
from ..machine.geometry import Geometry
from ..machine.machine import Machine
from ..numbers import parse_decimal
from .sensitivity import ReadingSensitivity, reading_sensitivity, resolve_parameters

#: The gauge models a readings file may name.
GAUGE_MODELS = ("midline", "bar_surface")
#: Step of the central differences of the bar-surface readings [m or rad].
BAR_SURFACE_STEP = 1e-6
#: A header line: ``# key: value`` with a lower-case identifier as key.
HEADER_LINE = re.compile(r"^#\s*([a-z][a-z0-9_]*)\s*:\s*(.*?)\s*$")


class MeasurementModelError(OrthoglideError, ValueError):
    """A measurement header is invalid, or contradicts what the command was told."""


def _positive_mm(key: str, text: str) -> float:
    value = _number_mm(key, text)
    if value <= 0.0:
        raise MeasurementModelError(f"header {key}: must be positive, got {text}")
    return value


def _number_mm(key: str, text: str) -> float:
    try:
        value = parse_decimal(text)
    except ValueError as exc:
        raise MeasurementModelError(f"header {key}: {exc}") from None
    return value * 1e-3


def _fraction(key: str, text: str) -> float:
    value = _number_mm(key, text) * 1e3
    if not 0.0 < value < 1.0:
        raise MeasurementModelError(f"header {key}: must lie strictly between 0 and 1, got {text}")
    return value


def _newtons(key: str, text: str) -> float:
    value = _number_mm(key, text) * 1e3
    if value < 0.0:
        raise MeasurementModelError(f"header {key}: a gauge force is not negative, got {text}")
    return value


def _gauge_model(key: str, text: str) -> str:
    if text not in GAUGE_MODELS:
        raise MeasurementModelError(f"header {key}: {text!r} is not a gauge model; known: {', '.join(GAUGE_MODELS)}")
    return text


def _closure(key: str, text: str) -> str:
    if text not in ("elastic", "rigid"):
        raise MeasurementModelError(f"header {key}: {text!r} is not a closure; known: elastic, rigid")
    return text


def _text(key: str, text: str) -> str:
    return text


def _protocol(key: str, text: str):
    from .protocol import ProtocolError, protocol_from_dict

    try:
        rows = json.loads(text)
    except ValueError as exc:
        raise MeasurementModelError(f"header {key}: not one line of JSON ({exc})") from None
    try:
        return protocol_from_dict({"readings": rows}, f"header {key}")[0]
    except ProtocolError as exc:
        raise MeasurementModelError(str(exc)) from None


#: Header keys: key -> (field of :class:`MeasurementModel` or None for free text,
#: parser of the value text into SI, one-line description).
HEADER_KEYS: dict[str, tuple[str | None, Callable[[str, str], object], str]] = {
    "gauge_model": ("gauge_model", _gauge_model, "midline or bar_surface"),
    "bar_radius_mm": ("bar_radius", _positive_mm, "radius of bar 1 the gauge tips touch [mm] (bar_surface)"),
    "gauge_fraction": ("gauge_fraction", _fraction, "where the gauge stands along the leg (0 carriage, 1 platform)"),
    "stroke_max_mm": ("stroke_max", _number_mm, "TCP stroke of the Max postures [mm]"),
    "stroke_min_mm": ("stroke_min", _number_mm, "TCP stroke of the Min postures [mm]"),
    "sigma_mm": ("sigma", _positive_mm, "std of one raw gauge reading's noise [mm], when known"),
    "gauge_force_n": (
        "gauge_force",
        _newtons,
        "force of each gauge's spring on the leg [N] (orthoglide simulate --gauge-force; elastic fit: modelled; rigid: not)",
    ),
    "protocol": (
        "protocol",
        _protocol,
        "the readings' protocol: JSON list of {name, leg, fraction, direction, tcp_mm} (orthoglide design)",
    ),
    "closure": (None, _closure, "elastic or rigid: the full model's closure that simulated the readings (orthoglide simulate)"),
    "source": (None, _text, "free text: where the readings come from"),
    "note": (None, _text, "free text"),
}


@dataclass(frozen=True)
class MeasurementModel:
    """How the twelve readings were (or are to be) measured; SI units.

    Attributes:
        gauge_model: ``"midline"`` or ``"bar_surface"``.
        bar_radius: Radius of bar 1 [m] (``bar_surface`` only, else None).
        gauge_fraction: Where each gauge stands along its leg at Zero (0.5: the middle).
        stroke_max: TCP stroke of the Max postures [m]; None: the geometry's ``rho_max``.
        stroke_min: TCP stroke of the Min postures [m]; None: the geometry's ``rho_min``.
        sigma: Std of one raw reading's noise [m] if known, else None.
        protocol: A general protocol (:class:`~orthoglide_pin.study.protocol.Protocol`) the
            readings follow instead of the paper's twelve; midline gauges only.
        gauge_force: Force of each gauge's spring on its leg [N], pushing along the
            gauge's +axis. Simulated readings include the leg's elastostatic yield
            (:func:`orthoglide_pin.study.gauge_force.reading_bias`, the paper's twelve
            midline readings at the leg's middle only); :meth:`readings` and
            :meth:`jacobian` stay rigid and do not model that bias, the elastic ones
            (:mod:`~orthoglide_pin.study.elastic_sensitivity`) load the equilibria with it.
    """

    gauge_model: str = "midline"
    bar_radius: float | None = None
    gauge_fraction: float = 0.5
    stroke_max: float | None = None
    stroke_min: float | None = None
    sigma: float | None = None
    protocol: Any = None
    gauge_force: float = 0.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.gauge_force) and self.gauge_force >= 0.0):
            raise MeasurementModelError(f"gauge force must be a finite, non-negative force [N], got {self.gauge_force}")
        if self.gauge_force != 0.0 and (self.protocol is not None or self.gauge_model != "midline" or self.gauge_fraction != 0.5):
            raise MeasurementModelError(
                f"gauge force {self.gauge_force:g} N: its bias is modelled for the paper's twelve midline readings at the "
                "leg's middle only (no protocol, bar_surface or gauge fraction other than 0.5)"
            )
        if self.protocol is not None:
            if self.gauge_model != "midline":
                raise MeasurementModelError("protocols are modelled with midline gauges only (no bar_surface)")
            if self.gauge_fraction != 0.5 or self.stroke_max is not None or self.stroke_min is not None:
                raise MeasurementModelError(
                    "a protocol gives each reading's gauge position and posture: no gauge_fraction or strokes with it"
                )
        if self.gauge_model not in GAUGE_MODELS:
            raise MeasurementModelError(f"unknown gauge model {self.gauge_model!r}; known: {', '.join(GAUGE_MODELS)}")
        if self.gauge_model == "bar_surface":
            if self.bar_radius is None or not (math.isfinite(self.bar_radius) and self.bar_radius > 0.0):
                raise MeasurementModelError(f"the bar_surface gauge model needs a positive bar radius, got {self.bar_radius}")
            if self.gauge_fraction != 0.5:
                raise MeasurementModelError(
                    f"bar_surface gauges are modelled at the bar's middle only (gauge fraction 0.5), got {self.gauge_fraction:g}"
                )
        elif self.bar_radius is not None:
            raise MeasurementModelError("a bar radius is given but the gauge model is midline (use bar_surface)")
        if not 0.0 < self.gauge_fraction < 1.0:
            raise MeasurementModelError(f"gauge fraction must lie strictly between 0 and 1, got {self.gauge_fraction}")
        if self.sigma is not None and not (math.isfinite(self.sigma) and self.sigma > 0.0):
            raise MeasurementModelError(f"sigma must be positive, got {self.sigma}")

    # ---- the file header ------------------------------------------------------
    def header(self, geometry: Geometry, source: str | None = None) -> dict[str, str]:
        """Header entries (file units) for readings taken on ``geometry``."""
        out = {"gauge_model": self.gauge_model}
        if self.protocol is not None:
            out["protocol"] = json.dumps(self.protocol.to_mm(), separators=(",", ":"))
            if self.sigma is not None:
                out["sigma_mm"] = f"{self.sigma * 1e3:.12g}"
            if source:
                out["source"] = " ".join(source.split())
            return out
        if self.bar_radius is not None:
            out["bar_radius_mm"] = f"{self.bar_radius * 1e3:.12g}"
        out["gauge_fraction"] = f"{self.gauge_fraction:.12g}"
        out["stroke_max_mm"] = f"{self.strokes(geometry)[0] * 1e3:.12g}"
        out["stroke_min_mm"] = f"{self.strokes(geometry)[1] * 1e3:.12g}"
        if self.sigma is not None:
            out["sigma_mm"] = f"{self.sigma * 1e3:.12g}"
        if self.gauge_force != 0.0:
            out["gauge_force_n"] = f"{self.gauge_force:.12g}"
        if source:
            out["source"] = " ".join(source.split())
        return out

    def describe(self) -> str:
        """One line for the user, e.g. ``midline gauges at 0.5 of the leg``."""
        if self.protocol is not None:
            return f"a protocol of {len(self.protocol)} readings with {len(self.protocol.gauges)} midline gauges"
        if self.gauge_model == "bar_surface":
            text = f"gauge tips on the surface of bar 1 (radius {self.bar_radius * 1e3:g} mm) at its middle"
        else:
            text = f"gauges reading the leg's midline at {self.gauge_fraction:g} of the leg"
        if self.stroke_max is not None:
            text += f", Max/Min strokes {self.stroke_max * 1e3:+g}/{self.stroke_min * 1e3:+g} mm"
        if self.gauge_force != 0.0:
            text += f", gauge force {self.gauge_force:g} N"
        return text

    def to_json(self) -> dict:
        """The record in file units (mm), for JSON output."""
        return {
            "gauge_model": self.gauge_model,
            "bar_radius_mm": None if self.bar_radius is None else self.bar_radius * 1e3,
            "gauge_fraction": self.gauge_fraction,
            "stroke_max_mm": None if self.stroke_max is None else self.stroke_max * 1e3,
            "stroke_min_mm": None if self.stroke_min is None else self.stroke_min * 1e3,
            "sigma_mm": None if self.sigma is None else self.sigma * 1e3,
            "protocol": None if self.protocol is None else self.protocol.to_mm(),
            "gauge_force_n": self.gauge_force,
        }

    # ---- the model --------------------------------------------------------------
    def strokes(self, geometry: Geometry) -> tuple[float, float]:
        """(Max, Min) TCP strokes [m]: the recorded ones, else the geometry's limits."""
        return (
            geometry.rho_max if self.stroke_max is None else self.stroke_max,
            geometry.rho_min if self.stroke_min is None else self.stroke_min,
        )

    def check_geometry(self, geometry: Geometry) -> None:
        """Refuse a geometry whose postures are not those the readings were taken at.

        The twelve readings' Max/Min postures are the geometry's actuator limits
        (``paper_design``); readings recorded at other strokes cannot be fitted with it.
        """
        if self.protocol is not None:  # commanded TCPs, not the geometry's limits
            return
        smax, smin = self.strokes(geometry)
        if abs(smax - geometry.rho_max) > 1e-12 or abs(smin - geometry.rho_min) > 1e-12:
            raise MeasurementModelError(
                f"the readings were taken at Max/Min strokes {smax * 1e3:+g}/{smin * 1e3:+g} mm, but the geometry's "
                f"postures are at {geometry.rho_max * 1e3:+g}/{geometry.rho_min * 1e3:+g} mm (rho_max_mm/rho_min_mm): "
                "give the geometry the readings were taken with"
            )

    def design(self, geometry: Geometry) -> ExperimentDesign:
        """The experiment design of the readings: the protocol's, else the paper's twelve."""
        if self.protocol is not None:
            return self.protocol.design
        return paper_design(geometry, self.gauge_fraction)

    def names(self, geometry: Geometry) -> tuple[str, ...]:
        """The readings' names, in the order of :meth:`readings`."""
        return self.design(geometry).names

    def readings(self, geometry: Geometry, machine: Machine | None = None) -> np.ndarray:
        """The readings [m] this measurement gives on ``geometry`` (in :meth:`names` order).

        ``machine``: a machine to move to ``geometry`` (in place) and solve with, instead
        of building a model.
        """
        self.check_geometry(geometry)
        if machine is not None:
            machine.set_geometry(geometry)
        if self.gauge_model == "bar_surface":
            return bar_surface_readings(geometry, self.bar_radius, solver=None if machine is None else machine.solver)
        if machine is not None:
            return machine.readings(self.design(geometry)).readings
        return full_model_readings(geometry, design=self.design(geometry)).readings

    def jacobian(self, geometry: Geometry, names: tuple[str, ...] | str, machine: Machine | None = None) -> np.ndarray:
        """d(readings)/d(parameters) at ``geometry``, SI (12 x k).

        Midline gauges: exact (implicit function theorem through the closures). Bar
        surface: central differences of :meth:`readings` with a step of
        :data:`BAR_SURFACE_STEP`.
        """
        names = resolve_parameters(names)
        if self.gauge_model == "midline":
            if machine is None:
                return ReadingSensitivity(geometry).jacobian(names, self.design(geometry))
            return self._machine_jacobian(geometry, names, machine)
        columns = []
        for name in names:
            value = geometry.parameter(name)
            up = self.readings(geometry.with_parameter(name, value + BAR_SURFACE_STEP), machine)
            down = self.readings(geometry.with_parameter(name, value - BAR_SURFACE_STEP), machine)
            columns.append((up - down) / (2.0 * BAR_SURFACE_STEP))
        return np.column_stack(columns)

    def _machine_jacobian(self, geometry: Geometry, names: tuple[str, ...], machine: Machine) -> np.ndarray:
        """The midline readings' Jacobian at ``geometry`` on ``machine``, from the closures of its readings.

        A fit asks for the Jacobian where it has just asked for the readings: the machine
        keeps that geometry's closed postures (:meth:`Machine.readings`, dropped when the
        geometry changes), so the sensitivity starts from them instead of closing the
        loops again (the same solver from the same warm start: the same configurations).
        """
        machine.set_geometry(geometry)
        design = self.design(geometry)
        closed = machine.readings(design).configurations
        sensitivity = reading_sensitivity(machine)
        C = sensitivity.coefficients(names)
        midlines = {key: sensitivity.midline_jacobians(closed[key], C) for key in design.postures}
        return observations_jacobian_from_midlines(design, midlines)


def parse_header(lines: list[str], source: str = "readings") -> tuple[MeasurementModel | None, dict[str, str]]:
    """The measurement model of a file's ``# key: value`` lines (None if there are none).

    Comment lines that are not ``# key: value`` (free text) are ignored.

    Raises:
        MeasurementModelError: an unknown key, a key given twice, or a bad value.
    """
    entries: dict[str, str] = {}
    for line in lines:
        match = HEADER_LINE.match(line.strip())
        if not match:
            continue
        key, value = match.groups()
        if key not in HEADER_KEYS:
            raise MeasurementModelError(f"{source}: unknown header key {key!r}; known: {', '.join(HEADER_KEYS)}")
        if key in entries:
            raise MeasurementModelError(f"{source}: header key {key!r} given twice")
        entries[key] = value
    return model_from_header(entries, source), entries


def model_from_header(entries: Mapping[str, str], source: str = "readings") -> MeasurementModel | None:
    """A :class:`MeasurementModel` from header entries (file units); None if no field is given."""
    fields = {}
    for key, text in entries.items():
        field, parse, _ = HEADER_KEYS[key]
        try:
            value = parse(key, text)  # checked even when it is not a field (closure)
        except MeasurementModelError as exc:
            raise MeasurementModelError(f"{source}: {exc}") from None
        if field is not None:
            fields[field] = value
    if not fields:
        return None
    if ("stroke_max" in fields) != ("stroke_min" in fields):
        raise MeasurementModelError(f"{source}: give both stroke_max_mm and stroke_min_mm, or neither")
    try:
        return MeasurementModel(**fields)
    except MeasurementModelError as exc:
        raise MeasurementModelError(f"{source}: {exc}") from None


def resolve_measurement(
    recorded: MeasurementModel | None,
    gauge_model: str | None = None,
    bar_radius: float | None = None,
    gauge_fraction: float | None = None,
    source: str = "readings",
) -> MeasurementModel:
    """The measurement model to fit with: the file's, the flags', or the default.

    A flag that contradicts the file's header is an error (fitting readings with another
    gauge model than the one that made them biases every estimate silently).

    Args:
        recorded: The model from the readings file's header, or None.
        gauge_model, bar_radius, gauge_fraction: What the command line says (None: not
            given); ``bar_radius`` in m.

    Raises:
        MeasurementModelError: a flag contradicts the header, or the flags are inconsistent.
    """
    if gauge_model is None and bar_radius is not None:
        gauge_model = "bar_surface"
    if recorded is None:
        return MeasurementModel(
            gauge_model=gauge_model or "midline",
            bar_radius=bar_radius,
            gauge_fraction=0.5 if gauge_fraction is None else gauge_fraction,
        )
    if gauge_model is not None and gauge_model != recorded.gauge_model:
        raise MeasurementModelError(
            f"{source} was measured with {recorded.gauge_model} gauges (its header), but the command line says {gauge_model}: "
            "fitting readings with another gauge model than the one that made them is refused"
        )
    if recorded.protocol is not None and (gauge_fraction is not None or bar_radius is not None):
        raise MeasurementModelError(
            f"{source} follows a protocol (its header) that gives each reading's gauge fraction; drop --gauge-fraction / --bar-radius"
        )
    for what, flag, header, unit in (
        ("bar radius", bar_radius, recorded.bar_radius, 1e3),
        ("gauge fraction", gauge_fraction, recorded.gauge_fraction, 1.0),
    ):
        if flag is not None and (header is None or abs(flag - header) > 1e-12 * max(1.0, abs(header))):
            said = "none" if header is None else f"{header * unit:g}"
            raise MeasurementModelError(
                f"{source} was measured with {what} {said}{' mm' if unit != 1.0 else ''} (its header), "
                f"but the command line says {flag * unit:g}{' mm' if unit != 1.0 else ''}"
            )
    return recorded
