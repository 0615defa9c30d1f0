"""The ``stiffness`` section of the geometry file: defaults, units, round trip, refusals."""

import math

import pytest
import yaml

from orthoglide_pin import PROTOTYPE, GeometryError, dump_geometry, load_geometry
from orthoglide_pin.machine.geometry import geometry_from_dict
from orthoglide_pin.machine.sections import CircularSection, RectangularSection
from orthoglide_pin.machine.stiffness import DEFAULT_STIFFNESS


def test_file_units_become_si():
    g = geometry_from_dict(
        {
            "stiffness": {
                "material": {"young_modulus_GPa": 210, "shear_modulus_GPa": 81},
                "bars": {"section": "rectangle", "width_mm": 10, "height_mm": 20},
                "actuator_stiffness_N_per_um": 20,
            }
        }
    )
    s = g.stiffness
    assert s.material.young_modulus_Pa == pytest.approx(210e9, rel=1e-15)
    assert s.material.shear_modulus_Pa == pytest.approx(81e9, rel=1e-15)
    assert s.material.density_kg_per_m3 == DEFAULT_STIFFNESS.material.density_kg_per_m3  # kept
    assert s.bar_section == RectangularSection(0.010, 0.020)
    assert s.actuator_stiffness_N_per_m == pytest.approx(20e6, rel=1e-15)
    assert g.is_nominal  # the stiffness is not a geometric error parameter
    assert g.nominal().stiffness == s


def test_round_trip_through_yaml(tmp_path):
    g = geometry_from_dict({"stiffness": {"bars": {"section": "solid", "outer_diameter_mm": 12.5}}, "dL_mm": [0.1, 0, 0]})
    path = tmp_path / "g.yaml"
    path.write_text(dump_geometry(g))
    back = load_geometry(path)
    assert back.stiffness == g.stiffness
    assert back.stiffness.bar_section == CircularSection(0.0125)
    assert yaml.safe_load(path.read_text())["stiffness"]["bars"] == {"section": "solid", "outer_diameter_mm": 12.5}
    path.write_text("L_mm: 310.25\n")  # no stiffness section: the defaults
    assert load_geometry(path).stiffness == DEFAULT_STIFFNESS == PROTOTYPE.stiffness


@pytest.mark.parametrize(
    ("section", "needle"),
    [
        ({"colour": "red"}, "unknown key(s) colour"),
        ({"material": {"young_modulus_Pa": 1}}, "unknown key(s) young_modulus_Pa"),
        ({"material": {"young_modulus_GPa": 0}}, "young_modulus_GPa must be positive"),
        ({"material": {"young_modulus_GPa": math.nan}}, "young_modulus_GPa must be positive and finite"),
        ({"material": {"density_kg_per_m3": -1}}, "density_kg_per_m3 must be positive"),
        ({"material": {"shear_modulus_GPa": 5}}, "Poisson ratio"),
        ({"actuator_stiffness_N_per_um": math.inf}, "actuator_stiffness_N_per_um must be positive and finite"),
        ({"actuator_stiffness_N_per_um": "stiff"}, "is not a number"),
        ({"bars": {"section": "tube", "outer_diameter_mm": 16}}, "needs wall_thickness_mm"),
        ({"bars": {"section": "hexagon"}}, "section must be one of"),
        ({"bars": {"section": "tube", "outer_diameter_mm": 16, "wall_thickness_mm": 9}}, "exceeds its outer radius"),
        ({"bars": {"section": "solid", "outer_diameter_mm": 16, "wall_thickness_mm": 2}}, "unknown key(s) wall_thickness_mm"),
        ({"platform": "beam"}, "platform must be 'rigid'"),
        ([1, 2], "must be a mapping"),
    ],
)
def test_bad_stiffness_sections_are_refused_with_one_line(tmp_path, section, needle):
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump({"stiffness": section}))
    with pytest.raises(GeometryError) as info:
        load_geometry(path)
    message = str(info.value)
    assert needle in message and "\n" not in message and str(path) in message


def test_scaling_multiplies_every_stiffness():
    s = DEFAULT_STIFFNESS.scaled(3.0)
    assert s.material.young_modulus_Pa == pytest.approx(3 * DEFAULT_STIFFNESS.material.young_modulus_Pa)
    assert s.material.shear_modulus_Pa == pytest.approx(3 * DEFAULT_STIFFNESS.material.shear_modulus_Pa)
    assert s.material.poisson_ratio == pytest.approx(DEFAULT_STIFFNESS.material.poisson_ratio, rel=1e-14)
    assert s.actuator_stiffness_N_per_m == pytest.approx(3 * DEFAULT_STIFFNESS.actuator_stiffness_N_per_m)
    with pytest.raises(GeometryError):
        DEFAULT_STIFFNESS.scaled(0.0)
