"""One parametric geometry of the Orthoglide, in SI units.

The prototype of the reference (section 2.1) is :data:`PROTOTYPE`. The six calibration
parameters of the paper (encoder offsets ``drho`` and leg-length deviations ``dL``) sit
beside error parameters that break the paper's assumptions (section 2.2): actuator axes
tilted or shifted, parallelograms with unequal bars or unequal short sides, and
platform-side revolute axes not parallel to the carriage-side ones.

Per-leg vectors are ordered (x, y, z) by leg. Two-component per-leg errors are given in
the leg's own frame, whose axes (a, b) are the world (y, z) for the X leg, (z, x) for
the Y leg and (x, y) for the Z leg (the cyclic permutation x -> y -> z).

Geometry files are YAML in mm and deg; see :func:`load_geometry` for the keys.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from ..errors import GeometryError
from ..files import read_user_text
from .stiffness import DEFAULT_STIFFNESS, StiffnessModel, stiffness_from_dict, stiffness_to_dict

LEGS = ("x", "y", "z")

#: Largest error angle accepted (rad): errors are meant to be small defects.
MAX_ERROR_ANGLE = math.radians(10.0)

Pair = tuple[float, float]
Triple = tuple[float, float, float]


@dataclasses.dataclass(frozen=True)
class Geometry:
    """Geometry of an Orthoglide (SI units: metres, radians).

    Attributes:
        L: Nominal parallelogram length (bar length) [m].
        d: Nominal parallelogram width (short side) [m].
        r: Distance from each leg's platform point C_i to the TCP [m].
        rho_min: Lower actuator limit, relative to the Zero posture [m].
        rho_max: Upper actuator limit, relative to the Zero posture [m].
        drho: Encoder offsets (x, y, z) [m]: true carriage position = reading + offset.
        dL: Leg-length deviations (x, y, z) [m]: L_i = L + dL_i.
        axis_tilt: Per leg, rotation of the actuator axis about the leg's a then b
            axis [rad].
        axis_offset: Per leg, offset of the actuator axis line along the leg's a and
            b axes [m].
        bar_length_diff: Per leg, length of bar 1 minus length of bar 2 [m]; their
            mean stays L_i.
        short_side_diff: Per leg, carriage-side short side minus platform-side short
            side [m]; their mean stays d.
        revolute_tilt: Per leg, rotation of the platform-side revolute axis about the
            leg's x (along the leg) then a axis [rad].
        stiffness: Material, bar sections and actuator stiffness of the elastostatic
            model (:mod:`orthoglide_pin.machine.stiffness`); not a geometric parameter.
    """

    L: float = 0.31025
    d: float = 0.080
    r: float = 0.031
    rho_min: float = -0.100
    rho_max: float = 0.060
    drho: Triple = (0.0, 0.0, 0.0)
    dL: Triple = (0.0, 0.0, 0.0)
    axis_tilt: tuple[Pair, Pair, Pair] = ((0.0, 0.0), (0.0, 0.0), (0.0, 0.0))
    axis_offset: tuple[Pair, Pair, Pair] = ((0.0, 0.0), (0.0, 0.0), (0.0, 0.0))
    bar_length_diff: Triple = (0.0, 0.0, 0.0)
    short_side_diff: Triple = (0.0, 0.0, 0.0)
    revolute_tilt: tuple[Pair, Pair, Pair] = ((0.0, 0.0), (0.0, 0.0), (0.0, 0.0))
    stiffness: StiffnessModel = DEFAULT_STIFFNESS

    def __post_init__(self) -> None:
        for name in ("L", "d", "r", "rho_min", "rho_max"):
            value = getattr(self, name)
            _check_finite(name, value)
            object.__setattr__(self, name, float(value))
        if self.L <= 0.0 or self.d <= 0.0:
            raise GeometryError(f"L and d must be positive, got L={self.L} m, d={self.d} m")
        if self.r < 0.0:
            raise GeometryError(f"r must be non-negative, got r={self.r} m")
        if not self.rho_min < 0.0 < self.rho_max:
            raise GeometryError(
                f"actuator limits must satisfy rho_min < 0 < rho_max, got rho_min={self.rho_min} m, rho_max={self.rho_max} m"
            )
        if self.rho_max >= self.L or -self.rho_min >= self.L:
            raise GeometryError("actuator limits must be smaller than L in magnitude")
        for name in ("drho", "dL", "bar_length_diff", "short_side_diff"):
            object.__setattr__(self, name, _triple(name, getattr(self, name)))
        for name in ("axis_tilt", "axis_offset", "revolute_tilt"):
            object.__setattr__(self, name, _pairs(name, getattr(self, name)))
        for i, leg in enumerate(LEGS):
            if self.leg_length(i) <= 0.0:
                raise GeometryError(f"leg length L_{leg} = L + dL_{leg} must be positive")
            if self.bar_lengths(i)[1] <= 0.0:
                raise GeometryError(f"bar_length_diff_{leg} leaves a bar of non-positive length")
            if min(self.short_sides(i)) <= 0.0:
                raise GeometryError(f"short_side_diff_{leg} leaves a short side of non-positive length")
        for name in ("axis_tilt", "revolute_tilt"):
            for i, pair in enumerate(getattr(self, name)):
                if max(abs(a) for a in pair) > MAX_ERROR_ANGLE:
                    limit = math.degrees(MAX_ERROR_ANGLE)
                    raise GeometryError(
                        f"{name} of leg {LEGS[i]} is [{', '.join(f'{math.degrees(a):.6g}' for a in pair)}] deg: "
                        f"exceeds the accepted +-{limit:g} deg (error angles are small defects)"
                    )

    # ---- derived quantities -------------------------------------------------
    def leg_length(self, leg: int) -> float:
        """Length L_i = L + dL_i of the equivalent PSS link of a leg [m]."""
        return self.L + self.dL[leg]

    def bar_lengths(self, leg: int) -> tuple[float, float]:
        """Lengths of bar 1 (the +b side) and bar 2 of a leg's parallelogram [m]."""
        half = 0.5 * self.bar_length_diff[leg]
        return self.leg_length(leg) + half, self.leg_length(leg) - half

    def short_sides(self, leg: int) -> tuple[float, float]:
        """Carriage-side and platform-side short sides of a leg's parallelogram [m]."""
        half = 0.5 * self.short_side_diff[leg]
        return self.d + half, self.d - half

    @property
    def is_nominal(self) -> bool:
        """True when every calibration and error parameter is zero."""
        return self == self.nominal()

    @property
    def satisfies_paper_assumptions(self) -> bool:
        """True when only the six parameters of the paper differ from nominal."""
        return self == self.nominal_with(drho=self.drho, dL=self.dL)

    def nominal(self) -> Geometry:
        """The nominal geometry: same L, d, r, limits and stiffness, every deviation zero."""
        return Geometry(L=self.L, d=self.d, r=self.r, rho_min=self.rho_min, rho_max=self.rho_max, stiffness=self.stiffness)

    def nominal_with(self, **changes: Any) -> Geometry:
        """The nominal geometry with some fields replaced (SI values)."""
        return dataclasses.replace(self.nominal(), **changes)

    def replace(self, **changes: Any) -> Geometry:
        """A copy with some fields replaced (SI values)."""
        return dataclasses.replace(self, **changes)

    # ---- flat parameter vector ----------------------------------------------
    def parameter(self, name: str) -> float:
        """Value of a named scalar parameter (SI), see :data:`PARAMETERS`."""
        field, leg, comp = _parameter_slot(name)
        value = getattr(self, field)[leg]
        return float(value if comp is None else value[comp])

    def with_parameter(self, name: str, value: float) -> Geometry:
        """A copy with one named scalar parameter set to ``value`` (SI)."""
        field, leg, comp = _parameter_slot(name)
        current = list(getattr(self, field))
        if comp is None:
            current[leg] = float(value)
        else:
            pair = list(current[leg])
            pair[comp] = float(value)
            current[leg] = tuple(pair)
        return dataclasses.replace(self, **{field: tuple(current)})

    def with_parameters(self, values: Mapping[str, float]) -> Geometry:
        """A copy with named scalar parameters set (SI): :meth:`with_parameter` for each, in
        order, with one new geometry (one validation) instead of one per parameter."""
        fields: dict[str, list] = {}
        for name, value in values.items():
            field, leg, comp = _parameter_slot(name)
            current = fields.setdefault(field, [v if comp is None else list(v) for v in getattr(self, field)])
            if comp is None:
                current[leg] = float(value)
            else:
                current[leg][comp] = float(value)
        return dataclasses.replace(self, **{f: tuple(v if isinstance(v, float) else tuple(v) for v in c) for f, c in fields.items()})


# Scalar parameter names: name -> (field, leg, component or None, unit at the boundary).
def _build_parameters() -> dict[str, tuple[str, int, int | None, str]]:
    table: dict[str, tuple[str, int, int | None, str]] = {}
    for field, prefix, unit in (("drho", "drho", "mm"), ("dL", "dL", "mm")):
        for i, leg in enumerate(LEGS):
            table[f"{prefix}_{leg}"] = (field, i, None, unit)
    for field, prefix, unit, comps in (
        ("axis_tilt", "axis_tilt", "deg", ("a", "b")),
        ("axis_offset", "axis_offset", "mm", ("a", "b")),
        ("revolute_tilt", "revolute_tilt", "deg", ("x", "a")),
    ):
        for i, leg in enumerate(LEGS):
            for c, comp in enumerate(comps):
                table[f"{prefix}_{leg}_{comp}"] = (field, i, c, unit)
    for field, prefix in (("bar_length_diff", "bar_diff"), ("short_side_diff", "short_side_diff")):
        for i, leg in enumerate(LEGS):
            table[f"{prefix}_{leg}"] = (field, i, None, "mm")
    return table


#: Every scalar geometric parameter: name -> (field, leg, component, boundary unit).
PARAMETERS = _build_parameters()
#: The six parameters of the paper, in the order of eq. (11).
SIX_PARAMETERS = ("drho_x", "drho_y", "drho_z", "dL_x", "dL_y", "dL_z")
#: Parameters beyond the paper's assumptions.
ERROR_PARAMETERS = tuple(name for name in PARAMETERS if name not in SIX_PARAMETERS)


def parameter_unit(name: str) -> str:
    """Boundary unit of a named parameter: ``"mm"`` or ``"deg"``."""
    return _parameter_slot_entry(name)[3]


def to_boundary(name: str, value_si: float) -> float:
    """Convert a parameter value from SI to its boundary unit (mm or deg)."""
    return value_si * 1e3 if parameter_unit(name) == "mm" else math.degrees(value_si)


def from_boundary(name: str, value: float) -> float:
    """Convert a parameter value from its boundary unit (mm or deg) to SI."""
    return value * 1e-3 if parameter_unit(name) == "mm" else math.radians(value)


def _parameter_slot_entry(name: str) -> tuple[str, int, int | None, str]:
    try:
        return PARAMETERS[name]
    except KeyError:
        raise GeometryError(f"unknown parameter {name!r}; known: {', '.join(PARAMETERS)}") from None


def _parameter_slot(name: str) -> tuple[str, int, int | None]:
    field, leg, comp, _ = _parameter_slot_entry(name)
    return field, leg, comp


# ---- YAML (mm, deg) --------------------------------------------------------
# key -> (field, kind, factor from file unit to SI)
_MM = 1e-3
_DEG = math.pi / 180.0
_YAML_KEYS: dict[str, tuple[str, str, float]] = {
    "L_mm": ("L", "scalar", _MM),
    "d_mm": ("d", "scalar", _MM),
    "r_mm": ("r", "scalar", _MM),
    "rho_min_mm": ("rho_min", "scalar", _MM),
    "rho_max_mm": ("rho_max", "scalar", _MM),
    "drho_mm": ("drho", "triple", _MM),
    "dL_mm": ("dL", "triple", _MM),
    "axis_tilt_deg": ("axis_tilt", "pairs", _DEG),
    "axis_offset_mm": ("axis_offset", "pairs", _MM),
    "bar_length_diff_mm": ("bar_length_diff", "triple", _MM),
    "short_side_diff_mm": ("short_side_diff", "triple", _MM),
    "revolute_tilt_deg": ("revolute_tilt", "pairs", _DEG),
}


def geometry_from_dict(data: Mapping[str, Any], source: str = "geometry") -> Geometry:
    """Build a geometry from a mapping in file units (mm, deg); missing keys are nominal.

    Raises:
        GeometryError: unknown keys, wrong shapes, non-numeric or non-finite values.
    """
    if not isinstance(data, Mapping):
        raise GeometryError(f"{source}: expected a mapping of keys to values, got {type(data).__name__}")
    unknown = sorted(set(data) - set(_YAML_KEYS) - {"stiffness"})
    if unknown:
        raise GeometryError(f"{source}: unknown key(s) {', '.join(map(str, unknown))}; known: {', '.join(_YAML_KEYS)}, stiffness")
    fields: dict[str, Any] = {}
    if "stiffness" in data:
        fields["stiffness"] = stiffness_from_dict(data["stiffness"], source)
    for key, value in data.items():
        if key == "stiffness":
            continue
        field, kind, factor = _YAML_KEYS[key]
        try:
            if kind == "scalar":
                fields[field] = _number(value) * factor
            elif kind == "triple":
                fields[field] = tuple(_number(v) * factor for v in _sequence(value, 3))
            else:
                fields[field] = tuple(tuple(_number(v) * factor for v in _sequence(p, 2)) for p in _sequence(value, 3))
        except (TypeError, ValueError) as exc:
            raise GeometryError(f"{source}: bad value for {key}: {exc}") from None
    try:
        return Geometry(**fields)
    except GeometryError as exc:
        raise GeometryError(f"{source}: {exc}") from None


def geometry_to_dict(geometry: Geometry) -> dict[str, Any]:
    """The geometry as a mapping in file units (mm, deg), every key present."""
    out: dict[str, Any] = {}
    for key, (field, kind, factor) in _YAML_KEYS.items():
        value = getattr(geometry, field)
        if kind == "scalar":
            out[key] = _clean(value / factor)
        elif kind == "triple":
            out[key] = [_clean(v / factor) for v in value]
        else:
            out[key] = [[_clean(v / factor) for v in pair] for pair in value]
    out["stiffness"] = stiffness_to_dict(geometry.stiffness)
    return out


def load_geometry(path: str | Path) -> Geometry:
    """Read a geometry YAML file (mm, deg).

    Keys (all optional, nominal prototype values by default): ``L_mm``, ``d_mm``,
    ``r_mm``, ``rho_min_mm``, ``rho_max_mm``, ``drho_mm: [x, y, z]``,
    ``dL_mm: [x, y, z]``, ``axis_tilt_deg: [[a, b] x3]``, ``axis_offset_mm: [[a, b] x3]``,
    ``bar_length_diff_mm: [x, y, z]``, ``short_side_diff_mm: [x, y, z]``,
    ``revolute_tilt_deg: [[x, a] x3]``, and a ``stiffness`` section
    (:func:`orthoglide_pin.machine.stiffness.stiffness_from_dict`). Unknown keys are an error.
    """
    from ..strict_yaml import YAMLError, strict_load, yaml_problem  # PyYAML only where a file is read

    path = Path(path)
    text = read_user_text(path, GeometryError, "geometry file ")
    try:
        data = strict_load(text)
    except YAMLError as exc:
        raise GeometryError(f"{path}: {yaml_problem(exc)}") from None
    except RecursionError:
        raise GeometryError(f"{path}: not valid YAML (nested too deeply)") from None
    return geometry_from_dict({} if data is None else data, source=str(path))


def dump_geometry(geometry: Geometry) -> str:
    """The geometry as YAML text (mm, deg)."""
    import yaml

    return yaml.safe_dump(geometry_to_dict(geometry), sort_keys=False, default_flow_style=None)


def _clean(value: float) -> float:
    # Round-trip through file units without printing 1e-17 noise.
    return float(round(value, 12))


def _number(value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise TypeError(f"{value!r} is not a number")
    try:
        number = float(value)
    except OverflowError:  # an integer beyond the float range
        raise ValueError(f"{str(value)[:12]}... ({len(str(value))} digits) is not finite") from None
    if not math.isfinite(number):
        raise ValueError(f"{value!r} is not finite")
    return number


def _sequence(value: Any, n: int) -> list[Any]:
    if not isinstance(value, (list, tuple)) or len(value) != n:
        raise ValueError(f"expected a list of {n} items, got {value!r}")
    return list(value)


def _check_finite(name: str, value: Any) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise GeometryError(f"{name} must be a finite number, got {value!r}")


def _triple(name: str, value: Any) -> Triple:
    try:
        items = _sequence(value, 3)
    except ValueError as exc:
        raise GeometryError(f"{name}: {exc}") from None
    for v in items:
        _check_finite(name, v)
    return tuple(float(v) for v in items)  # type: ignore[return-value]


def _pairs(name: str, value: Any) -> tuple[Pair, Pair, Pair]:
    try:
        items = [_sequence(p, 2) for p in _sequence(value, 3)]
    except ValueError as exc:
        raise GeometryError(f"{name}: {exc}") from None
    for pair in items:
        for v in pair:
            _check_finite(name, v)
    return tuple((float(a), float(b)) for a, b in items)  # type: ignore[return-value]


#: The prototype of the reference, section 2.1.
PROTOTYPE = Geometry()
