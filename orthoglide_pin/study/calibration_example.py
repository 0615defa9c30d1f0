"""The built-in calibration example: a simulated machine, calibrated, and its accuracy.

The *true* machine has the encoder offsets and leg-length deviations of the README's
example and, beyond the paper's assumptions, small actuator axis tilts
(:data:`EXAMPLE_TILTS_DEG`). Its twelve readings are simulated with the full model, with
seeded gauge noise; they are calibrated twice from the nominal geometry, with the six
parameters of the paper and with the six plus the six axis tilts (twelve parameters from
twelve readings: exactly determined); each result is used as the controller's model and
its accuracy map is computed against the true machine, beside that of the nominal
controller.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ..machine.gauges import full_model_readings
from ..machine.geometry import SIX_PARAMETERS, Geometry
from ..machine.machine import Machine
from .accuracy import AccuracyMap, accuracy_map
from .covariance import sample_reading_noise
from .identification import IdentificationResult, identify_nonlinear

#: Encoder offsets and leg-length deviations of the example [mm].
EXAMPLE_DRHO_MM = (0.3, -0.2, 0.1)
EXAMPLE_DL_MM = (0.1, 0.4, -0.2)
#: Actuator axis tilts of the example, per leg (a, b) [deg].
EXAMPLE_TILTS_DEG = ((0.05, -0.03), (0.02, 0.04), (-0.05, 0.03))
TILTS = tuple(f"axis_tilt_{leg}_{c}" for leg in "xyz" for c in "ab")
#: The calibrations compared: label -> parameter set.
PARAMETER_SETS = {"six parameters": SIX_PARAMETERS, "six + actuator tilts": SIX_PARAMETERS + TILTS}


class ExampleStudy(NamedTuple):
    """The example's machines, calibrations and accuracy maps.

    Attributes:
        truth: The true machine's geometry.
        sigmas_mm: Gauge noise of each set of simulated readings [mm] (0: noise-free).
        seed: Seed of the noise.
        fits: ``(sigma_mm, parameter-set label)`` -> identification (corrections to the
            nominal geometry).
        maps: ``"nominal"`` or ``(sigma_mm, parameter-set label)`` -> accuracy map of the
            true machine commanded with that model.
    """

    truth: Geometry
    sigmas_mm: tuple[float, ...]
    seed: int
    fits: dict[tuple[float, str], IdentificationResult]
    maps: dict[object, AccuracyMap]


def example_truth(base: Geometry) -> Geometry:
    """The true machine: ``base``'s nominal dimensions with the example's errors."""
    tilts = tuple(tuple(math.radians(v) for v in pair) for pair in EXAMPLE_TILTS_DEG)
    return base.nominal_with(drho=tuple(v * 1e-3 for v in EXAMPLE_DRHO_MM), dL=tuple(v * 1e-3 for v in EXAMPLE_DL_MM), axis_tilt=tilts)


def run_example(
    base: Geometry,
    sigmas_mm: tuple[float, ...] = (0.0, 0.01),
    seed: int = 0,
    grid: int = 5,
    actual: Machine | None = None,
    model: Machine | None = None,
) -> ExampleStudy:
    """Simulate, calibrate (six and twelve parameters) and map the accuracy of the example.

    Args:
        base: Geometry whose nominal dimensions (L, d, r, limits) the example uses.
        sigmas_mm: Gauge noise std per raw reading [mm] of each simulated experiment; 0
            for noise-free readings.
        seed: Seed of the noise (the same draw, scaled, for every sigma).
        grid: Targets per axis of the accuracy maps.
        actual: A machine to move (in place) to the true machine; default: one built here.
        model: Another machine, moved through the controller models and the fits'
            geometries; default: one built here.
    """
    truth = example_truth(base)
    actual = actual or Machine(truth)
    actual.set_geometry(truth)
    clean = full_model_readings(truth, actual.solver).readings
    unit_noise = sample_reading_noise(np.random.default_rng(seed), 1.0, 1)[0]
    nominal = truth.nominal()
    model = model or Machine(nominal)
    model.set_geometry(nominal)
    maps: dict[object, AccuracyMap] = {"nominal": accuracy_map(actual, model, grid)}
    fits = {}
    for sigma in sigmas_mm:
        readings = clean + sigma * 1e-3 * unit_noise
        for label, names in PARAMETER_SETS.items():
            fit = fits[(sigma, label)] = identify_nonlinear(readings, names, start=nominal, tolerance=1e-12, machine=model)
            model.set_geometry(fit.geometry)
            maps[(sigma, label)] = accuracy_map(actual, model, grid)
    return ExampleStudy(truth, tuple(sigmas_mm), seed, fits, maps)
