"""Identification checked against independent computations.

* linear fit: exact on readings that are linear by construction, at a non-nominal start
  (so the start's predicted readings matter), and an error that is second order (halving
  the deviations quarters it);
* the identified geometry: the start plus the identified parameters, and its own
  full-model readings are the readings minus the reported residuals;
* the nonlinear fit evaluates the model only at its iterates (the exact Jacobian, no
  finite differences behind it).
"""

import numpy as np
import pytest

import orthoglide_pin.study.identification as identification
from orthoglide_pin import PROTOTYPE
from orthoglide_pin.machine.gauges import full_model_readings, pss_readings
from orthoglide_pin.machine.geometry import SIX_PARAMETERS
from orthoglide_pin.study.identification import identify_linear, identify_nonlinear
from orthoglide_pin.study.measurement_model import MeasurementModel
from orthoglide_pin.study.sensitivity import ReadingSensitivity, analytic_jacobian

from .utils import random_six_parameters


def with_deviations(start, deviations):
    geometry = start
    for name, value in zip(SIX_PARAMETERS, deviations):
        geometry = geometry.with_parameter(name, start.parameter(name) + float(value))
    return geometry


@pytest.fixture(scope="module")
def non_nominal_start():
    start = random_six_parameters(np.random.default_rng(11), 0.003)
    return start, ReadingSensitivity(start).jacobian(SIX_PARAMETERS), full_model_readings(start).readings


def test_linear_fit_is_exact_on_linear_readings_at_a_non_nominal_start(non_nominal_start):
    start, J, predicted = non_nominal_start
    delta = np.array([0.4, -0.7, 0.2, -0.3, 0.9, 0.5]) * 1e-3
    readings = predicted + J @ delta  # linear in delta by construction
    result = identify_linear(readings, J, SIX_PARAMETERS, start=start, predicted=predicted)
    np.testing.assert_allclose(list(result.parameters.values()), delta, rtol=0, atol=1e-15)
    np.testing.assert_allclose(result.residuals_before, J @ delta, rtol=0, atol=1e-17)
    assert np.max(np.abs(result.residuals_after)) < 1e-17
    for name, value in zip(SIX_PARAMETERS, delta):
        assert result.geometry.parameter(name) == pytest.approx(start.parameter(name) + value, abs=1e-17)


def test_linear_fit_of_full_model_readings_at_a_non_nominal_start(non_nominal_start):
    start, J, predicted = non_nominal_start
    delta = np.array([0.1, -0.05, 0.08, 0.02, -0.1, 0.06]) * 1e-3
    truth = with_deviations(start, delta)
    result = identify_linear(full_model_readings(truth).readings, J, SIX_PARAMETERS, start=start, predicted=predicted)
    # second order in |delta| = 0.1 mm: ~0.06 % of delta (measured 0.6 %/mm of deviation, see below)
    error = np.array(list(result.parameters.values())) - delta
    assert np.max(np.abs(error)) < 0.01 * np.max(np.abs(delta))
    assert np.max(np.abs(full_model_readings(result.geometry).readings - full_model_readings(truth).readings)) < 1e-8


@pytest.mark.parametrize("seed", range(3))
def test_linear_identification_error_is_second_order(seed):
    # eq. (11) is the linearisation at the nominal geometry: the identification error of
    # readings from a deviation s * theta is quadratic in s (halving s quarters it); a
    # fit that returned a constant or scaled the answer would give an error linear in s.
    theta = np.random.default_rng(seed).uniform(-1e-3, 1e-3, 6)
    J = analytic_jacobian(PROTOTYPE)
    errors = []
    for s in (1.0, 0.5):
        readings = full_model_readings(with_deviations(PROTOTYPE, s * theta)).readings
        estimate = np.array(list(identify_linear(readings, J, "all").parameters.values()))
        errors.append(np.max(np.abs(estimate - s * theta)))
    assert errors[0] < 0.1 * np.max(np.abs(theta))  # small: a few % of 1 mm deviations
    assert errors[1] / errors[0] == pytest.approx(0.25, abs=0.01)


@pytest.mark.parametrize("model", ["full", "pss"])
def test_identified_geometry_predicts_the_readings_left_by_the_residuals(non_nominal_start, model):
    start = non_nominal_start[0]
    rng = np.random.default_rng(5)
    truth = with_deviations(start, rng.uniform(-1e-3, 1e-3, 6))
    readings = full_model_readings(truth).readings + rng.normal(0.0, 1e-6, 12)  # 0.001 mm noise
    result = identify_nonlinear(readings, SIX_PARAMETERS, start=start, model=model)
    for name in SIX_PARAMETERS:
        assert result.geometry.parameter(name) == pytest.approx(start.parameter(name) + result.parameters[name], abs=1e-17)
        assert result.geometry.parameter(name) == pytest.approx(truth.parameter(name), abs=5e-4)  # noise: 0.07 mm std
    predict = full_model_readings(result.geometry).readings if model == "full" else pss_readings(result.geometry)
    np.testing.assert_allclose(readings - predict, result.residuals_after, rtol=0, atol=1e-15)
    np.testing.assert_allclose(readings - full_model_readings(start).readings, result.residuals_before, rtol=0, atol=1e-15)
    assert result.rms_after < 1e-2 * result.rms_before


@pytest.mark.parametrize(
    "model, readings_target, jacobian_target",
    [
        ("full", (MeasurementModel, "readings"), (MeasurementModel, "jacobian")),
        ("pss", (identification, "pss_readings"), (identification, "pss_readings_jacobian")),
    ],
)
def test_nonlinear_fit_uses_the_exact_jacobian(monkeypatch, model, readings_target, jacobian_target):
    calls = {"readings": 0, "jacobian": 0}

    def counted(key, function):
        def wrapper(*args, **kwargs):
            calls[key] += 1
            return function(*args, **kwargs)

        return wrapper

    for key, (owner, attribute) in (("readings", readings_target), ("jacobian", jacobian_target)):
        monkeypatch.setattr(owner, attribute, counted(key, getattr(owner, attribute)))
    truth = random_six_parameters(np.random.default_rng(2), 0.002)
    readings = full_model_readings(truth).readings if model == "full" else pss_readings(truth)
    result = identify_nonlinear(readings, "all", model=model)
    np.testing.assert_allclose(list(result.parameters.values()), [*truth.drho, *truth.dL], rtol=0, atol=1e-12)
    # the start's prediction, scipy's check of x0, then one per counted evaluation: a
    # finite-difference Jacobian would add six evaluations per Jacobian
    assert calls["readings"] <= result.iterations + 2
    assert calls["jacobian"] >= 2  # the identifiability check at the start and the fit's
