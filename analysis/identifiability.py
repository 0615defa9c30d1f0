"""Identifiability beyond the paper's seven postures.

Which parameters become identifiable, and how precisely, when the experiment changes:

* the paper's design (Zero, Max, Min per leg; gauges at the leg's middle);
* intermediate postures added (both gauges of every leg at more strokes);
* the gauges placed elsewhere on the leg (a quarter or three quarters of the way);
* the single-posture two-gauge method of Fig. 4a, alone and with the paper's design;
* a greedy D-optimal choice of strokes from a candidate grid.

Parameter sets: the six of the paper, the six plus the actuator axis tilts (12), the six
plus tilts and axis offsets (18). Precision: the standard deviation of each estimate by
eq. (12) with the design's own correlated noise (independent noise on every raw gauge
reading), sigma in mm. D-optimality: maximise ``log det(J^T E^-1 J)`` (the information
of the GLS estimate, J in mm per mm or deg).

Usage: ``python -m analysis.identifiability [--sigma MM] [--budget K] [--json]``
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from orthoglide_pin import PROTOTYPE, Geometry
from orthoglide_pin.machine.gauges import ExperimentDesign, paper_design, relative_reading, stroke_design, two_gauge_design
from orthoglide_pin.machine.geometry import SIX_PARAMETERS
from orthoglide_pin.machine.machine import Machine
from orthoglide_pin.study.covariance import least_squares_covariance
from orthoglide_pin.study.identifiability import analyse, scale_to_boundary_units
from orthoglide_pin.study.sensitivity import ReadingSensitivity, reading_sensitivity

TILTS = tuple(f"axis_tilt_{leg}_{c}" for leg in "xyz" for c in "ab")
OFFSETS = tuple(f"axis_offset_{leg}_{c}" for leg in "xyz" for c in "ab")
PARAMETER_SETS = {"six": SIX_PARAMETERS, "six+tilts": SIX_PARAMETERS + TILTS, "six+tilts+offsets": SIX_PARAMETERS + TILTS + OFFSETS}


def designs(geometry: Geometry) -> dict[str, ExperimentDesign]:
    """The experiment designs compared."""
    paper = paper_design(geometry)
    mid = (0.5 * geometry.rho_max, 0.5 * geometry.rho_min)
    return {
        "paper (7 postures)": paper,
        "paper + half strokes (13 postures)": paper + stroke_design(geometry, mid),
        "gauges at 1/4 of the leg": paper_design(geometry, 0.25),
        "gauges at 3/4 of the leg": paper_design(geometry, 0.75),
        "gauges at 1/4 and 3/4": paper_design(geometry, 0.25) + paper_design(geometry, 0.75),
        "Fig. 4a two-gauge only": two_gauge_design(geometry),
        "paper + Fig. 4a": paper + two_gauge_design(geometry),
    }


def assess(sensitivity: ReadingSensitivity, design: ExperimentDesign, names: tuple[str, ...], sigma_mm: float) -> dict:
    J = scale_to_boundary_units(sensitivity.jacobian(names, design), names)  # mm per mm or deg
    info = analyse(J, names)
    out = {
        "observations": len(design.names),
        "rank": info.rank,
        "parameters": len(names),
        "condition_number": info.condition_number if info.identifiable else None,
        "smallest_singular_value": float(info.singular_values[-1]),
        "max_std": None,
        "std": None,
    }
    if info.identifiable:
        std = np.sqrt(np.diag(least_squares_covariance(J, sigma_mm, design)))
        out["std"] = dict(zip(names, std.tolist()))
        out["max_std"] = float(std.max())
    return out


def greedy_d_optimal(
    geometry: Geometry,
    names: tuple[str, ...],
    budget: int,
    candidates_mm=(-100, -80, -60, -40, -20, 20, 40, 60),
    sensitivity: ReadingSensitivity | None = None,
) -> dict:
    """Choose ``budget`` (leg, stroke) postures greedily by the D-criterion.

    A chosen posture adds the two gauges of that leg, read against Zero. Starts empty;
    until the information matrix is regular, ``log det(I + J^T E^-1 J)`` is used instead.
    ``sensitivity``: the reading sensitivity of ``geometry`` (default: that of a machine built here).
    """
    sensitivity = sensitivity or reading_sensitivity(Machine(geometry))
    candidates = [(leg, s * 1e-3) for leg in range(3) for s in candidates_mm]

    def design_of(chosen):
        obs = []
        for leg, stroke in chosen:
            for direction in range(3):
                if direction != leg:
                    obs.append(relative_reading(f"{'xyz'[direction]}{'xyz'[leg]}@{stroke * 1e3:+g}", leg, direction, stroke))
        return ExperimentDesign(tuple(obs))

    # one Jacobian with every candidate, then select rows
    full = design_of(candidates)
    J_all = scale_to_boundary_units(sensitivity.jacobian(names, full), names)

    def criterion(chosen_idx):
        rows = [2 * k + j for k in chosen_idx for j in range(2)]
        d = ExperimentDesign(tuple(full.observations[r] for r in rows))
        J = J_all[rows]
        info = J.T @ np.linalg.solve(d.noise_covariance(1.0), J)
        sign, logdet = np.linalg.slogdet(info)
        regular = sign > 0 and np.linalg.matrix_rank(info) == len(names)
        return (1, logdet) if regular else (0, np.linalg.slogdet(np.eye(len(names)) + info)[1])

    chosen: list[int] = []
    history = []
    for _ in range(budget):
        best = max((k for k in range(len(candidates)) if k not in chosen), key=lambda k: criterion(chosen + [k]))
        chosen.append(best)
        regular, value = criterion(chosen)
        history.append(
            {"leg": "xyz"[candidates[best][0]], "stroke_mm": candidates[best][1] * 1e3, "regular": bool(regular), "log_det": float(value)}
        )
    return {"criterion": "D-optimal, log det(J^T E^-1 J), J in mm per mm or deg", "parameters": list(names), "choices": history}


def run(sigma_mm: float = 0.01, budget: int = 9, geometry: Geometry = PROTOTYPE, quiet: bool = True) -> dict:
    sensitivity = reading_sensitivity(Machine(geometry))  # one machine, one sensitivity model
    table = []
    for design_name, design in designs(geometry).items():
        for set_name, names in PARAMETER_SETS.items():
            row = {"design": design_name, "set": set_name}
            row.update(assess(sensitivity, design, names, sigma_mm))
            table.append(row)
    result = {
        "sigma_mm": sigma_mm,
        "table": table,
        "greedy": greedy_d_optimal(geometry, PARAMETER_SETS["six+tilts"], budget, sensitivity=sensitivity),
    }
    if not quiet:
        print(f"{'design':36} {'set':18} {'obs':>4} {'rank':>5} {'cond':>10} {'max std':>10}  (sigma = {sigma_mm} mm)")
        for r in table:
            cond = f"{r['condition_number']:10.3g}" if r["condition_number"] else f"{'-':>10}"
            std = f"{r['max_std']:10.4f}" if r["max_std"] is not None else f"{'-':>10}"
            print(f"{r['design']:36} {r['set']:18} {r['observations']:4d} {r['rank']:3d}/{r['parameters']:<2d}{cond} {std}")
        print(
            "\ngreedy D-optimal strokes for six + tilts: "
            + ", ".join(f"{c['leg']}{c['stroke_mm']:+g}" for c in result["greedy"]["choices"])
        )
    return result


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0], formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument("--sigma", type=float, default=0.01, help="gauge noise std [mm]")
    parser.add_argument("--budget", type=int, default=9, help="postures chosen by the greedy D-optimal design")
    parser.add_argument("--json", action="store_true", help="print one JSON object (lengths in mm)")
    args = parser.parse_args(argv)
    result = run(args.sigma, args.budget, quiet=args.json)
    if args.json:
        print(json.dumps(result))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
