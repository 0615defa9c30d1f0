"""The stiffness model of an Orthoglide: material, bar sections, actuator stiffness.

It is the ``stiffness`` section of a geometry YAML file (see :func:`stiffness_from_dict`
for its keys and units) and the ``stiffness`` field of
:class:`~orthoglide_pin.machine.geometry.Geometry`. The defaults describe a plausible
prototype; ``docs/elastostatics.md`` gives the source or assumption behind each value.

Flexible members: the six parallelogram bars (two per leg) are beams of the
given cross-section; each actuator (ball screw, nut, bearings, rail) is an axial spring.
The short sides are rigid (the default: their compliance is much smaller than the bars'
in the prototype, see the note) or beams of a given cross-section of the same material;
the carriages and the platform are rigid.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any

from ..errors import GeometryError
from .sections import CircularSection, Material, RectangularSection

BarSection = CircularSection | RectangularSection

#: Aluminium alloy 6061-T6, handbook values (ASM): E = 68.9 GPa, G = 26 GPa, 2700 kg/m^3.
DEFAULT_MATERIAL = Material(68.9e9, 26.0e9, 2700.0)
#: Parallelogram bars: round aluminium tubes, 16 mm outer diameter, 2 mm wall (assumption).
DEFAULT_BAR_SECTION = CircularSection(0.016, 0.002)
#: Axial stiffness of one actuator (screw + nut + bearings), 50 N/um (assumption).
DEFAULT_ACTUATOR_STIFFNESS = 50e6

RIGID = "rigid"


@dataclasses.dataclass(frozen=True)
class StiffnessModel:
    """Stiffness of the flexible members (SI).

    Attributes:
        material: Material of the bars.
        bar_section: Cross-section of every parallelogram bar (its y axis along the
            revolute axes of the parallelogram, z in the parallelogram's plane).
        actuator_stiffness_N_per_m: Axial stiffness of each actuator [N/m].
        short_sides: ``"rigid"``, or the cross-section of the short sides as beams of
            the same material (its y axis along the parallelogram's revolute axes, z
            in the parallelogram's plane, along the bars).
        carriages: ``"rigid"``.
        platform: ``"rigid"``.
    """

    material: Material = DEFAULT_MATERIAL
    bar_section: BarSection = DEFAULT_BAR_SECTION
    actuator_stiffness_N_per_m: float = DEFAULT_ACTUATOR_STIFFNESS
    short_sides: str | BarSection = RIGID
    carriages: str = RIGID
    platform: str = RIGID

    def __post_init__(self) -> None:
        k = self.actuator_stiffness_N_per_m
        if isinstance(k, bool) or not isinstance(k, (int, float)) or not math.isfinite(k) or k <= 0.0:
            raise GeometryError(f"actuator stiffness must be a positive finite number of N/m, got {k!r}")
        object.__setattr__(self, "actuator_stiffness_N_per_m", float(k))
        if not isinstance(self.short_sides, (CircularSection, RectangularSection)) and self.short_sides != RIGID:
            raise GeometryError(f"stiffness: short_sides must be 'rigid' or a section (the short sides as beams), got {self.short_sides!r}")
        for name in ("carriages", "platform"):
            if getattr(self, name) != RIGID:
                raise GeometryError(f"stiffness: {name} must be 'rigid' (the only model implemented), got {getattr(self, name)!r}")

    @property
    def short_side_section(self) -> BarSection | None:
        """Cross-section of the short sides as beams, or None when they are rigid."""
        return None if self.short_sides == RIGID else self.short_sides  # type: ignore[return-value]

    def scaled(self, factor: float) -> StiffnessModel:
        """Every stiffness multiplied by ``factor`` (E, G and the actuators; density kept)."""
        if not math.isfinite(factor) or factor <= 0.0:
            raise GeometryError(f"stiffness scale factor must be positive and finite, got {factor!r}")
        m = self.material
        material = Material(m.young_modulus_Pa * factor, m.shear_modulus_Pa * factor, m.density_kg_per_m3)
        return dataclasses.replace(self, material=material, actuator_stiffness_N_per_m=self.actuator_stiffness_N_per_m * factor)


DEFAULT_STIFFNESS = StiffnessModel()

# ---- YAML (file units) -----------------------------------------------------------
_MATERIAL_KEYS = {"young_modulus_GPa": 1e9, "shear_modulus_GPa": 1e9, "density_kg_per_m3": 1.0}
_SECTION_KEYS = {
    "solid": ("outer_diameter_mm",),
    "tube": ("outer_diameter_mm", "wall_thickness_mm"),
    "rectangle": ("width_mm", "height_mm"),
}
_TOP_KEYS = ("material", "bars", "actuator_stiffness_N_per_um", "short_sides", "carriages", "platform")


def stiffness_from_dict(data: Any, source: str = "stiffness") -> StiffnessModel:
    """Build a stiffness model from the ``stiffness`` section of a geometry file.

    Keys (all optional; missing ones keep the defaults)::

        stiffness:
          material: {young_modulus_GPa: 68.9, shear_modulus_GPa: 26, density_kg_per_m3: 2700}
          bars: {section: tube, outer_diameter_mm: 16, wall_thickness_mm: 2}
                # or {section: solid, outer_diameter_mm: 12}
                # or {section: rectangle, width_mm: 10, height_mm: 20}
          actuator_stiffness_N_per_um: 50
          short_sides: rigid
                # or a section, the short sides then being beams of the material:
                # {section: rectangle, width_mm: 12, height_mm: 12} (or tube, solid)
          carriages: rigid
          platform: rigid

    Raises:
        GeometryError: unknown keys, missing section dimensions, non-numeric,
            non-finite, zero or negative values.
    """
    where = f"{source}: stiffness"
    table = _mapping(data, where)
    _no_unknown(table, _TOP_KEYS, where)
    changes: dict[str, Any] = {}
    try:
        if "material" in table:
            changes["material"] = _material(_mapping(table["material"], f"{where}.material"), f"{where}.material")
        if "bars" in table:
            changes["bar_section"] = _section(_mapping(table["bars"], f"{where}.bars"), f"{where}.bars")
        if "actuator_stiffness_N_per_um" in table:
            key = "actuator_stiffness_N_per_um"
            changes["actuator_stiffness_N_per_m"] = _positive(table[key], f"{where}.{key}") * 1e6
        if isinstance(table.get("short_sides"), Mapping):
            changes["short_sides"] = _section(table["short_sides"], f"{where}.short_sides")
        for name in ("short_sides", "carriages", "platform"):
            if name in table and name not in changes:
                changes[name] = table[name]
        return StiffnessModel(**changes)
    except GeometryError as exc:
        message = str(exc)
        raise GeometryError(message if message.startswith(source) else f"{where}: {message.removeprefix('stiffness: ')}") from None


def stiffness_to_dict(model: StiffnessModel) -> dict[str, Any]:
    """The stiffness model as the ``stiffness`` section of a geometry file (file units)."""
    m = model.material
    out: dict[str, Any] = {
        "material": {
            "young_modulus_GPa": _clean(m.young_modulus_Pa / 1e9),
            "shear_modulus_GPa": _clean(m.shear_modulus_Pa / 1e9),
            "density_kg_per_m3": _clean(m.density_kg_per_m3),
        }
    }
    out["bars"] = _section_to_dict(model.bar_section)
    out["actuator_stiffness_N_per_um"] = _clean(model.actuator_stiffness_N_per_m / 1e6)
    short = model.short_side_section
    out.update(short_sides=RIGID if short is None else _section_to_dict(short), carriages=model.carriages, platform=model.platform)
    return out


def _section_to_dict(s: BarSection) -> dict[str, Any]:
    if isinstance(s, CircularSection):
        kind = "solid" if s.wall_thickness_m is None else "tube"
        out: dict[str, Any] = {"section": kind, "outer_diameter_mm": _clean(s.outer_diameter_m * 1e3)}
        if s.wall_thickness_m is not None:
            out["wall_thickness_mm"] = _clean(s.wall_thickness_m * 1e3)
        return out
    return {"section": "rectangle", "width_mm": _clean(s.width_m * 1e3), "height_mm": _clean(s.height_m * 1e3)}


def _material(table: Mapping[str, Any], where: str) -> Material:
    _no_unknown(table, tuple(_MATERIAL_KEYS), where)
    d = DEFAULT_MATERIAL
    values = {"young_modulus_GPa": d.young_modulus_Pa, "shear_modulus_GPa": d.shear_modulus_Pa, "density_kg_per_m3": d.density_kg_per_m3}
    for key, factor in _MATERIAL_KEYS.items():
        if key in table:
            values[key] = _positive(table[key], f"{where}.{key}") * factor
    return Material(values["young_modulus_GPa"], values["shear_modulus_GPa"], values["density_kg_per_m3"])


def _section(table: Mapping[str, Any], where: str) -> BarSection:
    kind = table.get("section")
    if kind not in _SECTION_KEYS:
        raise GeometryError(f"{where}.section must be one of {', '.join(_SECTION_KEYS)}, got {kind!r}")
    needed = _SECTION_KEYS[kind]
    _no_unknown(table, ("section", *needed), where)
    missing = [k for k in needed if k not in table]
    if missing:
        raise GeometryError(f"{where}: a {kind} section needs {', '.join(missing)}")
    v = {k: _positive(table[k], f"{where}.{k}") * 1e-3 for k in needed}
    if kind == "solid":
        return CircularSection(v["outer_diameter_mm"])
    if kind == "tube":
        return CircularSection(v["outer_diameter_mm"], v["wall_thickness_mm"])
    return RectangularSection(v["width_mm"], v["height_mm"])


def _mapping(value: Any, where: str) -> Mapping[str, Any]:
    if not isinstance(value, Mapping):
        raise GeometryError(f"{where} must be a mapping of keys to values, got {type(value).__name__}")
    return value


def _no_unknown(table: Mapping[str, Any], known: tuple[str, ...], where: str) -> None:
    unknown = sorted(map(str, set(table) - set(known)))
    if unknown:
        raise GeometryError(f"{where}: unknown key(s) {', '.join(unknown)}; known: {', '.join(known)}")


def _positive(value: Any, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise GeometryError(f"{where}: {value!r} is not a number")
    if not math.isfinite(value) or value <= 0.0:
        raise GeometryError(f"{where} must be positive and finite, got {value!r}")
    return float(value)


def _clean(value: float) -> float:
    return float(round(value, 12))
