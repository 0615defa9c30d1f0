"""What the subcommands share: the ``--geometry`` option and number formatting."""

from __future__ import annotations

import argparse

import numpy as np

from ..machine.geometry import PROTOTYPE, Geometry, load_geometry


def add_geometry(parser: argparse.ArgumentParser) -> None:
    """Add the ``--geometry FILE`` option."""
    parser.add_argument("--geometry", metavar="FILE", help="geometry YAML (mm, deg); default: the built-in prototype")


def geometry_from_args(args: argparse.Namespace) -> Geometry:
    """The geometry named by ``--geometry``, or the built-in prototype."""
    return load_geometry(args.geometry) if args.geometry else PROTOTYPE


def fixed(v: float, width: int = 9, digits: int = 4) -> str:
    """Fixed-point text without a misleading '-0.0000'."""
    return f"{(0.0 if abs(v) < 0.5 * 10**-digits else v):{width}.{digits}f}"


def mm(x) -> list[float]:
    """Metres (scalar or array) as a list of millimetres."""
    return [float(v) * 1e3 for v in np.atleast_1d(x)]
