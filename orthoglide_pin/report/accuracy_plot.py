"""Picture of an accuracy map: |TCP error| on z slices of the workspace (matplotlib, Agg).

One linear colour scale from 0 to the map's largest error for every panel, so that the
colour bar reads the same numbers as the table (max, rms) and an exact zero is drawn as
zero; blank cells are targets outside the controller model's workspace.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..study.accuracy import AccuracyMap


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


def accuracy_slices(result: AccuracyMap, title: str, path: str | Path) -> Path:
    """Write ``path`` (PNG): |error| [mm] on z slices, one shared colour scale."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    levels = slice_levels(result)
    axis_mm = result.axis * 1e3
    index = {round(v, 12): k for k, v in enumerate(result.axis.tolist())}
    vmax = max(result.max * 1e3, 1e-12)
    fig, axes = plt.subplots(1, len(levels), figsize=(4.4 * len(levels) + 1.0, 4.4), squeeze=False, layout="constrained")
    for ax, level in zip(axes[0], levels):
        values = np.full((len(axis_mm), len(axis_mm)), np.nan)
        on = np.abs(result.targets[:, 2] - level) < 1e-12
        for (x, y, _), e in zip(result.targets[on], result.norms[on]):
            values[index[round(y, 12)], index[round(x, 12)]] = e * 1e3
        mesh = ax.pcolormesh(axis_mm, axis_mm, np.ma.masked_invalid(values), shading="nearest", cmap="viridis", vmin=0.0, vmax=vmax)
        ax.set_title(f"z = {level * 1e3:g} mm (max {np.nanmax(values):.3g} mm)", fontsize=9)
        ax.set_xlabel("target x [mm]")
        ax.set_ylabel("target y [mm]")
        ax.set_aspect("equal")
    fig.colorbar(mesh, ax=axes[0].tolist(), label="|TCP error| [mm] (linear, from 0)")
    fig.suptitle(f"{title}: max {result.max * 1e3:.3g} mm, rms {result.rms * 1e3:.3g} mm (blank: outside the workspace)", fontsize=10)
    path = Path(path)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path
