"""``orthoglide postures``: solve the seven calibration postures with the full model."""

from __future__ import annotations

import argparse
import json

from .common import add_geometry, fixed, geometry_from_args, mm


def add_parser(subparsers) -> None:
    """Register the ``postures`` subcommand."""
    parser = subparsers.add_parser("postures", help="solve the seven calibration postures with the full model")
    add_geometry(parser)
    parser.add_argument("--json", action="store_true", help="print one JSON object (lengths in mm)")
    parser.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from ..machine.machine import Machine

    geometry = geometry_from_args(args)
    machine = Machine(geometry)
    pss = machine.pss
    rows = []
    for sol in machine.postures():
        rows.append(
            {
                "name": sol.name,
                "rho_mm": mm(sol.rho),
                "tcp_mm": mm(sol.tcp),
                "tcp_pss_mm": mm(pss.direct_kinematics(sol.rho)),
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
        f"{'posture':8} {'rho_x':>9} {'rho_y':>9} {'rho_z':>9}   {'tcp_x':>9} {'tcp_y':>9} {'tcp_z':>9}   "
        f"{'residual [mm]':>13} {'iter':>4}  closure"
    )
    print(header)
    for row in rows:
        rho, tcp = row["rho_mm"], row["tcp_mm"]
        print(
            f"{row['name']:8} {' '.join(map(fixed, rho))}   {' '.join(map(fixed, tcp))}"
            f"   {row['closure_residual_mm']:13.2e} {row['iterations']:4d}  {'exact' if row['exact_closure'] else 'least squares'}"
        )
    return 0
