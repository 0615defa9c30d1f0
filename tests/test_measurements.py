import re

import numpy as np
import pytest

from orthoglide_pin.machine.gauges import READINGS
from orthoglide_pin.study.measurements import MeasurementError, format_readings, parse_readings, read_readings, write_readings


def good_text(values=None):
    values = values if values is not None else np.arange(12) * 0.1
    return "reading,value_mm\n" + "".join(f"{n},{v}\n" for n, v in zip(READINGS, values))


def test_round_trip_in_mm(tmp_path):
    readings = np.linspace(-1e-3, 1e-3, 12)
    path = tmp_path / "r.csv"
    write_readings(path, readings, comment="test")
    np.testing.assert_allclose(read_readings(path), readings, atol=1e-15)
    assert path.read_text().startswith("# test\nreading,value_mm\n")


def test_any_order_and_comments():
    text = "# made by hand\nreading,value_mm\n" + "".join(f"{n},1.5\n" for n in reversed(READINGS))
    np.testing.assert_allclose(parse_readings(text), 1.5e-3)


@pytest.mark.parametrize(
    "text, fragment",
    [
        ("", "empty"),
        (good_text().replace("value_mm", "value"), "header must be 'reading,value_mm'"),
        (good_text().replace("reading,value_mm\n", ""), "header"),
        (good_text().replace("xy+,", "xw+,"), "unknown reading 'xw+'"),
        (good_text().replace("yx+,", "xy+,"), "appears twice"),
        ("reading,value_mm\nxy+,0.1\n", "missing reading"),
        (good_text().replace("xy+,0.0", "xy+,abc"), "not a number"),
        (good_text().replace("xy+,0.0", "xy+,nan"), "not finite"),
        (good_text().replace("xy+,0.0", "xy+,inf"), "not finite"),
        (good_text().replace("xy+,0.0", "xy+,0.0,7"), "expected 2 fields"),
    ],
)
def test_malformed_files_are_refused_with_the_reason(text, fragment):
    with pytest.raises(MeasurementError, match=re.escape(fragment)):
        parse_readings(text)


def test_files_are_never_overwritten_silently(tmp_path):
    path = tmp_path / "r.csv"
    path.write_text("precious")
    with pytest.raises(MeasurementError, match="refusing to overwrite"):
        write_readings(path, np.zeros(12))
    assert path.read_text() == "precious"
    write_readings(path, np.zeros(12), force=True)
    assert read_readings(path).shape == (12,)


def test_unreadable_and_binary_files(tmp_path):
    with pytest.raises(MeasurementError, match="cannot read"):
        read_readings(tmp_path / "missing.csv")
    binary = tmp_path / "b.csv"
    binary.write_bytes(b"\xff\xfe\x00\x01")
    with pytest.raises(MeasurementError, match="UTF-8"):
        read_readings(binary)


def test_format_has_one_row_per_reading():
    lines = format_readings(np.zeros(12)).splitlines()
    assert lines[0] == "reading,value_mm" and len(lines) == 13
