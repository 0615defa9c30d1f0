"""``orthoglide compare``: full multibody model versus the simplified PSS model."""

from __future__ import annotations

import argparse
import json

from ..errors import OrthoglideError
from .common import add_geometry, geometry_from_args


def add_parser(subparsers) -> None:
    """Register the ``compare`` subcommand."""
    parser = subparsers.add_parser("compare", help="full multibody model versus the simplified PSS model")
    add_geometry(parser)
    parser.add_argument("--samples", type=int, default=20, metavar="N", help="random six-parameter draws (default 20)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the draws (default 0)")
    parser.add_argument("--grid", type=int, default=3, metavar="G", help="actuator grid values per axis (default 3)")
    parser.add_argument("--params", default=None, metavar="LIST", help="comma list of error parameters (default: all of them)")
    parser.add_argument("--json", action="store_true", help="print one JSON object (lengths in mm)")
    parser.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from ..machine.geometry import ERROR_PARAMETERS
    from ..study.comparison import beyond_assumptions, six_parameter_agreement

    geometry = geometry_from_args(args)
    if args.samples < 0 or args.grid < 2:
        raise OrthoglideError("--samples must be >= 0 and --grid >= 2")
    params = ERROR_PARAMETERS if args.params is None else tuple(p.strip() for p in args.params.split(",") if p.strip())
    unknown = [p for p in params if p not in ERROR_PARAMETERS]
    if unknown:
        raise OrthoglideError(f"not error parameters: {', '.join(unknown)}; known: {', '.join(ERROR_PARAMETERS)}")
    six = six_parameter_agreement(geometry, samples=args.samples, seed=args.seed, grid=args.grid)
    effects = beyond_assumptions(geometry, params, grid=args.grid)
    report = {
        "units": "mm",
        "six_parameters": {**six.to_mm(), "geometries": args.samples + 1},
        "beyond_assumptions": [e.to_mm() for e in effects],
    }
    if args.json:
        print(json.dumps(report))
        return 0
    s6 = report["six_parameters"]
    print(
        f"Six parameters only ({s6['geometries']} geometries, {s6['postures']} postures): full model = PSS model to\n"
        f"  TCP {s6['max_tcp_difference_mm']:.2e} mm, platform orientation {s6['max_orientation_error_mrad']:.2e} mrad, "
        f"closure residual {s6['max_closure_residual_mm']:.2e} mm, readings {s6['max_reading_difference_mm']:.2e} mm"
    )
    if s6["unreachable_grid_points"]:
        print(
            f"  ({s6['unreachable_grid_points']} grid points of the actuator box have no assembly and were left out: "
            "the reachable part of the box is compared)"
        )
    skipped = max((row["unreachable_grid_points"] for row in report["beyond_assumptions"]), default=0)
    print("\nOne error parameter beyond the paper's assumptions (full model minus PSS prediction):")
    if skipped:
        print(f"  (up to {skipped} grid points without assembly left out per row)")
    print(f"{'parameter':22} {'magnitude':>12} {'TCP [mm]':>10} {'orient. [mrad]':>14} {'closure [mm]':>12} {'readings [mm]':>13}")
    for row in report["beyond_assumptions"]:
        print(
            f"{row['parameter']:22} {row['magnitude']:>8g} {row['unit']:>3} {row['max_tcp_difference_mm']:10.4f} "
            f"{row['max_orientation_error_mrad']:14.4f} {row['closure_residual_mm']:12.2e} {row['max_reading_change_mm']:13.4f}"
        )
    return 0
