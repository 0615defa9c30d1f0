"""``orthoglide compare``: full multibody model versus the simplified PSS model.

Three tables, each naming its closure:

1. the six parameters only: the full model (``--closure``, default the unloaded
   elastostatic equilibrium) equals the PSS model to solver precision;
2. one error parameter beyond the paper's assumptions at 0.05, 0.1 and 0.5 mm or deg:
   how far the PSS prediction is from the full model (``--closure``);
3. each error parameter at 0.1 mm or 0.1 deg, the rigid least-squares figure beside the
   elastostatic one, the elastostatic figure's spread over the stiffness-ratio variations
   (:data:`~orthoglide_pin.study.elastic_comparison.VARIATIONS`) and the preload (largest
   internal force with no load, N) the error causes
   (:func:`~orthoglide_pin.study.elastic_comparison.elastostatic_comparison`).
"""

from __future__ import annotations

import argparse

from ..errors import OrthoglideError
from .common import add_closure, add_geometry, geometry_from_args, wrapped


def add_parser(subparsers) -> None:
    """Register the ``compare`` subcommand."""
    parser = subparsers.add_parser("compare", help="full multibody model versus the simplified PSS model")
    add_geometry(parser)
    parser.add_argument("--samples", type=int, default=20, metavar="N", help="random six-parameter draws (default 20)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the draws (default 0)")
    parser.add_argument("--grid", type=int, default=3, metavar="G", help="actuator grid values per axis (default 3)")
    parser.add_argument("--params", default=None, metavar="LIST", help="comma list of error parameters (default: all of them)")
    add_closure(parser, "the full model of the first two tables", note="; the third table shows both")
    parser.add_argument("--json", action="store_true", help="print one JSON object (lengths in mm, angles in mrad, forces in N)")
    parser.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from ..machine.geometry import ERROR_PARAMETERS
    from ..study.comparison import beyond_assumptions, six_parameter_agreement
    from ..study.elastic_comparison import VARIATIONS, elastostatic_comparison

    geometry = geometry_from_args(args)
    if args.samples < 0 or args.grid < 2:
        raise OrthoglideError("--samples must be >= 0 and --grid >= 2")
    params = ERROR_PARAMETERS if args.params is None else tuple(p.strip() for p in args.params.split(",") if p.strip())
    unknown = [p for p in params if p not in ERROR_PARAMETERS]
    if unknown:
        raise OrthoglideError(f"not error parameters: {', '.join(unknown)}; known: {', '.join(ERROR_PARAMETERS)}")
    six = six_parameter_agreement(geometry, samples=args.samples, seed=args.seed, grid=args.grid, closure=args.closure)
    effects = beyond_assumptions(geometry, params, grid=args.grid, closure=args.closure)
    both = elastostatic_comparison(geometry, params, grid=args.grid)
    report = {
        "units": "mm",
        "closure": args.closure,
        "six_parameters": {**six.to_mm(), "geometries": args.samples + 1},
        "beyond_assumptions": [e.to_mm() for e in effects],
        "stiffness_variations": [label for label, _ in VARIATIONS],
        "rigid_vs_elastic": [e.to_boundary() for e in both],
    }
    if args.json:
        import json

        print(json.dumps(report))
        return 0
    _print_six(report)
    _print_beyond(report)
    _print_rigid_vs_elastic(report)
    return 0


def _print_six(report: dict) -> None:
    s6 = report["six_parameters"]
    print(
        f"Six parameters only ({s6['geometries']} geometries, {s6['postures']} postures), {report['closure']} closure: "
        f"full model = PSS model to\n"
        f"  TCP {s6['max_tcp_difference_mm']:.2e} mm, platform orientation {s6['max_orientation_error_mrad']:.2e} mrad, "
        f"closure residual {s6['max_closure_residual_mm']:.2e} mm, readings {s6['max_reading_difference_mm']:.2e} mm"
    )
    if s6["unreachable_grid_points"]:
        print(
            f"  ({s6['unreachable_grid_points']} grid points of the actuator box have no assembly and were left out: "
            "the reachable part of the box is compared)"
        )


def _print_beyond(report: dict) -> None:
    skipped = max((row["unreachable_grid_points"] for row in report["beyond_assumptions"]), default=0)
    print(f"\nOne error parameter beyond the paper's assumptions, {report['closure']} closure (full model minus PSS prediction):")
    if skipped:
        print(f"  (up to {skipped} grid points without assembly left out per row)")
    print("  (closure: how far the rigid loops are from closing; the elastic closure closes them by deforming)")
    print(f"{'parameter':22} {'magnitude':>12} {'TCP [mm]':>10} {'orient. [mrad]':>14} {'closure [mm]':>12} {'readings [mm]':>13}")
    for row in report["beyond_assumptions"]:
        print(
            f"{row['parameter']:22} {row['magnitude']:>8g} {row['unit']:>3} {row['max_tcp_difference_mm']:10.4f} "
            f"{row['max_orientation_error_mrad']:14.4f} {row['closure_residual_mm']:12.2e} {row['max_reading_change_mm']:13.4f}"
        )


def _print_rigid_vs_elastic(report: dict) -> None:
    print()
    print(
        wrapped(
            "Rigid least-squares closure beside the elastostatic equilibrium, each error alone: largest TCP distance to "
            "the PSS prediction [mm]; spread: the elastostatic figure over the stiffness variations "
            f"({'; '.join(report['stiffness_variations'])}); preload: largest internal force with no load (cuts, "
            "actuators, bars) [N]",
            indent="",
        )
    )
    print(
        f"{'parameter':20} {'magnitude':>12} {'rigid [mm]':>10} {'elastic [mm]':>12} {'spread [mm]':>15} "
        f"{'orient. [mrad]':>14} {'preload [N]':>11}"
    )
    for row in report["rigid_vs_elastic"]:
        low, high = row["elastic_tcp_spread_mm"]
        print(
            f"{row['parameter']:20} {row['magnitude']:>8g} {row['unit']:>3} {row['rigid_tcp_mm']:10.4f} "
            f"{row['elastic_tcp_mm']['default']:12.4f} {f'{low:.4f}..{high:.4f}':>15} "
            f"{row['elastic_orientation_mrad']:14.4f} {row['preload_N']:11.3g}"
        )
