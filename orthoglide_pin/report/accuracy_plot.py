"""Picture of an accuracy map: |TCP error| on z slices of the workspace (matplotlib, Agg).

One linear colour scale from 0 to the map's largest error for every panel, so that the
colour bar reads the same numbers as the table (max, rms) and an exact zero is drawn as
zero; blank cells are targets outside the controller model's workspace.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..study.accuracy import AccuracyMap
from .figure_garbage import freed_young


def slice_levels(result: AccuracyMap, count: int = 3) -> list[float]:
    """z values [m] of the slices shown: the one with the largest error, then the lowest,
    highest and middle levels holding at least half as many targets as the fullest one,
    up to ``count`` distinct levels."""
    z = result.targets[:, 2]
    present, counts = np.unique(z, return_counts=True)
    full = present[counts * 2 >= counts.max()]
    worst = float(z[int(np.argmax(result.norms))])
    levels = [worst]
    for candidate in (float(full[0]), float(full[-1]), float(full[len(full) // 2])):
        if len(levels) < count and all(abs(candidate - v) > 1e-12 for v in levels):
            levels.append(candidate)
    return sorted(levels)


@freed_young
def accuracy_slices(result: AccuracyMap, title: str, path: str | Path) -> Path:
    """Write ``path`` (PNG): |error| [mm] on z slices, one shared colour scale and one pair
    of x-y axes shared by the panels (named and ticked on the outer ones)."""
    from . import plots  # matplotlib only when a picture is asked for

    levels = slice_levels(result)
    vmax = max(result.max * 1e3, 1e-12)
    width = 4.0 * len(levels) + 1.45
    fig, axes = plots.figure(width, 4.4, left=0.75, right=1.4, bottom=0.55, top=0.75, cols=len(levels), wgap=0.3, share=True, dpi=100)
    for ax, level in zip(axes[0], levels):
        mesh = _slice(ax, result, level, vmax)
        ax.label_outer(remove_inner_ticks=True)
        worst = result.norms[np.abs(result.targets[:, 2] - level) < 1e-12].max() * 1e3
        plots.title(ax, f"z = {level * 1e3:g} mm (max {worst:.3g} mm)", fontsize=9)
    colorbar_axes = fig.add_axes((1.0 - 1.05 / width, 0.55 / 4.4, 0.2 / width, 1.0 - 1.3 / 4.4))
    plots.colorbar(fig, mesh, "|TCP error| [mm] (linear, from 0)", cax=colorbar_axes)
    fig.suptitle(f"{title}: max {result.max * 1e3:.3g} mm, rms {result.rms * 1e3:.3g} mm (blank: outside the workspace)", fontsize=10)
    return plots.save(fig, path)


@freed_young
def accuracy_comparison(maps: dict[str, AccuracyMap], path: str | Path) -> Path:
    """Write ``path`` (PNG): one row per controller model, the same z slices (those of
    the first map) and one linear colour scale from 0 for every panel."""
    from . import plots  # matplotlib only when a picture is asked for

    first = next(iter(maps.values()))
    levels = slice_levels(first)
    vmax = max(max(m.max for m in maps.values()) * 1e3, 1e-12)
    width, height = 3.6 * len(levels) + 1.35, 3.1 * len(maps) + 0.3
    # A fixed layout (margins in inches; the constrained layout engine took most of the
    # section's plotting time) and one pair of x-y axes shared by every panel, named and
    # ticked on the outer ones: columns are titled with their slice, rows with their
    # controller model (beside the y axis), instead of nine titles, nine pairs of axis
    # labels and nine sets of ticks (each tick is a few milliseconds).
    fig, axes = plots.figure(
        width, height, left=0.9, right=1.3, bottom=0.55, top=0.75, rows=len(maps), cols=len(levels), wgap=0.3, hgap=0.3, share=True, dpi=90
    )
    for row, (label, result) in zip(axes, maps.items()):
        for ax, level in zip(row, levels):
            mesh = _slice(ax, result, level, vmax)
            ax.label_outer(remove_inner_ticks=True)
        row[0].set_ylabel(f"{label}\ntarget y [mm]", fontsize=8)
    for ax, level in zip(axes[0], levels):
        plots.title(ax, f"z = {level * 1e3:g} mm", fontsize=9)
    colorbar_axes = fig.add_axes((1.0 - 0.95 / width, 0.55 / height, 0.2 / width, 1.0 - 1.3 / height))
    plots.colorbar(fig, mesh, "|TCP error| [mm] (linear, from 0)", cax=colorbar_axes)
    fig.suptitle("TCP error of the true machine per controller model (blank: outside the workspace)", fontsize=10)
    return plots.save(fig, path)


def _slice(ax, result: AccuracyMap, level: float, vmax: float):
    axis_mm = result.axis * 1e3
    index = {round(v, 12): k for k, v in enumerate(result.axis.tolist())}
    values = np.full((len(axis_mm), len(axis_mm)), np.nan)
    on = np.abs(result.targets[:, 2] - level) < 1e-12
    for (x, y, _), e in zip(result.targets[on], result.norms[on]):
        values[index[round(y, 12)], index[round(x, 12)]] = e * 1e3
    mesh = ax.pcolormesh(axis_mm, axis_mm, np.ma.masked_invalid(values), shading="nearest", cmap="viridis", vmin=0.0, vmax=vmax)
    from . import plots

    plots.workspace_axes(ax, "target", fontsize=8)
    return mesh
