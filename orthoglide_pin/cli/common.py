"""What the subcommands share: the ``--geometry`` option and number formatting.

Nothing heavy at import: ``orthoglide --help`` imports every command module, so numpy,
Pinocchio and the rest load inside the functions that use them.
"""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from ..machine.geometry import Geometry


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
