"""``orthoglide calibrate``: identify parameters from twelve readings."""

from __future__ import annotations

import argparse
import json

from .common import add_geometry, geometry_from_args, mm


def add_parser(subparsers) -> None:
    """Register the ``calibrate`` subcommand."""
    parser = subparsers.add_parser("calibrate", help="identify parameters from twelve readings")
    source = parser.add_mutually_exclusive_group(required=True)
    source.add_argument("readings", nargs="?", metavar="READINGS.csv", help="readings file (reading,value_mm)")
    source.add_argument("--paper-experiment", type=int, metavar="N", help="use the paper's experiment 1, 2 or 3")
    add_geometry(parser)
    parser.add_argument("--params", default="all", metavar="SET", help="all (default), rho, L, extended, or a comma list")
    parser.add_argument("--method", choices=("linear", "nonlinear"), default="nonlinear")
    parser.add_argument("--model", choices=("full", "pss"), default="full", help="model fitted by the nonlinear method")
    parser.add_argument("--json", action="store_true", help="print one JSON object (lengths in mm)")
    parser.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from ..machine.gauges import READINGS
    from ..machine.geometry import parameter_unit
    from ..study.identification import identify_linear, identify_nonlinear
    from ..study.measurements import read_readings
    from ..study.paper_data import DIFFERENCES, difference_matrix, experiment_differences, experiment_readings
    from ..study.sensitivity import ReadingSensitivity, resolve_parameters

    geometry = geometry_from_args(args)
    names = resolve_parameters(args.params)
    combine, labels = None, READINGS
    if args.paper_experiment is not None:
        if args.paper_experiment == 1:
            observations = experiment_differences(1) * 1e-3
            combine, labels = difference_matrix(), DIFFERENCES
        else:
            observations = experiment_readings(args.paper_experiment) * 1e-3
        source = f"paper experiment {args.paper_experiment}"
    else:
        observations = read_readings(args.readings)
        source = args.readings
    if args.method == "linear":
        sens = ReadingSensitivity(geometry)
        from ..machine.gauges import full_model_readings

        predicted = full_model_readings(geometry, solver=sens.solver).readings
        result = identify_linear(observations, sens.jacobian(names), names, geometry, predicted, combine)
    else:
        result = identify_nonlinear(observations, names, geometry, args.model, combine=combine)
    values = {n: _boundary(n, v) for n, v in result.parameters.items()}
    report = {
        "units": "mm",
        "source": source,
        "method": args.method,
        "model": args.model if args.method == "nonlinear" else "full (linearised)",
        "parameter_units": {n: parameter_unit(n) for n in names},
        "parameters": values,
        "residual_rms_mm_before": result.rms_before * 1e3,
        "residual_rms_mm_after": result.rms_after * 1e3,
        "residuals_mm": dict(zip(labels, mm(result.residuals_after))),
    }
    if args.json:
        print(json.dumps(report))
        return 0
    print(f"Identification from {source} ({args.method}, {report['model']} model)")
    for n, v in values.items():
        print(f"  {n:22} {v:+10.4f} {parameter_unit(n)}")
    print(f"residual rms: {report['residual_rms_mm_before']:.4f} mm before, {report['residual_rms_mm_after']:.4f} mm after")
    print(f"{'reading':8} {'before [mm]':>12} {'after [mm]':>12}")
    for label, b, a in zip(labels, mm(result.residuals_before), mm(result.residuals_after)):
        print(f"{label:8} {b:12.4f} {a:12.4f}")
    return 0


def _boundary(name: str, value_si: float) -> float:
    from ..machine.geometry import to_boundary

    return to_boundary(name, value_si)
