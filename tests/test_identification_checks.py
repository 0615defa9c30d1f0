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
from orthoglide_pin.errors import OrthoglideError
from orthoglide_pin.machine.gauges import full_model_readings, paper_design, pss_readings, pss_readings_jacobian
from orthoglide_pin.machine.geometry import SIX_PARAMETERS
from orthoglide_pin.study.identification import IdentifiabilityError, identify_linear, identify_nonlinear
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


def count_calls(monkeypatch, targets: dict) -> dict:
    """Count the calls of ``{key: (owner, attribute)}``; returns the live counts."""
    calls = dict.fromkeys(targets, 0)

    def counted(key, function):
        def wrapper(*args, **kwargs):
            calls[key] += 1
            return function(*args, **kwargs)

        return wrapper

    for key, (owner, attribute) in targets.items():
        monkeypatch.setattr(owner, attribute, counted(key, getattr(owner, attribute)))
    return calls


#: A start beyond the paper's assumptions (an actuator tilt): the full model's fit runs on
#: its own Jacobian (within them it starts from the PSS fit, see below).
TILTED_START = PROTOTYPE.replace(axis_tilt=((0.002, 0.0), (0.0, 0.0), (0.0, 0.0)))


@pytest.mark.parametrize(
    "model, readings_target, jacobian_target, method",
    [
        ("full", (MeasurementModel, "readings"), (MeasurementModel, "jacobian"), "gauss-newton"),
        ("full", (MeasurementModel, "readings"), (MeasurementModel, "jacobian"), "lm"),
        ("pss", (identification, "pss_readings"), (identification, "pss_readings_jacobian"), "gauss-newton"),
        ("pss", (identification, "pss_readings"), (identification, "pss_readings_jacobian"), "lm"),
    ],
)
def test_nonlinear_fit_uses_the_exact_jacobian(monkeypatch, model, readings_target, jacobian_target, method):
    calls = count_calls(monkeypatch, {"readings": readings_target, "jacobian": jacobian_target})
    start = TILTED_START if model == "full" else PROTOTYPE
    truth = start.replace(**{f: getattr(random_six_parameters(np.random.default_rng(2), 0.002), f) for f in ("drho", "dL")})
    readings = full_model_readings(truth).readings if model == "full" else pss_readings(truth)
    result = identify_nonlinear(readings, "all", start=start, model=model, method=method)
    np.testing.assert_allclose(list(result.parameters.values()), [*truth.drho, *truth.dL], rtol=0, atol=1e-12)
    # the start's prediction, scipy's check of x0, then one per counted evaluation: a
    # finite-difference Jacobian would add six evaluations per Jacobian
    assert calls["readings"] <= result.iterations + 2
    assert calls["jacobian"] >= 2  # the identifiability check at the start and the fit's


def test_full_fit_within_the_assumptions_is_the_pss_fit_checked_by_the_full_model(monkeypatch):
    """Six parameters from a start within the paper's assumptions: the PSS fit, then the full
    model's readings at its estimate (one evaluation beside the start's), which leave no step
    (the Gauss-Newton; scipy's least_squares, the default, checks x0 with more evaluations)."""
    calls = count_calls(monkeypatch, {key: (MeasurementModel, key) for key in ("readings", "jacobian")})
    truth = random_six_parameters(np.random.default_rng(2), 0.002)
    result = identify_nonlinear(full_model_readings(truth).readings, "all", method="gauss-newton")
    np.testing.assert_allclose(list(result.parameters.values()), [*truth.drho, *truth.dL], rtol=0, atol=1e-12)
    assert calls == {"readings": 2, "jacobian": 1} and result.iterations == 1
    np.testing.assert_allclose(result.jacobian, ReadingSensitivity(result.geometry).jacobian(SIX_PARAMETERS), rtol=0, atol=1e-14)


def test_linear_fit_records_its_jacobian_and_one_iteration(non_nominal_start):
    start, J, predicted = non_nominal_start
    result = identify_linear(predicted + J @ np.full(6, 1e-4), J, SIX_PARAMETERS, start=start, predicted=predicted)
    assert result.iterations == 1
    np.testing.assert_array_equal(result.jacobian, J)


def test_fits_of_differences_of_readings(non_nominal_start):
    # Table 1's six differences (xy+ - xy-, ...) identify the encoder offsets alone
    from orthoglide_pin.study.paper_data import difference_matrix

    S = difference_matrix()
    J = analytic_jacobian(PROTOTYPE)[:, :3]
    drho = np.array([0.3, -0.2, 0.1]) * 1e-3
    linear = identify_linear(S @ J @ drho, J, "rho", combine=S)  # no prediction: the nominal start
    np.testing.assert_allclose(list(linear.parameters.values()), drho, rtol=0, atol=1e-15)
    np.testing.assert_array_equal(linear.jacobian, S @ J)
    truth = PROTOTYPE.replace(drho=tuple(drho))
    nonlinear = identify_nonlinear(S @ pss_readings(truth), "rho", model="pss", combine=S)
    np.testing.assert_allclose(list(nonlinear.parameters.values()), drho, rtol=0, atol=1e-12)
    assert nonlinear.residuals_after.shape == (6,)


def test_nonlinear_fit_records_the_jacobian_at_the_estimate(non_nominal_start):
    start = non_nominal_start[0]
    truth = with_deviations(start, np.array([0.2, -0.1, 0.3, 0.1, -0.2, 0.05]) * 1e-3)
    result = identify_nonlinear(pss_readings(truth), SIX_PARAMETERS, start=start, model="pss")
    np.testing.assert_allclose(result.jacobian, pss_readings_jacobian(result.geometry), rtol=0, atol=1e-15)


def test_pss_fit_uses_the_measurement_gauge_position():
    # readings taken with the gauges at 0.3 of the leg are fitted with that gauge position
    truth = random_six_parameters(np.random.default_rng(8), 0.002)
    measurement = MeasurementModel(gauge_fraction=0.3)
    readings = pss_readings(truth, paper_design(truth, 0.3))
    result = identify_nonlinear(readings, "all", model="pss", measurement=measurement)
    np.testing.assert_allclose(list(result.parameters.values()), [*truth.drho, *truth.dL], rtol=0, atol=1e-12)
    # and its Jacobian is that of the same gauges (a Jacobian at 0.5 would still converge)
    expected = pss_readings_jacobian(result.geometry, paper_design(result.geometry, 0.3))
    np.testing.assert_allclose(result.jacobian, expected, rtol=0, atol=1e-15)


def test_identification_errors_say_what_is_wrong(monkeypatch):
    readings = np.zeros(12)
    with pytest.raises(OrthoglideError, match=r"non-finite reading\(s\) at position\(s\) 1, 5$"):
        identify_linear(np.where(np.isin(np.arange(12), (1, 5)), np.nan, 0.0), analytic_jacobian(PROTOTYPE))
    with pytest.raises(ValueError, match=r"the Jacobian must be 12 x 6 \(one column per parameter\), got \(12, 5\)"):
        identify_linear(readings, analytic_jacobian(PROTOTYPE)[:, :5])
    with pytest.raises(OrthoglideError, match=r"the PSS model has only the six parameters; not axis_tilt_x_a, bar_diff_y$"):
        identify_nonlinear(readings, "drho_x,axis_tilt_x_a,bar_diff_y", model="pss")
    with pytest.raises(OrthoglideError, match="the PSS model has no bar surface: it cannot fit bar_surface readings"):
        identify_nonlinear(readings, "all", model="pss", measurement=MeasurementModel("bar_surface", bar_radius=0.006))
    with pytest.raises(OrthoglideError, match=r"model must be 'full' or 'pss', got 'rigid'"):
        identify_nonlinear(readings, "all", model="rigid")
    # drho_x, axis_offset_y_b, axis_offset_z_a are dependent (see test_identifiability.py)
    with pytest.raises(IdentifiabilityError, match=r"cannot identify \{drho_x, axis_offset_y_b, axis_offset_z_a, dL_x\}: rank 3 < 4; "):
        identify_nonlinear(readings, "drho_x,axis_offset_y_b,axis_offset_z_a,dL_x")
    # 30 parameters, 18 null directions: the first two, '; ' apart, and a count of the others
    listed = r"\{drho_x, drho_y, drho_z, dL_x, \.\.\. \(30 parameters\)\}"
    with pytest.raises(IdentifiabilityError, match=listed + r": .*: [^;]+; [^;]+ \(and 16 more\)$"):
        identify_nonlinear(readings, "extended")

    class Failed:
        success, message, x, fun, nfev = False, "the iteration cap was reached", np.zeros(6), np.zeros(12), 1

    monkeypatch.setattr(identification.scipy.optimize, "least_squares", lambda *args, **kwargs: Failed())
    with pytest.raises(OrthoglideError, match="nonlinear identification failed: the iteration cap was reached"):
        identify_nonlinear(readings, "all", model="pss", method="lm")
    with pytest.raises(OrthoglideError, match=r"method must be one of gauss-newton, lm, got 'trf'"):
        identify_nonlinear(readings, "all", model="pss", method="trf")
    # Gauss-Newton's cap: a residual that does not depend on the parameters never converges
    monkeypatch.setattr(identification, "pss_readings", lambda g, design: np.random.default_rng(0).normal(0.0, 1e-3, 12))
    with pytest.raises(OrthoglideError, match=r"nonlinear identification failed: .*(did not converge|lowers the cost)"):
        identify_nonlinear(readings, "all", model="pss", method="gauss-newton")
