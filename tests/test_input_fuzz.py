"""Property-based tests of the CLI's file inputs (issue 11, "Done when").

Random bytes, random YAML built from the real geometry keys, random CSV built from the
real reading names, and the mutations of issue 11 (duplicate keys, ``1_0``, ``5e-2``,
byte-order marks, UTF-16, NUL bytes, truncation): every run ends in success (exit 0) or
in exactly one error line with exit 1; never an exception, never a changed input file.
"""

from __future__ import annotations

import contextlib
import io
import tempfile
from pathlib import Path

import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from orthoglide_pin.cli import main
from orthoglide_pin.machine.gauges import READINGS

GEOMETRY_KEYS = (
    "L_mm",
    "d_mm",
    "r_mm",
    "rho_min_mm",
    "rho_max_mm",
    "drho_mm",
    "dL_mm",
    "axis_tilt_deg",
    "axis_offset_mm",
    "bar_length_diff_mm",
    "short_side_diff_mm",
    "revolute_tilt_deg",
)
FUZZ = settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow], derandomize=True)

numbers = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.floats(-2.0, 2.0),  # small deviations: the valid region
    st.integers(-(10**30), 10**30),
    st.sampled_from([310.25, 80, 31, -100, 60, 0, 1e-300, 1e300]),
)
scalars = st.one_of(numbers, st.text(max_size=8), st.booleans(), st.none())
values = st.one_of(
    scalars,
    st.lists(numbers, min_size=2, max_size=4),
    st.lists(st.lists(numbers, min_size=1, max_size=3), min_size=2, max_size=4),
)
geometry_dicts = st.dictionaries(st.one_of(st.sampled_from(GEOMETRY_KEYS), st.text(max_size=6)), values, max_size=5)


def mutate(text: str, how: str, position: int) -> bytes:
    """One of issue 11's mutations of a text file."""
    lines = text.splitlines(keepends=True) or [""]
    k = position % len(lines)
    if how == "duplicate a line":
        lines.insert(k, lines[k])
    elif how == "underscore digits":
        lines[k] = lines[k].replace("0", "1_0", 1)
    elif how == "exponent without a dot":
        lines[k] = lines[k].replace(".0", "e-2", 1)
    elif how == "truncate":
        return "".join(lines).encode()[: position % (len(text) + 1)]
    elif how == "NUL byte":
        lines[k] = lines[k][:1] + "\x00" + lines[k][1:]
    elif how == "CRLF":
        lines = [line.replace("\n", "\r\n") for line in lines]
    raw = "".join(lines)
    if how == "byte-order mark":
        return b"\xef\xbb\xbf" + raw.encode()
    if how == "UTF-16":
        return raw.encode("utf-16")
    return raw.encode()


MUTATIONS = st.sampled_from(
    ["none", "duplicate a line", "underscore digits", "exponent without a dot", "truncate", "NUL byte", "CRLF", "byte-order mark", "UTF-16"]
)


def run_on_file(content: bytes, name: str, *command: str) -> None:
    """Run ``orthoglide`` on a file holding ``content``; check the outcome and the file."""
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / name
        path.write_bytes(content)
        out, err = io.StringIO(), io.StringIO()
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            code = main([part.replace("{file}", str(path)) for part in command])
        assert path.read_bytes() == content, "the input file changed"
        assert sorted(p.name for p in Path(folder).iterdir()) == [name], "something was written beside the input"
    errors = err.getvalue()
    assert "Traceback" not in errors
    if code == 0:
        return
    assert code == 1, (code, errors)
    lines = errors.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("orthoglide: error: "), errors


@FUZZ
@given(st.binary(max_size=400))
def test_random_bytes_as_a_geometry_file(content):
    run_on_file(content, "g.yaml", "postures", "--geometry", "{file}")


@FUZZ
@given(st.binary(max_size=400))
def test_random_bytes_as_a_readings_file(content):
    run_on_file(content, "r.csv", "calibrate", "{file}", "--method", "linear")


@FUZZ
@given(geometry_dicts, MUTATIONS, st.integers(0, 1000))
def test_random_yaml_from_the_real_keys(data, how, position):
    text = yaml.safe_dump(data, default_flow_style=None, allow_unicode=True)
    run_on_file(mutate(text, how, position), "g.yaml", "postures", "--geometry", "{file}")


reading_values = st.one_of(
    st.floats(-0.5, 0.5).map(repr),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.sampled_from(["", "abc", "1_0", "5e-2", "0x10", "1,5", "--1", " 0.1 ", "1e999", "nan"]),
    st.text(max_size=6),
)
rows = st.lists(st.tuples(st.sampled_from(READINGS + ("xw+", "")), reading_values), max_size=16)


@FUZZ
@given(st.permutations(READINGS), st.lists(reading_values, min_size=12, max_size=12), rows, st.booleans(), MUTATIONS, st.integers(0, 1000))
def test_random_csv_from_the_real_readings(order, texts, extra, complete, how, position):
    body = [f"{name},{value}" for name, value in zip(order, texts)] if complete else []
    body += [f"{name},{value}" for name, value in extra]
    text = "\n".join(["# readings", "reading,value_mm", *body]) + "\n"
    run_on_file(mutate(text, how, position), "r.csv", "calibrate", "{file}", "--method", "linear")
