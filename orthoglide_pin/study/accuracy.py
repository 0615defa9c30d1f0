"""Accuracy map: the TCP error over the workspace when a controller uses one geometry
(the *model*) to command a machine that is another (the *actual* one).

For each target TCP of a grid, the controller sends the commands that put the model's
full closed-chain TCP on the target (:func:`~orthoglide_pin.study.compensation.commands`, those of
:func:`~orthoglide_pin.study.compensation.compensate`);
the actual machine closes its loops at those commands and its TCP lands off the target
by the *error*. With the nominal geometry as model this is the machine's uncalibrated
accuracy; with a calibrated file, what the calibration leaves; with a six-parameter
calibration of a machine with actuator tilts, what the six parameters cannot absorb.
A machine against itself has zero error (to the closure precision).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..machine.machine import Machine
from ..machine.postures import tcp_position
from .compensation import commands, reachable, workspace_grid


class AccuracyMap(NamedTuple):
    """TCP errors over a grid of targets.

    Attributes:
        axis: Grid values per axis [m] (the cube ``[rho_min, rho_max]^3``).
        targets: Targets inside the model's workspace, (n, 3) [m].
        errors: Actual TCP minus target, (n, 3) [m].
        outside: Grid targets outside the model's workspace (skipped), (m, 3) [m].
    """

    axis: np.ndarray
    targets: np.ndarray
    errors: np.ndarray
    outside: np.ndarray

    @property
    def norms(self) -> np.ndarray:
        """|error| per target [m]."""
        return np.linalg.norm(self.errors, axis=1)

    @property
    def max(self) -> float:
        """Largest |error| [m]."""
        return float(self.norms.max())

    @property
    def rms(self) -> float:
        """Root mean square of |error| over the targets [m]."""
        return float(np.sqrt(np.mean(self.norms**2)))

    @property
    def per_axis_max(self) -> np.ndarray:
        """Largest |error| along x, y, z [m]."""
        return np.max(np.abs(self.errors), axis=0)

    def to_json(self) -> dict:
        """The map in mm (keys: ``units``, ``max_mm``, ``rms_mm``, ``per_axis_max_mm``, ``grid``)."""
        return {
            "units": "mm",
            "max_mm": self.max * 1e3,
            "rms_mm": self.rms * 1e3,
            "per_axis_max_mm": (self.per_axis_max * 1e3).tolist(),
            "grid": {
                "axis_mm": (self.axis * 1e3).tolist(),
                "points": len(self.axis) ** 3,
                "inside": len(self.targets),
                "targets_mm": (self.targets * 1e3).tolist(),
                "errors_mm": (self.errors * 1e3).tolist(),
                "outside_mm": (self.outside * 1e3).tolist(),
            },
        }


def accuracy_map(actual: Machine, model: Machine, n: int = 7, closure: str = "rigid") -> AccuracyMap:
    """TCP error of ``actual`` commanded with ``model`` over an ``n^3`` grid of targets.

    Targets the model cannot reach within its actuator limits are skipped (listed in
    ``outside``). ``closure`` (``"rigid"`` or ``"elastic"``) closes both machines' loops:
    the controller's inverse kinematics and the actual machine's TCP.
    """
    from ..machine.elastic_closure import closure_solver

    grid = workspace_grid(model, n)
    inside = reachable(model, grid)
    solver = closure_solver(actual, closure)
    data = solver.data  # the solver's own pin.Data
    targets, errors = grid[inside], []
    for target in targets:
        rho = commands(model, target, closure=closure).rho  # no nominal controller's closure: not mapped
        result = solver.solve(rho, allow_out_of_range=True)
        errors.append(tcp_position(solver.omodel, data, result.q) - target)
    return AccuracyMap(np.unique(grid[:, 0]), targets, np.array(errors).reshape(-1, 3), grid[~inside])
