"""``orthoglide simulate``: simulate the twelve gauge readings with the full model."""

from __future__ import annotations

import argparse
import json

import numpy as np

from ..errors import OrthoglideError
from .common import add_geometry, geometry_from_args, mm


def add_parser(subparsers) -> None:
    """Register the ``simulate`` subcommand."""
    parser = subparsers.add_parser("simulate", help="simulate the twelve gauge readings with the full model")
    add_geometry(parser)
    parser.add_argument("--sigma", type=float, default=None, metavar="MM", help="gauge noise std [mm] (default: none)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the noise (default 0)")
    parser.add_argument("--out", required=True, metavar="FILE.csv", help="readings file to write (reading,value_mm)")
    parser.add_argument("--force", action="store_true", help="overwrite an existing file")
    parser.add_argument(
        "--bar-radius",
        type=float,
        default=None,
        metavar="MM",
        help="gauges touch bar 1 of this radius [mm] (default: the midline)",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object (lengths in mm)")
    parser.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from ..machine.gauges import READINGS, full_model_readings
    from ..study.covariance import check_sigma, sample_reading_noise
    from ..study.measurements import write_readings

    geometry = geometry_from_args(args)
    experiment = full_model_readings(geometry)
    readings = experiment.readings.copy()
    if args.bar_radius is not None:
        from ..machine.gauges import bar_surface_readings

        if not (np.isfinite(args.bar_radius) and args.bar_radius > 0):
            raise OrthoglideError(f"--bar-radius must be positive, got {args.bar_radius}")
        readings = bar_surface_readings(geometry, args.bar_radius * 1e-3)
    if args.sigma is not None:
        check_sigma(args.sigma)
        readings += sample_reading_noise(np.random.default_rng(args.seed), args.sigma * 1e-3, 1)[0]
    comment = (
        f"simulated by orthoglide simulate (full model; geometry: {args.geometry or 'built-in prototype'}; "
        f"sigma: {args.sigma if args.sigma is not None else 'none'} mm; seed: {args.seed}; "
        f"gauges on {'the midline' if args.bar_radius is None else f'bar 1, radius {args.bar_radius:g} mm'})"
    )
    write_readings(args.out, readings, comment=comment, force=args.force)
    if args.json:
        print(
            json.dumps(
                {
                    "units": "mm",
                    "readings_mm": dict(zip(READINGS, mm(readings))),
                    "sigma_mm": args.sigma,
                    "closure_residual_mm": experiment.closure_residual_m * 1e3,
                    "out": str(args.out),
                }
            )
        )
        return 0
    print(f"Twelve gauge readings (full model), written to {args.out}")
    print(f"{'reading':8} {'value [mm]':>12}")
    for name, value in zip(READINGS, mm(readings)):
        print(f"{name:8} {value:12.6f}")
    print(f"largest closure residual over the seven postures: {experiment.closure_residual_m * 1e3:.2e} mm")
    return 0
