"""Fast start: a command imports only what it uses (issue 10 item 4).

Each case runs the CLI in a fresh interpreter and lists the heavy packages it imported;
the import *times* are measured by ``python -X importtime`` (reported, never asserted).
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
HEAVY = ("numpy", "pinocchio", "scipy", "matplotlib", "meshcat", "markdown_it", "joblib", "tqdm")

#: Modules that the built-in prototype's commands have no use for: PyYAML (the models take
#: the sidecar as a mapping), json (only --json and errors print it), and what only writing
#: files or failing needs.
UNUSED = ("yaml", "json", "tempfile", "secrets", "difflib")

_PROBE = """
import contextlib, io, sys
from orthoglide_pin.cli import main
with contextlib.redirect_stdout(io.StringIO()):
    try:
        code = main(sys.argv[1:])
    except SystemExit as exc:  # --help
        code = exc.code
modules = sorted(sys.modules)  # before the probe's own json
import json
heavy = sorted({m.split(".")[0] for m in modules} & set(json.loads(%r)))
ours = sorted(m for m in modules if m.startswith(("orthoglide_pin.report", "orthoglide_pin.viewer")))
print(json.dumps({"code": code, "heavy": heavy, "ours": ours, "modules": modules}))
"""


def _imports(*argv: str) -> dict:
    done = subprocess.run(
        [sys.executable, "-c", _PROBE % json.dumps(HEAVY), *argv],
        cwd=ROOT,
        env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"},
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.strip().splitlines()[-1])


def test_help_imports_nothing_heavy():
    seen = _imports("--help")
    assert seen["code"] == 0
    assert seen["heavy"] == [] and seen["ours"] == []


@pytest.mark.parametrize(
    ("argv", "allowed"),
    [
        (("postures",), {"numpy", "pinocchio"}),  # the elastostatic closure: numpy's LAPACK, not scipy's
        (("postures", "--closure", "rigid"), {"numpy", "pinocchio"}),
        (("sensitivity", "--params", "rho"), {"numpy", "pinocchio", "scipy"}),
        (("simulate", "--out", "{tmp}/readings.csv"), {"numpy", "pinocchio"}),  # elastic closure by default
        (("simulate", "--closure", "rigid", "--out", "{tmp}/readings.csv"), {"numpy", "pinocchio"}),
    ],
)
def test_a_command_that_draws_nothing_imports_no_plotting_viewer_or_report(argv, allowed, tmp_path):
    seen = _imports(*(a.replace("{tmp}", str(tmp_path)) for a in argv))
    assert seen["code"] == 0
    assert set(seen["heavy"]) <= allowed, seen["heavy"]
    assert seen["ours"] == []


@pytest.mark.parametrize(
    ("argv", "also_unused"),
    [
        (("--help",), ("typing", "threading")),
        (("postures",), ()),
        (("postures", "--closure", "rigid"), ()),
    ],
)
def test_the_built_in_prototype_starts_without_yaml_json_or_file_writing_modules(argv, also_unused):
    seen = _imports(*argv)
    assert seen["code"] == 0
    top = {m.split(".")[0] for m in seen["modules"]}
    assert top.isdisjoint(UNUSED + also_unused), sorted(top & set(UNUSED + also_unused))


@pytest.mark.parametrize("argv", [("sensitivity", "--params", "rho"), ("simulate", "--out", "{tmp}/readings.csv")])
def test_the_built_in_models_sidecar_needs_no_yaml(argv, tmp_path):
    """The regular and the sensitivity model take urdf.sidecar_data(), not its YAML text read back."""
    seen = _imports(*(a.replace("{tmp}", str(tmp_path)) for a in argv))
    assert seen["code"] == 0
    assert "yaml" not in seen["modules"]
