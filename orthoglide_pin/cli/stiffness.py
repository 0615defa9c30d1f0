"""``orthoglide stiffness``: Cartesian stiffness, deflection and internal forces (elastostatic model)."""

from __future__ import annotations

import argparse
import itertools

from ..errors import OrthoglideError
from .common import add_geometry, fixed, geometry_from_args, mm


def add_parser(subparsers) -> None:
    """Register the ``stiffness`` subcommand."""
    parser = subparsers.add_parser(
        "stiffness", help="Cartesian stiffness of the platform, deflection under a wrench or gravity, internal forces"
    )
    add_geometry(parser)
    where = parser.add_mutually_exclusive_group()
    where.add_argument("--posture", metavar="NAME", help="one calibration posture (Zero, XMax, ...); default: all seven")
    where.add_argument("--grid", type=int, metavar="N", help="N values per axis over the stroke (N^3 postures; default: the seven)")
    parser.add_argument("--wrench", metavar="FX,FY,FZ,MX,MY,MZ", help="wrench at the TCP, world axes [N, N m] (default: none)")
    parser.add_argument("--gravity", action="store_true", help="add gravity, 9.80665 m/s^2 along -z")
    parser.add_argument("--json", action="store_true", help="print one JSON object (units in the keys)")
    parser.set_defaults(handler=run)


def _wrench(text: str | None) -> tuple[float, ...] | None:
    import math

    if text is None:
        return None
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        raise OrthoglideError(f"--wrench: {text!r} is not a comma list of numbers (FX,FY,FZ [N], MX,MY,MZ [N m])") from None
    if len(values) != 6:
        raise OrthoglideError(f"--wrench needs 6 components FX,FY,FZ,MX,MY,MZ [N, N m], got {len(values)}")
    if not all(math.isfinite(v) for v in values):
        raise OrthoglideError(f"--wrench must be finite, got {text!r}")
    return values


def _postures(geometry, args) -> list:
    import numpy as np

    from ..machine.postures import POSTURES, commanded_actuators

    if args.grid is not None:
        if args.grid < 2:
            raise OrthoglideError("--grid must be at least 2")
        values = np.linspace(geometry.rho_min, geometry.rho_max, args.grid)
        return [
            (f"grid({i},{j},{k})", geometry.L + np.array([values[i], values[j], values[k]]))
            for i, j, k in itertools.product(range(args.grid), repeat=3)
        ]
    names = POSTURES if args.posture is None else (args.posture,)
    if args.posture is not None and args.posture not in POSTURES:
        raise OrthoglideError(f"unknown posture {args.posture!r}; known: {', '.join(POSTURES)}")
    return [(name, commanded_actuators(geometry, name)) for name in names]


def stiffness_rows(geometry, postures, wrench=None, gravity: bool = False) -> list[dict]:
    """One JSON-ready record per posture (units in the keys)."""
    import pinocchio as pin

    from ..machine.elastostatics import STANDARD_GRAVITY, ElastostaticModel, make_loads

    model = ElastostaticModel(geometry)
    loads = make_loads(tcp_wrench=wrench, gravity=(0.0, 0.0, -STANDARD_GRAVITY) if gravity else None)
    rows = []
    for name, rho in postures:
        unloaded = model.solve(rho, posture=name)
        loaded = model.solve(rho, loads, q0=unloaded.q, posture=name) if not loads.is_zero else unloaded
        try:
            k = model.stiffness(loaded)
        except OrthoglideError as exc:
            raise OrthoglideError(f"{name}: {exc}") from None
        K = k.matrix
        rotation = loaded.platform_rotation @ unloaded.platform_rotation.T
        rows.append(
            {
                "name": name,
                "rho_mm": mm(rho),
                "tcp_mm": mm(loaded.tcp),
                "stiffness_matrix": {
                    "force_per_translation_N_per_mm": (K[:3, :3] * 1e-3).tolist(),
                    "force_per_rotation_N_per_rad": K[:3, 3:].tolist(),
                    "moment_per_translation_Nmm_per_mm": K[3:, :3].tolist(),
                    "moment_per_rotation_Nmm_per_rad": (K[3:, 3:] * 1e3).tolist(),
                },
                "translational_stiffness_N_per_mm": (k.translational * 1e-3).tolist(),
                "translational_eigenvalues_N_per_um": (k.translational_eigenvalues * 1e-6).tolist(),
                "translational_directions": k.translational_directions.T.tolist(),
                "deflection_mm": mm(loaded.tcp - unloaded.tcp),
                "rotation_mrad": (pin.log3(rotation) * 1e3).tolist(),
                "elastic_energy_J": loaded.elastic_energy_J,
                "actuator_forces_N": loaded.actuator_forces_N.tolist(),
                "bar_axial_forces_N": loaded.bar_axial_forces_N,
                "cut_wrenches": [
                    {"cut": c.name, "force_N": c.force_N.tolist(), "moment_Nm": c.moment_Nm.tolist()} for c in loaded.cut_wrenches
                ],
            }
        )
    return rows


def run(args: argparse.Namespace) -> int:
    geometry = geometry_from_args(args)
    wrench = _wrench(args.wrench)
    rows = stiffness_rows(geometry, _postures(geometry, args), wrench, args.gravity)
    loads = {"tcp_wrench_N_Nm": list(wrench) if wrench else None, "gravity_m_per_s2": [0.0, 0.0, -9.80665] if args.gravity else None}
    if args.json:
        import json

        units = {"lengths": "mm", "stiffness_matrix": "blocks named with their units", "forces": "N", "moments": "N m", "energy": "J"}
        print(json.dumps({"units": units, "closure": "elastostatic", "loads": loads, "postures": rows}))
        return 0
    print("Elastostatic model (VJM, Timoshenko bars, actuator springs); stiffness of the platform at the TCP")
    print(f"loads: wrench {loads['tcp_wrench_N_Nm'] or 'none'} [N, N m]; gravity {'9.80665 m/s^2 along -z' if args.gravity else 'none'}")
    print(
        f"{'posture':14} {'tcp_x':>9} {'tcp_y':>9} {'tcp_z':>9} [mm]   {'translational eigen-stiffness [N/um]':>36}   "
        f"{'deflection [mm]':>30}   {'rotation [mrad]':>24}   {'energy [J]':>10}"
    )
    for row in rows:
        eig = " ".join(f"{v:11.3f}" for v in row["translational_eigenvalues_N_per_um"])
        deflection = " ".join(fixed(v, 9, 6) for v in row["deflection_mm"])
        rotation = " ".join(fixed(v, 7, 4) for v in row["rotation_mrad"])
        tcp = " ".join(map(fixed, row["tcp_mm"]))
        print(f"{row['name']:14} {tcp}        {eig}   {deflection}   {rotation}   {row['elastic_energy_J']:10.3e}")
    return 0
