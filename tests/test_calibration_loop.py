"""Closing the calibration loop: std of the estimates, the readings header, the calibrated file."""

import json

import numpy as np
import pytest

from orthoglide_pin.cli import main
from orthoglide_pin.machine.gauges import READINGS, full_model_readings
from orthoglide_pin.machine.geometry import PROTOTYPE, SIX_PARAMETERS, load_geometry
from orthoglide_pin.machine.pss import PSSModel
from orthoglide_pin.study.identification import identify_nonlinear
from orthoglide_pin.study.measurement_model import MeasurementModel, MeasurementModelError, parse_header
from orthoglide_pin.study.measurements import read_readings_file, write_readings

from .utils import finite_difference

TRUTH = {"drho_mm": [0.3, -0.2, 0.1], "dL_mm": [0.1, 0.4, -0.2]}


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def write_truth(tmp_path, extra: str = ""):
    path = tmp_path / "truth.yaml"
    path.write_text(f"drho_mm: {TRUTH['drho_mm']}\ndL_mm: {TRUTH['dL_mm']}\n{extra}")
    return path


def raw_noise_to_readings(raw_max_min: np.ndarray, raw_zero: np.ndarray) -> np.ndarray:
    """Readings noise built by hand from the physical experiment: the gauge ``<dir><leg>``
    has one Zero reading, shared by its ``+`` and ``-`` readings (independent of the
    package's ExperimentDesign)."""
    gauges = sorted({name[:2] for name in READINGS})
    out = np.empty((raw_max_min.shape[0], len(READINGS)))
    for k, name in enumerate(READINGS):
        out[:, k] = raw_max_min[:, k] - raw_zero[:, gauges.index(name[:2])]
    return out


def tcp_of_postures(capsys, geometry_file) -> np.ndarray:
    code, out, err = run(capsys, "postures", "--geometry", geometry_file, "--json")
    assert code == 0, err
    return np.array([p["tcp_mm"] for p in json.loads(out)["postures"]])


# ---- uncertainty ---------------------------------------------------------------------


def test_printed_std_matches_a_monte_carlo_of_the_linearised_estimator(capsys, tmp_path):
    """Noise made by hand from raw gauge readings, propagated through a finite-difference
    Jacobian of the full model: the sample spread of the estimates, of drho_i - dL_i and
    the sample correlation match what calibrate prints (4000 trials: std to ~1.1 %)."""
    truth = write_truth(tmp_path)
    readings = tmp_path / "r.csv"
    assert run(capsys, "simulate", "--geometry", truth, "--out", readings)[0] == 0
    code, out, err = run(capsys, "calibrate", readings, "--sigma", 0.02, "--json")
    assert code == 0, err
    data = json.loads(out)
    geometry = load_geometry(truth)

    def readings_of(theta):
        g = geometry
        for name, value in zip(SIX_PARAMETERS, theta):
            g = g.with_parameter(name, g.parameter(name) + value * 1e-3)
        return full_model_readings(g).readings * 1e3

    J = finite_difference(readings_of, np.zeros(6), 1e-3)  # mm per mm
    rng = np.random.default_rng(7)
    n, sigma = 4000, 0.02
    noise = raw_noise_to_readings(rng.normal(0, sigma, (n, 12)), rng.normal(0, sigma, (n, 6)))
    estimates = noise @ np.linalg.pinv(J).T
    sample = estimates.std(axis=0, ddof=1)
    printed = np.array([data["std_mm"][name] for name in SIX_PARAMETERS])
    np.testing.assert_allclose(sample, printed, rtol=0.05)
    for k, leg in enumerate("xyz"):
        difference = estimates[:, k] - estimates[:, 3 + k]
        row = next(d for d in data["differences"] if d["name"] == f"drho_{leg} - dL_{leg}")
        assert difference.std(ddof=1) == pytest.approx(row["std_mm"], rel=0.05)
        assert row["std_mm"] < 0.1 * printed[k]  # well determined where each alone is not
    np.testing.assert_allclose(np.corrcoef(estimates.T), data["correlation"]["matrix"], atol=0.05)


def test_printed_std_matches_the_spread_of_the_nonlinear_fit(capsys, tmp_path):
    """The package's own nonlinear fit (PSS model, 120 noisy experiments): sample std
    against the printed one; relative standard error 6.5 %, tolerance 30 % (4.6 of them)."""
    truth = write_truth(tmp_path)
    readings = tmp_path / "r.csv"
    assert run(capsys, "simulate", "--geometry", truth, "--out", readings)[0] == 0
    code, out, err = run(capsys, "calibrate", readings, "--model", "pss", "--sigma", 0.01, "--json")
    assert code == 0, err
    printed = json.loads(out)["std_mm"]
    clean = read_readings_file(readings).readings
    rng = np.random.default_rng(3)
    n = 120
    noise = raw_noise_to_readings(rng.normal(0, 1e-5, (n, 12)), rng.normal(0, 1e-5, (n, 6)))
    fits = np.array([list(identify_nonlinear(clean + e, "all", model="pss", tolerance=1e-10).parameters.values()) for e in noise])
    sample = fits.std(axis=0, ddof=1) * 1e3
    np.testing.assert_allclose(sample, [printed[name] for name in SIX_PARAMETERS], rtol=0.30)


def test_an_estimate_smaller_than_its_std_says_so(capsys, tmp_path):
    truth = write_truth(tmp_path)
    readings = tmp_path / "r.csv"
    run(capsys, "simulate", "--geometry", truth, "--out", readings)
    code, out, _ = run(capsys, "calibrate", readings)
    assert code == 0
    assert "correction" in out and "calibrated (absolute)" in out
    rows = {}
    for line in out.splitlines():  # the first line starting with the name: the estimates table
        if line.split() and line.split()[0] in SIX_PARAMETERS:
            rows.setdefault(line.split()[0], line)
    # truth 0.3 .. 0.4 mm, std 0.73 mm: every one is flagged
    assert all("std larger than the correction" in rows[n] for n in SIX_PARAMETERS)
    data = json.loads(run(capsys, "calibrate", readings, "--sigma", 0.0001, "--json")[1])
    assert data["std_larger_than_estimate"] == []  # std 0.0073 mm: none flagged


def test_paper_experiment_1_suggests_the_set_that_works(capsys):
    code, _, err = run(capsys, "calibrate", "--paper-experiment", "1")
    assert code == 1 and "rank 5 < 6" in err and "--params rho" in err and len(err.strip().splitlines()) == 1
    code, out, err = run(capsys, "calibrate", "--paper-experiment", "1", "--params", "rho", "--json")
    assert code == 0, err


# ---- the measurement header ----------------------------------------------------------


def test_header_round_trip_and_unknown_keys(tmp_path):
    model = MeasurementModel("bar_surface", bar_radius=0.005, sigma=1e-5)
    path = tmp_path / "r.csv"
    write_readings(path, np.zeros(12), header=model.header(PROTOTYPE, "a test"))
    back = read_readings_file(path)
    assert back.measurement == MeasurementModel("bar_surface", 0.005, 0.5, PROTOTYPE.rho_max, PROTOTYPE.rho_min, 1e-5)
    assert back.header["source"] == "a test"
    with pytest.raises(MeasurementModelError, match="unknown header key 'gauge_force'"):
        parse_header(["# gauge_force: 2"])
    assert parse_header(["# gauge_force_n: 2"])[0] == MeasurementModel(gauge_force=2.0)
    with pytest.raises(MeasurementModelError, match="gauge force 2 N: its bias is modelled for the paper's twelve midline"):
        parse_header(["# gauge_force_n: 2", "# gauge_fraction: 0.3"])
    assert parse_header(["# gauge_force_n: 0"])[0] == MeasurementModel()
    with pytest.raises(MeasurementModelError, match="not a gauge model"):
        parse_header(["# gauge_model: laser"])
    assert parse_header(["# simulated by hand (free text: no key)"]) == (None, {})


@pytest.mark.parametrize(
    ("simulate_flags", "calibrate_flags", "message"),
    [
        (("--bar-radius", 5), ("--gauge-model", "midline"), "measured with bar_surface gauges"),
        (("--bar-radius", 5), ("--bar-radius", 4), "bar radius 5 mm"),
        ((), ("--bar-radius", 5), "measured with midline gauges"),
        (("--gauge-fraction", 0.25), ("--gauge-fraction", 0.5), "gauge fraction 0.25"),
        (("--sigma", 0.01), ("--sigma", 0.02), "contradicts the readings file's sigma_mm"),
    ],
)
def test_a_flag_contradicting_the_header_is_refused(capsys, tmp_path, simulate_flags, calibrate_flags, message):
    readings = tmp_path / "r.csv"
    assert run(capsys, "simulate", "--out", readings, *simulate_flags)[0] == 0
    written = tmp_path / "calibrated.yaml"
    code, out, err = run(capsys, "calibrate", readings, *calibrate_flags, "--write-geometry", written)
    assert code == 1 and message in err and len(err.strip().splitlines()) == 1 and out == ""
    assert not written.exists()


def test_readings_taken_at_other_strokes_are_refused(capsys, tmp_path):
    short = tmp_path / "short.yaml"
    short.write_text("rho_max_mm: 50\n")
    readings = tmp_path / "r.csv"
    assert run(capsys, "simulate", "--geometry", short, "--out", readings)[0] == 0
    code, _, err = run(capsys, "calibrate", readings)
    assert code == 1 and "strokes +50/-100 mm" in err


def test_the_reported_bias_of_bar_readings_fitted_as_midline_is_gone(capsys, tmp_path):
    """The issue's case: bar-surface readings (radius 5 mm) of drho_x = 0.5, dL_y = 0.6 came
    back as +0.734 / +0.811 when fitted as midline readings; now the header is used."""
    geometry = tmp_path / "m.yaml"
    geometry.write_text("drho_mm: [0.5, 0, 0]\ndL_mm: [0, 0.6, 0]\n")
    readings = tmp_path / "r.csv"
    assert run(capsys, "simulate", "--geometry", geometry, "--bar-radius", 5, "--out", readings)[0] == 0
    code, out, err = run(capsys, "calibrate", readings, "--json")
    assert code == 0, err
    data = json.loads(out)
    assert data["measurement"]["gauge_model"] == "bar_surface" and data["measurement"]["from_header"]
    expected = dict(zip(SIX_PARAMETERS, [0.5, 0, 0, 0, 0.6, 0]))
    for name, value in expected.items():
        assert data["parameters"][name] == pytest.approx(value, abs=1e-6)


# ---- the calibrated machine file -----------------------------------------------------


@pytest.mark.parametrize("gauges", [(), ("--bar-radius", 5), ("--gauge-fraction", 0.25)], ids=["midline", "bar", "quarter"])
def test_calibrated_file_reproduces_the_true_tcps(capsys, tmp_path, gauges):
    """simulate -> calibrate --write-geometry -> postures: the true machine's TCPs to 1e-6 mm
    (noise-free), starting from a geometry file that is not the truth."""
    truth = write_truth(tmp_path)
    start = tmp_path / "start.yaml"
    start.write_text("drho_mm: [0.2, 0, 0]\n")
    readings = tmp_path / "r.csv"
    assert run(capsys, "simulate", "--geometry", truth, "--out", readings, *gauges)[0] == 0
    calibrated = tmp_path / "calibrated.yaml"
    code, out, err = run(capsys, "calibrate", readings, "--geometry", start, "--write-geometry", calibrated, "--json")
    assert code == 0, err
    data = json.loads(out)
    # the absolute value is start + correction, under its own name
    assert data["absolute"]["drho_x"] == pytest.approx(0.3, abs=1e-6) and data["corrections"]["drho_x"] == pytest.approx(0.1, abs=1e-6)
    text = calibrated.read_text()
    assert (
        "# source readings:" in text
        and "# residual rms:" in text
        and "std" in text
        and "drho_x: +0.200000 +0.100000 = +0.300000 mm" in text
    )
    np.testing.assert_allclose(tcp_of_postures(capsys, calibrated), tcp_of_postures(capsys, truth), atol=1e-6)


def test_noisy_calibrated_file_is_within_its_own_std(capsys, tmp_path):
    """With noise, each posture's TCP of the calibrated file lies within 4 std of the true
    one, the std propagated from the printed covariance through eq. (5)."""
    truth = write_truth(tmp_path)
    readings = tmp_path / "r.csv"
    assert run(capsys, "simulate", "--geometry", truth, "--sigma", 0.01, "--seed", 5, "--out", readings)[0] == 0
    calibrated = tmp_path / "calibrated.yaml"
    code, out, err = run(capsys, "calibrate", readings, "--write-geometry", calibrated, "--json")
    assert code == 0, err
    data = json.loads(out)
    std = np.array([data["std_mm"][n] for n in SIX_PARAMETERS])
    V = np.array(data["correlation"]["matrix"]) * np.outer(std, std)
    geometry = load_geometry(calibrated)
    pss = PSSModel.from_geometry(geometry)
    errors = tcp_of_postures(capsys, calibrated) - tcp_of_postures(capsys, truth)
    code, out, _ = run(capsys, "postures", "--geometry", calibrated, "--json")
    for error, posture in zip(errors, json.loads(out)["postures"]):
        rho = np.array(posture["rho_mm"]) * 1e-3
        J = np.hstack(pss.jacobians(pss.direct_kinematics(rho), rho))
        tcp_std = np.sqrt(np.diag(J @ V @ J.T))
        assert np.all(np.abs(error) <= 4 * tcp_std + 1e-9), (posture["name"], error, tcp_std)
    assert np.max(np.abs(errors)) > 1e-4  # the noise did move the estimate


def test_existing_calibrated_file_is_not_overwritten(capsys, tmp_path):
    readings = tmp_path / "r.csv"
    run(capsys, "simulate", "--out", readings)
    target = tmp_path / "calibrated.yaml"
    target.write_text("mine: keep\n")
    code, out, err = run(capsys, "calibrate", readings, "--write-geometry", target)
    assert code == 1 and "refusing to overwrite" in err and len(err.strip().splitlines()) == 1
    assert target.read_text() == "mine: keep\n"
    code, _, err = run(capsys, "calibrate", readings, "--write-geometry", target, "--force")
    assert code == 0, err
    assert load_geometry(target) == PROTOTYPE.replace(drho=load_geometry(target).drho, dL=load_geometry(target).dL)
