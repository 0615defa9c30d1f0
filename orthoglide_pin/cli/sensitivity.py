"""``orthoglide sensitivity``: reading Jacobian, identifiability and estimate std.

``--closure elastic`` (the default): the Jacobian of the elastostatic model's readings, exact by
the implicit function theorem through the KKT conditions
(:mod:`orthoglide_pin.study.elastic_sensitivity`), optionally with the gauges' own force
(``--gauge-force``). ``--closure rigid``: that of the rigid closure (least squares where the
loops cannot close, :class:`~orthoglide_pin.study.sensitivity.ReadingSensitivity`).
"""

from __future__ import annotations

import argparse

from ..errors import OrthoglideError
from .common import add_closure, add_geometry, geometry_from_args, matrix_lines, wrapped


def add_parser(subparsers) -> None:
    """Register the ``sensitivity`` subcommand."""
    parser = subparsers.add_parser("sensitivity", help="reading Jacobian, identifiability and estimate std")
    add_geometry(parser)
    parser.add_argument(
        "--params", default="all", metavar="SET", help="all (default, the six), rho, L, tilts, offsets, extended or names; joined by + or ,"
    )
    parser.add_argument("--sigma", type=float, default=0.01, metavar="MM", help="gauge noise std [mm] (default 0.01)")
    parser.add_argument(
        "--protocol",
        metavar="FILE.yaml",
        help="the readings of this measurement protocol (orthoglide design) instead of the paper's twelve (default: the paper's)",
    )
    add_closure(parser, "the full model whose readings are differentiated")
    parser.add_argument(
        "--gauge-force",
        type=float,
        default=0.0,
        metavar="N",
        help="each gauge pushes on bar 1 of its leg with this force [N] (elastic closure, the paper's twelve readings; default 0)",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object (lengths in mm)")
    parser.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    import numpy as np

    from ..machine.gauges import READINGS
    from ..machine.geometry import SIX_PARAMETERS, parameter_unit
    from ..machine.machine import Machine
    from ..study.covariance import check_sigma_mm, gls_covariance, least_squares_covariance
    from ..study.identifiability import analyse, describe_direction, scale_to_boundary_units
    from ..study.sensitivity import analytic_jacobian, reading_sensitivity, resolve_parameters

    geometry = geometry_from_args(args)
    check_sigma_mm(args.sigma, "--sigma")
    names = resolve_parameters(args.params)
    design, labels = None, READINGS
    if args.protocol is not None:
        from ..study.protocol import load_protocol

        design = load_protocol(args.protocol, geometry)[0].design
        labels = design.names
    if args.gauge_force != 0.0 and args.closure != "elastic":
        raise OrthoglideError("--gauge-force needs the elastic closure: the rigid closure does not deform under the gauges' force")
    if args.gauge_force != 0.0 and design is not None:
        raise OrthoglideError("--gauge-force is modelled for the paper's twelve readings only: drop --protocol")
    machine = Machine(geometry)
    if args.closure == "elastic":
        from ..study.elastic_sensitivity import elastic_reading_sensitivity

        J_si = elastic_reading_sensitivity(machine, args.gauge_force).jacobian(names, design)
    else:
        J_si = reading_sensitivity(machine).jacobian(names, design)
    J = scale_to_boundary_units(J_si, names)  # mm per mm or per deg
    info = analyse(J, names)
    analytic = None
    if design is None and all(n in SIX_PARAMETERS for n in names):  # eq. (11) is the paper's twelve readings
        columns = [SIX_PARAMETERS.index(n) for n in names]
        analytic = scale_to_boundary_units(analytic_jacobian(geometry)[:, columns], names)
    std, std_gls = {}, {}
    if info.identifiable:
        sigma = args.sigma  # mm: J is in mm per boundary unit, so V is in boundary units squared
        V = least_squares_covariance(J, sigma, design)
        W = gls_covariance(J, sigma, design)
        std = dict(zip(names, np.sqrt(np.diag(V)).tolist()))
        std_gls = dict(zip(names, np.sqrt(np.diag(W)).tolist()))
    report = {
        "units": "mm",
        "parameter_units": {n: parameter_unit(n) for n in names},
        "readings": list(labels),
        "protocol": args.protocol,
        "closure": args.closure,
        "gauge_force_n": args.gauge_force,
        "parameters": list(names),
        "jacobian_full": J.tolist(),
        "jacobian_analytic": None if analytic is None else analytic.tolist(),
        "max_difference_full_vs_analytic": None if analytic is None else float(np.max(np.abs(J - analytic))),
        "singular_values": info.singular_values.tolist(),
        "condition_number": info.condition_number if info.identifiable else None,
        "condition_number_normalised": info.condition_number_normalised if info.identifiable else None,
        "rank": info.rank,
        "base_parameters": list(info.base_parameters),
        "identifiable_combinations": [describe_direction(v, names) for v in info.identifiable_combinations],
        "unidentifiable_directions": [describe_direction(v, names) for v in info.unidentifiable_directions],
        "observability": info.observability,
        "sigma_mm": args.sigma,
        "std_mm": {n: v for n, v in std.items() if parameter_unit(n) == "mm"},
        "std_deg": {n: v for n, v in std.items() if parameter_unit(n) == "deg"},
        "std_gls": std_gls,
    }
    if args.json:
        import json

        print(json.dumps(report, allow_nan=False))
        return 0
    force = f", gauge force {args.gauge_force:g} N" if args.gauge_force else ""
    print(f"Reading Jacobian of the full model, {args.closure} closure{force} [mm per mm or per deg], {len(names)} parameter(s)")
    print("\n".join(matrix_lines("reading", labels, names, J, digits=5, unit="mm per mm or deg")))
    if analytic is not None:
        print(f"eq. (11) analytic Jacobian: largest difference from the full model {report['max_difference_full_vs_analytic']:.2e}")
    print(wrapped(f"rank {info.rank} of {len(names)}; singular values " + " ".join(f"{v:.4g}" for v in info.singular_values)))
    if info.identifiable:
        print(
            f"condition number {info.condition_number:.4g} (mm/mm, mm/deg scaling), {info.condition_number_normalised:.4g} (unit columns)"
        )
        print(f"std of the estimates for sigma = {args.sigma:g} mm (eq. 12 with the correlated noise of eq. 14; GLS):")
        for n in names:
            unit = parameter_unit(n)
            print(f"  {n:22} {std[n]:10.4f} {unit}   GLS {std_gls[n]:10.4f} {unit}")
    else:
        print("not identifiable; unidentifiable directions:")
        for text in report["unidentifiable_directions"]:
            print(wrapped(f"  {text}", indent="      "))
    return 0
