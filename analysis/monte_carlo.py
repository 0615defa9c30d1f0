"""Monte Carlo: random machines, noisy simulated readings, identified six parameters.

Each trial draws a machine (the six parameters uniform in +-``scale_mm``; optionally
unmodelled errors: actuator tilts of ``fixed_tilt_deg`` plus a uniform +-``tilt_deg``,
and axis offsets uniform in +-``offset_mm``; a fixed tilt shows as a bias, random ones
as extra spread), simulates the twelve readings with the full model, adds gauge noise
(independent on every raw reading, sigma), and identifies the six parameters with the
nonlinear fit of the full model restricted to the six (or the linear eq. (11)). Output:
bias and spread of the estimate errors per parameter, and of the well-determined
combinations ``drho_i - dL_i``, beside the spread eq. (12) predicts.

Parallel over processes (``--jobs``); each trial has its own seed from one
``SeedSequence``, so the result does not depend on the number of jobs.

Usage: ``python -m analysis.monte_carlo [--trials N] [--jobs J] [--seed S] [--tilt-deg T] [--json]``
"""

from __future__ import annotations

import argparse
import json
import math
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from orthoglide_pin import PROTOTYPE
from orthoglide_pin.machine.gauges import full_model_readings
from orthoglide_pin.machine.geometry import SIX_PARAMETERS
from orthoglide_pin.study.covariance import least_squares_covariance, sample_reading_noise
from orthoglide_pin.study.identification import identify_linear, identify_nonlinear
from orthoglide_pin.study.sensitivity import analytic_jacobian


def trial(args: tuple) -> list[float]:
    """One trial: estimate minus truth of the six parameters [mm]."""
    seed, sigma_mm, scale_mm, tilt_deg, fixed_tilt_deg, offset_mm, method = args
    rng = np.random.default_rng(seed)
    g = PROTOTYPE.replace(
        drho=tuple(rng.uniform(-scale_mm, scale_mm, 3) * 1e-3),
        dL=tuple(rng.uniform(-scale_mm, scale_mm, 3) * 1e-3),
        axis_tilt=tuple(tuple(np.radians(fixed_tilt_deg + rng.uniform(-tilt_deg, tilt_deg, 2))) for _ in range(3)),
        axis_offset=tuple(tuple(rng.uniform(-offset_mm, offset_mm, 2) * 1e-3) for _ in range(3)),
    )
    readings = full_model_readings(g).readings + sample_reading_noise(rng, sigma_mm * 1e-3, 1)[0]
    if method == "linear":
        result = identify_linear(readings, analytic_jacobian(PROTOTYPE), "all")
    else:
        result = identify_nonlinear(readings, "all", tolerance=1e-12)
    truth = np.array([*g.drho, *g.dL])
    return ((np.array(list(result.parameters.values())) - truth) * 1e3).tolist()


def summarise(errors: np.ndarray, sigma_mm: float) -> dict:
    predicted = np.sqrt(np.diag(least_squares_covariance(analytic_jacobian(PROTOTYPE), sigma_mm)))
    D = np.hstack([np.eye(3), -np.eye(3)])  # drho_i - dL_i
    combos = errors @ D.T
    predicted_combos = np.sqrt(np.diag(D @ least_squares_covariance(analytic_jacobian(PROTOTYPE), sigma_mm) @ D.T))
    n = errors.shape[0]
    return {
        "trials": n,
        "parameters": list(SIX_PARAMETERS),
        "bias_mm": errors.mean(axis=0).tolist(),
        "std_mm": errors.std(axis=0, ddof=1).tolist(),
        "predicted_std_mm": predicted.tolist(),
        "bias_standard_error_mm": (errors.std(axis=0, ddof=1) / math.sqrt(n)).tolist(),
        "combinations": ["drho_x - dL_x", "drho_y - dL_y", "drho_z - dL_z"],
        "combination_bias_mm": combos.mean(axis=0).tolist(),
        "combination_std_mm": combos.std(axis=0, ddof=1).tolist(),
        "combination_predicted_std_mm": predicted_combos.tolist(),
    }


def run(
    trials: int = 200,
    sigma_mm: float = 0.01,
    seed: int = 0,
    jobs: int = 1,
    scale_mm: float = 1.0,
    tilt_deg: float = 0.0,
    offset_mm: float = 0.0,
    method: str = "nonlinear",
    fixed_tilt_deg: float = 0.0,
    quiet: bool = True,
) -> dict:
    seeds = np.random.SeedSequence(seed).generate_state(trials)
    tasks = [(int(s), sigma_mm, scale_mm, tilt_deg, fixed_tilt_deg, offset_mm, method) for s in seeds]
    if jobs > 1:
        with ProcessPoolExecutor(max_workers=jobs) as pool:
            errors = list(pool.map(trial, tasks, chunksize=max(1, trials // (4 * jobs))))
    else:
        errors = [trial(t) for t in tasks]
    result = summarise(np.array(errors), sigma_mm)
    result.update(
        {
            "sigma_mm": sigma_mm,
            "seed": seed,
            "scale_mm": scale_mm,
            "tilt_deg": tilt_deg,
            "fixed_tilt_deg": fixed_tilt_deg,
            "offset_mm": offset_mm,
            "method": method,
        }
    )
    result["errors_mm"] = errors
    if not quiet:
        print(
            f"{trials} trials, sigma {sigma_mm} mm, unmodelled tilts {fixed_tilt_deg:+g} +-{tilt_deg} deg, "
            f"offsets +-{offset_mm} mm ({method})"
        )
        print(f"{'':16} {'bias [mm]':>10} {'std [mm]':>10} {'eq.12 std':>10}")
        for k, name in enumerate(result["parameters"]):
            print(f"{name:16} {result['bias_mm'][k]:10.4f} {result['std_mm'][k]:10.4f} {result['predicted_std_mm'][k]:10.4f}")
        for k, name in enumerate(result["combinations"]):
            print(
                f"{name:16} {result['combination_bias_mm'][k]:10.4f} {result['combination_std_mm'][k]:10.4f} "
                f"{result['combination_predicted_std_mm'][k]:10.4f}"
            )
    return result


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=200)
    parser.add_argument("--sigma", type=float, default=0.01, help="gauge noise std [mm]")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--jobs", type=int, default=1)
    parser.add_argument("--tilt-deg", type=float, default=0.0, help="unmodelled actuator tilts, uniform +- [deg]")
    parser.add_argument("--fixed-tilt-deg", type=float, default=0.0, help="unmodelled tilt of every actuator axis [deg]")
    parser.add_argument("--offset-mm", type=float, default=0.0, help="unmodelled axis offsets, uniform +- [mm]")
    parser.add_argument("--method", choices=("linear", "nonlinear"), default="nonlinear")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    result = run(
        args.trials, args.sigma, args.seed, args.jobs, 1.0, args.tilt_deg, args.offset_mm, args.method, args.fixed_tilt_deg, quiet=args.json
    )
    if args.json:
        print(json.dumps(result))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
