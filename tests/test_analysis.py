"""Every analysis script's run(...) on a small case."""

import numpy as np
import pytest

from analysis import benchmark, identifiability, model_validation, monte_carlo, reproduce_paper


def test_reproduce_paper_run():
    result = reproduce_paper.run()
    assert set(result) == {"table1", "table2_3", "section_3_4"}
    assert result["section_3_4"]["rms_std_mm"] == pytest.approx(0.726, abs=0.002)


def test_model_validation_run():
    result = model_validation.run(samples=1, grid=2)
    assert result["six_parameters"]["max_tcp_difference_mm"] < 1e-9
    rows = {r["parameter"]: r for r in result["absorbed_by_calibration"]}
    # a tilt leaves about half of its signature after calibrating the six parameters
    tilt = rows["axis_tilt_x_a"]
    assert 0.3 < tilt["left_after_calibration_rms_mm_per_unit"] / tilt["readings_rms_mm_per_unit"] < 0.7


def test_identifiability_run():
    result = identifiability.run(budget=3)
    table = {(r["design"], r["set"]): r for r in result["table"]}
    paper = table[("paper (7 postures)", "six")]
    assert paper["rank"] == 6 and paper["max_std"] == pytest.approx(0.727, abs=0.001)
    # Fig. 4a alone (6 observations, X and Y legs against the XY plane) cannot identify the six
    assert table[("Fig. 4a two-gauge only", "six")]["rank"] < 6
    # intermediate postures make the actuator tilts much better conditioned
    with_mid = table[("paper + half strokes (13 postures)", "six+tilts")]
    assert with_mid["condition_number"] < table[("paper (7 postures)", "six+tilts")]["condition_number"] / 5
    assert len(result["greedy"]["choices"]) == 3


def test_monte_carlo_run_is_reproducible_whatever_the_jobs():
    one = monte_carlo.run(trials=4, jobs=1, seed=5, method="linear")
    two = monte_carlo.run(trials=4, jobs=2, seed=5, method="linear")
    np.testing.assert_array_equal(one["errors_mm"], two["errors_mm"])
    errors = np.array(one["errors_mm"])
    assert errors.shape == (4, 6)
    np.testing.assert_allclose(one["std_mm"], errors.std(axis=0, ddof=1), rtol=1e-12)
    np.testing.assert_allclose(one["bias_mm"], errors.mean(axis=0), rtol=1e-12)


def test_monte_carlo_batched_fit_is_reproducible_whatever_the_jobs_and_chunks():
    kwargs = dict(trials=7, seed=11, tilt_deg=0.05, method="nonlinear")
    one = monte_carlo.run(jobs=1, chunk=7, **kwargs)
    two = monte_carlo.run(jobs=2, chunk=3, **kwargs)
    np.testing.assert_array_equal(one["errors_mm"], two["errors_mm"])
    # Noise-free six-parameter machines: the fit recovers them (errors at rounding, mm).
    exact = monte_carlo.run(trials=3, seed=2, sigma_mm=1e-9, method="nonlinear")
    assert np.max(np.abs(exact["errors_mm"])) < 1e-6


def test_monte_carlo_refuses_bad_counts(capsys):
    with pytest.raises(SystemExit) as info:
        monte_carlo.main(["--trials", "1"])
    assert info.value.code == 2
    assert "--trials must be at least 2" in capsys.readouterr().err


def test_monte_carlo_fixed_tilt_biases_the_combinations():
    clean = monte_carlo.run(trials=20, seed=1, method="linear", sigma_mm=1e-4)
    tilted = monte_carlo.run(trials=20, seed=1, method="linear", sigma_mm=1e-4, fixed_tilt_deg=0.1)
    assert max(abs(b) for b in tilted["combination_bias_mm"]) > 10 * max(abs(b) for b in clean["combination_bias_mm"])


def test_benchmark_run(tmp_path):
    result = benchmark.run(geometries=2, repeat=1, trials=5, report="quick", report_folder=tmp_path)
    assert {"cpu", "cores", "pinocchio"} <= set(result["machine"])
    values = {r["what"]: r["value"] for r in result["rows"]}
    assert all(v > 0 for v in values.values())
    table = benchmark.format_table(result)
    assert all(r["what"] in table for r in result["rows"])


def test_benchmark_counts_the_distinct_machines_a_run_studies():
    from orthoglide_pin import PROTOTYPE, Machine
    from orthoglide_pin.machine.elastostatics import ElastostaticModel

    tilted = PROTOTYPE.with_parameter("axis_tilt_x_a", 1e-3)
    original = Machine.set_geometry
    with benchmark._machines_studied() as seen:
        machine = Machine(PROTOTYPE)
        for geometry in (tilted, PROTOTYPE, tilted):  # three moves, two geometries
            machine.set_geometry(geometry)
        elastic = ElastostaticModel(PROTOTYPE)
        elastic.set_geometry(tilted)
        elastic.set_geometry(tilted, factors=elastic.vjm.factors._replace(bar_bending=2.0))  # same geometry, other springs
    assert len(seen["rigid"]) == 2
    assert len(seen["elastic"]) == 3
    assert Machine.set_geometry is original  # the recorders are removed


def test_benchmark_closures_in_cpu_time(capsys):
    # The same geometries as run(): the iteration count matches the wall-clock row's.
    cpu = benchmark.closures_in_cpu_time(geometries=2, repeat=1)
    wall = benchmark.time_elastostatic(benchmark._cases(_error_geometries(2)), 1)
    assert cpu["elastostatic_iterations"] == wall["iterations"]
    assert all(v > 0 for v in cpu.values())
    assert benchmark.main(["--closures-cpu-time", "--geometries", "1", "--repeat", "1"]) == 0
    assert "elastostatic closure" in capsys.readouterr().out


def _error_geometries(n):
    import numpy as np

    rng = np.random.default_rng(0)
    benchmark.random_geometries(rng, n, errors=False)
    return benchmark.random_geometries(rng, n, errors=True)
