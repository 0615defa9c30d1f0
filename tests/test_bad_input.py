"""Issue 11 items 5, 6, 8-11: crashes and silent misreads of bad input, each now a clear error.

Every CLI failure here must be exactly one line on stderr starting ``orthoglide: error:``
(or one JSON object with ``--json``), exit code 1, and leave the input file unchanged.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from orthoglide_pin import PROTOTYPE
from orthoglide_pin.cli import main
from orthoglide_pin.errors import ActuatorRangeError, GeometryError, OrthoglideError, UnreachableError
from orthoglide_pin.machine.gauges import READINGS
from orthoglide_pin.machine.geometry import MAX_ERROR_ANGLE, load_geometry
from orthoglide_pin.machine.pss import PSSModel
from orthoglide_pin.study.measurements import MeasurementError, parse_readings, read_readings


def run(capsys, *args) -> tuple[int, str, str]:
    code = main([str(a) for a in args])
    out, err = capsys.readouterr()
    return code, out, err


def one_error_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("orthoglide: error: "), err
    assert "Traceback" not in err
    return lines[0]


def readings_csv(values_mm, bom: bool = False) -> str:
    text = "reading,value_mm\n" + "".join(f"{n},{v}\n" for n, v in zip(READINGS, values_mm))
    return ("\ufeff" if bom else "") + text


# ---- item 5: unreachable postures ------------------------------------------------------
def test_direct_kinematics_names_the_first_posture_without_assembly():
    L = 0.25
    pss = PSSModel.from_geometry(PROTOTYPE.replace(L=L, rho_min=-0.1, rho_max=0.06))
    # By hand: with equal carriage coordinates a, |p - a e_i| = L for all i forces
    # p = (t, t, t) and 3 t^2 - 2 a t + a^2 - L^2 = 0, real iff 12 L^2 - 8 a^2 >= 0.
    for a in np.linspace(0.2, 0.33, 27):
        assert bool(pss.assembles(np.full(3, a))) == (12 * L**2 - 8 * a**2 >= 0), a
    rho = np.array([[0.25, 0.25, 0.25], [0.31, 0.31, 0.31], [0.25, 0.25, 0.25]])
    with pytest.raises(UnreachableError, match=r"\[310\.0, 310\.0, 310\.0\] mm \(posture 2 of 3; 1 unassembled\)"):
        pss.direct_kinematics(rho, check_limits=False)
    assert pss.assembles(rho).tolist() == [True, False, True]


def test_assembles_agrees_with_direct_kinematics_posture_by_posture(rng):
    pss = PSSModel.from_geometry(PROTOTYPE.replace(L=0.25))
    rho = rng.uniform(0.13, 0.32, (200, 3))
    expected = []
    for row in rho:
        try:
            p = pss.direct_kinematics(row, check_limits=False)
        except UnreachableError:
            expected.append(False)
            continue
        # and where it assembles, each leg has its length: eq. (2) holds
        a = row + np.asarray(pss.drho)
        for i in range(3):
            d = p.copy()
            d[i] -= a[i]
            assert np.linalg.norm(d) == pytest.approx(pss.leg_lengths[i], abs=1e-12)
        expected.append(True)
    assert pss.assembles(rho).tolist() == expected
    assert 0 < sum(expected) < len(expected)  # the draw covers both cases


def test_compare_leaves_out_the_unreachable_corners_and_says_so(capsys, tmp_path):
    geometry = tmp_path / "short.yaml"
    geometry.write_text("L_mm: 250\n")
    code, out, err = run(capsys, "compare", "--geometry", geometry, "--samples", 0, "--params", "axis_tilt_x_a", "--json")
    assert code == 0, err
    six = json.loads(out)["six_parameters"]
    # at least the corner rho = L + rho_max = 310 mm on all three axes: 12 L^2 < 8 a^2 (see above)
    assert six["unreachable_grid_points"] >= 1
    assert six["postures"] == 27 + 7 - six["unreachable_grid_points"]
    code, out, err = run(capsys, "compare", "--geometry", geometry, "--samples", 0, "--params", "axis_tilt_x_a")
    assert code == 0 and "no assembly and were left out" in out


def test_an_unreachable_posture_names_the_posture_and_the_file(capsys, tmp_path):
    geometry = tmp_path / "long-stroke.yaml"
    geometry.write_text("L_mm: 200\nrho_max_mm: 190\n")
    code, out, err = run(capsys, "postures", "--geometry", geometry)
    line = one_error_line(err)
    assert code == 1 and out == ""
    assert str(geometry) in line and "posture XMax" in line and "rho_y = 62.449980 mm is below the lower limit 100.000000 mm" in line


def test_an_actuator_just_past_its_limit_says_by_how_much():
    pss = PSSModel.from_geometry(PROTOTYPE)
    rho = np.array([PROTOTYPE.L + PROTOTYPE.rho_max + 5e-11, PROTOTYPE.L, PROTOTYPE.L])
    with pytest.raises(ActuatorRangeError, match=r"rho_x = 370\.250000 mm is above the upper limit 370\.250000 mm by 5e-08 mm"):
        pss.check_actuators(rho)


# ---- item 6 and 11: encodings ---------------------------------------------------------
@pytest.mark.parametrize(
    "content",
    [b"\xff\xfe\x00garbage", "L_mm: 310\n".encode("utf-16"), bytes(range(256))],
    ids=["random bytes", "UTF-16", "all bytes"],
)
@pytest.mark.parametrize("command", [["postures"], ["sensitivity"], ["simulate", "--out", "r.csv"]])
def test_a_geometry_file_that_is_not_utf8_is_one_line(capsys, tmp_path, monkeypatch, content, command):
    monkeypatch.chdir(tmp_path)
    path = tmp_path / "g.yaml"
    path.write_bytes(content)
    code, out, err = run(capsys, *command, "--geometry", path)
    assert code == 1 and out == ""
    assert "not a UTF-8 text file" in one_error_line(err)
    assert path.read_bytes() == content
    assert sorted(p.name for p in tmp_path.iterdir()) == ["g.yaml"]


def test_byte_order_marks_are_accepted(tmp_path):
    values = np.linspace(-0.2, 0.3, 12)
    plain, marked = tmp_path / "plain.csv", tmp_path / "excel.csv"
    plain.write_text(readings_csv(values), encoding="utf-8")
    marked.write_text(readings_csv(values, bom=True), encoding="utf-8")
    assert marked.read_bytes().startswith(b"\xef\xbb\xbf")
    np.testing.assert_array_equal(read_readings(marked), values * 1e-3)
    np.testing.assert_array_equal(read_readings(marked), read_readings(plain))
    geometry = tmp_path / "g.yaml"
    geometry.write_bytes(b"\xef\xbb\xbfL_mm: 300\n")
    assert load_geometry(geometry).L == pytest.approx(0.3)


def test_a_nul_byte_in_a_readings_file_is_one_error(capsys, tmp_path):
    path = tmp_path / "r.csv"
    path.write_text(readings_csv([0.0] * 12).replace("xy-,0.0", "xy-,0\x00.0"))
    code, _, err = run(capsys, "calibrate", path)
    assert code == 1 and "'0\\x00.0' is not a number" in one_error_line(err)


# ---- item 8: sigma ----------------------------------------------------------------------
@pytest.mark.parametrize("sigma", ["1e300", "1e-300", "0", "-0.01", "nan", "inf"])
@pytest.mark.parametrize("command", [["sensitivity"], ["simulate", "--out", "r.csv"]])
def test_sigma_outside_a_physical_range_is_refused(capsys, tmp_path, monkeypatch, sigma, command):
    monkeypatch.chdir(tmp_path)
    code, out, err = run(capsys, *command, "--sigma", sigma)
    assert code == 1 and out == "" and "sigma" in one_error_line(err)
    code, out, err = run(capsys, *command, "--sigma", sigma, "--json")
    assert code == 1 and out == ""
    assert "sigma" in json.loads(err)["error"]
    assert list(tmp_path.iterdir()) == []


def test_sigma_at_the_ends_of_the_range_works(capsys):
    for sigma in ("1e-6", "1"):
        code, out, err = run(capsys, "sensitivity", "--sigma", sigma, "--json")
        assert code == 0, err
        std = json.loads(out)["std_mm"]
        assert all(np.isfinite(v) and v > 0 for v in std.values())


# ---- item 9: silent misreads ---------------------------------------------------------
def test_a_duplicated_yaml_key_is_an_error(tmp_path):
    path = tmp_path / "g.yaml"
    path.write_text("L_mm: 300\nd_mm: 80\nL_mm: 310\n")
    with pytest.raises(GeometryError, match=r"key 'L_mm' appears twice \(lines 1 and 3\)"):
        load_geometry(path)


@pytest.mark.parametrize("text", ["3_10", "0x1F", "0o17", "1:30", "0b11"])
def test_yaml_numbers_that_yaml_1_1_misreads_are_refused(tmp_path, text):
    path = tmp_path / "g.yaml"
    path.write_text(f"L_mm: {text}\n")
    with pytest.raises(GeometryError, match="not a (plain decimal )?number"):
        load_geometry(path)


@pytest.mark.parametrize("text, value_mm", [("5e-2", 0.05), ("5.0e-2", 0.05), ("5E+1", 50.0), ("010", 10.0), (".5", 0.5), ("-2", -2.0)])
def test_numbers_as_people_write_them_are_read_as_written(tmp_path, text, value_mm):
    path = tmp_path / "g.yaml"
    path.write_text(f"drho_mm: [{text}, 0, 0]\n")
    assert load_geometry(path).drho[0] == pytest.approx(value_mm * 1e-3, rel=1e-15)


@pytest.mark.parametrize("text", ["1_0", "inf", "nan", "0x10", "1e999", "1,0", " "])
def test_readings_numbers_must_be_plain_decimals(text):
    values = ["0.1"] * 12
    values[3] = text
    with pytest.raises(MeasurementError, match=rf"reading '{READINGS[3]}': .* is not (a number|finite)"):
        parse_readings(readings_csv(values).replace(",1,0", ',"1,0"'))


# ---- item 10: messages -------------------------------------------------------------------
def test_readings_far_from_the_machine_say_so(capsys, tmp_path):
    path = tmp_path / "r.csv"
    path.write_text(readings_csv([100.0] * 12))
    code, _, err = run(capsys, "calibrate", path)
    line = one_error_line(err)
    assert code == 1 and "the readings are far from what the start geometry predicts" in line
    assert "100 mm" in line and "in mm" in line


def test_an_unidentifiable_large_set_gives_a_readable_line(capsys, tmp_path):
    path = tmp_path / "r.csv"
    path.write_text(readings_csv([0.01] * 12))
    code, _, err = run(capsys, "calibrate", path, "--params", "extended")
    line = one_error_line(err)
    assert code == 1 and "rank 12 <" in line and len(line) < 500, len(line)


def test_a_geometry_at_the_angle_limit_works_in_the_workspace_maps():
    """The report added 0.1 deg to a 10 deg tilt and failed with 'exceeds 10 deg: [10.1, 10.0]'."""
    from orthoglide_pin.report.sections.validation import MAP_TILT, workspace_maps

    at_limit = PROTOTYPE.with_parameter(MAP_TILT, MAX_ERROR_ANGLE)
    _, maps = workspace_maps(at_limit, 3)
    assert [title.startswith(f"with {MAP_TILT} - 0.1 deg") for title in maps if MAP_TILT in title] == [True]
    _, maps = workspace_maps(PROTOTYPE, 3)
    assert [title.startswith(f"with {MAP_TILT} + 0.1 deg") for title in maps if MAP_TILT in title] == [True]


def test_an_angle_past_the_limit_says_what_is_allowed(tmp_path):
    path = tmp_path / "g.yaml"
    path.write_text("axis_tilt_deg: [[10.5, 0], [0, 0], [0, 0]]\n")
    with pytest.raises(GeometryError, match=r"axis_tilt of leg x is \[10\.5, 0\] deg: exceeds the accepted \+-10 deg"):
        load_geometry(path)


def _readers():
    from orthoglide_pin.study.measurements import read_readings
    from orthoglide_pin.study.protocol import load_protocol
    from orthoglide_pin.study.target_files import read_targets

    return {
        "geometry": load_geometry,
        "readings": read_readings,
        "protocol": lambda path: load_protocol(path, PROTOTYPE),
        "targets": read_targets,
    }


@pytest.mark.parametrize("kind", ["geometry", "readings", "protocol", "targets"])
def test_every_input_file_kind_names_the_first_byte_that_is_not_utf8(tmp_path, kind):
    # One reader for every user file: the message names the file, the byte and its offset.
    path = tmp_path / "input"
    path.write_bytes(b"ok\n\xe9t\xe9\n")  # Latin-1, first non-UTF-8 byte at offset 3
    with pytest.raises(OrthoglideError) as info:
        _readers()[kind](path)
    assert str(info.value) == f"{path}: not a UTF-8 text file (byte 0xe9 at offset 3)"


@pytest.mark.parametrize("kind", ["geometry", "readings", "protocol", "targets"])
def test_every_input_file_kind_says_which_file_it_cannot_read(tmp_path, kind):
    missing = tmp_path / "absent.txt"
    with pytest.raises(OrthoglideError, match=r"^cannot read .*absent\.txt: No such file or directory$"):
        _readers()[kind](missing)


def test_a_target_file_with_a_byte_order_mark_reads_as_without(tmp_path):
    from orthoglide_pin.study.target_files import read_targets

    text = "x_mm,y_mm,z_mm\n1.5,-2,0\n"
    plain, marked = tmp_path / "plain.csv", tmp_path / "bom.csv"
    plain.write_text(text, encoding="utf-8")
    marked.write_bytes(b"\xef\xbb\xbf" + text.encode())
    np.testing.assert_array_equal(read_targets(marked), read_targets(plain))
