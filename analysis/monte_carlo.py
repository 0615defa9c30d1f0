"""Monte Carlo: random machines, noisy simulated readings, identified six parameters.

Each trial draws a machine (the six parameters uniform in +-``scale_mm``; optionally
unmodelled errors: actuator tilts of ``fixed_tilt_deg`` plus a uniform +-``tilt_deg``,
and axis offsets uniform in +-``offset_mm``; a fixed tilt shows as a bias, random ones
as extra spread), simulates the twelve readings with the full model, adds gauge noise
(independent on every raw reading, sigma), and identifies the six parameters with the
nonlinear fit of the full model restricted to the six (or the linear eq. (11)). Output:
bias and spread of the estimate errors per parameter, and of the well-determined
combinations ``drho_i - dL_i``, beside the spread eq. (12) predicts.

The trials run in chunks of ``chunk`` (bounded memory, a progress bar per chunk): one
:class:`~orthoglide_pin.machine.machine.Machine` per chunk simulates the readings (its
geometry changes in place from trial to trial), and one stacked Gauss-Newton
(:func:`~orthoglide_pin.study.batch_identification.identify_pss_batch`) identifies the
whole chunk. The fitted model is the full model restricted to the six parameters, which
for the prototype's start geometry is the PSS model (equal to closure precision; see the
report's model validation).

Parallel over processes (``--jobs``, joblib); each trial has its own seed from one
``SeedSequence`` and the fit of a trial does not depend on its chunk, so the result does
not depend on the number of jobs.

Usage: ``python -m analysis.monte_carlo [--trials N] [--jobs J] [--chunk C] [--seed S] [--tilt-deg T] [--json]``
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from typing import NamedTuple

import numpy as np

from orthoglide_pin import PROTOTYPE, Machine, OrthoglideError
from orthoglide_pin.machine.geometry import SIX_PARAMETERS, Geometry
from orthoglide_pin.study.batch_identification import identify_pss_batch
from orthoglide_pin.study.covariance import least_squares_covariance, sample_reading_noise
from orthoglide_pin.study.sensitivity import analytic_jacobian

#: Trials per chunk: one Machine and one stacked fit each.
CHUNK = 500


class Draws(NamedTuple):
    """How the machines of the trials are drawn (mm, deg)."""

    sigma_mm: float
    scale_mm: float
    tilt_deg: float
    fixed_tilt_deg: float
    offset_mm: float


def draw_machine(rng: np.random.Generator, draws: Draws) -> Geometry:
    """A random machine: the six parameters, and optionally unmodelled tilts and offsets."""
    scale, tilt, offset = draws.scale_mm, draws.tilt_deg, draws.offset_mm
    return PROTOTYPE.replace(
        drho=tuple(rng.uniform(-scale, scale, 3) * 1e-3),
        dL=tuple(rng.uniform(-scale, scale, 3) * 1e-3),
        axis_tilt=tuple(tuple(np.radians(draws.fixed_tilt_deg + rng.uniform(-tilt, tilt, 2))) for _ in range(3)),
        axis_offset=tuple(tuple(rng.uniform(-offset, offset, 2) * 1e-3) for _ in range(3)),
    )


def simulate(seeds, draws: Draws, machine: Machine | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Truths (n x 6) [m] and noisy readings (n x 12) [m] of the trials with these seeds."""
    machine = machine or Machine(PROTOTYPE)
    truths, readings = np.empty((len(seeds), 6)), np.empty((len(seeds), 12))
    for k, seed in enumerate(seeds):
        rng = np.random.default_rng(int(seed))
        g = draw_machine(rng, draws)
        machine.set_geometry(g)
        readings[k] = machine.readings().readings + sample_reading_noise(rng, draws.sigma_mm * 1e-3, 1)[0]
        truths[k] = (*g.drho, *g.dL)
    return truths, readings


def chunk_errors(seeds, draws: Draws, method: str) -> np.ndarray:
    """Estimate minus truth of the six parameters [mm] for one chunk of trials (n x 6)."""
    truths, readings = simulate(seeds, draws)
    if method == "linear":
        estimates = readings @ np.linalg.pinv(analytic_jacobian(PROTOTYPE)).T
    else:
        estimates = identify_pss_batch(readings, "all", start=PROTOTYPE, tolerance=1e-12).parameters
    return (estimates - truths) * 1e3


def trial_errors(
    trials: int, draws: Draws, seed: int = 0, method: str = "nonlinear", jobs: int = 1, chunk: int = CHUNK, progress: bool = False
):
    """Estimate errors [mm] (trials x 6), chunk by chunk, over ``jobs`` processes (joblib)."""
    from joblib import Parallel, delayed
    from tqdm import tqdm

    if trials < 2 or chunk < 1 or jobs < 1:
        raise ValueError("need trials >= 2, chunk >= 1 and jobs >= 1")
    seeds = np.random.SeedSequence(seed).generate_state(trials)
    chunks = [seeds[k : k + chunk] for k in range(0, trials, chunk)]
    tasks = (delayed(chunk_errors)(c, draws, method) for c in chunks)
    results = Parallel(n_jobs=jobs, return_as="generator")(tasks)
    bar = tqdm(total=trials, unit="trial", disable=not progress, file=sys.stderr)
    errors = np.empty((trials, 6))
    start = 0
    for result in results:  # in chunk order
        errors[start : start + len(result)] = result
        start += len(result)
        bar.update(len(result))
    bar.close()
    return errors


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
    chunk: int = CHUNK,
    progress: bool = False,
) -> dict:
    draws = Draws(sigma_mm, scale_mm, tilt_deg, fixed_tilt_deg, offset_mm)
    errors = trial_errors(trials, draws, seed, method, jobs, chunk, progress)
    result = summarise(errors, sigma_mm)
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
    result["errors_mm"] = errors.tolist()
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
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0], formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument("--trials", type=int, default=200, help="simulated noisy experiments")
    parser.add_argument("--sigma", type=float, default=0.01, help="gauge noise std [mm]")
    parser.add_argument("--seed", type=int, default=0, help="seed of the noise")
    parser.add_argument("--jobs", type=int, default=1, help="worker processes (joblib)")
    parser.add_argument("--chunk", type=int, default=CHUNK, help="trials per chunk (one machine and one stacked fit each)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    parser.add_argument("--tilt-deg", type=float, default=0.0, help="unmodelled actuator tilts, uniform +- [deg]")
    parser.add_argument("--fixed-tilt-deg", type=float, default=0.0, help="unmodelled tilt of every actuator axis [deg]")
    parser.add_argument("--offset-mm", type=float, default=0.0, help="unmodelled axis offsets, uniform +- [mm]")
    parser.add_argument("--method", choices=("linear", "nonlinear"), default="nonlinear", help="identification method")
    parser.add_argument("--json", action="store_true", help="print one JSON object (lengths in mm)")
    args = parser.parse_args(argv)
    for name, value, least in (("--trials", args.trials, 2), ("--jobs", args.jobs, 1), ("--chunk", args.chunk, 1)):
        if value < least:
            parser.error(f"{name} must be at least {least}, got {value}")
    try:
        result = run(
            args.trials,
            args.sigma,
            args.seed,
            args.jobs,
            1.0,
            args.tilt_deg,
            args.offset_mm,
            args.method,
            args.fixed_tilt_deg,
            quiet=args.json,
            chunk=args.chunk,
            progress=not args.no_progress,
        )
    except OrthoglideError as exc:
        print(f"monte_carlo: error: {exc}", file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps(result))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
