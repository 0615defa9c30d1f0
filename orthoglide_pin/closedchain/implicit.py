"""Sensitivity of a closed chain's frames to held joints, by the implicit function theorem.

A *parameter* is a direction ``c`` in the velocity space of the tree along which the
chain is pushed while the loops stay closed: a motor, or a zero-valued *virtual joint*
placed where a geometric parameter enters a joint placement (its axis the derivative of
that placement), or a combination of them. The joints the parameters touch are held;
every other passive joint follows. With the weighted closure residual ``r(q) = 0`` and
its Jacobian split into the free columns ``J_f`` and the rest,

.. math::

    \\frac{\\partial q_f}{\\partial \\theta} = -J_f^{+} J_c C, \\qquad
    \\frac{\\partial x}{\\partial \\theta} = J_{x,f} \\frac{\\partial q_f}{\\partial \\theta} + J_x C,

where ``C`` holds the parameter directions as columns and ``J_x`` is a frame Jacobian.
The pseudo-inverse copes with the redundant rows of an over-constrained chain. For a
chain that closes only in the least-squares sense this is the first-order (Gauss-Newton)
sensitivity: it neglects the residual times the constraints' curvature.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from .closure import LoopClosureSolver


def free_joints(solver: LoopClosureSolver, directions: np.ndarray) -> np.ndarray:
    """Passive velocity indices that the parameter directions do not touch."""
    touched = set(np.flatnonzero(np.any(np.asarray(directions) != 0.0, axis=1)).tolist())
    return np.array([v for v in solver.chain.passive_v if v not in touched], dtype=int)


def follower_sensitivity(solver: LoopClosureSolver, q: np.ndarray, directions: np.ndarray, free_v: np.ndarray | None = None) -> np.ndarray:
    """d(free joints)/d(parameters) at a closed ``q``: ``(len(free_v), k)`` [rad or m per unit].

    Args:
        solver: The closure solver of the chain (its data are left at ``q``).
        q: A closed configuration.
        directions: ``(nv, k)`` parameter directions in the velocity space.
        free_v: Velocity indices that follow (default :func:`free_joints`).
    """
    directions = _directions(solver, directions)
    free_v = free_joints(solver, directions) if free_v is None else np.asarray(free_v, dtype=int)
    _, J = solver.evaluate(q)  # also runs computeJointJacobians at q
    return -np.linalg.lstsq(J[:, free_v], J @ directions, rcond=1e-10)[0]


def frame_sensitivity(
    solver: LoopClosureSolver,
    q: np.ndarray,
    frames: Sequence[str],
    directions: np.ndarray,
    free_v: np.ndarray | None = None,
) -> np.ndarray:
    """d(frame placements)/d(parameters) at a closed ``q``.

    Args:
        solver: The closure solver of the chain.
        q: A closed configuration.
        frames: Frame names.
        directions: ``(nv, k)`` parameter directions in the velocity space.
        free_v: Velocity indices that follow (default: the passive ones not touched).

    Returns:
        ``(len(frames), 6, k)``: per frame, the derivative of its origin in the world
        (rows 0-2, m per unit) and its angular velocity in the world (rows 3-5, rad per
        unit), Pinocchio's ``LOCAL_WORLD_ALIGNED`` convention.
    """
    directions = _directions(solver, directions)
    free_v = free_joints(solver, directions) if free_v is None else np.asarray(free_v, dtype=int)
    dfree = follower_sensitivity(solver, q, directions, free_v)
    model, data = solver.model, solver.data
    pin.updateFramePlacements(model, data)
    total = directions.copy()
    total[free_v] += dfree
    out = np.empty((len(frames), 6, directions.shape[1]))
    for k, name in enumerate(frames):
        Jf = pin.getFrameJacobian(model, data, solver.chain.frame_id(name), pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        out[k] = Jf @ total
    return out


def _directions(solver: LoopClosureSolver, directions: np.ndarray) -> np.ndarray:
    directions = np.asarray(directions, dtype=float)
    if directions.ndim == 1:
        directions = directions[:, None]
    if directions.shape[0] != solver.model.nv:
        raise ValueError(f"directions must have {solver.model.nv} rows (the model's nv), got {directions.shape[0]}")
    return directions


def motor_directions(solver: LoopClosureSolver) -> np.ndarray:
    """``(nv, n_motors)``: one unit column per actuated joint, in sidecar order."""
    C = np.zeros((solver.model.nv, len(solver.chain.actuated_v)))
    C[solver.chain.actuated_v, np.arange(C.shape[1])] = 1.0
    return C


__all__ = ["follower_sensitivity", "frame_sensitivity", "free_joints", "motor_directions"]
