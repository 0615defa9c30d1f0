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
from .compensation import commands, commands_many, reachable, workspace_grid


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

    A rigid model within the paper's assumptions (only the six parameters off nominal) is
    commanded by eq. (3), the PSS inverse kinematics: there it is the full model's (its loops
    close exactly on the PSS solution), and Newton from it would stop before its first step.
    Beyond them, Newton starts from eq. (3) plus the full model's correction to it
    (:class:`_Correction`), fitted over a few targets spread over the map (rigid: the
    others' Newton iterations then run side by side, :func:`commands_many`) or over the
    targets done so far (elastic). The actual machine's rigid closures run side by side
    (:meth:`ClosureSolver.solve_many <orthoglide_pin.machine.closure.ClosureSolver.solve_many>`).
    """
    from ..machine.elastic_closure import closure_solver

    grid = workspace_grid(model, n)
    inside = reachable(model, grid)
    solver = closure_solver(actual, closure)
    data = solver.data  # the solver's own pin.Data
    targets = grid[inside]
    eq3 = model.pss.inverse_kinematics(targets, check_limits=False)  # every target at once
    if closure == "rigid" and model.geometry.satisfies_paper_assumptions:
        rhos = eq3  # eq. (3) is the full model's inverse kinematics there (to 1e-17 m): Newton would take no step
    else:  # no nominal controller's closure beside the commands: it is not mapped
        rhos = _commands(model, targets, eq3, closure)
    if closure == "rigid":  # the actual machine's closures side by side (ClosureSolver.solve_many)
        results = solver.solve_many(rhos, allow_out_of_range=True)
    else:
        results = [solver.solve(rho, allow_out_of_range=True) for rho in rhos]
    errors = [tcp_position(solver.omodel, data, result.q) - target for target, result in zip(targets, results)]
    return AccuracyMap(np.unique(grid[:, 0]), targets, np.array(errors).reshape(-1, 3), grid[~inside])


#: Targets of a map whose commands are found first, spread over it, to fit the
#: :class:`_Correction` that starts the others' Newton.
SPREAD_TARGETS = 5


def _commands(model: Machine, targets: np.ndarray, eq3: np.ndarray, closure: str) -> np.ndarray:
    """The model's commands [m] for every target (N x 3), Newton from eq. (3) plus a :class:`_Correction`.

    Rigid: :func:`commands_many` first for :data:`SPREAD_TARGETS` targets spread over the
    list, from eq. (3), then for all the others side by side, from eq. (3) plus the
    correction fitted to those. Elastic: one :func:`commands` per target in grid order, the
    correction refitted after each.
    """
    correction, rhos = _Correction(), np.empty_like(eq3)
    if closure != "rigid":
        for k, (target, pss_rho) in enumerate(zip(targets, eq3)):
            rhos[k] = commands(model, target, closure=closure, initial=pss_rho + correction.guess(target)).rho
            correction.add(target, rhos[k] - pss_rho)
        return rhos
    first = np.unique(np.linspace(0, len(targets) - 1, min(len(targets), SPREAD_TARGETS)).round().astype(int))
    rest = np.setdiff1d(np.arange(len(targets)), first)
    rhos[first] = [c.rho for c in commands_many(model, targets[first], closure, eq3[first])]
    for k in first.tolist():
        correction.add(targets[k], rhos[k] - eq3[k])
    if rest.size:
        starts = eq3[rest] + np.array([correction.guess(target) for target in targets[rest]])
        rhos[rest] = [c.rho for c in commands_many(model, targets[rest], closure, starts)]
    return rhos


class _Correction:
    """Newton's warm start over a map: what the full model adds to eq. (3), the PSS inverse
    kinematics, fitted (affine in the target) over the targets done so far.

    Beyond the paper's assumptions (actuator tilts) the full model's commands differ from the
    PSS model's by about 1e-4 m, smoothly over the workspace; an affine fit of that
    difference predicts it to about 1e-5 m, and Newton then needs one step fewer to reach
    :data:`~orthoglide_pin.study.compensation.TCP_TOLERANCE` (a six-parameter model adds
    nothing). Newton's stopping test is the same from any start.
    """

    def __init__(self) -> None:
        self._features: list[list[float]] = []
        self._offsets: list[np.ndarray] = []
        self._coefficients = np.zeros((4, 3))

    def guess(self, target: np.ndarray) -> np.ndarray:
        """The predicted full-model commands minus eq. (3) at ``target`` [m] (zero before the first target)."""
        return np.array([1.0, *target]) @ self._coefficients

    def add(self, target: np.ndarray, offset: np.ndarray) -> None:
        """Record the full model's commands minus eq. (3), ``offset`` [m], at ``target`` and refit.

        Until four targets span the space the fit is the minimum-norm one: exact along the
        line or plane of the targets so far (where the grid's next target mostly is), flat
        across it.
        """
        self._features.append([1.0, *target])
        self._offsets.append(offset)
        self._coefficients = np.linalg.lstsq(np.array(self._features), np.array(self._offsets), rcond=None)[0]
