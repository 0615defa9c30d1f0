"""``orthoglide compare --closure elastic|rigid`` and the rigid-vs-elastostatic table."""

import json

import pytest

from orthoglide_pin.cli import main
from orthoglide_pin.study.elastic_comparison import VARIATIONS

PARAMS = "axis_tilt_x_a,bar_diff_y"


def compare(capsys, *argv):
    code = main(["compare", "--samples", "1", "--grid", "2", "--params", PARAMS, "--json", *argv])
    out, err = capsys.readouterr()
    assert code == 0, err
    return json.loads(out)


def test_elastic_by_default_rigid_on_request_and_the_tables_agree(capsys):
    elastic = compare(capsys)
    rigid = compare(capsys, "--closure", "rigid")
    assert elastic["closure"] == "elastic" and rigid["closure"] == "rigid"
    for data in (elastic, rigid):  # six parameters: both closures are the PSS model
        assert data["six_parameters"]["max_tcp_difference_mm"] < 1e-9
        assert data["six_parameters"]["max_reading_difference_mm"] < 1e-9
    at = {(r["parameter"], r["magnitude"]): r for r in elastic["beyond_assumptions"]}
    at_rigid = {(r["parameter"], r["magnitude"]): r for r in rigid["beyond_assumptions"]}
    for name in PARAMS.split(","):
        # the column says how far the rigid loops are from closing, whichever closure answers
        assert at_rigid[(name, 0.1)]["closure_residual_mm"] > 1e-3  # least squares
        assert at[(name, 0.1)]["closure_residual_mm"] == pytest.approx(at_rigid[(name, 0.1)]["closure_residual_mm"], rel=1e-9)
    assert elastic["stiffness_variations"] == [label for label, _ in VARIATIONS]
    for row in elastic["rigid_vs_elastic"]:
        key = (row["parameter"], row["magnitude"])
        assert row["magnitude"] == 0.1 and row["unit"] in ("mm", "deg")
        # two paths to each figure: the rigid solver / the elastic closure through the rigid
        # solver's interface (table 2), and the elastostatic model directly (table 3)
        assert row["rigid_tcp_mm"] == pytest.approx(at_rigid[key]["max_tcp_difference_mm"], abs=1e-9)
        assert row["elastic_tcp_mm"]["default"] == pytest.approx(at[key]["max_tcp_difference_mm"], abs=1e-9)
        assert row["elastic_orientation_mrad"] == pytest.approx(at[key]["max_orientation_error_mrad"], abs=1e-9)
        low, high = row["elastic_tcp_spread_mm"]
        assert low <= row["elastic_tcp_mm"]["default"] <= high and set(row["elastic_tcp_mm"]) == set(elastic["stiffness_variations"])
        assert row["preload_N"] > 1.0  # an over-constraining error at 0.1 mm or deg preloads the mechanism
        assert abs(row["rigid_tcp_mm"] - row["elastic_tcp_mm"]["default"]) > 1e-3  # the closures disagree


def test_text_names_the_closure(capsys):
    assert main(["compare", "--samples", "0", "--grid", "2", "--params", "bar_diff_y"]) == 0
    out = capsys.readouterr().out
    assert "elastic closure: full model = PSS model" in out and "One error parameter beyond the paper's assumptions, elastic closure" in out
    assert "rigid [mm]" in out and "elastic [mm]" in out and "preload [N]" in out
    table = out[out.index("Rigid least-squares closure beside") :].splitlines()
    assert max(len(line) for line in table) <= 100  # the CLI's table width
    assert main(["compare", "--samples", "0", "--grid", "2", "--params", "bar_diff_y", "--closure", "rigid"]) == 0
    assert "rigid closure: full model = PSS model" in capsys.readouterr().out
