"""Every report section on its own, on a small case, against an independent computation."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from orthoglide_pin import PROTOTYPE
from orthoglide_pin.machine.gauges import full_model_readings
from orthoglide_pin.machine.geometry import ERROR_PARAMETERS, PARAMETERS, SIX_PARAMETERS, from_boundary, load_geometry
from orthoglide_pin.machine.postures import POSTURES, commanded_actuators
from orthoglide_pin.machine.pss import PSSModel
from orthoglide_pin.report.section import ReportContext, Section
from orthoglide_pin.report.sections import (
    geometry,
    monte_carlo,
    paper_figures,
    paper_identification,
    postures,
    precision,
    sensitivity,
    validation,
    viewer,
)
from orthoglide_pin.report.settings import QUICK, ReportSettings
from orthoglide_pin.study.covariance import sample_reading_noise
from orthoglide_pin.study.paper_data import difference_matrix, experiment_differences, experiment_readings
from orthoglide_pin.study.sensitivity import analytic_jacobian

#: Six parameters and one error parameter off the prototype: nothing cancels by symmetry.
GEOMETRY = PROTOTYPE.replace(drho=(1e-3, -0.5e-3, 0.2e-3), dL=(0.3e-3, 0.0, -0.7e-3))
TINY = ReportSettings(samples=1, grid=2, workspace_grid=3, monte_carlo_trials=40, viewer=False)
_D = np.hstack([np.eye(3), -np.eye(3)])


@pytest.fixture
def context(tmp_path):
    return ReportContext(geometry=GEOMETRY, sigma_mm=0.01, folder=tmp_path)


def _check_record(section: Section, folder) -> None:
    assert section.title and section.markdown.strip()
    assert not re.match(r"#|\d+\.", section.title)  # the report numbers the headings
    for name in section.figures:
        assert (folder / name).stat().st_size > 0
        assert f"({name})" in section.markdown


def _empirical_std_mm(J: np.ndarray, sigma_mm: float, rng, combine: np.ndarray | None = None, n: int = 20000) -> np.ndarray:
    """Std of least-squares estimates [mm] over sampled correlated noise (eq. 14), not eq. (12)."""
    noise_mm = sample_reading_noise(rng, sigma_mm, n)
    estimates = noise_mm @ np.linalg.pinv(J).T
    if combine is not None:
        estimates = estimates @ combine.T
    return estimates.std(axis=0, ddof=1)


def test_geometry_section_yaml_reads_back_as_the_same_geometry(context, tmp_path):
    g = GEOMETRY.with_parameter("axis_tilt_y_b", from_boundary("axis_tilt_y_b", 0.2))
    s = geometry.section(ReportContext(g, 0.01, tmp_path), TINY)
    _check_record(s, tmp_path)
    yaml_text = s.markdown.split("```")[1]
    (tmp_path / "g.yaml").write_text(yaml_text)
    again = load_geometry(tmp_path / "g.yaml")
    for name in PARAMETERS:
        assert again.parameter(name) == pytest.approx(g.parameter(name), abs=1e-12)
    assert s.data["geometry"]["axis_tilt_y_b"] == pytest.approx(0.2)
    assert s.data["geometry"]["drho_x"] == pytest.approx(1.0)  # mm
    assert s.data["geometry"]["L_mm"] == pytest.approx(g.L * 1e3)


def test_postures_section_tcp_equals_the_pss_model_and_rho_the_commands(context, tmp_path):
    s = postures.section(context, TINY)
    _check_record(s, tmp_path)
    records = s.data["postures"]
    assert [r["name"] for r in records] == list(POSTURES)
    pss = PSSModel.from_geometry(GEOMETRY)  # the paper's closed-form model: a second formulation
    for r in records:
        rho = commanded_actuators(GEOMETRY, r["name"])
        np.testing.assert_allclose(r["rho_mm"], rho * 1e3, atol=1e-12)
        np.testing.assert_allclose(r["tcp_mm"], pss.direct_kinematics(rho) * 1e3, atol=1e-9)
        assert r["closure_residual_mm"] < 1e-9
    assert s.markdown.count("\n| ") == 1 + len(POSTURES)
    assert s.data["postures_closure"] == "elastic" and "elastostatic closure" in s.markdown


def test_postures_section_closes_an_over_constrained_machine_by_the_chosen_closure(tmp_path):
    tilted = GEOMETRY.with_parameter("axis_tilt_x_a", from_boundary("axis_tilt_x_a", 0.1))  # 0.1 deg out of the leg plane
    context = ReportContext(tilted, 0.01, tmp_path)
    by = {c: postures.section(context, ReportSettings(**{**TINY.__dict__, "closure": c})) for c in ("elastic", "rigid")}
    for closure, s in by.items():
        assert s.data["postures_closure"] == closure
    elastic, rigid = (by[c].data["postures"] for c in ("elastic", "rigid"))
    model = context.machine.elastostatics  # the equilibrium itself, solved here from the commands
    for e, r in zip(elastic, rigid):
        assert e["exact_closure"] and e["closure_residual_mm"] < 1e-9  # closed by deforming
        assert not r["exact_closure"] and r["closure_residual_mm"] > 1e-3  # least squares
        rho = commanded_actuators(tilted, e["name"])
        np.testing.assert_allclose(e["tcp_mm"], model.solve(rho).tcp * 1e3, atol=1e-9)


def test_validation_section_reading_changes_follow_the_implicit_jacobian(context, tmp_path):
    # the rigid closure, as the reading Jacobian below (the elastic one: the next test)
    s = validation.section(context, ReportSettings(**{**TINY.__dict__, "closure": "rigid"}))
    assert s.data["model_validation_closure"] == "rigid"
    _check_record(s, tmp_path)
    assert s.data["six_parameters"]["max_tcp_difference_mm"] < 1e-9
    assert s.data["six_parameters"]["geometries"] == 2
    maps = s.data["workspace_difference_mm"]
    six_map, tilt_map = maps.values()
    assert six_map["max"] < 1e-9 and tilt_map["max"] > 1e-3
    np.testing.assert_allclose(six_map["grid_mm"], np.linspace(GEOMETRY.rho_min, GEOMETRY.rho_max, 3) * 1e3)
    # the reading change of one error parameter, to first order: the column of the exact
    # reading Jacobian (implicit function theorem) times the magnitude
    from orthoglide_pin.study.sensitivity import ReadingSensitivity

    J = ReadingSensitivity(GEOMETRY).jacobian(ERROR_PARAMETERS)
    rows = s.data["beyond_assumptions"]
    assert len(rows) == 3 * len(ERROR_PARAMETERS)
    for r in rows:
        if r["magnitude"] != 0.1:
            continue
        column = J[:, ERROR_PARAMETERS.index(r["parameter"])]
        first_order_mm = np.max(np.abs(column)) * from_boundary(r["parameter"], 0.1) * 1e3
        assert r["max_reading_change_mm"] == pytest.approx(first_order_mm, rel=1e-2), r["parameter"]
    assert s.markdown.count("\n| ") == 1 + len(ERROR_PARAMETERS)  # header + one row at 0.1 per parameter


def test_validation_section_elastic_by_default(context, tmp_path):
    """The elastic closure (the default) equals the rigid one where the loops close (the six
    parameters, the axis offsets, ...) and differs where they cannot (a rigid misfit)."""
    assert TINY.closure == "elastic"
    elastic = validation.section(context, TINY)
    _check_record(elastic, tmp_path)
    rigid = validation.section(context, ReportSettings(**{**TINY.__dict__, "closure": "rigid"}))
    assert elastic.data["model_validation_closure"] == "elastic" and "elastostatic equilibrium" in elastic.markdown
    assert elastic.data["six_parameters"]["max_tcp_difference_mm"] < 1e-9
    pairs = list(zip(elastic.data["beyond_assumptions"], rigid.data["beyond_assumptions"]))
    for e, r in pairs:
        assert e["parameter"] == r["parameter"] and e["closure_residual_mm"] == r["closure_residual_mm"]  # the rigid misfit
        if r["closure_residual_mm"] < 1e-9:
            assert abs(e["max_tcp_difference_mm"] - r["max_tcp_difference_mm"]) < 1e-9
            assert abs(e["max_reading_change_mm"] - r["max_reading_change_mm"]) < 1e-9
        else:
            assert abs(e["max_tcp_difference_mm"] - r["max_tcp_difference_mm"]) > 1e-3 * r["max_tcp_difference_mm"], e["parameter"]
    closing = [e["parameter"] for e, _ in pairs if e["closure_residual_mm"] < 1e-9]
    assert "axis_offset_x_a" in closing and "axis_tilt_x_a" not in closing


@pytest.mark.parametrize("closure", ["elastic", "rigid"])
def test_sensitivity_section_against_finite_differences_and_sampled_noise(context, tmp_path, rng, closure):
    from orthoglide_pin.study.elastic_sensitivity import ElasticReadingSensitivity

    s = sensitivity.section(context, ReportSettings(**{**TINY.__dict__, "closure": closure}))
    _check_record(s, tmp_path)
    assert s.data["sensitivity"]["closure"] == closure and f"{closure} closure" in s.markdown.replace("elastostatic", "elastic")
    J = np.array(s.data["sensitivity"]["jacobian_mm_per_unit"])
    names = s.data["sensitivity"]["parameters"]
    step = 1e-3  # mm or deg

    def readings(g):  # the closure's own readings, solved in full (no Jacobian involved)
        return ElasticReadingSensitivity(g).readings() if closure == "elastic" else full_model_readings(g).readings

    for name in ("dL_y", "drho_z", "axis_tilt_x_a", "bar_diff_z"):
        plus = readings(GEOMETRY.with_parameter(name, GEOMETRY.parameter(name) + from_boundary(name, step)))
        minus = readings(GEOMETRY.with_parameter(name, GEOMETRY.parameter(name) - from_boundary(name, step)))
        np.testing.assert_allclose(J[:, names.index(name)], (plus - minus) * 1e3 / (2 * step), atol=1e-6, err_msg=name)
    six = s.data["identifiability"]["all (six)"]
    assert six["rank"] == 6
    J6 = J[:, [names.index(n) for n in SIX_PARAMETERS]]
    sv = np.linalg.svd(J6, compute_uv=False)
    np.testing.assert_allclose(six["singular_values"], sv, rtol=1e-10)
    assert six["condition_number"] == pytest.approx(sv[0] / sv[-1], rel=1e-10)
    empirical = _empirical_std_mm(J6, 0.01, rng)
    np.testing.assert_allclose([six["std"][n] for n in SIX_PARAMETERS], empirical, rtol=0.03)  # 6 standard errors
    assert s.data["identifiability"]["extended (30)"]["rank"] < 30
    assert s.data["identifiability"]["extended (30)"]["unidentifiable_directions"]


def test_precision_section_is_linear_in_sigma_and_matches_sampled_noise(context, tmp_path, rng):
    s = precision.section(context, TINY)
    _check_record(s, tmp_path)
    curves = s.data["std_vs_sigma"]
    sigmas = np.array(curves["sigma_mm"])
    assert sigmas[0] == pytest.approx(1e-3) and sigmas[-1] == pytest.approx(0.1)
    J6 = analytic_jacobian(GEOMETRY)
    k = int(np.argmin(np.abs(sigmas - 0.01)))
    empirical = _empirical_std_mm(J6, sigmas[k], rng)
    difference = _empirical_std_mm(J6, sigmas[k], rng, combine=_D)
    expected = {"drho_x": empirical[0], "dL_x": empirical[3], "drho_x - dL_x": difference[0]}
    for name, value in expected.items():
        per_sigma = np.array(curves[name]) / sigmas
        np.testing.assert_allclose(per_sigma, per_sigma[0], rtol=1e-12)
        assert curves[name][k] == pytest.approx(value, rel=0.03), name


def test_paper_identification_section_linear_is_the_pseudoinverse_and_nonlinear_no_worse(context, tmp_path):
    s = paper_identification.section(context, TINY)
    _check_record(s, tmp_path)
    records = s.data["paper_identification"]
    J = analytic_jacobian(GEOMETRY.nominal())
    y2 = experiment_readings(2) * 1e-3
    x, *_ = np.linalg.lstsq(J, y2, rcond=None)
    r = records["2:all:linear"]
    np.testing.assert_allclose([r["parameters_mm"][n] for n in SIX_PARAMETERS], x * 1e3, atol=1e-9)
    assert r["residual_rms_mm_after"] == pytest.approx(math.sqrt(np.mean((y2 - J @ x) ** 2)) * 1e3, rel=1e-9)
    assert r["residual_rms_mm_before"] == pytest.approx(math.sqrt(np.mean(y2**2)) * 1e3, rel=1e-9)
    y1 = experiment_differences(1) * 1e-3
    A = difference_matrix() @ J[:, :3]
    x1, *_ = np.linalg.lstsq(A, y1, rcond=None)
    np.testing.assert_allclose(list(records["1:rho:linear"]["parameters_mm"].values()), x1 * 1e3, atol=1e-9)
    # the nonlinear fit minimises the full model's residual: no worse there than the linear estimate,
    # and its reported rms is the full model's at its estimate
    linear_geometry = GEOMETRY.nominal().replace(drho=tuple(x[:3]), dL=tuple(x[3:]))
    linear_rms_full = math.sqrt(np.mean((y2 - full_model_readings(linear_geometry).readings) ** 2)) * 1e3
    nonlinear = records["2:all:nonlinear"]
    estimate = [nonlinear["parameters_mm"][n] * 1e-3 for n in SIX_PARAMETERS]
    fitted = GEOMETRY.nominal().replace(drho=tuple(estimate[:3]), dL=tuple(estimate[3:]))
    rms = math.sqrt(np.mean((y2 - full_model_readings(fitted).readings) ** 2)) * 1e3
    assert nonlinear["residual_rms_mm_after"] == pytest.approx(rms, rel=1e-9)
    assert rms <= linear_rms_full + 1e-12
    assert len(records) == 13 and s.markdown.count("\n| ") == 14


def test_monte_carlo_section_recovers_the_truth_without_noise_and_eq12_with_it(tmp_path):
    # 1e-9 mm of noise (amplified about 70 times by the ill-conditioned sums): estimate = truth,
    # which is drawn in +-1 mm
    quiet = monte_carlo.section(ReportContext(GEOMETRY, 1e-9, tmp_path), ReportSettings(monte_carlo_trials=3, viewer=False))
    assert np.max(np.abs(quiet.data["monte_carlo"]["mean_error_mm"])) < 1e-5
    s = monte_carlo.section(ReportContext(GEOMETRY, 0.01, tmp_path), TINY)
    _check_record(s, tmp_path)
    mc = s.data["monte_carlo"]
    n = mc["trials"]
    assert n == 40 and mc["labels"][6:] == ["drho_x - dL_x", "drho_y - dL_y", "drho_z - dL_z"]
    predicted = np.array(mc["predicted_std_mm"])
    empirical = np.concatenate(
        [_empirical_std_mm(analytic_jacobian(GEOMETRY.nominal()), 0.01, np.random.default_rng(1))]
        + [_empirical_std_mm(analytic_jacobian(GEOMETRY.nominal()), 0.01, np.random.default_rng(1), combine=_D)]
    )
    np.testing.assert_allclose(predicted, empirical, rtol=0.03)
    # 40 trials: the sample std has a relative standard error of 11 %; 4 of them
    ratio = np.array(mc["sample_std_mm"]) / predicted
    assert np.all(np.abs(ratio - 1) < 4 * mc["relative_standard_error"])
    assert np.all(np.abs(mc["mean_error_mm"]) < 4 * predicted / math.sqrt(n))


def test_paper_figures_section_reproduces_the_printed_angles(context, tmp_path):
    s = paper_figures.section(context, TINY)
    _check_record(s, tmp_path)
    s34 = s.data["paper"]["section_3_4"]
    # by hand: at XMax (XMin) the legs tilt by asin(rho_max / L) (asin(rho_min / L)), 60 (-100) mm over 310.25 mm;
    # the paper prints 11.0 and -18.7 (tests/test_paper.py: the print is off by 0.15 deg)
    assert s34["alpha_1_deg"] == pytest.approx(math.degrees(math.asin(60 / 310.25)), abs=1e-9)
    assert s34["alpha_2_deg"] == pytest.approx(math.degrees(math.asin(-100 / 310.25)), abs=1e-9)
    assert "| 11.0, -18.7 |" in s.markdown
    assert f"{s34['alpha_1_deg']:.2f}, {s34['alpha_2_deg']:.2f}" in s.markdown
    assert set(s.data["paper"]["table2_3"]) == {"2", "3"}


def test_viewer_section_is_left_out_without_the_viewer_and_writes_a_page_with_it(context, tmp_path):
    assert viewer.section(context, QUICK) is None
    assert list(tmp_path.iterdir()) == []
    s = viewer.section(context, ReportSettings(viewer=True))
    _check_record(s, tmp_path)
    page = (tmp_path / "postures.html").read_text()
    assert page.lstrip().lower().startswith("<!doctype html") or "<html" in page[:500].lower()
    assert "meshcat" in page.lower()


def _meshcat_children() -> list:
    import psutil

    return [c for c in psutil.Process().children(recursive=True) if "meshcat" in " ".join(c.cmdline())]


def test_the_viewer_section_takes_over_the_server_the_report_started_early(tmp_path):
    from orthoglide_pin.report.report import _early_meshcat_server

    with _early_meshcat_server(QUICK) as none:  # no viewer: no server
        assert none is None and _meshcat_children() == []
    with _early_meshcat_server(ReportSettings(viewer=True)) as process:
        context = ReportContext(GEOMETRY, 0.01, tmp_path, meshcat_process=process)
        viewer.section(context, ReportSettings(viewer=True))
        assert process.poll() is not None  # the section used this server and stopped it
        assert _meshcat_children() == []  # and started no other
    assert (tmp_path / "postures.html").is_file()


def test_the_early_server_is_stopped_when_a_section_fails():
    from orthoglide_pin.report.report import _early_meshcat_server

    with pytest.raises(RuntimeError), _early_meshcat_server(ReportSettings(viewer=True)) as process:
        assert process.poll() is None
        raise RuntimeError("a section failed")
    assert process.wait(timeout=10) is not None and _meshcat_children() == []
