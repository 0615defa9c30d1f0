"""Identifiability: units by hand and by finite differences, base parameters, null spaces."""

import math

import numpy as np
import pytest

from orthoglide_pin import PROTOTYPE
from orthoglide_pin.machine.gauges import full_model_readings
from orthoglide_pin.machine.geometry import from_boundary
from orthoglide_pin.study.identifiability import analyse, describe_direction, scale_to_boundary_units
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


def rotated(singular_values, rows, seed=0):
    """A rows x k matrix U diag(s) V^T with random orthonormal U, V: known singular values."""
    rng = np.random.default_rng(seed)
    k = len(singular_values)
    U = np.linalg.qr(rng.normal(size=(rows, k)))[0]
    V = np.linalg.qr(rng.normal(size=(k, k)))[0]
    return U @ np.diag(singular_values) @ V.T


def test_analyse_by_hand_on_known_singular_values():
    s = np.array([0.4, 0.2, 0.05])  # all below 1, columns of norm below 1, not orthogonal
    J = rotated(s, 5)
    info = analyse(J, ("a", "b", "c"))
    np.testing.assert_allclose(info.singular_values, s, rtol=1e-12)
    assert info.rank == 3 and info.condition_number == pytest.approx(8.0, rel=1e-12)
    # unit-norm columns: numpy's condition number of J with each column divided by its norm
    assert info.condition_number_normalised == pytest.approx(np.linalg.cond(J / np.linalg.norm(J, axis=0)), rel=1e-12)
    assert info.condition_number_normalised != pytest.approx(8.0, rel=1e-3)  # the two differ here
    np.testing.assert_array_equal(info.jacobian, J)
    expected = {"O1": (0.4 * 0.2 * 0.05) ** (1 / 3) / math.sqrt(5), "O2": 0.125, "O3": 0.05, "O4": 0.05**2 / 0.4}
    assert info.observability == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize(("rows", "rank"), [(40, 4), (40, 2), (3, 3), (2, 1), (4, 4)])
def test_analyse_equals_the_full_svd_on_tall_wide_and_deficient_jacobians(rng, rows, rank):
    """The singular values and the complete V (the null directions included) as the full SVD gives them."""
    k = 4
    J = rng.normal(size=(rows, rank)) @ rng.normal(size=(rank, k)) * [1.0, 3.0, 0.2, 7.0]
    info = analyse(J, ("a", "b", "c", "d"))
    _, s, Vt = np.linalg.svd(J, full_matrices=True)
    s_full = np.zeros(k)
    s_full[: s.size] = s
    np.testing.assert_allclose(info.singular_values, s_full, rtol=1e-12, atol=1e-12 * s[0])
    assert info.rank == rank
    assert info.identifiable_combinations.shape == (rank, k) and info.unidentifiable_directions.shape == (k - rank, k)
    # the same subspaces (signs and, within the null space, bases may differ): compare projectors
    for mine, full in ((info.identifiable_combinations, Vt[:rank]), (info.unidentifiable_directions, Vt[rank:])):
        np.testing.assert_allclose(mine.T @ mine, full.T @ full, atol=1e-12)


def test_rank_is_relative_to_the_largest_singular_value():
    # a singular value below 1e-9 of the largest does not count, whatever the scale
    assert analyse(np.diag([1e3, 1e-7]), ("a", "b")).rank == 1
    assert analyse(np.diag([1e-3, 1e-13]), ("a", "b")).rank == 1
    assert analyse(np.diag([1e-3, 1e-11]), ("a", "b")).rank == 2


def test_rank_deficient_and_zero_jacobians():
    deficient = analyse(np.array([[1.0, 2.0], [2.0, 4.0], [0.0, 0.0]]), ("a", "b"))
    assert deficient.rank == 1
    assert deficient.condition_number == math.inf and deficient.condition_number_normalised == math.inf
    exact_zero = analyse(np.array([[2.0, 0.0], [0.0, 0.0]]), ("a", "b"))  # singular values 2 and exactly 0
    assert exact_zero.observability == {"O1": 0.0, "O2": 0.0, "O3": 0.0, "O4": 0.0}  # zero mean gain
    # readings that see none of the parameters: rank 0, every index 0, no division by zero
    zero = analyse(np.zeros((3, 2)), ("a", "b"))
    assert zero.rank == 0 and zero.condition_number == math.inf and zero.condition_number_normalised == math.inf
    assert zero.observability == {"O1": 0.0, "O2": 0.0, "O3": 0.0, "O4": 0.0}
    assert zero.base_parameters == ()


def test_describe_direction_signs_by_the_largest_coefficient():
    # the largest coefficient (here the second) is made positive; no leading '+'
    assert describe_direction(np.array([0.1, -0.9]), ("a", "b")) == "-0.1 a +0.9 b"
    assert describe_direction(np.array([-0.6, -0.8]), ("a", "b")) == "0.6 a +0.8 b"
    assert describe_direction(np.array([0.0005, 1.0]), ("a", "b")) == "1 b"  # below 1e-3: left out
