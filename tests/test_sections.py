"""Cross-section and inertia formulas against textbook closed forms and numerical integration."""

import math

import numpy as np
import pytest

from orthoglide_pin.errors import GeometryError
from orthoglide_pin.machine.sections import (
    CircularSection,
    Material,
    RectangularSection,
    box_inertia,
    prismatic_bar_inertia,
)


def _grid_moments(inside, half_extent: float, n: int = 1201) -> tuple[float, float, float]:
    """Area, int z^2 dA and int y^2 dA of a region by midpoint quadrature on a square grid."""
    h = 2.0 * half_extent / n
    c = -half_extent + h * (np.arange(n) + 0.5)
    y, z = np.meshgrid(c, c, indexing="ij")
    mask = inside(y, z)
    da = h * h
    return mask.sum() * da, (z**2 * mask).sum() * da, (y**2 * mask).sum() * da


def test_tube_moments_match_quadrature():
    tube = CircularSection(0.016, 0.002)
    area, iy, iz = _grid_moments(lambda y, z: (y**2 + z**2 <= 0.008**2) & (y**2 + z**2 >= 0.006**2), 0.008)
    assert tube.area_m2 == pytest.approx(area, rel=2e-3)
    assert tube.second_moment_y_m4 == pytest.approx(iy, rel=2e-3)
    assert tube.second_moment_z_m4 == pytest.approx(iz, rel=2e-3)


def test_rectangle_moments_match_quadrature_and_torsion_table():
    rect = RectangularSection(0.02, 0.01)  # 20 mm along y, 10 mm along z
    # Grid of 1200 cells on 20 mm: the sides fall on cell edges.
    area, iy, iz = _grid_moments(lambda y, z: (abs(y) < 0.01) & (abs(z) < 0.005), 0.01, n=1200)
    assert rect.area_m2 == pytest.approx(area, rel=2e-3)
    assert rect.second_moment_y_m4 == pytest.approx(iy, rel=2e-3)  # b h^3 / 12: bending about y
    assert rect.second_moment_z_m4 == pytest.approx(iz, rel=2e-3)
    # Timoshenko & Goodier's exact series, a/b = 2: J = 0.229 a b^3 (a = 20 mm, b = 10 mm).
    assert rect.torsion_constant_m4 == pytest.approx(0.229 * 0.02 * 0.01**3, rel=5e-3)


def test_solid_bar_torsion_is_polar_moment_and_cowper_limits():
    bar = CircularSection(0.012)
    assert bar.torsion_constant_m4 == pytest.approx(math.pi * 0.012**4 / 32, rel=1e-14)
    assert bar.shear_coefficient(0.3) == pytest.approx(6 * 1.3 / (7 + 1.8), rel=1e-14)
    thin = CircularSection(0.1, 1e-6)
    # Thin-walled tube limit of Cowper's formula: 2 (1 + nu) / (4 + 3 nu).
    assert thin.shear_coefficient(0.3) == pytest.approx(2 * 1.3 / (4 + 0.9), rel=1e-4)
    assert RectangularSection(0.01, 0.02).shear_coefficient(0.3) == pytest.approx(13 / 15.3, rel=1e-14)


def test_bar_and_box_inertia_textbook_forms():
    r, length, rho = 0.006, 0.3, 7850.0
    solid = prismatic_bar_inertia(CircularSection(2 * r), length, rho)
    m = rho * math.pi * r**2 * length
    assert solid.mass_kg == pytest.approx(m, rel=1e-14)
    np.testing.assert_allclose(
        np.diag(solid.inertia_kg_m2), [m * r**2 / 2, m * (3 * r**2 + length**2) / 12, m * (3 * r**2 + length**2) / 12], rtol=1e-13
    )
    ro, ri = 0.008, 0.006
    tube = prismatic_bar_inertia(CircularSection(2 * ro, ro - ri), length, rho)
    mt = rho * math.pi * (ro**2 - ri**2) * length
    np.testing.assert_allclose(
        np.diag(tube.inertia_kg_m2),
        [mt * (ro**2 + ri**2) / 2, mt * (3 * (ro**2 + ri**2) + length**2) / 12, mt * (3 * (ro**2 + ri**2) + length**2) / 12],
        rtol=1e-13,
    )
    a, b, c = 0.05, 0.03, 0.02
    box = box_inertia((a, b, c), 2700.0)
    mb = 2700.0 * a * b * c
    np.testing.assert_allclose(
        np.diag(box.inertia_kg_m2), [mb * (b**2 + c**2) / 12, mb * (a**2 + c**2) / 12, mb * (a**2 + b**2) / 12], rtol=1e-13
    )
    with pytest.raises(ValueError):
        box.inertia_kg_m2[0, 0] = 1.0


@pytest.mark.parametrize(
    "make",
    [
        lambda: CircularSection(0.0),
        lambda: CircularSection(float("nan")),
        lambda: CircularSection(0.01, 0.006),
        lambda: RectangularSection(-1.0, 0.01),
        lambda: Material(70e9, 0.0, 2700.0),
        lambda: Material(70e9, 10e9, 2700.0),  # nu = 2.5: not isotropic
        lambda: Material(float("inf"), 26e9, 2700.0),
    ],
)
def test_bad_sections_and_materials_are_refused(make):
    with pytest.raises(GeometryError):
        make()
