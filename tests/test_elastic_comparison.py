"""The elastostatic comparison: rigid vs elastostatic discrepancies and the stiffness variations."""

import numpy as np
import pytest

from orthoglide_pin import PROTOTYPE
from orthoglide_pin.errors import GeometryError
from orthoglide_pin.machine.elastostatics import ElastostaticModel
from orthoglide_pin.machine.vjm import SpringFactors, bar_stiffness
from orthoglide_pin.study.elastic_comparison import VARIATIONS, elastostatic_comparison


def test_spring_factors_scale_only_their_part():
    base = np.linalg.inv(bar_stiffness(PROTOTYPE, 0.3))
    stiff = np.linalg.inv(bar_stiffness(PROTOTYPE, 0.3, SpringFactors(bar_bending=10.0)))
    assert stiff[0, 0] == pytest.approx(base[0, 0], rel=1e-12)  # axial unchanged
    assert stiff[3, 3] == pytest.approx(base[3, 3], rel=1e-12)  # torsion unchanged
    assert stiff[5, 5] == pytest.approx(base[5, 5] / 10, rel=1e-12)  # L / (E I) divided by 10
    axial = np.linalg.inv(bar_stiffness(PROTOTYPE, 0.3, SpringFactors(bar_axial=10.0)))
    assert axial[0, 0] == pytest.approx(base[0, 0] / 10, rel=1e-12)
    assert axial[1, 1] == pytest.approx(base[1, 1], rel=1e-12)  # the shear term stays
    with pytest.raises(GeometryError):
        ElastostaticModel(PROTOTYPE, factors=SpringFactors(actuator=0.0))


def test_the_same_error_on_each_leg_gives_the_same_elastostatic_figures():
    # The workspace samples are symmetric under the cyclic permutation of the legs, so
    # the worst discrepancy of one error must not depend on the leg it sits on.
    names = ("axis_tilt_x_a", "axis_tilt_y_a", "axis_tilt_z_a")
    rows = [r.to_boundary() for r in elastostatic_comparison(PROTOTYPE, names, grid=2, variations=VARIATIONS[:2])]
    for row in rows:
        assert set(row["elastic_tcp_mm"]) == {"default", "bars 10x stiffer in bending"}
        assert row["preload_N"] > 0.1 and row["preload_energy_J"] > 0
        lo, hi = row["elastic_tcp_spread_mm"]
        assert lo <= row["elastic_tcp_mm"]["default"] <= hi
    for row in rows[1:]:
        for key, value in rows[0]["elastic_tcp_mm"].items():
            assert row["elastic_tcp_mm"][key] == pytest.approx(value, abs=1e-9)
        assert row["preload_N"] == pytest.approx(rows[0]["preload_N"], rel=1e-9)
        assert row["elastic_orientation_mrad"] == pytest.approx(rows[0]["elastic_orientation_mrad"], abs=1e-9)
