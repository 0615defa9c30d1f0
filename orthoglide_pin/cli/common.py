"""What the subcommands share: the ``--geometry`` option and number formatting.

Nothing heavy at import: ``orthoglide --help`` imports every command module, so numpy,
Pinocchio and the rest load inside the functions that use them.
"""

from __future__ import annotations

import argparse

TYPE_CHECKING = False  # as typing.TYPE_CHECKING (type checkers take it as True), without importing typing for --help
if TYPE_CHECKING:
    from ..machine.geometry import Geometry


#: The closures ``--closure`` accepts.
CLOSURES = ("elastic", "rigid")


def add_closure(parser: argparse.ArgumentParser, what: str = "the full model", default: str | None = "elastic", note: str = "") -> None:
    """The ``--closure elastic|rigid`` option (elastic, the physical answer, by default)."""
    parser.add_argument(
        "--closure",
        choices=CLOSURES,
        default=default,
        help=f"closure of {what}: elastic (the unloaded minimum-energy elastostatic equilibrium; default) or rigid "
        f"(least squares where the loops cannot close){note}",
    )


def add_geometry(parser: argparse.ArgumentParser) -> None:
    """Add the ``--geometry FILE`` option."""
    parser.add_argument("--geometry", metavar="FILE", help="geometry YAML (mm, deg); default: the built-in prototype")


def geometry_from_args(args: argparse.Namespace) -> Geometry:
    """The geometry named by ``--geometry``, or the built-in prototype."""
    from ..machine.geometry import PROTOTYPE, load_geometry

    return load_geometry(args.geometry) if args.geometry else PROTOTYPE


def fixed(v: float, width: int = 9, digits: int = 4) -> str:
    """Fixed-point text without a misleading '-0.0000'."""
    return f"{(0.0 if abs(v) < 0.5 * 10**-digits else v):{width}.{digits}f}"


def mm(x) -> list[float]:
    """Metres (scalar or array) as a list of millimetres."""
    import numpy as np

    return [float(v) * 1e3 for v in np.atleast_1d(x)]


#: Widest line the CLI's tables use; wider tables switch to the long format.
TABLE_WIDTH = 100


def matrix_lines(corner: str, row_names, column_names, values, digits: int = 5, unit: str = "") -> list[str]:
    """A matrix as text: one row per row name if it fits :data:`TABLE_WIDTH` columns,
    else the long format (one line per row and column). Names are never cut.

    Args:
        corner: Heading of the row names (e.g. ``"reading"``).
        row_names, column_names: Labels of the rows and columns (full names).
        values: The matrix (rows x columns).
        digits: Decimals of each value.
        unit: Unit of the values, for the long format's value heading.
    """
    rows, columns = [str(n) for n in row_names], [str(n) for n in column_names]
    first = max(len(corner), *(len(r) for r in rows))
    width = max(digits + 6, *(len(c) for c in columns))
    if first + (width + 1) * len(columns) <= TABLE_WIDTH:
        out = [f"{corner:{first}} " + " ".join(f"{c:>{width}}" for c in columns)]
        out += [f"{r:{first}} " + " ".join(fixed(float(v), width, digits) for v in line) for r, line in zip(rows, values)]
        return out
    name = max(len("parameter"), *(len(c) for c in columns))
    heading = f"value [{unit}]" if unit else "value"
    out = [f"{corner:{first}} {'parameter':{name}} {heading:>{max(len(heading), digits + 6)}}"]
    for r, line in zip(rows, values):
        out += [f"{r:{first}} {c:{name}} {fixed(float(v), max(len(heading), digits + 6), digits)}" for c, v in zip(columns, line)]
    return out


def wrapped(text: str, indent: str = "  ") -> str:
    """``text`` wrapped to :data:`TABLE_WIDTH` columns (continuation lines indented)."""
    import textwrap

    return textwrap.fill(text, TABLE_WIDTH, subsequent_indent=indent, break_long_words=False, break_on_hyphens=False)
