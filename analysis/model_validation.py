"""Full multibody model versus the PSS model, and what a six-parameter calibration absorbs.

Usage: ``python -m analysis.model_validation [--samples N] [--grid G] [--seed S] [--closure elastic|rigid] [--json]``

One :class:`~orthoglide_pin.machine.machine.Machine` is moved (in place) through every
geometry studied; the full model is the elastostatic closure unless ``--closure rigid``.
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from orthoglide_pin import PROTOTYPE, Geometry
from orthoglide_pin.machine.geometry import ERROR_PARAMETERS, from_boundary, parameter_unit
from orthoglide_pin.machine.machine import Machine
from orthoglide_pin.study.comparison import beyond_assumptions, six_parameter_agreement
from orthoglide_pin.study.full_model import CLOSURES, check_closure
from orthoglide_pin.study.sensitivity import reading_sensitivity


def absorbed_by_calibration(geometry: Geometry = PROTOTYPE, machine: Machine | None = None) -> list[dict]:
    """Per error parameter: r.m.s. reading change per mm or deg, and what is left after
    fitting the six parameters to it (its Jacobian column outside the six's span).

    ``machine``: moved (in place) to ``geometry``; default: one built here.
    """
    machine = machine or Machine(geometry)
    machine.set_geometry(geometry)
    S = reading_sensitivity(machine)
    J6 = S.jacobian("all")
    Q, _ = np.linalg.qr(J6)
    Je = S.jacobian(ERROR_PARAMETERS)
    rows = []
    for k, name in enumerate(ERROR_PARAMETERS):
        column = Je[:, k] * from_boundary(name, 1.0) * 1e3  # mm per unit
        left = column - Q @ (Q.T @ column)
        rows.append(
            {
                "parameter": name,
                "unit": parameter_unit(name),
                "readings_rms_mm_per_unit": float(np.sqrt(np.mean(column**2))),
                "left_after_calibration_rms_mm_per_unit": float(np.sqrt(np.mean(left**2))),
            }
        )
    return rows


def run(
    samples: int = 20, grid: int = 3, seed: int = 0, geometry: Geometry = PROTOTYPE, quiet: bool = True, closure: str = "elastic"
) -> dict:
    check_closure(closure)
    machine = Machine(geometry)
    six = six_parameter_agreement(geometry, samples=samples, seed=seed, grid=grid, machine=machine, closure=closure)
    effects = beyond_assumptions(geometry, grid=grid, machine=machine, closure=closure)
    result = {
        "closure": closure,
        "six_parameters": six.to_mm(),
        "beyond_assumptions": [e.to_mm() for e in effects],
        "absorbed_by_calibration": absorbed_by_calibration(geometry, machine),
    }
    if not quiet:
        s = result["six_parameters"]
        print(
            f"{closure} closure; six parameters, {s['postures']} postures: TCP {s['max_tcp_difference_mm']:.1e} mm, "
            f"readings {s['max_reading_difference_mm']:.1e} mm"
        )
        print(f"{'parameter':22} {'unit':>4} {'readings rms/unit [mm]':>24} {'left after calibration [mm]':>28}")
        for r in result["absorbed_by_calibration"]:
            print(
                f"{r['parameter']:22} {r['unit']:>4} {r['readings_rms_mm_per_unit']:24.4f} "
                f"{r['left_after_calibration_rms_mm_per_unit']:28.4f}"
            )
    return result


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0], formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument("--samples", type=int, default=20, help="random six-parameter geometries")
    parser.add_argument("--grid", type=int, default=3, help="actuator values per axis of the workspace grid")
    parser.add_argument("--seed", type=int, default=0, help="seed of the random geometries")
    parser.add_argument("--closure", choices=CLOSURES, default="elastic", help="the full model's closure")
    parser.add_argument("--json", action="store_true", help="print one JSON object (lengths in mm)")
    args = parser.parse_args(argv)
    result = run(args.samples, args.grid, args.seed, quiet=args.json, closure=args.closure)
    if args.json:
        print(json.dumps(result))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
