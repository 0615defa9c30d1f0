"""``orthoglide postures --closure elastic|rigid``."""

import json

import numpy as np
import pytest

from orthoglide_pin.cli import main


def postures(capsys, *argv):
    code = main(["postures", "--json", *argv])
    out, err = capsys.readouterr()
    assert code == 0 and err == ""
    return json.loads(out)


def test_default_closure_is_elastic_and_named(capsys):
    data = postures(capsys)
    assert data["closure"] == "elastic"
    assert postures(capsys, "--closure", "rigid")["closure"] == "rigid"
    main(["postures", "--closure", "rigid"])
    assert "rigid closure" in capsys.readouterr().out.splitlines()[0]


def test_elastic_equals_rigid_where_the_loops_close(capsys):
    elastic = postures(capsys, "--closure", "elastic")["postures"]
    rigid = postures(capsys, "--closure", "rigid")["postures"]
    for e, r in zip(elastic, rigid, strict=True):
        assert e["name"] == r["name"] and r["exact_closure"]
        # 1e-12 m = 1e-9 mm
        assert np.abs(np.subtract(e["tcp_mm"], r["tcp_mm"])).max() < 1e-9
        assert e["elastic_energy_J"] < 1e-20


def test_over_constrained_geometry_closes_elastically_not_rigidly(capsys, tmp_path):
    path = tmp_path / "tilt.yaml"
    path.write_text("axis_tilt_deg: [[0.1, 0], [0, 0], [0, 0]]\n")
    elastic = postures(capsys, "--geometry", str(path))["postures"]
    rigid = postures(capsys, "--geometry", str(path), "--closure", "rigid")["postures"]
    for e, r in zip(elastic, rigid, strict=True):
        assert e["exact_closure"] and e["closure_residual_mm"] < 1e-9  # 1e-12 m
        assert not r["exact_closure"] and r["closure_residual_mm"] > 0.01
        assert e["elastic_energy_J"] > 0.0  # closed by deforming the springs
    # the two closures disagree by a good fraction of the 0.1 deg tilt's effect (0.35 mm over 300 mm)
    gap = max(np.abs(np.subtract(e["tcp_mm"], r["tcp_mm"])).max() for e, r in zip(elastic, rigid, strict=True))
    assert gap > 0.01


def test_unknown_closure_is_refused(capsys):
    with pytest.raises(SystemExit):
        main(["postures", "--closure", "soft"])
    assert "invalid choice" in capsys.readouterr().err
