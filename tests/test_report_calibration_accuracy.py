"""The report's calibration-accuracy section, on its own on a small case."""

import numpy as np

from orthoglide_pin.machine.closure import ClosureSolver
from orthoglide_pin.machine.geometry import PROTOTYPE
from orthoglide_pin.machine.model import OrthoglideModel
from orthoglide_pin.machine.postures import tcp_position
from orthoglide_pin.machine.pss import PSSModel
from orthoglide_pin.report.section import ReportContext
from orthoglide_pin.report.sections.calibration_accuracy import section
from orthoglide_pin.report.settings import QUICK
from orthoglide_pin.study.calibration_example import example_truth


def test_calibration_accuracy_section(tmp_path):
    result = section(ReportContext(PROTOTYPE, 0.01, tmp_path), QUICK)
    assert (tmp_path / "calibration_accuracy.png").read_bytes()[:4] == b"\x89PNG"
    maps = result.data["calibration_accuracy"]["maps"]
    assert set(maps) == {
        "nominal",
        "six parameters (noise-free)",
        "six + actuator tilts (noise-free)",
        "six parameters (sigma 0.01 mm)",
        "six + actuator tilts (sigma 0.01 mm)",
    }
    # the nominal controller's errors, recomputed: nominal eq. (3), then a fresh closure of the true machine
    truth = example_truth(PROTOTYPE)
    solver = ClosureSolver(OrthoglideModel.from_geometry(truth))
    data = solver.model.createData()
    nominal = maps["nominal"]
    targets = np.array(nominal["grid"]["targets_mm"]) * 1e-3
    commands = PSSModel.from_geometry(PROTOTYPE).inverse_kinematics(targets)
    expected = np.array([tcp_position(solver.omodel, data, solver.solve(rho).q) for rho in commands]) - targets
    np.testing.assert_allclose(np.array(nominal["grid"]["errors_mm"]), expected * 1e3, atol=1e-9)
    assert abs(nominal["max_mm"] - np.linalg.norm(expected, axis=1).max() * 1e3) < 1e-9
    # noise-free, the twelve parameters recover the machine; the six do not absorb the tilts
    assert maps["six + actuator tilts (noise-free)"]["max_mm"] < 1e-6
    assert 0.1 < maps["six parameters (noise-free)"]["max_mm"] < nominal["max_mm"]
    assert "not the report's geometry" in result.geometry


def test_every_section_says_which_geometry_it_uses(tmp_path):
    """Item 7 of issue 12: each section of the report states the geometry of its numbers,
    and the paper-figures section says it is the prototype's whatever the report's geometry."""
    from orthoglide_pin.report.report import SECTIONS, report_markdown
    from orthoglide_pin.report.section import Section

    custom = PROTOTYPE.replace(drho=(1e-4, 0.0, 0.0))
    context = ReportContext(custom, 0.01, tmp_path, geometry_source="custom.yaml")
    names = ("geometry", "precision", "paper_figures")
    done = [(f.__module__, f(context, QUICK)) for f in SECTIONS if f.__module__.rsplit(".", 1)[-1] in names]
    assert len(done) == len(names)
    for name, result in done:
        assert isinstance(result, Section) and result.geometry, name
    by_name = {name.rsplit(".", 1)[-1]: s for name, s in done}
    assert "custom.yaml" in by_name["geometry"].geometry and "custom.yaml" in by_name["precision"].geometry
    assert "prototype" in by_name["paper_figures"].geometry and "whatever the report's geometry" in by_name["paper_figures"].geometry
    assert report_markdown(context, done).count("Geometry of this section:") == len(names)


def test_the_notes_the_report_cites_are_shipped(tmp_path):
    """The package's copy of docs/paper-notes.md is the same text, and the paper-figures
    section puts it into the report folder, where its link points."""
    from importlib import resources
    from pathlib import Path

    from orthoglide_pin.report.sections import paper_figures

    shipped = resources.files("orthoglide_pin").joinpath("data", "paper-notes.md").read_text(encoding="utf-8")
    assert shipped == (Path(__file__).parents[1] / "docs" / "paper-notes.md").read_text(encoding="utf-8")
    result = paper_figures.section(ReportContext(PROTOTYPE, 0.01, tmp_path), QUICK)
    assert "(paper-notes.md)" in result.markdown and (tmp_path / "paper-notes.md").read_text(encoding="utf-8") == shipped


def test_the_3d_page_has_a_legend_in_the_scene_colours():
    from orthoglide_pin import viewer

    class FakeVisualizer:
        def static_html(self):
            return "<html><body><canvas></canvas></body></html>"

    page = viewer.static_page(FakeVisualizer(), "arrows: a caption")
    assert page.count("X leg: carriage") == 1 and "dial gauge" in page and "Max posture" in page and "a caption" in page
    colours = dict((text.split(":")[0], colour) for colour, text in viewer.LEGEND)
    for leg in "xyz":  # the legend's swatches are the colours the scene draws the axes with
        assert colours[f"{leg.upper()} leg"] == f"#{viewer.LEG_COLORS[leg]:06x}"


def test_workspace_map_shows_the_slice_of_the_largest_effect():
    """Item 8: the tilt's map is the slice (of those searched) with the largest difference;
    recomputed here at every candidate slice with a fresh machine."""
    from orthoglide_pin.machine.machine import Machine
    from orthoglide_pin.report.sections.validation import MAP_TILT, _slice_map, slice_candidates, workspace_slice_maps

    _, maps, where = workspace_slice_maps(PROTOTYPE, 5)
    six_title, tilt_title = maps
    xs = np.linspace(PROTOTYPE.rho_min, PROTOTYPE.rho_max, 5)
    tilted = PROTOTYPE.with_parameter(MAP_TILT, np.radians(0.1))
    per_slice = {z: np.nanmax(_slice_map(PROTOTYPE, tilted, xs, z, Machine(tilted))) for z in slice_candidates(PROTOTYPE)}
    worst = max(per_slice, key=per_slice.get)
    assert abs(np.nanmax(maps[tilt_title]) - max(per_slice.values())) < 1e-12  # two closures of the same machines
    assert where.startswith(f"z = {worst * 1e3:g} mm, the largest effect")
    assert np.nanmax(maps[six_title]) < 1e-9
