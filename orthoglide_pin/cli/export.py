"""``orthoglide export``: write the mechanism as MJCF (MuJoCo) or URDF + sidecar."""

from __future__ import annotations

import argparse
from pathlib import Path

from .common import add_geometry, geometry_from_args


def add_parser(subparsers) -> None:
    """Register the ``export`` subcommand."""
    parser = subparsers.add_parser("export", help="write the mechanism as MJCF (orthoglide.xml) or URDF (orthoglide.urdf/.yaml)")
    parser.add_argument(
        "--format", choices=("mjcf", "urdf"), required=True, help="mjcf: MuJoCo's format, loops as equalities; urdf: tree + sidecar"
    )
    add_geometry(parser)
    parser.add_argument("--out", metavar="DIR", required=True, help="folder to write into (required)")
    parser.add_argument("--force", action="store_true", help="overwrite existing files")
    parser.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    geometry = geometry_from_args(args)
    if args.format == "mjcf":
        from ..machine.mjcf import write_mjcf

        paths = [write_mjcf(Path(args.out), geometry, force=args.force)]
    else:
        from ..machine.urdf import write_model_files

        paths = list(write_model_files(Path(args.out), geometry, force=args.force))
    for path in paths:
        print(f"wrote {path}")
    return 0
