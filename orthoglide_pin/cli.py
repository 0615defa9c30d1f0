"""Command-line interface: ``orthoglide <command> ...``.

Every number printed names its unit; ``--json`` prints exactly one JSON object with
lengths in mm. Errors from the package become one line on stderr and exit code 2.
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import Sequence

import numpy as np

from .errors import OrthoglideError
from .geometry import PROTOTYPE, Geometry, load_geometry


def get_argument_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``orthoglide`` command."""
    parser = argparse.ArgumentParser(
        prog="orthoglide",
        description="Full multibody model and calibration study of the Orthoglide (Pinocchio).",
    )
    sub = parser.add_subparsers(dest="command", required=True)

    postures = sub.add_parser("postures", help="solve the seven calibration postures with the full model")
    _add_geometry(postures)
    postures.add_argument("--json", action="store_true", help="print one JSON object (lengths in mm)")
    postures.set_defaults(handler=_cmd_postures)

    urdf = sub.add_parser("urdf", help="write the URDF and its loop-closure sidecar for a geometry")
    _add_geometry(urdf)
    urdf.add_argument("--out", metavar="DIR", required=True, help="folder to write orthoglide.urdf/.yaml into")
    urdf.add_argument("--force", action="store_true", help="overwrite existing files")
    urdf.set_defaults(handler=_cmd_urdf)
    return parser


def _add_geometry(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--geometry", metavar="FILE", help="geometry YAML (mm, deg); default: the built-in prototype"
    )


def _geometry(args: argparse.Namespace) -> Geometry:
    return load_geometry(args.geometry) if args.geometry else PROTOTYPE


def _fixed(v: float, width: int = 9, digits: int = 4) -> str:
    """Fixed-point text without a misleading '-0.0000'."""
    return f"{(0.0 if abs(v) < 0.5 * 10**-digits else v):{width}.{digits}f}"


def _mm(x) -> list[float]:
    return [float(v) * 1e3 for v in np.atleast_1d(x)]


def _cmd_postures(args: argparse.Namespace) -> int:
    from .postures import solve_postures
    from .pss import PSSModel

    geometry = _geometry(args)
    pss = PSSModel.from_geometry(geometry)
    rows = []
    for sol in solve_postures(geometry):
        rows.append(
            {
                "name": sol.name,
                "rho_mm": _mm(sol.rho),
                "tcp_mm": _mm(sol.tcp),
                "tcp_pss_mm": _mm(pss.direct_kinematics(sol.rho)),
                "closure_residual_mm": sol.closure.residual_m * 1e3,
                "exact_closure": sol.closure.exact,
                "iterations": sol.closure.iterations,
            }
        )
    if args.json:
        print(json.dumps({"units": "mm", "postures": rows}))
        return 0
    print(f"Seven calibration postures, full model (L = {geometry.L * 1e3:g} mm); lengths in mm")
    header = (
        f"{'posture':8} {'rho_x':>9} {'rho_y':>9} {'rho_z':>9}   {'tcp_x':>9} {'tcp_y':>9} {'tcp_z':>9}"
        f"   {'residual [mm]':>13} {'iter':>4}"
    )
    print(header)
    for row in rows:
        rho, tcp = row["rho_mm"], row["tcp_mm"]
        print(
            f"{row['name']:8} {' '.join(map(_fixed, rho))}   {' '.join(map(_fixed, tcp))}"
            f"   {row['closure_residual_mm']:13.2e} {row['iterations']:4d}"
        )
    return 0


def _cmd_urdf(args: argparse.Namespace) -> int:
    from pathlib import Path

    from .urdf import write_model_files

    geometry = _geometry(args)
    out = Path(args.out)
    targets = [out / "orthoglide.urdf", out / "orthoglide.yaml"]
    existing = [str(t) for t in targets if t.exists()]
    if existing and not args.force:
        raise OrthoglideError(f"refusing to overwrite {', '.join(existing)} (use --force)")
    try:
        for path in write_model_files(out, geometry):
            print(f"wrote {path}")
    except OSError as exc:
        raise OrthoglideError(f"cannot write into {out}: {exc.strerror}") from None
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; returns the exit code."""
    parser = get_argument_parser()
    args = parser.parse_args(argv)
    try:
        return args.handler(args)
    except OrthoglideError as exc:
        print(f"orthoglide: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
