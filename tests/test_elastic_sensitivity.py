"""The elastostatic readings' Jacobian: against finite differences of full elastic solves and the rigid IFT."""

import math

import numpy as np
import pytest

from orthoglide_pin import PROTOTYPE
from orthoglide_pin.machine.gauges import Crossing, ExperimentDesign, Observation
from orthoglide_pin.machine.geometry import PARAMETERS, SIX_PARAMETERS
from orthoglide_pin.study.elastic_sensitivity import ElasticReadingSensitivity, GaugeForceError
from orthoglide_pin.study.gauge_force import reading_bias
from orthoglide_pin.study.sensitivity import ReadingSensitivity

#: Over-constrained: an actuator axis tilted out of its leg's revolute plane preloads the springs.
TILTED = PROTOTYPE.with_parameter("axis_tilt_x_a", math.radians(0.1))
#: Step of the finite differences of full solves [m or rad].
STEP = 1e-6
#: Their error: the solves stop with the joints within ~1e-14 (STEP_TOLERANCE), which the
#: difference divides by the step (1e-14 / 1e-6 = 1e-8); the truncation h^2 r''' / 6 (r''' of
#: order 1/L^2 ~ 10 per m^2) is ~2e-12. Jacobian entries are of order 0.05-0.3 m/m.
FD_TOLERANCE = 1e-8
#: Parameters whose error the rigid mechanism absorbs by moving (its loops still close).
CLOSABLE = SIX_PARAMETERS + tuple(n for n in PARAMETERS if n.startswith("axis_offset") or (n.startswith("axis_tilt") and n.endswith("_b")))
#: Parameters that over-constrain the rigid mechanism (out-of-plane tilts, unequal bars and sides).
OVER_CONSTRAINING = tuple(n for n in PARAMETERS if n not in CLOSABLE)


def _finite_differences(geometry, names, force=0.0, solves=None):
    """Central differences of full elastic solves (one model moved in place, which
    tests/test_vjm_update.py checks against fresh builds)."""
    solves = solves or ElasticReadingSensitivity(geometry, force)
    columns = []
    for name in names:
        value = geometry.parameter(name)
        readings = []
        for sign in (1.0, -1.0):
            solves.set_geometry(geometry.with_parameter(name, value + sign * STEP))
            readings.append(solves.readings())
        columns.append((readings[0] - readings[1]) / (2.0 * STEP))
    return np.column_stack(columns)


@pytest.mark.parametrize("geometry", [PROTOTYPE, TILTED], ids=["prototype", "tilted"])
def test_jacobian_is_the_derivative_of_full_elastic_solves(geometry):
    names = tuple(PARAMETERS)
    J = ElasticReadingSensitivity(geometry).jacobian(names)
    assert J.shape == (12, len(names))
    np.testing.assert_allclose(J, _finite_differences(geometry, names), rtol=0, atol=FD_TOLERANCE)


def test_under_preload_the_springs_alone_are_not_the_derivative():
    # The tilted axis preloads the springs (multipliers of tens of N): the geometric stiffness
    # of that preload is part of the derivative, and the old H = K Jacobian misses it.
    names = ("drho_x", "bar_diff_z", "short_side_diff_x")
    sensitivity = ElasticReadingSensitivity(TILTED)
    springs_only = sensitivity.jacobian(names, exact=False)
    differences = _finite_differences(TILTED, names)
    assert np.max(np.abs(springs_only - differences)) > 100 * FD_TOLERANCE  # 3.5e-6 measured
    np.testing.assert_allclose(sensitivity.jacobian(names), differences, rtol=0, atol=FD_TOLERANCE)


def test_agrees_with_the_rigid_sensitivity_where_the_rigid_loops_stay_closed():
    # At the prototype the loops close and stay closed under the six parameters, the
    # axis offsets and the in-plane axis tilts: there the elastic equilibrium is the rigid
    # closure with every spring at zero, and both Jacobians are exact (errors ~1e-11).
    names = tuple(PARAMETERS)
    elastic = ElasticReadingSensitivity(PROTOTYPE).jacobian(names)
    rigid = ReadingSensitivity(PROTOTYPE).jacobian(names)
    closable = [names.index(n) for n in CLOSABLE]
    np.testing.assert_allclose(elastic[:, closable], rigid[:, closable], rtol=0, atol=1e-9)
    # The over-constraining ones: the rigid least-squares compromise is not the physical
    # (minimum-energy) answer; they differ by 8e-4 to 0.12 m/m (or m/rad).
    for name in OVER_CONSTRAINING:
        k = names.index(name)
        assert np.max(np.abs(elastic[:, k] - rigid[:, k])) > 5e-4, name


def test_the_gauge_force_adds_the_legs_yield_computed_from_the_compliance():
    # Independent: study/gauge_force.py linearises (compliance at the unloaded equilibrium
    # times the force); here the loaded equilibria are solved in full. They differ by the
    # geometric nonlinearity, 2.6e-5 of the bias at 1 N (docs/elastostatics.md).
    force = 1.0
    with_force = ElasticReadingSensitivity(PROTOTYPE, gauge_force_N=force)
    bias = with_force.readings() - ElasticReadingSensitivity(PROTOTYPE).readings()
    expected = reading_bias(PROTOTYPE, force)
    assert np.min(np.abs(expected)) > 5e-7  # the bias is there: 0.75 to 2.7 um
    np.testing.assert_allclose(bias, expected, rtol=1e-4, atol=0)


def test_gauge_force_jacobian_is_the_derivative_of_loaded_solves():
    names = ("dL_y",)  # the parameter whose column the gauge force changes most (2.6e-5)
    force = 1.0
    sensitivity = ElasticReadingSensitivity(PROTOTYPE, gauge_force_N=force)
    J = sensitivity.jacobian(names)
    unforced = ElasticReadingSensitivity(PROTOTYPE).jacobian(names)
    assert np.max(np.abs(J - unforced)) > 1e-5
    # The solves of the differences reuse its models (moved in place to p +- h, then back).
    np.testing.assert_allclose(J, _finite_differences(PROTOTYPE, names, force, sensitivity), rtol=0, atol=FD_TOLERANCE)


def test_bad_gauge_forces_are_refused():
    for bad in (-1.0, math.nan, math.inf):
        with pytest.raises(GaugeForceError, match="gauge force"):
            ElasticReadingSensitivity(PROTOTYPE, gauge_force_N=bad)
    # A reading off the leg's axis has no bar node where its gauge touches.
    off_axis = Crossing(0, 1, (0.01, 0.01, 0.0))
    design = ExperimentDesign((Observation("yx@", ((off_axis, 1.0),)),))
    with pytest.raises(GaugeForceError, match="along the leg's axis"):
        ElasticReadingSensitivity(PROTOTYPE, gauge_force_N=1.0).readings(design)
