"""The report's figures, looked at as matplotlib objects just before they are written.

Every figure leaves through ``plots.save``; the fixture below keeps each figure there, and
the tests check what a reader relies on: every axis with ticks names its unit (on itself
or, for shared axes, on the outer panel that carries the numbers), the artists hold the
data handed in (image, mesh, line, histogram and bar values), and no drawn text lies
outside the figure or on top of another. The drawing shortcuts of ``plots`` (ticks only
inside the view, log labels without mathtext) are checked against matplotlib's defaults.
"""

from __future__ import annotations

import gc
import re
import weakref
from itertools import combinations
from pathlib import Path

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import QuadMesh
from matplotlib.image import AxesImage
from matplotlib.patches import StepPatch
from matplotlib.text import Text
from matplotlib.ticker import FixedFormatter, LogFormatterSciNotation, LogLocator, MaxNLocator

from orthoglide_pin.report import accuracy_plot, plots
from orthoglide_pin.study.accuracy import AccuracyMap

UNIT = re.compile(r"\[[^\]]+\]")
GRID_MM = np.linspace(-100.0, 60.0, 9)


@pytest.fixture
def saved(monkeypatch):
    """The figures that pass through ``plots.save``, by file name (still written); each
    must reach it with the cyclic garbage collector paused (``figure_garbage.freed_young``)."""
    kept = {}
    real = plots.save

    def keep(fig, path):
        assert not gc.isenabled(), f"{Path(path).name} was built with the cyclic garbage collector running"
        kept[Path(path).name] = fig
        return real(fig, path)

    monkeypatch.setattr(plots, "save", keep)
    return kept


def unnamed_axes(fig) -> list[str]:
    """Axes with ticks whose numbers no label names a unit for: its own label or, when the
    axis is shared, the label of a sibling (the outer panel). A categorical axis (tick
    labels that are words) needs a name, not a unit; an axis without ticks needs nothing."""
    missing = []
    for ax in fig.axes:
        if not (ax.get_visible() and ax.axison):
            continue
        for name, siblings in (("x", ax.get_shared_x_axes().get_siblings(ax)), ("y", ax.get_shared_y_axes().get_siblings(ax))):
            axis = getattr(ax, f"{name}axis")
            if len(axis.get_majorticklocs()) == 0:
                continue
            labels = [getattr(s, f"{name}axis").label for s in siblings]
            texts = [label.get_text() for label in labels if label.get_visible() and label.get_text()]
            categorical = any(re.search("[A-Za-z]", t.get_text()) for t in axis.get_ticklabels())
            if not (texts if categorical else any(UNIT.search(t) for t in texts)):
                missing.append(f"{name} axis of the axes titled {ax.get_title()!r}")
    return missing


def drawn_texts(fig, monkeypatch):
    """Draw ``fig`` with Agg and return the non-blank texts it drew and the renderer."""
    drawn = []
    real = Text.draw

    def spy(self, renderer):
        if self.get_visible() and self.get_text().strip():
            drawn.append(self)
        return real(self, renderer)

    monkeypatch.setattr(Text, "draw", spy)
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    monkeypatch.setattr(Text, "draw", real)
    return drawn, canvas.get_renderer()


def layout_faults(fig, monkeypatch) -> list[str]:
    """Drawn texts that stick out of the figure, and pairs of upright drawn texts that overlap."""
    drawn, renderer = drawn_texts(fig, monkeypatch)
    boxes = [(t.get_text(), t.get_window_extent(renderer), t.get_rotation()) for t in drawn]
    width, height = fig.bbox.width, fig.bbox.height
    faults = [f"outside: {text!r}" for text, b, _ in boxes if b.x0 < -1 or b.y0 < -1 or b.x1 > width + 1 or b.y1 > height + 1]
    upright = [(text, b) for text, b, angle in boxes if angle % 90 == 0]  # a slanted text's box is not its ink
    for (t1, b1), (t2, b2) in combinations(upright, 2):
        if b1.x0 < b2.x1 - 1 and b2.x0 < b1.x1 - 1 and b1.y0 < b2.y1 - 1 and b2.y0 < b1.y1 - 1:
            faults.append(f"overlap: {t1!r} and {t2!r}")
    return faults


def check_figure(fig, monkeypatch):
    assert unnamed_axes(fig) == []
    assert layout_faults(fig, monkeypatch) == []


def panels(fig) -> list:
    """The axes of ``fig`` that are not colour bars."""
    return [ax for ax in fig.axes if not hasattr(ax, "_colorbar")]


def meshes(fig) -> list[np.ma.MaskedArray]:
    return [c.get_array() for ax in panels(fig) for c in ax.collections if isinstance(c, QuadMesh)]


def assert_same_map(shown: np.ma.MaskedArray, expected: np.ndarray) -> None:
    """A mesh shows ``expected``: the same values, blank (masked) exactly where it is NaN."""
    np.testing.assert_array_equal(np.ma.getmaskarray(shown).reshape(expected.shape), np.isnan(expected))
    np.testing.assert_allclose(np.ma.filled(shown, np.nan).reshape(expected.shape), expected, rtol=0, atol=1e-12)


def workspace_map(rng, scale: float) -> np.ndarray:
    values = scale * rng.uniform(0.1, 1.0, (GRID_MM.size, GRID_MM.size))
    values[0, :3] = np.nan  # out of reach
    return values


# ---- each figure: units, data, layout ------------------------------------------------


def test_sensitivity_heatmap(tmp_path, saved, monkeypatch, rng):
    J = rng.normal(size=(12, 5))
    readings = [f"g{k}" for k in range(12)]
    parameters = ["drho_x", "dL_x", "axis_tilt_x_a", "bar_diff_x", "short_side_diff_z"]
    units = ["mm", "mm", "deg", "mm", "mm"]
    plots.sensitivity_heatmap(J, readings, parameters, units, tmp_path / "sensitivity.png")
    fig = saved["sensitivity.png"]
    check_figure(fig, monkeypatch)
    (image,) = [a for a in fig.axes[0].get_children() if isinstance(a, AxesImage)]
    np.testing.assert_array_equal(image.get_array(), J)
    assert [t.get_text() for t in fig.axes[0].get_xticklabels()] == [f"{p} [{u}]" for p, u in zip(parameters, units)]


def test_singular_values(tmp_path, saved, monkeypatch):
    sets = {"all (six)": np.array([1.0, 0.7, 0.02]), "extended": np.array([2.0, 0.3, 1e-3, 0.0, 0.0])}
    plots.singular_values(sets, tmp_path / "singular_values.png")
    fig = saved["singular_values.png"]
    check_figure(fig, monkeypatch)
    lines = fig.axes[0].get_lines()
    np.testing.assert_array_equal(lines[0].get_ydata(), sets["all (six)"])
    np.testing.assert_array_equal(lines[1].get_ydata(), [2.0, 0.3, 1e-3])
    assert len(lines[2].get_xdata()) == 2  # the two zero values, as crosses at the bottom
    assert "2 zero" in fig.axes[0].get_legend().get_texts()[1].get_text()


def test_std_vs_sigma(tmp_path, saved, monkeypatch):
    sigmas = np.logspace(-3, -1, 5)
    curves = {"drho_x": 72.0 * sigmas, "dL_x": 72.1 * sigmas, "drho_x - dL_x": 2.0 * sigmas}
    plots.std_vs_sigma(sigmas, curves, tmp_path / "std_vs_sigma.png")
    fig = saved["std_vs_sigma.png"]
    check_figure(fig, monkeypatch)
    for line, values in zip(fig.axes[0].get_lines(), curves.values()):
        np.testing.assert_array_equal(line.get_xdata(), sigmas)
        np.testing.assert_array_equal(line.get_ydata(), values)


def test_workspace_difference(tmp_path, saved, monkeypatch, rng):
    maps = {"six parameters": workspace_map(rng, 1e-13), "with a tilt": workspace_map(rng, 0.1)}
    maps["six parameters"][4, 4] = 0.0  # an exact zero: drawn at -16, counted in the title
    plots.workspace_difference(GRID_MM, GRID_MM, maps, tmp_path / "workspace_difference.png", slice_text="z = 60 mm")
    fig = saved["workspace_difference.png"]
    check_figure(fig, monkeypatch)
    for shown, values in zip(meshes(fig), maps.values()):
        assert_same_map(shown, np.log10(np.maximum(values, 1e-16)))
    assert "1 cell(s) < 1e-16 mm" in fig.axes[0].get_title()


def test_monte_carlo_histograms(tmp_path, saved, monkeypatch, rng):
    stds = np.array([0.7, 0.7, 0.75, 0.7, 0.7, 0.75, 0.02, 0.02, 0.02])
    errors = rng.normal(size=(400, 9)) * stds
    labels = ["drho_x", "drho_y", "drho_z", "dL_x", "dL_y", "dL_z", "drho_x - dL_x", "drho_y - dL_y", "drho_z - dL_z"]
    plots.monte_carlo_histograms(errors, stds, labels, tmp_path / "monte_carlo.png")
    fig = saved["monte_carlo.png"]
    check_figure(fig, monkeypatch)
    for k, ax in enumerate(fig.axes):
        (bars,) = [p for p in ax.patches if isinstance(p, StepPatch)]
        density, edges = np.histogram(errors[:, k], bins=30, density=True)
        np.testing.assert_allclose(bars.get_data().values, density, rtol=1e-12)
        np.testing.assert_allclose(bars.get_data().edges, edges, rtol=1e-12)
        (law,) = ax.get_lines()
        x = law.get_xdata()
        np.testing.assert_allclose(law.get_ydata(), np.exp(-0.5 * (x / stds[k]) ** 2) / (stds[k] * np.sqrt(2 * np.pi)), rtol=1e-12)
        assert labels[k] in ax.get_title() and f"{errors[:, k].std(ddof=1):.3g} mm" in ax.get_title()
    assert len(fig.legends) == 1 and len(fig.legends[0].get_texts()) == 2


def test_stiffness_map(tmp_path, saved, monkeypatch, rng):
    values = workspace_map(rng, 20.0)
    plots.stiffness_map(GRID_MM, GRID_MM, values, tmp_path / "stiffness_map.png")
    fig = saved["stiffness_map.png"]
    check_figure(fig, monkeypatch)
    (shown,) = meshes(fig)
    assert_same_map(shown, values)


def test_design_std_bars(tmp_path, saved, monkeypatch):
    parameters = ["drho_x", "drho_y", "drho_z", "dL_x", "dL_y", "dL_z"]
    stds = {"the paper's": [0.72] * 6, "params, 12 readings": [0.1, 0.1, 0.1, 0.09, 0.09, 0.09], "tcp": [0.14] * 6}
    plots.design_std_bars(parameters, stds, tmp_path / "design_std.png")
    fig = saved["design_std.png"]
    check_figure(fig, monkeypatch)
    containers = fig.axes[0].containers
    assert [c.get_label() for c in containers] == list(stds)
    for container, values in zip(containers, stds.values()):
        np.testing.assert_allclose([bar.get_height() for bar in container], values, rtol=1e-12)


def test_tcp_std_maps(tmp_path, saved, monkeypatch, rng):
    maps = {"the paper's protocol": workspace_map(rng, 0.08), "params, 12 readings": workspace_map(rng, 0.07)}
    plots.tcp_std_maps(GRID_MM, GRID_MM, maps, tmp_path / "design_tcp_std.png")
    fig = saved["design_tcp_std.png"]
    check_figure(fig, monkeypatch)
    for shown, values in zip(meshes(fig), maps.values()):
        assert_same_map(shown, values)


def accuracy_map(rng, scale_m: float) -> AccuracyMap:
    axis = np.array([-0.09, -0.04, 0.01, 0.06])
    grid = np.array(np.meshgrid(axis, axis, axis, indexing="ij")).reshape(3, -1).T
    inside = ~((grid[:, 0] < -0.05) & (grid[:, 1] < -0.05))  # a corner outside the workspace
    targets = grid[inside]
    return AccuracyMap(axis, targets, scale_m * rng.normal(size=targets.shape), grid[~inside])


def test_accuracy_comparison(tmp_path, saved, monkeypatch, rng):
    maps = {"nominal": accuracy_map(rng, 1e-3), "six parameters (sigma 0.01 mm)": accuracy_map(rng, 2e-4)}
    accuracy_plot.accuracy_comparison(maps, tmp_path / "calibration_accuracy.png")
    fig = saved["calibration_accuracy.png"]
    check_figure(fig, monkeypatch)
    levels = accuracy_plot.slice_levels(maps["nominal"])
    shown = iter(meshes(fig))
    for result in maps.values():
        for level in levels:
            expected = np.full((4, 4), np.nan)  # [y, x], mm
            for (x, y, z), e in zip(result.targets, np.linalg.norm(result.errors, axis=1)):
                if z == level:
                    expected[np.searchsorted(result.axis, y), np.searchsorted(result.axis, x)] = e * 1e3
            assert_same_map(next(shown), expected)
    rows = panels(fig)[:: len(levels)]
    assert [ax.get_ylabel().split("\n")[0] for ax in rows] == list(maps)


# ---- the drawing shortcuts change nothing that is drawn -------------------------------


@pytest.mark.parametrize("scale", ["linear", "log"])
def test_in_view_keeps_the_ticks_matplotlib_draws(scale):
    fig, axes = plots.figure(4.0, 3.0, left=0.7, right=0.2, bottom=0.5, top=0.3)
    ax = axes[0, 0]
    ax.plot([0.013, 7.7], [0.013, 7.7])
    ax.set_xscale(scale)
    locator = LogLocator() if scale == "log" else MaxNLocator()
    ax.xaxis.set_major_locator(locator)
    every = np.asarray(locator())
    low, high = ax.get_xlim()
    drawn = every[(every >= low) & (every <= high)]
    assert drawn.size < every.size  # the default returns ticks outside the view: they go
    wrapped = plots.InView(locator)
    ax.xaxis.set_major_locator(wrapped)
    np.testing.assert_array_equal(wrapped(), drawn)


def test_plain_powers_are_the_mathtext_labels_in_unicode():
    fig, axes = plots.figure(4.0, 3.0, left=0.7, right=0.2, bottom=0.5, top=0.3)
    ax = axes[0, 0]
    ax.set_yscale("log")
    ax.set_ylim(0.065, 0.75)  # less than a decade: minor ticks are labelled 2x10^-1 ...
    locs = np.array([0.1, 0.2, 0.3, 0.4, 0.6])
    mathtext = LogFormatterSciNotation(labelOnlyBase=False)
    mathtext.set_axis(ax.yaxis)
    plain = plots.PlainPowers(LogFormatterSciNotation(labelOnlyBase=False))
    plain.set_axis(ax.yaxis)
    expected = [s.replace("$\\mathdefault{", "").replace("}$", "").replace("\\times", "\u00d7") for s in mathtext.format_ticks(locs)]
    expected = [re.sub(r"\^\{(-?\d+)\}?", lambda m: m.group(1).translate(plots._SUPERSCRIPT), s) for s in expected]
    assert (
        plain.format_ticks(locs)
        == expected
        == ["10\u207b\u00b9", "2\u00d710\u207b\u00b9", "3\u00d710\u207b\u00b9", "4\u00d710\u207b\u00b9", "6\u00d710\u207b\u00b9"]
    )
    assert plots.PlainPowers(FixedFormatter(["a [mm]"]))(0.5, 0) == "a [mm]"  # not a power: unchanged


@pytest.mark.parametrize("enabled", [True, False])
def test_a_figure_is_freed_when_its_function_returns(tmp_path, monkeypatch, rng, enabled):
    """No figure is left for a later (full) collection, and the collector's state is the caller's."""
    figures = []
    real = plots.save

    def watch(fig, path):
        figures.append(weakref.ref(fig))
        return real(fig, path)

    monkeypatch.setattr(plots, "save", watch)
    gc.collect()
    if not enabled:
        gc.disable()
    try:
        plots.stiffness_map(GRID_MM, GRID_MM, workspace_map(rng, 20.0), tmp_path / "stiffness_map.png")
        accuracy_plot.accuracy_slices(accuracy_map(rng, 5e-4), "nominal", tmp_path / "map.png")
        assert gc.isenabled() is enabled
        assert len(figures) == 2 and all(ref() is None for ref in figures)  # freed before any collection of ours
    finally:
        gc.enable()


def test_figure_refuses_margins_without_room():
    with pytest.raises(ValueError, match="no room"):
        plots.figure(2.0, 2.0, left=1.0, right=1.0, bottom=0.5, top=0.5)


def test_accuracy_slices(tmp_path, saved, monkeypatch, rng):
    result = accuracy_map(rng, 5e-4)
    accuracy_plot.accuracy_slices(result, "machine tilted, controller model nominal", tmp_path / "map.png")
    fig = saved["map.png"]
    check_figure(fig, monkeypatch)
    levels = accuracy_plot.slice_levels(result)
    norms_mm = np.linalg.norm(result.errors, axis=1) * 1e3
    for shown, level in zip(meshes(fig), levels):
        on = result.targets[:, 2] == level
        assert np.nanmax(np.ma.filled(shown, np.nan)) == pytest.approx(norms_mm[on].max(), abs=1e-12)
        assert np.ma.count(shown) == on.sum()  # one coloured cell per target of the slice
    assert f"max {result.max * 1e3:.3g} mm" in fig.get_suptitle()
