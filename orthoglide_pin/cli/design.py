"""``orthoglide design``: propose a measurement protocol a real dial gauge can carry out."""

from __future__ import annotations

import argparse

from ..errors import OrthoglideError
from .common import add_geometry, geometry_from_args


def add_parser(subparsers) -> None:
    """Register the ``design`` subcommand."""
    parser = subparsers.add_parser("design", help="choose feasible gauge readings that calibrate best (experiment design)")
    add_geometry(parser)
    parser.add_argument(
        "--params",
        default="six",
        metavar="SET",
        help="parameters to identify: six (default, also: all), rho, L, tilts, offsets, extended or names; joined by + or ,",
    )
    parser.add_argument("--readings", type=int, default=12, metavar="N", help="number of readings to choose (default 12)")
    parser.add_argument("--criterion", choices=("params", "tcp", "d-optimal"), default="params", help="what to minimise (default params)")
    parser.add_argument(
        "--gauge-range", type=float, default=5.0, metavar="MM", help="gauge travel: largest |nominal reading| [mm] (default 5)"
    )
    parser.add_argument(
        "--contact-margin", type=float, default=3.0, metavar="MM", help="largest sideways slide of the bar under the tip [mm] (default 3)"
    )
    parser.add_argument(
        "--end-clearance", type=float, default=20.0, metavar="MM", help="contact at least this far from the bar's ends [mm] (default 20)"
    )
    parser.add_argument("--sigma", type=float, default=0.01, metavar="MM", help="gauge noise std [mm] (default 0.01)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the random restarts (default 0)")
    parser.add_argument(
        "--restarts", type=int, default=3, metavar="K", help="random starts of the exchange besides the greedy one (default 3)"
    )
    parser.add_argument(
        "--drop-unreachable",
        action="store_true",
        help="leave out (and name) the parameters no feasible protocol can tell apart, instead of refusing the set",
    )
    parser.add_argument("--out", metavar="FILE.yaml", help="write the protocol file (YAML, mm; default: print only)")
    parser.add_argument("--force", action="store_true", help="overwrite an existing --out file")
    parser.add_argument("--json", action="store_true", help="print one JSON object (lengths in mm)")
    parser.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:

    from ..files import check_file_target
    from ..study.covariance import check_sigma
    from ..study.design import design_protocol, expand_parameters
    from ..study.feasibility import GaugeLimits
    from ..study.protocol import write_protocol

    geometry = geometry_from_args(args)
    check_sigma(args.sigma)
    if args.restarts < 0:
        raise OrthoglideError(f"--restarts must be >= 0, got {args.restarts}")
    limits = GaugeLimits(args.gauge_range * 1e-3, args.contact_margin * 1e-3, args.end_clearance * 1e-3)
    names = expand_parameters(args.params)
    if args.out:  # before the computation: the same rules as the write (files.py)
        check_file_target(args.out, args.force)
    result = design_protocol(
        geometry, args.readings, names, args.criterion, limits, args.sigma, args.seed, args.restarts, drop_unreachable=args.drop_unreachable
    )
    if args.out:
        comment = (
            f"designed by orthoglide design: criterion {args.criterion}, {args.readings} readings, parameters {'+'.join(names)}, "
            f"sigma {args.sigma:g} mm, seed {args.seed}; geometry: {args.geometry or 'built-in prototype'}"
        )
        write_protocol(args.out, result.protocol, limits, comment=comment, force=args.force)
    report = to_json(result, limits, args)
    if args.json:
        import json

        print(json.dumps(report, allow_nan=False))
        return 0
    print_table(result, report, args)
    return 0


PRACTICAL_STD = 1.0  # mm or deg: see orthoglide_pin.study.design.PRACTICAL_STD


def to_json(result, limits, args: argparse.Namespace) -> dict:
    """The JSON report (mm, deg for angles)."""
    geometry = geometry_from_args(args)
    readings = []
    for reading, along, across in zip(result.protocol.readings, result.along_mm, result.across_mm):
        readings.append({**reading.to_mm(), "nominal_reading_mm": along, "across_mm": across})
    return {
        "units": "mm",
        "criterion": result.criterion,
        "criterion_value": result.value,
        "parameters": list(result.assessment.parameters),
        "sigma_mm": args.sigma,
        "seed": args.seed,
        "readings": readings,
        **result.assessment.to_json(),
        "reference": {"readings": 12, **result.reference.to_json()} if result.reference is not None else None,
        "constraints": {
            **limits.to_mm(),
            "actuator_limits_mm": [geometry.rho_min * 1e3, geometry.rho_max * 1e3],
            "feasibility": "nominal machine",
        },
        "candidates": {"feasible": result.candidates, "postures": result.postures, "readings_tried": result.considered},
        "search": {"sweeps": result.search.sweeps, "swaps": result.search.swaps, "restarts": args.restarts},
        "out_of_reach": list(result.out_of_reach),
        "blind_to": list(result.blind_to),
        "beyond_practical_reach": [n for n, v in (result.assessment.std or {}).items() if v > PRACTICAL_STD],
        "seconds": result.seconds,
        "out": args.out,
    }


def print_table(result, report: dict, args: argparse.Namespace) -> None:
    from ..machine.geometry import parameter_unit

    a, ref = result.assessment, result.reference

    def shown(value: float, unit: str) -> str:
        return f"{value:10.4f} {unit}" if value <= PRACTICAL_STD else f"out of reach (> {PRACTICAL_STD:g} {unit})"

    c = report["constraints"]
    print(
        f"Designed protocol: {len(result.protocol)} readings, criterion {result.criterion}, sigma {args.sigma:g} mm "
        f"({result.candidates} feasible candidates of {result.considered} tried, {result.seconds:.1f} s)"
    )
    print(
        f"constraints (nominal machine): gauge range {c['gauge_range_mm']:g} mm, contact margin {c['contact_margin_mm']:g} mm, "
        f"end clearance {c['end_clearance_mm']:g} mm, actuators in [{c['actuator_limits_mm'][0]:g}, {c['actuator_limits_mm'][1]:g}] mm"
    )
    columns = ("leg", "fraction", "dir", "tcp_x [mm]", "tcp_y [mm]", "tcp_z [mm]", "nominal [mm]", "across [mm]")
    widths = (3, 8, 3, 11, 11, 11, 12, 11)
    print(f"{'reading':12} " + " ".join(f"{c:>{w}}" for c, w in zip(columns, widths)))
    for row in report["readings"]:
        x, y, z = row["tcp_mm"]
        print(
            f"{row['name']:12} {row['leg']:>3} {row['fraction']:8g} {row['direction']:>3} {x:11.3f} {y:11.3f} {z:11.3f} "
            f"{row['nominal_reading_mm']:12.3f} {row['across_mm']:11.3f}"
        )
    print(f"\n{'parameter':22} {'std, designed':>14} {'std, reference':>15}")
    for n in a.parameters:
        unit = parameter_unit(n)
        reference = shown(ref.std[n], unit) if ref is not None and ref.std else "not identified"
        print(f"{n:22} {shown(a.std[n], unit):>14} {reference:>15}")
    for n in result.out_of_reach:
        print(f"{n:22} {'left out: no feasible reading tells it apart':>30}")
    if result.blind_to:
        print("every feasible reading is blind to: " + "; ".join(result.blind_to))
    print("principal combinations (std, worst first):")
    for text, std in a.combinations:
        print(f"  {std:10.4f}  {text}")
    ref_tcp = (
        f"{ref.tcp_std_max_mm:.4f} mm max, {ref.tcp_std_rms_mm:.4f} mm rms" if ref is not None and ref.tcp_std_max_mm is not None else "-"
    )
    print(f"TCP std over the workspace grid: {a.tcp_std_max_mm:.4f} mm max, {a.tcp_std_rms_mm:.4f} mm rms (reference protocol: {ref_tcp})")
    if args.out:
        print(f"wrote {args.out}")
