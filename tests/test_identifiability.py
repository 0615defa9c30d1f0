"""Identifiability: units by hand and by finite differences, base parameters, null spaces."""

import math

import numpy as np
import pytest

from orthoglide_pin import PROTOTYPE
from orthoglide_pin.machine.gauges import full_model_readings
from orthoglide_pin.machine.geometry import from_boundary
from orthoglide_pin.study.identifiability import analyse, scale_to_boundary_units
from orthoglide_pin.study.sensitivity import ReadingSensitivity, resolve_parameters


def test_boundary_units_by_hand():
    # 1 m of reading per m is 1 mm/mm; 1 m of reading per rad is 1000 mm per 57.3 deg
    scaled = scale_to_boundary_units(np.array([[1.0, 1.0, 2.0]]), ("drho_x", "axis_tilt_x_a", "revolute_tilt_z_a"))
    np.testing.assert_allclose(scaled, [[1.0, 1000 / (180 / math.pi), 2000 / (180 / math.pi)]], rtol=1e-15)
    # a reading of 17.45 mm per deg against 1 mm per mm: condition number 17.45 / 1
    info = analyse(scale_to_boundary_units(np.diag([1.0, 1.0]), ("drho_x", "axis_tilt_x_a")), ("drho_x", "axis_tilt_x_a"))
    assert info.condition_number == pytest.approx(1000 * math.pi / 180)


def test_scaled_jacobian_is_the_finite_difference_in_the_users_units():
    # second formulation: change each parameter by +-0.001 of its boundary unit (mm or
    # deg), read the readings in mm, divide by the change in that unit
    names = ("drho_y", "dL_z", "axis_tilt_x_a", "revolute_tilt_y_x")
    scaled = scale_to_boundary_units(ReadingSensitivity(PROTOTYPE).jacobian(names), names)
    step = 1e-3  # mm or deg
    for k, name in enumerate(names):
        plus = full_model_readings(PROTOTYPE.with_parameter(name, from_boundary(name, step))).readings * 1e3
        minus = full_model_readings(PROTOTYPE.with_parameter(name, from_boundary(name, -step))).readings * 1e3
        np.testing.assert_allclose(scaled[:, k], (plus - minus) / (2 * step), rtol=0, atol=1e-6 * np.max(np.abs(scaled[:, k])))
        assert np.max(np.abs(scaled[:, k])) > 0.01  # the column is not zero


def test_base_parameters_are_chosen_by_pivoting_not_by_position():
    # the first two columns are dependent (b = 2 a): a maximal independent set must
    # contain c and only one of a, b
    J = np.array([[1.0, 2.0, 0.0], [2.0, 4.0, 0.0], [0.0, 0.0, 1.0], [1.0, 2.0, 1.0]])
    info = analyse(J, ("a", "b", "c"))
    assert info.rank == 2
    assert "c" in info.base_parameters and len(info.base_parameters) == 2
    np.testing.assert_allclose(J @ info.unidentifiable_directions[0], 0.0, atol=1e-12)


@pytest.fixture(scope="module")
def prototype_sensitivity():
    return ReadingSensitivity(PROTOTYPE)


# drho_x, axis_offset_y_b, axis_offset_z_a: a dependent triple (found by a search over the
# extended set's column triples), listed first so that the first r columns are dependent
SETS = [("all", 6), ("rho", 3), ("L", 3), ("extended", 12), ("drho_x,axis_offset_y_b,axis_offset_z_a,dL_x", 3)]


@pytest.mark.parametrize("spec, rank", SETS)
def test_base_parameters_and_null_space_of_the_paper_sets(prototype_sensitivity, spec, rank):
    names = resolve_parameters(spec)
    J = scale_to_boundary_units(prototype_sensitivity.jacobian(names), names)
    info = analyse(J, names)
    assert info.rank == rank == np.linalg.matrix_rank(J, tol=1e-9 * np.linalg.norm(J, 2))
    # the base parameters' columns are independent (numpy's rank, not analyse's)
    columns = [names.index(p) for p in info.base_parameters]
    assert len(columns) == rank and np.linalg.matrix_rank(J[:, columns], tol=1e-9 * np.linalg.norm(J, 2)) == rank
    # the unidentifiable directions do not move the readings; the identifiable ones do
    if rank < len(names):
        assert np.max(np.abs(J @ info.unidentifiable_directions.T)) < 1e-9 * np.linalg.norm(J, 2)
    moved = np.linalg.norm(J @ info.identifiable_combinations.T, axis=0)
    np.testing.assert_allclose(moved, info.singular_values[:rank], rtol=1e-9)
