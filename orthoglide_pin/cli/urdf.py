"""``orthoglide urdf``: write the URDF and its loop-closure sidecar for a geometry."""

from __future__ import annotations

import argparse
from pathlib import Path

from .common import add_geometry, geometry_from_args


def add_parser(subparsers) -> None:
    """Register the ``urdf`` subcommand."""
    parser = subparsers.add_parser("urdf", help="write the URDF and its loop-closure sidecar for a geometry")
    add_geometry(parser)
    parser.add_argument("--out", metavar="DIR", required=True, help="folder to write orthoglide.urdf/.yaml into (required)")
    parser.add_argument("--force", action="store_true", help="overwrite existing files")
    parser.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from ..machine.urdf import write_model_files

    geometry = geometry_from_args(args)
    for path in write_model_files(Path(args.out), geometry, force=args.force):
        print(f"wrote {path}")
    return 0
