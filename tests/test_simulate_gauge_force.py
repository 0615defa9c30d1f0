"""``orthoglide simulate --gauge-force N``: readings biased by the legs' elastostatic yield."""

import json

import numpy as np
import pinocchio as pin
import pytest

from orthoglide_pin import PROTOTYPE
from orthoglide_pin.cli import main
from orthoglide_pin.machine.elastostatics import ElastostaticModel, make_loads
from orthoglide_pin.machine.gauges import READINGS
from orthoglide_pin.machine.postures import commanded_actuators
from orthoglide_pin.study.gauge_force import contact_fractions, gauge_force_bias
from orthoglide_pin.study.measurements import read_readings_file


def simulate(capsys, tmp_path, force):
    out = tmp_path / f"r{force}.csv"
    code = main(["simulate", "--out", str(out), "--gauge-force", str(force), "--json"])
    text, err = capsys.readouterr()
    assert code == 0 and err == ""
    data = json.loads(text)
    assert data["gauge_force_n"] == force
    return np.array([data["readings_mm"][n] for n in READINGS]) * 1e-3, out


@pytest.fixture(scope="module")
def study():
    return {row.reading: row.bias_m[0] for row in gauge_force_bias(PROTOTYPE, 1.0)}


def test_simulated_bias_is_the_study_bias_and_scales_with_the_force(capsys, tmp_path, study):
    rigid, _ = simulate(capsys, tmp_path, 0.0)
    one, path = simulate(capsys, tmp_path, 1.0)
    two, _ = simulate(capsys, tmp_path, 2.0)
    np.testing.assert_allclose(one - rigid, [study[n] for n in READINGS], rtol=1e-9, atol=1e-15)
    np.testing.assert_allclose(two - rigid, 2.0 * (one - rigid), rtol=1e-6)
    assert np.all(np.abs(one - rigid) > 0.5e-6)  # 0.75 to 2.74 um per N
    assert "# gauge_force_n: 1" in path.read_text().splitlines()
    assert read_readings_file(path).measurement.gauge_force == 1.0


def _nonlinear_yield(model, posture, node, direction, force):
    """Displacement [m] of bar 1's node of the Y leg along ``direction`` under a finite point force."""
    rho = commanded_actuators(PROTOTYPE, posture)
    frame = f"y_bar1_node{node}"
    data = model.model.createData()
    moved = []
    for f in (0.0, force):
        push = np.zeros(3)
        push[direction] = f
        r = model.solve(rho, make_loads(point_forces=[(frame, push)]))
        pin.framesForwardKinematics(model.model, data, r.q)
        moved.append(data.oMf[model.frame_id(frame)].translation[direction])
    return moved[1] - moved[0]


def test_the_bias_is_that_of_the_nonlinear_equilibrium_and_linear_in_the_force(study):
    # xy+: the x reading on the Y leg, YMax minus Zero; finite forces, full (nonlinear) equilibrium
    fractions = contact_fractions(PROTOTYPE)
    nodes = tuple(sorted(fractions.values()))
    model = ElastostaticModel(PROTOTYPE, bar_nodes=nodes)
    node = {k: nodes.index(v) + 1 for k, v in fractions.items()}
    bias = {f: _nonlinear_yield(model, "YMax", node["Max"], 0, f) - _nonlinear_yield(model, "Zero", node["Zero"], 0, f) for f in (1.0, 2.0)}
    # The geometric nonlinearity: 2.6e-5 of the bias at 1 N (measured), and second order
    # in the force (its part beyond the linearised bias grows as F^2: ratio 4.0002 measured).
    assert bias[1.0] == pytest.approx(study["xy+"], rel=1e-4)
    assert (bias[2.0] - 2.0 * study["xy+"]) / (bias[1.0] - study["xy+"]) == pytest.approx(4.0, rel=1e-2)


@pytest.mark.parametrize("argv", [["--gauge-force", "-1"], ["--gauge-force", "1", "--gauge-fraction", "0.3"], ["--gauge-force", "nan"]])
def test_bad_gauge_force_is_one_line(capsys, tmp_path, argv):
    code = main(["simulate", "--out", str(tmp_path / "r.csv"), *argv])
    out, err = capsys.readouterr()
    assert code == 1 and len(err.strip().splitlines()) == 1 and "gauge force" in err
    assert not (tmp_path / "r.csv").exists()


def test_calibrate_accepts_a_gauge_force_and_says_the_rigid_fit_does_not_model_it(capsys, tmp_path):
    _, path = simulate(capsys, tmp_path, 1.0)
    code = main(["calibrate", str(path), "--sigma", "0.001", "--closure", "rigid"])
    out, err = capsys.readouterr()
    assert code == 0, err
    assert "gauge force: its bias on the readings is not modelled by this fit" in out
    code = main(["calibrate", str(path), "--sigma", "0.001", "--closure", "rigid", "--json"])
    data = json.loads(capsys.readouterr().out)
    assert data["measurement"]["gauge_force_n"] == 1.0
