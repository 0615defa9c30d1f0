import json

import pytest

from orthoglide_pin import PROTOTYPE
from orthoglide_pin.cli import main
from orthoglide_pin.machine.urdf import generate_urdf


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_postures_json_is_one_object_with_units(capsys):
    code, out, err = run(capsys, "postures", "--json")
    assert code == 0 and err == ""
    data = json.loads(out)
    assert data["units"] == "mm"
    names = [p["name"] for p in data["postures"]]
    assert names == ["Zero", "XMax", "XMin", "YMax", "YMin", "ZMax", "ZMin"]
    xmax = data["postures"][1]
    assert xmax["rho_mm"][0] == pytest.approx(310.25 + 60.0)
    assert xmax["tcp_mm"] == pytest.approx([60.0, 0.0, 0.0], abs=1e-9)
    assert xmax["tcp_pss_mm"] == pytest.approx(xmax["tcp_mm"], abs=1e-9)
    for p in data["postures"]:
        assert p["closure_residual_mm"] < 1e-9
        assert isinstance(p["iterations"], int)


def test_postures_table_names_units(capsys):
    code, out, _ = run(capsys, "postures")
    assert code == 0
    assert "mm" in out.splitlines()[0] and "residual [mm]" in out
    assert len(out.splitlines()) == 9


def test_geometry_file_is_used(capsys, tmp_path):
    path = tmp_path / "g.yaml"
    path.write_text("drho_mm: [2, 0, 0]\n")
    code, out, _ = run(capsys, "postures", "--geometry", str(path), "--json")
    zero = json.loads(out)["postures"][0]
    # eq. (7), dp = (drho_x, 0, 0), to first order; second order: drho^2 / 2L = 0.0064 mm
    assert zero["tcp_mm"] == pytest.approx([2.0, 0.0, 0.0], abs=0.01)
    assert zero["tcp_mm"][0] != pytest.approx(0.0, abs=1.0)


@pytest.mark.parametrize(
    "content, fragment",
    [("L_mmm: 3\n", "unknown key"), ("L_mm: .nan\n", "not finite"), ("dL_mm: [1, 2]\n", "list of 3")],
)
def test_bad_geometry_file_is_one_line_and_exit_1(capsys, tmp_path, content, fragment):
    path = tmp_path / "g.yaml"
    path.write_text(content)
    code, out, err = run(capsys, "postures", "--geometry", str(path))
    assert code == 1 and out == ""
    assert len(err.strip().splitlines()) == 1 and fragment in err


def test_urdf_command_writes_and_refuses_to_overwrite(capsys, tmp_path):
    code, out, _ = run(capsys, "urdf", "--out", str(tmp_path))
    assert code == 0
    assert (tmp_path / "orthoglide.urdf").read_text() == generate_urdf(PROTOTYPE)
    (tmp_path / "orthoglide.urdf").write_text("keep me")
    code, _, err = run(capsys, "urdf", "--out", str(tmp_path))
    assert code == 1 and "refusing to overwrite" in err
    assert (tmp_path / "orthoglide.urdf").read_text() == "keep me"
    assert run(capsys, "urdf", "--out", str(tmp_path), "--force")[0] == 0
