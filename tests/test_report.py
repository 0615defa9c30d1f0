import json
import re
from pathlib import Path

import pytest

from orthoglide_pin import PROTOTYPE
from orthoglide_pin.cli import main
from orthoglide_pin.errors import OrthoglideError
from orthoglide_pin.files import FOLDER_MARKER
from orthoglide_pin.report import plots as plots_module
from orthoglide_pin.report.report import QUICK, write_report

from .test_plots import unnamed_axes

FILES = {
    "report.md",
    "report.html",
    "report.json",
    "sensitivity.png",
    "singular_values.png",
    "std_vs_sigma.png",
    "workspace_difference.png",
    "monte_carlo.png",
}


def test_quick_report_writes_every_file(tmp_path, capsys, monkeypatch):
    out = tmp_path / "rep"
    figures = {}
    real_save = plots_module.save

    def keep(fig, path):  # every figure leaves through plots.save: look at it there
        figures[Path(path).name] = fig
        return real_save(fig, path)

    monkeypatch.setattr(plots_module, "save", keep)
    assert main(["report", "--out", str(out), "--quick"]) == 0
    # what the user waited, imports included, in seconds
    printed = capsys.readouterr()
    assert re.search(r"and the plots \(\d+\.\d s from the command's start\)\n", printed.out)
    assert FILES <= {p.name for p in out.iterdir()}
    assert {name for name in FILES if name.endswith(".png")} <= set(figures)
    assert {name: unnamed_axes(fig) for name, fig in figures.items()} == {name: [] for name in figures}
    data = json.loads((out / "report.json").read_text())
    assert data["six_parameters"]["max_tcp_difference_mm"] < 1e-9
    assert data["identifiability"]["all (six)"]["rank"] == 6
    assert len(data["beyond_assumptions"]) == 24 * 3
    assert all(s["geometry"] for s in data["sections"]), [s["name"] for s in data["sections"] if not s["geometry"]]
    md = (out / "report.md").read_text()
    for section in (
        "1. Geometry",
        "2. The seven postures",
        "3. Model validation",
        "4. Sensitivity",
        "5. Precision",
        "6. Identification",
        "7. Monte Carlo",
        "8. The paper's printed figures",
    ):
        assert section in md
    assert "<table>" in (out / "report.html").read_text()
    assert "[1/" in printed.err  # progress on stderr
    # nothing left beside the report
    assert [p.name for p in tmp_path.iterdir()] == ["rep"]


def test_report_refuses_an_existing_folder(tmp_path, capsys):
    out = tmp_path / "rep"
    out.mkdir()
    (out / "mine.txt").write_text("keep")
    assert main(["report", "--out", str(out), "--quick"]) == 1
    assert "refusing" in capsys.readouterr().err
    assert (out / "mine.txt").read_text() == "keep"
    with pytest.raises(OrthoglideError, match="not writable|missing|does not exist"):
        write_report(tmp_path / "no" / "such" / "rep", PROTOTYPE, settings=QUICK)
    with pytest.raises(OrthoglideError, match="sigma"):
        write_report(tmp_path / "rep2", PROTOTYPE, sigma_mm=-1, settings=QUICK)


def test_an_interrupted_report_leaves_no_half_folder_and_keeps_the_old_one(tmp_path, monkeypatch):
    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(plots_module, "monte_carlo_histograms", interrupted)
    out = tmp_path / "rep"
    with pytest.raises(KeyboardInterrupt):
        write_report(out, PROTOTYPE, settings=QUICK)
    assert list(tmp_path.iterdir()) == []
    # an older report survives an interrupted --force run
    out.mkdir()
    (out / "report.md").write_text("older report")
    (out / FOLDER_MARKER).write_text('{"files": ["report.md"]}')  # a report this package wrote
    with pytest.raises(KeyboardInterrupt):
        write_report(out, PROTOTYPE, force=True, settings=QUICK)
    assert (out / "report.md").read_text() == "older report"
    assert [p.name for p in tmp_path.iterdir()] == ["rep"]
    # and --force replaces it once the new one is complete
    monkeypatch.undo()
    write_report(out, PROTOTYPE, force=True, settings=QUICK)
    assert (out / "report.md").read_text() != "older report"
    assert [p.name for p in tmp_path.iterdir()] == ["rep"]
