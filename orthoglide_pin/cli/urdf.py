"""``orthoglide urdf``: write the URDF and its loop-closure sidecar for a geometry."""

from __future__ import annotations

import argparse

from ..errors import OrthoglideError
from .common import add_geometry, geometry_from_args


def add_parser(subparsers) -> None:
    """Register the ``urdf`` subcommand."""
    parser = subparsers.add_parser("urdf", help="write the URDF and its loop-closure sidecar for a geometry")
    add_geometry(parser)
    parser.add_argument("--out", metavar="DIR", required=True, help="folder to write orthoglide.urdf/.yaml into")
    parser.add_argument("--force", action="store_true", help="overwrite existing files")
    parser.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from ..machine.urdf import write_model_files

    geometry = geometry_from_args(args)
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
