"""The report's stiffness section on a small case, against hand derivations."""

import math

import numpy as np
import pytest

from orthoglide_pin import PROTOTYPE
from orthoglide_pin.report.section import ReportContext
from orthoglide_pin.report.sections import stiffness
from orthoglide_pin.report.settings import ReportSettings

SMALL = ReportSettings(samples=1, grid=2, workspace_grid=3, monte_carlo_trials=40, viewer=False, stiffness_grid=3, stiffness_variations=1)


def test_stiffness_section_numbers(tmp_path):
    s = stiffness.section(ReportContext(PROTOTYPE, 0.01, tmp_path), SMALL)
    assert (tmp_path / "stiffness_map.png").exists() and s.figures == ("stiffness_map.png",)
    zero = s.data["stiffness_postures"][0]
    assert zero["name"] == "Zero"
    # Actuator (50 N/um) in series with the leg's two bars in tension (hand derivation).
    area = math.pi * (0.008**2 - 0.006**2)
    expected = 1e-6 / (1 / 50e6 + PROTOTYPE.L / (2 * 68.9e9 * area))
    np.testing.assert_allclose(zero["translational_eigenvalues_N_per_um"], [expected] * 3, rtol=1e-12)
    # Gravity along -z: at Zero the Z leg carries the weight axially, so the sag is along
    # -z; the horizontal X and Y legs' own weight bends their bars and adds a trace in x, y.
    sag = zero["gravity_deflection_um"]
    assert sag[2] < 0 and abs(sag[0]) < 1e-2 * abs(sag[2]) and abs(sag[1]) < 1e-2 * abs(sag[2])
    bias = s.data["gauge_force_bias"]
    worst = max(abs(v) for r in bias["readings"] for v in r["bias_um"])
    assert bias["largest_bias_over_sigma"] == pytest.approx(worst / 10.0, rel=1e-12)
    values = np.array(s.data["stiffness_map_smallest_N_per_um"]["values"], dtype=float)
    assert values.shape == (3, 3) and np.all(values[np.isfinite(values)] > 0)
    rows = s.data["elastostatic_comparison"]
    assert [r["parameter"] for r in rows] == list(stiffness.COMPARED)
    assert all(r["preload_N"] > 0.1 for r in rows)
    assert "| posture |" in s.markdown and "sigma" in s.markdown and "round tube 16 x 2 mm" in s.markdown
