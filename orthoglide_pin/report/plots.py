"""Figures of the report (matplotlib, Agg backend). Every axis names its unit."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def _save(fig, path: Path, tight: bool = True) -> Path:
    if tight:  # the layout engine measures every text: a fixed layout (subplots_adjust) is cheaper
        fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def sensitivity_heatmap(J: np.ndarray, readings, parameters, units, path: Path) -> Path:
    """12 x k reading sensitivity, mm per mm or per deg."""
    fig, ax = plt.subplots(figsize=(max(6.0, 0.32 * len(parameters) + 2.5), 5.0))
    vmax = float(np.max(np.abs(J))) or 1.0
    im = ax.imshow(J, cmap="RdBu_r", vmin=-vmax, vmax=vmax, aspect="auto")
    ax.set_xticks(range(len(parameters)), [f"{p} [{u}]" for p, u in zip(parameters, units)], rotation=90, fontsize=7)
    ax.set_yticks(range(len(readings)), readings)
    ax.set_xlabel("parameter [unit]")
    ax.set_ylabel("reading")
    fig.colorbar(im, ax=ax, label="d(reading)/d(parameter) [mm per mm or per deg]")
    ax.set_title("Sensitivity of the twelve gauge readings (full model)")
    return _save(fig, path)


#: Markers and line styles that keep coinciding curves apart (each set also shifted sideways).
_MARKERS = ("o", "s", "^", "D", "v", "P", "X")
_LINES = ("-", "--", ":", "-.")
#: Singular values below this fraction of the largest count as zero (the numerical rank).
ZERO_SINGULAR_VALUE = 1e-9


def singular_values(sets: dict[str, np.ndarray], path: Path) -> Path:
    """Singular values per parameter set; zero ones (rank deficiency) are not plotted as
    numbers but counted in the legend and marked with a cross at the bottom of the axis.
    Sets whose values coincide (rho and L) are shifted sideways and drawn with their own
    marker, so that every set is visible."""
    fig, ax = plt.subplots(figsize=(6.5, 4.0))
    count = len(sets)
    for k, (name, s) in enumerate(sets.items()):
        s = np.asarray(s, dtype=float)
        index = np.arange(1, s.size + 1) + 0.12 * (k - (count - 1) / 2)
        nonzero = s > ZERO_SINGULAR_VALUE * (s.max() if s.size else 0.0)
        zeros = int((~nonzero).sum())
        label = name if not zeros else f"{name}: {zeros} zero (rank deficient, x at the bottom)"
        line = ax.semilogy(index[nonzero], s[nonzero], marker=_MARKERS[k % len(_MARKERS)], linestyle=_LINES[k % len(_LINES)], label=label)[
            0
        ]
        if zeros:
            ax.plot(index[~nonzero], np.full(zeros, 0.0), "x", color=line.get_color(), clip_on=False, transform=ax.get_xaxis_transform())
    ax.set_xlabel("index (sets shifted sideways so that coinciding values stay visible)")
    ax.set_ylabel("singular value [mm per mm or per deg]")
    ax.set_title("Singular values of the reading Jacobian per parameter set")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    return _save(fig, path)


def std_vs_sigma(sigmas_mm: np.ndarray, curves: dict[str, np.ndarray], path: Path) -> Path:
    """Std of each estimate against sigma; curves that coincide (drho_x and dL_x differ by
    0.2 %) get their own marker and line style so that both are visible."""
    fig, ax = plt.subplots(figsize=(6.5, 4.0))
    for k, (name, values) in enumerate(curves.items()):
        ax.loglog(
            sigmas_mm, values, marker=_MARKERS[k % len(_MARKERS)], linestyle=_LINES[k % len(_LINES)], markersize=7 - 2 * k, label=name
        )
    ax.set_xlabel("gauge noise sigma [mm]")
    ax.set_ylabel("std of the estimate [mm]")
    ax.set_title("Estimate precision, eq. (12) with the correlated noise of eq. (14)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    return _save(fig, path)


def workspace_difference(x_mm, y_mm, maps: dict[str, np.ndarray], path: Path, slice_text: str = "z = 0 mm") -> Path:
    """Full-vs-PSS TCP difference over a slice of the workspace (log10 mm; the titles name the slice);
    NaN (blank) where the actuators cannot reach. Differences below 1e-16 mm (exact zeros
    included) are drawn at -16 and counted in the panel's title, not silently clipped;
    each title gives the map's largest value, the number the colour bar tops out at."""
    fig, axes = plt.subplots(1, len(maps), figsize=(5.2 * len(maps), 4.2))
    axes = np.atleast_1d(axes)
    for ax, (title, values) in zip(axes, maps.items()):
        floor = (values < 1e-16) & ~np.isnan(values)
        shown = np.where(np.isnan(values), np.nan, np.log10(np.maximum(values, 1e-16)))
        im = ax.pcolormesh(x_mm, y_mm, np.ma.masked_invalid(shown), shading="auto", cmap="viridis")
        ax.set_xlabel("TCP x [mm]")
        ax.set_ylabel("TCP y [mm]")
        floor_note = f"; {int(floor.sum())} cell(s) < 1e-16 mm drawn at -16" if floor.any() else ""
        ax.set_title(f"{title}\n{slice_text}\nmax {np.nanmax(values):.3g} mm{floor_note}", fontsize=8)
        ax.set_aspect("equal")
        fig.colorbar(im, ax=ax, label="log10 |TCP full - TCP PSS| [mm]")
    return _save(fig, path)


def monte_carlo_histograms(errors_mm: np.ndarray, predicted_std_mm: np.ndarray, labels, path: Path) -> Path:
    n = errors_mm.shape[1]
    cols = 3
    rows = int(np.ceil(n / cols))
    width, height = 11.0, 2.8 * rows
    fig, axes = plt.subplots(rows, cols, figsize=(width, height))
    # A fixed layout (margins in inches) instead of tight_layout: a third of the figure's time.
    fig.subplots_adjust(left=0.55 / width, right=1.0 - 0.35 / width, bottom=0.45 / height, top=1.0 - 0.3 / height, wspace=0.3, hspace=0.45)
    for k, ax in enumerate(np.ravel(axes)):
        if k >= n:
            ax.axis("off")
            continue
        e = errors_mm[:, k]
        ax.hist(e, bins=30, density=True, alpha=0.6, color="tab:blue", label=f"sample: {e.size} Monte Carlo fits")
        s = predicted_std_mm[k]
        x = np.linspace(-4 * s, 4 * s, 200)
        ax.plot(x, np.exp(-0.5 * (x / s) ** 2) / (s * np.sqrt(2 * np.pi)), "r-", label="formula: normal law, eq. (12) std")
        ax.set_title(f"{labels[k]}: sample std {e.std(ddof=1):.3g} mm, formula {s:.3g} mm", fontsize=9)
        ax.set_xlabel("estimate - truth [mm]")
        ax.locator_params(axis="x", nbins=5)
        ax.set_ylabel("density [1/mm]")
    for ax in np.ravel(axes)[:n]:
        ax.legend(fontsize=6, loc="upper right")
    return _save(fig, path, tight=False)


def stiffness_map(x_mm, y_mm, values: np.ndarray, path: Path) -> Path:
    """Smallest translational eigen-stiffness [N/um] over the z = 0 slice; NaN (blank) out of reach."""
    fig, ax = plt.subplots(figsize=(5.4, 4.4))
    fig.subplots_adjust(left=0.75 / 5.4, right=1.0 - 0.2 / 5.4, bottom=0.55 / 4.4, top=1.0 - 0.55 / 4.4)  # fixed layout
    im = ax.pcolormesh(x_mm, y_mm, np.ma.masked_invalid(values), shading="auto", cmap="viridis")
    ax.set_xlabel("TCP x [mm]")
    ax.set_ylabel("TCP y [mm]")
    ax.set_title(
        f"smallest translational eigen-stiffness, z = 0 slice\nmin {np.nanmin(values):.3g}, max {np.nanmax(values):.3g} N/um", fontsize=9
    )
    ax.set_aspect("equal")
    fig.colorbar(im, ax=ax, label="k_min [N/um]")
    return _save(fig, path, tight=False)


def design_std_bars(parameters, stds: dict[str, list[float]], path: Path) -> Path:
    """Std of each parameter [mm or deg] per protocol (grouped bars, log scale)."""
    fig, ax = plt.subplots(figsize=(7.0, 3.8))
    fig.subplots_adjust(
        left=1.05 / 7.0, right=1.0 - 0.15 / 7.0, bottom=0.75 / 3.8, top=1.0 - 0.35 / 3.8
    )  # fixed: cheaper than tight_layout
    width = 0.8 / max(len(stds), 1)
    x = np.arange(len(parameters))
    for k, (label, values) in enumerate(stds.items()):
        ax.bar(x + (k - (len(stds) - 1) / 2) * width, values, width, label=label)
    ax.set_xticks(x, parameters, rotation=30, fontsize=8)
    ax.set_yscale("log")
    ax.set_ylabel("std of the estimate [mm]")
    ax.set_title("Std of each parameter: the paper's protocol against designed ones")
    ax.legend(fontsize=8)
    return _save(fig, path, tight=False)


def tcp_std_maps(x_mm, y_mm, maps: dict[str, np.ndarray], path: Path) -> Path:
    """TCP std [mm] over the z = 0 slice of the workspace per protocol, one colour scale;
    NaN (blank) where the actuators cannot reach; each title gives the map's largest value."""
    width = 4.6 * len(maps)
    fig, axes = plt.subplots(1, len(maps), figsize=(width, 4.0))
    fig.subplots_adjust(left=0.75 / width, right=1.0 - 0.2 / width, bottom=0.55 / 4.0, top=1.0 - 0.55 / 4.0, wspace=0.35)  # fixed layout
    axes = np.atleast_1d(axes)
    vmax = max(float(np.nanmax(v)) for v in maps.values())
    for ax, (title, values) in zip(axes, maps.items()):
        im = ax.pcolormesh(x_mm, y_mm, np.ma.masked_invalid(values), shading="auto", cmap="magma", vmin=0.0, vmax=vmax)
        ax.set_xlabel("TCP x [mm]")
        ax.set_ylabel("TCP y [mm]")
        ax.set_title(f"{title}\nz = 0 slice, max {np.nanmax(values):.3g} mm", fontsize=9)
        ax.set_aspect("equal")
        fig.colorbar(im, ax=ax, label="TCP std [mm]")
    return _save(fig, path, tight=False)
