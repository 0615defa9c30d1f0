"""``orthoglide report --closure``: which closure the model validation used, in report.json and the text."""

from __future__ import annotations

import json

from orthoglide_pin.cli import main


def test_report_closure_rigid_on_request(tmp_path, capsys):
    out = tmp_path / "rep"
    assert main(["report", "--quick", "--closure", "rigid", "--out", str(out)]) == 0
    data = json.loads((out / "report.json").read_text())
    assert data["model_validation_closure"] == "rigid"
    assert "Full model: the rigid closure" in (out / "report.md").read_text()
