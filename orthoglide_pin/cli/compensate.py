"""``orthoglide compensate``: actuator commands that put a (calibrated) machine's TCP on targets."""

from __future__ import annotations

import argparse

from .common import add_closure, add_geometry, geometry_from_args, mm


def add_parser(subparsers) -> None:
    """Register the ``compensate`` subcommand."""
    parser = subparsers.add_parser("compensate", help="actuator commands for target TCPs by the full model of a (calibrated) geometry")
    add_geometry(parser)
    where = parser.add_mutually_exclusive_group(required=True)
    where.add_argument(
        "--targets", metavar="FILE.csv", help="target TCPs [mm], CSV with the header x_mm,y_mm,z_mm (this or --grid is required)"
    )
    where.add_argument(
        "--grid",
        type=int,
        metavar="N",
        help="N^3 targets on the cube [rho_min, rho_max]^3 (those inside the workspace; this or --targets is required)",
    )
    add_closure(parser, "the model's loops")
    parser.add_argument("--out", metavar="FILE.csv", help="write the commands as CSV (mm; default: print only)")
    parser.add_argument("--force", action="store_true", help="overwrite an existing --out file")
    parser.add_argument("--json", action="store_true", help="print one JSON object (lengths in mm)")
    parser.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from ..files import check_file_target
    from ..machine.machine import Machine
    from ..study.compensation import compensate, reachable, workspace_grid
    from ..study.target_files import read_targets, write_commands

    if args.out:  # before the computation: the same rules as the write (files.py)
        check_file_target(args.out, args.force)
    geometry = geometry_from_args(args)
    machine = Machine(geometry)
    skipped = 0
    if args.targets:
        targets = read_targets(args.targets)
        labels = [f"target {k + 1} of {args.targets}" for k in range(len(targets))]
    else:
        grid = workspace_grid(machine, args.grid)
        inside = reachable(machine, grid)
        targets, skipped = grid[inside], int((~inside).sum())
        labels = [f"grid target {k + 1}" for k in range(len(targets))]
    results = [compensate(machine, t, label, closure=args.closure) for t, label in zip(targets, labels)]
    source = args.geometry or "built-in prototype"
    if args.out:
        model = f"full closed-chain model, {args.closure} closure"
        comment = f"commands by orthoglide compensate for the geometry {source} ({model}); lengths in mm"
        write_commands(args.out, results, comment, force=args.force)
    if args.json:
        rows = [
            {
                "target_mm": mm(r.target),
                "rho_mm": mm(r.rho),
                "rho_nominal_mm": mm(r.rho_nominal),
                "tcp_error_mm": r.tcp_error * 1e3,
                "nominal_tcp_error_mm": r.nominal_tcp_error * 1e3,
                "iterations": r.iterations,
                "exact_closure": r.exact_closure,
            }
            for r in results
        ]
        import json

        record = {
            "units": "mm",
            "geometry": source,
            "closure": args.closure,
            "skipped_outside_workspace": skipped,
            "targets": rows,
            "out": args.out,
        }
        print(json.dumps(record))
        return 0
    print(f"Commands for the geometry {source} (full closed-chain model, {args.closure} closure, Newton on the actuators); lengths in mm")
    if skipped:
        print(f"{skipped} grid target(s) outside the workspace (no assembly or beyond the actuator limits) skipped")
    print(
        f"{'target_x':>8} {'target_y':>8} {'target_z':>8}  {'rho_x':>9} {'rho_y':>9} {'rho_z':>9}  "
        f"{'rho - nominal command':>26}  {'TCP err':>8}"
    )
    for r in results:
        t, rho, diff = mm(r.target), mm(r.rho), mm(r.rho - r.rho_nominal)
        print(
            " ".join(f"{v:8.3f}" for v in t)
            + "  "
            + " ".join(f"{v:9.4f}" for v in rho)
            + "  "
            + " ".join(f"{v:+8.4f}" for v in diff)
            + f"  {r.tcp_error * 1e3:8.1e}"
        )
    worst = max((r.nominal_tcp_error for r in results), default=0.0) * 1e3
    print(f"TCP err: the model's TCP minus the target [mm]; nominal commands would leave up to {worst:.4f} mm on this geometry")
    if args.out:
        print(f"wrote {args.out}")
    return 0
