"""Cross-sections and materials: areas, second moments, masses and inertias of bars and boxes.

One place for the solid-mechanics numbers that both the stiffness model (beam springs of
:mod:`orthoglide_pin.machine.beams`) and the physical URDF (masses, inertia tensors) need.
SI units throughout (m, Pa, kg).

Section axes: the beam axis is the local x axis; ``y`` and ``z`` are the section's
principal axes. ``second_moment_y_m4`` is :math:`I_y = \\int z^2 \\, dA` (bending about y,
deflection along z), ``second_moment_z_m4`` is :math:`I_z = \\int y^2 \\, dA`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from ..errors import GeometryError


def _positive(name: str, value: float, unit: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0.0:
        raise GeometryError(f"{name} must be a positive finite number of {unit}, got {value!r}")
    return float(value)


@dataclass(frozen=True)
class Material:
    """An isotropic linear-elastic material.

    Attributes:
        young_modulus_Pa: Young's modulus E [Pa].
        shear_modulus_Pa: Shear modulus G [Pa].
        density_kg_per_m3: Density [kg/m^3].
    """

    young_modulus_Pa: float
    shear_modulus_Pa: float
    density_kg_per_m3: float

    def __post_init__(self) -> None:
        _positive("young_modulus", self.young_modulus_Pa, "Pa")
        _positive("shear_modulus", self.shear_modulus_Pa, "Pa")
        _positive("density", self.density_kg_per_m3, "kg/m^3")
        nu = self.poisson_ratio
        if not -1.0 < nu < 0.5:
            raise GeometryError(
                f"E = {self.young_modulus_Pa:g} Pa and G = {self.shear_modulus_Pa:g} Pa give a Poisson ratio "
                f"E/(2G) - 1 = {nu:.3g}, outside (-1, 0.5): not an isotropic material"
            )

    @property
    def poisson_ratio(self) -> float:
        """Poisson's ratio of an isotropic material, :math:`\\nu = E / (2G) - 1`."""
        return self.young_modulus_Pa / (2.0 * self.shear_modulus_Pa) - 1.0


class Section(Protocol):
    """What a beam cross-section provides (SI)."""

    @property
    def area_m2(self) -> float: ...  # noqa: D102

    @property
    def second_moment_y_m4(self) -> float: ...  # noqa: D102

    @property
    def second_moment_z_m4(self) -> float: ...  # noqa: D102

    @property
    def torsion_constant_m4(self) -> float: ...  # noqa: D102

    def shear_coefficient(self, poisson_ratio: float) -> float: ...  # noqa: D102


@dataclass(frozen=True)
class CircularSection:
    """A solid round bar (``wall_thickness_m`` None) or a round tube.

    Attributes:
        outer_diameter_m: Outer diameter [m].
        wall_thickness_m: Wall thickness of a tube [m]; None for a solid bar.
    """

    outer_diameter_m: float
    wall_thickness_m: float | None = None

    def __post_init__(self) -> None:
        _positive("outer_diameter", self.outer_diameter_m, "m")
        if self.wall_thickness_m is not None:
            _positive("wall_thickness", self.wall_thickness_m, "m")
            if 2.0 * self.wall_thickness_m > self.outer_diameter_m:
                raise GeometryError(
                    f"a tube's wall thickness ({self.wall_thickness_m * 1e3:g} mm) exceeds its outer radius "
                    f"({0.5 * self.outer_diameter_m * 1e3:g} mm)"
                )

    @property
    def outer_radius_m(self) -> float:
        """Outer radius [m]."""
        return 0.5 * self.outer_diameter_m

    @property
    def inner_radius_m(self) -> float:
        """Inner radius [m] (0 for a solid bar)."""
        return 0.0 if self.wall_thickness_m is None else self.outer_radius_m - self.wall_thickness_m

    @property
    def area_m2(self) -> float:
        """Area :math:`\\pi (r_o^2 - r_i^2)` [m^2]."""
        return math.pi * (self.outer_radius_m**2 - self.inner_radius_m**2)

    @property
    def second_moment_y_m4(self) -> float:
        """:math:`I_y = \\pi (r_o^4 - r_i^4) / 4` [m^4]."""
        return 0.25 * math.pi * (self.outer_radius_m**4 - self.inner_radius_m**4)

    @property
    def second_moment_z_m4(self) -> float:
        """:math:`I_z = I_y` [m^4] (round section)."""
        return self.second_moment_y_m4

    @property
    def torsion_constant_m4(self) -> float:
        """Saint-Venant torsion constant, the polar moment :math:`\\pi (r_o^4 - r_i^4) / 2` [m^4] (exact)."""
        return 2.0 * self.second_moment_y_m4

    def shear_coefficient(self, poisson_ratio: float) -> float:
        """Timoshenko shear coefficient (Cowper 1966, hollow circle with :math:`m = r_i / r_o`).

        .. math::

            \\kappa = \\frac{6 (1 + \\nu) (1 + m^2)^2}{(7 + 6\\nu)(1 + m^2)^2 + (20 + 12\\nu) m^2}

        (solid bar, ``m = 0``: :math:`6(1+\\nu)/(7+6\\nu)`).
        """
        nu = poisson_ratio
        m2 = (self.inner_radius_m / self.outer_radius_m) ** 2
        a = (1.0 + m2) ** 2
        return 6.0 * (1.0 + nu) * a / ((7.0 + 6.0 * nu) * a + (20.0 + 12.0 * nu) * m2)


@dataclass(frozen=True)
class RectangularSection:
    """A solid rectangular section.

    Attributes:
        width_m: Side along the section's y axis [m].
        height_m: Side along the section's z axis [m].
    """

    width_m: float
    height_m: float

    def __post_init__(self) -> None:
        _positive("width", self.width_m, "m")
        _positive("height", self.height_m, "m")

    @property
    def area_m2(self) -> float:
        """Area :math:`b h` [m^2]."""
        return self.width_m * self.height_m

    @property
    def second_moment_y_m4(self) -> float:
        """:math:`I_y = b h^3 / 12` [m^4]."""
        return self.width_m * self.height_m**3 / 12.0

    @property
    def second_moment_z_m4(self) -> float:
        """:math:`I_z = h b^3 / 12` [m^4]."""
        return self.height_m * self.width_m**3 / 12.0

    @property
    def torsion_constant_m4(self) -> float:
        """Saint-Venant torsion constant, Roark's approximation (error below 4 %, a >= b the sides).

        .. math::

            J \\approx a b^3 \\left[\\frac{1}{3} - 0.21 \\frac{b}{a}\\left(1 - \\frac{b^4}{12 a^4}\\right)\\right]
        """
        a, b = max(self.width_m, self.height_m), min(self.width_m, self.height_m)
        return a * b**3 * (1.0 / 3.0 - 0.21 * (b / a) * (1.0 - b**4 / (12.0 * a**4)))

    def shear_coefficient(self, poisson_ratio: float) -> float:
        """Timoshenko shear coefficient of a rectangle (Cowper 1966): :math:`10(1+\\nu)/(12+11\\nu)`."""
        nu = poisson_ratio
        return 10.0 * (1.0 + nu) / (12.0 + 11.0 * nu)


@dataclass(frozen=True)
class RigidBodyInertia:
    """Mass properties of a body about its centroid, in the body's axes.

    Attributes:
        mass_kg: Mass [kg].
        inertia_kg_m2: 3x3 inertia tensor about the centroid [kg m^2] (read-only).
    """

    mass_kg: float
    inertia_kg_m2: np.ndarray


def prismatic_bar_inertia(section: Section, length_m: float, density_kg_per_m3: float) -> RigidBodyInertia:
    """Mass and centroidal inertia of a straight bar of constant section along its x axis.

    .. math::

        m = \\rho A L, \\quad I_{xx} = \\rho L (I_y + I_z), \\quad
        I_{yy} = \\frac{m L^2}{12} + \\rho L I_y, \\quad I_{zz} = \\frac{m L^2}{12} + \\rho L I_z

    (for a solid cylinder of radius r this is :math:`m r^2/2` and :math:`m(3r^2 + L^2)/12`).

    Args:
        section: The cross-section (its y, z axes are the bar's).
        length_m: Bar length [m].
        density_kg_per_m3: Density [kg/m^3].
    """
    _positive("length", length_m, "m")
    _positive("density", density_kg_per_m3, "kg/m^3")
    rho, length = density_kg_per_m3, length_m
    mass = rho * section.area_m2 * length
    iy, iz = section.second_moment_y_m4, section.second_moment_z_m4
    axial = mass * length**2 / 12.0
    tensor = np.diag([rho * length * (iy + iz), axial + rho * length * iy, axial + rho * length * iz])
    tensor.setflags(write=False)
    return RigidBodyInertia(mass, tensor)


def box_inertia(size_m: tuple[float, float, float], density_kg_per_m3: float) -> RigidBodyInertia:
    """Mass and centroidal inertia of a solid box of sides (x, y, z) [m]: :math:`m (b^2 + c^2) / 12`, ..."""
    a, b, c = (_positive("box side", s, "m") for s in size_m)
    return prismatic_bar_inertia(RectangularSection(b, c), a, density_kg_per_m3)
