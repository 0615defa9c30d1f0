"""``orthoglide report``: the whole study of a geometry: report.md/.html/.json, plots, 3D page."""

from __future__ import annotations

import argparse

from .common import add_closure, add_geometry, geometry_from_args


def add_parser(subparsers) -> None:
    """Register the ``report`` subcommand."""
    parser = subparsers.add_parser("report", help="the whole study of a geometry: report.md/.html/.json, plots, 3D page")
    add_geometry(parser)
    parser.add_argument("--out", default="orthoglide-report", metavar="DIR", help="output folder (default orthoglide-report/)")
    parser.add_argument("--sigma", type=float, default=0.01, metavar="MM", help="gauge noise std [mm] (default 0.01)")
    parser.add_argument("--force", action="store_true", help="replace an existing output folder")
    parser.add_argument("--quick", action="store_true", help="reduced settings (a few seconds; for tests)")
    add_closure(parser, "the full model in the postures, validation and sensitivity sections")
    parser.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    import dataclasses

    from ..report.report import QUICK, ReportSettings, write_report

    geometry = geometry_from_args(args)
    settings = dataclasses.replace(QUICK if args.quick else ReportSettings(), closure=args.closure)
    out = write_report(
        args.out,
        geometry,
        sigma_mm=args.sigma,
        force=args.force,
        settings=settings,
        geometry_source=args.geometry or "built-in prototype",
    )
    print(f"wrote {out}/report.md, report.html, report.json and the plots{_since_start()}")
    return 0


def _since_start() -> str:
    # The report's own total starts after its imports (about a second); this is what the user waited.
    from ..elapsed import since_process_start

    seconds = since_process_start()
    return "" if seconds is None else f" ({seconds:.1f} s from the command's start)"
