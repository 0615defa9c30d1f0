import dataclasses
import math

import numpy as np
import pytest

from orthoglide_pin import PROTOTYPE, Geometry, GeometryError, dump_geometry, load_geometry
from orthoglide_pin.machine.geometry import (
    ERROR_PARAMETERS,
    PARAMETERS,
    SIX_PARAMETERS,
    from_boundary,
    geometry_from_dict,
    to_boundary,
)


def test_prototype_is_the_paper_machine():
    assert PROTOTYPE.L == pytest.approx(0.31025)
    assert PROTOTYPE.d == pytest.approx(0.080)
    assert PROTOTYPE.r == pytest.approx(0.031)
    assert (PROTOTYPE.rho_min, PROTOTYPE.rho_max) == pytest.approx((-0.100, 0.060))
    assert PROTOTYPE.is_nominal and PROTOTYPE.satisfies_paper_assumptions


def test_yaml_round_trip_keeps_every_field(tmp_path):
    g = PROTOTYPE.replace(
        drho=(0.001, -0.002, 0.0005),
        dL=(-0.001, 0.0, 0.003),
        axis_tilt=((math.radians(0.1), 0.0), (0.0, math.radians(-0.05)), (0.0, 0.0)),
        axis_offset=((0.0, 0.0002), (0.0, 0.0), (-0.0001, 0.0)),
        bar_length_diff=(0.0001, 0.0, 0.0),
        short_side_diff=(0.0, 0.0002, 0.0),
        revolute_tilt=((0.0, 0.0), (0.0, 0.0), (math.radians(0.2), math.radians(0.1))),
    )
    path = tmp_path / "g.yaml"
    path.write_text(dump_geometry(g))
    back = load_geometry(path)
    for field in ("L", "d", "r", "rho_min", "rho_max"):
        assert getattr(back, field) == pytest.approx(getattr(g, field), abs=1e-15)
    for field in ("drho", "dL", "bar_length_diff", "short_side_diff", "axis_tilt", "axis_offset", "revolute_tilt"):
        np.testing.assert_allclose(getattr(back, field), getattr(g, field), atol=1e-15)
    assert not back.satisfies_paper_assumptions


def test_yaml_is_in_mm_and_deg():
    g = geometry_from_dict({"L_mm": 300, "drho_mm": [1, 2, 3], "axis_tilt_deg": [[0.5, 0], [0, 0], [0, 0]]})
    assert g.L == pytest.approx(0.300)
    assert g.drho == pytest.approx((0.001, 0.002, 0.003))
    assert g.axis_tilt[0][0] == pytest.approx(math.radians(0.5))


@pytest.mark.parametrize(
    "data, fragment",
    [
        ({"L_mmm": 300}, "unknown key"),
        ({"L_mm": "long"}, "L_mm"),
        ({"L_mm": float("nan")}, "not finite"),
        ({"d_mm": float("inf")}, "not finite"),
        ({"L_mm": -3}, "positive"),
        ({"d_mm": 0}, "positive"),
        ({"r_mm": -1}, "non-negative"),
        ({"rho_min_mm": 10}, "rho_min < 0 < rho_max"),
        ({"drho_mm": [1, 2]}, "list of 3"),
        ({"dL_mm": [-400, 0, 0]}, "leg length"),
        ({"axis_tilt_deg": [[20, 0], [0, 0], [0, 0]]}, "exceeds"),
        ({"bar_length_diff_mm": [700, 0, 0]}, "bar"),
        ({"axis_offset_mm": [[0, 0, 0], [0, 0], [0, 0]]}, "list of 2"),
        ({"drho_mm": [True, 0, 0]}, "not a number"),
    ],
)
def test_bad_geometry_values_raise_and_name_the_problem(data, fragment):
    with pytest.raises(GeometryError, match=fragment):
        geometry_from_dict(data)


def test_bad_geometry_files(tmp_path):
    with pytest.raises(GeometryError, match="cannot read"):
        load_geometry(tmp_path / "missing.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text("L_mm: [unclosed\n")
    with pytest.raises(GeometryError, match="not valid YAML"):
        load_geometry(bad)
    listy = tmp_path / "list.yaml"
    listy.write_text("- 1\n- 2\n")
    with pytest.raises(GeometryError, match="mapping"):
        load_geometry(listy)


def test_direct_construction_is_checked_too():
    with pytest.raises(GeometryError):
        Geometry(L=float("nan"))
    with pytest.raises(GeometryError):
        Geometry(drho=(0.0, 0.0, float("inf")))


def test_several_parameters_at_once_equal_one_at_a_time(rng):
    names = list(PARAMETERS)
    for _ in range(20):
        chosen = [names[k] for k in rng.integers(0, len(names), rng.integers(1, 12))]  # repeats: the last one counts
        values = rng.uniform(-1e-3, 1e-3, len(chosen))
        expected = PROTOTYPE
        for name, value in zip(chosen, values):
            expected = expected.with_parameter(name, value)
        got = PROTOTYPE.with_parameters(dict(zip(chosen, values)))
        assert got == expected
        assert {n: got.parameter(n) for n in names} == {n: expected.parameter(n) for n in names}
    assert PROTOTYPE.with_parameters({}) == PROTOTYPE
    with pytest.raises(GeometryError, match="exceeds"):
        PROTOTYPE.with_parameters({"axis_tilt_y_b": 0.01, "axis_tilt_z_a": 1.0})
    with pytest.raises(GeometryError, match="unknown parameter"):
        PROTOTYPE.with_parameters({"drho_w": 0.0})


def test_named_parameters_cover_every_field_once():
    assert set(SIX_PARAMETERS) | set(ERROR_PARAMETERS) == set(PARAMETERS)
    assert len(SIX_PARAMETERS) == 6
    g = PROTOTYPE
    for name in PARAMETERS:
        changed = g.with_parameter(name, 1e-4)
        assert changed.parameter(name) == pytest.approx(1e-4)
        # exactly one scalar changed
        others = [n for n in PARAMETERS if n != name and changed.parameter(n) != 0.0]
        assert others == []
        assert from_boundary(name, to_boundary(name, 1e-4)) == pytest.approx(1e-4)
    with pytest.raises(GeometryError, match="unknown parameter"):
        g.parameter("drho_w")


def test_geometry_is_frozen():
    with pytest.raises(dataclasses.FrozenInstanceError):
        PROTOTYPE.L = 1.0  # type: ignore[misc]
