"""``orthoglide simulate``: simulate the twelve gauge readings with the full model.

``--closure elastic`` (the default) closes the loops by the unloaded elastostatic
equilibrium (:mod:`orthoglide_pin.machine.elastic_closure`); ``--closure rigid`` by the
rigid (least-squares) closure. The readings file's header and the JSON record which.
"""

from __future__ import annotations

import argparse

from ..errors import OrthoglideError
from .common import add_closure, add_geometry, geometry_from_args, mm


def add_parser(subparsers) -> None:
    """Register the ``simulate`` subcommand."""
    parser = subparsers.add_parser("simulate", help="simulate the twelve gauge readings with the full model")
    add_geometry(parser)
    parser.add_argument("--sigma", type=float, default=None, metavar="MM", help="gauge noise std [mm] (default: none)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the noise (default 0)")
    parser.add_argument("--out", required=True, metavar="FILE.csv", help="readings file to write (reading,value_mm; required)")
    parser.add_argument("--force", action="store_true", help="overwrite an existing file")
    parser.add_argument(
        "--bar-radius",
        type=float,
        default=None,
        metavar="MM",
        help="gauges touch bar 1 of this radius [mm] (default: the midline)",
    )
    parser.add_argument(
        "--gauge-fraction",
        type=float,
        default=None,
        metavar="F",
        help="midline gauges at this fraction of the leg, 0 carriage .. 1 platform (default 0.5)",
    )
    parser.add_argument(
        "--protocol",
        metavar="FILE.yaml",
        help="simulate the readings of this measurement protocol (orthoglide design) instead of the paper's twelve (default: the paper's)",
    )
    parser.add_argument(
        "--gauge-force",
        type=float,
        default=0.0,
        metavar="N",
        help="each gauge pushes on bar 1 of its leg with this force [N] along its +axis; the leg's elastostatic "
        "yield biases the readings (paper's twelve midline readings only; default 0: weightless gauges)",
    )
    add_closure(parser, "the full model that makes the readings")
    parser.add_argument("--json", action="store_true", help="print one JSON object (lengths in mm)")
    parser.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    import numpy as np

    from ..machine.elastic_closure import closure_solver
    from ..machine.gauges import bar_surface_readings, full_model_readings
    from ..machine.machine import Machine
    from ..study.covariance import check_sigma_mm, sample_reading_noise
    from ..study.measurement_model import MeasurementModel
    from ..study.measurements import write_readings

    geometry = geometry_from_args(args)
    if args.bar_radius is not None and not (np.isfinite(args.bar_radius) and args.bar_radius > 0):
        raise OrthoglideError(f"--bar-radius must be positive, got {args.bar_radius}")
    if args.sigma is not None:
        check_sigma_mm(args.sigma, "--sigma")
    protocol = None
    if args.protocol is not None:
        from ..study.protocol import load_protocol

        if args.bar_radius is not None or args.gauge_fraction is not None:
            raise OrthoglideError("--protocol gives each reading's gauge (midline, its own fraction): drop --bar-radius / --gauge-fraction")
        protocol = load_protocol(args.protocol, geometry)[0]
    measurement = MeasurementModel(
        gauge_model="midline" if args.bar_radius is None else "bar_surface",
        bar_radius=None if args.bar_radius is None else args.bar_radius * 1e-3,
        gauge_fraction=0.5 if args.gauge_fraction is None else args.gauge_fraction,
        sigma=None if args.sigma is None else args.sigma * 1e-3,
        protocol=protocol,
        gauge_force=args.gauge_force,
    )
    names = measurement.names(geometry)
    machine = Machine(geometry)
    solver = closure_solver(machine, args.closure)
    experiment = full_model_readings(geometry, solver, measurement.design(geometry))
    if measurement.gauge_model == "bar_surface":
        readings = bar_surface_readings(geometry, measurement.bar_radius, solver)
    else:
        readings = experiment.readings.copy()
    if args.gauge_force != 0.0:
        from ..study.gauge_force import reading_bias

        readings = readings + reading_bias(geometry, args.gauge_force)
    if args.sigma is not None:
        readings += sample_reading_noise(np.random.default_rng(args.seed), args.sigma * 1e-3, 1, measurement.design(geometry))[0]
    where = args.geometry or "built-in prototype"
    source = f"simulated by orthoglide simulate (full model, {args.closure} closure; geometry: {where}; seed: {args.seed})"
    header = {**measurement.header(geometry), "closure": args.closure, "source": " ".join(source.split())}
    write_readings(args.out, readings, force=args.force, header=header, names=names)
    if args.json:
        import json

        print(
            json.dumps(
                {
                    "units": "mm",
                    "closure": args.closure,
                    "readings_mm": dict(zip(names, mm(readings))),
                    "sigma_mm": args.sigma,
                    "gauge_force_n": args.gauge_force,
                    "closure_residual_mm": experiment.closure_residual_m * 1e3,
                    "out": str(args.out),
                }
            )
        )
        return 0
    what = "Twelve gauge readings" if protocol is None else f"{len(names)} gauge readings of {args.protocol}"
    print(f"{what} (full model, {args.closure} closure), written to {args.out}")
    print(f"{'reading':12} {'value [mm]':>12}")
    for name, value in zip(names, mm(readings)):
        print(f"{name:12} {value:12.6f}")
    postures = len(measurement.design(geometry).postures)
    if args.gauge_force != 0.0:
        print(f"gauge force {args.gauge_force:g} N: readings include the legs' elastostatic yield (bar 1 touched)")
    print(f"largest {args.closure} closure residual over the {postures} postures: {experiment.closure_residual_m * 1e3:.2e} mm")
    return 0
