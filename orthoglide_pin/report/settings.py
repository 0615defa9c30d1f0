"""How much work ``orthoglide report`` does: the settings every section receives."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class ReportSettings:
    """How much work the report does (the defaults take about a minute on 2 cores).

    A section that needs a setting of its own adds a field here, with a default.

    Attributes:
        samples: Random six-parameter geometries of the model validation.
        grid: Actuator values per axis of the model-validation grid.
        workspace_grid: Points per axis of the TCP-difference maps.
        monte_carlo_trials: Simulated noisy experiments of the Monte Carlo check.
        seed: Seed of every random draw of the report.
        viewer: Write the meshcat page of the postures (starts a meshcat server).
        accuracy_grid: Targets per axis of the accuracy maps of the calibration example.
        stiffness_grid: Points per axis of the stiffness map (elastostatic model).
        stiffness_variations: Stiffness-ratio variations of the elastostatic comparison (1: the default only).
        design_readings: Readings of the designed protocols compared with the paper's.
        design_grid: Actuator values per axis of the designs' candidate postures.
        design_restarts: Random restarts of each design's exchange.
        closure: The full model's closure where the report solves it (the model
            validation): ``"elastic"`` (the unloaded elastostatic equilibrium) or ``"rigid"``
            (the least-squares rigid closure).
    """

    samples: int = 20
    grid: int = 4
    workspace_grid: int = 33
    monte_carlo_trials: int = 1000
    seed: int = 0
    viewer: bool = True
    accuracy_grid: int = 5
    stiffness_grid: int = 9
    stiffness_variations: int = 3
    design_readings: tuple[int, ...] = (12, 24)
    design_grid: int = 9
    design_restarts: int = 3
    closure: str = "elastic"


#: Reduced settings: the whole report in a few seconds (tests, ``orthoglide report --quick``).
QUICK = ReportSettings(
    samples=2,
    grid=2,
    workspace_grid=5,
    monte_carlo_trials=40,
    viewer=False,
    accuracy_grid=3,
    stiffness_grid=3,
    stiffness_variations=1,
    design_readings=(8,),
    design_grid=4,
    design_restarts=0,
)
