"""Figures of the report (matplotlib's Agg renderer, no pyplot). Every axis names its unit.

The figures cost a fraction of what matplotlib's defaults make them cost (issue 10; the
numbers are in the commit messages):

- a fixed layout, every margin and gap in inches (:func:`figure`), instead of
  ``tight_layout`` or the constrained layout: those engines draw the figure once more to
  measure every text;
- titles at a fixed height (:func:`title`): the automatic one measures the tick labels of
  the axes and of its colour bars at every draw;
- histograms as one step patch (``stairs``) instead of one rectangle per bin, one legend per
  figure when every panel would repeat it;
- PNG written at zlib level 1 (:data:`PNG_OPTIONS`): the Monte Carlo figure encodes in
  43 ms instead of 66 at the default level 6, the file ~5 % larger;
- every figure built with the cyclic garbage collector paused (:func:`freed_young`): its
  objects die young instead of waiting for full collections of the report's heap.

Every figure leaves through :func:`save`, the one place a test can look at the figure's
artists (labels, data) before they become pixels.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from matplotlib.ticker import FixedLocator, Formatter, Locator, LogFormatterMathtext, LogLocator, MaxNLocator, NullLocator

from .figure_garbage import freed_young

#: Dots per inch of the PNG files (the 7-point tick labels of the heat map stay readable).
DPI = 110
#: Pillow's PNG options: zlib level 1 encodes ~1.5x faster than the default 6, files ~5 % larger.
PNG_OPTIONS = {"compress_level": 1}


def figure(
    width: float,
    height: float,
    *,
    left: float,
    right: float,
    bottom: float,
    top: float,
    rows: int = 1,
    cols: int = 1,
    wgap: float = 0.0,
    hgap: float = 0.0,
    share: bool = False,
    dpi: float = DPI,
) -> tuple[Figure, np.ndarray]:
    """A ``width`` x ``height`` figure [in] and its ``rows`` x ``cols`` axes (a 2-D array),
    with fixed margins and gaps between the axes [in]: no layout engine measures the texts.
    ``share``: every axes shares the first one's x and y axes (same data coordinates).

    Raises:
        ValueError: if the margins and gaps leave no room for the axes.
    """
    cell_w = (width - left - right - (cols - 1) * wgap) / cols
    cell_h = (height - bottom - top - (rows - 1) * hgap) / rows
    if cell_w <= 0 or cell_h <= 0:
        raise ValueError(f"figure {width} x {height} in: the margins and gaps leave no room for {rows} x {cols} axes")
    fig = Figure(figsize=(width, height), dpi=dpi)  # the dpi of the file, so that text sizes measured once stay valid
    grid = fig.add_gridspec(
        rows,
        cols,
        left=left / width,
        right=1.0 - right / width,
        bottom=bottom / height,
        top=1.0 - top / height,
        wspace=wgap / cell_w,  # matplotlib's gaps are fractions of the mean axes size
        hspace=hgap / cell_h,
    )
    axes = np.empty((rows, cols), dtype=object)
    for r in range(rows):
        for c in range(cols):
            shared = axes[0, 0] if share and (r or c) else None
            axes[r, c] = fig.add_subplot(grid[r, c], sharex=shared, sharey=shared)
    return fig, axes


def title(ax, text: str, **kwargs) -> None:
    """Title at the top of ``ax``: an explicit height turns off matplotlib's search for
    ticks above the axes (nothing of ours is there), which measures every y tick label."""
    ax.set_title(text, y=1.0, **kwargs)


class InView(Locator):
    """The ticks of ``locator`` that lie inside the view, computed at draw time like
    matplotlib's own: the same ticks are drawn, but matplotlib builds, formats (several
    times a draw) and lays out a tick object with lines and texts for every location a
    locator returns, seen or not, and the default locators return one or two beyond
    each end."""

    def __init__(self, locator: Locator):
        self.locator = locator

    def set_axis(self, axis) -> None:
        super().set_axis(axis)
        self.locator.set_axis(axis)

    def __call__(self) -> np.ndarray:
        locs = np.asarray(self.locator(), dtype=float)
        scale = self.axis.get_transform()
        a, b = sorted(scale.transform(np.asarray(self.axis.get_view_interval(), dtype=float)))
        slack = 1e-10 * (b - a)  # matplotlib's tolerance for a tick on the edge of the view
        with np.errstate(invalid="ignore", divide="ignore"):  # log scale: ticks <= 0 become NaN and go
            where = scale.transform(locs) if locs.size else locs
        return locs[(where >= a - slack) & (where <= b + slack)]

    def tick_values(self, vmin: float, vmax: float):
        return self.locator.tick_values(vmin, vmax)

    def nonsingular(self, v0: float, v1: float):
        return self.locator.nonsingular(v0, v1)

    def view_limits(self, vmin: float, vmax: float):
        return self.locator.view_limits(vmin, vmax)


#: matplotlib's mathtext log labels: $\mathdefault{10^{-5}}$, $\mathdefault{2\times10^{-1}}$, signs included.
_MATHTEXT_POWER = re.compile(r"^\$\\mathdefault\{(-?)(?:([0-9.]+)\\times)?10\^\{(-?[0-9]+)\}\}\$$")
_SUPERSCRIPT = str.maketrans("-0123456789", "\u207b\u2070\u00b9\u00b2\u00b3\u2074\u2075\u2076\u2077\u2078\u2079")


class PlainPowers(Formatter):
    """matplotlib's log-axis labels, 10^-5 or 2x10^-1, written with Unicode superscripts
    instead of mathtext: the same label and the same choice of labelled ticks, without a
    mathtext parse (tens of milliseconds for each distinct label). Labels of another
    form pass through unchanged."""

    def __init__(self, formatter: Formatter):
        self.formatter = formatter

    def set_axis(self, axis) -> None:
        super().set_axis(axis)
        self.formatter.set_axis(axis)

    def set_locs(self, locs) -> None:
        self.formatter.set_locs(locs)

    def __call__(self, x, pos=None) -> str:
        label = self.formatter(x, pos)
        match = _MATHTEXT_POWER.match(label)
        if match is None:
            return label
        sign, coefficient, exponent = match.groups()
        times = f"{coefficient}\u00d7" if coefficient else ""
        return f"{sign}{times}10{exponent.translate(_SUPERSCRIPT)}"


def lighten(fig: Figure) -> None:
    """Before the draw: wrap every tick locator of ``fig`` in :class:`InView` (fixed and
    null ones need not) and every log-axis formatter in :class:`PlainPowers`."""
    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis):
            for locator, setter in ((axis.get_major_locator(), axis.set_major_locator), (axis.get_minor_locator(), axis.set_minor_locator)):
                if not isinstance(locator, (FixedLocator, NullLocator, InView)):
                    setter(InView(locator))
            for formatter, setter in (
                (axis.get_major_formatter(), axis.set_major_formatter),
                (axis.get_minor_formatter(), axis.set_minor_formatter),
            ):
                if isinstance(formatter, LogFormatterMathtext):
                    setter(PlainPowers(formatter))


def workspace_axes(ax, what: str = "TCP", fontsize: float | None = None) -> None:
    """x-y axes of a workspace slice [mm], equal scales, about four ticks an axis (the
    default puts up to nine: each a few milliseconds of tick object and text)."""
    ax.set_xlabel(f"{what} x [mm]", fontsize=fontsize)
    ax.set_ylabel(f"{what} y [mm]", fontsize=fontsize)
    ax.set_aspect("equal")
    ax.locator_params(nbins=4)


def colorbar(fig: Figure, mappable, label: str, **kwargs):
    """Colour bar of ``mappable`` with about five ticks (the default locator puts up to ten
    on a tall bar: each tick is a few milliseconds of tick object and text)."""
    bar = fig.colorbar(mappable, label=label, **kwargs)
    bar.locator = MaxNLocator(nbins=5)
    return bar


def log_grid(ax) -> None:
    """Grid on a log-log or semi-log axes: minor ticks and lines at 2 and 5 of each decade
    only (the default 2, 3, ..., 9 build up to eight tick objects a decade)."""
    for axis in (ax.xaxis, ax.yaxis):
        if axis.get_scale() == "log":
            axis.set_minor_locator(LogLocator(subs=(2.0, 5.0)))
    ax.grid(True, which="both", alpha=0.3)


def save(fig: Figure, path: Path | str) -> Path:
    """Write ``fig`` as a PNG at its own dpi (one draw); the figure is garbage afterwards
    (no pyplot, nothing to close)."""
    path = Path(path)
    lighten(fig)
    fig.savefig(path, dpi=fig.dpi, pil_kwargs=PNG_OPTIONS)
    return path


@freed_young
def sensitivity_heatmap(J: np.ndarray, readings, parameters, units, path: Path) -> Path:
    """12 x k reading sensitivity, mm per mm or per deg."""
    names = [f"{p} [{u}]" for p, u in zip(parameters, units)]
    # room under the axes for the longest rotated 7-point name (~0.06 in a character) and the axis label
    bottom = 0.06 * max((len(n) for n in names), default=0) + 0.45
    width = max(6.0, 0.32 * len(parameters) + 2.5)
    fig, axes = figure(width, 3.5 + bottom, left=0.6, right=0.75, bottom=bottom, top=0.35)
    ax = axes[0, 0]
    vmax = float(np.max(np.abs(J))) or 1.0
    im = ax.imshow(J, cmap="RdBu_r", vmin=-vmax, vmax=vmax, aspect="auto")
    ax.set_xticks(range(len(parameters)), names, rotation=90, fontsize=7)
    ax.set_yticks(range(len(readings)), readings)
    ax.set_xlabel("parameter [unit]")
    ax.set_ylabel("reading")
    colorbar(fig, im, "d(reading)/d(parameter) [mm per mm or per deg]", ax=ax, fraction=0.06, pad=0.02)
    title(ax, "Sensitivity of the twelve gauge readings (full model)")
    return save(fig, path)


#: Markers and line styles that keep coinciding curves apart (each set also shifted sideways).
_MARKERS = ("o", "s", "^", "D", "v", "P", "X")
_LINES = ("-", "--", ":", "-.")
#: Singular values below this fraction of the largest count as zero (the numerical rank).
ZERO_SINGULAR_VALUE = 1e-9


@freed_young
def singular_values(sets: dict[str, np.ndarray], path: Path) -> Path:
    """Singular values per parameter set; zero ones (rank deficiency) are not plotted as
    numbers but counted in the legend and marked with a cross at the bottom of the axis.
    Sets whose values coincide (rho and L) are shifted sideways and drawn with their own
    marker, so that every set is visible."""
    fig, axes = figure(6.5, 4.0, left=0.85, right=0.15, bottom=0.55, top=0.35)
    ax = axes[0, 0]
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
    ax.set_xlabel("index [-] (sets shifted sideways so that coinciding values stay visible)")
    ax.set_ylabel("singular value [mm per mm or per deg]")
    title(ax, "Singular values of the reading Jacobian per parameter set")
    log_grid(ax)
    ax.legend(fontsize=8)
    return save(fig, path)


@freed_young
def std_vs_sigma(sigmas_mm: np.ndarray, curves: dict[str, np.ndarray], path: Path) -> Path:
    """Std of each estimate against sigma; curves that coincide (drho_x and dL_x differ by
    0.2 %) get their own marker and line style so that both are visible."""
    fig, axes = figure(6.5, 4.0, left=0.85, right=0.2, bottom=0.55, top=0.35)
    ax = axes[0, 0]
    for k, (name, values) in enumerate(curves.items()):
        ax.loglog(
            sigmas_mm, values, marker=_MARKERS[k % len(_MARKERS)], linestyle=_LINES[k % len(_LINES)], markersize=7 - 2 * k, label=name
        )
    ax.set_xlabel("gauge noise sigma [mm]")
    ax.set_ylabel("std of the estimate [mm]")
    title(ax, "Estimate precision, eq. (12) with the correlated noise of eq. (14)")
    log_grid(ax)
    ax.legend(fontsize=8)
    return save(fig, path)


@freed_young
def workspace_difference(x_mm, y_mm, maps: dict[str, np.ndarray], path: Path, slice_text: str = "z = 0 mm") -> Path:
    """Full-vs-PSS TCP difference over a slice of the workspace (log10 mm; the titles name the slice);
    NaN (blank) where the actuators cannot reach. Differences below 1e-16 mm (exact zeros
    included) are drawn at -16 and counted in the panel's title, not silently clipped;
    each title gives the map's largest value, the number the colour bar tops out at."""
    fig, axes = figure(5.2 * len(maps), 4.2, left=0.75, right=0.45, bottom=0.55, top=0.6, cols=len(maps), wgap=0.8)
    for ax, (name, values) in zip(axes[0], maps.items()):
        floor = (values < 1e-16) & ~np.isnan(values)
        shown = np.where(np.isnan(values), np.nan, np.log10(np.maximum(values, 1e-16)))
        im = ax.pcolormesh(x_mm, y_mm, np.ma.masked_invalid(shown), shading="auto", cmap="viridis")
        workspace_axes(ax)
        floor_note = f"; {int(floor.sum())} cell(s) < 1e-16 mm drawn at -16" if floor.any() else ""
        title(ax, f"{name}\n{slice_text}\nmax {np.nanmax(values):.3g} mm{floor_note}", fontsize=8)
        colorbar(fig, im, "log10 |TCP full - TCP PSS| [mm]", ax=ax)
    return save(fig, path)


@freed_young
def monte_carlo_histograms(errors_mm: np.ndarray, predicted_std_mm: np.ndarray, labels, path: Path) -> Path:
    """Histogram of each estimate's Monte Carlo error [mm] (density, 30 bins) against the
    normal law of eq. (12)'s std; one legend for the figure, above the panels. The panels
    of a row (estimates of one kind, about the same std) share their density axis, named
    and numbered on the left one."""
    n = errors_mm.shape[1]
    cols = 3
    rows = int(np.ceil(n / cols))
    fig, axes = figure(11.0, 0.5 + 2.8 * rows, left=0.75, right=0.2, bottom=0.45, top=0.75, rows=rows, cols=cols, wgap=0.35, hgap=1.0)
    for k, ax in enumerate(np.ravel(axes)):
        if k >= n:
            ax.axis("off")
            continue
        e = errors_mm[:, k]
        density, edges = np.histogram(e, bins=30, density=True)
        bars = ax.stairs(density, edges, fill=True, alpha=0.6, color="tab:blue", label=f"sample: {e.size} Monte Carlo fits per estimate")
        s = predicted_std_mm[k]
        x = np.linspace(-4 * s, 4 * s, 200)
        (law,) = ax.plot(x, np.exp(-0.5 * (x / s) ** 2) / (s * np.sqrt(2 * np.pi)), "r-", label="formula: normal law, eq. (12) std")
        title(ax, f"{labels[k]}\nsample std {e.std(ddof=1):.3g} mm, formula {s:.3g} mm", fontsize=9)
        ax.set_xlabel("estimate - truth [mm]")
        ax.locator_params(nbins=4)  # a few ticks: nine panels of tick objects and texts
        if k % cols:
            ax.sharey(axes.flat[k - k % cols])
            ax.tick_params(axis="y", labelleft=False)
        else:
            ax.set_ylabel("density [1/mm]")
    if n:
        fig.legend(handles=[bars, law], loc="upper center", ncols=2, fontsize=9, frameon=False)
    return save(fig, path)


@freed_young
def stiffness_map(x_mm, y_mm, values: np.ndarray, path: Path) -> Path:
    """Smallest translational eigen-stiffness [N/um] over the z = 0 slice; NaN (blank) out of reach."""
    fig, axes = figure(5.4, 4.4, left=0.75, right=0.2, bottom=0.55, top=0.55)
    ax = axes[0, 0]
    im = ax.pcolormesh(x_mm, y_mm, np.ma.masked_invalid(values), shading="auto", cmap="viridis")
    workspace_axes(ax)
    title(
        ax,
        f"smallest translational eigen-stiffness, z = 0 slice\nmin {np.nanmin(values):.3g}, max {np.nanmax(values):.3g} N/um",
        fontsize=9,
    )
    colorbar(fig, im, "k_min [N/um]", ax=ax)
    return save(fig, path)


@freed_young
def design_std_bars(parameters, stds: dict[str, list[float]], path: Path) -> Path:
    """Std of each parameter [mm or deg] per protocol (grouped bars, log scale); the legend
    right of the axes, where no bar can hide behind it."""
    fig, axes = figure(8.6, 3.8, left=1.05, right=1.75, bottom=0.75, top=0.35)
    ax = axes[0, 0]
    width = 0.8 / max(len(stds), 1)
    x = np.arange(len(parameters))
    for k, (label, values) in enumerate(stds.items()):
        ax.bar(x + (k - (len(stds) - 1) / 2) * width, values, width, label=label)
    ax.set_xticks(x, parameters, rotation=30, fontsize=8)
    ax.set_xlabel("parameter")
    ax.set_yscale("log")
    ax.set_ylabel("std of the estimate [mm]")
    title(ax, "Std of each parameter: the paper's protocol against designed ones")
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    return save(fig, path)


@freed_young
def tcp_std_maps(x_mm, y_mm, maps: dict[str, np.ndarray], path: Path) -> Path:
    """TCP std [mm] over the z = 0 slice of the workspace per protocol, one colour scale
    (one colour bar for every panel); NaN (blank) where the actuators cannot reach; each
    title gives the map's largest value."""
    fig, axes = figure(4.2 * len(maps) + 1.2, 4.0, left=0.75, right=0.8, bottom=0.55, top=0.55, cols=len(maps), wgap=0.9)
    vmax = max(float(np.nanmax(v)) for v in maps.values())
    for ax, (name, values) in zip(axes[0], maps.items()):
        im = ax.pcolormesh(x_mm, y_mm, np.ma.masked_invalid(values), shading="auto", cmap="magma", vmin=0.0, vmax=vmax)
        workspace_axes(ax)
        title(ax, f"{name}\nz = 0 slice, max {np.nanmax(values):.3g} mm", fontsize=9)
    colorbar(fig, im, "TCP std [mm]", ax=list(axes[0]), fraction=0.04, pad=0.03)
    return save(fig, path)
