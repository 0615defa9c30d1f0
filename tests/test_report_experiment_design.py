"""The report's experiment-design section on its own, against independent computations."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest

from orthoglide_pin import PROTOTYPE
from orthoglide_pin.machine.gauges import paper_design
from orthoglide_pin.report.section import ReportContext
from orthoglide_pin.report.sections import experiment_design
from orthoglide_pin.report.settings import QUICK
from orthoglide_pin.study.covariance import least_squares_covariance
from orthoglide_pin.study.sensitivity import analytic_jacobian


def test_experiment_design_section(tmp_path):
    settings = dataclasses.replace(QUICK, workspace_grid=9)  # -100, -80, ..., 0, ..., 60 mm: the origin is on the grid
    context = ReportContext(PROTOTYPE, 0.01, tmp_path)
    section = experiment_design.section(context, settings)
    data = json.loads(json.dumps(section.data))["experiment_design"]
    assert max(data["reference"]["std_mm"].values()) == pytest.approx(0.727, abs=5e-4)  # the paper's figure
    (label,) = [k for k in data["designs"] if k.startswith("params")]
    assert len(data["designs"][label]["readings"]) == settings.design_readings[0]
    assert max(data["designs"][label]["std_mm"].values()) < 0.727
    for name in section.figures:
        assert (tmp_path / name).stat().st_size > 0
    # At the origin (Zero), eq. (5) gives dTCP = drho - dL: the map's value there is the std of
    # the differences drho_i - dL_i, computed here from eq. (11) and eq. (14) alone.
    V = least_squares_covariance(analytic_jacobian(PROTOTYPE), 0.01, paper_design(PROTOTYPE))
    D = np.hstack([np.eye(3), -np.eye(3)])
    expected = math.sqrt(np.trace(D @ V @ D.T))
    grid = np.array(data["tcp_std_map_mm"]["grid_mm"])
    k = int(np.argmin(np.abs(grid)))
    reference_map = np.array(data["tcp_std_map_mm"]["maps"]["the paper's protocol"], dtype=float)
    assert reference_map[k, k] == pytest.approx(expected, rel=1e-6)
    assert "| the paper's (12 readings) |" in section.markdown


def test_tcp_std_map_equals_the_point_by_point_computation(rng):
    """The batched map against eq. (5) evaluated one grid point at a time (NaN out of reach)."""
    from orthoglide_pin.errors import OrthoglideError
    from orthoglide_pin.machine.pss import PSSModel

    A = rng.normal(size=(6, 6))
    V = 1e-4 * (A @ A.T + 0.1 * np.eye(6))  # a random covariance [mm^2]
    xs_mm, values = experiment_design.tcp_std_map(PROTOTYPE, V, 13)
    nominal = PSSModel.from_geometry(PROTOTYPE)
    expected = np.full((13, 13), np.nan)
    for i, y in enumerate(xs_mm * 1e-3):
        for j, x in enumerate(xs_mm * 1e-3):
            p = np.array([x, y, 0.0])
            try:
                J = np.hstack(nominal.jacobians(p, nominal.inverse_kinematics(p)))
            except OrthoglideError:
                continue
            expected[i, j] = math.sqrt(np.trace(J @ V @ J.T))
    assert 0 < np.isnan(expected).sum() < 100  # the slice's corners lie out of reach
    np.testing.assert_array_equal(np.isnan(values), np.isnan(expected))
    np.testing.assert_allclose(values, expected, rtol=1e-9)
