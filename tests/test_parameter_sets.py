"""One ``--params`` grammar for sensitivity, calibrate and design."""

from __future__ import annotations

import json

import pytest

from orthoglide_pin.cli import main
from orthoglide_pin.errors import GeometryError
from orthoglide_pin.machine.geometry import PARAMETERS
from orthoglide_pin.study.design import expand_parameters
from orthoglide_pin.study.parameter_sets import resolve_parameters

SIX = ("drho_x", "drho_y", "drho_z", "dL_x", "dL_y", "dL_z")
TILTS = tuple(n for n in PARAMETERS if n.startswith("axis_tilt_"))


@pytest.mark.parametrize(
    "spec, names",
    [
        ("all", SIX),
        ("six", SIX),
        ("rho", SIX[:3]),
        ("L", SIX[3:]),
        ("six+tilts", SIX + TILTS),
        ("rho,dL_x", SIX[:3] + ("dL_x",)),
        ("tilts+six+rho", TILTS + SIX),  # overlaps merged in order
        ("extended", tuple(PARAMETERS)),
    ],
)
def test_set_names_expand_to_the_parameters(spec, names):
    assert resolve_parameters(spec) == names
    assert expand_parameters(spec) == names  # design reads the same grammar


@pytest.mark.parametrize("spec", ["", "bogus", "six+bogus", ",", "drho_x+six+drho_x", ("drho_x", "drho_x")])
def test_bad_specifications_are_refused(spec):
    with pytest.raises(GeometryError):
        resolve_parameters(spec)


def test_sensitivity_accepts_the_design_grammar(capsys):
    assert main(["sensitivity", "--params", "rho+tilts", "--json"]) == 0
    assert tuple(json.loads(capsys.readouterr().out)["parameters"]) == SIX[:3] + TILTS


def test_an_unknown_set_is_one_line_naming_the_sets(capsys):
    assert main(["calibrate", "--paper-experiment", "1", "--params", "sixx"]) != 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "sixx" in err[0] and "tilts" in err[0], err
