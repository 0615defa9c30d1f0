"""``orthoglide simulate --closure elastic|rigid``: default elastic, recorded in the file and the JSON."""

import json
import math

import numpy as np
import pinocchio as pin

from orthoglide_pin.cli import main
from orthoglide_pin.machine.elastostatics import ElastostaticModel
from orthoglide_pin.machine.geometry import load_geometry
from orthoglide_pin.machine.pss import PSSModel
from orthoglide_pin.study.measurements import read_readings_file

TILT = "axis_tilt_deg: [[0.1, 0], [0, 0], [0, 0]]\n"


def simulate(capsys, tmp_path, name, *argv):
    out_file = tmp_path / f"{name}.csv"
    code = main(["simulate", "--json", "--out", str(out_file), *map(str, argv)])
    out, err = capsys.readouterr()
    assert code == 0, err
    return json.loads(out), out_file


def test_default_is_elastic_and_every_output_says_so(capsys, tmp_path):
    data, path = simulate(capsys, tmp_path, "default")
    assert data["closure"] == "elastic"
    text = path.read_text()
    assert "# closure: elastic\n" in text and "elastic closure" in text  # the header key and the source line
    assert read_readings_file(path).header["closure"] == "elastic"
    rigid, path = simulate(capsys, tmp_path, "rigid", "--closure", "rigid")
    assert rigid["closure"] == "rigid" and "# closure: rigid\n" in path.read_text()
    assert main(["simulate", "--out", str(tmp_path / "t.csv")]) == 0
    out = capsys.readouterr().out
    assert "(full model, elastic closure)" in out.splitlines()[0] and "largest elastic closure residual" in out


def test_prototype_elastic_equals_rigid(capsys, tmp_path):
    for flags in ((), ("--bar-radius", 5)):
        elastic, _ = simulate(capsys, tmp_path, "e", *flags, "--force")
        rigid, _ = simulate(capsys, tmp_path, "r", "--closure", "rigid", *flags, "--force")
        e, r = np.array(list(elastic["readings_mm"].values())), np.array(list(rigid["readings_mm"].values()))
        assert np.max(np.abs(e - r)) < 1e-9  # mm: 1e-12 m


def _midline_reading_by_hand(model: ElastostaticModel, geometry, leg: int, direction: int, tcp_axis_value: float) -> float:
    """One reading (gauge at the middle of the leg at Zero, posture: the TCP moved along the leg's axis),
    from the elastostatic equilibria's B and C frames directly."""
    nominal = PSSModel.from_geometry(geometry.nominal())
    ends = []
    for stroke in (0.0, tcp_axis_value):
        p = np.zeros(3)
        p[leg] = stroke
        result = model.solve(nominal.inverse_kinematics(p))
        data = model.model.createData()
        pin.framesForwardKinematics(model.model, data, np.asarray(result.q))
        name = "xyz"[leg]
        ends.append((data.oMf[model.frame_id(f"{name}_B")].translation.copy(), data.oMf[model.frame_id(f"{name}_C")].translation.copy()))
    (B0, C0), (B, C) = ends
    plane = 0.5 * (B0[leg] + C0[leg])

    def crossing(B, C):
        return (B + (plane - B[leg]) / (C[leg] - B[leg]) * (C - B))[direction]

    return crossing(B, C) - crossing(B0, C0)


def test_over_constrained_elastic_readings_are_the_equilibria_and_differ_from_rigid(capsys, tmp_path):
    geometry_file = tmp_path / "tilt.yaml"
    geometry_file.write_text(TILT)
    elastic, path = simulate(capsys, tmp_path, "e", "--geometry", geometry_file)
    rigid, _ = simulate(capsys, tmp_path, "r", "--geometry", geometry_file, "--closure", "rigid")
    assert elastic["closure_residual_mm"] < 1e-9 and rigid["closure_residual_mm"] > 0.01  # closed vs least squares
    geometry = load_geometry(geometry_file)
    model = ElastostaticModel(geometry)
    for name in ("xy+", "zx-", "yz+"):
        leg, direction = "xyz".index(name[1]), "xyz".index(name[0])
        stroke = geometry.rho_max if name.endswith("+") else geometry.rho_min
        expected = _midline_reading_by_hand(model, geometry, leg, direction, stroke) * 1e3
        assert math.isclose(elastic["readings_mm"][name], expected, abs_tol=1e-9)
    gap = max(abs(elastic["readings_mm"][k] - rigid["readings_mm"][k]) for k in elastic["readings_mm"])
    assert gap > 1e-3  # mm; measured 0.011
    # calibrate reads a file with the closure header key
    code = main(["calibrate", str(path), "--geometry", str(geometry_file), "--json"])
    out, err = capsys.readouterr()
    assert code == 0, err
    assert json.loads(out)


def test_a_bad_closure_header_is_one_line(capsys, tmp_path):
    _, path = simulate(capsys, tmp_path, "e")
    path.write_text(path.read_text().replace("# closure: elastic", "# closure: soft"))
    assert main(["calibrate", str(path)]) == 1
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "'soft' is not a closure" in err
