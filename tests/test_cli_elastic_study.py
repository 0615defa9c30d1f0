"""``sensitivity`` and ``calibrate`` on the elastostatic closure (the default) and the rigid one."""

import json
import math

import numpy as np
import pytest

from orthoglide_pin import PROTOTYPE
from orthoglide_pin.cli import main
from orthoglide_pin.machine.geometry import SIX_PARAMETERS, dump_geometry
from orthoglide_pin.study.elastic_sensitivity import ElasticReadingSensitivity
from orthoglide_pin.study.gauge_force import reading_bias
from orthoglide_pin.study.measurements import write_readings
from orthoglide_pin.study.sensitivity import ReadingSensitivity

#: Over-constrained start geometry: the X actuator axis tilted 0.1 deg out of its leg's revolute plane.
TILTED = PROTOTYPE.with_parameter("axis_tilt_x_a", math.radians(0.1))
#: Errors of the six parameters to recover [m].
SIX_ERRORS = dict(zip(SIX_PARAMETERS, (2e-4, -1e-4, 3e-4, -2e-4, 1.5e-4, 1e-4)))


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def _with(geometry, errors):
    for name, value in errors.items():
        geometry = geometry.with_parameter(name, geometry.parameter(name) + value)
    return geometry


def test_sensitivity_elastic_by_default_and_equal_to_rigid_at_the_prototype(capsys):
    code, out, err = run(capsys, "sensitivity", "--json")
    assert code == 0, err
    elastic = json.loads(out)
    code, out, err = run(capsys, "sensitivity", "--closure", "rigid", "--json")
    assert code == 0, err
    rigid = json.loads(out)
    assert (elastic["closure"], rigid["closure"]) == ("elastic", "rigid")
    # Where the loops close and stay closed (the six parameters at the prototype) the elastic
    # equilibrium is the rigid closure with every spring at zero: both Jacobians are exact
    # derivatives of the same readings. Their errors: the partials' central differences,
    # 2e-12 m/m measured, and the rigid pseudo-inverse's rounding (cond ~10): 1e-9 leaves room.
    np.testing.assert_allclose(elastic["jacobian_full"], rigid["jacobian_full"], rtol=0, atol=1e-9)
    code, out, _ = run(capsys, "sensitivity")
    assert code == 0 and "elastic closure" in out.splitlines()[0]


def test_sensitivity_differs_from_rigid_where_the_rigid_loops_cannot_close(capsys):
    code, out, err = run(capsys, "sensitivity", "--params", "axis_tilt_x_a,bar_diff_y", "--json")
    assert code == 0, err
    elastic = np.array(json.loads(out)["jacobian_full"])
    expected = ElasticReadingSensitivity(PROTOTYPE).jacobian(("axis_tilt_x_a", "bar_diff_y"))
    np.testing.assert_allclose(elastic[:, 1], expected[:, 1], rtol=0, atol=1e-12)  # mm per mm
    np.testing.assert_allclose(elastic[:, 0], expected[:, 0] * 1e3 * math.pi / 180, rtol=0, atol=1e-12)  # mm per deg
    rigid = ReadingSensitivity(PROTOTYPE).jacobian(("axis_tilt_x_a", "bar_diff_y"))
    assert np.max(np.abs(expected - rigid)) > 1e-3


def test_sensitivity_bad_closure_and_gauge_force_are_one_line(capsys):
    for argv in (
        ("--closure", "rigid", "--gauge-force", 1),
        ("--gauge-force", -1),
        ("--gauge-force", "nan"),
    ):
        code, out, err = run(capsys, "sensitivity", *argv)
        assert code == 1 and len(err.strip().splitlines()) == 1 and "gauge" in err, (argv, err)
    with pytest.raises(SystemExit) as exit_info:
        main(["sensitivity", "--closure", "stiff"])
    assert exit_info.value.code == 2 and "invalid choice" in capsys.readouterr().err


def test_elastic_fit_recovers_an_over_constrained_geometry_from_its_own_readings(capsys, tmp_path):
    # Truth: the tilted axis (known, in the start geometry) plus errors of the six. Its
    # readings come from the elastostatic model; the elastic fit gets the six back, the
    # rigid fit (a least-squares closure of the same geometry) does not.
    truth = _with(TILTED, SIX_ERRORS)
    readings = tmp_path / "r.csv"
    write_readings(readings, ElasticReadingSensitivity(truth).readings())
    start = tmp_path / "start.yaml"
    start.write_text(dump_geometry(TILTED))
    code, out, err = run(capsys, "calibrate", readings, "--geometry", start, "--json")
    assert code == 0, err
    data = json.loads(out)
    assert data["closure"] == "elastic"
    recovered = np.array([data["corrections"][n] for n in SIX_PARAMETERS]) * 1e-3
    # Noiseless, exact model: least_squares stops at xtol = 1e-15 relative; the readings'
    # file keeps 12 significant digits (1e-15 m): 1e-12 m leaves room.
    np.testing.assert_allclose(recovered, list(SIX_ERRORS.values()), rtol=0, atol=1e-12)
    code, out, err = run(capsys, "calibrate", readings, "--geometry", start, "--closure", "rigid", "--json")
    assert code == 0, err
    rigid = json.loads(out)
    assert rigid["closure"] == "rigid"
    assert max(abs(rigid["corrections"][n] * 1e-3 - SIX_ERRORS[n]) for n in SIX_PARAMETERS) > 1e-6


def test_calibrate_closure_flags(capsys, tmp_path):
    readings = tmp_path / "r.csv"
    write_readings(readings, ElasticReadingSensitivity(PROTOTYPE).readings())
    code, _, err = run(capsys, "calibrate", readings, "--model", "pss", "--closure", "elastic")
    assert code == 1 and len(err.strip().splitlines()) == 1 and "PSS" in err
    code, out, err = run(capsys, "calibrate", readings, "--model", "pss", "--json")
    assert code == 0 and json.loads(out)["closure"] is None, err
    code, out, err = run(capsys, "calibrate", readings, "--method", "linear", "--json")
    assert code == 0 and json.loads(out)["closure"] == "elastic", err
    code, out, err = run(capsys, "calibrate", readings)
    assert code == 0 and "elastic closure" in out.splitlines()[0], err


def test_calibrate_says_when_the_readings_came_from_the_other_closure(capsys, tmp_path):
    readings = tmp_path / "r.csv"
    assert run(capsys, "simulate", "--closure", "rigid", "--out", readings)[0] == 0
    code, out, err = run(capsys, "calibrate", readings, "--params", "rho")
    assert code == 0, err
    assert "simulated with the rigid closure (their header), this fit uses the elastic one" in out
    code, out, err = run(capsys, "calibrate", readings, "--params", "rho", "--closure", "rigid", "--json")
    assert code == 0, err
    data = json.loads(out)
    assert (data["readings_closure"], data["closure"]) == ("rigid", "rigid")
    code, out, err = run(capsys, "calibrate", readings, "--params", "rho", "--closure", "rigid")
    assert code == 0 and "simulated with" not in out, err


@pytest.fixture(scope="module")
def gauge_force_case(tmp_path_factory):
    """Readings simulated with a 1 N gauge force on a geometry with encoder offsets."""
    folder = tmp_path_factory.mktemp("gauge")
    truth = _with(PROTOTYPE, {n: SIX_ERRORS[n] for n in SIX_PARAMETERS[:3]})
    geometry = folder / "truth.yaml"
    geometry.write_text(dump_geometry(truth))
    readings = folder / "r.csv"
    assert main(["simulate", "--geometry", str(geometry), "--gauge-force", "1", "--out", str(readings)]) == 0
    return truth, readings


def test_elastic_fit_models_the_gauge_force_and_the_rigid_fit_keeps_its_bias(capsys, gauge_force_case):
    truth, readings = gauge_force_case
    capsys.readouterr()
    code, out, err = run(capsys, "calibrate", readings, "--params", "rho", "--json")
    assert code == 0, err
    elastic = json.loads(out)
    assert elastic["closure"] == "elastic" and elastic["gauge_force_modelled"] is True
    names = SIX_PARAMETERS[:3]
    got = np.array([elastic["corrections"][n] for n in names]) * 1e-3
    # The simulated readings add the linearised bias (compliance times force); the fit solves
    # the loaded equilibria in full: they differ by the geometric nonlinearity, 2.6e-5 of the
    # bias (docs/elastostatics.md), which maps through the pseudo-inverse of the Jacobian.
    J = ReadingSensitivity(truth).jacobian(names)
    bias = reading_bias(truth, 1.0)
    bound = np.linalg.norm(np.linalg.pinv(J), 2) * np.linalg.norm(bias) * 1e-4
    true = np.array([SIX_ERRORS[n] for n in names])
    assert np.max(np.abs(got - true)) < bound
    # Ignoring the force leaves the bias the linearised study predicts: J^+ times the readings' bias.
    code, out, err = run(capsys, "calibrate", readings, "--params", "rho", "--closure", "rigid", "--json")
    assert code == 0, err
    rigid = np.array([json.loads(out)["corrections"][n] for n in names]) * 1e-3
    predicted = np.linalg.lstsq(J, bias, rcond=None)[0]
    assert np.max(np.abs(predicted)) > 1e-6  # a bias of micrometres
    np.testing.assert_allclose(rigid - true, predicted, rtol=0, atol=1e-3 * np.max(np.abs(predicted)))
