"""Compensation: the actuator commands that put a calibrated machine's TCP on a target.

A controller that knows the machine's calibrated geometry commands, for a target TCP
``p``, the actuator values ``rho`` with ``tcp(rho) = p``, where ``tcp`` is the direct
kinematics of the *full* closed-chain model (the PSS model gives it in closed form only
when the six parameters of the paper are the only errors). :func:`compensate` solves it
by Newton's method on the three actuators:

.. math:: \\rho_{k+1} = \\rho_k - \\Big(\\frac{\\partial\\,\\mathrm{tcp}}{\\partial \\rho}\\Big)^{-1} (\\mathrm{tcp}(\\rho_k) - p),

warm-started by the PSS inverse kinematics of the same geometry (eq. 3, exact for a
six-parameter machine), each ``tcp(rho_k)`` a loop closure of the full model, and the
Jacobian by the implicit function theorem through the closures
(:func:`~orthoglide_pin.closedchain.implicit.frame_sensitivity` along the motors).

Beside them, the commands a *nominal* controller would send (the nominal geometry's
eq. 3), which is what the machine receives before calibration.
"""

from __future__ import annotations

import math
import weakref
from typing import NamedTuple

import numpy as np

from ..closedchain.implicit import frame_sensitivity, free_joints, motor_directions
from ..errors import ActuatorRangeError, OrthoglideError, UnreachableError
from ..machine.machine import Machine
from ..machine.postures import tcp_position

#: Newton stops once the model's TCP is this close to the target [m].
TCP_TOLERANCE = 1e-13
#: Newton's iteration cap.
MAX_ITERATIONS = 20


class WorkspaceError(OrthoglideError, ValueError):
    """A target TCP is outside the machine's workspace (no assembly, or beyond the actuator limits)."""


class CompensationError(OrthoglideError, RuntimeError):
    """Newton's method on the actuators did not reach the target."""


class Compensation(NamedTuple):
    """The commands for one target.

    Attributes:
        target: Target TCP position [m] (paper coordinates).
        rho: Actuator commands that put the model's TCP on the target [m].
        rho_nominal: Commands of a nominal controller (nominal eq. 3) [m].
        tcp_error: ``|tcp(rho) - target|`` of the model (full closed-chain) [m].
        nominal_tcp_error: ``|tcp(rho_nominal) - target|``: the model's TCP error under
            nominal commands [m].
        iterations: Newton iterations taken (0: the PSS warm start was already there).
        exact_closure: Whether the model closed exactly at ``rho`` (False for an
            over-constrained geometry that closes only in the least-squares sense).
    """

    target: np.ndarray
    rho: np.ndarray
    rho_nominal: np.ndarray
    tcp_error: float
    nominal_tcp_error: float
    iterations: int
    exact_closure: bool


def check_reachable(machine: Machine, target: np.ndarray, label: str = "target") -> np.ndarray:
    """The PSS inverse kinematics of ``target`` for this machine, or a :class:`WorkspaceError`
    that names the target and the actuator limits it needs to leave."""
    target = _point(target, label)
    try:
        return machine.pss.inverse_kinematics(target)
    except UnreachableError:
        raise WorkspaceError(f"{label} {_mm(target)} mm is outside the workspace: a leg cannot reach it") from None
    except ActuatorRangeError as exc:
        raise WorkspaceError(f"{label} {_mm(target)} mm is outside the workspace: {_limits_text(machine, exc.rho_m)}") from None


def compensate(machine: Machine, target: np.ndarray, label: str = "target", closure: str = "rigid") -> Compensation:
    """Commands that put ``machine``'s full-model TCP on ``target`` [m].

    Args:
        machine: The controller's model of the machine.
        target: Target TCP [m].
        label: Name of the target in error messages.
        closure: ``"rigid"`` (least squares where the loops cannot close) or ``"elastic"``
            (the unloaded elastostatic equilibrium; its TCP Jacobian along the actuators
            from the implicit function theorem through the KKT conditions).

    Raises:
        WorkspaceError: the target is unreachable or needs commands beyond the limits.
        CompensationError: Newton's method did not converge.
    """
    from ..machine.elastic_closure import closure_solver

    target = _point(target, label)
    rho, error, iterations, exact = commands(machine, target, label, closure)
    solver = closure_solver(machine, closure)
    rho_nominal = machine.nominal_pss.inverse_kinematics(target, check_limits=False)
    nominal = solver.solve(rho_nominal, allow_out_of_range=True)
    nominal_error = float(np.linalg.norm(tcp_position(solver.omodel, solver.data, nominal.q) - target))
    return Compensation(target, rho, rho_nominal, error, nominal_error, iterations, exact)


class Commands(NamedTuple):
    """The commands for one target, without the nominal controller's comparison.

    Attributes:
        rho: Actuator commands that put the model's TCP on the target [m].
        tcp_error: ``|tcp(rho) - target|`` of the model (full closed-chain) [m].
        iterations: Newton iterations taken (0: the PSS warm start was already there).
        exact_closure: Whether the model closed exactly at ``rho``.
    """

    rho: np.ndarray
    tcp_error: float
    iterations: int
    exact_closure: bool


def commands(
    machine: Machine, target: np.ndarray, label: str = "target", closure: str = "rigid", initial: np.ndarray | None = None
) -> Commands:
    """The commands of :func:`compensate` alone (what an accuracy map sends), without the
    nominal controller's closure beside them; arguments and errors as there.

    ``initial``: Newton's first iterate [m] (default: the PSS inverse kinematics of the
    machine's geometry); Newton ends on the same TCP test from any start.
    """
    from ..machine.elastic_closure import closure_solver

    target = _point(target, label)
    rho = check_reachable(machine, target, label)
    if initial is not None:
        rho = _point(initial, "initial commands")
    solver = closure_solver(machine, closure)
    omodel, data = solver.omodel, solver.data  # the solver's own pin.Data (a new one per target costs nv^3 memory)
    jacobian = _elastic_tcp_jacobian if closure == "elastic" else _rigid_tcp_jacobian
    for iteration in range(MAX_ITERATIONS + 1):
        result = solver.solve(rho, allow_out_of_range=True)
        error = tcp_position(omodel, data, result.q) - target
        if math.sqrt(float(error @ error)) < TCP_TOLERANCE:
            break
        if iteration == MAX_ITERATIONS:
            raise CompensationError(f"{label} {_mm(target)} mm: Newton on the actuators left {np.linalg.norm(error) * 1e3:.3g} mm")
        rho = rho - np.linalg.solve(jacobian(solver, result.q), error)
    try:
        machine.pss.check_actuators(rho)
    except ActuatorRangeError as exc:
        raise WorkspaceError(f"{label} {_mm(target)} mm is outside the workspace: {_limits_text(machine, exc.rho_m)}") from None
    return Commands(rho, float(np.linalg.norm(error)), iteration, result.exact)


def commands_many(machine: Machine, targets: np.ndarray, closure: str = "rigid", initial: np.ndarray | None = None) -> list[Commands]:
    """:func:`commands` of every row of ``targets`` (N x 3) [m], in row order.

    Under the rigid closure the N Newton iterations run side by side: each iteration closes
    the loops of every unfinished target at once (:meth:`ClosureSolver.solve_many
    <orthoglide_pin.machine.closure.ClosureSolver.solve_many>`), then takes each one's
    step with the TCP Jacobian of its first iterate (a chord method: Newton moves the
    commands by about 1e-4 m, over which that Jacobian hardly changes; on the report's
    maps at most one iteration more than :func:`commands`, and one Jacobian per target
    instead of two or three). A target stops on :func:`commands`'s TCP test, so the
    commands equal :func:`commands`'s to it (``tests/test_compensation.py``). Under the
    elastic closure, one :func:`commands` per target.

    Args:
        machine: The controller's model of the machine.
        targets: Target TCPs, N x 3 [m].
        closure: ``"rigid"`` or ``"elastic"``.
        initial: Newton's first iterates, N x 3 [m] (default: the PSS inverse kinematics).

    Raises:
        As :func:`commands`, for the first target (in row order) that fails.
    """
    targets = np.reshape(np.asarray(targets, dtype=float), (-1, 3))
    labels = [f"target {k + 1}" for k in range(len(targets))]
    if closure != "rigid":
        starts = [None] * len(targets) if initial is None else np.reshape(np.asarray(initial, dtype=float), (-1, 3))
        return [commands(machine, t, label, closure, start) for t, label, start in zip(targets, labels, starts)]
    # as commands(): every target reachable (eq. 3 within the limits), whatever the start
    rhos = np.array([check_reachable(machine, t, label) for t, label in zip(targets, labels)]).reshape(-1, 3)
    if initial is not None:
        rhos = np.array([_point(start, "initial commands") for start in np.reshape(np.asarray(initial, dtype=float), (-1, 3))])
    solver = machine.solver
    omodel, data = solver.omodel, solver.data
    found: list[Commands | None] = [None] * len(targets)
    jacobians: dict[int, np.ndarray] = {}
    active = list(range(len(targets)))
    for iteration in range(MAX_ITERATIONS + 1):
        results = solver.solve_many(rhos[active], allow_out_of_range=True)
        stepping = []
        for k, result in zip(active, results):
            error = tcp_position(omodel, data, result.q) - targets[k]
            if math.sqrt(float(error @ error)) < TCP_TOLERANCE:
                found[k] = Commands(rhos[k].copy(), float(np.linalg.norm(error)), iteration, result.exact)
            elif iteration == MAX_ITERATIONS:
                raise CompensationError(
                    f"{labels[k]} {_mm(targets[k])} mm: Newton on the actuators left {np.linalg.norm(error) * 1e3:.3g} mm"
                )
            else:
                if k not in jacobians:
                    jacobians[k] = _rigid_tcp_jacobian(solver, result.q)
                rhos[k] = rhos[k] - np.linalg.solve(jacobians[k], error)
                stepping.append(k)
        if not stepping:
            break
        active = stepping
    for k, result in enumerate(found):
        try:
            machine.pss.check_actuators(result.rho)
        except ActuatorRangeError as exc:
            raise WorkspaceError(f"{labels[k]} {_mm(targets[k])} mm is outside the workspace: {_limits_text(machine, exc.rho_m)}") from None
    return found  # type: ignore[return-value]


def _rigid_tcp_jacobian(solver, q: np.ndarray) -> np.ndarray:
    """d(TCP)/d(rho) of the rigid closure at ``q`` (implicit function theorem through the loops) [m/m]."""
    directions, free = _motors(solver)
    return frame_sensitivity(solver, q, ["tcp"], directions, free)[0, :3]


#: Per closure solver: its motor directions and the passive joints that follow them. They
#: are the chain's structure, not its geometry: found once, not at every Newton step.
_MOTORS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _motors(solver) -> tuple[np.ndarray, np.ndarray]:
    found = _MOTORS.get(solver)
    if found is None:
        directions = motor_directions(solver)
        found = _MOTORS[solver] = (directions, free_joints(solver, directions))
    return found


def _elastic_tcp_jacobian(solver, q: np.ndarray) -> np.ndarray:
    """d(TCP)/d(rho) of the elastostatic equilibrium the solver found last [m/m]."""
    import pinocchio as pin

    model = solver.elastostatics
    dq, _ = model.solver.sensitivity(solver.last.equilibrium)  # one column per actuator (x, y, z)
    J = pin.computeFrameJacobian(model.model, model.data, np.asarray(q), model.frame_id("tcp"), pin.LOCAL_WORLD_ALIGNED)
    return np.reshape(J, (6, model.model.nv))[:3] @ dq


def workspace_grid(machine: Machine, n: int) -> np.ndarray:
    """``n^3`` TCP targets [m] on the cube ``[rho_min, rho_max]^3`` of the nominal workspace."""
    if not isinstance(n, int) or isinstance(n, bool) or n < 2:
        raise OrthoglideError(f"the grid needs at least 2 points per axis, got {n!r}")
    g = machine.geometry
    axis = np.linspace(g.rho_min, g.rho_max, n)
    x, y, z = np.meshgrid(axis, axis, axis, indexing="ij")
    return np.column_stack([x.ravel(), y.ravel(), z.ravel()])


def reachable(machine: Machine, targets: np.ndarray) -> np.ndarray:
    """Mask of the targets the machine's PSS inverse kinematics reaches within its limits."""
    try:  # eq. (3) of every target at once (bit for bit the one-target values)
        commands = machine.pss.inverse_kinematics(np.reshape(targets, (-1, 3)), check_limits=False)
    except UnreachableError:  # a leg cannot reach some target: one at a time
        return np.array([_reaches(machine, target) for target in targets], dtype=bool)
    return np.array([_within_limits(machine, rho) for rho in commands], dtype=bool)


def _reaches(machine: Machine, target: np.ndarray) -> bool:
    try:
        check_reachable(machine, target)
    except WorkspaceError:
        return False
    return True


def _within_limits(machine: Machine, rho: np.ndarray) -> bool:
    try:
        machine.pss.check_actuators(rho)
    except ActuatorRangeError:
        return False
    return True


def _limits_text(machine: Machine, rho_m) -> str:
    g = machine.geometry
    lo, hi = (g.L + g.rho_min) * 1e3, (g.L + g.rho_max) * 1e3
    needed = ", ".join(f"rho_{a} = {v * 1e3:.3f}" for a, v in zip("xyz", np.ravel(rho_m)[:3]) if not lo - 1e-9 <= v * 1e3 <= hi + 1e-9)
    return f"it needs {needed} mm, beyond the actuator limits [{lo:.3f}, {hi:.3f}] mm"


def _point(target, label: str) -> np.ndarray:
    p = np.asarray(target, dtype=float)
    if p.shape != (3,) or not np.all(np.isfinite(p)):
        raise OrthoglideError(f"{label} must be three finite coordinates, got {np.asarray(target).tolist()}")
    return p


def _mm(p: np.ndarray) -> str:
    return "(" + ", ".join(f"{v * 1e3:g}" for v in p) + ")"
