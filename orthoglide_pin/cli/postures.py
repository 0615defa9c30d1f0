"""``orthoglide postures``: solve the seven calibration postures with the full model.

``--closure elastic`` (the default) closes the loops by the minimum-energy elastostatic
equilibrium of the VJM model (:mod:`orthoglide_pin.machine.elastostatics`, no load): the
loops always close exactly, by deforming the springs where the geometry is
over-constrained. ``--closure rigid`` is the rigid closure (a least-squares compromise
where the loops cannot close).
"""

from __future__ import annotations

import argparse

from .common import add_closure, add_geometry, fixed, geometry_from_args, mm

#: Loop residual below which the elastostatic closure counts as exact [m or rad].
EXACT_ELASTIC_M = 1e-9


def add_parser(subparsers) -> None:
    """Register the ``postures`` subcommand."""
    parser = subparsers.add_parser("postures", help="solve the seven calibration postures with the full model")
    add_geometry(parser)
    add_closure(parser)
    parser.add_argument("--json", action="store_true", help="print one JSON object (lengths in mm)")
    parser.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from ..machine.machine import Machine

    geometry = geometry_from_args(args)
    machine = Machine(geometry)
    rows = _elastic_rows(machine) if args.closure == "elastic" else _rigid_rows(machine)
    if args.json:
        import json

        print(json.dumps({"units": "mm", "closure": args.closure, "postures": rows}))
        return 0
    print(f"Seven calibration postures, full model (L = {geometry.L * 1e3:g} mm), {args.closure} closure; lengths in mm")
    header = (
        f"{'posture':8} {'rho_x':>9} {'rho_y':>9} {'rho_z':>9}   {'tcp_x':>9} {'tcp_y':>9} {'tcp_z':>9}   "
        f"{'residual [mm]':>13} {'iter':>4}  closure"
    )
    print(header)
    for row in rows:
        rho, tcp = row["rho_mm"], row["tcp_mm"]
        print(
            f"{row['name']:8} {' '.join(map(fixed, rho))}   {' '.join(map(fixed, tcp))}"
            f"   {row['closure_residual_mm']:13.2e} {row['iterations']:4d}  {_closure_word(args.closure, row['exact_closure'])}"
        )
    return 0


def _rigid_rows(machine) -> list[dict]:
    """Rows of the rigid closure (least squares where the loops cannot close)."""
    pss = machine.pss
    return [
        {
            "name": sol.name,
            "rho_mm": mm(sol.rho),
            "tcp_mm": mm(sol.tcp),
            "tcp_pss_mm": mm(pss.direct_kinematics(sol.rho)),
            "closure_residual_mm": sol.closure.residual_m * 1e3,
            "exact_closure": sol.closure.exact,
            "iterations": sol.closure.iterations,
        }
        for sol in machine.postures()
    ]


def _elastic_rows(machine) -> list[dict]:
    """Rows of the unloaded elastostatic closure at the commanded actuators of each posture.

    ``closure_residual_mm`` is the largest loop residual component (translation rows in
    mm, rotation rows in mrad); ``elastic_energy_J`` the energy the springs store.
    """
    from ..errors import ActuatorRangeError, ElastostaticError, UnreachableError
    from ..machine.postures import POSTURES, commanded_actuators

    geometry, pss, model = machine.geometry, machine.pss, machine.elastostatics
    rows = []
    for name in POSTURES:
        try:
            rho = commanded_actuators(geometry, name)
            result = model.solve(rho)
        except (ActuatorRangeError, UnreachableError, ElastostaticError) as exc:
            exc.args = (f"posture {name}: {exc}", *exc.args[1:])  # the same error, named
            raise
        residual = result.equilibrium.constraint_residual
        rows.append(
            {
                "name": name,
                "rho_mm": mm(rho),
                "tcp_mm": mm(result.tcp),
                "tcp_pss_mm": mm(pss.direct_kinematics(rho)),
                "closure_residual_mm": residual * 1e3,
                "exact_closure": bool(residual < EXACT_ELASTIC_M),
                "iterations": result.equilibrium.iterations,
                "elastic_energy_J": result.elastic_energy_J,
            }
        )
    return rows


def _closure_word(closure: str, exact: bool) -> str:
    if closure == "elastic":
        return "exact (elastic)" if exact else "NOT CLOSED (elastic)"
    return "exact" if exact else "least squares"
