"""The stiffness model's values as named scalar parameters (SI), like the geometric ones.

:data:`STIFFNESS_PARAMETERS` names every number of a
:class:`~orthoglide_pin.machine.stiffness.StiffnessModel` that the elastostatic model
uses: the material (Young's and shear modulus, density), the bars' cross-section sizes
and the actuators' axial stiffness. Each name carries its SI unit. A
:class:`~orthoglide_pin.machine.machine.Machine` takes them beside the geometric
parameters (``set_parameters``, ``set_stiffness``) and writes the new springs and
masses into its elastostatic model in place.

The section sizes that apply depend on the section kind: ``bar_outer_diameter_m`` for
round bars and tubes, ``bar_wall_thickness_m`` for tubes, ``bar_width_m`` and
``bar_height_m`` for rectangles. Asking for another kind's size is an error (the kind
itself is chosen in the geometry file).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping

from ..errors import GeometryError
from .sections import CircularSection, Material, RectangularSection
from .stiffness import StiffnessModel

#: Stiffness parameter name -> what it is (SI unit in the name).
STIFFNESS_PARAMETERS: dict[str, str] = {
    "young_modulus_Pa": "Young's modulus of the bars' material",
    "shear_modulus_Pa": "shear modulus of the bars' material",
    "density_kg_per_m3": "density of the material (masses of bars, carriages, short sides, platform)",
    "actuator_stiffness_N_per_m": "axial stiffness of each actuator",
    "bar_outer_diameter_m": "outer diameter of the bars (round bar or tube)",
    "bar_wall_thickness_m": "wall thickness of the bars (tube)",
    "bar_width_m": "width of the bars, along the revolute axes (rectangle)",
    "bar_height_m": "height of the bars, in the parallelogram's plane (rectangle)",
}

_MATERIAL = {"young_modulus_Pa": "young_modulus_Pa", "shear_modulus_Pa": "shear_modulus_Pa", "density_kg_per_m3": "density_kg_per_m3"}
_SECTION = {
    "bar_outer_diameter_m": (CircularSection, "outer_diameter_m"),
    "bar_wall_thickness_m": (CircularSection, "wall_thickness_m"),
    "bar_width_m": (RectangularSection, "width_m"),
    "bar_height_m": (RectangularSection, "height_m"),
}


def is_stiffness_parameter(name: str) -> bool:
    """True for a name of :data:`STIFFNESS_PARAMETERS`."""
    return name in STIFFNESS_PARAMETERS


def stiffness_parameter(model: StiffnessModel, name: str) -> float:
    """Value of a named stiffness parameter (SI).

    Raises:
        GeometryError: an unknown name, or a section size the bars' section kind lacks.
    """
    _check_name(name)
    if name in _MATERIAL:
        return float(getattr(model.material, _MATERIAL[name]))
    if name == "actuator_stiffness_N_per_m":
        return model.actuator_stiffness_N_per_m
    field = _section_field(model, name)
    return float(getattr(model.bar_section, field))


def with_stiffness_parameters(model: StiffnessModel, values: Mapping[str, float]) -> StiffnessModel:
    """A copy of ``model`` with named stiffness parameters set (SI values).

    Raises:
        GeometryError: an unknown name, a section size the bars' section kind lacks,
            or values that are not positive finite numbers or make an invalid material
            or section (e.g. a Poisson ratio outside (-1, 0.5), a wall thicker than the
            radius).
    """
    material = {field: getattr(model.material, field) for field in _MATERIAL.values()}
    section = {}
    actuator = model.actuator_stiffness_N_per_m
    for name, value in values.items():
        _check_name(name)
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0.0:
            raise GeometryError(f"stiffness parameter {name} must be a positive finite number, got {value!r}")
        if name in _MATERIAL:
            material[_MATERIAL[name]] = float(value)
        elif name == "actuator_stiffness_N_per_m":
            actuator = float(value)
        else:
            section[_section_field(model, name)] = float(value)
    return dataclasses.replace(
        model,
        material=Material(**material),
        bar_section=dataclasses.replace(model.bar_section, **section) if section else model.bar_section,
        actuator_stiffness_N_per_m=actuator,
    )


def _check_name(name: str) -> None:
    if name not in STIFFNESS_PARAMETERS:
        raise GeometryError(f"unknown stiffness parameter {name!r}; known: {', '.join(STIFFNESS_PARAMETERS)}")


def _section_field(model: StiffnessModel, name: str) -> str:
    kind, field = _SECTION[name]
    section = model.bar_section
    if not isinstance(section, kind) or getattr(section, field) is None:
        raise GeometryError(f"{name} does not apply to the bars' section ({_describe(section)})")
    return field


def _describe(section) -> str:
    if isinstance(section, RectangularSection):
        return "a rectangle: bar_width_m, bar_height_m"
    if section.wall_thickness_m is None:
        return "a solid round bar: bar_outer_diameter_m"
    return "a tube: bar_outer_diameter_m, bar_wall_thickness_m"


__all__ = ["STIFFNESS_PARAMETERS", "is_stiffness_parameter", "stiffness_parameter", "with_stiffness_parameters"]
