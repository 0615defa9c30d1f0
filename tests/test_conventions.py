"""Issue 12 item 6: --version, exit codes, help texts, JSON errors, tables that fit 100 columns."""

from __future__ import annotations

import argparse
import importlib
import json
import re

import pytest

import orthoglide_pin
from orthoglide_pin.cli import COMMANDS, EXIT_FAILURE, EXIT_USAGE, get_argument_parser, main
from orthoglide_pin.cli.common import TABLE_WIDTH
from orthoglide_pin.machine.geometry import PARAMETERS
from orthoglide_pin.machine.postures import POSTURES
from orthoglide_pin.study.sensitivity import resolve_parameters

ANALYSIS_SCRIPTS = ("benchmark", "identifiability", "model_validation", "monte_carlo", "mujoco_comparison", "reproduce_paper")
#: What a help text may name as the unit of a real-valued option.
UNIT = re.compile(r"\[(mm|deg|s|N)\]|\bmm\b|\bdeg\b|0\.\.1|fraction")


def test_version(capsys):
    with pytest.raises(SystemExit) as info:
        main(["--version"])
    assert info.value.code == 0
    assert capsys.readouterr().out.strip() == f"orthoglide {orthoglide_pin.__version__}"


def test_exit_codes_usage_2_input_1_and_documented(capsys, tmp_path):
    with pytest.raises(SystemExit) as info:
        main(["postures", "--no-such-option"])
    assert info.value.code == EXIT_USAGE == 2
    assert "unrecognized arguments" in capsys.readouterr().err
    missing = tmp_path / "missing.yaml"
    assert main(["postures", "--geometry", str(missing)]) == EXIT_FAILURE == 1
    err = capsys.readouterr().err
    assert err.startswith("orthoglide: error: ") and str(missing) in err
    helptext = get_argument_parser().format_help()
    for fragment in ("exit status", "1 the input or the computation failed", "2 usage error", "130 / 143"):
        assert fragment in " ".join(helptext.split())


def test_errors_are_json_on_stderr_with_json(capsys, tmp_path):
    missing = tmp_path / "missing.yaml"
    assert main(["postures", "--geometry", str(missing), "--json"]) == 1
    out, err = capsys.readouterr()
    assert out == "" and str(missing) in json.loads(err)["error"]
    with pytest.raises(SystemExit) as info:  # a usage error too
        main(["sensitivity", "--json", "--sigma", "abc"])
    assert info.value.code == 2
    usage = json.loads(capsys.readouterr().err)
    assert "--sigma" in usage["error"] and usage["usage"].startswith("usage: orthoglide sensitivity")


class Captured(Exception):
    def __init__(self, parser):
        self.parser = parser


def parsers_of(build) -> list[tuple[str, argparse.ArgumentParser]]:
    """Every (sub)parser ``build()`` makes, caught at ``parse_args``."""

    def capture(self, *args, **kwargs):
        raise Captured(self)

    original = argparse.ArgumentParser.parse_args
    argparse.ArgumentParser.parse_args = capture
    try:
        build()
    except Captured as caught:
        parser = caught.parser
    finally:
        argparse.ArgumentParser.parse_args = original
    found = [(parser.prog, parser)]
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            found += [(sub.prog, sub) for sub in action.choices.values()]
    return found


def option_problems(prog: str, parser: argparse.ArgumentParser) -> list[str]:
    problems = []
    defaults_shown = parser.formatter_class is argparse.ArgumentDefaultsHelpFormatter
    for action in parser._actions:
        if isinstance(action, (argparse._HelpAction, argparse._VersionAction, argparse._SubParsersAction)):
            continue
        name = f"{prog} {'/'.join(action.option_strings) or action.dest}"
        text = action.help or ""
        if not text:
            problems.append(f"{name}: no help")
            continue
        takes_value = action.nargs != 0
        if takes_value and not (defaults_shown or "default" in text or "required" in text or action.required):
            problems.append(f"{name}: the help does not give the default")
        if action.type is float and not UNIT.search(text):
            problems.append(f"{name}: the help does not name the unit")
    return problems


def test_every_cli_option_has_help_with_default_and_unit():
    problems = []
    for prog, parser in parsers_of(lambda: main(["postures"])):
        problems += option_problems(prog, parser)
    assert problems == []
    assert {prog.split()[-1] for prog, _ in parsers_of(lambda: main(["postures"]))} >= set(COMMANDS)


@pytest.mark.parametrize("script", ANALYSIS_SCRIPTS)
def test_every_analysis_option_has_help(script):
    module = importlib.import_module(f"analysis.{script}")
    problems = []
    for prog, parser in parsers_of(lambda: module.main([])):
        problems += option_problems(prog, parser)
    assert problems == []


def test_view_help_lists_the_posture_names(capsys):
    from orthoglide_pin.cli.view import POSTURE_NAMES

    assert POSTURE_NAMES == POSTURES
    with pytest.raises(SystemExit):
        main(["view", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert all(name in text for name in POSTURES)


def test_a_wide_table_switches_to_the_long_format_and_keeps_full_names(capsys):
    names = resolve_parameters("extended")
    assert main(["sensitivity", "--params", "extended"]) == 0
    out = capsys.readouterr().out
    assert max(len(line) for line in out.splitlines()) <= TABLE_WIDTH
    assert main(["sensitivity", "--params", "extended", "--json"]) == 0
    jacobian = json.loads(capsys.readouterr().out)["jacobian_full"]
    rows = {}
    for line in out.splitlines():
        parts = line.split()
        if len(parts) == 3 and parts[1] in PARAMETERS:
            rows[(parts[0], parts[1])] = float(parts[2])
    assert {p for _, p in rows} == set(names)  # every full name, none cut
    from orthoglide_pin.machine.gauges import READINGS

    for i, reading in enumerate(READINGS):
        for j, name in enumerate(names):
            assert rows[(reading, name)] == pytest.approx(jacobian[i][j], abs=1e-5)


def test_a_narrow_table_stays_a_matrix(capsys):
    assert main(["sensitivity"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[1].split() == ["reading", "drho_x", "drho_y", "drho_z", "dL_x", "dL_y", "dL_z"]
    assert max(len(line) for line in lines) <= TABLE_WIDTH
