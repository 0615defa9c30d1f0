"""``orthoglide accuracy``: TCP error over the workspace when a controller uses MODEL to command ACTUAL."""

from __future__ import annotations

import argparse

from .common import add_closure


def add_parser(subparsers) -> None:
    """Register the ``accuracy`` subcommand."""
    parser = subparsers.add_parser("accuracy", help="TCP error map of a machine commanded with another geometry's model")
    parser.add_argument("--actual", metavar="ACTUAL.yaml", help="geometry of the machine (default: the built-in prototype)")
    parser.add_argument("--model", metavar="MODEL.yaml", help="geometry the controller uses (default: the built-in prototype)")
    add_closure(parser, "both machines' loops (the controller's inverse kinematics and the machine's TCP)")
    parser.add_argument("--grid", type=int, default=7, metavar="N", help="N^3 targets on the cube [rho_min, rho_max]^3 (default 7)")
    parser.add_argument("--plot", metavar="FILE.png", help="write a picture of the map (slices of |error|; default: none)")
    parser.add_argument("--force", action="store_true", help="overwrite an existing --plot file")
    parser.add_argument("--json", action="store_true", help="print one JSON object (lengths in mm)")
    parser.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from ..files import check_file_target
    from ..machine.geometry import PROTOTYPE, load_geometry
    from ..machine.machine import Machine
    from ..study.accuracy import accuracy_map

    if args.plot:  # before the computation: the same rules as the write (files.py)
        check_file_target(args.plot, args.force)
    actual_name, model_name = args.actual or "built-in prototype", args.model or "built-in prototype"
    actual = Machine(load_geometry(args.actual) if args.actual else PROTOTYPE)
    model = Machine(load_geometry(args.model) if args.model else PROTOTYPE)
    result = accuracy_map(actual, model, args.grid, args.closure)
    if args.plot:
        from ..report.accuracy_plot import accuracy_slices

        accuracy_slices(result, f"machine {actual_name}, controller model {model_name}", args.plot)
    report = {**result.to_json(), "actual": actual_name, "model": model_name, "closure": args.closure, "plot": args.plot}
    if args.json:
        import json

        print(json.dumps(report, allow_nan=False))
        return 0
    print(f"TCP error of the machine {actual_name} commanded with the model {model_name} ({args.closure} closure)")
    low, high = result.axis[0] * 1e3, result.axis[-1] * 1e3
    print(
        f"{report['grid']['inside']} targets of a {args.grid}^3 grid over [{low:g}, {high:g}] mm per axis "
        f"({len(result.outside)} outside the model's workspace skipped)"
    )
    ex, ey, ez = report["per_axis_max_mm"]
    print(f"|error| max {report['max_mm']:.4g} mm, rms {report['rms_mm']:.4g} mm; largest per axis x {ex:.4g}, y {ey:.4g}, z {ez:.4g} mm")
    if args.plot:
        print(f"wrote {args.plot}")
    return 0
